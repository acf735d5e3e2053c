//! The figures of `sharedgrasp bench`, measured in one process on the same inputs, so that methods
//! compare as ratios on a noisy machine.

use std::path::Path;

use crate::cli::Method;
use crate::execution::{Execution, ExecutionScene};
use crate::math::Iso;
use crate::planning::Trajectory;
use crate::setup::{Setup, SetupError};
use crate::shared::TaskSpec;

/// Method A against J^O on the same pose pairs.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SharedBench {
    pub candidates: usize,
    pub pairs: usize,
    /// Mean time of A to its answer, milliseconds.
    pub a_ms: f64,
    /// Mean time of J^O to a verified answer, milliseconds.
    pub j_ms: f64,
    pub j_over_a: f64,
    /// Median times and their ratio: a stall of the machine during a few queries (another job
    /// taking the core) moves the means, not these.
    pub a_median_ms: f64,
    pub j_median_ms: f64,
    pub j_over_a_median: f64,
    /// Median time of the energy pass inside J^O's (the one batched forward pass of 2N rows;
    /// the rest is the ECS schedule, the pick and its verification), milliseconds.
    pub j_pass_median_ms: f64,
    /// J^O's first pick truly shared, of the pairs A found a shared grasp for (the paper's S_G).
    pub j_first_shared: f64,
    /// Candidates J^O verified per answer, on average.
    pub j_verified: f64,
    /// Pairs with a shared grasp (A) and pairs J^O answered.
    pub a_answered: usize,
    pub j_answered: usize,
    pub threads: usize,
}

/// The poses `pairs` pairs need; a count past `usize` asks for more than any draw gives, which
/// [`crate::dataset::draw`] refuses with its limit.
fn pose_count(pairs: usize) -> usize {
    pairs.saturating_mul(2)
}

/// `tasks` pose pairs of `setup` drawn from `stream` among its placements, each with its task
/// seed (the stream's seed and the task's index).
fn draw_tasks(
    setup: &Setup,
    stream: &str,
    tasks: usize,
) -> Result<Vec<(Iso, Iso, u64)>, SetupError> {
    let poses = setup.draw(stream, pose_count(tasks))?;
    let seed = crate::hash::stage_seed(setup.loaded.scenario.seed, stream);
    Ok((0..tasks)
        .map(|k| (poses[2 * k].1, poses[2 * k + 1].1, seed ^ k as u64))
        .collect())
}

/// The drawn tasks, each for `method`.
fn specs(drawn: &[(Iso, Iso, u64)], method: Method) -> Vec<TaskSpec> {
    drawn
        .iter()
        .map(|&(init, goal, seed)| TaskSpec {
            init,
            goal,
            method,
            seed,
        })
        .collect()
}

/// Draws `pairs` pose pairs of `setup` (stream `bench/shared`) and times A and J^O on each, J^O
/// with the feasibility model in `model`.
pub fn shared(setup: &Setup, model: &Path, pairs: usize) -> Result<SharedBench, SetupError> {
    let mut search = setup.shared_search_with_model(model)?;
    let poses = setup.draw("bench/shared", pose_count(pairs))?;
    let bad = |e: crate::shared::SearchError| setup.invalid("bench", e.to_string());
    let (first, second) = (&poses[0].1, &poses[1.min(poses.len() - 1)].1);
    // warm both paths (allocations, caches) before timing
    for m in [Method::A, Method::JO] {
        search.query(first, second, m, 0).map_err(bad)?;
    }
    let (mut a_ms, mut j_ms, mut verified) = (Vec::new(), Vec::new(), 0u64);
    let mut pass_ms = Vec::new();
    let (mut a_answered, mut j_answered, mut first_ok) = (0, 0, 0);
    for k in 0..pairs {
        let (init, goal) = (&poses[2 * k].1, &poses[2 * k + 1].1);
        let a = search.query(init, goal, Method::A, k as u64).map_err(bad)?;
        search.reset_stage_times();
        let j = search
            .query(init, goal, Method::JO, k as u64)
            .map_err(bad)?;
        let pass = search.stage_times().0.get("energy").copied();
        pass_ms.push(pass.unwrap_or_default().as_secs_f64() * 1e3);
        a_ms.push(a.time_ms);
        j_ms.push(j.time_ms);
        verified += j.verified as u64;
        j_answered += j.selected.is_some() as usize;
        if !a.shared.is_empty() {
            a_answered += 1;
            first_ok += j.first_shared as usize;
        }
    }
    let n = pairs.max(1) as f64;
    let (a_mean, j_mean) = (a_ms.iter().sum::<f64>() / n, j_ms.iter().sum::<f64>() / n);
    let (a_median, j_median) = (median(&mut a_ms), median(&mut j_ms));
    Ok(SharedBench {
        candidates: search.candidates(),
        pairs,
        a_ms: a_mean,
        j_ms: j_mean,
        j_over_a: j_mean / a_mean.max(1e-12),
        a_median_ms: a_median,
        j_median_ms: j_median,
        j_over_a_median: j_median / a_median.max(1e-12),
        j_pass_median_ms: median(&mut pass_ms),
        j_first_shared: first_ok as f64 / a_answered.max(1) as f64,
        j_verified: verified as f64 / n,
        a_answered,
        j_answered,
        threads: rayon::current_num_threads(),
    })
}

/// The middle value (the mean of the two middle ones for an even count; 0 for none).
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => 0.0,
        n if n % 2 == 1 => v[n / 2],
        n => (v[n / 2 - 1] + v[n / 2]) / 2.0,
    }
}

/// Pick-and-place planning success of each method over the same tasks.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PlanBench {
    pub candidates: usize,
    pub tasks: usize,
    /// Tasks whose poses share at least one grasp (by A's labels).
    pub possible: usize,
    pub methods: Vec<MethodPlanning>,
    pub threads: usize,
}

/// One method's planning figures (the paper's S_M and N).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MethodPlanning {
    pub method: Method,
    /// Tasks planned within the attempt limit, of all tasks.
    pub s_m: f64,
    /// Of the tasks whose poses share at least one grasp (by A's labels): the ones a perfect
    /// method could plan.
    pub s_m_possible: f64,
    /// Mean grasps tried until success, over the successes.
    pub n: f64,
    /// Mean wall time per task (search and planning, tasks run in parallel batches), ms.
    pub ms_per_task: f64,
    /// Failed tasks by the reason their last attempt failed (its first clause).
    pub failures: std::collections::BTreeMap<String, usize>,
    /// Tasks whose plan, executed in rapier physics, put the object down within the
    /// scenario's `execution.tolerance` of its goal, of all tasks (`None` with `--no-execute`).
    pub s_e: Option<f64>,
    /// The same, of the tasks the method planned: how many plans worked in physics.
    pub s_e_planned: Option<f64>,
    /// Executed plans that failed, by the reason (`dropped`, `slipped`, ...).
    pub execution_failures: std::collections::BTreeMap<String, usize>,
    /// Mean wall time per executed plan (plans run in parallel), ms.
    pub execute_ms_per_plan: Option<f64>,
    /// With regrasping (`None` with `--no-regrasp`): tasks planned, of all tasks, when those
    /// that failed on clear poses are planned again through intermediate placements (guided
    /// by the energies for J^R and J^O, analytic for A and R).
    pub s_m_with_regrasp: Option<f64>,
    /// Tasks planned through a regrasp, of all tasks.
    pub regrasp_share: Option<f64>,
    /// Regrasp plans that worked in physics, of the regrasp plans (`None` without execution).
    pub s_e_regrasp: Option<f64>,
}

/// A failure's category: the reason without the grasp id and the details after its first
/// clause.
fn category(reason: &str) -> String {
    let r = reason.split_once(": ").map_or(reason, |(head, rest)| {
        if head.starts_with("grasp ") {
            rest
        } else {
            reason
        }
    });
    r.split(": ").next().unwrap_or(r).to_string()
}

/// Draws `tasks` pose pairs (stream `bench/plan`) and plans each with every method in
/// `methods` from the scenario's seed configuration; with `execute`, also executes every plan in
/// physics (S_E).
pub fn plan(
    setup: &Setup,
    model: Option<&Path>,
    tasks: usize,
    methods: &[Method],
    execute: bool,
    regrasp: bool,
) -> Result<PlanBench, SetupError> {
    let scene = execute.then(|| setup.execution_scene()).transpose()?;
    let mut search = match model {
        Some(m) => setup.shared_search_with_model(m)?,
        None => setup.shared_search()?,
    };
    let start = search.seed_config().to_vec();
    let drawn = draw_tasks(setup, "bench/plan", tasks)?;
    let specs = |method| specs(&drawn, method);
    let possible: Vec<bool> = search
        .run_tasks(&specs(Method::A), None)
        .into_iter()
        .map(|a| a.is_ok_and(|a| !a.answer.shared.is_empty()))
        .collect();
    let n_possible = possible.iter().filter(|&&p| p).count();
    let bar = crate::progress::bar(
        (tasks * methods.len()) as u64,
        "planning {bar:40} {pos}/{len} tasks, eta {eta}",
        true,
    );
    let mut out = Vec::new();
    for &method in methods {
        let all = specs(method);
        let t = std::time::Instant::now();
        let (mut ok, mut ok_possible, mut attempts) = (0usize, 0usize, 0u64);
        let mut failures = std::collections::BTreeMap::new();
        let answers = search.run_batched(&all, Some(&start), |n| bar.inc(n as u64));
        let ms_per_task = t.elapsed().as_secs_f64() * 1e3 / tasks.max(1) as f64;
        let mut plans = Vec::new();
        let mut unplanned = Vec::new();
        for ((a, &could), spec) in answers.into_iter().zip(&possible).zip(&all) {
            let a = a.map_err(|e| setup.invalid("bench", e.to_string()))?;
            let Some(p) = a.plan else { continue };
            if !p.success {
                unplanned.push(*spec);
            }
            if p.success {
                ok += 1;
                ok_possible += could as usize;
                attempts += p.attempts as u64;
                plans.extend(p.trajectory.map(|t| (t, spec.init, spec.goal)));
            } else {
                let why = category(p.reason.as_deref().unwrap_or("no reason"));
                *failures.entry(why).or_insert(0) += 1;
            }
        }
        let regrasped = if regrasp {
            Some(regrasp_all(setup, &mut search, &start, &unplanned)?)
        } else {
            None
        };
        let s_e_regrasp = match (&scene, &regrasped) {
            (Some(scene), Some(r)) if !r.is_empty() => {
                let (outcomes, _) = execute_all(setup, scene, r)?;
                Some(outcomes.iter().filter(|e| e.executed).count() as f64 / r.len() as f64)
            }
            _ => None,
        };
        let executed = scene
            .as_ref()
            .map(|scene| execute_all(setup, scene, &plans))
            .transpose()?;
        let mut execution_failures = std::collections::BTreeMap::new();
        let (mut s_e, mut s_e_planned, mut execute_ms_per_plan) = (None, None, None);
        if let Some((outcomes, ms)) = executed {
            let good = outcomes.iter().filter(|e| e.executed).count();
            for why in outcomes.iter().filter_map(|e| e.reason) {
                *execution_failures
                    .entry(why.name().to_string())
                    .or_insert(0) += 1;
            }
            s_e = Some(good as f64 / tasks.max(1) as f64);
            s_e_planned = Some(good as f64 / plans.len().max(1) as f64);
            execute_ms_per_plan = Some(ms);
        }
        out.push(MethodPlanning {
            method,
            s_m: ok as f64 / tasks.max(1) as f64,
            s_m_possible: ok_possible as f64 / n_possible.max(1) as f64,
            n: attempts as f64 / ok.max(1) as f64,
            ms_per_task,
            failures,
            s_e,
            s_e_planned,
            execution_failures,
            execute_ms_per_plan,
            s_m_with_regrasp: regrasped
                .as_ref()
                .map(|r| (ok + r.len()) as f64 / tasks.max(1) as f64),
            regrasp_share: regrasped
                .as_ref()
                .map(|r| r.len() as f64 / tasks.max(1) as f64),
            s_e_regrasp,
        });
    }
    bar.finish_and_clear();
    Ok(PlanBench {
        candidates: search.candidates(),
        tasks,
        possible: n_possible,
        methods: out,
        threads: rayon::current_num_threads(),
    })
}

/// Plans each of `tasks` (ones that failed) through intermediate placements as `plan` does
/// (poses overlapping an obstacle left out): the regrasp plans that planned, each with its
/// task's initial and goal pose.
fn regrasp_all(
    setup: &Setup,
    search: &mut crate::shared::SharedSearch,
    start: &[f64],
    tasks: &[TaskSpec],
) -> Result<Vec<(Trajectory, Iso, Iso)>, SetupError> {
    let scenario = &setup.loaded.scenario;
    let placements: Vec<Iso> = setup.placements()?.iter().map(|p| p.pose).collect();
    let (ws, opts) = (&scenario.sampling.workspace, &scenario.regrasp);
    let mut out = Vec::new();
    for spec in tasks {
        let clear = [spec.init, spec.goal]
            .iter()
            .all(|p| setup.world.object_blocked(p).is_none());
        if !clear || opts.max_steps == 0 {
            continue;
        }
        let task = crate::regrasp::RegraspTask {
            start,
            init: spec.init,
            goal: spec.goal,
            seed: spec.seed,
        };
        let o = search
            .regrasp(&task, &placements, ws, opts, spec.method.predicts())
            .map_err(|e| setup.invalid("bench", e.to_string()))?;
        out.extend(o.plan.map(|p| (p.trajectory, spec.init, spec.goal)));
    }
    Ok(out)
}

/// Executes `plans` (trajectory, initial and goal pose) in parallel; their outcomes and the
/// mean wall time per plan, ms.
fn execute_all(
    setup: &Setup,
    scene: &ExecutionScene,
    plans: &[(Trajectory, Iso, Iso)],
) -> Result<(Vec<Execution>, f64), SetupError> {
    let bar = crate::progress::bar(
        plans.len() as u64,
        "executing {bar:40} {pos}/{len} plans, eta {eta}",
        true,
    );
    let t = std::time::Instant::now();
    let outcomes = (scene.execute_all(plans, || bar.inc(1)))
        .map_err(|e| setup.invalid("bench", e.to_string()))?;
    bar.finish_and_clear();
    let ms = t.elapsed().as_secs_f64() * 1e3 / plans.len().max(1) as f64;
    Ok((outcomes, ms))
}

/// Blended time-optimal timing against stopping at every waypoint, over the same tasks.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TimingBench {
    pub tasks: usize,
    /// Tasks planned in all three runs with the same grasp and the same end configuration.
    pub compared: usize,
    /// The scenario's `planning.blend_deviation` (rad).
    pub blend_deviation: f64,
    /// Total trajectory duration over the compared tasks, seconds: blended and time-optimal
    /// (the default); stopping at every waypoint of the same paths (each edge from rest to rest,
    /// time-optimal along it: a trapezoid); and as before this timing, stopping at every waypoint
    /// with every IK solve of the Cartesian lines a waypoint (`reduce_lines: false`).
    pub blended_s: f64,
    pub stop_at_waypoints_s: f64,
    pub before_s: f64,
    /// `blended_s` over each of the other two.
    pub ratio_to_stops: f64,
    pub ratio_to_before: f64,
    /// The same ratios without the waits at the grasp and the release (`jaw_time` each), which
    /// no timing shortens: the motion alone.
    pub motion_ratio_to_stops: f64,
    pub motion_ratio_to_before: f64,
    /// Per-task ratios to before: the median and the worst.
    pub median_ratio_to_before: f64,
    pub worst_ratio_to_before: f64,
    /// Mean output points per blended trajectory.
    pub points: f64,
    pub threads: usize,
}

/// Draws `tasks` pose pairs (stream `bench/timing`) and plans each with method A three times
/// (see [`TimingBench`]). Path planning does not depend on the blends, and the reduced lines
/// keep their IK solves' ends, so the RRT queries are the same in all three runs.
pub fn timing(setup: &Setup, tasks: usize) -> Result<TimingBench, SetupError> {
    use crate::planning::PlanningOptions;
    let mut search = setup.shared_search()?;
    let opts = search.planning().clone();
    let stops = PlanningOptions {
        blend_deviation: 0.0,
        ..opts.clone()
    };
    let before = PlanningOptions {
        reduce_lines: false,
        ..stops.clone()
    };
    let start = search.seed_config().to_vec();
    let specs = specs(&draw_tasks(setup, "bench/timing", tasks)?, Method::A);
    let bar = crate::progress::bar(
        3 * tasks as u64,
        "timing {bar:40} {pos}/{len} plans, eta {eta}",
        true,
    );
    let mut runs = Vec::new();
    for o in [opts.clone(), stops, before] {
        search = search.with_planning(o);
        let plans: Vec<Option<(u32, crate::planning::Trajectory)>> = search
            .run_batched(&specs, Some(&start), |n| bar.inc(n as u64))
            .into_iter()
            .map(|a| {
                let p = a.ok()?.plan?;
                Some((p.grasp?, p.trajectory?))
            })
            .collect();
        runs.push(plans);
    }
    bar.finish_and_clear();
    // (blended, stops, before) durations and the blended points, per compared task
    let same: Vec<([f64; 3], usize)> = (0..tasks)
        .filter_map(|k| {
            let [a, b, c] = [&runs[0][k], &runs[1][k], &runs[2][k]].map(|r| r.as_ref());
            let ((ga, ta), (gb, tb), (gc, tc)) = (a?, b?, c?);
            let same = ga == gb && gb == gc && ta.last_q() == tb.last_q();
            same.then(|| ([ta, tb, tc].map(|t| t.duration()), ta.points.len()))
        })
        .collect();
    let n = same.len();
    let total = |i: usize| same.iter().map(|s| s.0[i]).sum::<f64>();
    let waits = 2.0 * opts.jaw_time * n as f64;
    let (blended_s, stop_s, before_s) = (total(0), total(1), total(2));
    let mut ratios: Vec<f64> = same.iter().map(|s| s.0[0] / s.0[2]).collect();
    ratios.sort_by(f64::total_cmp);
    Ok(TimingBench {
        tasks,
        compared: n,
        blend_deviation: opts.blend_deviation,
        blended_s,
        stop_at_waypoints_s: stop_s,
        before_s,
        ratio_to_stops: blended_s / stop_s,
        ratio_to_before: blended_s / before_s,
        motion_ratio_to_stops: (blended_s - waits) / (stop_s - waits),
        motion_ratio_to_before: (blended_s - waits) / (before_s - waits),
        median_ratio_to_before: ratios.get(n / 2).copied().unwrap_or(f64::NAN),
        worst_ratio_to_before: ratios.last().copied().unwrap_or(f64::NAN),
        points: same.iter().map(|s| s.1 as f64).sum::<f64>() / n.max(1) as f64,
        threads: rayon::current_num_threads(),
    })
}
