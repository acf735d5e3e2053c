//! A host simulation that owns its bevy_ecs `World` and `Schedule`, and a rapier world stepped
//! by a system of its own, adds our systems through the installer and:
//!
//! 1. spawns an object, a dynamic body in its physics resting on its table;
//! 2. asks for a shared grasp and a plan (a task entity our systems answer);
//! 3. executes the plan in its own physics (our `Executor` driving an `ArmRig` in its world, one
//!    step per schedule run);
//! 4. takes the object's pose from its physics, moves it on (a new goal) and asks again.
//!
//! Run: `cargo run --release --example host_simulation [ROUNDS]` (default 2).

use std::path::PathBuf;

use bevy_ecs::prelude::*;
use sharedgrasp::{
    Executor, Iso, LoadedScenario, Method, MotionPlan, ObjectPose, PickPlaceTask, PlacedObject,
    PlanMotion, SelectedGrasp, Setup, SharedGraspPlugin, SharedGraspSystems, SharedGrasps,
    insert_fixed_scene, judge, physics_world, spawn_grasps,
};

/// The host's physics: its rapier world and the object in it.
#[derive(Resource)]
struct Physics {
    world: sharedgrasp::rapier3d::prelude::PhysicsWorld,
    object: PlacedObject,
}

/// The plan being played, if any.
#[derive(Resource, Default)]
struct Playing(Option<Executor>);

/// The host's physics step: the arm (when a plan plays) is driven to the next instant, then the
/// world steps.
fn step_physics(mut physics: ResMut<Physics>, mut playing: ResMut<Playing>) {
    let pw = &mut physics.world;
    if let Some(ex) = &mut playing.0 {
        ex.before_step(pw);
    }
    pw.step();
    if let Some(ex) = &mut playing.0 {
        ex.after_step(pw);
    }
}

/// The object's pose in the host's physics.
fn object_pose(world: &World) -> Iso {
    let p = world.resource::<Physics>();
    sharedgrasp::from_parry(p.world.bodies[p.object.body].position())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let rounds: usize = std::env::args().nth(1).map_or(Ok(2), |n| n.parse())?;
    let scenario = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/quickstart.ron");
    let setup = Setup::build(&LoadedScenario::load(&scenario)?, &Default::default())?;
    let execution = setup.execution_scene()?;
    let opts = execution.options().clone();
    let poses = setup.draw("example/host", 2 * rounds + 1)?;

    // the host's world and schedule, with our systems installed and its own physics after them
    let mut world = World::new();
    let mut schedule = Schedule::default();
    let (kinematics, scene) = setup.ecs_resources();
    SharedGraspPlugin { kinematics, scene }.install(&mut world, &mut schedule);
    spawn_grasps(&mut world, setup.grasps()?);
    schedule.add_systems(step_physics.after(SharedGraspSystems::Plan));

    // 1. the object rests on the host's table
    let mut pw = physics_world(opts.rate, 0.2);
    insert_fixed_scene(&mut pw, &setup.world, opts.table_friction);
    let object = execution.object().insert(&mut pw, &poses[0].1);
    world.insert_resource(Physics { world: pw, object });
    world.init_resource::<Playing>();

    let dt = 1.0 / opts.rate;
    let mut draws = poses.iter().skip(1).map(|p| p.1);
    for round in 1..=rounds {
        // 2. a task from where the object is now to a new goal, with a motion from the start
        let init = object_pose(&world);
        let goal = draws.next().expect("drawn one per round");
        let a = world.spawn(ObjectPose(init)).id();
        let b = world.spawn(ObjectPose(goal)).id();
        let task = world
            .spawn((
                PickPlaceTask {
                    init: a,
                    goal: b,
                    method: Method::A,
                    seed: round as u64,
                },
                SharedGrasps::default(),
                SelectedGrasp::default(),
                sharedgrasp::GraspOrder::default(),
                PlanMotion {
                    start: setup.seed_config.clone(),
                },
            ))
            .id();
        schedule.run(&mut world);
        // as a bevy App does after each update: the removed-component messages of what was
        // despawned (tasks, poses, queries the pool has no room for) are dropped rather than
        // kept for the life of the world
        world.clear_trackers();
        let shared = world.get::<SharedGrasps>(task).map_or(0, |s| s.0.len());
        let plan = world.get::<MotionPlan>(task).cloned();
        let Some(trajectory) = plan.and_then(|p| p.trajectory) else {
            println!("round {round}: {shared} shared grasps, no plan; the object stays");
            continue;
        };
        println!(
            "round {round}: {shared} shared grasps, grasp {:?}, a {:.2} s plan",
            world.get::<SelectedGrasp>(task).and_then(|s| s.id),
            trajectory.duration()
        );

        // 3. the plan plays in the host's physics, one step per schedule run, then the object
        // settles for a second
        let steps = ((trajectory.duration() + 1.0) / dt).ceil() as usize;
        let first = &trajectory.points[0];
        let rig = {
            let mut physics = world.resource_mut::<Physics>();
            sharedgrasp::ArmRig::insert(
                &mut physics.world,
                &setup.world,
                &first.positions,
                first.gripper,
                opts.grip_force,
                opts.finger_friction,
                opts.arm_friction,
            )?
        };
        world.resource_mut::<Playing>().0 = Some(Executor::new(rig, trajectory, object, dt));
        for _ in 0..steps {
            schedule.run(&mut world);
            world.clear_trackers();
        }

        // 4. where it came to rest, by the host's physics; the arm leaves the world
        let ex = world.resource_mut::<Playing>().0.take().expect("playing");
        let seen = {
            let physics = world.resource::<Physics>();
            ex.observed(&physics.world, true, false)
        };
        ex.into_rig()
            .remove(&mut world.resource_mut::<Physics>().world);
        let verdict = judge(&seen, &goal, &opts.tolerance);
        println!(
            "round {round}: {} ({:.1} mm, {:.1} deg from the goal, slip {:.1} mm)",
            if verdict.executed { "placed" } else { "missed" },
            1e3 * verdict.position_error_m,
            verdict.angle_error_deg,
            1e3 * verdict.slip_m
        );
        world.despawn(task);
        world.despawn(a);
        world.despawn(b);
    }
    Ok(())
}
