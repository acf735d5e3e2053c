//! Plans executed in rapier physics: planned quickstart tasks put the bottle down on its goal,
//! the same inputs give the same outcome on any number of threads, and a plan that cannot work
//! (a weak grip, a jaw that never closes, an object not where the plan thought) fails with the
//! reason named.

mod common;

use std::sync::OnceLock;

use sharedgrasp::{
    ExecutionError, ExecutionScene, Failure, GripperAction, Iso, LoadedScenario, Method, Setup,
    TaskSpec, Trajectory,
};

/// A planned task: its trajectory and the object's initial and goal poses.
type Planned = (Trajectory, Iso, Iso);

fn loaded() -> LoadedScenario {
    LoadedScenario::load(&common::repo().join("scenarios/quickstart.ron")).expect("loads")
}

/// The quickstart's set-up and six of its tasks, planned with method A.
fn quickstart() -> &'static (Setup, Vec<Planned>) {
    static ONCE: OnceLock<(Setup, Vec<Planned>)> = OnceLock::new();
    ONCE.get_or_init(|| {
        let setup = Setup::build(&loaded(), &Default::default()).expect("builds");
        let mut search = setup.shared_search().expect("grasps");
        let poses = setup.draw("test-execution", 24).expect("poses");
        let specs: Vec<TaskSpec> = (0..12)
            .map(|k| TaskSpec {
                init: poses[2 * k].1,
                goal: poses[2 * k + 1].1,
                method: Method::A,
                seed: k as u64,
            })
            .collect();
        let start = setup.seed_config.clone();
        let planned: Vec<Planned> = specs
            .iter()
            .zip(search.run_tasks(&specs, Some(&start)))
            .filter_map(|(s, a)| Some((a.ok()?.plan?.trajectory?, s.init, s.goal)))
            .take(6)
            .collect();
        assert_eq!(planned.len(), 6, "six of twelve quickstart tasks plan");
        (setup, planned)
    })
}

fn scene() -> &'static ExecutionScene {
    static ONCE: OnceLock<ExecutionScene> = OnceLock::new();
    ONCE.get_or_init(|| quickstart().0.execution_scene().expect("an object"))
}

#[test]
fn planned_tasks_put_the_object_down_on_its_goal() {
    let (_, tasks) = quickstart();
    let tol = &scene().options().tolerance;
    let mut executed = 0;
    for (t, init, goal) in tasks {
        let e = scene().execute(t, init, goal).expect("executes");
        assert!(e.simulated_s > t.duration(), "{e:?}");
        if e.executed {
            executed += 1;
            assert!(e.reason.is_none() && e.detail.is_none(), "{e:?}");
            assert!(e.position_error_m <= tol.position, "{e:?}");
            assert!(e.angle_error_deg <= tol.angle_deg, "{e:?}");
            // held firmly: it moved in the hand by millimetres at most
            assert!(e.slip_m < 0.01, "{e:?}");
        } else {
            assert!(e.reason.is_some() && e.detail.is_some(), "{e:?}");
        }
    }
    assert!(executed >= 5, "only {executed} of 6 plans executed");
}

#[test]
fn the_same_plan_gives_the_same_outcome_on_any_thread_count() {
    let (_, tasks) = quickstart();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("a pool");
        pool.install(|| {
            use rayon::prelude::*;
            tasks[..3]
                .par_iter()
                .map(|(t, i, g)| scene().execute(t, i, g).expect("executes"))
                .collect::<Vec<_>>()
        })
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(1));
}

#[test]
fn a_recorded_run_is_the_same_run_and_shows_where_the_object_went() {
    let (_, tasks) = quickstart();
    let (t, init, goal) = &tasks[0];
    let (e, frames) = scene()
        .execute_recorded(t, init, goal, 30.0)
        .expect("executes");
    assert_eq!(e, scene().execute(t, init, goal).expect("executes"));
    assert_eq!(frames[0].t, 0.0);
    assert!(frames.windows(2).all(|w| w[1].t > w[0].t));
    assert!(
        frames
            .windows(2)
            .all(|w| w[1].t - w[0].t <= 1.0 / 30.0 + 1e-9)
    );
    // through the settling: the last frame is where the outcome says the object came to rest
    let last = frames.last().unwrap();
    assert!(
        (last.t - e.simulated_s).abs() < 1e-9,
        "{} {}",
        last.t,
        e.simulated_s
    );
    let rest = sharedgrasp::iso_to_array(&last.object);
    assert!(
        rest.iter()
            .zip(e.final_pose)
            .all(|(a, b)| (a - b).abs() < 1e-9)
    );
    // it starts where it rests at its initial pose, and is carried off the table
    let (dp, _) = sharedgrasp::pose_error(&frames[0].object, init);
    assert!(dp < 3e-3, "{dp}");
    let highest = frames
        .iter()
        .map(|f| f.object.translation.z)
        .fold(f64::MIN, f64::max);
    assert!(highest > init.translation.z + 0.02, "{highest}");
    // the pads close on it while it is carried
    let carried = frames
        .iter()
        .max_by(|a, b| a.object.translation.z.total_cmp(&b.object.translation.z))
        .unwrap();
    assert!(
        carried.opening < frames[0].opening,
        "{} {}",
        carried.opening,
        frames[0].opening
    );
}

#[test]
fn a_weak_grip_loses_the_object() {
    let (_, tasks) = quickstart();
    let mut weak = loaded();
    weak.scenario.execution.grip_force = 1.0;
    weak.scenario.execution.finger_friction = 0.2;
    let weak = Setup::build(&weak, &Default::default()).expect("builds");
    let scene = weak.execution_scene().expect("an object");
    let (t, init, goal) = &tasks[0];
    let e = scene.execute(t, init, goal).expect("executes");
    assert!(!e.executed, "{e:?}");
    assert!(
        matches!(e.reason, Some(Failure::Dropped | Failure::Slipped)),
        "{e:?}"
    );
}

#[test]
fn a_jaw_that_never_closes_does_not_place_the_object() {
    let (_, tasks) = quickstart();
    let (t, init, goal) = &tasks[0];
    let mut open = t.clone();
    let wide = open.points[0].gripper;
    open.points.iter_mut().for_each(|p| p.gripper = wide);
    open.events.retain(|e| e.action == GripperAction::Open);
    let e = scene().execute(&open, init, goal).expect("executes");
    // never taken, so never slipped; whatever the open fingers did to it, it is not placed
    assert!(!e.executed, "{e:?}");
    assert_eq!(e.slip_m, 0.0);
    assert!(
        matches!(e.reason, Some(Failure::PushedByArm | Failure::OffGoal)),
        "{e:?}"
    );
}

#[test]
fn an_object_away_from_where_the_plan_put_it_is_pushed() {
    let (_, tasks) = quickstart();
    let (t, init, goal) = &tasks[0];
    // the object 4 cm along the jaw's closing axis at the grasp: a finger comes down on it
    let attach = t.events.iter().find(|e| e.action == GripperAction::Close);
    let (q, _) = t.state_at(attach.expect("a close").t);
    let tcp = quickstart().0.world.tcp_pose(&q);
    let shift = tcp.rotation * nalgebra::Vector3::y() * 0.04;
    let moved = Iso::from_parts((init.translation.vector + shift).into(), init.rotation);
    let e = scene().execute(t, &moved, goal).expect("executes");
    assert!(!e.executed, "{e:?}");
    assert_ne!(e.reason, Some(Failure::DidNotSettle), "{e:?}");
}

#[test]
fn a_trajectory_of_another_robot_or_with_bad_numbers_is_refused() {
    let (_, tasks) = quickstart();
    let (t, init, goal) = &tasks[0];
    let mut renamed = t.clone();
    renamed.joint_names[0] = "shoulder_pan_joint".into();
    let mut nan = t.clone();
    nan.points[3].positions[2] = f64::NAN;
    let mut empty = t.clone();
    empty.points.clear();
    let mut backwards = t.clone();
    backwards.points.swap(4, 5);
    for bad in [renamed, nan, empty, backwards] {
        match scene().execute(&bad, init, goal) {
            Err(ExecutionError::Trajectory(why)) => assert!(!why.is_empty()),
            other => panic!("accepted: {other:?}"),
        }
    }
}
