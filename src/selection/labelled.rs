//! A and R: picks from the labels of both poses (every candidate checked at each).

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

use super::{Method, Pick, Selection};

/// The labels of one object pose, indexed by grasp id.
#[derive(Debug, Clone, Copy)]
pub struct PoseLabels<'a> {
    /// Whether each grasp is feasible at the pose.
    pub feasible: &'a [bool],
    /// The collision-free configuration that reaches each feasible grasp.
    pub q: &'a [Option<Vec<f64>>],
}

/// A's or R's answer between two labelled poses: the grasps feasible at both, the method's order
/// shuffled with `seed` (A: the shared grasps; R: all `candidates` ids), and its first as the
/// pick, with the labels' configurations when it is truly shared.
pub fn select_labelled(
    method: Method,
    init: PoseLabels,
    goal: PoseLabels,
    candidates: usize,
    seed: u64,
) -> Selection {
    let shared: Vec<u32> = (0..init.feasible.len().min(goal.feasible.len()))
        .filter(|&i| init.feasible[i] && goal.feasible[i])
        .map(|i| i as u32)
        .collect();
    let mut order = match method {
        Method::R => (0..candidates as u32).collect(),
        _ => shared.clone(),
    };
    order.shuffle(&mut ChaCha8Rng::seed_from_u64(seed));
    let id = order.first().copied();
    let truly = id.is_some_and(|g| shared.contains(&g));
    let q = |l: PoseLabels| id.filter(|_| truly).and_then(|g| l.q[g as usize].clone());
    let pick = Pick {
        id,
        shared: truly,
        init_q: q(init),
        goal_q: q(goal),
        first: id,
        first_shared: truly,
        verified: 0,
    };
    Selection {
        shared,
        order,
        pick,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(feasible: &[bool]) -> (Vec<bool>, Vec<Option<Vec<f64>>>) {
        let q = (0..feasible.len())
            .map(|i| feasible[i].then(|| vec![i as f64]))
            .collect();
        (feasible.to_vec(), q)
    }

    #[test]
    fn a_picks_among_the_grasps_feasible_at_both_poses() {
        let (fa, qa) = labels(&[true, true, false, true, true]);
        let (fb, qb) = labels(&[false, true, true, true, true]);
        let (a, b) = (
            PoseLabels {
                feasible: &fa,
                q: &qa,
            },
            PoseLabels {
                feasible: &fb,
                q: &qb,
            },
        );
        let s = select_labelled(Method::A, a, b, 5, 7);
        assert_eq!(s.shared, vec![1, 3, 4]);
        let mut order = s.order.clone();
        order.sort();
        assert_eq!(order, s.shared);
        let g = s.pick.id.unwrap();
        assert!(s.pick.shared && s.pick.first_shared);
        assert_eq!(s.pick.init_q, Some(vec![g as f64]));
        assert_eq!(s, select_labelled(Method::A, a, b, 5, 7), "seeded");
    }

    #[test]
    fn r_orders_every_candidate_and_keeps_configurations_only_when_shared() {
        let (fa, qa) = labels(&[true, false, false]);
        let (fb, qb) = labels(&[true, false, false]);
        let (a, b) = (
            PoseLabels {
                feasible: &fa,
                q: &qa,
            },
            PoseLabels {
                feasible: &fb,
                q: &qb,
            },
        );
        for seed in 0..8 {
            let s = select_labelled(Method::R, a, b, 3, seed);
            assert_eq!(s.order.len(), 3);
            assert_eq!(s.pick.shared, s.pick.id == Some(0));
            assert_eq!(s.pick.init_q.is_some(), s.pick.shared);
        }
    }
}
