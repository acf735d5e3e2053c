//! Planning as an ECS system: a host spawns tasks that ask for a motion; the system walks each
//! task's candidates in its method's order and records the first plan, S_M and N.

mod common;

use bevy_ecs::prelude::*;
use sharedgrasp::{
    GraspOrder, LoadedScenario, Method, MotionPlan, ObjectPose, PickPlaceTask, PlanMotion,
    SelectedGrasp, Setup, SharedGraspPlugin, SharedGrasps, TaskSpec, iso_from_xyz_rpy,
    spawn_grasps,
};

fn quickstart() -> LoadedScenario {
    LoadedScenario::load(&common::repo().join("scenarios/quickstart.ron")).unwrap()
}

fn tasks() -> Vec<TaskSpec> {
    let pose = |x: f64, y: f64, yaw: f64| iso_from_xyz_rpy([x, y, 0.0], [0.0, 0.0, yaw]);
    [
        (pose(0.2, 0.35, 0.0), pose(-0.2, 0.4, 0.8)),
        (pose(0.3, 0.3, 1.0), pose(0.0, 0.5, -0.5)),
        (pose(-0.1, 0.3, 2.0), pose(0.35, 0.45, 0.3)),
        // the goal inside the post
        (pose(0.1, 0.4, 0.0), pose(-0.35, 0.45, 0.0)),
    ]
    .into_iter()
    .enumerate()
    .map(|(k, (init, goal))| TaskSpec {
        init,
        goal,
        method: Method::A,
        seed: k as u64,
    })
    .collect()
}

#[test]
fn a_host_world_plans_its_tasks_and_records_attempts() {
    let l = quickstart();
    let setup = Setup::build(&l, &Default::default()).unwrap();
    let grasps = setup.grasps().unwrap().clone();
    let (kin, scene) = setup.ecs_resources();
    let start = kin.seed_config.clone();
    let mut world = World::new();
    let mut schedule = Schedule::default();
    SharedGraspPlugin {
        kinematics: kin,
        scene,
    }
    .install(&mut world, &mut schedule);
    spawn_grasps(&mut world, &grasps);
    let ids: Vec<Entity> = tasks()
        .iter()
        .map(|t| {
            let a = world.spawn(ObjectPose(t.init)).id();
            let b = world.spawn(ObjectPose(t.goal)).id();
            world
                .spawn((
                    PickPlaceTask {
                        init: a,
                        goal: b,
                        method: t.method,
                        seed: t.seed,
                    },
                    SharedGrasps::default(),
                    SelectedGrasp::default(),
                    GraspOrder::default(),
                    PlanMotion {
                        start: start.clone(),
                    },
                ))
                .id()
        })
        .collect();
    schedule.run(&mut world);
    for (k, e) in ids.iter().enumerate() {
        let plan = world.get::<MotionPlan>(*e).expect("every task gets a plan");
        let order = &world.get::<GraspOrder>(*e).unwrap().0;
        if k == 3 {
            assert!(!plan.success);
            assert!(plan.reason.as_deref().unwrap().contains("post"), "{plan:?}");
            continue;
        }
        assert!(plan.success, "task {k}: {:?}", plan.reason);
        // N counts the grasps tried: the plan's grasp sits at that place in the order
        let g = plan.grasp.unwrap();
        assert_eq!(order[plan.attempts as usize - 1], g, "task {k}");
        let t = plan.trajectory.as_ref().unwrap();
        assert_eq!(t.points[0].positions, start);
    }
    // a second tick leaves planned tasks alone
    let before: Vec<MotionPlan> = ids
        .iter()
        .map(|e| world.get::<MotionPlan>(*e).unwrap().clone())
        .collect();
    schedule.run(&mut world);
    for (e, b) in ids.iter().zip(&before) {
        assert_eq!(world.get::<MotionPlan>(*e).unwrap(), b);
    }
}

#[test]
fn batched_plans_do_not_depend_on_the_thread_count() {
    let l = quickstart();
    let run = |threads: usize| {
        common::on_threads(threads, || {
            let setup = Setup::build(&l, &Default::default()).unwrap();
            let mut search = setup.shared_search().unwrap();
            let start = setup.seed_config.clone();
            search
                .run_tasks(&tasks(), Some(&start))
                .into_iter()
                .map(|a| a.unwrap().plan.unwrap())
                .collect::<Vec<_>>()
        })
    };
    assert_eq!(run(1), run(2));
}
