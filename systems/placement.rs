//! Placement sampling: object poses drawn on the table, clear of obstacles, as entities.

use bevy_ecs::prelude::*;

use crate::components::{ObjectPose, OnTable, PoseRequest};
use crate::geometry::poses::sample_poses;
use crate::resources::{CollisionScene, TablePlacements};

/// Turns each `PoseRequest` into object pose entities: `count` poses drawn with its seed, minus
/// those off the table or overlapping an obstacle.
pub fn sample_placements(
    mut commands: Commands,
    placements: Option<Res<TablePlacements>>,
    scene: Res<CollisionScene>,
    requests: Query<(Entity, &PoseRequest)>,
) {
    let Some(tp) = placements else { return };
    if tp.placements.is_empty() {
        return;
    }
    for (e, r) in &requests {
        let drawn = sample_poses(
            tp.placements.len(),
            &tp.workspace,
            r.count,
            tp.method,
            r.seed,
        );
        let poses: Vec<_> = drawn
            .into_iter()
            .filter_map(|t| {
                let pose = t.iso(&tp.placements[t.placement].pose);
                (scene.world.on_table(t.x, t.y) && scene.world.object_blocked(&pose).is_none())
                    .then_some((ObjectPose(pose), OnTable(t)))
            })
            .collect();
        commands.spawn_batch(poses);
        commands.entity(e).despawn();
    }
}
