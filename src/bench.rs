//! `sharedgrasp bench`: timings printed as JSON, measured in one process on the same inputs, so
//! that methods compare as ratios on a noisy machine.

use std::path::Path;

use crate::components::Method;
use crate::robot::PackageMap;
use crate::scenario::{LoadedScenario, ScenarioError};

/// Method A against J^O on the same pose pairs.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SharedBench {
    pub candidates: usize,
    pub pairs: usize,
    /// Mean time of A to its answer, milliseconds.
    pub a_ms: f64,
    /// Mean time of J^O to a verified answer, milliseconds.
    pub j_ms: f64,
    pub j_over_a: f64,
    /// J^O's first pick truly shared, of the pairs A found a shared grasp for (the paper's S_G).
    pub j_first_shared: f64,
    /// Candidates J^O verified per answer, on average.
    pub j_verified: f64,
    /// Pairs with a shared grasp (A) and pairs J^O answered.
    pub a_answered: usize,
    pub j_answered: usize,
    pub threads: usize,
}

/// Draws `pairs` pose pairs of `loaded` (stream `bench/shared`) and times A and J^O on each, J^O
/// with the feasibility model in `model`.
pub fn shared(
    loaded: &LoadedScenario,
    packages: &PackageMap,
    model: &Path,
    pairs: usize,
) -> Result<SharedBench, ScenarioError> {
    let mut search = loaded.shared_search_with_model(packages, model)?;
    let robot = loaded.robot(packages)?;
    let world = loaded.collision_world(&robot, Some(loaded.gripper()?))?;
    let placements = loaded.table_placements()?;
    let poses = crate::dataset::draw(loaded, &world, &placements, "bench/shared", 2 * pairs)?;
    let bad = |e: crate::shared::SearchError| loaded.invalid_field("bench", e.to_string());
    let (first, second) = (&poses[0].1, &poses[1.min(poses.len() - 1)].1);
    // warm both paths (allocations, caches) before timing
    for m in [Method::A, Method::JO] {
        search.query(first, second, m, 0).map_err(bad)?;
    }
    let (mut a_ms, mut j_ms, mut verified) = (0.0, 0.0, 0u64);
    let (mut a_answered, mut j_answered, mut first_ok) = (0, 0, 0);
    for k in 0..pairs {
        let (init, goal) = (&poses[2 * k].1, &poses[2 * k + 1].1);
        let a = search.query(init, goal, Method::A, k as u64).map_err(bad)?;
        let j = search
            .query(init, goal, Method::JO, k as u64)
            .map_err(bad)?;
        a_ms += a.time_ms;
        j_ms += j.time_ms;
        verified += j.verified as u64;
        j_answered += j.selected.is_some() as usize;
        if !a.shared.is_empty() {
            a_answered += 1;
            first_ok += j.first_shared as usize;
        }
    }
    let n = pairs.max(1) as f64;
    Ok(SharedBench {
        candidates: search.candidates(),
        pairs,
        a_ms: a_ms / n,
        j_ms: j_ms / n,
        j_over_a: j_ms / a_ms.max(1e-12),
        j_first_shared: first_ok as f64 / a_answered.max(1) as f64,
        j_verified: verified as f64 / n,
        a_answered,
        j_answered,
        threads: rayon::current_num_threads(),
    })
}
