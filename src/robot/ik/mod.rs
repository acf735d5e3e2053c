//! Inverse kinematics: closed form for UR-family arms, damped least squares for any chain.
//!
//! Both solvers return every solution they find inside the joint limits, sorted by Euclidean
//! distance (radians, metres for prismatic joints) to a seed configuration.

mod analytic;
mod numeric;

pub use analytic::{UrGeometry, UrMismatch};
pub use numeric::NumericOptions;

use super::Chain;
use crate::math::Iso;

/// Which solver to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IkKind {
    /// Closed form; an error when the chain is not UR-family.
    Analytic,
    /// Damped least squares with random restarts.
    Numeric,
    /// Closed form when the chain's geometry allows it, numeric otherwise.
    #[default]
    Auto,
}

impl std::str::FromStr for IkKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "analytic" => Ok(Self::Analytic),
            "numeric" => Ok(Self::Numeric),
            "auto" => Ok(Self::Auto),
            _ => Err(format!(
                "unknown IK solver '{s}' (allowed: analytic, numeric, auto)"
            )),
        }
    }
}

/// A solver bound to one chain's geometry.
#[derive(Debug, Clone)]
pub enum IkSolver {
    /// Closed-form IK for a UR-family arm: up to 8 solutions.
    Analytic(Box<UrGeometry>),
    /// Damped least-squares IK from several seeds, for any chain.
    Numeric(NumericOptions),
}

/// Why a solver could not be built.
#[derive(Debug, Clone, thiserror::Error)]
pub enum IkError {
    /// `analytic` was asked for a chain that is not UR-family.
    #[error("analytic IK needs a UR-family chain (6 revolute joints, axes 2-4 parallel): {0}")]
    NotUrFamily(UrMismatch),
}

impl IkSolver {
    /// Builds the solver of `kind` for `chain`.
    pub fn new(chain: &Chain, kind: IkKind, numeric: NumericOptions) -> Result<Self, IkError> {
        match kind {
            IkKind::Numeric => Ok(Self::Numeric(numeric)),
            IkKind::Analytic => UrGeometry::from_chain(chain)
                .map(|g| Self::Analytic(Box::new(g)))
                .map_err(IkError::NotUrFamily),
            IkKind::Auto => Ok(UrGeometry::from_chain(chain)
                .map(|g| Self::Analytic(Box::new(g)))
                .unwrap_or(Self::Numeric(numeric))),
        }
    }

    /// `"analytic"` or `"numeric"`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Analytic(_) => "analytic",
            Self::Numeric(_) => "numeric",
        }
    }

    /// Every solution for the tip pose `target` (in the chain's base frame) inside the joint limits,
    /// nearest to `seed` first. Empty when the pose is out of reach.
    pub fn solve(&self, chain: &Chain, target: &Iso, seed: &[f64]) -> Vec<Vec<f64>> {
        let mut out = Solutions::new(chain.dof());
        self.solve_into(chain, target, seed, &mut out);
        out.iter().map(<[f64]>::to_vec).collect()
    }

    /// As [`IkSolver::solve`], into a reusable buffer.
    pub fn solve_into(&self, chain: &Chain, target: &Iso, seed: &[f64], out: &mut Solutions) {
        out.clear(chain.dof());
        match self {
            Self::Analytic(g) => g.solve_into(chain, target, seed, out),
            Self::Numeric(o) => numeric::solve_into(chain, target, seed, o, out),
        }
        out.sort_by_distance(seed);
    }
}

/// Joint configurations stored back to back.
#[derive(Debug, Clone, Default)]
pub struct Solutions {
    dof: usize,
    data: Vec<f64>,
}

impl PartialEq for Solutions {
    fn eq(&self, other: &Self) -> bool {
        self.dof == other.dof && self.data == other.data
    }
}

impl Solutions {
    /// An empty set for configurations of `dof` joints.
    pub fn new(dof: usize) -> Self {
        Self {
            dof,
            data: Vec::new(),
        }
    }

    /// Empties the set and sets its joint count to `dof`, keeping the allocation.
    pub fn clear(&mut self, dof: usize) {
        self.dof = dof;
        self.data.clear();
        // room for the eight of a 6R arm's closed form: one allocation for a fresh set (each
        // query entity of the batch systems has its own), none for a reused one
        self.data.reserve(8 * dof);
    }

    /// How many configurations the set holds.
    pub fn len(&self) -> usize {
        self.data.len().checked_div(self.dof).unwrap_or(0)
    }

    /// Whether the set holds no configuration.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// The `i`-th configuration, `dof` values in chain order; panics when `i >= len()`.
    pub fn get(&self, i: usize) -> &[f64] {
        &self.data[i * self.dof..(i + 1) * self.dof]
    }

    /// The configurations in order, each `dof` values.
    pub fn iter(&self) -> impl Iterator<Item = &[f64]> {
        self.data.chunks_exact(self.dof.max(1))
    }

    /// Adds `q` unless a stored solution lies within `tol` of it (max-norm).
    pub fn push_unique(&mut self, q: &[f64], tol: f64) -> bool {
        debug_assert_eq!(q.len(), self.dof);
        if self
            .iter()
            .any(|s| s.iter().zip(q).all(|(a, b)| (a - b).abs() <= tol))
        {
            return false;
        }
        self.data.extend_from_slice(q);
        true
    }

    fn sort_by_distance(&mut self, seed: &[f64]) {
        // insertion sort in place, each key computed once: a handful of solutions, their keys
        // on the stack
        let dof = self.dof.max(1);
        let key = |s: &[f64]| -> f64 { s.iter().zip(seed).map(|(a, b)| (a - b) * (a - b)).sum() };
        let n = self.len();
        let mut stack = [0.0; 16];
        let mut heap = Vec::new();
        let keys: &mut [f64] = if n <= stack.len() {
            &mut stack[..n]
        } else {
            heap.resize(n, 0.0);
            &mut heap
        };
        for (k, s) in keys.iter_mut().zip(self.data.chunks_exact(dof)) {
            *k = key(s);
        }
        for i in 1..n {
            let mut j = i;
            while j > 0 && keys[j] < keys[j - 1] {
                keys.swap(j, j - 1);
                let (head, tail) = self.data.split_at_mut(j * dof);
                head[(j - 1) * dof..].swap_with_slice(&mut tail[..dof]);
                j -= 1;
            }
        }
    }
}
