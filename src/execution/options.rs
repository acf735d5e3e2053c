//! The scenario's `execution` section: the gripper's force, the contacts' friction, the object's
//! density and what counts as placed.

use serde::{Deserialize, Serialize};

use crate::physics::ColliderKind;
use crate::validate::{FieldError, positive_at_most, within};

/// How close to its goal the object must come to rest for the task to count as executed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Tolerance {
    /// Largest distance between the object's centre of mass at rest and at the goal, metres, in
    /// (0, 1] (default 0.01).
    pub position: f64,
    /// Largest rotation between the object's orientation at rest and at the goal, degrees, in
    /// (0, 180] (default 5).
    pub angle_deg: f64,
}

impl Default for Tolerance {
    fn default() -> Self {
        Self {
            position: 0.01,
            angle_deg: 5.0,
        }
    }
}

/// Options of a physics execution (see [`super::ExecutionScene::execute`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExecutionOptions {
    /// Largest force each finger's drive pushes with, newtons, in (0, 1000] (default 40; a
    /// Robotiq 2F-85 grips with 20 to 235 N).
    pub grip_force: f64,
    /// Coulomb friction coefficient between a finger pad and the object, in [0, 10] (default 1,
    /// rubber pads).
    pub finger_friction: f64,
    /// Friction coefficient between the object and the table or an obstacle, in [0, 10] (default
    /// 0.5).
    pub table_friction: f64,
    /// Friction coefficient between the object and the arm's links or the palm, in [0, 10]
    /// (default 0.3).
    pub arm_friction: f64,
    /// The object's density, kg/m^3, in (0, 50000]; its mass and inertia come from the mesh
    /// (default: the scenario's `object.density`).
    pub density: Option<f64>,
    /// The object's collision shape against the fingers and the table (default: parry's convex
    /// decomposition, since a hull fills a mug's handle or a bottle's shoulder where fingers
    /// close).
    pub collider: ColliderKind,
    /// Physics steps per second, in [60, 5000] (default 240).
    pub rate: f64,
    /// Simulated seconds after the trajectory ends for the object to come to rest, in (0, 60]
    /// (default 2).
    pub settle_time: f64,
    /// What counts as placed at the goal.
    pub tolerance: Tolerance,
}

impl Default for ExecutionOptions {
    fn default() -> Self {
        Self {
            grip_force: 40.0,
            finger_friction: 1.0,
            table_friction: 0.5,
            arm_friction: 0.3,
            density: None,
            collider: ColliderKind::Decomposition,
            rate: 240.0,
            settle_time: 2.0,
            tolerance: Tolerance::default(),
        }
    }
}

impl ExecutionOptions {
    /// The ranges of the fields' doc comments.
    pub fn validate(&self) -> Result<(), FieldError> {
        positive_at_most("grip_force", self.grip_force, 1000.0)?;
        for (name, mu) in [
            ("finger_friction", self.finger_friction),
            ("table_friction", self.table_friction),
            ("arm_friction", self.arm_friction),
        ] {
            within(name, mu, 0.0, 10.0)?;
        }
        if let Some(d) = self.density {
            positive_at_most("density", d, 50_000.0)?;
        }
        within("rate", self.rate, 60.0, 5000.0)?;
        positive_at_most("settle_time", self.settle_time, 60.0)?;
        positive_at_most("tolerance.position", self.tolerance.position, 1.0)?;
        positive_at_most("tolerance.angle_deg", self.tolerance.angle_deg, 180.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_name_their_field() {
        assert!(ExecutionOptions::default().validate().is_ok());
        let bad = [
            ExecutionOptions {
                grip_force: -1.0,
                ..Default::default()
            },
            ExecutionOptions {
                finger_friction: f64::NAN,
                ..Default::default()
            },
            ExecutionOptions {
                rate: 10.0,
                ..Default::default()
            },
            ExecutionOptions {
                density: Some(0.0),
                ..Default::default()
            },
            ExecutionOptions {
                tolerance: Tolerance {
                    position: 0.0,
                    angle_deg: 5.0,
                },
                ..Default::default()
            },
        ];
        let fields: Vec<String> = bad
            .iter()
            .map(|o| o.validate().unwrap_err().field)
            .collect();
        assert_eq!(
            fields,
            [
                "grip_force",
                "finger_friction",
                "rate",
                "density",
                "tolerance.position"
            ]
        );
    }
}
