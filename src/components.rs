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
