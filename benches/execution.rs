//! Executing a pick and place in rapier physics on the quickstart scene: one planned bottle task,
//! played from the start configuration to the object at rest on its goal.
//!
//! Run: `cargo bench --bench execution`. Besides criterion's timing of one execution, this prints
//! (outside the timed loop) the wall time of each of 20 planned tasks on one thread, the
//! simulated seconds (trajectory, settling and the quarter second before the arm moves), and
//! the real-time factor: simulated seconds per wall second.

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

use criterion::{Criterion, criterion_group, criterion_main};
use sharedgrasp::{ExecutionScene, Iso, LoadedScenario, Method, Setup, TaskSpec, Trajectory};

/// Tasks timed in the printed figures.
const TASKS: usize = 20;

/// The scene and `TASKS` planned tasks (trajectory, initial and goal pose) of the quickstart.
fn planned() -> (ExecutionScene, Vec<(Trajectory, Iso, Iso)>) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/quickstart.ron");
    let loaded = LoadedScenario::load(&path).expect("the quickstart scenario loads");
    let setup = Setup::build(&loaded, &Default::default()).expect("the quickstart builds");
    let scene = setup
        .execution_scene()
        .expect("the quickstart has an object");
    let mut search = setup.shared_search().expect("the quickstart has grasps");
    let poses = setup.draw("bench-execution", 6 * TASKS).expect("poses");
    let specs: Vec<TaskSpec> = (0..3 * TASKS)
        .map(|k| TaskSpec {
            init: poses[2 * k].1,
            goal: poses[2 * k + 1].1,
            method: Method::A,
            seed: k as u64,
        })
        .collect();
    let start = setup.seed_config.clone();
    let tasks: Vec<_> = specs
        .iter()
        .zip(search.run_tasks(&specs, Some(&start)))
        .filter_map(|(s, a)| {
            let t = a.ok()?.plan?.trajectory?;
            Some((t, s.init, s.goal))
        })
        .take(TASKS)
        .collect();
    assert!(!tasks.is_empty(), "no quickstart task planned");
    (scene, tasks)
}

fn bench(c: &mut Criterion) {
    let (scene, tasks) = planned();
    let mut ratios = Vec::new();
    let (mut wall, mut simulated, mut executed) = (0.0, 0.0, 0);
    for (t, init, goal) in &tasks {
        let t0 = Instant::now();
        let e = scene
            .execute(t, init, goal)
            .expect("a planned trajectory executes");
        let s = t0.elapsed().as_secs_f64();
        wall += s;
        simulated += e.simulated_s;
        executed += usize::from(e.executed);
        ratios.push(e.simulated_s / s);
    }
    ratios.sort_by(f64::total_cmp);
    println!(
        "{} tasks on one thread: {:.1} ms per task, {:.2} s simulated per task, real-time factor {:.1}x overall (median {:.1}x, slowest {:.1}x); an 8 s plan would take {:.0} ms; {} executed",
        tasks.len(),
        1e3 * wall / tasks.len() as f64,
        simulated / tasks.len() as f64,
        simulated / wall,
        ratios[ratios.len() / 2],
        ratios[0],
        1e3 * 8.0 * wall / simulated,
        executed
    );
    let (t, init, goal) = &tasks[0];
    c.bench_function("execute one quickstart task", |b| {
        b.iter(|| black_box(scene.execute(t, init, goal).expect("executes")))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = bench
}
criterion_main!(benches);
