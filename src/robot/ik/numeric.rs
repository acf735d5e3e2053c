//! Damped least squares (Levenberg-Marquardt) IK with random restarts, for any serial chain.

use nalgebra::{Matrix6, Vector6};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::Solutions;
use crate::math::Iso;
use crate::robot::Chain;
use crate::validate::{FieldError, count, positive_at_most};

/// Settings of the numeric solver.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NumericOptions {
    /// Position tolerance, metres, in (0, 1].
    pub position_tolerance: f64,
    /// Orientation tolerance, radians, in (0, pi].
    pub orientation_tolerance: f64,
    /// Iterations per attempt, 1 to `MAX_IK_ITERATIONS` (1000).
    pub max_iterations: usize,
    /// Random restarts after the attempt from the seed, 0 to `MAX_IK_RESTARTS` (1000).
    pub restarts: usize,
    /// Stop after this many distinct solutions, 1 to `MAX_IK_RESTARTS` + 1 (one per attempt).
    pub max_solutions: usize,
    /// Seed of the restart sampler; mixed with the target so each pose has its own stream.
    pub seed: u64,
}

impl Default for NumericOptions {
    fn default() -> Self {
        Self {
            position_tolerance: 1e-5,
            orientation_tolerance: 1e-4,
            max_iterations: 80,
            restarts: 60,
            max_solutions: 1,
            seed: 0,
        }
    }
}

/// The most iterations one attempt may take: with [`MAX_IK_RESTARTS`], a solve that finds nothing
/// stays within about a million steps (a second or so).
pub const MAX_IK_ITERATIONS: usize = 1000;

/// The most random restarts one solve may make.
pub const MAX_IK_RESTARTS: usize = 1000;

impl NumericOptions {
    /// The ranges of the fields' doc comments.
    pub fn validate(&self) -> Result<(), FieldError> {
        positive_at_most("position_tolerance", self.position_tolerance, 1.0)?;
        positive_at_most(
            "orientation_tolerance",
            self.orientation_tolerance,
            std::f64::consts::PI,
        )?;
        count("max_iterations", self.max_iterations, 1, MAX_IK_ITERATIONS)?;
        count("restarts", self.restarts, 0, MAX_IK_RESTARTS)?;
        count("max_solutions", self.max_solutions, 1, MAX_IK_RESTARTS + 1)
    }
}

/// The 6-vector from the current tip pose to `target`: position difference, then the rotation
/// vector of `R_target * R_current^T`, both in the base frame.
#[inline]
pub(super) fn pose_residual(tip: &Iso, target: &Iso) -> Vector6<f64> {
    let dp = target.translation.vector - tip.translation.vector;
    let dr = (target.rotation * tip.rotation.inverse()).scaled_axis();
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

/// One damped least-squares step `dq = J^T (J J^T + lambda I)^-1 e`, written into `dq`, with the
/// rotation rows of `J` and `e` weighted by `w_rot` (metres per radian). Returns false when the
/// damped system is singular.
#[inline]
#[allow(clippy::too_many_arguments)]
pub(super) fn dls_step(
    chain: &Chain,
    frames: &[Iso],
    tip: &Iso,
    e: &Vector6<f64>,
    w_rot: f64,
    lambda: f64,
    cols: &mut Vec<Vector6<f64>>,
    dq: &mut [f64],
) -> bool {
    cols.clear();
    chain.jacobian_from_frames(frames, tip, |_, l, a| {
        cols.push(Vector6::new(
            l.x,
            l.y,
            l.z,
            w_rot * a.x,
            w_rot * a.y,
            w_rot * a.z,
        ))
    });
    let e = &weighted(e, w_rot);
    let mut jjt = Matrix6::from_diagonal_element(lambda);
    for c in cols.iter() {
        jjt += c * c.transpose();
    }
    let Some(ch) = jjt.cholesky() else {
        return false;
    };
    let y = ch.solve(e);
    for (d, c) in dq.iter_mut().zip(cols.iter()) {
        *d = c.dot(&y);
    }
    true
}

#[inline]
fn weighted(e: &Vector6<f64>, w_rot: f64) -> Vector6<f64> {
    Vector6::new(e[0], e[1], e[2], w_rot * e[3], w_rot * e[4], w_rot * e[5])
}

/// How much a radian of orientation error counts against a metre of position error while the
/// numeric solver descends: about the arm's wrist-to-tool length, so neither dominates.
const ROTATION_WEIGHT: f64 = 0.3;

/// Tip pose at `q`, with the joint frames written into `frames`.
#[inline]
pub(super) fn tip_with_frames(chain: &Chain, q: &[f64], frames: &mut [Iso]) -> Iso {
    chain.joint_frames_into(q, frames);
    frames.last().copied().unwrap_or_else(Iso::identity) * chain.tip_offset
}

#[inline]
fn converged(e: &Vector6<f64>, pos_tol: f64, rot_tol: f64) -> bool {
    e.fixed_rows::<3>(0).norm() <= pos_tol && e.fixed_rows::<3>(3).norm() <= rot_tol
}

fn clamp_to_limits(chain: &Chain, q: &mut [f64]) {
    for (j, v) in chain.joints.iter().zip(q.iter_mut()) {
        *v = v.clamp(j.lower, j.upper);
    }
}

/// Levenberg-Marquardt from `q` (modified in place). Returns whether it met the tolerances.
///
/// An attempt that stops improving (less than 10 % over 6 iterations while still above the
/// tolerance) gives up early: a restart from elsewhere is cheaper than crawling out of a local
/// minimum or a joint limit.
pub(super) fn descend(
    chain: &Chain,
    target: &Iso,
    q: &mut [f64],
    opts: &NumericOptions,
    scratch: &mut Scratch,
) -> bool {
    let n = chain.dof();
    scratch.resize(n);
    let Scratch {
        frames,
        trial_frames,
        cols,
        dq,
        trial,
    } = scratch;
    let mut tip = tip_with_frames(chain, q, frames);
    let mut e = pose_residual(&tip, target);
    let mut err = weighted(&e, ROTATION_WEIGHT).norm_squared();
    let mut lambda = 1e-4;
    // keep iterating below the tolerance for a few digits more, then stop
    let (pt, rt) = (
        opts.position_tolerance * 1e-3,
        opts.orientation_tolerance * 1e-3,
    );
    let mut checkpoint = (0usize, err);
    for it in 0..opts.max_iterations {
        if converged(&e, pt, rt) {
            break;
        }
        if it >= checkpoint.0 + 6 {
            if err > 0.81 * checkpoint.1
                && !converged(&e, opts.position_tolerance, opts.orientation_tolerance)
            {
                break;
            }
            checkpoint = (it, err);
        }
        if !dls_step(chain, frames, &tip, &e, ROTATION_WEIGHT, lambda, cols, dq) {
            lambda *= 10.0;
            continue;
        }
        for ((t, &v), &d) in trial.iter_mut().zip(q.iter()).zip(dq.iter()) {
            *t = v + d;
        }
        clamp_to_limits(chain, trial);
        let t_tip = tip_with_frames(chain, trial, trial_frames);
        let t_e = pose_residual(&t_tip, target);
        let t_err = weighted(&t_e, ROTATION_WEIGHT).norm_squared();
        if t_err < err {
            q.copy_from_slice(trial);
            std::mem::swap(frames, trial_frames);
            tip = t_tip;
            e = t_e;
            err = t_err;
            lambda = (lambda * 0.2).max(1e-12);
        } else {
            lambda *= 8.0;
            if lambda > 1e6 {
                break;
            }
        }
    }
    converged(&e, opts.position_tolerance, opts.orientation_tolerance)
}

/// Buffers reused between iterations.
#[derive(Debug, Default)]
pub(super) struct Scratch {
    frames: Vec<Iso>,
    trial_frames: Vec<Iso>,
    cols: Vec<Vector6<f64>>,
    dq: Vec<f64>,
    trial: Vec<f64>,
}

impl Scratch {
    fn resize(&mut self, n: usize) {
        self.frames.resize(n, Iso::identity());
        self.trial_frames.resize(n, Iso::identity());
        self.dq.resize(n, 0.0);
        self.trial.resize(n, 0.0);
    }
}

/// A per-target seed, so a pose gets the same restarts whichever thread solves it.
fn target_seed(target: &Iso, seed: u64) -> u64 {
    let mut h = crate::hash::Fnv1a::with_basis(seed ^ 0x9e37_79b9_7f4a_7c15);
    for v in crate::math::iso_to_array(target) {
        h.word(v.to_bits());
    }
    h.finish()
}

pub(super) fn solve_into(
    chain: &Chain,
    target: &Iso,
    seed: &[f64],
    opts: &NumericOptions,
    out: &mut Solutions,
) {
    let n = chain.dof();
    let mut scratch = Scratch::default();
    let mut q = seed.to_vec();
    clamp_to_limits(chain, &mut q);
    let mut rng: Option<ChaCha8Rng> = None;
    for attempt in 0..=opts.restarts {
        if attempt > 0 {
            let r = rng
                .get_or_insert_with(|| ChaCha8Rng::seed_from_u64(target_seed(target, opts.seed)));
            chain.random_config(r, &mut q);
        }
        if descend(chain, target, &mut q, opts, &mut scratch) && chain.within_limits(&q) {
            out.push_unique(&q, 1e-4);
            if out.len() >= opts.max_solutions.max(1) {
                return;
            }
        }
    }
    debug_assert!(out.len() <= opts.max_solutions.max(1) || n == 0);
}
