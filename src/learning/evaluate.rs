//! Classification figures of the four predictors on held-out data, as the paper's Tables II-IV
//! report them:
//!
//! - F: per-pose feasibility, E(T, g, w) < h_f, over the `test` poses;
//! - J: shared when E(T_init) + E(T_goal) < h_s, over the `d_test` pairs' shared labels;
//! - L: shared when both energies are below h_f, over the same pairs;
//! - D: shared when the pair model's E(T_init, T_goal, g, w) < h_s', over the same pairs.

use super::model::EnergyModel;
use super::predict::EnergyScorer;
use super::thresholds::Scores;
use crate::dataset::PoseSet;
use crate::grasps::GraspSet;

/// The predictors of the paper's tables.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Predictor {
    J,
    D,
    L,
    F,
}

/// Counts of predicted-positive against labelled-positive samples.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
struct Counts {
    tp: usize,
    fp: usize,
    fn_: usize,
}

impl Counts {
    fn add(&mut self, predicted: bool, truth: bool) {
        match (predicted, truth) {
            (true, true) => self.tp += 1,
            (true, false) => self.fp += 1,
            (false, true) => self.fn_ += 1,
            (false, false) => {}
        }
    }

    fn scores(self) -> Scores {
        Scores::from_counts(self.tp, self.fp, self.fn_)
    }
}

/// Why a model cannot be evaluated on a dataset.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EvaluateError {
    #[error("{0}")]
    Scorer(#[from] super::predict::ScorerError),
    #[error("the {0} model has the wrong encoding for this evaluation")]
    Kind(&'static str),
}

/// F over the poses of `set`.
pub fn feasibility(
    model: &EnergyModel,
    grasps: &GraspSet,
    set: &PoseSet,
) -> Result<Scores, EvaluateError> {
    let scorer = pose_scorer(model, grasps)?;
    let h_f = model.meta.thresholds.h_f as f32;
    let n = grasps.len();
    let mut c = Counts::default();
    for i in 0..set.len() {
        let e = scorer.energies(&[super::fit::pose_of(set, i)]);
        for (j, &v) in e.iter().enumerate() {
            c.add(v < h_f, set.mask(i, n)[j] == 1);
        }
    }
    Ok(c.scores())
}

/// J and L over the pairs of `pairs` (poses 2k, 2k + 1).
pub fn joint_and_conjunction(
    model: &EnergyModel,
    grasps: &GraspSet,
    pairs: &PoseSet,
) -> Result<(Scores, Scores), EvaluateError> {
    let scorer = pose_scorer(model, grasps)?;
    let (h_f, h_s) = (
        model.meta.thresholds.h_f as f32,
        model.meta.thresholds.h_s as f32,
    );
    let n = grasps.len();
    let (mut j, mut l) = (Counts::default(), Counts::default());
    for k in 0..pairs.len() / 2 {
        let e = scorer.energies(&[
            super::fit::pose_of(pairs, 2 * k),
            super::fit::pose_of(pairs, 2 * k + 1),
        ]);
        let (a, b) = e.split_at(n);
        for (g, truth) in super::fit::shared_labels(pairs, k, n).enumerate() {
            j.add(a[g] + b[g] < h_s, truth);
            l.add(a[g] < h_f && b[g] < h_f, truth);
        }
    }
    Ok((j.scores(), l.scores()))
}

/// D over the pairs of `pairs`.
pub fn direct(
    model: &EnergyModel,
    grasps: &GraspSet,
    pairs: &PoseSet,
) -> Result<Scores, EvaluateError> {
    if !model.meta.encoding.pair {
        return Err(EvaluateError::Kind("feasibility"));
    }
    let scorer = EnergyScorer::new(model.mlp.clone(), model.meta.encoding.clone(), grasps)?;
    let h = model.meta.thresholds.h_s as f32;
    let n = grasps.len();
    let mut c = Counts::default();
    for k in 0..pairs.len() / 2 {
        let e = scorer.pair_energies(
            super::fit::pose_of(pairs, 2 * k),
            super::fit::pose_of(pairs, 2 * k + 1),
        );
        for (g, truth) in super::fit::shared_labels(pairs, k, n).enumerate() {
            c.add(e[g] < h, truth);
        }
    }
    Ok(c.scores())
}

/// The four predictors of the paper's tables, in its row order: J, D, L over the pairs of
/// `pairs`, F over the poses of `poses`; `feasibility_model` serves J, L and F, `pair_model` D.
pub fn all(
    feasibility_model: &EnergyModel,
    pair_model: &EnergyModel,
    grasps: &GraspSet,
    poses: &PoseSet,
    pairs: &PoseSet,
) -> Result<[(Predictor, Scores); 4], EvaluateError> {
    let (j, l) = joint_and_conjunction(feasibility_model, grasps, pairs)?;
    let d = direct(pair_model, grasps, pairs)?;
    let f = feasibility(feasibility_model, grasps, poses)?;
    Ok([
        (Predictor::J, j),
        (Predictor::D, d),
        (Predictor::L, l),
        (Predictor::F, f),
    ])
}

fn pose_scorer(model: &EnergyModel, grasps: &GraspSet) -> Result<EnergyScorer, EvaluateError> {
    if model.meta.encoding.pair {
        return Err(EvaluateError::Kind("pair"));
    }
    Ok(EnergyScorer::new(
        model.mlp.clone(),
        model.meta.encoding.clone(),
        grasps,
    )?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_give_the_scores_they_imply() {
        let mut c = Counts::default();
        for (p, t) in [
            (true, true),
            (true, true),
            (true, false),
            (false, true),
            (false, false),
        ] {
            c.add(p, t);
        }
        let s = c.scores();
        assert_eq!((s.tp, s.fp, s.fn_), (2, 1, 1));
        assert!((s.precision - 2.0 / 3.0).abs() < 1e-12);
        assert!((s.recall - 2.0 / 3.0).abs() < 1e-12);
        assert!((s.f1 - 2.0 / 3.0).abs() < 1e-12);
    }
}
