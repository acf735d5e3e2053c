//! Proof that two robot bodies can never touch: what the allowed-collision matrix needs before it
//! exempts a pair that its random sample never saw in contact.
//!
//! The relative pose of two bodies depends only on the joints between their carriers (and on the
//! jaw, for a finger). Over a box of those joints, every point of the farther body moves relative
//! to the nearer by at most `sum_i reach_i * half_width_i` from the box's centre (the reach bounds
//! of [`super::ElementReach`]), and a finger by at most the jaw's half-width more. A box whose
//! centre configuration has the bodies farther apart than that is free throughout; a box that
//! cannot be shown free is halved along its widest term, until the whole range is covered or the
//! budget of boxes runs out. Sampling can miss a sliver of joint space; this cannot.

use std::f64::consts::PI;

use super::{BodyKind, CollisionQuery, CollisionWorld, ElementReach, GAP_SLACK, gap_lower_bound};
use crate::robot::JointKind;

/// One box of the search: centre and half-width of each searched dimension (the joints between
/// the carriers, then the jaw).
struct Cell {
    centre: Vec<f64>,
    half: Vec<f64>,
}

impl CollisionWorld {
    /// Whether robot bodies `a` and `b` are proven never to touch at any configuration within the
    /// joint limits and any jaw opening, by a branch-and-bound over at most `budget` boxes.
    /// `false` means only that no proof was found.
    pub(crate) fn proven_apart(&self, a: usize, b: usize, budget: usize) -> bool {
        let (ca, cb) = (self.carrier(a), self.carrier(b));
        let (near, far, near_c, far_c) = if ca <= cb {
            (a, b, ca, cb)
        } else {
            (b, a, cb, ca)
        };
        let Some(far_c) = far_c else {
            // both on the base: they never move relative to each other, one check decides
            return self.bodies_gap(near, far, &vec![0.0; self.chain.dof()], self.jaw_mid()) > 0.0;
        };
        let first = near_c.map_or(0, |k| k + 1);
        let joints: Vec<usize> = (first..=far_c).collect();
        let reach = self.pair_reach(far);
        let jaw = self.jaw_range();
        let finger = |body: usize| matches!(self.bodies[body].kind, BodyKind::Gripper(p) if p != crate::geometry::GripperPart::Palm);
        let jaw_rate = if finger(near) || finger(far) {
            1.0
        } else {
            0.0
        };

        let mut root = Cell {
            centre: Vec::new(),
            half: Vec::new(),
        };
        for &i in &joints {
            let j = &self.chain.joints[i];
            // a revolute joint repeats itself every turn: one turn covers any wider range
            let (lo, hi) = match j.kind {
                JointKind::Prismatic => (j.lower, j.upper),
                _ if j.upper - j.lower >= 2.0 * PI => (-PI, PI),
                _ => (j.lower, j.upper),
            };
            root.centre.push((lo + hi) / 2.0);
            root.half.push((hi - lo) / 2.0);
        }
        root.centre.push((jaw.0 + jaw.1) / 2.0);
        root.half.push((jaw.1 - jaw.0) / 2.0);

        let mut q = vec![0.0; self.chain.dof()];
        let mut stack = vec![root];
        let mut spent = 0;
        while let Some(cell) = stack.pop() {
            spent += 1;
            if spent > budget {
                return false;
            }
            for (k, &i) in joints.iter().enumerate() {
                q[i] = cell.centre[k];
            }
            let jaw_at = cell.centre[joints.len()];
            let gap = self.bodies_gap(near, far, &q, jaw_at);
            if gap <= 0.0 {
                return false;
            }
            // how far the bodies can close on each other within the cell, term by term
            let terms: Vec<f64> = (joints.iter().enumerate())
                .map(|(k, &i)| reach[i] * cell.half[k])
                .chain(std::iter::once(jaw_rate * cell.half[joints.len()]))
                .collect();
            if gap - GAP_SLACK > terms.iter().sum::<f64>() {
                continue;
            }
            let (widest, _) = terms
                .iter()
                .enumerate()
                .fold(
                    (0, f64::NEG_INFINITY),
                    |m, (k, t)| if *t > m.1 { (k, *t) } else { m },
                );
            let h = cell.half[widest] / 2.0;
            for side in [-1.0, 1.0] {
                let mut c = Cell {
                    centre: cell.centre.clone(),
                    half: cell.half.clone(),
                };
                c.centre[widest] += side * h;
                c.half[widest] = h;
                stack.push(c);
            }
        }
        true
    }

    /// Per joint, the largest reach of any element of `body` (valid at every jaw opening: an
    /// element's distance from an axis is largest at one end of the jaw's range).
    fn pair_reach(&self, body: usize) -> Vec<f64> {
        let dof = self.chain.dof();
        let jaw = self.jaw_range();
        let rows: Vec<usize> = (self.moving.iter().enumerate())
            .filter(|(_, e)| e.body == body)
            .map(|(i, _)| i)
            .collect();
        let mut out = vec![0.0f64; dof];
        for w in [jaw.0, jaw.1] {
            let r: ElementReach = self.element_reach(w, None);
            for &row in &rows {
                for (o, x) in out.iter_mut().zip(r.row(row)) {
                    *o = o.max(*x);
                }
            }
        }
        out
    }

    fn jaw_range(&self) -> (f64, f64) {
        self.gripper
            .as_ref()
            .map_or((0.0, 0.0), |g| (g.params.jaw_min, g.params.jaw_max))
    }

    fn jaw_mid(&self) -> f64 {
        let (lo, hi) = self.jaw_range();
        (lo + hi) / 2.0
    }

    /// A lower bound of the distance between the elements of two robot bodies at `q` (0 when
    /// they touch or parry cannot measure them).
    fn bodies_gap(&self, a: usize, b: usize, q: &[f64], jaw: f64) -> f64 {
        let placed = self.placed_elements(&CollisionQuery::robot(q, jaw));
        let of = |body: usize| placed.iter().filter(move |(e, _, _)| *e == body);
        let mut gap = f64::INFINITY;
        for (_, pa, sa) in of(a) {
            for (_, pb, sb) in of(b) {
                gap = gap.min(gap_lower_bound(pa, sa, pb, sb, gap));
            }
        }
        gap
    }
}
