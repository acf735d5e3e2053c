//! The regrasp experiment: tasks over the scenario, planned as `plan` plans them (J^O), and
//! those that fail planned again through intermediate placements, once guided by the energy
//! model and once analytically (method A at every pose reached), on the same tasks in the same
//! run. Two task distributions: pose pairs as `bench plan` draws them, and placements uniform
//! over every (initial, goal) combination.

use std::path::Path;

use crate::learning::fit::{ModelKind, fit};
use crate::learning::model::EnergyModel;
use crate::math::Iso;
use crate::regrasp::{RegraspOutcome, RegraspTask};
use crate::scenario::LoadedScenario;
use crate::selection::Method;
use crate::setup::{Setup, SetupError};
use crate::shared::{SharedSearch, TaskSpec};

/// The experiment's table: one row per task distribution.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RegraspTable {
    /// The scenario file's name.
    pub scenario: String,
    /// Grasp candidates.
    pub candidates: usize,
    /// Stable placements of the object.
    pub placements: usize,
    /// The feasibility model's best test F1.
    pub model_f1: f64,
    /// One row per distribution.
    pub rows: Vec<Row>,
    /// Worker threads.
    pub threads: usize,
    /// Wall time of the whole experiment, seconds (absent from results written before it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seconds: Option<f64>,
}

/// One task distribution's figures.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Row {
    /// `bench` (pose pairs as `bench plan` draws them) or `combinations` (placements uniform
    /// over every (initial, goal) pair).
    pub distribution: String,
    /// Tasks.
    pub tasks: usize,
    /// Tasks whose poses share no grasp (method A's labels).
    pub no_shared: usize,
    /// Tasks with a pose no grasp is feasible at: no plan can move the object, with or
    /// without regrasps.
    pub unreachable: usize,
    /// Tasks J^O planned without a regrasp, percent of all.
    pub s_m_plain: f64,
    /// Tasks that failed without a regrasp (each planned again by both searches below).
    pub regrasp_tasks: usize,
    /// The energy-guided search.
    pub guided: Variant,
    /// The analytic-only search.
    pub analytic: Variant,
    /// Median time to the first verified sequence, analytic over guided, over the tasks both
    /// verified one for.
    pub speedup_median: f64,
}

/// One search's figures over the regrasp tasks.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Variant {
    /// Pick-and-place success over all tasks with this search's regrasps, percent (S_M).
    pub s_m: f64,
    /// Regrasp tasks it planned, percent of them.
    pub success: f64,
    /// Regrasp tasks it verified a sequence for.
    pub verified: usize,
    /// Median and 95th percentile time to the first verified sequence, over the tasks both
    /// searches verified one for, ms.
    pub first_ms_median: f64,
    /// 95th percentile of the same.
    pub first_ms_p95: f64,
    /// Mean IK solves plus collision checks to the first verified sequence, same tasks.
    pub checks_first_mean: f64,
    /// Mean IK solves plus collision checks of the whole search, over all regrasp tasks.
    pub checks_mean: f64,
    /// Planned tasks by intermediate placements (index 0: one, 1: two).
    pub regrasps: [usize; 2],
    /// Median trajectory duration of the plans kept, over the tasks both searches planned, s.
    pub duration_median_s: f64,
    /// Mean sequences planned to the end per planned task (the search keeps the shortest in
    /// time of up to `regrasp.shortest_of`).
    pub plans_mean: f64,
}

/// Runs the experiment over `experiment.trials` tasks per distribution: the dataset in `data`
/// (default `<out>/data`) generated or reused, the feasibility model `<out>/model.safetensors`
/// reused when it fits the grasp set, else fitted and written there.
pub fn run(
    loaded: &LoadedScenario,
    packages: &crate::robot::PackageMap,
    out: &Path,
    data: Option<&Path>,
    progress: bool,
) -> Result<RegraspTable, SetupError> {
    let t0 = std::time::Instant::now();
    let setup = Setup::build(loaded, packages)?;
    let grasps = setup.grasps()?;
    let model_path = out.join("model.safetensors");
    let model_f1 = match EnergyModel::load(&model_path, Some(&grasps.hash_hex())) {
        Ok(m) => best_f1(&m),
        Err(_) => {
            let dir = data.map_or_else(|| out.join("data"), Path::to_path_buf);
            super::ensure_dataset(&setup, &dir, progress)?;
            let planned = setup.planned(&dir)?;
            let l = &loaded.scenario.learning;
            let model = fit(&planned, ModelKind::Feasibility, 1.0, l, progress)?;
            std::fs::create_dir_all(out).map_err(|e| io_error(out, e))?;
            model.save(&model_path)?;
            best_f1(&model)
        }
    };
    let mut search = setup.shared_search_with_model(&model_path)?;
    let n = loaded.scenario.experiment.trials;
    let mut rows = Vec::new();
    for (name, tasks) in [
        ("bench", bench_tasks(&setup, n)?),
        ("combinations", combination_tasks(&setup, n)?),
    ] {
        rows.push(row(&setup, &mut search, name, &tasks, progress)?);
    }
    Ok(RegraspTable {
        scenario: (loaded.path.file_name())
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default(),
        candidates: grasps.len(),
        placements: setup.placements()?.len(),
        model_f1,
        rows,
        threads: rayon::current_num_threads(),
        seconds: Some(t0.elapsed().as_secs_f64()),
    })
}

fn io_error(p: &Path, source: std::io::Error) -> SetupError {
    crate::scenario::ScenarioError::Io {
        path: p.to_path_buf(),
        source,
    }
    .into()
}

fn best_f1(m: &EnergyModel) -> f64 {
    m.meta.epochs.iter().map(|e| e.test_f1).fold(0.0, f64::max)
}

/// `n` tasks as `bench plan` draws them: consecutive poses of stream `bench/plan`, each task
/// seeded with the stream's seed and its index.
fn bench_tasks(setup: &Setup, n: usize) -> Result<Vec<(Iso, Iso, u64)>, SetupError> {
    let poses = setup.draw("bench/plan", n.saturating_mul(2))?;
    let seed = crate::hash::stage_seed(setup.loaded.scenario.seed, "bench/plan");
    Ok((0..n)
        .map(|k| (poses[2 * k].1, poses[2 * k + 1].1, seed ^ k as u64))
        .collect())
}

/// `n` tasks whose (initial, goal) placements run through every combination in turn, each
/// pose's (x, y, yaw) from stream `regrasp/combinations`, kept where it stands on the table
/// clear of the obstacles in its placement.
fn combination_tasks(setup: &Setup, n: usize) -> Result<Vec<(Iso, Iso, u64)>, SetupError> {
    let placements = setup.placements()?;
    let p = placements.len();
    let world = &setup.world;
    let seed = crate::hash::stage_seed(setup.loaded.scenario.seed, "regrasp/combinations");
    let ws = &setup.loaded.scenario.sampling.workspace;
    let mut pool = crate::geometry::poses::sample_poses(
        p,
        ws,
        n.saturating_mul(2).saturating_mul(8) + 64,
        crate::geometry::poses::SampleMethod::Uniform,
        seed,
    )
    .into_iter();
    let mut place = |k: usize| -> Result<Iso, SetupError> {
        for mut tp in pool.by_ref() {
            tp.placement = k;
            let pose = tp.iso(&placements[k].pose);
            if world.on_table(tp.x, tp.y) && world.object_blocked(&pose).is_none() {
                return Ok(pose);
            }
        }
        Err(setup.invalid(
            "experiment.trials",
            "cannot place the poses clear of the obstacles",
        ))
    };
    (0..n)
        .map(|k| {
            let (a, b) = (k % p, (k / p) % p);
            Ok((place(a)?, place(b)?, seed ^ k as u64))
        })
        .collect()
}

/// The middle value (0 for none) and the 95th percentile (nearest rank).
fn median_p95(mut v: Vec<f64>) -> (f64, f64) {
    if v.is_empty() {
        return (0.0, 0.0);
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let median = if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    };
    let p95 = v[((0.95 * n as f64).ceil() as usize).clamp(1, n) - 1];
    (median, p95)
}

/// Runs of each search per task; its time is the fastest run's.
const REPEATS: usize = 3;

/// One distribution: J^O's plans, then both searches on the tasks that failed.
fn row(
    setup: &Setup,
    search: &mut SharedSearch,
    name: &str,
    tasks: &[(Iso, Iso, u64)],
    progress: bool,
) -> Result<Row, SetupError> {
    let bad = |e: crate::shared::SearchError| setup.invalid("experiment", e.to_string());
    let start = search.seed_config().to_vec();
    let specs = |method| -> Vec<TaskSpec> {
        tasks
            .iter()
            .map(|&(init, goal, seed)| TaskSpec {
                init,
                goal,
                method,
                seed,
            })
            .collect()
    };
    let (mut no_shared, mut unreachable) = (0, 0);
    for a in search.run_batched(&specs(Method::A), None, |_| {}) {
        let a = a.map_err(bad)?.answer;
        no_shared += a.shared.is_empty() as usize;
        unreachable += (a.feasible_init.is_empty() || a.feasible_goal.is_empty()) as usize;
    }
    let mut failed = Vec::new();
    for (a, spec) in search
        .run_batched(&specs(Method::JO), Some(&start), |_| {})
        .into_iter()
        .zip(specs(Method::JO))
    {
        let planned = a.map_err(bad)?.plan.is_some_and(|p| p.success);
        if !planned {
            failed.push(spec);
        }
    }
    let scenario = &setup.loaded.scenario;
    let placements: Vec<Iso> = setup.placements()?.iter().map(|p| p.pose).collect();
    let (ws, opts) = (&scenario.sampling.workspace, &scenario.regrasp);
    let mut outcomes: [Vec<RegraspOutcome>; 2] = [Vec::new(), Vec::new()];
    // warm both searches (the candidates' clearances, the scoring world's first run) before
    // timing
    if let Some(spec) = failed.first() {
        let task = RegraspTask {
            start: &start,
            init: spec.init,
            goal: spec.goal,
            seed: spec.seed,
        };
        for guided in [true, false] {
            search
                .regrasp(&task, &placements, ws, opts, guided)
                .map_err(bad)?;
        }
    }
    let bar = crate::progress::bar(
        failed.len() as u64,
        "regrasping {bar:40} {pos}/{len} tasks, eta {eta}",
        progress,
    );
    for spec in &failed {
        let task = RegraspTask {
            start: &start,
            init: spec.init,
            goal: spec.goal,
            seed: spec.seed,
        };
        for (k, guided) in [true, false].into_iter().enumerate() {
            let mut o = search
                .regrasp(&task, &placements, ws, opts, guided)
                .map_err(bad)?;
            // the search is deterministic: its fastest of REPEATS runs is the time least
            // disturbed by other work on the machine
            for _ in 1..REPEATS {
                let again = search
                    .regrasp(&task, &placements, ws, opts, guided)
                    .map_err(bad)?;
                if let (Some(a), Some(b)) = (again.first_ms, o.first_ms) {
                    o.first_ms = Some(a.min(b));
                }
            }
            outcomes[k].push(o);
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    let both: Vec<bool> = (0..failed.len())
        .map(|i| outcomes.iter().all(|o| o[i].first_ms.is_some()))
        .collect();
    let both_planned: Vec<bool> = (0..failed.len())
        .map(|i| outcomes.iter().all(|o| o[i].plan.is_some()))
        .collect();
    let planned_plain = tasks.len() - failed.len();
    let variant = |o: &[RegraspOutcome]| {
        let planned: Vec<&RegraspOutcome> = o.iter().filter(|x| x.plan.is_some()).collect();
        let paired: Vec<&RegraspOutcome> =
            o.iter().zip(&both).filter(|x| *x.1).map(|x| x.0).collect();
        let (first_ms_median, first_ms_p95) =
            median_p95(paired.iter().filter_map(|x| x.first_ms).collect());
        let mut regrasps = [0; 2];
        for p in planned.iter().filter_map(|x| x.plan.as_ref()) {
            regrasps[(p.regrasps().clamp(1, 2)) - 1] += 1;
        }
        let pct = |a: usize, b: usize| 100.0 * a as f64 / b.max(1) as f64;
        let durations = (o.iter().zip(&both_planned).filter(|x| *x.1))
            .filter_map(|x| x.0.plan.as_ref())
            .map(|p| p.trajectory.duration())
            .collect();
        Variant {
            s_m: pct(planned_plain + planned.len(), tasks.len()),
            success: pct(planned.len(), o.len()),
            verified: o.iter().filter(|x| x.first_ms.is_some()).count(),
            first_ms_median,
            first_ms_p95,
            checks_first_mean: paired
                .iter()
                .filter_map(|x| x.checks_first)
                .map(|c| c.total() as f64)
                .sum::<f64>()
                / paired.len().max(1) as f64,
            checks_mean: o.iter().map(|x| x.checks.total() as f64).sum::<f64>()
                / o.len().max(1) as f64,
            regrasps,
            duration_median_s: median_p95(durations).0,
            plans_mean: planned
                .iter()
                .map(|x| x.durations.len() as f64)
                .sum::<f64>()
                / planned.len().max(1) as f64,
        }
    };
    let (guided, analytic) = (variant(&outcomes[0]), variant(&outcomes[1]));
    Ok(Row {
        distribution: name.into(),
        tasks: tasks.len(),
        no_shared,
        unreachable,
        s_m_plain: 100.0 * planned_plain as f64 / tasks.len().max(1) as f64,
        regrasp_tasks: failed.len(),
        speedup_median: analytic.first_ms_median / guided.first_ms_median.max(1e-12),
        guided,
        analytic,
    })
}

impl RegraspTable {
    /// The table as Markdown: one column pair (guided, analytic) per distribution.
    pub fn markdown(&self) -> String {
        let mut s = format!(
            "{}: {} candidates, {} placements, model test F1 {:.3}, {} threads\n\n",
            self.scenario, self.candidates, self.placements, self.model_f1, self.threads
        );
        s += "| | ";
        for r in &self.rows {
            s += &format!(
                "{}: guided | {}: analytic | ",
                r.distribution, r.distribution
            );
        }
        s += "\n|---|";
        s += &"---|---|".repeat(self.rows.len());
        s += "\n";
        let shared = |label: &str, f: &dyn Fn(&Row) -> String| {
            let mut l = format!("| {label} |");
            for r in &self.rows {
                let v = f(r);
                l += &format!(" {v} | {v} |");
            }
            l + "\n"
        };
        let each = |label: &str, f: &dyn Fn(&Variant) -> String| {
            let mut l = format!("| {label} |");
            for r in &self.rows {
                l += &format!(" {} | {} |", f(&r.guided), f(&r.analytic));
            }
            l + "\n"
        };
        s += &shared("tasks", &|r| r.tasks.to_string());
        s += &shared("no shared grasp", &|r| r.no_shared.to_string());
        s += &shared("a pose no grasp reaches", &|r| r.unreachable.to_string());
        s += &shared("S_M without regrasp (%)", &|r| {
            format!("{:.1}", r.s_m_plain)
        });
        s += &shared("regrasp tasks", &|r| r.regrasp_tasks.to_string());
        s += &each("**S_M with regrasp (%)**", &|v| format!("**{:.1}**", v.s_m));
        s += &shared("S_M possible at most (%)", &|r| {
            format!(
                "{:.1}",
                100.0 - 100.0 * r.unreachable as f64 / r.tasks.max(1) as f64
            )
        });
        s += &each("regrasp tasks planned (%)", &|v| {
            format!("{:.1}", v.success)
        });
        s += &each("sequence verified", &|v| v.verified.to_string());
        s += &each("time to first verified, median (ms)", &|v| {
            format!("{:.2}", v.first_ms_median)
        });
        s += &each("time to first verified, p95 (ms)", &|v| {
            format!("{:.2}", v.first_ms_p95)
        });
        s += &each("IK + collision checks to first verified (mean)", &|v| {
            format!("{:.0}", v.checks_first_mean)
        });
        s += &each("IK + collision checks, whole search (mean)", &|v| {
            format!("{:.0}", v.checks_mean)
        });
        s += &each("planned with 1 / 2 regrasps", &|v| {
            format!("{} / {}", v.regrasps[0], v.regrasps[1])
        });
        s += &each("trajectory duration, median (s)", &|v| {
            format!("{:.2}", v.duration_median_s)
        });
        s += &each("plans compared for time (mean)", &|v| {
            format!("{:.2}", v.plans_mean)
        });
        s += &shared("analytic / guided, median time", &|r| {
            format!("{:.1}x", r.speedup_median)
        });
        s
    }
}
