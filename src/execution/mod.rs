//! Executing a planned pick and place in rapier3d physics, and judging where the object ends up.
//!
//! A plan is only as good as the object it puts down. Here the arm's links and the palm are
//! position-based kinematic bodies that follow the trajectory at the physics rate
//! ([`ArmRig`]); the fingers are dynamic bodies on prismatic joints whose drives close them to the
//! commanded opening with a force limit (while gripping, a little inside it, so that they press
//! with the grip force); the object is a dynamic body resting on the table at its initial pose,
//! its mass from its mesh and density, colliding as its convex decomposition (or hull). The run
//! steps through the whole trajectory (approach, grasp, lift, transfer, lower, release, retreat),
//! then lets the object settle, and [`judge`] compares its resting pose with the goal.
//!
//! [`ExecutionScene::execute`] runs one plan in a world of its own; a host with its own rapier
//! world puts an [`ArmRig`] and an [`ObjectBody`] in it and steps an [`Executor`] alongside its
//! physics.

mod executor;
mod options;
mod outcome;
mod rig;
mod scene;

pub use executor::{Executor, PlacedObject};
pub use options::{ExecutionOptions, Tolerance};
pub use outcome::{Execution, Failure, Observed, Touch, judge};
pub use rig::{ArmRig, RigError};
pub use scene::{
    ExecutionError, ExecutionFrame, ExecutionScene, ObjectBody, insert_fixed_scene, physics_world,
};
