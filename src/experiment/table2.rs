//! Table II: data efficiency. The feasibility model (for J, L and F) and the pair model (D) are
//! trained on shares of their training splits; each predictor is scored on held-out data
//! (see [`crate::learning::evaluate`]).

use std::time::Instant;

use super::figures::Prf;
use crate::learning::encoding::Candidates;
use crate::learning::evaluate::{self, Predictor};
use crate::learning::fit::{ModelKind, Planned, fit};
use crate::scenario::LoadedScenario;
use crate::setup::SetupError;

/// One cell group of the table: a predictor at a training share. Percentages 0-100.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Row {
    /// The predictor.
    pub method: Predictor,
    /// The share of the training data the model was trained on, in (0, 1].
    pub fraction: f64,
    /// Its scores.
    #[serde(flatten)]
    pub figures: Prf,
}

/// What one training at one share cost.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Training {
    /// The model trained: the per-pose (feasibility) or the pair model.
    pub model: ModelKind,
    /// The share of the training data, in (0, 1].
    pub fraction: f64,
    /// Training samples ((pose, grasp) or (pair, grasp) rows) at that share.
    pub samples: usize,
    /// Epochs run.
    pub epochs: usize,
    /// Wall time of the fit, seconds.
    pub seconds: f64,
    /// Training throughput, samples per second.
    pub samples_per_second: f64,
}

/// The most (pair, grasp) rows of the synthesised-pair comparison: 33,364 pairs of Table II's
/// 1,756 d_test poses, 38 times its 878 planned pairs.
const SYNTHESISED_ROWS: usize = 2_000_000;

/// The table and how it was made.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Table2 {
    /// The paper's protocol: J, D and L over the planned pairs of `d_test`, F over `test`.
    pub rows: Vec<Row>,
    /// J, D and L again, on the same models, over pairs synthesised from the `d_test` poses
    /// (see [`crate::learning::pairs`]): at Table II's size the planned pairs resolve F1(J) - F1(L)
    /// to about +-0.33 points (a bootstrap over pairs), too coarse to order J and L, which
    /// differ by tenths.
    #[serde(default)]
    pub synthesised: Vec<Row>,
    /// How many pairs `synthesised` scores over.
    #[serde(default)]
    pub synthesised_pairs: usize,
    /// Size of the grasp-candidate set.
    pub grasps: usize,
    /// The models' hidden layer widths.
    pub hidden: Vec<usize>,
    /// What each training cost, one entry per model per share.
    pub training: Vec<Training>,
    /// Wall time of the whole experiment, seconds.
    pub seconds: f64,
}

/// Trains and scores every predictor at every share of `loaded.scenario.experiment.fractions`,
/// on the dataset in `planned`.
pub fn run(
    loaded: &LoadedScenario,
    planned: &Planned,
    progress: bool,
) -> Result<Table2, SetupError> {
    let t0 = Instant::now();
    let opts = &loaded.scenario.learning;
    let grasps = &planned.grasps;
    let bad = |e: evaluate::EvaluateError| loaded.invalid_field("learning", e.to_string());
    let (test, d_test) = (planned.set("test")?, planned.set("d_test")?);
    let mut rows = Vec::new();
    let (mut synthesised, mut synthesised_pairs) = (Vec::new(), 0);
    let mut training = Vec::new();
    for &fraction in &loaded.scenario.experiment.fractions {
        let mut fitted = |kind| -> Result<_, SetupError> {
            let t = Instant::now();
            let m = fit(planned, kind, fraction, opts, progress)?;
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
        let geometry = planned.geometry(&f_model.meta.encoding)?;
        let cands = Candidates {
            grasps,
            geometry: &geometry,
        };
        for (method, s) in evaluate::all(&f_model, &d_model, cands, test, d_test).map_err(bad)? {
            rows.push(Row {
                method,
                fraction,
                figures: s.into(),
            });
        }
        let (scores, pairs) =
            evaluate::on_synthesised_pairs(&f_model, &d_model, cands, d_test, SYNTHESISED_ROWS)
                .map_err(bad)?;
        synthesised_pairs = pairs;
        for (method, s) in scores {
            synthesised.push(Row {
                method,
                fraction,
                figures: s.into(),
            });
        }
    }
    Ok(Table2 {
        rows,
        synthesised,
        synthesised_pairs,
        grasps: grasps.len(),
        hidden: opts.hidden.clone(),
        training,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

impl Table2 {
    /// The table as Markdown, laid out like the paper's: one row per predictor, P / R / F1 per
    /// training share; then the synthesised-pair comparison, when the table has one.
    pub fn markdown(&self) -> String {
        let mut s = grid(
            &self.rows,
            &[Predictor::J, Predictor::D, Predictor::L, Predictor::F],
        );
        if !self.synthesised.is_empty() {
            s += &format!(
                "\nJ, D and L on the same models over {} pairs synthesised from the d_test poses:\n\n",
                self.synthesised_pairs
            );
            s += &grid(
                &self.synthesised,
                &[Predictor::J, Predictor::D, Predictor::L],
            );
        }
        s
    }
}

/// `rows` as a Markdown table: one line per predictor of `order`, P / R / F1 per share.
fn grid(rows: &[Row], order: &[Predictor]) -> String {
    let fractions = super::distinct(rows.iter().map(|r| r.fraction));
    let mut s = String::from("| |");
    for f in &fractions {
        s += &format!(" {:.0}% P | R | F1 |", 100.0 * f);
    }
    s += "\n|---|";
    s += &"---|---|---|".repeat(fractions.len());
    s += "\n";
    for p in order {
        s += &format!("| {p:?} |");
        for f in &fractions {
            match rows.iter().find(|r| r.method == *p && r.fraction == *f) {
                Some(r) => s += &r.figures.cells(),
                None => s += " | | |",
            }
        }
        s += "\n";
    }
    s
}
