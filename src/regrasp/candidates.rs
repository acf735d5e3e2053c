//! Intermediate poses: stable placements moved in SE(2) over the workspace, clear of the
//! obstacles, as the task poses are drawn.

use crate::collision::CollisionWorld;
use crate::geometry::poses::{SampleMethod, TablePose, Workspace, sample_poses};
use crate::math::Iso;

/// `n` object poses (world frame) over every placement of `placements` (canonical poses) and
/// the workspace, each on the table and overlapping no body of `world`; fewer when even 64
/// draws per pose leave too few clear. Deterministic for `seed`.
pub fn intermediate_poses(
    world: &CollisionWorld,
    placements: &[Iso],
    workspace: &Workspace,
    n: usize,
    seed: u64,
) -> Vec<(TablePose, Iso)> {
    if placements.is_empty() || n == 0 {
        return Vec::new();
    }
    let mut factor = 1;
    loop {
        let drawn = sample_poses(
            placements.len(),
            workspace,
            n * factor + 8,
            SampleMethod::Uniform,
            seed,
        );
        let kept: Vec<(TablePose, Iso)> = drawn
            .into_iter()
            .filter_map(|tp| {
                let pose = tp.iso(&placements[tp.placement]);
                (world.on_table(tp.x, tp.y) && world.object_blocked(&pose).is_none())
                    .then_some((tp, pose))
            })
            .take(n)
            .collect();
        if kept.len() == n || factor >= 64 {
            return kept;
        }
        factor *= 4;
    }
}
