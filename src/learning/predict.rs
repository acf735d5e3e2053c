//! Scoring grasp candidates with an energy model: per-pose energies (F, L), the joint energy of a
//! pose pair (J: one batched pass of 2N rows), and the picks J^R and J^O.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::encoding::Encoding;
use super::mlp::{GraspCache, Mlp};
use crate::grasps::GraspSet;
use crate::math::Iso;

/// An energy network bound to one grasp set, with the grasp half of its first layer cached.
#[derive(Debug, Clone)]
pub struct EnergyScorer {
    pub mlp: Mlp,
    pub encoding: Encoding,
    cache: GraspCache,
    grasps: usize,
}

/// Why a network cannot score a grasp set.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScorerError {
    #[error("the network takes {got} inputs, the encoding makes rows of {want}")]
    Width { got: usize, want: usize },
    #[error("the network's last layer has {0} outputs, an energy model has 1")]
    Outputs(usize),
}

impl EnergyScorer {
    /// Binds `mlp` to `grasps`, checking the widths against `encoding`.
    pub fn new(mlp: Mlp, encoding: Encoding, grasps: &GraspSet) -> Result<Self, ScorerError> {
        if mlp.inputs() != encoding.row_len() {
            return Err(ScorerError::Width {
                got: mlp.inputs(),
                want: encoding.row_len(),
            });
        }
        let out = mlp.layers.last().map_or(0, |l| l.outputs);
        if out != 1 {
            return Err(ScorerError::Outputs(out));
        }
        let mut rows = Vec::with_capacity(grasps.len() * (Encoding::GRASP_LEN + 1));
        for g in &grasps.grasps {
            encoding.push_grasp(&mut rows, &g.pose, g.width);
        }
        let cache = mlp.precompute_grasps(encoding.pose_len(), &rows, grasps.len());
        Ok(Self {
            mlp,
            encoding,
            cache,
            grasps: grasps.len(),
        })
    }

    /// Energies of every grasp at each (pose, placement): poses one after another.
    pub fn energies(&self, poses: &[(Iso, usize)]) -> Vec<f32> {
        let mut rows = Vec::with_capacity(poses.len() * self.encoding.pose_len());
        for (p, k) in poses {
            self.encoding.push_pose(&mut rows, p, *k);
        }
        self.mlp.energies(&self.cache, &rows, poses.len())
    }

    /// J's joint energy E(T_init) + E(T_goal) of every grasp, from one pass of 2N rows.
    pub fn joint(&self, init: (Iso, usize), goal: (Iso, usize)) -> Vec<f32> {
        let e = self.energies(&[init, goal]);
        let (a, b) = e.split_at(self.grasps);
        a.iter().zip(b).map(|(x, y)| x + y).collect()
    }
}

/// The grasps predicted shared: joint energy below `h_s`, in id order.
pub fn predicted_shared(joint: &[f32], h_s: f32) -> Vec<u32> {
    (0..joint.len())
        .filter(|&i| joint[i] < h_s)
        .map(|i| i as u32)
        .collect()
}

/// J^R: a random grasp among the predicted shared ones.
pub fn pick_random(predicted: &[u32], seed: u64) -> Option<u32> {
    (!predicted.is_empty())
        .then(|| predicted[ChaCha8Rng::seed_from_u64(seed).random_range(0..predicted.len())])
}

/// J^O's order: the predicted shared grasps by joint energy, lowest first (ties by id). The
/// first is J^O's pick; the rest are the fall-backs when a verification fails.
pub fn energy_order(joint: &[f32], predicted: &[u32]) -> Vec<u32> {
    let mut v = predicted.to_vec();
    v.sort_by(|&a, &b| {
        joint[a as usize]
            .total_cmp(&joint[b as usize])
            .then(a.cmp(&b))
    });
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grasps::Grasp;
    use crate::math::iso_from_xyz_rpy;

    fn set(n: usize) -> GraspSet {
        GraspSet {
            grasps: (0..n)
                .map(|i| Grasp {
                    pose: iso_from_xyz_rpy([0.01 * i as f64, 0.0, 0.1], [0.2 * i as f64, 0.1, 0.0]),
                    width: 0.03 + 0.001 * i as f64,
                })
                .collect(),
        }
    }

    fn scorer(n: usize) -> EnergyScorer {
        let encoding = Encoding {
            placements: 3,
            jaw_max: 0.104,
        };
        let mlp = Mlp::random(&[encoding.row_len(), 32, 32, 1], 9);
        EnergyScorer::new(mlp, encoding, &set(n)).unwrap()
    }

    #[test]
    fn batched_joint_energy_equals_pair_by_pair_scoring() {
        let s = scorer(11);
        let init = (iso_from_xyz_rpy([0.2, 0.3, 0.0], [0.0, 0.0, 1.0]), 0);
        let goal = (iso_from_xyz_rpy([-0.1, 0.5, 0.04], [1.57, 0.0, 0.2]), 2);
        let joint = s.joint(init, goal);
        let grasps = set(11);
        for (j, g) in grasps.grasps.iter().enumerate() {
            let row = |(p, k): (Iso, usize)| {
                let mut r = Vec::new();
                s.encoding.push_pose(&mut r, &p, k);
                s.encoding.push_grasp(&mut r, &g.pose, g.width);
                s.mlp.forward(&r, 1)[0]
            };
            assert!(
                (joint[j] - (row(init) + row(goal))).abs() < 1e-4,
                "grasp {j}"
            );
        }
    }

    #[test]
    fn picks_follow_the_threshold_and_the_energy_order() {
        let joint = [0.5, -1.0, 2.0, -3.0, 0.1];
        let p = predicted_shared(&joint, 0.2);
        assert_eq!(p, vec![1, 3, 4]);
        assert_eq!(energy_order(&joint, &p), vec![3, 1, 4]);
        let r = pick_random(&p, 7).unwrap();
        assert!(p.contains(&r));
        assert_eq!(pick_random(&p, 7), Some(r), "seeded");
        assert_eq!(pick_random(&[], 7), None);
    }

    #[test]
    fn a_network_of_the_wrong_width_is_refused() {
        let encoding = Encoding {
            placements: 3,
            jaw_max: 0.104,
        };
        let mlp = Mlp::random(&[encoding.row_len() + 1, 8, 1], 1);
        assert!(matches!(
            EnergyScorer::new(mlp, encoding.clone(), &set(3)),
            Err(ScorerError::Width { .. })
        ));
        let mlp = Mlp::random(&[encoding.row_len(), 8, 2], 1);
        assert!(matches!(
            EnergyScorer::new(mlp, encoding, &set(3)),
            Err(ScorerError::Outputs(2))
        ));
    }
}
