//! J^R and J^O: picks from the energy model's predictions, verified one candidate at a time.

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

use super::{Method, Pick, Selection};
use crate::collision::Scratch;
use crate::feasibility::Checker;
use crate::learning::predict::{energy_order, predicted_shared};
use crate::math::Iso;

/// A grasp candidate as its verification needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// TCP pose in the object frame.
    pub pose: Iso,
    /// Jaw opening, metres.
    pub jaw: f64,
    /// Whether its gripper is clear of the object in the object's own frame.
    pub clear: bool,
}

impl Candidate {
    /// The candidate's collision-free configurations with the object at `init` and at `goal`
    /// (world frame), when it has one at both.
    pub fn reach_both(
        &self,
        checker: &Checker,
        (init, goal): (&Iso, &Iso),
        scratch: &mut Scratch,
    ) -> Option<(Vec<f64>, Vec<f64>)> {
        let mut reach = |object| checker.reach(object, &self.pose, self.jaw, self.clear, scratch);
        let qa = reach(init)?;
        let qb = reach(goal)?;
        Some((qa, qb))
    }
}

/// J^R's or J^O's answer from the energies of every grasp at the two poses (grasp id order): the
/// grasps predicted shared (joint energy below `h_s`), in the method's order (J^R: shuffled with
/// `seed`; J^O: by joint energy), each verified in turn until one passes.
///
/// `candidates` holds each grasp by id (`None`: no such candidate, skipped unverified);
/// `verify` gives a candidate's configurations at both poses when it reaches both.
pub fn select_predicted(
    method: Method,
    seed: u64,
    (init, goal): (&[f32], &[f32]),
    h_s: f32,
    candidates: &[Option<Candidate>],
    mut verify: impl FnMut(&Candidate) -> Option<(Vec<f64>, Vec<f64>)>,
) -> Selection {
    let joint: Vec<f32> = init.iter().zip(goal).map(|(x, y)| x + y).collect();
    let predicted = predicted_shared(&joint, h_s);
    let order = match method {
        Method::JO => energy_order(&joint, &predicted),
        _ => {
            let mut v = predicted.clone();
            v.shuffle(&mut ChaCha8Rng::seed_from_u64(seed));
            v
        }
    };
    let mut pick = Pick {
        first: order.first().copied(),
        ..Default::default()
    };
    for &g in &order {
        let Some(Some(candidate)) = candidates.get(g as usize) else {
            continue;
        };
        pick.verified += 1;
        let Some((qa, qb)) = verify(candidate) else {
            continue;
        };
        pick.first_shared = pick.verified == 1;
        pick.id = Some(g);
        pick.shared = true;
        pick.init_q = Some(qa);
        pick.goal_q = Some(qb);
        break;
    }
    Selection {
        shared: predicted,
        order,
        pick,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn candidates(n: usize) -> Vec<Option<Candidate>> {
        (0..n)
            .map(|i| {
                Some(Candidate {
                    pose: Iso::identity(),
                    jaw: i as f64,
                    clear: true,
                })
            })
            .collect()
    }

    #[test]
    fn j_o_verifies_by_joint_energy_until_one_passes() {
        let (ea, eb) = ([0.5, -1.0, 0.2, -3.0], [0.0, 0.1, -0.9, 0.3]);
        // joint energies 0.5, -0.9, -0.7, -2.7: predicted shared below 0 are 1, 2, 3
        let mut asked = Vec::new();
        let s = select_predicted(Method::JO, 0, (&ea, &eb), 0.0, &candidates(4), |c| {
            asked.push(c.jaw as u32);
            (c.jaw == 2.0).then(|| (vec![1.0], vec![2.0]))
        });
        assert_eq!(s.shared, vec![1, 2, 3]);
        assert_eq!(s.order, vec![3, 1, 2]);
        assert_eq!(asked, vec![3, 1, 2]);
        assert_eq!((s.pick.id, s.pick.first), (Some(2), Some(3)));
        assert_eq!(s.pick.verified, 3);
        assert!(s.pick.shared && !s.pick.first_shared);
        assert_eq!(s.pick.goal_q, Some(vec![2.0]));
    }

    #[test]
    fn missing_candidates_are_skipped_unverified() {
        let (ea, eb) = ([-1.0, -2.0], [0.0, 0.0]);
        let mut table = candidates(2);
        table[1] = None;
        let s = select_predicted(Method::JO, 0, (&ea, &eb), 0.0, &table, |_| {
            Some((vec![], vec![]))
        });
        assert_eq!(s.order, vec![1, 0]);
        assert_eq!((s.pick.id, s.pick.verified), (Some(0), 1));
        assert!(s.pick.first_shared);
    }
}
