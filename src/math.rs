//! Pose conventions shared by every module.
//!
//! Kinematics run in `f64` with nalgebra; collision runs in parry3d's `f32` glam types. This module is
//! the one boundary where poses cross between the two, and where the CLI's 7-number pose arrays
//! (`[x, y, z, qx, qy, qz, qw]`, metres and a unit quaternion) are read and written.

use nalgebra::{Isometry3, Quaternion, Rotation3, Translation3, UnitQuaternion, Vector3};

/// A rigid transform in `f64`: rotation then translation, metres.
pub type Iso = Isometry3<f64>;

/// Why a 7-number pose array was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PoseError {
    /// The pose list does not hold 7 numbers; holds its length.
    #[error("a pose needs 7 numbers [x, y, z, qx, qy, qz, qw], got {0}")]
    Length(usize),
    /// A NaN or infinity at this 0-based index.
    #[error("pose has a non-finite number at index {0}")]
    NonFinite(usize),
    /// The quaternion [qx, qy, qz, qw] is too far from unit norm to be a rotation; holds its norm.
    #[error("pose quaternion has norm {0:.3e}, far from 1")]
    BadQuaternion(f64),
}

/// Reads `[x, y, z, qx, qy, qz, qw]`. The quaternion is normalised when its norm is within 1e-3 of 1
/// (JSON round-trips lose digits); anything further off is an error rather than a silent fix.
pub fn iso_from_array(v: &[f64]) -> Result<Iso, PoseError> {
    if v.len() != 7 {
        return Err(PoseError::Length(v.len()));
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(PoseError::NonFinite(i));
    }
    let q = Quaternion::new(v[6], v[3], v[4], v[5]);
    let n = q.norm();
    if (n - 1.0).abs() > 1e-3 {
        return Err(PoseError::BadQuaternion(n));
    }
    Ok(Iso::from_parts(
        Translation3::new(v[0], v[1], v[2]),
        UnitQuaternion::from_quaternion(q),
    ))
}

/// Whether every number of the pose is finite.
pub fn iso_is_finite(p: &Iso) -> bool {
    iso_to_array(p).iter().all(|v| v.is_finite())
}

/// Writes `[x, y, z, qx, qy, qz, qw]` with `qw >= 0`, so one rotation has one spelling.
pub fn iso_to_array(p: &Iso) -> [f64; 7] {
    let t = p.translation.vector;
    let mut q = *p.rotation.quaternion();
    if q.w < 0.0 {
        q = -q;
    }
    [t.x, t.y, t.z, q.i, q.j, q.k, q.w]
}

/// URDF's `rpy`: fixed-axis roll about x, then pitch about y, then yaw about z (R = Rz * Ry * Rx).
pub fn rotation_from_rpy(rpy: [f64; 3]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2])
}

/// A URDF `<origin xyz rpy>` as a transform.
pub fn iso_from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Iso {
    Iso::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        rotation_from_rpy(rpy),
    )
}

/// Builds a rotation from three orthonormal columns (x, y, z axes of the rotated frame).
pub fn rotation_from_columns(
    x: &Vector3<f64>,
    y: &Vector3<f64>,
    z: &Vector3<f64>,
) -> UnitQuaternion<f64> {
    let m = nalgebra::Matrix3::from_columns(&[*x, *y, *z]);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
}

/// Converts a kinematic pose to parry's `f32` pose type.
pub fn to_parry(p: &Iso) -> parry3d::math::Pose {
    let f: Isometry3<f32> = p.cast::<f32>();
    f.into()
}

/// Converts parry's (and rapier's) `f32` pose type back to a kinematic pose.
pub fn from_parry(p: &parry3d::math::Pose) -> Iso {
    let f: Isometry3<f32> = (*p).into();
    f.cast::<f64>()
}

/// Position and orientation distance between two poses: metres, and radians of the relative rotation.
pub fn pose_error(a: &Iso, b: &Iso) -> (f64, f64) {
    let dp = (a.translation.vector - b.translation.vector).norm();
    let dr = a.rotation.angle_to(&b.rotation);
    (dp, dr)
}

/// Wraps an angle into (-pi, pi].
#[cfg(test)]
pub fn wrap_pi(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut r = a % two_pi;
    if r <= -std::f64::consts::PI {
        r += two_pi;
    } else if r > std::f64::consts::PI {
        r -= two_pi;
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_round_trip() {
        let p = iso_from_xyz_rpy([0.1, -0.2, 0.3], [0.4, -0.5, 2.9]);
        let q = iso_from_array(&iso_to_array(&p)).unwrap();
        let (dp, dr) = pose_error(&p, &q);
        assert!(dp < 1e-15 && dr < 1e-12);
    }

    #[test]
    fn bad_arrays_are_refused() {
        assert_eq!(iso_from_array(&[0.0; 6]), Err(PoseError::Length(6)));
        let mut v = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
        v[2] = f64::NAN;
        assert_eq!(iso_from_array(&v), Err(PoseError::NonFinite(2)));
        assert!(matches!(
            iso_from_array(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0]),
            Err(PoseError::BadQuaternion(_))
        ));
    }

    #[test]
    fn rpy_matches_urdf_convention() {
        // roll pi/2 about x maps y to z
        let r = rotation_from_rpy([std::f64::consts::FRAC_PI_2, 0.0, 0.0]);
        let y = r * Vector3::y();
        assert!((y - Vector3::z()).norm() < 1e-12);
    }

    #[test]
    fn wrap_pi_range() {
        for a in [-10.0, -3.2, -1.0, 0.0, 3.2, 7.0] {
            let w = wrap_pi(a);
            assert!(w > -std::f64::consts::PI - 1e-12 && w <= std::f64::consts::PI);
            assert!(
                ((a - w) / std::f64::consts::TAU).fract().abs() < 1e-9
                    || ((a - w) / std::f64::consts::TAU).fract().abs() > 1.0 - 1e-9
            );
        }
    }
}
