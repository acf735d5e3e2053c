//! Energy scoring: every object pose that needs energies, in one batched forward pass.

use bevy_ecs::prelude::*;

use super::StageClock;
use crate::components::{ObjectPose, OnTable, PoseEnergies};
use crate::resources::{EnergyModelResource, StageTimes};

/// Gathers every object pose (with its placement) that has no energies yet, or moved since it
/// got them, scores all of them in one pass of the network, and writes `PoseEnergies` back.
pub fn score_energies(
    mut commands: Commands,
    model: Option<Res<EnergyModelResource>>,
    poses: Query<(Entity, Ref<ObjectPose>, &OnTable, Has<PoseEnergies>)>,
    times: Option<ResMut<StageTimes>>,
) {
    let Some(model) = model else { return };
    let todo: Vec<(Entity, (crate::math::Iso, usize))> = poses
        .iter()
        .filter(|(_, p, _, scored)| !scored || p.is_changed())
        .map(|(e, p, t, _)| (e, (p.0, t.0.placement)))
        .collect();
    if todo.is_empty() {
        return;
    }
    let _clock = StageClock::start("energy", times);
    let batch: Vec<_> = todo.iter().map(|(_, pp)| *pp).collect();
    let energies = model.scorer.energies(&batch);
    let n = energies.len() / todo.len();
    for ((e, _), chunk) in todo.iter().zip(energies.chunks_exact(n.max(1))) {
        commands.entity(*e).insert(PoseEnergies(chunk.to_vec()));
    }
}
