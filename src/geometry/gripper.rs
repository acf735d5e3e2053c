//! A parametric parallel-jaw gripper: a palm box and two finger boxes opening along the TCP y axis.
//!
//! Gripper frame: origin on the mounting face, z the approach direction (palm towards fingertips),
//! y the jaw axis, x = y cross z. The TCP (the point between the fingers where a grasp is centred)
//! sits at `(0, 0, tcp_offset)`. Lengths are metres.

use nalgebra::{Translation3, Vector3};

use crate::math::Iso;

/// Dimensions of a parallel-jaw gripper.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GripperParams {
    /// Jaw opening range (distance between the inner finger faces).
    pub jaw_min: f64,
    /// The widest jaw opening, metres; `>= jaw_min`.
    pub jaw_max: f64,
    /// TCP distance from the mounting face along z.
    pub tcp_offset: f64,
    /// Palm box full size (x, y, z); it spans z in [0, palm.z].
    pub palm: [f64; 3],
    /// Finger box full size: x width, y thickness, z length.
    pub finger: [f64; 3],
    /// z of the fingertips; each finger spans [finger_tip - finger.z, finger_tip].
    pub finger_tip: f64,
    /// Collision padding added to the fingers' outside, width and length (not to the gripping face,
    /// which would then always touch a grasped object).
    #[serde(default)]
    pub padding: f64,
    /// A grasp candidate is clear of its object when the gripper, each finger this much further
    /// open than the grasp width (within the jaw range), does not touch it: the gripper reaches
    /// the pose open and then closes. 0 checks at the grasp width itself, which refuses nearly
    /// every grasp on curved, organic shapes, since a flat finger tilted up to the friction
    /// cone's angle from the surface cuts into it beside the contact.
    #[serde(default)]
    pub grasp_clearance: f64,
}

/// The named gripper models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GripperPreset {
    /// The paper's WRS gripper v3: jaw 0-0.104 m, TCP 0.16 m, fingers 0.03 x 0.01 x 0.12 m.
    Wrs,
    /// Robotiq 2F-85: stroke 0-0.085 m, grasp point 0.156 m, pads 22 x 8 mm.
    Robotiq2f85,
}

impl std::str::FromStr for GripperPreset {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "wrs" => Ok(Self::Wrs),
            "robotiq" | "robotiq2f85" | "robotiq_2f85" => Ok(Self::Robotiq2f85),
            _ => Err(format!("unknown gripper '{s}' (allowed: wrs, robotiq)")),
        }
    }
}

impl GripperPreset {
    /// The preset's dimensions.
    pub fn params(self) -> GripperParams {
        match self {
            Self::Wrs => GripperParams {
                jaw_min: 0.0,
                jaw_max: 0.104,
                tcp_offset: 0.16,
                palm: [0.06, 0.13, 0.07],
                finger: [0.03, 0.01, 0.12],
                finger_tip: 0.18,
                padding: 0.005,
                grasp_clearance: 0.0,
            },
            Self::Robotiq2f85 => GripperParams {
                jaw_min: 0.0,
                jaw_max: 0.085,
                tcp_offset: 0.156,
                palm: [0.075, 0.12, 0.12],
                finger: [0.022, 0.008, 0.06],
                finger_tip: 0.175,
                padding: 0.0,
                grasp_clearance: 0.0,
            },
        }
    }
}

/// The three collision boxes of the gripper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GripperPart {
    /// The palm box, from the mounting face to `palm.z`.
    Palm,
    /// The finger on the +y side.
    FingerLeft,
    /// The finger on the -y side.
    FingerRight,
}

impl GripperPart {
    /// The three parts, palm first.
    pub const ALL: [GripperPart; 3] = [Self::Palm, Self::FingerLeft, Self::FingerRight];

    /// The part's body name in the collision world and in collision reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::Palm => "gripper_palm",
            Self::FingerLeft => "gripper_finger_left",
            Self::FingerRight => "gripper_finger_right",
        }
    }
}

/// Why gripper parameters were refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GripperError {
    /// The parameters are out of range; the message names the field and the value.
    #[error("gripper: {0}")]
    Invalid(String),
}

/// A gripper model mounted on a flange.
#[derive(Debug, Clone, PartialEq)]
pub struct Gripper {
    /// The gripper's dimensions, in the gripper frame.
    pub params: GripperParams,
    /// Gripper frame in the flange (chain tip) frame.
    pub mount: Iso,
}

impl GripperParams {
    /// Refuses dimensions that are not finite, an empty or negative jaw range, boxes that are not
    /// positive and a negative `grasp_clearance`.
    pub fn validate(&self) -> Result<(), GripperError> {
        let p = self;
        let all = [
            p.jaw_min,
            p.jaw_max,
            p.tcp_offset,
            p.palm[0],
            p.palm[1],
            p.palm[2],
            p.finger[0],
            p.finger[1],
            p.finger[2],
            p.finger_tip,
            p.padding,
            p.grasp_clearance,
        ];
        if !all.iter().all(|v| v.is_finite()) {
            return Err(GripperError::Invalid("a dimension is not finite".into()));
        }
        if p.jaw_min < 0.0 || p.jaw_max < p.jaw_min {
            return Err(GripperError::Invalid(format!(
                "jaw range [{}, {}] is empty or negative",
                p.jaw_min, p.jaw_max
            )));
        }
        if p.palm.iter().chain(&p.finger).any(|&v| v <= 0.0) || p.padding < 0.0 {
            return Err(GripperError::Invalid("box sizes must be positive".into()));
        }
        if p.grasp_clearance < 0.0 {
            return Err(GripperError::Invalid(format!(
                "grasp_clearance must be >= 0, got {}",
                p.grasp_clearance
            )));
        }
        Ok(())
    }
}

impl Gripper {
    /// Checks the dimensions (see [`GripperParams::validate`]) and mounts the gripper.
    pub fn new(params: GripperParams, mount: Iso) -> Result<Self, GripperError> {
        params.validate()?;
        Ok(Self { params, mount })
    }

    /// TCP pose in the flange frame.
    pub fn tcp_in_flange(&self) -> Iso {
        self.mount * Translation3::new(0.0, 0.0, self.params.tcp_offset)
    }

    /// The opening a grasp of width `width` is checked clear of its object at (see
    /// [`GripperParams::grasp_clearance`]).
    pub fn clear_jaw(&self, width: f64) -> f64 {
        (width + 2.0 * self.params.grasp_clearance)
            .min(self.params.jaw_max)
            .max(width)
    }

    /// Clamps a jaw opening into the gripper's range.
    pub fn clamp_jaw(&self, w: f64) -> f64 {
        w.clamp(self.params.jaw_min, self.params.jaw_max)
    }

    /// Half extents of a part's collision box.
    pub fn half_extents(&self, part: GripperPart) -> Vector3<f64> {
        let p = &self.params;
        match part {
            GripperPart::Palm => Vector3::from(p.palm) / 2.0,
            _ => {
                Vector3::new(
                    p.finger[0] + 2.0 * p.padding,
                    p.finger[1] + p.padding,
                    p.finger[2] + 2.0 * p.padding,
                ) / 2.0
            }
        }
    }

    /// Centre of a part's box in the gripper frame at jaw opening `w`.
    pub fn part_pose(&self, part: GripperPart, w: f64) -> Iso {
        let p = &self.params;
        let w = self.clamp_jaw(w);
        let fz = p.finger_tip - p.finger[2] / 2.0;
        let fy = w / 2.0 + (p.finger[1] + p.padding) / 2.0;
        Iso::translation(
            0.0,
            match part {
                GripperPart::Palm => 0.0,
                GripperPart::FingerLeft => fy,
                GripperPart::FingerRight => -fy,
            },
            match part {
                GripperPart::Palm => p.palm[2] / 2.0,
                _ => fz,
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fingers_open_along_y_and_leave_the_jaw_free() {
        let g = Gripper::new(GripperPreset::Wrs.params(), Iso::identity()).unwrap();
        for w in [0.0, 0.05, 0.104] {
            let l = g.part_pose(GripperPart::FingerLeft, w).translation.vector;
            let he = g.half_extents(GripperPart::FingerLeft);
            // inner face of the left finger sits exactly at +w/2
            assert!((l.y - he.y - w / 2.0).abs() < 1e-12);
            let r = g.part_pose(GripperPart::FingerRight, w).translation.vector;
            assert!((r.y + he.y + w / 2.0).abs() < 1e-12);
        }
        assert!((g.tcp_in_flange().translation.vector.z - 0.16).abs() < 1e-12);
    }

    #[test]
    fn bad_params_are_refused() {
        let mut p = GripperPreset::Robotiq2f85.params();
        p.jaw_max = -1.0;
        assert!(Gripper::new(p, Iso::identity()).is_err());
    }
}
