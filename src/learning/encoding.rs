//! Input encodings of the energy model E(T, g, w).
//!
//! Rotations use the continuous 6-D representation of Zhou et al. (CVPR 2019): the first two
//! columns of the rotation matrix, which, unlike a quaternion (q and -q are one rotation) or Euler
//! angles (wrap-around), is a continuous function of the rotation.
//!
//! - Pose T (object in the world): position (x, y, z) in metres, the 6-D rotation, and a one-hot
//!   of the stable placement it stands in: 9 + P numbers.
//! - Grasp g (TCP in the object frame): position in metres and the 6-D rotation: 9 numbers.
//! - Width w: the jaw opening divided by the gripper's maximum: 1 number.
//! - With `world_grasp` (our addition, on by default): the grasp's TCP pose in the world, T g,
//!   as position and 6-D rotation: 9 numbers. It is a fixed function of (T, g), so the model is
//!   still E(T, g, w); but reachability and table contact depend on the TCP's world pose, which
//!   the network would otherwise have to learn to compose from T and g.
//! - With `world_approach` too (our addition, on by default): the TCP's third axis in the world,
//!   the approach direction, 3 more numbers. The 6-D block gives it only as the cross product of
//!   its two columns; with it, the wrist centre (the TCP moved back along the approach) and the
//!   height of every gripper point above the table are linear in the row, and those decide
//!   most of what IK and the table allow.
//!
//! - With `object_pose` off (our addition, for models that span objects): no pose block. The
//!   object's rotation and placement say which face of *this* object is down, which means
//!   nothing on another object; the grasp is then seen through where it puts the gripper.
//! - With `geometry` (our addition): the object's shape around the grasp as the hand sees it, a
//!   small depth image in the TCP frame (see [`crate::GeometryPatch`]), in the grasp block.
//!
//! Row layout: pose, [world grasp [, approach]], grasp, [geometry], width. The D model (the appendix's
//! direct prediction) conditions on a pose pair: initial pose, goal pose, [world grasp at each],
//! grasp, width.

use crate::math::Iso;

/// The first two columns of the rotation, column by column.
pub fn rotation_6d(p: &Iso) -> [f64; 6] {
    let m = p.rotation.to_rotation_matrix();
    let m = m.matrix();
    [
        m[(0, 0)],
        m[(1, 0)],
        m[(2, 0)],
        m[(0, 1)],
        m[(1, 1)],
        m[(2, 1)],
    ]
}

/// Position and 6-D rotation of a pose: the 9 numbers of a grasp or world-grasp block.
pub fn pose_9d(p: &Iso) -> [f64; 9] {
    let t = p.translation.vector;
    let r = rotation_6d(p);
    [t.x, t.y, t.z, r[0], r[1], r[2], r[3], r[4], r[5]]
}

/// The third column of the rotation: a TCP's approach axis.
pub fn approach(p: &Iso) -> [f64; 3] {
    let m = p.rotation.to_rotation_matrix();
    let m = m.matrix();
    [m[(0, 2)], m[(1, 2)], m[(2, 2)]]
}

/// Sizes and scale of an encoding.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Encoding {
    /// Stable placements (the one-hot's length).
    pub placements: usize,
    /// The width that maps to 1.
    pub jaw_max: f64,
    /// Rows condition on a pose pair (the D model) rather than one pose.
    #[serde(default)]
    pub pair: bool,
    /// Rows also hold the grasp's TCP pose in the world at each pose.
    #[serde(default)]
    pub world_grasp: bool,
    /// Rows hold the grasp's pose in the object frame (the paper's encoding; off only with the
    /// world-grasp block, which then stands for it).
    #[serde(default = "yes")]
    pub object_grasp: bool,
    /// The world block also holds the TCP's approach axis (the rotation's third column). Off in
    /// models written before it existed.
    #[serde(default)]
    pub world_approach: bool,
    /// Rows hold the object's pose and placement (the paper's encoding; off only with the
    /// world-grasp block).
    #[serde(default = "yes")]
    pub object_pose: bool,
    /// Rows hold the object's shape around each grasp, a depth image in the TCP frame.
    #[serde(default)]
    pub geometry: Option<super::geometry::GeometryPatch>,
}

fn yes() -> bool {
    true
}

impl Encoding {
    /// The paper's encoding of single poses (F, J and L), without the world-grasp block.
    pub fn pose(placements: usize, jaw_max: f64) -> Self {
        Self {
            placements,
            jaw_max,
            pair: false,
            world_grasp: false,
            object_grasp: true,
            world_approach: false,
            object_pose: true,
            geometry: None,
        }
    }

    /// Length of one pose's encoding (0 without the pose block).
    pub fn pose_len(&self) -> usize {
        self.object_pose as usize * (9 + self.placements)
    }

    /// Geometry inputs per grasp (0 without them).
    pub fn geometry_len(&self) -> usize {
        self.geometry.as_ref().map_or(0, |g| g.len())
    }

    /// Poses a row conditions on: 1, or 2 for a pair model.
    pub fn slots(&self) -> usize {
        1 + self.pair as usize
    }

    /// Length of the world-grasp block of one pose (0 without it).
    pub fn world_len(&self) -> usize {
        self.world_grasp as usize * (9 + 3 * self.world_approach as usize)
    }

    /// Column where the grasp block starts.
    pub fn grasp_offset(&self) -> usize {
        self.slots() * (self.pose_len() + self.world_len())
    }

    /// Length of the grasp block: its object-frame pose (0 without it), its geometry (0 without
    /// it) and the width.
    pub fn grasp_len(&self) -> usize {
        9 * self.object_grasp as usize + self.geometry_len() + 1
    }

    /// Length of one input row.
    pub fn row_len(&self) -> usize {
        self.grasp_offset() + self.grasp_len()
    }

    /// Appends one pose's encoding (nothing without the pose block).
    pub fn push_pose(&self, out: &mut Vec<f32>, pose: &Iso, placement: usize) {
        if !self.object_pose {
            return;
        }
        let t = pose.translation.vector;
        out.extend([t.x, t.y, t.z].map(|v| v as f32));
        out.extend(rotation_6d(pose).map(|v| v as f32));
        out.extend((0..self.placements).map(|k| (k == placement) as u8 as f32));
    }

    /// Appends the world block's numbers for the TCP pose `tcp`: position and 6-D rotation, then
    /// the approach axis when the encoding has it. Rows take it at T g; the scorer takes it at g
    /// (object frame) and turns it by T (see `predict`).
    pub fn push_world_block(&self, out: &mut Vec<f32>, tcp: &Iso) {
        out.extend(pose_9d(tcp).map(|v| v as f32));
        if self.world_approach {
            out.extend(approach(tcp).map(|v| v as f32));
        }
    }

    /// Appends the grasp and width part of a row; `geometry` is the grasp's patch,
    /// [`Encoding::geometry_len`] values (empty without it).
    pub fn push_grasp(&self, out: &mut Vec<f32>, grasp: &Iso, width: f64, geometry: &[f32]) {
        debug_assert_eq!(geometry.len(), self.geometry_len());
        if self.object_grasp {
            out.extend(pose_9d(grasp).map(|v| v as f32));
        }
        out.extend(geometry);
        out.push((width / self.jaw_max) as f32);
    }

    /// Appends a whole row: `poses` (one, or two for a pair model) with their placements, then
    /// the grasp with its geometry patch (empty without it).
    pub fn push_row(
        &self,
        out: &mut Vec<f32>,
        poses: &[(Iso, usize)],
        grasp: &Iso,
        width: f64,
        geometry: &[f32],
    ) {
        debug_assert_eq!(poses.len(), self.slots());
        for (p, k) in poses {
            self.push_pose(out, p, *k);
        }
        if self.world_grasp {
            for (p, _) in poses {
                self.push_world_block(out, &(p * grasp));
            }
        }
        self.push_grasp(out, grasp, width, geometry);
    }

    /// Every candidate's geometry patch on `object` (the object's collision shape in its own
    /// frame), grasp by grasp: empty when the encoding has none, `None` when it has one and
    /// there is no object to read it from.
    pub fn patches(
        &self,
        object: Option<&crate::collision::shapes::PlacedShape>,
        grasps: &crate::grasps::GraspSet,
    ) -> Option<Vec<f32>> {
        match (&self.geometry, object) {
            (None, _) => Some(Vec::new()),
            (Some(p), Some(shape)) => Some(p.describe(shape, grasps)),
            (Some(_), None) => None,
        }
    }

    /// Candidate `j`'s patch out of `geometry` (every candidate's, grasp by grasp).
    pub fn geometry_of<'a>(&self, geometry: &'a [f32], j: usize) -> &'a [f32] {
        let k = self.geometry_len();
        &geometry[j * k..(j + 1) * k]
    }
}

/// Grasp candidates as rows read them: the set, and every candidate's geometry patch, grasp by
/// grasp (empty when the encoding has none).
#[derive(Debug, Clone, Copy)]
pub struct Candidates<'a> {
    /// The grasps.
    pub grasps: &'a crate::grasps::GraspSet,
    /// [`Encoding::geometry_len`] values per grasp, or none.
    pub geometry: &'a [f32],
}

impl<'a> From<&'a crate::grasps::GraspSet> for Candidates<'a> {
    /// Candidates without geometry patches.
    fn from(grasps: &'a crate::grasps::GraspSet) -> Self {
        Self {
            grasps,
            geometry: &[],
        }
    }
}

impl Candidates<'_> {
    /// How many candidates.
    pub fn len(&self) -> usize {
        self.grasps.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.grasps.is_empty()
    }
}

/// Which of a pose's labelled candidates its rows take.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowGrasps {
    /// Every candidate at every pose: the paper's fixed candidate set.
    All,
    /// `per_pose` candidates drawn afresh at each pose (or pair), without replacement: the
    /// labelled set then stands for a pool of grasps, and the network sees a different handful
    /// at every pose instead of the same ones over and over.
    Fresh {
        /// Candidates per pose, at most the set's size.
        per_pose: usize,
        /// Seeds the draw; pose (or pair) `i` draws from stream `i`, so the rows do not depend
        /// on how the poses are split into chunks or threads.
        seed: u64,
    },
}

impl RowGrasps {
    /// The candidates, ascending, that unit `i` (a pose, or a pair) takes out of `n`.
    pub fn columns(&self, i: usize, n: usize) -> Vec<usize> {
        match *self {
            RowGrasps::All => (0..n).collect(),
            RowGrasps::Fresh { per_pose, seed } => {
                use rand::SeedableRng;
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
                rng.set_stream(i as u64);
                let mut c = rand::seq::index::sample(&mut rng, n, per_pose.min(n)).into_vec();
                c.sort_unstable();
                c
            }
        }
    }

    /// Rows `units` units of `n` candidates make.
    fn rows(&self, units: usize, n: usize) -> usize {
        units
            * match *self {
                RowGrasps::All => n,
                RowGrasps::Fresh { per_pose, .. } => per_pose.min(n),
            }
    }
}

/// Input rows and labels of a labelled pose set: one row per (pose, picked grasp), pose-major.
/// `geometry` holds every candidate's patch when the encoding has one (see
/// [`crate::GeometryPatch`]), else nothing.
pub fn encode_set(
    set: &crate::dataset::PoseSet,
    enc: &Encoding,
    grasps: &crate::grasps::GraspSet,
    geometry: &[f32],
    poses: std::ops::Range<usize>,
    pick: RowGrasps,
) -> (Vec<f32>, Vec<bool>) {
    let n = grasps.len();
    let rows = pick.rows(poses.len(), n);
    let mut x = Vec::with_capacity(rows * enc.row_len());
    let mut y = Vec::with_capacity(rows);
    for i in poses {
        let pose = [crate::learning::fit::pose_of(set, i)];
        let mask = set.mask(i, n);
        let rows = (&mut x, &mut y);
        push_rows(
            enc,
            rows,
            &pose,
            grasps,
            geometry,
            pick.columns(i, n),
            |j| mask[j] == 1,
        );
    }
    (x, y)
}

/// Input rows and shared labels of a paired pose set (poses 2k and 2k + 1 make pair k) for the
/// pair encoding: one row per (pair, picked grasp), pair-major; `geometry` as for
/// [`encode_set`].
pub fn encode_pairs(
    set: &crate::dataset::PoseSet,
    enc: &Encoding,
    grasps: &crate::grasps::GraspSet,
    geometry: &[f32],
    pairs: std::ops::Range<usize>,
    pick: RowGrasps,
) -> (Vec<f32>, Vec<bool>) {
    assert!(enc.pair, "pair rows need the pair encoding");
    let n = grasps.len();
    let rows = pick.rows(pairs.len(), n);
    let mut x = Vec::with_capacity(rows * enc.row_len());
    let mut y = Vec::with_capacity(rows);
    for k in pairs {
        let pair = [
            crate::learning::fit::pose_of(set, 2 * k),
            crate::learning::fit::pose_of(set, 2 * k + 1),
        ];
        let shared: Vec<bool> = crate::learning::fit::shared_labels(set, k, n).collect();
        let rows = (&mut x, &mut y);
        push_rows(
            enc,
            rows,
            &pair,
            grasps,
            geometry,
            pick.columns(k, n),
            |j| shared[j],
        );
    }
    (x, y)
}

/// One condition's rows (a pose, or a pose pair) for the grasps `columns`, each labelled by
/// `label` of its grasp id.
fn push_rows(
    enc: &Encoding,
    (x, y): (&mut Vec<f32>, &mut Vec<bool>),
    condition: &[(crate::math::Iso, usize)],
    grasps: &crate::grasps::GraspSet,
    geometry: &[f32],
    columns: Vec<usize>,
    label: impl Fn(usize) -> bool,
) {
    for j in columns {
        let g = &grasps.grasps[j];
        enc.push_row(x, condition, &g.pose, g.width, enc.geometry_of(geometry, j));
        y.push(label(j));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::iso_from_xyz_rpy;

    #[test]
    fn rows_have_the_documented_layout() {
        let mut e = Encoding::pose(3, 0.1);
        e.world_grasp = true;
        let mut row = Vec::new();
        let pose = iso_from_xyz_rpy([0.1, 0.2, 0.0], [0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let grasp = iso_from_xyz_rpy([0.05, 0.0, 0.03], [0.0; 3]);
        e.push_row(&mut row, &[(pose, 1)], &grasp, 0.05, &[]);
        assert_eq!(row.len(), e.row_len());
        assert_eq!(&row[..3], &[0.1, 0.2, 0.0]);
        let r = &row[3..9];
        assert!(
            r.iter()
                .zip([0.0, 1.0, 0.0, -1.0, 0.0, 0.0])
                .all(|(a, b)| (a - b).abs() < 1e-6)
        );
        assert_eq!(&row[9..12], &[0.0, 1.0, 0.0]);
        // the world grasp: the grasp's offset turned a quarter about z
        let w = &row[12..15];
        assert!(
            (w[0] - 0.1).abs() < 1e-6 && (w[1] - 0.25).abs() < 1e-6 && (w[2] - 0.03).abs() < 1e-6
        );
        assert_eq!(&row[21..24], &[0.05, 0.0, 0.03]);
        assert_eq!(*row.last().unwrap(), 0.5);
        // with the approach axis: the TCP's z in the world follows the world block's 9 numbers
        e.world_approach = true;
        let mut longer = Vec::new();
        e.push_row(&mut longer, &[(pose, 1)], &grasp, 0.05, &[]);
        assert_eq!(longer.len(), e.row_len());
        assert_eq!(longer.len(), row.len() + 3);
        assert_eq!(&longer[..21], &row[..21]);
        assert_eq!(&longer[21..24], &[0.0, 0.0, 1.0]);
        assert_eq!(&longer[24..], &row[21..]);
    }

    #[test]
    fn fresh_grasps_differ_between_poses_and_repeat_for_a_seed() {
        let all = RowGrasps::All.columns(3, 5);
        assert_eq!(all, vec![0, 1, 2, 3, 4]);
        let fresh = RowGrasps::Fresh {
            per_pose: 4,
            seed: 11,
        };
        let picks: Vec<Vec<usize>> = (0..50).map(|i| fresh.columns(i, 100)).collect();
        for p in &picks {
            assert_eq!(p.len(), 4);
            assert!(
                p.windows(2).all(|w| w[0] < w[1]),
                "ascending, distinct: {p:?}"
            );
            assert!(p.iter().all(|&c| c < 100));
        }
        assert_eq!(
            picks[7],
            fresh.columns(7, 100),
            "the same seed gives the same draw"
        );
        let distinct: std::collections::HashSet<_> = picks.iter().collect();
        assert!(distinct.len() > 45, "poses draw their own grasps");
        // over the poses the draws cover the pool
        let covered: std::collections::HashSet<_> = picks.iter().flatten().collect();
        assert!(covered.len() > 80, "{} of 100 grasps drawn", covered.len());
        // more than the set holds: every candidate
        assert_eq!(fresh.columns(0, 3), vec![0, 1, 2]);
    }

    #[test]
    fn without_the_pose_block_rows_start_at_the_world_grasp() {
        let e = Encoding {
            world_grasp: true,
            object_pose: false,
            geometry: Some(crate::learning::geometry::GeometryPatch {
                grid: 1,
                ..Default::default()
            }),
            ..Encoding::pose(4, 0.1)
        };
        let pose = iso_from_xyz_rpy([0.1, 0.2, 0.0], [0.0; 3]);
        let grasp = iso_from_xyz_rpy([0.05, 0.0, 0.03], [0.0; 3]);
        let mut row = Vec::new();
        e.push_row(&mut row, &[(pose, 2)], &grasp, 0.05, &[0.25]);
        assert_eq!(row.len(), e.row_len());
        assert_eq!(e.grasp_offset(), 9);
        assert!((row[0] - 0.15).abs() < 1e-6 && (row[1] - 0.2).abs() < 1e-6);
        // the object-frame grasp, then the patch, then the width
        assert_eq!(&row[9..12], &[0.05, 0.0, 0.03]);
        assert_eq!(&row[row.len() - 2..], &[0.25, 0.5]);
    }

    #[test]
    fn six_d_is_continuous_where_quaternions_flip() {
        // a half turn about z reached from either side: quaternions q and -q, one 6-D code
        let a = iso_from_xyz_rpy([0.0; 3], [0.0, 0.0, std::f64::consts::PI - 1e-9]);
        let b = iso_from_xyz_rpy([0.0; 3], [0.0, 0.0, -std::f64::consts::PI + 1e-9]);
        let d: f64 = rotation_6d(&a)
            .iter()
            .zip(rotation_6d(&b))
            .map(|(x, y)| (x - y).abs())
            .sum();
        assert!(d < 1e-8);
    }
}
