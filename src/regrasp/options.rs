//! The `regrasp` section of a scenario: how tasks with no shared grasp are planned through
//! intermediate placements.

use crate::validate::FieldError;

/// The most intermediate placements a sequence may have: the search goes breadth first over
/// 1 and 2.
pub const MAX_STEPS: usize = 2;

/// The most intermediate pose candidates one task may sample.
pub const MAX_CANDIDATES: usize = 4096;

/// How a task with no shared grasp is planned through intermediate placements (defaults in
/// brackets). Ranges: see [`RegraspOptions::validate`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RegraspOptions {
    /// Most intermediate placements in a sequence, 0 to [`MAX_STEPS`] (2); 0 turns regrasping
    /// off.
    pub max_steps: usize,
    /// Intermediate pose candidates sampled per task over every stable placement and the
    /// workspace, 1 to [`MAX_CANDIDATES`] (32).
    pub candidates: usize,
    /// Energy-guided search: the best-ranked sequences verified analytically at each number of
    /// regrasps before the search moves on to more regrasps, >= 1 (8).
    pub verify: usize,
    /// Energy-guided search: the grasps of one pose pair tried by joint energy before the pair
    /// counts as unconnected, >= 1 (4).
    pub grasps_per_edge: usize,
    /// Energy-guided search: an intermediate pose is scored only at the grasps among the
    /// `top_grasps` lowest in energy at the initial or at the goal pose, >= 1 (8); a second
    /// intermediate pose is scored at every grasp.
    pub top_grasps: usize,
    /// Energy-guided search: once its ranked sequences of a length are spent, go on with the
    /// analytic search over the same candidates at that length before trying more regrasps
    /// (true): misses of the model then cost time, never success or a regrasp more.
    pub fallback: bool,
    /// Fewest regrasps first, then the shortest time: the search goes on past its first plan
    /// until `shortest_of` verified sequences with that many regrasps have planned (or the
    /// search or the planner's `max_attempts` runs out), and keeps the plan whose trajectory is
    /// shortest in time, >= 1 (3; 1 keeps the first that plans).
    pub shortest_of: usize,
    /// Mixed into each task's seed for the candidates' draw and the stages' planning (0).
    pub seed: u64,
}

impl Default for RegraspOptions {
    fn default() -> Self {
        Self {
            max_steps: 2,
            candidates: 32,
            verify: 8,
            grasps_per_edge: 4,
            top_grasps: 8,
            fallback: true,
            shortest_of: 3,
            seed: 0,
        }
    }
}

impl RegraspOptions {
    /// `max_steps` at most [`MAX_STEPS`], `candidates` in 1..=[`MAX_CANDIDATES`], the counts
    /// at least 1.
    pub fn validate(&self) -> Result<(), FieldError> {
        if self.max_steps > MAX_STEPS {
            return Err(FieldError::new(
                "max_steps",
                format!("must be at most {MAX_STEPS}, got {}", self.max_steps),
            ));
        }
        if !(1..=MAX_CANDIDATES).contains(&self.candidates) {
            return Err(FieldError::new(
                "candidates",
                format!("must lie in [1, {MAX_CANDIDATES}], got {}", self.candidates),
            ));
        }
        for (field, v) in [
            ("verify", self.verify),
            ("grasps_per_edge", self.grasps_per_edge),
            ("top_grasps", self.top_grasps),
            ("shortest_of", self.shortest_of),
        ] {
            if v == 0 {
                return Err(FieldError::new(field, "must be at least 1, got 0"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn out_of_range_options_name_their_field() {
        assert!(RegraspOptions::default().validate().is_ok());
        let bad = [
            (
                RegraspOptions {
                    max_steps: 3,
                    ..Default::default()
                },
                "max_steps",
            ),
            (
                RegraspOptions {
                    candidates: 0,
                    ..Default::default()
                },
                "candidates",
            ),
            (
                RegraspOptions {
                    candidates: 5000,
                    ..Default::default()
                },
                "candidates",
            ),
            (
                RegraspOptions {
                    verify: 0,
                    ..Default::default()
                },
                "verify",
            ),
            (
                RegraspOptions {
                    grasps_per_edge: 0,
                    ..Default::default()
                },
                "grasps_per_edge",
            ),
            (
                RegraspOptions {
                    top_grasps: 0,
                    ..Default::default()
                },
                "top_grasps",
            ),
            (
                RegraspOptions {
                    shortest_of: 0,
                    ..Default::default()
                },
                "shortest_of",
            ),
        ];
        for (o, field) in bad {
            assert_eq!(o.validate().unwrap_err().field, field);
        }
    }
}
