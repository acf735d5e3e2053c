//! Queries out and answers in: one query entity per (object pose, grasp), then the verdicts
//! gathered onto the pose as its `Labels`.

use bevy_ecs::prelude::*;

use super::StageClock;
use crate::components::{
    ClearGrasp, Feasibility, GraspCandidate, GraspClearance, IkSolutions, InFlight, Labels,
    ObjectAt, ObjectPose, QueryOf, RobotState, ScoreOnly, WorldGrasp,
};
use crate::resources::{CollisionScene, StageTimes};

/// Object poses the labelling may start on: not in flight, not score-only.
type ToLabel = (Without<InFlight>, Without<ScoreOnly>);

/// Checks each new grasp candidate's gripper against the object once, in the object frame.
pub fn clear_grasps(
    mut commands: Commands,
    scene: Res<CollisionScene>,
    new: Query<(Entity, &GraspCandidate), Without<GraspClearance>>,
) {
    for (e, g) in &new {
        let contact = scene.world.gripper_object_contact(&g.pose, g.jaw);
        commands.entity(e).insert(GraspClearance(contact));
    }
}

/// Spawns a query for every grasp at every object pose that has no labels yet (or whose pose
/// moved since it was labelled), except poses marked `ScoreOnly`. A grasp whose gripper meets the
/// object in the object's frame is answered at once: blocked at every pose.
pub fn spawn_queries(
    mut commands: Commands,
    grasps: Query<(&GraspCandidate, &GraspClearance)>,
    poses: Query<(Entity, Ref<ObjectPose>, Has<Labels>), ToLabel>,
    times: Option<ResMut<StageTimes>>,
) {
    let _clock = StageClock::start("spawn", times);
    for (e, pose, labelled) in &poses {
        if labelled && !pose.is_changed() {
            continue;
        }
        let query = |g: &GraspCandidate, verdict| {
            (
                QueryOf {
                    pose: e,
                    grasp: g.id,
                },
                WorldGrasp {
                    tcp: pose.0 * g.pose,
                    jaw: g.jaw,
                },
                ObjectAt(Some(pose.0)),
                IkSolutions::default(),
                RobotState::default(),
                verdict,
            )
        };
        let clear: Vec<_> = grasps
            .iter()
            .filter(|(_, c)| c.is_clear())
            .map(|(g, _)| (query(g, Feasibility::Pending), ClearGrasp))
            .collect();
        let blocked: Vec<_> = grasps
            .iter()
            .filter_map(|(g, c)| Some(query(g, Feasibility::GripperBlocked { pair: c.0? })))
            .collect();
        commands.spawn_batch(clear);
        commands.spawn_batch(blocked);
        commands.entity(e).insert(InFlight).remove::<Labels>();
    }
}

/// Moves each answered query's verdict onto its pose's `Labels`, and despawns the query.
pub fn gather_labels(
    mut commands: Commands,
    grasps: Query<&GraspCandidate>,
    mut queries: Query<(Entity, &QueryOf, &Feasibility, &mut RobotState)>,
    mut poses: Query<(Entity, &mut ObjectPose), With<InFlight>>,
    times: Option<ResMut<StageTimes>>,
) {
    let _clock = StageClock::start("label", times);
    let n = grasps.iter().map(|g| g.id as usize + 1).max().unwrap_or(0);
    let mut labels: std::collections::HashMap<Entity, Labels> = Default::default();
    let mut answered = Vec::new();
    for (qe, qo, f, mut state) in &mut queries {
        if matches!(f, Feasibility::Pending) {
            continue;
        }
        let l = labels.entry(qo.pose).or_insert_with(|| Labels {
            feasible: vec![false; n],
            q: vec![None; n],
        });
        if f.is_feasible() {
            l.feasible[qo.grasp as usize] = true;
            // the query is despawned below: its configuration moves onto the labels
            l.q[qo.grasp as usize] = Some(std::mem::take(&mut state.q));
        }
        answered.push(qe);
    }
    // last row first: each removal then takes its table's last row and moves no other entity
    // into the hole (the queries of a batch fill the ends of their tables)
    for qe in answered.into_iter().rev() {
        commands.entity(qe).despawn();
    }
    for (pe, mut pose) in &mut poses {
        if let Some(l) = labels.remove(&pe) {
            commands.entity(pe).insert(l).remove::<InFlight>();
            // labelling is not a move: keep the pose from looking changed next tick
            pose.bypass_change_detection();
        }
    }
}
