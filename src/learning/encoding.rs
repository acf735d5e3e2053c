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

/// Sizes and scale of an encoding.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Encoding {
    /// Stable placements (the one-hot's length).
    pub placements: usize,
    /// The width that maps to 1.
    pub jaw_max: f64,
}

impl Encoding {
    pub fn pose_len(&self) -> usize {
        9 + self.placements
    }

    pub const GRASP_LEN: usize = 9;

    /// Length of one input row: pose, grasp, width.
    pub fn row_len(&self) -> usize {
        self.pose_len() + Self::GRASP_LEN + 1
    }

    /// Appends the pose part of a row.
    pub fn push_pose(&self, out: &mut Vec<f32>, pose: &Iso, placement: usize) {
        let t = pose.translation.vector;
        out.extend([t.x, t.y, t.z].map(|v| v as f32));
        out.extend(rotation_6d(pose).map(|v| v as f32));
        out.extend((0..self.placements).map(|k| (k == placement) as u8 as f32));
    }

    /// Appends the grasp and width part of a row.
    pub fn push_grasp(&self, out: &mut Vec<f32>, grasp: &Iso, width: f64) {
        let t = grasp.translation.vector;
        out.extend([t.x, t.y, t.z].map(|v| v as f32));
        out.extend(rotation_6d(grasp).map(|v| v as f32));
        out.push((width / self.jaw_max) as f32);
    }
}

/// Input rows and labels of a labelled pose set: one row per (pose, grasp), pose-major.
pub fn encode_set(
    set: &crate::dataset::PoseSet,
    enc: &Encoding,
    grasps: &crate::grasps::GraspSet,
    poses: std::ops::Range<usize>,
) -> (Vec<f32>, Vec<bool>) {
    let n = grasps.len();
    let mut x = Vec::with_capacity(poses.len() * n * enc.row_len());
    let mut y = Vec::with_capacity(poses.len() * n);
    for i in poses {
        let pose = crate::math::iso_from_array(&set.poses[7 * i..7 * i + 7])
            .expect("dataset poses are checked on reading");
        for (j, g) in grasps.grasps.iter().enumerate() {
            enc.push_pose(&mut x, &pose, set.placement[i] as usize);
            enc.push_grasp(&mut x, &g.pose, g.width);
            y.push(set.mask(i, n)[j] == 1);
        }
    }
    (x, y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::iso_from_xyz_rpy;

    #[test]
    fn rows_have_the_documented_layout() {
        let e = Encoding {
            placements: 3,
            jaw_max: 0.1,
        };
        let mut row = Vec::new();
        e.push_pose(
            &mut row,
            &iso_from_xyz_rpy([0.1, 0.2, 0.0], [0.0, 0.0, 0.0]),
            1,
        );
        e.push_grasp(
            &mut row,
            &iso_from_xyz_rpy([0.0, 0.0, 0.05], [0.0; 3]),
            0.05,
        );
        assert_eq!(row.len(), e.row_len());
        assert_eq!(&row[..3], &[0.1, 0.2, 0.0]);
        assert_eq!(&row[3..9], &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
        assert_eq!(&row[9..12], &[0.0, 1.0, 0.0]);
        assert_eq!(*row.last().unwrap(), 0.5);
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
