//! Energy scoring: every object pose that needs energies, in one batched forward pass.

use bevy_ecs::prelude::*;

use super::StageClock;
use crate::components::{ObjectPose, OnTable, PoseEnergies, ScoreGrasps};
use crate::resources::{EnergyModelResource, StageTimes};

/// What the energy system reads of a pose.
type PoseIn = (
    Entity,
    Ref<'static, ObjectPose>,
    &'static OnTable,
    Has<PoseEnergies>,
    Option<&'static ScoreGrasps>,
);

/// A pose to score: its entity, (pose, placement), and the grasps it is limited to.
type Todo<'a> = (Entity, (crate::math::Iso, usize), Option<&'a ScoreGrasps>);

/// Gathers every object pose (with its placement) that has no energies yet, or moved since it
/// got them, scores all of them in one pass of the network (poses limited by `ScoreGrasps` in
/// one pass per run of poses with the same grasps), and writes `PoseEnergies` back.
pub fn score_energies(
    mut commands: Commands,
    model: Option<Res<EnergyModelResource>>,
    poses: Query<PoseIn>,
    times: Option<ResMut<StageTimes>>,
) {
    let Some(model) = model else { return };
    let todo: Vec<Todo> = poses
        .iter()
        .filter(|(_, p, _, scored, _)| !scored || p.is_changed())
        .map(|(e, p, t, _, only)| (e, (p.0, t.0.placement), only))
        .collect();
    if todo.is_empty() {
        return;
    }
    let _clock = StageClock::start("energy", times);
    let (whole, limited): (Vec<Todo>, Vec<Todo>) = todo.into_iter().partition(|t| t.2.is_none());
    let mut write = |group: &[Todo], energies: Vec<f32>| {
        let n = energies.len() / group.len().max(1);
        for ((e, ..), chunk) in group.iter().zip(energies.chunks_exact(n.max(1))) {
            commands.entity(*e).insert(PoseEnergies(chunk.to_vec()));
        }
    };
    if !whole.is_empty() {
        let batch: Vec<_> = whole.iter().map(|(_, pp, _)| *pp).collect();
        write(&whole, model.scorer.energies(&batch));
    }
    for group in limited.chunk_by(|a, b| a.2 == b.2) {
        let batch: Vec<_> = group.iter().map(|(_, pp, _)| *pp).collect();
        let rows = &group[0].2.expect("limited poses").0;
        write(group, model.scorer.energies_of(&batch, rows));
    }
}
