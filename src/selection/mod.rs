//! How a task picks its grasp between two object poses: A and R from the poses' labels
//! ([`select_labelled`]), J^R and J^O from their energies, verified one candidate at a time
//! ([`select_predicted`]). Each answer is the grasps shared (or predicted shared), the order the
//! method tries candidates in, and its pick.

mod labelled;
mod method;
mod predicted;

pub use labelled::{PoseLabels, select_labelled};
pub use method::Method;
pub use predicted::{Candidate, select_predicted};

/// A method's answer for one task.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Selection {
    /// Grasp ids feasible at both poses (for J^R and J^O: predicted shared), in id order.
    pub shared: Vec<u32>,
    /// The candidates in the order the method tries them.
    pub order: Vec<u32>,
    /// The method's pick.
    pub pick: Pick,
}

/// A method's pick, with its two configurations when the grasp is truly shared.
///
/// For A the pick is shared by construction; R's is unchecked (`shared` says whether it is); J^R
/// and J^O verify their candidates in order and pick the first that passes.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Pick {
    /// The picked grasp id.
    pub id: Option<u32>,
    /// Whether the pick is feasible at both poses.
    pub shared: bool,
    /// Its configuration at the initial pose (joint values, chain order).
    pub init_q: Option<Vec<f64>>,
    /// Its configuration at the goal pose.
    pub goal_q: Option<Vec<f64>>,
    /// The method's first candidate.
    pub first: Option<u32>,
    /// Whether the first candidate is truly shared (the paper's S_G).
    pub first_shared: bool,
    /// Candidates verified with IK and collision before the answer (J methods).
    pub verified: u32,
}
