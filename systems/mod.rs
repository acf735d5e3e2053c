//! The ECS systems: a thin layer that moves component data through the pure logic in `src/`.
//!
//! Stages run in the order of [`Stage`]. Each system gathers the entities it works on and runs
//! them in parallel with rayon; every entity's result depends on its own data alone, so the output
//! is the same for any thread count.

pub mod collision;
pub mod energy;
pub mod ik;
pub mod label;
pub mod placement;
pub mod planning;
pub mod selection;

use bevy_ecs::schedule::{IntoScheduleConfigs, Schedule, SystemSet};
use bevy_ecs::world::World;

use crate::resources::{Kinematics, Scene};

/// The stages of a feasibility query, in order.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stage {
    /// Object poses drawn on the table for each `PoseRequest`.
    Sample,
    /// Energies of every grasp at each object pose that needs them (when a model is loaded).
    Energy,
    /// A query entity for each (object pose, grasp) pair still to be answered.
    Spawn,
    /// The gripper alone at the target, against table, obstacles and object.
    Screen,
    /// IK for every target that passed the screen.
    Ik,
    /// Robot collision for each IK solution, nearest to the seed first.
    Collision,
    /// Verdicts gathered onto their object poses.
    Label,
    /// Shared grasps and the pick of each task (J^R and J^O verify theirs here).
    Select,
    /// Pick-and-place motions for the tasks that ask for one.
    Plan,
}

/// Values indexed by grasp id (`None` where no candidate has that id): the systems' lookup of
/// the `GraspCandidate` entities by id.
fn by_grasp_id<T: Clone>(items: impl Iterator<Item = (u32, T)>) -> Vec<Option<T>> {
    let mut table = Vec::new();
    for (id, v) in items {
        let i = id as usize;
        if table.len() <= i {
            table.resize(i + 1, None);
        }
        table[i] = Some(v);
    }
    table
}

/// Adds our stages and systems to a host's schedule.
pub fn add_systems(schedule: &mut Schedule) {
    schedule.configure_sets(
        (
            Stage::Sample,
            Stage::Energy,
            Stage::Spawn,
            Stage::Screen,
            Stage::Ik,
            Stage::Collision,
            Stage::Label,
            Stage::Select,
            Stage::Plan,
        )
            .chain(),
    );
    schedule.add_systems((
        placement::sample_placements.in_set(Stage::Sample),
        energy::score_energies.in_set(Stage::Energy),
        (label::clear_grasps, label::spawn_queries)
            .chain()
            .in_set(Stage::Spawn),
        collision::screen_gripper.in_set(Stage::Screen),
        ik::solve_ik.in_set(Stage::Ik),
        collision::check_robot.in_set(Stage::Collision),
        label::gather_labels.in_set(Stage::Label),
        (selection::select_grasps, selection::select_predicted).in_set(Stage::Select),
        planning::plan_motions.in_set(Stage::Plan),
    ));
}

/// Spawns one `GraspCandidate` entity per grasp of `grasps`, its id the grasp's index in the
/// set (the id every answer names).
pub fn spawn_grasps(world: &mut World, grasps: &crate::grasps::GraspSet) {
    world.spawn_batch(grasps.grasps.iter().enumerate().map(|(i, g)| {
        crate::components::GraspCandidate {
            id: i as u32,
            pose: g.pose,
            jaw: g.width,
        }
    }));
}

/// Inserts our resources into a host's world and our systems into its schedule: all an embedding
/// program needs before it spawns `GraspCandidate`, `ObjectPose` and `PickPlaceTask` entities (or
/// bare `WorldGrasp` queries) and runs the schedule.
pub fn install(world: &mut World, schedule: &mut Schedule, kinematics: Kinematics, scene: Scene) {
    world.insert_resource(kinematics);
    world.insert_resource(scene);
    world.insert_resource(crate::resources::StageTimes::default());
    add_systems(schedule);
}
