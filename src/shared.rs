//! The analytic shared-grasp search (the paper's method A, and R beside it) as a reusable session:
//! one ECS world holding the robot, the scene and the grasp candidates, asked pose pair after pose
//! pair.

use std::collections::BTreeMap;
use std::time::Instant;

use bevy_ecs::prelude::*;

use crate::components::{
    GraspCandidate, Labels, Method, ObjectPose, PickPlaceTask, SelectedGrasp, SharedGrasps,
};
use crate::grasps::GraspSet;
use crate::math::Iso;
use crate::resources::{Kinematics, Scene};

/// The answer for one (initial, goal) pair.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SharedAnswer {
    pub feasible_init: Vec<u32>,
    pub feasible_goal: Vec<u32>,
    pub shared: Vec<u32>,
    /// For each shared grasp, its configuration at the initial and at the goal pose.
    pub configs: BTreeMap<u32, (Vec<f64>, Vec<f64>)>,
    /// The method's pick, and whether it is truly shared.
    pub selected: Option<u32>,
    pub selected_shared: bool,
    /// Wall time of the search, milliseconds.
    pub time_ms: f64,
}

/// A world with our systems, the robot, the scene and G0, ready for pose pairs.
pub struct SharedSearch {
    world: World,
    schedule: Schedule,
}

impl SharedSearch {
    /// Builds the session; the scene's collision world must hold the object's shape.
    pub fn new(kinematics: Kinematics, scene: Scene, grasps: &GraspSet) -> Self {
        let mut world = World::new();
        let mut schedule = Schedule::default();
        crate::systems::install(&mut world, &mut schedule, kinematics, scene);
        world.spawn_batch(
            grasps
                .grasps
                .iter()
                .enumerate()
                .map(|(i, g)| GraspCandidate {
                    id: i as u32,
                    pose: g.pose,
                    jaw: g.width,
                }),
        );
        Self { world, schedule }
    }

    /// Time spent in each stage so far, and each stage's share.
    pub fn stage_times(&self) -> crate::resources::StageTimes {
        self.world
            .get_resource::<crate::resources::StageTimes>()
            .cloned()
            .unwrap_or_default()
    }

    /// Starts the stage clock afresh.
    pub fn reset_stage_times(&mut self) {
        self.world
            .insert_resource(crate::resources::StageTimes::default());
    }

    /// Labels of every grasp at each object pose (world frame), in order.
    pub fn label(&mut self, poses: &[Iso]) -> Vec<Labels> {
        let es: Vec<Entity> = poses
            .iter()
            .map(|p| self.world.spawn(ObjectPose(*p)).id())
            .collect();
        self.schedule.run(&mut self.world);
        es.into_iter()
            .map(|e| {
                let l = self.world.get::<Labels>(e).cloned().unwrap_or_default();
                self.world.despawn(e);
                l
            })
            .collect()
    }

    /// Feasible and shared grasps between object poses `init` and `goal` (world frame), and the
    /// pick of `method` (seeded by `seed`).
    pub fn query(&mut self, init: &Iso, goal: &Iso, method: Method, seed: u64) -> SharedAnswer {
        let t = Instant::now();
        let a = self.world.spawn(ObjectPose(*init)).id();
        let b = self.world.spawn(ObjectPose(*goal)).id();
        let task = self
            .world
            .spawn((
                PickPlaceTask {
                    init: a,
                    goal: b,
                    method,
                    seed,
                },
                SharedGrasps::default(),
                SelectedGrasp::default(),
            ))
            .id();
        self.schedule.run(&mut self.world);
        let time_ms = t.elapsed().as_secs_f64() * 1e3;
        let la = self.world.get::<Labels>(a).cloned().unwrap_or_default();
        let lb = self.world.get::<Labels>(b).cloned().unwrap_or_default();
        let shared = self
            .world
            .get::<SharedGrasps>(task)
            .cloned()
            .unwrap_or_default()
            .0;
        let sel = self
            .world
            .get::<SelectedGrasp>(task)
            .cloned()
            .unwrap_or_default();
        for e in [a, b, task] {
            self.world.despawn(e);
        }
        let ids = |l: &Labels| {
            (0..l.feasible.len())
                .filter(|&i| l.feasible[i])
                .map(|i| i as u32)
                .collect()
        };
        let configs = shared
            .iter()
            .filter_map(|&g| Some((g, (la.q[g as usize].clone()?, lb.q[g as usize].clone()?))))
            .collect();
        SharedAnswer {
            feasible_init: ids(&la),
            feasible_goal: ids(&lb),
            shared,
            configs,
            selected: sel.id,
            selected_shared: sel.shared,
            time_ms,
        }
    }
}
