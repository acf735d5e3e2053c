//! Table III: generalisation to unseen grasps. Models trained on the bottle with candidate sets
//! of several sizes are scored on a larger set drawn separately (the sampler's seed + 1, so its
//! grasps are not the training sets' grasps), with thresholds from each model's own validation
//! split.

use std::path::Path;
use std::time::Instant;

use super::figures::Prf;
use crate::grasps::GraspSet;
use crate::learning::encoding::Candidates;
use crate::learning::evaluate::{self, Predictor};
use crate::learning::fit::{ModelKind, fit};
use crate::scenario::{GraspSource, LoadedScenario};
use crate::setup::{Setup, SetupError};

/// One predictor of one model on the evaluation set.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Row {
    /// The predictor.
    pub method: Predictor,
    /// Candidates the model was trained on.
    pub train_candidates: usize,
    /// Its scores on the evaluation set.
    #[serde(flatten)]
    pub figures: Prf,
}

/// How far the evaluation set is from one training set.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Overlap {
    /// Size of the training candidate set.
    pub train_candidates: usize,
    /// Evaluation grasps within 5 mm and 10 degrees of a training grasp (percent): in effect
    /// seen in training.
    pub near_duplicates: f64,
    /// Median distance from an evaluation grasp's TCP to the nearest training TCP, mm.
    pub median_nearest_mm: f64,
}

/// The table and how it was made.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Table3 {
    /// One row per predictor per training set.
    pub rows: Vec<Row>,
    /// Size of the evaluation candidate set (`experiment.eval_set`).
    pub eval_candidates: usize,
    /// Pose pairs (J, D, L) and poses (F) of the evaluation data.
    pub eval_pairs: usize,
    /// Poses of the evaluation data for F.
    pub eval_poses: usize,
    /// The evaluation set's distance from each training set.
    pub overlap: Vec<Overlap>,
    /// With fresh grasps (`experiment.grasp_pool`): the pool each model's training poses draw
    /// their grasps from, as many per pose as its training size; `None`: the paper's fixed sets.
    #[serde(default)]
    pub grasp_pool: Option<usize>,
    /// The models' hidden layer widths.
    pub hidden: Vec<usize>,
    /// Wall time of the whole experiment, seconds.
    pub seconds: f64,
}

/// The evaluation scenario: the eval-set size, drawn with the sampler's seed + 1, labelled on
/// `experiment.eval_samples` samples per split (`test` for F, `d_test` for the pair methods).
fn eval_scenario(loaded: &LoadedScenario) -> Result<LoadedScenario, SetupError> {
    let e = &loaded.scenario.experiment;
    let mut l = super::with_candidates(loaded, e.eval_set)?;
    if let Some(GraspSource::Sample(o)) = &mut l.scenario.grasps {
        o.seed = o.seed.wrapping_add(1);
    }
    let d = &mut l.scenario.dataset;
    (d.train, d.validation, d.d_train, d.d_validation) = (0, 0, 0, 0);
    (d.test, d.d_test) = (e.eval_samples, e.eval_samples);
    Ok(l)
}

/// Trains F and D on each size in `experiment.train_sets` (datasets and models under `out`;
/// fixed candidate sets, or fresh grasps from `experiment.grasp_pool`) and scores J, D, L and F
/// on the evaluation set.
pub fn run(
    loaded: &LoadedScenario,
    packages: &crate::robot::PackageMap,
    out: &Path,
    progress: bool,
) -> Result<Table3, SetupError> {
    let t0 = Instant::now();
    let e = &loaded.scenario.experiment;
    let le = eval_scenario(loaded)?;
    let eval_dir = out.join(format!("eval-{}", e.eval_set));
    let eval_setup = Setup::build(&le, packages)?;
    super::ensure_dataset(&eval_setup, &eval_dir, progress)?;
    let eval = eval_setup.planned(&eval_dir)?;
    let (test, d_test) = (eval.set("test")?, eval.set("d_test")?);
    let bad = |e: evaluate::EvaluateError| le.invalid_field("learning", e.to_string());
    let mut table = Table3 {
        rows: Vec::new(),
        eval_candidates: eval.grasps.len(),
        eval_pairs: d_test.len() / 2,
        eval_poses: test.len(),
        overlap: Vec::new(),
        grasp_pool: e.grasp_pool,
        hidden: loaded.scenario.learning.hidden.clone(),
        seconds: 0.0,
    };
    for &n in &e.train_sets {
        let (l, folder) = super::training_scenario(loaded, n, &n.to_string())?;
        let data = out.join(folder);
        let setup = Setup::build(&l, packages)?;
        super::ensure_dataset(&setup, &data, progress)?;
        let planned = setup.planned(&data)?;
        let opts = &l.scenario.learning;
        let f = fit(&planned, ModelKind::Feasibility, 1.0, opts, progress)?;
        let d = fit(&planned, ModelKind::Pair, 1.0, opts, progress)?;
        f.save(&out.join(format!("model-{n}.safetensors")))?;
        d.save(&out.join(format!("pair-model-{n}.safetensors")))?;
        let geometry = eval.geometry(&f.meta.encoding)?;
        let cands = Candidates {
            grasps: &eval.grasps,
            geometry: &geometry,
        };
        for (method, s) in evaluate::all(&f, &d, cands, test, d_test).map_err(bad)? {
            table.rows.push(Row {
                method,
                train_candidates: n,
                figures: s.into(),
            });
        }
        table
            .overlap
            .push(overlap(&eval.grasps, &planned.grasps, n));
    }
    table.seconds = t0.elapsed().as_secs_f64();
    Ok(table)
}

/// How close `eval`'s grasps come to `train`'s. A parallel jaw turned a half turn about its
/// approach axis is the same grasp, so both ways round count.
fn overlap(eval: &GraspSet, train: &GraspSet, n: usize) -> Overlap {
    let flip = crate::math::Iso::rotation(nalgebra::Vector3::z() * std::f64::consts::PI);
    let mut nearest = Vec::with_capacity(eval.len());
    let mut near = 0usize;
    for g in &eval.grasps {
        let mut best = f64::INFINITY;
        let mut dup = false;
        for t in &train.grasps {
            let d = (g.pose.translation.vector - t.pose.translation.vector).norm();
            best = best.min(d);
            let angle = [t.pose, t.pose * flip]
                .iter()
                .map(|t| g.pose.rotation.angle_to(&t.rotation))
                .fold(f64::INFINITY, f64::min);
            dup |= d < 0.005 && angle < 10f64.to_radians();
        }
        nearest.push(best);
        near += dup as usize;
    }
    nearest.sort_by(f64::total_cmp);
    Overlap {
        train_candidates: n,
        near_duplicates: 100.0 * near as f64 / eval.len().max(1) as f64,
        median_nearest_mm: 1e3 * nearest.get(nearest.len() / 2).copied().unwrap_or(f64::NAN),
    }
}

impl Table3 {
    /// The table as Markdown, laid out like the paper's: one column group per trained model.
    pub fn markdown(&self) -> String {
        let sizes = super::distinct(self.rows.iter().map(|r| r.train_candidates));
        let mut s = String::from("| |");
        for n in &sizes {
            s += &format!(" {n}: P | R | F1 |");
        }
        s += "\n|---|";
        s += &"---|---|---|".repeat(sizes.len());
        s += "\n";
        for p in [Predictor::J, Predictor::D, Predictor::L, Predictor::F] {
            s += &format!("| {p:?} |");
            for n in &sizes {
                match self
                    .rows
                    .iter()
                    .find(|r| r.method == p && r.train_candidates == *n)
                {
                    Some(r) => s += &r.figures.cells(),
                    None => s += " | | |",
                }
            }
            s += "\n";
        }
        s += &format!(
            "\nEvaluated on {} candidates ({} pose pairs, {} poses).",
            self.eval_candidates, self.eval_pairs, self.eval_poses
        );
        if let Some(p) = self.grasp_pool {
            s += &format!(
                " Fresh grasps: each model trained on as many grasps per pose as its size, \
                 drawn afresh at each pose from a pool of {p} (the same poses and samples as \
                 the fixed set); the overlap below is against the pool."
            );
        }
        for o in &self.overlap {
            s += &format!(
                " Against {}: {:.1} % of them within 5 mm and 10 deg of a training grasp, \
                 median nearest TCP {:.1} mm.",
                o.train_candidates, o.near_duplicates, o.median_nearest_mm
            );
        }
        s + "\n"
    }
}
