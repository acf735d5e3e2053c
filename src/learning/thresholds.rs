//! Thresholds by best F1: a sample is predicted positive when its energy is below `h`; `h` is the
//! value that maximises F1 on a labelled set (the paper's h_f, h_s and h_s').

/// Precision, recall and F1 with their counts.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Scores {
    /// True positives: predicted positive, labelled positive.
    pub tp: usize,
    /// False positives: predicted positive, labelled negative.
    pub fp: usize,
    /// False negatives: predicted negative, labelled positive (`fn` in JSON).
    #[serde(rename = "fn")]
    pub fn_: usize,
    /// tp / (tp + fp), in [0, 1].
    pub precision: f64,
    /// tp / (tp + fn), in [0, 1].
    pub recall: f64,
    /// Harmonic mean of precision and recall, in [0, 1].
    pub f1: f64,
}

impl Scores {
    /// Scores from counts; precision and recall of an empty denominator are 0.
    pub fn from_counts(tp: usize, fp: usize, fn_: usize) -> Self {
        let ratio = |a: usize, b: usize| if b == 0 { 0.0 } else { a as f64 / b as f64 };
        let precision = ratio(tp, tp + fp);
        let recall = ratio(tp, tp + fn_);
        let f1 = if precision + recall > 0.0 {
            2.0 * precision * recall / (precision + recall)
        } else {
            0.0
        };
        Self {
            tp,
            fp,
            fn_,
            precision,
            recall,
            f1,
        }
    }

    /// Scores of predictions "energy < h" against labels.
    pub fn at(energies: &[f32], labels: &[bool], h: f32) -> Self {
        let (mut tp, mut fp, mut fn_) = (0, 0, 0);
        for (&e, &l) in energies.iter().zip(labels) {
            match (e < h, l) {
                (true, true) => tp += 1,
                (true, false) => fp += 1,
                (false, true) => fn_ += 1,
                (false, false) => {}
            }
        }
        Self::from_counts(tp, fp, fn_)
    }
}

/// Calls `f(h, scores)` for every threshold that changes a prediction "energy < h", in
/// increasing `h`: one below the lowest energy (nothing predicted positive), the midpoint
/// between each two consecutive distinct energies, and one past the highest (everything
/// positive). Thresholds separate samples rather than sit on one. [`best_f1`] and the plots'
/// sweeps both walk these.
pub fn for_each_threshold(energies: &[f32], labels: &[bool], mut f: impl FnMut(f32, Scores)) {
    assert_eq!(energies.len(), labels.len());
    let positives = labels.iter().filter(|&&l| l).count();
    let mut order: Vec<usize> = (0..energies.len()).collect();
    order.sort_by(|&a, &b| energies[a].total_cmp(&energies[b]));
    let lowest = order.first().map_or(0.0, |&i| energies[i]);
    f(lowest - 1.0, Scores::from_counts(0, 0, positives));
    let (mut tp, mut fp) = (0usize, 0usize);
    let mut k = 0;
    while k < order.len() {
        // take every sample with this energy at once
        let e = energies[order[k]];
        while k < order.len() && energies[order[k]] == e {
            if labels[order[k]] {
                tp += 1
            } else {
                fp += 1
            }
            k += 1;
        }
        let next = order.get(k).map_or(e + 1.0, |&i| energies[i]);
        f(
            (e + next) / 2.0,
            Scores::from_counts(tp, fp, positives - tp),
        );
    }
}

/// The threshold with the best F1 on (`energies`, `labels`), and its scores, among the
/// thresholds of `for_each_threshold`; ties in F1 go to the lower threshold.
pub fn best_f1(energies: &[f32], labels: &[bool]) -> (f32, Scores) {
    let mut best: Option<(f32, Scores)> = None;
    for_each_threshold(energies, labels, |h, s| {
        if best.is_none_or(|(_, b)| s.f1 > b.f1) {
            best = Some((h, s));
        }
    });
    best.expect("the first threshold is always visited")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn separable_data_gets_f1_of_one() {
        let e = [0.1, 0.2, 0.3, 1.0, 2.0];
        let l = [true, true, true, false, false];
        let (h, s) = best_f1(&e, &l);
        assert!(h > 0.3 && h < 1.0);
        assert_eq!((s.tp, s.fp, s.fn_), (3, 0, 0));
        assert_eq!(s.f1, 1.0);
        assert_eq!(Scores::at(&e, &l, h), s);
    }

    #[test]
    fn the_best_threshold_beats_every_other() {
        // a deterministic, overlapping mix
        let n = 500;
        let e: Vec<f32> = (0..n).map(|i| ((i * 37 % 101) as f32) / 10.0).collect();
        let l: Vec<bool> = (0..n).map(|i| (i * 37 % 101) < 50 + (i % 7) * 5).collect();
        let (h, s) = best_f1(&e, &l);
        assert_eq!(
            Scores::at(&e, &l, h),
            s,
            "the returned scores are those of h"
        );
        for k in -10..120 {
            let t = k as f32 / 10.0 + 0.05;
            assert!(Scores::at(&e, &l, t).f1 <= s.f1 + 1e-12);
        }
    }

    #[test]
    fn counts_agree_with_precision_recall_and_f1() {
        let s = Scores::from_counts(30, 10, 20);
        assert!((s.precision - 0.75).abs() < 1e-12 && (s.recall - 0.6).abs() < 1e-12);
        assert!((s.f1 - 2.0 * 0.75 * 0.6 / 1.35).abs() < 1e-12);
        assert_eq!(Scores::from_counts(0, 0, 0).f1, 0.0);
    }
}
