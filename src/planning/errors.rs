//! Why a motion could not be planned.

use super::OptionsError;
use super::pick_place::SegmentKind;
use crate::robot::RobotError;

/// What makes a configuration unusable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Blocked {
    /// A joint value lies outside the joint's position limits.
    #[error("joint '{joint}' is at {value:.4}, outside its limits")]
    OutOfLimits {
        /// The joint's URDF name.
        joint: String,
        /// Its value, in radians (metres for a prismatic joint).
        value: f64,
    },
    /// Two bodies of the collision world touch (closer than the margin).
    #[error("'{a}' touches '{b}'")]
    Collision {
        /// The first body's name in the collision world (a link, the object or an obstacle).
        a: String,
        /// The second body's name.
        b: String,
    },
    /// A straight edge whose every sample is free passes so close to a body between them that
    /// the final continuous check cannot certify it (see
    /// [`crate::planning::Validity::edge_blocked_continuous`]).
    #[error("the edge passes within {floor:e} m of a body between its checked configurations")]
    Uncertified {
        /// The distance under which it gives up, metres.
        floor: f64,
    },
}

/// Every way planning can fail.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// The planning options are out of range.
    #[error(transparent)]
    Options(#[from] OptionsError),
    /// A configuration has the wrong length or a non-finite value (the robot's message).
    #[error("bad configuration: {0}")]
    BadConfig(String),
    /// The start configuration is out of limits or in collision.
    #[error("the start configuration is unusable: {0}")]
    StartInvalid(Blocked),
    /// The goal configuration is out of limits or in collision.
    #[error("the goal configuration is unusable: {0}")]
    GoalInvalid(Blocked),
    #[error("no path within the time limit of {seconds} s ({iterations} iterations)")]
    /// The sampling planner ran out of time before it joined start and goal.
    TimeLimit {
        /// The time limit, in seconds.
        seconds: f64,
        /// The iterations done until then.
        iterations: usize,
    },
    #[error("no path within {iterations} iterations")]
    /// The sampling planner used its iteration budget before it joined start and goal.
    IterationLimit {
        /// The iteration budget.
        iterations: usize,
    },
    #[error("Cartesian step {step} of {steps}: no IK solution")]
    /// A straight-line (Cartesian) step has a TCP pose that IK cannot reach.
    CartesianUnreachable {
        /// The failing step, 1-based.
        step: usize,
        /// The line's step count.
        steps: usize,
    },
    #[error(
        "Cartesian step {step} of {steps}: joint '{joint}' would jump {jump:.3} rad (bound {bound})"
    )]
    /// A Cartesian step would move one joint further than the allowed jump (an IK branch flip).
    JointJump {
        /// The failing step, 1-based.
        step: usize,
        /// The line's step count.
        steps: usize,
        /// The joint's URDF name.
        joint: String,
        /// How far it would move, in radians.
        jump: f64,
        /// The allowed jump, `max_joint_jump`, in radians.
        bound: f64,
    },
    #[error("Cartesian step {step} of {steps}: the TCP strays {deviation:.4} m from the line")]
    /// Between two Cartesian steps the TCP leaves the straight line by more than `max_deviation`.
    Deviation {
        /// The failing step, 1-based.
        step: usize,
        /// The line's step count.
        steps: usize,
        /// The TCP's distance from the line at the step's midpoint, in metres.
        deviation: f64,
    },
    #[error("Cartesian step {step} of {steps}: {blocked}")]
    /// A Cartesian step, or the motion to it, is out of limits or in collision.
    CartesianBlocked {
        /// The failing step, 1-based.
        step: usize,
        /// The line's step count.
        steps: usize,
        /// What blocks it.
        blocked: Blocked,
    },
    /// The open gripper at the grasp pose already overlaps the object.
    #[error("the gripper touches the object at the grasp itself")]
    GraspTouchesObject,
    #[error("the goal pose is occupied: the object would overlap '{obstacle}'")]
    /// The object placed at its goal pose would overlap an obstacle.
    GoalOccupied {
        /// The obstacle's name in the collision world.
        obstacle: String,
    },
    #[error("the grasp at the {pose} pose is out of reach")]
    /// IK finds no configuration for the grasp at the object's initial or goal pose.
    GraspUnreachable {
        /// Which object pose: `"initial"` or `"goal"`.
        pose: &'static str,
    },
    #[error("the grasp at the {pose} pose is unusable: {blocked}")]
    /// Every IK solution for the grasp at the initial or goal pose is out of limits or in
    /// collision.
    GraspInvalid {
        /// Which object pose: `"initial"` or `"goal"`.
        pose: &'static str,
        /// What blocks the first solution tried.
        blocked: Blocked,
    },
    #[error("{segment}: {source}")]
    /// One segment of the pick-and-place motion failed to plan.
    Segment {
        /// The segment that failed.
        segment: SegmentKind,
        /// Why it failed.
        #[source]
        source: Box<PlanError>,
    },
    #[error("{segment}: the dense re-check found a collision: {blocked}")]
    /// A planned segment collides when re-checked at the finer `verify_resolution`.
    Verification {
        /// The segment that failed the check.
        segment: SegmentKind,
        /// The collision found.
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
        match self {
            // it names its segment already
            Self::Verification { .. } => self,
            _ => Self::Segment {
                segment,
                source: Box::new(self),
            },
        }
    }
}
