//! sharedgrasp: which grasps of an object work at both its start and goal pose, and the
//! pick-and-place motion that uses one.
//!
//! Layout: pure logic lives in `robot` (URDF, FK, IK), `geometry` (meshes, gripper),
//! `collision` (parry3d scene queries) and `scenario` (RON run files); the ECS systems that move
//! component data through that logic live in the top-level `systems/` folder.

pub mod collision;
pub mod geometry;
pub mod hash;
pub mod math;
pub mod physics;
pub mod planning;
pub mod robot;
pub mod scenario;
pub mod setup;
#[path = "../systems/mod.rs"]
pub mod systems;

pub use nalgebra;
pub use parry3d;
pub mod components;
pub mod dataset;
pub mod experiment;
pub mod feasibility;
pub mod grasps;
pub mod learning;
pub mod objects;
pub mod output;
pub mod pick_planner;
pub mod plots;
pub mod progress;
pub mod render;
pub mod report;
pub mod resources;
pub mod run;
pub mod selection;
pub mod shared;
pub mod tasks;
pub mod validate;
