//! ECS resources: the robot, its solver and the collision scene.

use bevy_ecs::resource::Resource;

use crate::collision::CollisionWorld;
use crate::robot::IkSolver;

/// The arm's kinematics: its solver and the configuration solutions are sorted against.
#[derive(Resource)]
pub struct Kinematics {
    pub solver: IkSolver,
    pub seed_config: Vec<f64>,
}

/// Robot, gripper and scene as collision shapes, with the safety margin in use.
#[derive(Resource)]
pub struct Scene {
    pub world: CollisionWorld,
    pub margin: f64,
}

/// Time spent in each stage's system since the resource was inserted (or reset), for the
/// "where does the time go" report. Systems add to it when it is present.
#[derive(Resource, Debug, Clone, Default, PartialEq)]
pub struct StageTimes(pub std::collections::BTreeMap<&'static str, std::time::Duration>);

impl StageTimes {
    /// Adds `d` to `stage`.
    pub fn add(&mut self, stage: &'static str, d: std::time::Duration) {
        *self.0.entry(stage).or_default() += d;
    }

    /// Each stage's share of the total, in per cent.
    pub fn shares(&self) -> std::collections::BTreeMap<&'static str, f64> {
        let total: f64 = self.0.values().map(|d| d.as_secs_f64()).sum();
        self.0
            .iter()
            .map(|(k, d)| {
                (
                    *k,
                    if total > 0.0 {
                        100.0 * d.as_secs_f64() / total
                    } else {
                        0.0
                    },
                )
            })
            .collect()
    }
}

/// The object's stable placements (those that passed the drop test) and where poses are drawn.
#[derive(Resource, Debug, Clone)]
pub struct TablePlacements {
    pub placements: Vec<crate::geometry::placement::Placement>,
    pub workspace: crate::geometry::poses::Workspace,
    pub method: crate::geometry::poses::SampleMethod,
}

/// The trained energy network bound to the grasp set, with its thresholds.
#[derive(Resource, Debug, Clone)]
pub struct EnergyModelResource {
    pub scorer: crate::learning::predict::EnergyScorer,
    pub thresholds: crate::learning::model::Thresholds,
}

/// Settings of the motion planner (the planning system's).
#[derive(Resource, Debug, Clone, Default)]
pub struct Planning(pub crate::planning::PlanningOptions);
