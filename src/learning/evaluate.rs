//! Classification figures of the four predictors on held-out data, as the paper's Tables II-IV
//! report them:
//!
//! - F: per-pose feasibility, E(T, g, w) < h_f, over the `test` poses;
//! - J: shared when E(T_init) + E(T_goal) < h_s, over the `d_test` pairs' shared labels;
//! - L: shared when both energies are below h_f, over the same pairs;
//! - D: shared when the pair model's E(T_init, T_goal, g, w) < h_s', over the same pairs.

use super::encoding::Candidates;
use super::model::EnergyModel;
use super::predict::EnergyScorer;
use super::thresholds::Scores;
use crate::dataset::PoseSet;

/// The predictors of the paper's tables.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Predictor {
    /// Joint energy of the pair under the per-pose model: shared when E(T_init) + E(T_goal) < h_s.
    J,
    /// The pair model: shared when E(T_init, T_goal, g, w) < h_s'.
    D,
    /// Both per-pose energies below h_f.
    L,
    /// Per-pose feasibility: E(T, g, w) < h_f.
    F,
}

/// Why a model cannot be evaluated on a dataset.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EvaluateError {
    /// The network does not fit the grasp set's encoding.
    #[error("{0}")]
    Scorer(#[from] super::predict::ScorerError),
    /// The model's kind does not fit the evaluation: holds the kind given, `"feasibility"` or
    /// `"pair"`.
    #[error("the {0} model has the wrong encoding for this evaluation")]
    Kind(&'static str),
}

/// Energies with the labels they are scored against, sample by sample: what a predictor
/// thresholds ("energy < h"), for its figures at one threshold or its curves over all.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Scored {
    /// One energy per sample.
    pub energies: Vec<f32>,
    /// Whether each sample is truly positive (feasible, or shared), same order.
    pub labels: Vec<bool>,
}

impl Scored {
    /// The figures of "energy < h".
    pub fn at(&self, h: f64) -> Scores {
        Scores::at(&self.energies, &self.labels, h as f32)
    }
}

/// The feasibility model's energy of every grasp at every pose of `set`, against its masks
/// (what F thresholds).
pub fn per_pose_energies(
    model: &EnergyModel,
    grasps: Candidates<'_>,
    set: &PoseSet,
) -> Result<Scored, EvaluateError> {
    let scorer = pose_scorer(model, grasps)?;
    let n = grasps.len();
    let mut out = Scored::default();
    for i in 0..set.len() {
        out.energies
            .extend(scorer.energies(&[super::fit::pose_of(set, i)]));
        out.labels.extend(set.mask(i, n).iter().map(|&m| m == 1));
    }
    Ok(out)
}

/// For every pair of `pairs` (poses 2k, 2k + 1) and grasp, against the pair's shared label:
/// J's joint energy E_init + E_goal, and L's larger energy max(E_init, E_goal) (both below h_f
/// exactly when the larger is).
pub fn joint_and_larger_energies(
    model: &EnergyModel,
    grasps: Candidates<'_>,
    pairs: &PoseSet,
) -> Result<(Scored, Scored), EvaluateError> {
    let scorer = pose_scorer(model, grasps)?;
    let n = grasps.len();
    let (mut j, mut l) = (Scored::default(), Scored::default());
    for k in 0..pairs.len() / 2 {
        let e = scorer.energies(&[
            super::fit::pose_of(pairs, 2 * k),
            super::fit::pose_of(pairs, 2 * k + 1),
        ]);
        let (a, b) = e.split_at(n);
        let labels: Vec<bool> = super::fit::shared_labels(pairs, k, n).collect();
        j.energies.extend(a.iter().zip(b).map(|(x, y)| x + y));
        l.energies.extend(a.iter().zip(b).map(|(x, y)| x.max(*y)));
        j.labels.extend(&labels);
        l.labels.extend(labels);
    }
    Ok((j, l))
}

/// J's joint energies and shared labels over the pairs synthesised from the per-pose energies
/// of one grasp set of `n` candidates (`per_pose_energies` of a split): what h_s is picked on
/// (see [`super::pairs`]).
pub fn synthesised_joint(per_pose: &Scored, n: usize) -> Scored {
    let poses = per_pose.labels.len() / n.max(1);
    let (energies, labels) = super::pairs::joint_of_pairs(
        &per_pose.energies,
        &per_pose.labels,
        &[(0, poses, n)],
        super::pairs::THRESHOLD_ROWS,
    );
    Scored { energies, labels }
}

/// The pair model's energy for every pair of `pairs` and grasp, against the shared labels
/// (what D thresholds).
pub fn pair_model_energies(
    model: &EnergyModel,
    grasps: Candidates<'_>,
    pairs: &PoseSet,
) -> Result<Scored, EvaluateError> {
    if !model.meta.encoding.pair {
        return Err(EvaluateError::Kind("feasibility"));
    }
    let scorer = EnergyScorer::new(model.mlp.clone(), model.meta.encoding.clone(), grasps)?;
    let n = grasps.len();
    let mut out = Scored::default();
    for k in 0..pairs.len() / 2 {
        out.energies.extend(scorer.pair_energies(
            super::fit::pose_of(pairs, 2 * k),
            super::fit::pose_of(pairs, 2 * k + 1),
        ));
        out.labels.extend(super::fit::shared_labels(pairs, k, n));
    }
    Ok(out)
}

/// F over the poses of `set`.
pub fn feasibility(
    model: &EnergyModel,
    grasps: Candidates<'_>,
    set: &PoseSet,
) -> Result<Scores, EvaluateError> {
    Ok(per_pose_energies(model, grasps, set)?.at(model.meta.thresholds.h_f))
}

/// J and L over the pairs of `pairs` (poses 2k, 2k + 1).
pub fn joint_and_conjunction(
    model: &EnergyModel,
    grasps: Candidates<'_>,
    pairs: &PoseSet,
) -> Result<(Scores, Scores), EvaluateError> {
    let t = &model.meta.thresholds;
    let (j, l) = joint_and_larger_energies(model, grasps, pairs)?;
    Ok((j.at(t.h_s), l.at(t.h_f)))
}

/// D over the pairs of `pairs`.
pub fn direct(
    model: &EnergyModel,
    grasps: Candidates<'_>,
    pairs: &PoseSet,
) -> Result<Scores, EvaluateError> {
    Ok(pair_model_energies(model, grasps, pairs)?.at(model.meta.thresholds.h_s))
}

/// The four predictors of the paper's tables, in its row order: J, D, L over the pairs of
/// `pairs`, F over the poses of `poses`; `feasibility_model` serves J, L and F, `pair_model` D.
pub fn all(
    feasibility_model: &EnergyModel,
    pair_model: &EnergyModel,
    grasps: Candidates<'_>,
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

/// J, D and L over pose pairs synthesised from the poses of `set` (see [`super::pairs`]), every
/// predictor on the same pairs within `cap` (pair, grasp) rows, with the number of pairs: a
/// comparison of the predictors many times finer than a planned pair set of the same poses
/// gives (P (P - 1) / 2 pairs against P / 2). In pair (a, b), a is the initial pose.
pub fn on_synthesised_pairs(
    feasibility_model: &EnergyModel,
    pair_model: &EnergyModel,
    grasps: Candidates<'_>,
    set: &PoseSet,
    cap: usize,
) -> Result<([(Predictor, Scores); 3], usize), EvaluateError> {
    use rayon::prelude::*;
    if !pair_model.meta.encoding.pair {
        return Err(EvaluateError::Kind("feasibility"));
    }
    let poses = per_pose_energies(feasibility_model, grasps, set)?;
    let d = EnergyScorer::new(
        pair_model.mlp.clone(),
        pair_model.meta.encoding.clone(),
        grasps,
    )?;
    let n = grasps.len();
    let pairs = super::pairs::pose_pairs(set.len(), n, cap);
    let (mut j, mut l) = (Scored::default(), Scored::default());
    for &(a, b) in &pairs {
        for g in 0..n {
            let (ea, eb) = (poses.energies[a * n + g], poses.energies[b * n + g]);
            let shared = poses.labels[a * n + g] && poses.labels[b * n + g];
            j.energies.push(ea + eb);
            l.energies.push(ea.max(eb));
            j.labels.push(shared);
        }
    }
    l.labels.clone_from(&j.labels);
    let pose = |i| super::fit::pose_of(set, i);
    let direct = Scored {
        energies: pairs
            .par_iter()
            .flat_map_iter(|&(a, b)| d.pair_energies(pose(a), pose(b)))
            .collect(),
        labels: j.labels.clone(),
    };
    let t = &feasibility_model.meta.thresholds;
    Ok((
        [
            (Predictor::J, j.at(t.h_s)),
            (Predictor::D, direct.at(pair_model.meta.thresholds.h_s)),
            (Predictor::L, l.at(t.h_f)),
        ],
        pairs.len(),
    ))
}

fn pose_scorer(model: &EnergyModel, grasps: Candidates<'_>) -> Result<EnergyScorer, EvaluateError> {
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
    fn thresholded_energies_give_the_scores_they_imply() {
        // predicted (energy < 0.5) against truth: tp, tp, fp, fn, tn
        let s = Scored {
            energies: vec![0.1, 0.2, 0.3, 0.9, 0.8],
            labels: vec![true, true, false, true, false],
        }
        .at(0.5);
        assert_eq!((s.tp, s.fp, s.fn_), (2, 1, 1));
        assert!((s.precision - 2.0 / 3.0).abs() < 1e-12);
        assert!((s.recall - 2.0 / 3.0).abs() < 1e-12);
        assert!((s.f1 - 2.0 / 3.0).abs() < 1e-12);
    }
}
