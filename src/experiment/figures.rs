//! Classification figures as the paper's tables print them: precision, recall and F1 in percent,
//! with the counts they come from.

use crate::learning::thresholds::Scores;

/// P, R and F1 (percent, 0-100) with their true-positive, false-positive and false-negative
/// counts, so a reader can check one against the other.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Prf {
    /// Precision, percent.
    pub precision: f64,
    /// Recall, percent.
    pub recall: f64,
    /// F1, percent.
    pub f1: f64,
    /// True positives.
    pub tp: usize,
    /// False positives.
    pub fp: usize,
    /// False negatives (`fn` in JSON).
    #[serde(rename = "fn")]
    pub fn_: usize,
}

impl From<Scores> for Prf {
    fn from(s: Scores) -> Self {
        Self {
            precision: 100.0 * s.precision,
            recall: 100.0 * s.recall,
            f1: 100.0 * s.f1,
            tp: s.tp,
            fp: s.fp,
            fn_: s.fn_,
        }
    }
}

impl Prf {
    /// Three Markdown cells: ` P | R | F1 |`.
    pub fn cells(&self) -> String {
        format!(
            " {:.1} | {:.1} | {:.1} |",
            self.precision, self.recall, self.f1
        )
    }
}
