//! The four ways a task picks its grasp (the paper's A, R, J^R and J^O).

/// How a task picks its grasp.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Method {
    /// The paper's A: a random grasp among those feasible at both poses (every candidate checked
    /// with IK and collision at both).
    A,
    /// The paper's R: a uniformly random candidate, unchecked.
    R,
    /// J^R: a random grasp among those the energy model predicts shared, verified with IK and
    /// collision at both poses; the next random one on failure.
    JR,
    /// J^O: the predicted shared grasps by joint energy, lowest first, each verified in turn.
    JO,
}

impl Method {
    /// Whether the method scores energies instead of checking every candidate.
    pub fn predicts(self) -> bool {
        matches!(self, Self::JR | Self::JO)
    }
}
