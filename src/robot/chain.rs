//! A serial kinematic chain: forward kinematics for every link, and the geometric Jacobian.

use nalgebra::{Matrix6xX, Unit, UnitQuaternion, Vector3};

use super::RobotError;
use crate::math::Iso;

/// How a joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum JointKind {
    /// Rotation about the axis, within limits.
    Revolute,
    /// Rotation about the axis, unlimited.
    Continuous,
    /// Translation along the axis, within limits (metres).
    Prismatic,
}

/// One movable joint of the chain.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// The URDF name.
    pub name: String,
    /// Revolute, continuous or prismatic.
    pub kind: JointKind,
    /// Transform from the previous joint's child frame (or the chain base) to this joint's frame at
    /// zero motion, with any fixed joints between them folded in.
    pub origin: Iso,
    /// Unit axis in this joint's frame.
    pub axis: Unit<Vector3<f64>>,
    /// Lower and upper limit (radians or metres); infinite for continuous joints.
    pub lower: f64,
    /// Upper limit, same units; `>= lower`.
    pub upper: f64,
    /// Velocity limit (rad/s or m/s), 0 when the file gives none.
    pub velocity: f64,
}

impl Joint {
    /// The joint's own motion at value `q`.
    #[inline]
    pub fn motion(&self, q: f64) -> Iso {
        match self.kind {
            JointKind::Prismatic => Iso::from_parts(
                (self.axis.into_inner() * q).into(),
                UnitQuaternion::identity(),
            ),
            _ => Iso::from_parts(
                nalgebra::Translation3::identity(),
                UnitQuaternion::from_axis_angle(&self.axis, q),
            ),
        }
    }

    /// Whether `q` lies within the limits (with a small tolerance for round-off).
    #[inline]
    pub fn within_limits(&self, q: f64) -> bool {
        q >= self.lower - 1e-9 && q <= self.upper + 1e-9
    }
}

/// A link that moves with the chain: which joint frame carries it, and its fixed offset from it.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainLink {
    /// The link's URDF name.
    pub name: String,
    /// Index of the movable joint whose child frame carries this link; `None` for the base.
    pub parent_joint: Option<usize>,
    /// Transform from that frame to the link frame.
    pub offset: Iso,
}

/// A serial chain from a base link to a tip link.
///
/// Frames: every pose is in the base link's frame; lengths are metres, angles radians.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// The robot's name, from the URDF's `<robot name>`.
    pub name: String,
    /// The URDF name of the link the chain starts at; the frame of every pose.
    pub base_link: String,
    /// The URDF name of the link the chain ends at (the flange).
    pub tip_link: String,
    /// The movable joints, base to tip; a configuration has one value per joint in this order.
    pub joints: Vec<Joint>,
    /// Fixed transform from the last joint's frame to the tip link.
    pub tip_offset: Iso,
    /// Every link that moves with the chain (chain links and links fixed to them).
    pub links: Vec<ChainLink>,
}

impl Chain {
    /// Number of movable joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Joint names in chain order.
    pub fn joint_names(&self) -> Vec<String> {
        self.joints.iter().map(|j| j.name.clone()).collect()
    }

    /// Index of a link by name.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Refuses a configuration of the wrong length or with non-finite values.
    pub fn check_config(&self, q: &[f64]) -> Result<(), RobotError> {
        if q.len() != self.dof() {
            return Err(RobotError::WrongDof {
                expected: self.dof(),
                got: q.len(),
            });
        }
        if let Some(index) = q.iter().position(|v| !v.is_finite()) {
            return Err(RobotError::NonFinite { index });
        }
        Ok(())
    }

    /// Whether every value lies within its joint's limits.
    pub fn within_limits(&self, q: &[f64]) -> bool {
        self.joints.iter().zip(q).all(|(j, &v)| j.within_limits(v))
    }

    /// Draws a configuration uniformly inside the joint limits into `q`; a joint without finite
    /// limits is drawn over [-pi, pi] (radians, or metres for a prismatic joint).
    pub fn random_config<R: rand::Rng + ?Sized>(&self, rng: &mut R, q: &mut [f64]) {
        for (j, v) in self.joints.iter().zip(q.iter_mut()) {
            let (lo, hi) = if j.lower.is_finite() && j.upper.is_finite() {
                (j.lower, j.upper)
            } else {
                (-std::f64::consts::PI, std::f64::consts::PI)
            };
            *v = if hi > lo {
                rng.random_range(lo..hi)
            } else {
                lo
            };
        }
    }

    /// Child frame of every joint at `q`, written into `frames` (length `dof`).
    #[inline]
    pub fn joint_frames_into(&self, q: &[f64], frames: &mut [Iso]) {
        debug_assert_eq!(q.len(), self.joints.len());
        let mut t = Iso::identity();
        for ((j, &v), f) in self.joints.iter().zip(q).zip(frames.iter_mut()) {
            t = t * j.origin * j.motion(v);
            *f = t;
        }
    }

    /// Pose of the tip link at `q`.
    pub fn tip_pose(&self, q: &[f64]) -> Iso {
        let mut t = Iso::identity();
        for (j, &v) in self.joints.iter().zip(q) {
            t = t * j.origin * j.motion(v);
        }
        t * self.tip_offset
    }

    /// Pose of every chain link at `q`, in `self.links` order.
    pub fn link_poses_into(&self, q: &[f64], frames: &mut Vec<Iso>, out: &mut Vec<Iso>) {
        frames.resize(self.dof(), Iso::identity());
        self.joint_frames_into(q, frames);
        out.clear();
        out.extend(self.links.iter().map(|l| match l.parent_joint {
            Some(i) => frames[i] * l.offset,
            None => l.offset,
        }));
    }

    /// Pose of every chain link at `q`.
    pub fn link_poses(&self, q: &[f64]) -> Vec<Iso> {
        let mut frames = Vec::new();
        let mut out = Vec::new();
        self.link_poses_into(q, &mut frames, &mut out);
        out
    }

    /// The geometric Jacobian of the tip at `q`, in the base frame: rows 0-2 the linear velocity of
    /// the tip origin, rows 3-5 the angular velocity, one column per joint.
    pub fn jacobian(&self, q: &[f64]) -> Matrix6xX<f64> {
        let mut frames = vec![Iso::identity(); self.dof()];
        self.joint_frames_into(q, &mut frames);
        let tip = frames.last().copied().unwrap_or_else(Iso::identity) * self.tip_offset;
        let mut jac = Matrix6xX::zeros(self.dof());
        self.jacobian_from_frames(&frames, &tip, |c, lin, ang| {
            jac.fixed_view_mut::<3, 1>(0, c).copy_from(&lin);
            jac.fixed_view_mut::<3, 1>(3, c).copy_from(&ang);
        });
        jac
    }

    /// Jacobian columns from joint frames already computed, handed to `column(index, linear, angular)`.
    #[inline]
    pub fn jacobian_from_frames(
        &self,
        frames: &[Iso],
        tip: &Iso,
        mut column: impl FnMut(usize, Vector3<f64>, Vector3<f64>),
    ) {
        let p = tip.translation.vector;
        for (c, (j, f)) in self.joints.iter().zip(frames).enumerate() {
            let axis = f.rotation * j.axis.into_inner();
            match j.kind {
                JointKind::Prismatic => column(c, axis, Vector3::zeros()),
                _ => column(c, axis.cross(&(p - f.translation.vector)), axis),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::iso_from_xyz_rpy;

    /// Two revolute joints about z, 1 m apart: a planar arm.
    fn planar() -> Chain {
        let j = |name: &str, x: f64| Joint {
            name: name.into(),
            kind: JointKind::Revolute,
            origin: iso_from_xyz_rpy([x, 0.0, 0.0], [0.0; 3]),
            axis: Vector3::z_axis(),
            lower: -3.0,
            upper: 3.0,
            velocity: 1.0,
        };
        Chain {
            name: "planar".into(),
            base_link: "base".into(),
            tip_link: "tip".into(),
            joints: vec![j("a", 0.0), j("b", 1.0)],
            tip_offset: iso_from_xyz_rpy([1.0, 0.0, 0.0], [0.0; 3]),
            links: vec![],
        }
    }

    #[test]
    fn planar_fk() {
        let c = planar();
        let p = c.tip_pose(&[std::f64::consts::FRAC_PI_2, -std::f64::consts::FRAC_PI_2]);
        assert!((p.translation.vector - Vector3::new(1.0, 1.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let c = planar();
        let q = [0.3, -0.7];
        let jac = c.jacobian(&q);
        let h = 1e-7;
        for i in 0..2 {
            let mut qp = q;
            qp[i] += h;
            let d = (c.tip_pose(&qp).translation.vector - c.tip_pose(&q).translation.vector) / h;
            assert!((jac.fixed_view::<3, 1>(0, i) - d).norm() < 1e-6);
        }
    }
}
