//! The width trade-off: the feasibility model trained at each hidden width (three layers), its
//! F and J F1 on held-out data, and the time of J's batched pass over 352 candidates (704 rows).

use std::time::Instant;

use crate::grasps::GraspSet;
use crate::learning::encoding::Candidates;
use crate::learning::evaluate;
use crate::learning::fit::{ModelKind, Planned, fit};
use crate::learning::predict::EnergyScorer;
use crate::scenario::LoadedScenario;
use crate::setup::SetupError;

/// Candidates in the timing pass: the paper's largest set.
pub const TIMED_CANDIDATES: usize = 352;

/// One width's figures (F1 in percent).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WidthRow {
    /// The width of each of the three hidden layers.
    pub hidden: usize,
    /// The network's weights and biases, in all.
    pub parameters: usize,
    /// F's test F1, percent.
    pub f_f1: f64,
    /// J's test F1, percent.
    pub j_f1: f64,
    /// Epochs trained.
    pub epochs: usize,
    /// Wall time of the training, seconds.
    pub train_seconds: f64,
    /// Mean time of one J pass (2 x 352 rows), milliseconds, on the current thread pool.
    pub j_ms_352: f64,
}

/// Trains and times every width of `loaded.scenario.experiment.widths`.
pub fn run(
    loaded: &LoadedScenario,
    planned: &Planned,
    progress: bool,
) -> Result<Vec<WidthRow>, SetupError> {
    let bad = |e: evaluate::EvaluateError| loaded.invalid_field("learning", e.to_string());
    let (test, d_test) = (planned.set("test")?, planned.set("d_test")?);
    // the scenario's candidates, cycled up to the timed count (the values do not change the cost)
    let timed = GraspSet {
        grasps: planned
            .grasps
            .grasps
            .iter()
            .cycle()
            .take(TIMED_CANDIDATES)
            .cloned()
            .collect(),
    };
    let mut rows = Vec::new();
    for &h in &loaded.scenario.experiment.widths {
        let opts = crate::learning::train::TrainOptions {
            hidden: vec![h; 3],
            ..loaded.scenario.learning.clone()
        };
        let t = Instant::now();
        let m = fit(planned, ModelKind::Feasibility, 1.0, &opts, progress)?;
        let train_seconds = t.elapsed().as_secs_f64();
        let geometry = planned.geometry(&m.meta.encoding)?;
        let cands = Candidates {
            grasps: &planned.grasps,
            geometry: &geometry,
        };
        let f = evaluate::feasibility(&m, cands, test).map_err(bad)?;
        let (j, _) = evaluate::joint_and_conjunction(&m, cands, d_test).map_err(bad)?;
        let scorer = EnergyScorer::new(m.mlp.clone(), m.meta.encoding.clone(), &timed)
            .map_err(|e| bad(e.into()))?;
        rows.push(WidthRow {
            hidden: h,
            parameters: m
                .mlp
                .layers
                .iter()
                .map(|l| l.weight.len() + l.bias.len())
                .sum(),
            f_f1: 100.0 * f.f1,
            j_f1: 100.0 * j.f1,
            epochs: m.meta.epochs.len(),
            train_seconds,
            j_ms_352: time_joint(&scorer, test),
        });
    }
    Ok(rows)
}

/// Mean milliseconds of one joint pass, over enough repetitions to fill about 200 ms.
pub fn time_joint(scorer: &EnergyScorer, poses: &crate::dataset::PoseSet) -> f64 {
    let pair = |k: usize| {
        let n = poses.len().max(1);
        (
            crate::learning::fit::pose_of(poses, (2 * k) % n),
            crate::learning::fit::pose_of(poses, (2 * k + 1) % n),
        )
    };
    let (a, b) = pair(0);
    std::hint::black_box(scorer.joint(a, b));
    let t = Instant::now();
    let mut reps = 0;
    while t.elapsed().as_secs_f64() < 0.2 || reps < 10 {
        let (a, b) = pair(reps);
        std::hint::black_box(scorer.joint(a, b));
        reps += 1;
    }
    t.elapsed().as_secs_f64() * 1e3 / reps as f64
}

/// The trade-off as Markdown.
pub fn markdown(rows: &[WidthRow]) -> String {
    let mut s = String::from(
        "| h | parameters | F F1 | J F1 | epochs | training s | J ms (352) |\n|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        s += &format!(
            "| {} | {} | {:.1} | {:.1} | {} | {:.1} | {:.3} |\n",
            r.hidden, r.parameters, r.f_f1, r.j_f1, r.epochs, r.train_seconds, r.j_ms_352
        );
    }
    s
}
