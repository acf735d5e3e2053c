//! Table I: for each grasp-candidate set, how often each method's first pick is truly shared
//! (S_G), how long it takes to a verified answer (T), how often a pick-and-place motion plans
//! within the attempt limit (S_M) after how many grasps (N), and how often that plan, executed in
//! rapier physics, puts the object down on its goal (S_E, ours: the paper ran its plans on a real
//! robot); methods R, A, J^R and J^O on the same pose pairs, A and J timed in the same process.
//!
//! Trials are pose pairs drawn over the workspace that share at least one grasp (by A), so S_G
//! of A is 100 % by construction and every trial can succeed.

use std::path::Path;

use crate::learning::fit::{ModelKind, fit};
use crate::math::Iso;
use crate::scenario::LoadedScenario;
use crate::selection::Method;
use crate::setup::{Setup, SetupError};
use crate::shared::TaskSpec;

/// One method at one candidate-set size.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Row {
    /// Size of the grasp-candidate set.
    pub candidates: usize,
    /// The method: R, A, J^R or J^O.
    pub method: Method,
    /// First pick truly shared, percent.
    pub s_g: f64,
    /// Mean time to the method's answer, ms (R: none, its pick is not checked).
    pub t_ms: Option<f64>,
    /// Tasks planned within the attempt limit, percent.
    pub s_m: f64,
    /// Mean grasps tried until a plan, over the planned tasks.
    pub n: f64,
    /// Tasks whose plan, executed in rapier physics, put the object down within the scenario's
    /// `execution.tolerance` of its goal, percent of all trials (`None` in results made before
    /// execution was measured).
    #[serde(default)]
    pub s_e: Option<f64>,
}

/// The table, with the J^O / A time ratio per set and the models' test F1.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Table1 {
    /// One row per method per candidate-set size.
    pub rows: Vec<Row>,
    /// Pose pairs per candidate-set size (`experiment.trials`).
    pub trials: usize,
    /// (candidates, T(J^O) / T(A)).
    pub j_over_a: Vec<(usize, f64)>,
    /// (candidates, the feasibility model's best test F1).
    pub model_f1: Vec<(usize, f64)>,
}

const METHODS: [Method; 4] = [Method::R, Method::A, Method::JR, Method::JO];

/// Runs the table for every size in `experiment.candidate_sets`, writing each set's dataset and
/// model under `out`.
pub fn run(
    loaded: &LoadedScenario,
    packages: &crate::robot::PackageMap,
    out: &Path,
    progress: bool,
) -> Result<Table1, SetupError> {
    let e = &loaded.scenario.experiment;
    let mut table = Table1 {
        rows: Vec::new(),
        trials: e.trials,
        j_over_a: Vec::new(),
        model_f1: Vec::new(),
    };
    for &n in &e.candidate_sets {
        let l = super::with_candidates(loaded, n)?;
        let data = out.join(format!("data-{n}"));
        let setup = Setup::build(&l, packages)?;
        super::ensure_dataset(&setup, &data, progress)?;
        let planned = setup.planned(&data)?;
        let model = fit(
            &planned,
            ModelKind::Feasibility,
            1.0,
            &l.scenario.learning,
            progress,
        )?;
        let best = model
            .meta
            .epochs
            .iter()
            .map(|x| x.test_f1)
            .fold(0.0, f64::max);
        table.model_f1.push((n, best));
        let path = out.join(format!("model-{n}.safetensors"));
        model.save(&path)?;
        let mut search = setup.shared_search_with_model(&path)?;
        let scene = setup.execution_scene()?;
        let trials = draw_trials(&setup, &mut search, e.trials)?;
        let bad = |e: crate::shared::SearchError| setup.invalid("experiment", e.to_string());
        let start = search.seed_config().to_vec();
        let mut t_a = 0.0;
        for method in METHODS {
            let (mut first, mut time) = (0usize, 0.0);
            for (k, (a, b)) in trials.iter().enumerate() {
                let ans = search.query(a, b, method, k as u64).map_err(bad)?;
                first += ans.first_shared as usize;
                time += ans.time_ms;
            }
            let specs: Vec<TaskSpec> = trials
                .iter()
                .enumerate()
                .map(|(k, (a, b))| TaskSpec {
                    init: *a,
                    goal: *b,
                    method,
                    seed: k as u64,
                })
                .collect();
            let (mut planned_ok, mut attempts) = (0usize, 0u64);
            let mut plans = Vec::new();
            for (r, spec) in search
                .run_batched(&specs, Some(&start), |_| {})
                .into_iter()
                .zip(&specs)
            {
                if let Some(p) = r.map_err(bad)?.plan.filter(|p| p.success) {
                    planned_ok += 1;
                    attempts += p.attempts as u64;
                    plans.extend(p.trajectory.map(|t| (t, spec.init, spec.goal)));
                }
            }
            let executed = (scene.execute_all(&plans, || {}))
                .map_err(|e| setup.invalid("execution", e.to_string()))?
                .iter()
                .filter(|e| e.executed)
                .count();
            let m = trials.len().max(1) as f64;
            let t_ms = time / m;
            if method == Method::A {
                t_a = t_ms;
            }
            if method == Method::JO {
                table.j_over_a.push((n, t_ms / t_a.max(1e-12)));
            }
            table.rows.push(Row {
                candidates: n,
                method,
                s_g: 100.0 * first as f64 / m,
                t_ms: (method != Method::R).then_some(t_ms),
                s_m: 100.0 * planned_ok as f64 / m,
                n: attempts as f64 / planned_ok.max(1) as f64,
                s_e: Some(100.0 * executed as f64 / m),
            });
        }
    }
    Ok(table)
}

/// `count` pose pairs (stream `table1`) with at least one shared grasp.
fn draw_trials(
    setup: &Setup,
    search: &mut crate::shared::SharedSearch,
    count: usize,
) -> Result<Vec<(Iso, Iso)>, SetupError> {
    let mut drawn = 4 * count + 8;
    loop {
        let poses = setup.draw("table1", 2 * drawn)?;
        let specs: Vec<TaskSpec> = (0..drawn)
            .map(|k| TaskSpec {
                init: poses[2 * k].1,
                goal: poses[2 * k + 1].1,
                method: Method::A,
                seed: k as u64,
            })
            .collect();
        let kept: Vec<_> = search
            .run_tasks(&specs, None)
            .into_iter()
            .zip(&specs)
            .filter(|(a, _)| a.as_ref().is_ok_and(|a| !a.answer.shared.is_empty()))
            .map(|(_, s)| (s.init, s.goal))
            .take(count)
            .collect();
        if kept.len() == count {
            return Ok(kept);
        }
        if drawn > 64 * count + 64 {
            return Err(setup.invalid(
                "experiment.trials",
                format!("only {} of {drawn} pose pairs share a grasp", kept.len()),
            ));
        }
        drawn *= 2;
    }
}

impl Table1 {
    /// The table as Markdown, laid out like the paper's: one column group per candidate set.
    pub fn markdown(&self) -> String {
        let sizes = super::distinct(self.rows.iter().map(|r| r.candidates));
        let mut s = String::from("| |");
        for n in &sizes {
            s += &format!(" {n}: R | A | J^R | J^O |");
        }
        s += "\n|---|";
        s += &"---|---|---|---|".repeat(sizes.len());
        s += "\n";
        type Cell = fn(&Row) -> String;
        let lines: [(&str, Cell); 5] = [
            ("S_G (%)", |r| format!("{:.1}", r.s_g)),
            ("T (ms)", |r| {
                r.t_ms.map_or("-".into(), |t| format!("{t:.2}"))
            }),
            ("S_M (%)", |r| format!("{:.1}", r.s_m)),
            ("N", |r| format!("{:.2}", r.n)),
            ("S_E (%)", |r| {
                r.s_e.map_or("-".into(), |s| format!("{s:.1}"))
            }),
        ];
        for (name, cell) in lines {
            s += &format!("| {name} |");
            for n in &sizes {
                for m in METHODS {
                    match self
                        .rows
                        .iter()
                        .find(|r| r.candidates == *n && r.method == m)
                    {
                        Some(r) => s += &format!(" {} |", cell(r)),
                        None => s += " |",
                    }
                }
            }
            s += "\n";
        }
        s += "\nT(J^O) / T(A):";
        for (n, r) in &self.j_over_a {
            s += &format!(" {n}: {r:.2};");
        }
        s += "\n";
        s
    }
}
