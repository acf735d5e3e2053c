//! The ECS systems: a thin layer that moves component data through the logic in `src/`.
//!
//! Each system gathers the entities it works on, calls the domain functions on them in parallel
//! with rayon ([`crate::feasibility`], [`crate::selection`], `pick_planner`, ...) and
//! writes the answers back; every entity's result depends on its own data alone, so the output is
//! the same for any thread count. The systems run in the order of [`SharedGraspSystems`];
//! [`SharedGraspPlugin`] installs them, with their resources, into a host's `World` and
//! `Schedule`.

pub mod collision;
pub mod energy;
pub mod ik;
pub mod label;
pub mod placement;
pub mod planning;
pub mod selection;

use std::time::Instant;

use bevy_ecs::prelude::*;
use bevy_ecs::schedule::{IntoScheduleConfigs, Schedule, SystemSet};

use crate::resources::{CollisionScene, Kinematics, StageTimes};

/// The system sets of a shared-grasp query, one per stage, in the order they run.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SharedGraspSystems {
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

/// Our resources and systems, ready for a host's world: the part a bevy `Plugin` plays in an
/// `App`, for a host that runs a bare `World` and `Schedule`.
pub struct SharedGraspPlugin {
    /// The arm's IK solver and seed configuration.
    pub kinematics: Kinematics,
    /// The collision scene the queries are answered in.
    pub scene: CollisionScene,
}

impl SharedGraspPlugin {
    /// Inserts the resources (and an empty `StageTimes`) into `world` and the systems, in their
    /// [`SharedGraspSystems`] sets, into `schedule`: all an embedding program needs before it
    /// spawns `GraspCandidate`, `ObjectPose` and `PickPlaceTask` entities (or bare `WorldGrasp`
    /// queries) and runs the schedule. A host that runs the schedule over and over outside a
    /// bevy `App` calls `world.clear_trackers()` after each run, as the `App` does: bevy keeps
    /// a removed-component message for every component of each despawned entity (answered
    /// tasks, labelled poses, the queries the [`crate::QueryPool`] has no room for) until the
    /// trackers are cleared. Labelling's query entities stay between runs as the pool's idle
    /// slots (at most [`crate::QueryPool::CAP`]), marked [`crate::Feasibility::Idle`].
    ///
    /// ```
    /// use bevy_ecs::prelude::*;
    /// use sharedgrasp::{
    ///     LoadedScenario, Method, ObjectPose, PickPlaceTask, SelectedGrasp, Setup, SharedGrasps,
    ///     SharedGraspPlugin, spawn_grasps,
    /// };
    ///
    /// let scenario = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/bottle_57.ron");
    /// let setup = Setup::build(&LoadedScenario::load(scenario.as_ref())?, &Default::default())?;
    /// // the host's own world and schedule
    /// let (mut world, mut schedule) = (World::new(), Schedule::default());
    /// let (kinematics, scene) = setup.ecs_resources();
    /// SharedGraspPlugin { kinematics, scene }.install(&mut world, &mut schedule);
    /// spawn_grasps(&mut world, setup.grasps()?);
    /// let poses = setup.draw("host", 2)?;
    /// let init = world.spawn(ObjectPose(poses[0].1)).id();
    /// let goal = world.spawn(ObjectPose(poses[1].1)).id();
    /// let task = world
    ///     .spawn((
    ///         PickPlaceTask { init, goal, method: Method::A, seed: 0 },
    ///         SharedGrasps::default(),
    ///         SelectedGrasp::default(),
    ///     ))
    ///     .id();
    /// schedule.run(&mut world);
    /// let shared = &world.get::<SharedGrasps>(task).unwrap().0;
    /// let pick = world.get::<SelectedGrasp>(task).unwrap().id;
    /// assert_eq!(pick.is_some(), !shared.is_empty());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn install(self, world: &mut World, schedule: &mut Schedule) {
        use SharedGraspSystems as S;
        world.insert_resource(self.kinematics);
        world.insert_resource(self.scene);
        world.insert_resource(StageTimes::default());
        world.insert_resource(crate::resources::QueryPool::default());
        schedule.configure_sets(
            (
                S::Sample,
                S::Energy,
                S::Spawn,
                S::Screen,
                S::Ik,
                S::Collision,
                S::Label,
                S::Select,
                S::Plan,
            )
                .chain(),
        );
        schedule.add_systems((
            placement::sample_placements.in_set(S::Sample),
            energy::score_energies.in_set(S::Energy),
            (label::clear_grasps, label::spawn_queries)
                .chain()
                .in_set(S::Spawn),
            collision::screen_gripper.in_set(S::Screen),
            ik::solve_ik.in_set(S::Ik),
            collision::check_robot.in_set(S::Collision),
            label::gather_labels.in_set(S::Label),
            (
                selection::select_labelled_tasks,
                selection::select_predicted_tasks,
            )
                .in_set(S::Select),
            planning::plan_motions.in_set(S::Plan),
        ));
    }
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

/// Adds the time from its start to its drop to one stage of the `StageTimes` resource, when the
/// host inserted one: a system starts it first and keeps it to its end.
struct StageClock<'w> {
    stage: &'static str,
    times: Option<ResMut<'w, StageTimes>>,
    started: Instant,
}

impl<'w> StageClock<'w> {
    fn start(stage: &'static str, times: Option<ResMut<'w, StageTimes>>) -> Self {
        Self {
            stage,
            times,
            started: Instant::now(),
        }
    }
}

impl Drop for StageClock<'_> {
    fn drop(&mut self) {
        if let Some(t) = &mut self.times {
            t.add(self.stage, self.started.elapsed());
        }
    }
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
