//! Table II: data efficiency. The feasibility model (for J, L and F) and the pair model (D) are
//! trained on shares of their training splits; each predictor is scored on held-out data
//! (see [`crate::learning::evaluate`]).

use std::time::Instant;

use super::figures::Prf;
use crate::learning::evaluate::{self, Predictor};
use crate::learning::fit::{ModelKind, Planned, fit_on};
use crate::scenario::{LoadedScenario, ScenarioError};

/// One cell group of the table: a predictor at a training share. Percentages 0-100.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Row {
    pub method: Predictor,
    pub fraction: f64,
    #[serde(flatten)]
    pub figures: Prf,
}

/// What one training at one share cost.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Training {
    pub model: ModelKind,
    pub fraction: f64,
    pub samples: usize,
    pub epochs: usize,
    pub seconds: f64,
    pub samples_per_second: f64,
}

/// The table and how it was made.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Table2 {
    pub rows: Vec<Row>,
    pub grasps: usize,
    pub hidden: Vec<usize>,
    pub training: Vec<Training>,
    pub seconds: f64,
}

/// Trains and scores every predictor at every share of `loaded.scenario.experiment.fractions`,
/// on the dataset in `planned`.
pub fn run(
    loaded: &LoadedScenario,
    planned: &Planned,
    progress: bool,
) -> Result<Table2, ScenarioError> {
    let t0 = Instant::now();
    let opts = &loaded.scenario.learning;
    let grasps = &planned.grasps;
    let bad = |e: evaluate::EvaluateError| loaded.invalid_field("learning", e.to_string());
    let (test, d_test) = (planned.set(loaded, "test")?, planned.set(loaded, "d_test")?);
    let mut rows = Vec::new();
    let mut training = Vec::new();
    for &fraction in &loaded.scenario.experiment.fractions {
        let mut fitted = |kind| -> Result<_, ScenarioError> {
            let t = Instant::now();
            let m = fit_on(loaded, planned, kind, fraction, opts, progress)?;
            training.push(Training {
                model: kind,
                fraction,
                samples: m.meta.samples,
                epochs: m.meta.epochs.len(),
                seconds: t.elapsed().as_secs_f64(),
                samples_per_second: m.meta.samples_per_second,
            });
            Ok(m)
        };
        let f_model = fitted(ModelKind::Feasibility)?;
        let d_model = fitted(ModelKind::Pair)?;
        for (method, s) in evaluate::all(&f_model, &d_model, grasps, test, d_test).map_err(bad)? {
            rows.push(Row {
                method,
                fraction,
                figures: s.into(),
            });
        }
    }
    Ok(Table2 {
        rows,
        grasps: grasps.len(),
        hidden: opts.hidden.clone(),
        training,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

impl Table2 {
    /// The table as Markdown, laid out like the paper's: one row per predictor, P / R / F1 per
    /// training share.
    pub fn markdown(&self) -> String {
        let fractions = super::distinct(self.rows.iter().map(|r| r.fraction));
        let mut s = String::from("| |");
        for f in &fractions {
            s += &format!(" {:.0}% P | R | F1 |", 100.0 * f);
        }
        s += "\n|---|";
        s += &"---|---|---|".repeat(fractions.len());
        s += "\n";
        for p in [Predictor::J, Predictor::D, Predictor::L, Predictor::F] {
            s += &format!("| {p:?} |");
            for f in &fractions {
                match self.rows.iter().find(|r| r.method == p && r.fraction == *f) {
                    Some(r) => s += &r.figures.cells(),
                    None => s += " | | |",
                }
            }
            s += "\n";
        }
        s
    }
}
