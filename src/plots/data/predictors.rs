//! The curves of the thresholds and precision-recall figures, from energy models and a planned
//! dataset: the energies each predictor thresholds, with the labels they are scored against.
//!
//! - h_f: per-pose energies on the `validation` poses against their feasibility masks;
//! - h_s: joint energies E_init + E_goal on the pairs of `validation` poses against their shared
//!   labels (every pair, as fitting picks h_s on);
//! - F: per-pose energies on the `test` poses (operating point h_f);
//! - J: E_init + E_goal on the `d_test` pairs' shared labels (operating point h_s);
//! - L: max(E_init, E_goal) on the same pairs, shared when both are below h_f (operating point h_f);
//! - D: the pair model's energy on the same pairs (operating point its own h_s').

use super::sweep::{SweepPoint, average_precision, best, pr_points, sweep, thin};
use crate::dataset::PoseSet;
use crate::grasps::GraspSet;
use crate::learning::encoding::Candidates;
pub use crate::learning::evaluate::Scored;
use crate::learning::evaluate::{self, Predictor};
use crate::learning::fit::Planned;
use crate::learning::model::EnergyModel;
use crate::plots::PlotError;
use crate::plots::pr::PrCurve;
use crate::plots::thresholds::ThresholdCurve;

/// Points a drawn curve keeps at most.
const CURVE_POINTS: usize = 400;

/// Refuses a model of the other kind, or one trained on another grasp set than the dataset's.
fn check(model: &EnergyModel, grasps: &GraspSet, pair: bool) -> Result<(), PlotError> {
    let kind = if pair { "pair (D)" } else { "feasibility" };
    if model.meta.encoding.pair != pair {
        return Err(PlotError::Model(format!("expected a {kind} model")));
    }
    if model.meta.grasps != grasps.len() {
        return Err(PlotError::Model(format!(
            "the {kind} model scores {} grasps, the dataset labels {}",
            model.meta.grasps,
            grasps.len()
        )));
    }
    Ok(())
}

fn model_error(e: evaluate::EvaluateError) -> PlotError {
    PlotError::Model(e.to_string())
}

/// Per-pose energies of every grasp at every pose of `set`, against its feasibility masks.
pub fn per_pose(
    model: &EnergyModel,
    planned: &Planned,
    set: &PoseSet,
) -> Result<Scored, PlotError> {
    check(model, &planned.grasps, false)?;
    let geometry = planned.geometry(&model.meta.encoding)?;
    evaluate::per_pose_energies(model, candidates(planned, &geometry), set).map_err(model_error)
}

fn candidates<'a>(planned: &'a Planned, geometry: &'a [f32]) -> Candidates<'a> {
    Candidates {
        grasps: &planned.grasps,
        geometry,
    }
}

/// For every pair of `pairs` (poses 2k, 2k + 1) and grasp: J's joint energy and L's larger
/// energy, each against the pair's shared label.
pub fn joint_and_conjunction(
    model: &EnergyModel,
    planned: &Planned,
    pairs: &PoseSet,
) -> Result<(Scored, Scored), PlotError> {
    check(model, &planned.grasps, false)?;
    let geometry = planned.geometry(&model.meta.encoding)?;
    evaluate::joint_and_larger_energies(model, candidates(planned, &geometry), pairs)
        .map_err(model_error)
}

/// The pair model's energy for every pair of `pairs` and grasp, against the shared labels.
pub fn direct(
    model: &EnergyModel,
    planned: &Planned,
    pairs: &PoseSet,
) -> Result<Scored, PlotError> {
    check(model, &planned.grasps, true)?;
    let geometry = planned.geometry(&model.meta.encoding)?;
    evaluate::pair_model_energies(model, candidates(planned, &geometry), pairs).map_err(model_error)
}

/// The F1 (with precision and recall) curve of `scored` against h, thinned for drawing, with
/// the model's threshold `chosen` marked.
pub fn threshold_curve(symbol: &str, what: &str, scored: &Scored, chosen: f64) -> ThresholdCurve {
    let points = sweep(&scored.energies, &scored.labels);
    let best_point = best(&points);
    let at_chosen = scored.at(chosen);
    // the drawn range: the central 98 % of the thresholds, and the chosen one
    let (lo, hi) = central(&points);
    let inside: Vec<SweepPoint> = points
        .into_iter()
        .filter(|p| p.h >= lo.min(chosen) && p.h <= hi.max(chosen))
        .collect();
    let keep = inside
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.scores.f1.total_cmp(&b.1.scores.f1).then(b.0.cmp(&a.0)))
        .map(|(i, _)| i);
    ThresholdCurve {
        symbol: symbol.into(),
        what: what.into(),
        points: thin(&inside, CURVE_POINTS, keep),
        chosen,
        at_chosen,
        best: best_point,
        samples: scored.labels.len(),
    }
}

/// The thresholds at the 1st and 99th percentile of a sweep's points.
fn central(points: &[SweepPoint]) -> (f64, f64) {
    if points.is_empty() {
        return (0.0, 0.0);
    }
    let last = points.len() - 1;
    (points[last / 100].h, points[last - last / 100].h)
}

/// The precision-recall curve of `predictor` on `scored`, its average precision, and its
/// operating point at `threshold`.
pub fn pr_curve(predictor: Predictor, scored: &Scored, threshold: f64) -> PrCurve {
    let points = sweep(&scored.energies, &scored.labels);
    PrCurve {
        predictor,
        auc: average_precision(&points),
        points: thin(&pr_points(&points), CURVE_POINTS, None),
        threshold,
        operating: scored.at(threshold),
        samples: scored.labels.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learning::thresholds::{Scores, best_f1};

    fn four() -> Scored {
        Scored {
            energies: vec![0.1, 0.2, 0.3, 0.4],
            labels: vec![true, false, true, false],
        }
    }

    #[test]
    fn a_pr_curve_of_four_scores_has_their_area_and_operating_point() {
        let c = pr_curve(Predictor::J, &four(), 0.35);
        assert!((c.auc - 5.0 / 6.0).abs() < 1e-12);
        assert_eq!(c.points.len(), 4);
        assert_eq!((c.operating.tp, c.operating.fp, c.operating.fn_), (2, 1, 0));
        assert_eq!(c.samples, 4);
    }

    #[test]
    fn a_threshold_curve_marks_the_chosen_threshold_and_the_best() {
        let s = four();
        let (h, best) = best_f1(&s.energies, &s.labels);
        let c = threshold_curve("h_f", "test", &s, h as f64);
        assert_eq!(c.at_chosen, best);
        assert_eq!(c.best.map(|b| b.h), Some(h as f64));
        assert!(
            c.points.iter().any(|p| p.h == h as f64),
            "the best point is drawn"
        );
        let off = threshold_curve("h_f", "test", &s, 0.25);
        assert_eq!(off.at_chosen, Scores::at(&s.energies, &s.labels, 0.25));
    }
}
