//! A batch of shared-grasp queries from Rust: build a scenario's set-up once, draw object pose
//! pairs on the table, and ask which grasps work at both poses of each pair, in one batch.
//!
//! Run: `cargo run --release --example batch_shared [SCENARIO] [PAIRS]`
//! (default: the bundled quickstart scenario, 20 pairs).

use std::path::PathBuf;

use sharedgrasp::{LoadedScenario, Method, Setup, TaskSpec};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let scenario = args.next().map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/quickstart.ron"),
        PathBuf::from,
    );
    let pairs: usize = args.next().map_or(Ok(20), |n| n.parse())?;

    // everything the scenario names is read and built here, once
    let loaded = LoadedScenario::load(&scenario)?;
    let setup = Setup::build(&loaded, &Default::default())?;
    let mut search = setup.shared_search()?;
    println!(
        "{}: {} grasp candidates, {} stable placements",
        scenario.display(),
        setup.grasps()?.len(),
        setup.placements()?.len()
    );

    // object poses standing on the table clear of obstacles, drawn from the scenario's seed
    let poses = setup.draw("example/batch", 2 * pairs)?;
    let tasks: Vec<TaskSpec> = poses
        .chunks_exact(2)
        .enumerate()
        .map(|(k, p)| TaskSpec {
            init: p[0].1,
            goal: p[1].1,
            method: Method::A,
            seed: k as u64,
        })
        .collect();

    // one schedule run answers the whole batch, every (pose, grasp) query in parallel
    let answers = search.run_tasks(&tasks, None);
    let mut with_shared = 0;
    for (k, a) in answers.iter().enumerate() {
        let a = &a.as_ref().map_err(|e| format!("pair {k}: {e}"))?.answer;
        with_shared += !a.shared.is_empty() as usize;
        println!(
            "pair {k:>3}: {:>3} feasible at the start, {:>3} at the goal, {:>3} shared, picked {:?}",
            a.feasible_init.len(),
            a.feasible_goal.len(),
            a.shared.len(),
            a.selected
        );
    }
    println!("{with_shared} of {pairs} pairs share a grasp");
    Ok(())
}
