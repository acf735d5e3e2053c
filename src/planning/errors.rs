//! Why a motion could not be planned.

use super::OptionsError;
use super::pick_place::SegmentKind;
use crate::robot::RobotError;

/// What makes a configuration unusable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Blocked {
    #[error("joint '{joint}' is at {value:.4}, outside its limits")]
    OutOfLimits { joint: String, value: f64 },
    #[error("'{a}' touches '{b}'")]
    Collision { a: String, b: String },
}

/// Every way planning can fail.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error(transparent)]
    Options(#[from] OptionsError),
    #[error("bad configuration: {0}")]
    BadConfig(String),
    #[error("the start configuration is unusable: {0}")]
    StartInvalid(Blocked),
    #[error("the goal configuration is unusable: {0}")]
    GoalInvalid(Blocked),
    #[error("no path within the time limit of {seconds} s ({iterations} iterations)")]
    TimeLimit { seconds: f64, iterations: usize },
    #[error("no path within {iterations} iterations")]
    IterationLimit { iterations: usize },
    #[error("Cartesian step {step} of {steps}: no IK solution")]
    CartesianUnreachable { step: usize, steps: usize },
    #[error(
        "Cartesian step {step} of {steps}: joint '{joint}' would jump {jump:.3} rad (bound {bound})"
    )]
    JointJump {
        step: usize,
        steps: usize,
        joint: String,
        jump: f64,
        bound: f64,
    },
    #[error("Cartesian step {step} of {steps}: the TCP strays {deviation:.4} m from the line")]
    Deviation {
        step: usize,
        steps: usize,
        deviation: f64,
    },
    #[error("Cartesian step {step} of {steps}: {blocked}")]
    CartesianBlocked {
        step: usize,
        steps: usize,
        blocked: Blocked,
    },
    #[error("the gripper touches the object at the grasp itself")]
    GraspTouchesObject,
    #[error("the goal pose is occupied: the object would overlap '{obstacle}'")]
    GoalOccupied { obstacle: String },
    #[error("the grasp at the {pose} pose is out of reach")]
    GraspUnreachable { pose: &'static str },
    #[error("the grasp at the {pose} pose is unusable: {blocked}")]
    GraspInvalid {
        pose: &'static str,
        blocked: Blocked,
    },
    #[error("{segment}: {source}")]
    Segment {
        segment: SegmentKind,
        #[source]
        source: Box<PlanError>,
    },
    #[error("{segment}: the dense re-check found a collision: {blocked}")]
    Verification {
        segment: SegmentKind,
        blocked: Blocked,
    },
}

impl From<RobotError> for PlanError {
    fn from(e: RobotError) -> Self {
        Self::BadConfig(e.to_string())
    }
}

impl PlanError {
    /// This error as the failure of one segment of a plan.
    pub fn in_segment(self, segment: SegmentKind) -> Self {
        Self::Segment {
            segment,
            source: Box::new(self),
        }
    }
}
