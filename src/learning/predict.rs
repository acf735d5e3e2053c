//! Scoring grasp candidates with an energy model: per-pose energies (F, L), the joint energy of a
//! pose pair (J: one batched pass of 2N rows), and the picks J^R and J^O.

use super::encoding::{Candidates, Encoding};
use super::mlp::{Fill, Mlp, Tail, TailScratch, matmul_t};
use crate::math::Iso;

/// Rows per block of the pass. A row's energy does not depend on its block, so neither does
/// the output on the thread count.
const BLOCK: usize = 128;

/// One condition's share of the first layer, the same for all its rows: the pose blocks'
/// products (with, for the world grasp, W_p t) in `shift`, and the world block turned by each
/// slot's rotation and summed over the slots, input-major (`w x h`), in `turned`.
struct ConditionPart {
    shift: Vec<f32>,
    turned: Vec<f32>,
}

/// An energy network bound to one grasp set, with what does not change between queries
/// precomputed: the grasp block of the first layer (W_g g_j + b) for every candidate, and the
/// grasps' object-frame coordinates for the world-grasp block.
///
/// The world block of T g is linear in the grasp once T is fixed: for W = [W_p | W_c1 | W_c2]
/// over (position, rotation columns), W (T g) = (W_p R) p_g + (W_c1 R) c1_g + (W_c2 R) c2_g +
/// W_p t, and likewise for the approach column c3 when the block has it. So each query turns W
/// by its pose's rotation (a 9 x h or 12 x h product) and applies it to every grasp in one
/// n x 9 (12) by 9 (12) x h product, instead of re-encoding n rows.
#[derive(Debug, Clone)]
pub struct EnergyScorer {
    /// The network (private: the pass reads the copy laid out in `tail`).
    mlp: Mlp,
    /// How rows are encoded; its row length is the network's input width.
    pub encoding: Encoding,
    grasps: usize,
    /// n x h.
    grasp_part: Vec<f32>,
    /// n x w (w = the encoding's world block length): each grasp's position and rotation
    /// columns, object frame, in the order of the world block.
    grasp_world: Vec<f32>,
    /// The network after the first layer, laid out for the pass.
    tail: Tail,
}

/// The first layer of one block of the pass: rows `start..` of the flat (condition, grasp)
/// order, `n` grasps (of `rows`, else every grasp) per condition.
struct BlockRows<'a> {
    scorer: &'a EnergyScorer,
    parts: &'a [ConditionPart],
    rows: Option<&'a [u32]>,
    n: usize,
    start: usize,
}

impl Fill for BlockRows<'_> {
    #[inline(always)]
    fn fill(&self, first: &mut [f32]) {
        let h = self.scorer.mlp.layers[0].outputs;
        for (i, row) in first.chunks_exact_mut(h).enumerate() {
            let at = self.start + i;
            let g = self.rows.map_or(at % self.n, |r| r[at % self.n] as usize);
            self.scorer.first_layer(&self.parts[at / self.n], g, row);
        }
    }
}

/// Why a network cannot score a grasp set.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScorerError {
    /// The network's input width differs from the encoding's row length.
    #[error("the network takes {got} inputs, the encoding makes rows of {want}")]
    Width {
        /// The first layer's input width.
        got: usize,
        /// The encoding's row length.
        want: usize,
    },
    /// The last layer does not have one output; holds its count.
    #[error("the network's last layer has {0} outputs, an energy model has 1")]
    Outputs(usize),
    /// The candidates' geometry patches do not fit the encoding: it takes `want` values in all
    /// (none without a patch), `got` were given.
    #[error(
        "the model reads the object's shape around each grasp: {want} patch values were \
         needed, {got} given"
    )]
    Geometry {
        /// Values the encoding needs for these candidates.
        want: usize,
        /// Values given.
        got: usize,
    },
    /// A layer (0-based) has no inputs or no outputs.
    #[error("the network's layer {0} has width 0")]
    EmptyLayer(usize),
}

impl EnergyScorer {
    /// Binds `mlp` to `grasps` (a grasp set, or candidates with their geometry patches when
    /// the encoding has them), checking the widths against `encoding`.
    pub fn new<'a>(
        mlp: Mlp,
        encoding: Encoding,
        grasps: impl Into<Candidates<'a>>,
    ) -> Result<Self, ScorerError> {
        let cands: Candidates = grasps.into();
        let want = cands.len() * encoding.geometry_len();
        if cands.geometry.len() != want {
            return Err(ScorerError::Geometry {
                want,
                got: cands.geometry.len(),
            });
        }
        let grasps = cands.grasps;
        if mlp.inputs() != encoding.row_len() {
            return Err(ScorerError::Width {
                got: mlp.inputs(),
                want: encoding.row_len(),
            });
        }
        if let Some(k) = mlp
            .layers
            .iter()
            .position(|l| l.inputs == 0 || l.outputs == 0)
        {
            return Err(ScorerError::EmptyLayer(k));
        }
        let out = mlp.layers.last().map_or(0, |l| l.outputs);
        if out != 1 {
            return Err(ScorerError::Outputs(out));
        }
        let n = grasps.len();
        let l = &mlp.layers[0];
        let (h, off) = (l.outputs, encoding.grasp_offset());
        let gk = l.inputs - off;
        let mut rows = Vec::with_capacity(n * gk);
        let mut grasp_world = Vec::with_capacity(n * encoding.world_len());
        for (j, g) in grasps.grasps.iter().enumerate() {
            let patch = encoding.geometry_of(cands.geometry, j);
            encoding.push_grasp(&mut rows, &g.pose, g.width, patch);
            if encoding.world_grasp {
                encoding.push_world_block(&mut grasp_world, &g.pose);
            }
        }
        let wg = columns(&l.weight, l.inputs, off..l.inputs);
        let mut grasp_part = vec![0.0; n * h];
        matmul_t(&rows, n, gk, &wg, h, &mut grasp_part);
        for r in grasp_part.chunks_exact_mut(h) {
            r.iter_mut().zip(&l.bias).for_each(|(v, b)| *v += b);
        }
        Ok(Self {
            tail: Tail::new(&mlp),
            mlp,
            encoding,
            grasps: n,
            grasp_part,
            grasp_world,
        })
    }

    /// One condition's (a pose's, or a pose pair's) share of the first layer, the same for all
    /// its rows.
    fn condition_part(&self, condition: &[(Iso, usize)]) -> ConditionPart {
        let e = &self.encoding;
        let l = &self.mlp.layers[0];
        let (h, k) = (l.outputs, l.inputs);
        let wl = e.world_len();
        let mut shift = vec![0.0f32; h];
        let mut turned = vec![0.0f32; if e.world_grasp { wl * h } else { 0 }];
        let mut enc = Vec::with_capacity(e.pose_len());
        for (s, (pose, placement)) in condition.iter().enumerate() {
            enc.clear();
            e.push_pose(&mut enc, pose, *placement);
            let base = s * e.pose_len();
            for (o, v) in shift.iter_mut().enumerate() {
                let w = &l.weight[o * k + base..o * k + base + e.pose_len()];
                *v += w.iter().zip(&enc).map(|(a, b)| a * b).sum::<f32>();
            }
            if e.world_grasp {
                // the slot's world block, each 3-column group turned by R, input-major; every
                // slot sees the same object-frame grasp, so the slots' blocks add up
                let col = e.slots() * e.pose_len() + s * wl;
                let r = pose.rotation.to_rotation_matrix();
                let r = r.matrix();
                let t = pose.translation.vector;
                for o in 0..h {
                    let w = &l.weight[o * k + col..o * k + col + wl];
                    for blk in 0..wl / 3 {
                        for j in 0..3 {
                            turned[(3 * blk + j) * h + o] += (0..3)
                                .map(|i| w[3 * blk + i] as f64 * r[(i, j)])
                                .sum::<f64>()
                                as f32;
                        }
                    }
                    shift[o] += (0..3).map(|i| w[i] as f64 * t[i]).sum::<f64>() as f32;
                }
            }
        }
        ConditionPart { shift, turned }
    }

    /// Grasp `g`'s first-layer pre-activations under a condition, into `out` (h values).
    /// Inlined into the pass (see [`Fill`]).
    #[inline(always)]
    fn first_layer(&self, part: &ConditionPart, g: usize, out: &mut [f32]) {
        let h = out.len();
        out.copy_from_slice(&self.grasp_part[g * h..(g + 1) * h]);
        out.iter_mut().zip(&part.shift).for_each(|(v, s)| *v += s);
        if self.encoding.world_grasp {
            let wl = self.encoding.world_len();
            let world = &self.grasp_world[g * wl..(g + 1) * wl];
            for (c, t) in world.iter().zip(part.turned.chunks_exact(h)) {
                out.iter_mut().zip(t).for_each(|(v, t)| *v += c * t);
            }
        }
    }

    /// The energy of every row (condition after condition, grasps of `rows`, else every
    /// grasp, in order), in blocks of [`BLOCK`] rows over the thread pool: each block assembles
    /// its first layer in a buffer that stays in cache, then runs the rest of the network.
    fn score(&self, conditions: &[&[(Iso, usize)]], rows: Option<&[u32]>) -> Vec<f32> {
        use rayon::prelude::*;
        let n = rows.map_or(self.grasps, <[u32]>::len);
        let parts: Vec<ConditionPart> = conditions.iter().map(|c| self.condition_part(c)).collect();
        let mut energies = vec![0.0; conditions.len() * n];
        let block = |scratch: &mut TailScratch, (b, out): (usize, &mut [f32])| {
            let fill = BlockRows {
                scorer: self,
                parts: &parts,
                rows,
                n,
                start: b * BLOCK,
            };
            self.tail.run(&fill, scratch, out);
        };
        if energies.len() <= BLOCK {
            block(&mut TailScratch::default(), (0, &mut energies));
        } else {
            (energies.par_chunks_mut(BLOCK).enumerate()).for_each_init(TailScratch::default, block);
        }
        energies
    }

    /// Energies of the grasps `grasps` (ids into the set, each below its length) at each
    /// (pose, placement): `grasps.len()` values per pose, poses one after another. The same
    /// values as [`EnergyScorer::energies`] gives those grasps, from a pass over only their rows.
    pub fn energies_of(&self, poses: &[(Iso, usize)], grasps: &[u32]) -> Vec<f32> {
        assert!(!self.encoding.pair, "a pair model scores pose pairs");
        assert!(
            grasps.iter().all(|&g| (g as usize) < self.grasps),
            "a grasp id past the set"
        );
        let conditions: Vec<&[(Iso, usize)]> = poses.chunks(1).collect();
        self.score(&conditions, Some(grasps))
    }

    /// Energies of every grasp at each (pose, placement): poses one after another.
    pub fn energies(&self, poses: &[(Iso, usize)]) -> Vec<f32> {
        assert!(!self.encoding.pair, "a pair model scores pose pairs");
        let conditions: Vec<&[(Iso, usize)]> = poses.chunks(1).collect();
        self.score(&conditions, None)
    }

    /// J's joint energy E(T_init) + E(T_goal) of every grasp, from one pass of 2N rows.
    pub fn joint(&self, init: (Iso, usize), goal: (Iso, usize)) -> Vec<f32> {
        let e = self.energies(&[init, goal]);
        let (a, b) = e.split_at(self.grasps);
        a.iter().zip(b).map(|(x, y)| x + y).collect()
    }

    /// A pair model's (D's) energy of every grasp for one (initial, goal) pair.
    pub fn pair_energies(&self, init: (Iso, usize), goal: (Iso, usize)) -> Vec<f32> {
        assert!(self.encoding.pair, "a pose model scores single poses");
        self.score(&[&[init, goal]], None)
    }
}

/// The columns `cols` of a row-major matrix with `k` columns, as their own row-major block.
fn columns(w: &[f32], k: usize, cols: std::ops::Range<usize>) -> Vec<f32> {
    w.chunks_exact(k)
        .flat_map(|row| row[cols.clone()].iter().copied())
        .collect()
}

/// The grasps predicted shared: joint energy below `h_s`, in id order.
pub fn predicted_shared(joint: &[f32], h_s: f32) -> Vec<u32> {
    (0..joint.len())
        .filter(|&i| joint[i] < h_s)
        .map(|i| i as u32)
        .collect()
}

/// J^R: a random grasp among the predicted shared ones.
#[cfg(test)]
pub fn pick_random(predicted: &[u32], seed: u64) -> Option<u32> {
    use rand::{Rng, SeedableRng};
    (!predicted.is_empty()).then(|| {
        predicted[rand_chacha::ChaCha8Rng::seed_from_u64(seed).random_range(0..predicted.len())]
    })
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
    use crate::grasps::{Grasp, GraspSet};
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

    fn scorer(n: usize, world_grasp: bool, pair: bool) -> EnergyScorer {
        scorer_with(
            n,
            Encoding {
                world_grasp,
                pair,
                ..Encoding::pose(3, 0.104)
            },
        )
    }

    fn scorer_with(n: usize, encoding: Encoding) -> EnergyScorer {
        let mut mlp = Mlp::random(&[encoding.row_len(), 32, 32, 1], 9);
        mlp.layers[0].bias.iter_mut().for_each(|b| *b = 0.05);
        EnergyScorer::new(mlp, encoding, &set(n)).unwrap()
    }

    const INIT: ([f64; 3], [f64; 3], usize) = ([0.2, 0.3, 0.0], [0.0, 0.0, 1.0], 0);
    const GOAL: ([f64; 3], [f64; 3], usize) = ([-0.1, 0.5, 0.04], [1.57, 0.0, 0.2], 2);

    fn pose((xyz, rpy, k): ([f64; 3], [f64; 3], usize)) -> (Iso, usize) {
        (iso_from_xyz_rpy(xyz, rpy), k)
    }

    #[test]
    fn a_layer_of_width_zero_is_an_error_not_a_panic() {
        let encoding = Encoding::pose(3, 0.104);
        let mlp = Mlp::random(&[encoding.row_len(), 0, 1], 9);
        assert_eq!(
            EnergyScorer::new(mlp, encoding, &set(4)).unwrap_err(),
            ScorerError::EmptyLayer(0)
        );
    }

    #[test]
    fn batched_joint_energy_equals_pair_by_pair_scoring() {
        // 300 candidates: 600 rows, more than one parallel block; the paper's encoding, with
        // the world block (with and without its approach axis), and with the world block
        // standing for the object-frame grasp
        for (world, object, approach) in [
            (false, true, false),
            (true, true, false),
            (true, true, true),
            (true, false, true),
        ] {
            let s = scorer_with(
                300,
                Encoding {
                    world_grasp: world,
                    object_grasp: object,
                    world_approach: approach,
                    ..Encoding::pose(3, 0.104)
                },
            );
            let (init, goal) = (pose(INIT), pose(GOAL));
            let joint = s.joint(init, goal);
            for (j, g) in set(300).grasps.iter().enumerate() {
                let row = |c: (Iso, usize)| {
                    let mut r = Vec::new();
                    s.encoding.push_row(&mut r, &[c], &g.pose, g.width, &[]);
                    s.mlp.forward(&r, 1)[0]
                };
                let want = row(init) + row(goal);
                assert!(
                    (joint[j] - want).abs() < 1e-4 * want.abs().max(1.0),
                    "grasp {j} (world block {world}, object block {object}, approach {approach}): \
                     {} vs {want}",
                    joint[j]
                );
            }
        }
    }

    #[test]
    fn geometry_patches_and_no_pose_block_score_as_their_rows() {
        // a model across objects: no pose block, the world block, a 2 x 2 patch per grasp
        let n = 7;
        let encoding = Encoding {
            world_grasp: true,
            world_approach: true,
            object_grasp: false,
            object_pose: false,
            geometry: Some(crate::learning::geometry::GeometryPatch {
                grid: 2,
                ..Default::default()
            }),
            ..Encoding::pose(0, 0.104)
        };
        let grasps = set(n);
        let geometry: Vec<f32> = (0..4 * n).map(|k| (k % 5) as f32 * 0.2).collect();
        let mlp = Mlp::random(&[encoding.row_len(), 16, 1], 9);
        let bare = EnergyScorer::new(mlp.clone(), encoding.clone(), &grasps);
        assert!(matches!(
            bare,
            Err(ScorerError::Geometry { want: 28, got: 0 })
        ));
        let cands = Candidates {
            grasps: &grasps,
            geometry: &geometry,
        };
        let s = EnergyScorer::new(mlp, encoding.clone(), cands).unwrap();
        let (init, goal) = (pose(INIT), pose(GOAL));
        let joint = s.joint(init, goal);
        for (j, g) in grasps.grasps.iter().enumerate() {
            let row = |c: (Iso, usize)| {
                let mut r = Vec::new();
                let patch = encoding.geometry_of(&geometry, j);
                encoding.push_row(&mut r, &[c], &g.pose, g.width, patch);
                assert_eq!(r.len(), 12 + 4 + 1);
                s.mlp.forward(&r, 1)[0]
            };
            let want = row(init) + row(goal);
            assert!(
                (joint[j] - want).abs() < 1e-4 * want.abs().max(1.0),
                "grasp {j}: {} vs {want}",
                joint[j]
            );
        }
    }

    #[test]
    fn a_subset_of_grasps_scores_as_in_the_whole_pass() {
        for world in [false, true] {
            let s = scorer(40, world, false);
            let poses = [pose(INIT), pose(GOAL)];
            let all = s.energies(&poses);
            let rows = [7u32, 0, 39, 7, 12];
            let some = s.energies_of(&poses, &rows);
            assert_eq!(some.len(), 2 * rows.len());
            for (p, chunk) in some.chunks_exact(rows.len()).enumerate() {
                for (&g, e) in rows.iter().zip(chunk) {
                    let want = all[p * 40 + g as usize];
                    assert!(
                        (e - want).abs() < 1e-5 * want.abs().max(1.0),
                        "{e} vs {want}"
                    );
                }
            }
        }
    }

    #[test]
    fn pair_energies_equal_the_forward_pass_of_pair_rows() {
        let s = scorer(13, true, true);
        let (init, goal) = (pose(INIT), pose(GOAL));
        let e = s.pair_energies(init, goal);
        for (j, g) in set(13).grasps.iter().enumerate() {
            let mut r = Vec::new();
            s.encoding
                .push_row(&mut r, &[init, goal], &g.pose, g.width, &[]);
            let want = s.mlp.forward(&r, 1)[0];
            assert!(
                (e[j] - want).abs() < 1e-4 * want.abs().max(1.0),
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
        let encoding = Encoding::pose(3, 0.104);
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
