//! ECS resources: the robot, its solver and the collision scene, each wrapping the domain types
//! the systems hand to the logic in `src/`.

use bevy_ecs::resource::Resource;

use crate::collision::CollisionWorld;
use crate::feasibility::Checker;
use crate::robot::IkSolver;

/// The arm's kinematics: its solver and the configuration solutions are sorted against.
#[derive(Resource)]
pub struct Kinematics {
    /// The arm's IK solver.
    pub solver: IkSolver,
    /// Joint values (chain order) IK solutions are sorted against, nearest first.
    pub seed_config: Vec<f64>,
}

/// Robot, gripper and scene as collision shapes, with the safety margin in use.
#[derive(Resource)]
pub struct CollisionScene {
    /// Robot, gripper, table, obstacles and the object's shape.
    pub world: CollisionWorld,
    /// Shapes closer than this (metres) count as touching.
    pub margin: f64,
}

impl CollisionScene {
    /// The feasibility checks of one target in this scene with the arm's `kinematics`.
    pub fn checker<'a>(&'a self, kinematics: &'a Kinematics) -> Checker<'a> {
        Checker {
            solver: &kinematics.solver,
            seed_config: &kinematics.seed_config,
            world: &self.world,
            margin: self.margin,
        }
    }
}

/// Labelling's query entities between poses, reused instead of despawned and spawned again:
/// a method-A query of 352 candidates labels two poses, 704 queries, and spawning and
/// despawning them took a sixth of its time on one thread while the workers waited.
/// `gather_labels` marks each answered query [`crate::Feasibility::Idle`] and keeps it here
/// (up to [`QueryPool::CAP`]; beyond that it is despawned); `spawn_queries` gives idle ones
/// their next (pose, grasp) in place, and spawns only what the pool lacks. A host that wants
/// no entities kept between passes removes the resource (and despawns the idle queries): the
/// systems then spawn and despawn every query.
#[derive(Resource, Debug, Clone, Default, PartialEq)]
pub struct QueryPool {
    /// Idle queries of grasps whose gripper clears the object (they carry `ClearGrasp`).
    pub(crate) clear: Vec<bevy_ecs::entity::Entity>,
    /// Idle queries of grasps blocked by the object in its own frame.
    pub(crate) blocked: Vec<bevy_ecs::entity::Entity>,
}

impl QueryPool {
    /// Idle queries kept at most: those of 372 poses of 352 grasps, about half a kilobyte each
    /// with their IK buffers. Kept rather than freed, they lower the peak: labelling 200 poses
    /// of 352 grasps at once peaked at 93 MB with every query spawned and despawned, and at 68
    /// MB with them pooled (83 MB with a cap of 32,768).
    pub const CAP: usize = 1 << 17;

    /// Idle queries kept now.
    pub fn len(&self) -> usize {
        self.clear.len() + self.blocked.len()
    }

    /// Whether no idle query is kept.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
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
    /// The stable placements, in the order a `TablePose` names them.
    pub placements: Vec<crate::geometry::placement::Placement>,
    /// Where on the table poses are drawn.
    pub workspace: crate::geometry::poses::Workspace,
    /// How they are drawn.
    pub method: crate::geometry::poses::SampleMethod,
}

/// The trained energy network bound to the grasp set, with its thresholds.
#[derive(Resource, Debug, Clone)]
pub struct EnergyModelResource {
    /// The network with the grasp set's features.
    pub scorer: crate::learning::predict::EnergyScorer,
    /// The feasibility (h_f) and shared (h_s) thresholds.
    pub thresholds: crate::learning::model::Thresholds,
}

/// Settings of the motion planner (the planning system's).
#[derive(Resource, Debug, Clone, Default)]
pub struct Planning(pub crate::planning::PlanningOptions);
