//! ECS components: plain data, no behaviour.

use bevy_ecs::component::Component;
use bevy_ecs::entity::Entity;

use crate::collision::Hit;
use crate::math::Iso;
use crate::robot::Solutions;
use crate::selection::{Method, Pick};

/// A TCP pose to reach, in the world frame, with the jaw opening to hold there.
#[derive(Component, Debug, Clone, PartialEq)]
pub struct WorldGrasp {
    /// TCP pose, world frame.
    pub tcp: Iso,
    /// Jaw opening, metres.
    pub jaw: f64,
}

/// Where the object sits while this query is answered (world frame); `None`: no object.
#[derive(Component, Debug, Clone, Copy, PartialEq, Default)]
pub struct ObjectAt(pub Option<Iso>);

/// IK solutions of the entity's `WorldGrasp`, nearest to the seed configuration first.
#[derive(Component, Debug, Clone, Default, PartialEq)]
pub struct IkSolutions(pub Solutions);

/// The joint configuration chosen for the entity.
#[derive(Component, Debug, Clone, Default, PartialEq)]
pub struct RobotState {
    /// Joint values, chain order.
    pub q: Vec<f64>,
}

/// The verdict on a query, filled in stage by stage.
#[derive(Component, Debug, Clone, Copy, Default, PartialEq)]
pub enum Feasibility {
    /// Not checked yet.
    #[default]
    Pending,
    /// The gripper alone, at the target, touches the scene: no IK was tried.
    GripperBlocked {
        /// The two bodies in contact ([`crate::CollisionWorld::body_name`] names them).
        pair: Hit,
    },
    /// No IK solution inside the joint limits.
    Unreachable,
    /// Every IK solution collides; the pair is the first solution's first contact.
    InCollision {
        /// IK solutions checked.
        solutions: usize,
        /// The two bodies in contact ([`crate::CollisionWorld::body_name`] names them).
        pair: Hit,
    },
    /// A collision-free solution exists; `RobotState` holds it.
    Feasible {
        /// IK solutions found.
        solutions: usize,
        /// The free one's place among them, nearest to the seed first.
        index: usize,
    },
    /// A labelling query whose verdict has been gathered onto its pose, kept as an idle slot of
    /// the [`crate::QueryPool`] for the next pose's queries; no stage looks at it.
    Idle,
}

impl Feasibility {
    /// Whether a collision-free solution was found.
    pub fn is_feasible(&self) -> bool {
        matches!(self, Self::Feasible { .. })
    }
}

/// A human-readable name for reports.
#[derive(Component, Debug, Clone, PartialEq, Eq)]
pub struct Label(pub String);

/// A grasp candidate of G0: the TCP pose in the object frame and the jaw opening.
#[derive(Component, Debug, Clone, PartialEq)]
pub struct GraspCandidate {
    /// The grasp's index in the set.
    pub id: u32,
    /// TCP pose in the object frame.
    pub pose: Iso,
    /// Jaw opening, metres.
    pub jaw: f64,
}

/// Whether a candidate's gripper is clear of the object in the object's own frame (`None`) or
/// which of its parts touches it: a fact of the grasp, the same at every object pose. Queries of
/// a clear grasp skip the gripper-object pairs; queries of a blocked one are answered without IK.
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq)]
pub struct GraspClearance(pub Option<Hit>);

impl GraspClearance {
    /// Whether the gripper is clear of the object.
    pub fn is_clear(&self) -> bool {
        self.0.is_none()
    }
}

/// Marks a query whose grasp is known clear of the object.
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ClearGrasp;

/// An object pose in the world whose feasible grasps are wanted.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct ObjectPose(pub Iso);

/// Marks an object pose whose queries are out.
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct InFlight;

/// One (pose, grasp) feasibility question: the pose entity and the grasp id.
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq)]
pub struct QueryOf {
    /// The `ObjectPose` entity.
    pub pose: Entity,
    /// The grasp id.
    pub grasp: u32,
}

/// The answers for an object pose, indexed by grasp id: feasible or not, and the configuration
/// that reaches the grasp without collision.
#[derive(Component, Debug, Clone, Default, PartialEq)]
pub struct Labels {
    /// Whether each grasp is feasible at the pose.
    pub feasible: Vec<bool>,
    /// The collision-free configuration that reaches each feasible grasp.
    pub q: Vec<Option<Vec<f64>>>,
}

/// A pick-and-place task between two object pose entities.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct PickPlaceTask {
    /// The initial `ObjectPose` entity.
    pub init: Entity,
    /// The goal `ObjectPose` entity.
    pub goal: Entity,
    /// How the task picks its grasp.
    pub method: Method,
    /// Seed of the task's random choice.
    pub seed: u64,
}

/// Grasp ids feasible at both of the task's poses (for J^R and J^O: predicted shared).
#[derive(Component, Debug, Clone, Default, PartialEq)]
pub struct SharedGrasps(pub Vec<u32>);

/// The task's candidates in the order its method tries them: A, a shuffle of the shared grasps;
/// R, a shuffle of all; J^R, a shuffle of the predicted shared; J^O, those by joint energy.
#[derive(Component, Debug, Clone, Default, PartialEq)]
pub struct GraspOrder(pub Vec<u32>);

/// The task's chosen grasp and its two configurations (when the grasp is truly shared): the
/// method's [`Pick`], written by the select systems.
#[derive(Component, Debug, Clone, Default, PartialEq)]
pub struct SelectedGrasp(pub Pick);

// the component is the selection's `Pick` on a task entity: its fields read through
impl std::ops::Deref for SelectedGrasp {
    type Target = Pick;

    fn deref(&self) -> &Pick {
        &self.0
    }
}

/// Marks an object pose that only needs energies: its grasps are not all checked (the poses of
/// J^R and J^O tasks).
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ScoreOnly;

/// Asks the placement system for `count` object poses drawn with `seed`: it spawns them as
/// `ObjectPose` entities (with their `TablePose`) and despawns the request.
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq)]
pub struct PoseRequest {
    /// Poses to draw.
    pub count: usize,
    /// Seed of the draw.
    pub seed: u64,
}

/// How an object pose stands on the table: placement, (x, y) and yaw.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct OnTable(pub crate::geometry::poses::TablePose);

/// The energy of every grasp candidate at this object pose (grasp id order), from the energy
/// model: low energy, likely feasible.
#[derive(Component, Debug, Clone, Default, PartialEq)]
pub struct PoseEnergies(pub Vec<f32>);

/// Limits an object pose's scoring to these grasp ids: its `PoseEnergies` then holds their
/// energies, in this order, and no others (a regrasp's intermediate poses, scored only at the
/// grasps that are promising at the pose they connect to).
#[derive(Component, Debug, Clone, Default, PartialEq, Eq)]
pub struct ScoreGrasps(pub Vec<u32>);

/// Asks the planning system for a pick-and-place motion for this task, from `start` (joint
/// values, chain order).
#[derive(Component, Debug, Clone, PartialEq)]
pub struct PlanMotion {
    /// Joint values the motion starts from, chain order.
    pub start: Vec<f64>,
}

/// The planning system's answer for a task: the first grasp, in the method's order, for which a
/// whole pick and place planned (at most `PlanningOptions::max_attempts` tried).
#[derive(Component, Debug, Clone, PartialEq)]
pub struct MotionPlan {
    /// Whether a whole pick and place planned.
    pub success: bool,
    /// Grasps tried, the successful one included (the paper's N when it succeeds).
    pub attempts: u32,
    /// The grasp that planned.
    pub grasp: Option<u32>,
    /// The planned motion.
    pub trajectory: Option<crate::planning::Trajectory>,
    /// Why the last grasp tried failed (or why none could be tried).
    pub reason: Option<String>,
}
