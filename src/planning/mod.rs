//! Motion planning for pick and place: RRT-Connect in joint space, straight-line Cartesian
//! segments, time parameterisation, and the whole task from start to retreat.
//!
//! Layout: `options` (the settings), `validity` (the one configuration and edge check all
//! planners use), `rrt`, `cartesian`, `blend` (the path blended at its corners), `toppra`
//! (time-optimal timing along it), `timeline` (a motion between stops, blended, checked and timed),
//! `timing` (the ROS-shaped trajectory), `pick_place` (the stages put together),
//! `errors`. Angles are radians, lengths metres, times seconds; poses are in the world (robot
//! base) frame unless named otherwise.

mod blend;
mod cartesian;
mod errors;
pub mod limits;
mod options;
mod pick_place;
mod rrt;
mod timeline;
mod timing;
mod toppra;
mod validity;

pub use blend::{BlendedPath, distance_to_polyline};
pub use cartesian::cartesian_line;
pub use errors::{Blocked, PlanError};
pub use limits::ResolvedLimits;
pub use options::{JointLimit, OptionsError, PlanningOptions};
pub use pick_place::{
    Load, PickPlacePlan, PickPlaceRequest, Planner, Segment, SegmentKind, Setting, plan_pick_place,
};
pub use rrt::{JointPath, RrtStats, rrt_connect};
pub use timeline::{Timing, time_path};
pub use timing::{GripperAction, GripperEvent, JointLimits, RosDuration, TrajPoint, Trajectory};
pub use toppra::{Profile, time_optimal};
pub use validity::{Validity, segments};
