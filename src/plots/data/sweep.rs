//! Threshold sweeps of "energy < h" predictions: precision, recall and F1 at every threshold that
//! changes a prediction, the precision-recall curve they trace and the area under it.

use crate::learning::thresholds::{Scores, for_each_threshold};

/// The scores of "energy < h" at one threshold `h`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SweepPoint {
    /// The threshold: a sample is predicted positive when its energy is below it.
    pub h: f64,
    /// Precision, recall and F1 there.
    pub scores: Scores,
}

/// Scores at every threshold that changes the prediction, in increasing `h` (see
/// [`for_each_threshold`]): the candidates of [`crate::learning::thresholds::best_f1`], so the
/// sweep's F1 maximum sits at its threshold.
pub fn sweep(energies: &[f32], labels: &[bool]) -> Vec<SweepPoint> {
    let n = energies.len().min(labels.len());
    let mut out = Vec::new();
    for_each_threshold(&energies[..n], &labels[..n], |h, scores| {
        out.push(SweepPoint {
            h: h as f64,
            scores,
        })
    });
    out
}

/// The sweep's point of best F1 (the first, lowest `h`, on ties).
pub fn best(points: &[SweepPoint]) -> Option<SweepPoint> {
    points
        .iter()
        .copied()
        .reduce(|b, p| if p.scores.f1 > b.scores.f1 { p } else { b })
}

/// The precision-recall curve of a sweep: (recall, precision) at each threshold that predicts
/// something positive, recall non-decreasing.
pub fn pr_points(points: &[SweepPoint]) -> Vec<(f64, f64)> {
    points
        .iter()
        .filter(|p| p.scores.tp + p.scores.fp > 0)
        .map(|p| (p.scores.recall, p.scores.precision))
        .collect()
}

/// The area under the precision-recall curve as average precision: the sum over thresholds of
/// the recall gained times the precision there (0 without positives).
pub fn average_precision(points: &[SweepPoint]) -> f64 {
    let mut area = 0.0;
    let mut recall = 0.0;
    for p in points {
        area += (p.scores.recall - recall) * p.scores.precision;
        recall = p.scores.recall;
    }
    area
}

/// At most `max` (at least 2) of `items`, evenly spread by index, the first and last kept, and
/// `keep` (an index) kept too: a curve thinned for drawing.
pub fn thin<T: Clone>(items: &[T], max: usize, keep: Option<usize>) -> Vec<T> {
    let max = max.max(2);
    if items.len() <= max {
        return items.to_vec();
    }
    let last = items.len() - 1;
    let mut idx: Vec<usize> = (0..max).map(|i| i * last / (max - 1)).collect();
    if let Some(k) = keep.filter(|&k| k <= last) {
        idx.push(k);
    }
    idx.sort_unstable();
    idx.dedup();
    idx.into_iter().map(|i| items[i].clone()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learning::thresholds::best_f1;

    #[test]
    fn four_known_scores_give_the_known_curve() {
        let e = [0.1, 0.2, 0.3, 0.4];
        let l = [true, false, true, false];
        let s = sweep(&e, &l);
        let counts: Vec<_> = s
            .iter()
            .map(|p| (p.scores.tp, p.scores.fp, p.scores.fn_))
            .collect();
        assert_eq!(
            counts,
            [(0, 0, 2), (1, 0, 1), (1, 1, 1), (2, 1, 0), (2, 2, 0)]
        );
        let pr = pr_points(&s);
        let want = [(0.5, 1.0), (0.5, 0.5), (1.0, 2.0 / 3.0), (1.0, 0.5)];
        assert_eq!(pr.len(), want.len());
        for (a, b) in pr.iter().zip(want) {
            assert!(
                (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12,
                "{a:?}"
            );
        }
        // 0.5 * 1 + 0.5 * 2/3
        assert!((average_precision(&s) - 5.0 / 6.0).abs() < 1e-12);
        for p in &s[1..] {
            assert_eq!(Scores::at(&e, &l, p.h as f32), p.scores, "h {}", p.h);
        }
    }

    #[test]
    fn the_f1_maximum_is_at_the_best_f1_threshold() {
        let n = 300;
        let e: Vec<f32> = (0..n).map(|i| ((i * 53 % 97) as f32) / 9.0).collect();
        let l: Vec<bool> = (0..n).map(|i| (i * 53 % 97) < 40 + (i % 5) * 6).collect();
        let (h, s) = best_f1(&e, &l);
        let b = best(&sweep(&e, &l)).unwrap();
        assert_eq!(b.h, h as f64);
        assert_eq!(b.scores, s);
    }

    #[test]
    fn ties_and_empty_inputs_are_handled() {
        let s = sweep(&[1.0, 1.0, 2.0], &[true, false, true]);
        assert_eq!(
            s.len(),
            3,
            "one threshold per distinct energy, plus the first"
        );
        assert_eq!(sweep(&[], &[]).len(), 1);
        assert_eq!(average_precision(&sweep(&[0.5], &[false])), 0.0);
    }

    #[test]
    fn thinning_keeps_the_ends_and_the_asked_index() {
        let v: Vec<usize> = (0..1000).collect();
        let t = thin(&v, 10, Some(333));
        assert_eq!(t.first(), Some(&0));
        assert_eq!(t.last(), Some(&999));
        assert!(t.contains(&333) && t.len() <= 11);
        assert_eq!(thin(&v[..5], 10, None), v[..5].to_vec());
    }
}
