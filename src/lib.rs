//! Which grasps of an object work at both its start and its goal pose, and the pick-and-place
//! motion that uses one.
//!
//! A grasp candidate (a gripper pose in the object frame with a jaw width) is *feasible* at an
//! object pose when the arm reaches it (IK) without collision, and *shared* when it is feasible
//! at both the initial and the goal pose. [`SharedSearch`] answers that analytically (method A)
//! or with a learnt energy model (methods J^R and J^O), and plans the pick and place.
//!
//! # Entry points
//!
//! - [`LoadedScenario`] reads a scenario file (RON) and checks it; [`Setup::build`] turns it,
//!   once, into the robot, the gripper, the object with its placements and grasp set, and the
//!   collision world.
//! - [`SharedSearch`] (from [`Setup::shared_search`]) answers shared-grasp queries and plans
//!   pick-and-place motions, one at a time or in batches.
//! - [`SharedGraspPlugin`] installs the same systems into a host program's own bevy_ecs `World`
//!   and `Schedule`; the components it works on are in [`components`].
//! - [`planning::Planner`] plans a pick and place for one grasp; [`EnergyModel`] is a trained
//!   feasibility model.
//!
//! ```
//! use sharedgrasp::{LoadedScenario, Method, Setup};
//!
//! let scenario = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/quickstart.ron");
//! let setup = Setup::build(&LoadedScenario::load(scenario.as_ref())?, &Default::default())?;
//! let mut search = setup.shared_search()?;
//! // two object poses on the table, drawn from the scenario's seed
//! let poses = setup.draw("doc", 2)?;
//! let answer = search.query(&poses[0].1, &poses[1].1, Method::A, 0)?;
//! for id in &answer.shared {
//!     let (at_start, at_goal) = &answer.configs[id];
//!     assert_eq!((at_start.len(), at_goal.len()), (6, 6));
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Layers
//!
//! Each layer imports only the ones above it in this list:
//!
//! 1. [`math`], [`hash`]: poses, FNV-1a and derived seeds.
//! 2. [`robot`] (URDF, chains, IK, SRDF, joint limits), [`geometry`] (meshes, the gripper,
//!    placements, pose sampling), [`collision`] (parry3d scenes), [`physics`] (rapier drops),
//!    [`grasps`], [`objects`].
//! 3. [`planning`] (RRT-Connect, Cartesian segments, timing), [`feasibility`] (one grasp at one
//!    pose), [`selection`] (the methods' picks; their attempt loop is the systems'),
//!    [`learning`] (the energy models), [`dataset`] (planned data).
//! 4. The ECS: [`components`], [`resources`], [`systems`]; [`shared`] and [`tasks`] drive them.
//! 5. [`scenario`] (the file's schema and its checks) and [`setup`] (what it builds).
//! 6. Applications over a set-up: [`run`] (a scenario's stages), [`experiment`] and [`report`]
//!    (the paper's tables), [`render`] and [`plots`] (pictures).
#![warn(missing_docs)]

pub mod hash;
pub mod math;
pub mod output;
pub mod progress;
#[cfg(test)]
mod test_support;
mod validate;

pub mod collision;
pub mod geometry;
pub mod grasps;
pub mod objects;
pub mod physics;
pub mod robot;

pub mod dataset;
pub mod feasibility;
pub mod learning;
mod pick_planner;
pub mod planning;
pub mod selection;

pub mod components;
pub mod resources;
pub mod shared;
#[path = "../systems/mod.rs"]
pub mod systems;
pub mod tasks;

pub mod scenario;
pub mod setup;

mod cli;
pub mod experiment;
pub mod plots;
pub mod render;
pub mod report;
pub mod run;

pub use cli::run_command_line;
pub use learning::model::EnergyModel;
pub use nalgebra;
pub use parry3d;
pub use scenario::LoadedScenario;
pub use selection::Method;
pub use setup::{Setup, SetupError};
pub use shared::{SearchError, SharedAnswer, SharedSearch, TaskAnswer, TaskSpec};
pub use systems::{SharedGraspPlugin, SharedGraspSystems, spawn_grasps};
pub use validate::FieldError;
