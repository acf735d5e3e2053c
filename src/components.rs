//! ECS components: plain data, no behaviour.

use bevy_ecs::component::Component;

use crate::math::Iso;
use crate::robot::Solutions;

/// A TCP pose to reach, in the world frame, with the jaw opening to hold there.
#[derive(Component, Debug, Clone, PartialEq)]
pub struct WorldGrasp {
    pub tcp: Iso,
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
    pub q: Vec<f64>,
}

/// The verdict on a query, filled in stage by stage.
#[derive(Component, Debug, Clone, Default, PartialEq)]
pub enum Feasibility {
    /// Not checked yet.
    #[default]
    Pending,
    /// The gripper alone, at the target, touches the scene: no IK was tried.
    GripperBlocked { pair: (String, String) },
    /// No IK solution inside the joint limits.
    Unreachable,
    /// Every IK solution collides; the pair is the first solution's first contact.
    InCollision {
        solutions: usize,
        pair: (String, String),
    },
    /// A collision-free solution exists; `RobotState` holds it.
    Feasible { solutions: usize, index: usize },
}

impl Feasibility {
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
    pub id: u32,
    pub pose: Iso,
    pub jaw: f64,
}

/// Whether a candidate's gripper is clear of the object in the object's own frame: a fact of the
/// grasp, true at every object pose once true at one. Queries of a clear grasp skip the
/// gripper-object pairs; queries of a blocked one are answered without IK.
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq)]
pub struct GraspClearance(pub bool);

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
    pub pose: Entity,
    pub grasp: u32,
}

/// The answers for an object pose, indexed by grasp id: feasible or not, and the configuration
/// that reaches the grasp without collision.
#[derive(Component, Debug, Clone, Default, PartialEq)]
pub struct Labels {
    pub feasible: Vec<bool>,
    pub q: Vec<Option<Vec<f64>>>,
}

/// How a task picks its grasp.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Method {
    /// The paper's A: a random grasp among those feasible at both poses (every candidate checked
    /// with IK and collision at both).
    A,
    /// The paper's R: a uniformly random candidate, unchecked.
    R,
    /// J^R: a random grasp among those the energy model predicts shared, verified with IK and
    /// collision at both poses; the next random one on failure.
    JR,
    /// J^O: the predicted shared grasps by joint energy, lowest first, each verified in turn.
    JO,
}

impl Method {
    /// Whether the method scores energies instead of checking every candidate.
    pub fn predicts(self) -> bool {
        matches!(self, Self::JR | Self::JO)
    }
}

/// A pick-and-place task between two object pose entities.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct PickPlaceTask {
    pub init: Entity,
    pub goal: Entity,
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

/// The task's chosen grasp and its two configurations (when the grasp is truly shared).
///
/// For A the choice is shared by construction; R's is unchecked (`shared` says whether it is);
/// J^R and J^O verify their candidates in order and choose the first that passes.
#[derive(Component, Debug, Clone, Default, PartialEq)]
pub struct SelectedGrasp {
    pub id: Option<u32>,
    pub shared: bool,
    pub init_q: Option<Vec<f64>>,
    pub goal_q: Option<Vec<f64>>,
    /// The method's first pick, and whether it is truly shared (the paper's S_G).
    pub first: Option<u32>,
    pub first_shared: bool,
    /// Candidates verified with IK and collision before the answer (J methods).
    pub verified: u32,
}

/// Marks an object pose that only needs energies: its grasps are not all checked (the poses of
/// J^R and J^O tasks).
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ScoreOnly;

use bevy_ecs::entity::Entity;

/// Asks the placement system for `count` object poses drawn with `seed`: it spawns them as
/// `ObjectPose` entities (with their `TablePose`) and despawns the request.
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq)]
pub struct PoseRequest {
    pub count: usize,
    pub seed: u64,
}

/// How an object pose stands on the table: placement, (x, y) and yaw.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct OnTable(pub crate::geometry::poses::TablePose);

/// The energy of every grasp candidate at this object pose (grasp id order), from the energy
/// model: low energy, likely feasible.
#[derive(Component, Debug, Clone, Default, PartialEq)]
pub struct PoseEnergies(pub Vec<f32>);

/// Asks the planning system for a pick-and-place motion for this task, from `start` (joint
/// values, chain order).
#[derive(Component, Debug, Clone, PartialEq)]
pub struct PlanMotion {
    pub start: Vec<f64>,
}

/// The planning system's answer for a task: the first grasp, in the method's order, for which a
/// whole pick and place planned (at most `PlanningOptions::max_attempts` tried).
#[derive(Component, Debug, Clone, PartialEq)]
pub struct MotionPlan {
    pub success: bool,
    /// Grasps tried, the successful one included (the paper's N when it succeeds).
    pub attempts: u32,
    pub grasp: Option<u32>,
    pub trajectory: Option<crate::planning::Trajectory>,
    /// Why the last grasp tried failed (or why none could be tried).
    pub reason: Option<String>,
}
