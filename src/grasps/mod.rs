//! Grasp candidates G0: gripper TCP poses in the object frame with a jaw width, their files, and
//! the antipodal sampler that makes them.

pub mod antipodal;
mod files;

pub use antipodal::{AntipodalOptions, AntipodalOptionsError, ConeSpec};
pub use files::GraspFileError;

use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion};

use crate::math::Iso;

/// One candidate: the TCP frame in the object frame (z the approach direction, y the jaw axis)
/// and the jaw opening in metres (contact distance plus a margin).
#[derive(Debug, Clone, PartialEq)]
pub struct Grasp {
    /// The TCP frame in the object frame.
    pub pose: Iso,
    /// The jaw opening, metres.
    pub width: f64,
}

/// An ordered candidate set; a grasp's id is its index.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GraspSet {
    /// The grasps; a grasp's id is its index here.
    pub grasps: Vec<Grasp>,
}

impl GraspSet {
    /// How many grasps the set holds.
    pub fn len(&self) -> usize {
        self.grasps.len()
    }

    /// Whether the set holds no grasp.
    pub fn is_empty(&self) -> bool {
        self.grasps.is_empty()
    }

    /// A content hash that survives a round trip through either file format: FNV-1a over every
    /// number rounded to 1e-9 (positions in metres, the rows of the `stored_rotation`, widths),
    /// in order. Files carry positions and widths bit for bit and the stored rotation's rows,
    /// from which reading gets the stored rotation again bit for bit, so the hash of a set read
    /// back is the hash of the set written.
    pub fn hash(&self) -> u64 {
        let mut h = crate::hash::Fnv1a::default();
        let mut eat = |v: f64| {
            // -0.0 and 0.0, and values that round to zero, hash alike
            h = h.bytes(((v * 1e9).round() as i64).to_le_bytes());
        };
        for g in &self.grasps {
            let t = g.pose.translation.vector;
            eat(g.width);
            t.iter().for_each(|&v| eat(v));
            let r = stored_rotation(&g.pose.rotation).to_rotation_matrix();
            r.matrix().transpose().iter().for_each(|&v| eat(v));
        }
        h.finish()
    }

    /// The hash as the 16 hex digits files and model metadata carry.
    pub fn hash_hex(&self) -> String {
        format!("{:016x}", self.hash())
    }
}

/// Rotation distance between two grasp poses (radians), counting a half turn about the approach
/// axis (the two fingers swapped) as the same grasp.
pub fn grasp_angle(a: &Iso, b: &Iso) -> f64 {
    let flip = UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), std::f64::consts::PI);
    a.rotation
        .angle_to(&b.rotation)
        .min(a.rotation.angle_to(&(b.rotation * flip)))
}

/// The share of `reference`'s grasps that have one in `ours` within `distance` (metres, TCP
/// position) and `angle` (radians, [`grasp_angle`]).
pub fn coverage(reference: &GraspSet, ours: &GraspSet, distance: f64, angle: f64) -> f64 {
    if reference.is_empty() {
        return 1.0;
    }
    let covered = reference
        .grasps
        .iter()
        .filter(|r| {
            ours.grasps.iter().any(|o| {
                (o.pose.translation.vector - r.pose.translation.vector).norm() <= distance
                    && grasp_angle(&o.pose, &r.pose) <= angle
            })
        })
        .count();
    covered as f64 / reference.len() as f64
}

/// The grid [`stored_rotation`] rounds to, 2^-45 (2.8e-14). Half a step is ten times what reading
/// a rotation back from its rows moves a scaled component (~1e-15: Shepperd's method divides by at
/// least 1 and the pivot is at least 1/2); a step is 1/35,000 of the hash's 1e-9, so rounding to
/// it seldom changes a hash from that of the unrounded rotation.
const ROTATION_GRID: f64 = 1.0 / (1u64 << 45) as f64;

/// The rotation as files carry it and [`GraspSet::hash`] reads it: `q` scaled so that its
/// largest component (the first of equals) is 1, the others rounded to multiples of
/// `ROTATION_GRID` (2^-45), back to unit length (within 5e-14 rad of `q`).
///
/// Reading the rows of the result gives a quaternion whose scaled components are within ~1e-15
/// of the same grid points, so they round to them again: `stored_rotation` of what is read is
/// bit for bit the rotation written.
pub fn stored_rotation(q: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    let c = q.coords;
    let pivot = (1..4).fold(0, |p, i| if c[i].abs() > c[p].abs() { i } else { p });
    let steps = c.map(|v| (v / c[pivot] / ROTATION_GRID).round());
    // On a tie, reading back may pick the other pivot and get -q's steps: the first non-zero
    // step (there is one: the pivot's is 1) fixes the sign. `+ 0.0` makes -0.0 0.0, so that the
    // rows come out bit for bit.
    let first = steps.iter().find(|v| **v != 0.0).copied().unwrap_or(1.0);
    let snapped = steps.map(|v| v * first.signum() * ROTATION_GRID + 0.0);
    UnitQuaternion::from_quaternion(Quaternion::from(snapped))
}

/// A rotation from a row-major 3x3 matrix, orthonormalised (files carry ~16 digits, and some
/// writers fewer). `None` when the matrix is far from a rotation.
pub fn rotation_from_rows(r: &[f64; 9]) -> Option<UnitQuaternion<f64>> {
    let m = Matrix3::from_row_slice(r);
    if !m.iter().all(|v| v.is_finite()) {
        return None;
    }
    let err = (m.transpose() * m - Matrix3::identity()).norm();
    if err > 1e-3 || m.determinant() < 0.0 {
        return None;
    }
    // Starting from the matrix's own quaternion, a rotation to ~16 digits is already the nearest
    // one and comes back to within 1e-15; from the identity, the iteration stops up to 1e-12 off.
    let guess = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m));
    let guess = UnitQuaternion::new_normalize(guess.into_inner()).to_rotation_matrix();
    Some(UnitQuaternion::from_rotation_matrix(
        &Rotation3::from_matrix_eps(&m, 1e-12, 100, guess),
    ))
}
