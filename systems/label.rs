//! Queries out and answers in: one query entity per (object pose, grasp), then the verdicts
//! gathered onto the pose as its `Labels`.

use bevy_ecs::prelude::*;

use super::StageClock;
use crate::components::{
    ClearGrasp, Feasibility, GraspCandidate, GraspClearance, IkSolutions, InFlight, Labels,
    ObjectAt, ObjectPose, QueryOf, RobotState, ScoreOnly, WorldGrasp,
};
use crate::resources::{CollisionScene, QueryPool, StageTimes};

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

/// What `spawn_queries` rewrites of an idle query to give it its next (pose, grasp).
type Slot = (
    &'static mut QueryOf,
    &'static mut WorldGrasp,
    &'static mut ObjectAt,
    &'static mut IkSolutions,
    &'static mut RobotState,
    &'static mut Feasibility,
);

/// Makes a query for every grasp at every object pose that has no labels yet (or whose pose
/// moved since it was labelled), except poses marked `ScoreOnly`: idle queries of the
/// [`QueryPool`] are given their next pair in place, and new ones spawned for the rest. A grasp
/// whose gripper meets the object in the object's frame is answered at once: blocked at every
/// pose.
pub fn spawn_queries(
    mut commands: Commands,
    grasps: Query<(&GraspCandidate, &GraspClearance)>,
    poses: Query<(Entity, Ref<ObjectPose>, Has<Labels>), ToLabel>,
    mut slots: Query<Slot>,
    mut pool: Option<ResMut<QueryPool>>,
    times: Option<ResMut<StageTimes>>,
) {
    let _clock = StageClock::start("spawn", times);
    for (e, pose, labelled) in &poses {
        if labelled && !pose.is_changed() {
            continue;
        }
        let (mut clear, mut blocked) = (Vec::new(), Vec::new());
        for (g, c) in &grasps {
            let of = QueryOf {
                pose: e,
                grasp: g.id,
            };
            let at = WorldGrasp {
                tcp: pose.0 * g.pose,
                jaw: g.jaw,
            };
            let verdict =
                c.0.map_or(Feasibility::Pending, |pair| Feasibility::GripperBlocked {
                    pair,
                });
            let idle = pool.as_mut().map(|p| {
                if c.is_clear() {
                    &mut p.clear
                } else {
                    &mut p.blocked
                }
            });
            // a pooled entity the host has despawned since is passed over
            let slot = idle
                .and_then(|idle| std::iter::from_fn(|| idle.pop()).find(|&q| slots.contains(q)));
            if let Some((mut q, mut w, mut o, mut sols, mut state, mut f)) =
                slot.and_then(|q| slots.get_mut(q).ok())
            {
                (*q, *w, o.0, *f) = (of, at, Some(pose.0), verdict);
                // emptied, the allocation kept (IK sets the joint count when it fills it)
                sols.0.clear(0);
                state.q.clear();
                continue;
            }
            let fresh = (
                of,
                at,
                ObjectAt(Some(pose.0)),
                IkSolutions::default(),
                RobotState::default(),
                verdict,
            );
            if c.is_clear() {
                clear.push((fresh, ClearGrasp));
            } else {
                blocked.push(fresh);
            }
        }
        commands.spawn_batch(clear);
        commands.spawn_batch(blocked);
        commands.entity(e).insert(InFlight).remove::<Labels>();
    }
}

/// Moves each answered query's verdict onto its pose's `Labels`; the query then goes idle into
/// the [`QueryPool`], or is despawned where the pool is full or absent.
pub fn gather_labels(
    mut commands: Commands,
    grasps: Query<&GraspCandidate>,
    mut queries: Query<(
        Entity,
        &QueryOf,
        &mut Feasibility,
        &mut RobotState,
        Has<ClearGrasp>,
    )>,
    mut poses: Query<(Entity, &mut ObjectPose), With<InFlight>>,
    mut pool: Option<ResMut<QueryPool>>,
    times: Option<ResMut<StageTimes>>,
) {
    let _clock = StageClock::start("label", times);
    let n = grasps.iter().map(|g| g.id as usize + 1).max().unwrap_or(0);
    // each pose's labels, and where they lie by pose; a pose's queries mostly follow one
    // another (spawned or handed out pose by pose), so the last pose's place is tried first
    let mut labels: Vec<Option<Labels>> = Vec::new();
    let mut place: bevy_ecs::entity::EntityHashMap<usize> = Default::default();
    let mut last: Option<(Entity, usize)> = None;
    let mut surplus = Vec::new();
    for (qe, qo, mut f, mut state, clear) in &mut queries {
        if matches!(*f, Feasibility::Pending | Feasibility::Idle) {
            continue;
        }
        let i = match last {
            Some((pose, i)) if pose == qo.pose => i,
            _ => {
                let i = *place.entry(qo.pose).or_insert_with(|| {
                    labels.push(Some(Labels {
                        feasible: vec![false; n],
                        q: vec![None; n],
                    }));
                    labels.len() - 1
                });
                last = Some((qo.pose, i));
                i
            }
        };
        let l = labels[i].as_mut().expect("taken only below");
        if f.is_feasible() {
            l.feasible[qo.grasp as usize] = true;
            // the query is done with: its configuration moves onto the labels
            l.q[qo.grasp as usize] = Some(std::mem::take(&mut state.q));
        }
        *f = Feasibility::Idle;
        match pool.as_mut().filter(|p| p.len() < QueryPool::CAP) {
            Some(p) if clear => p.clear.push(qe),
            Some(p) => p.blocked.push(qe),
            None => surplus.push(qe),
        }
    }
    // last row first: each removal then takes its table's last row and moves no other entity
    // into the hole (the queries of a batch fill the ends of their tables)
    for qe in surplus.into_iter().rev() {
        commands.entity(qe).despawn();
    }
    for (pe, mut pose) in &mut poses {
        if let Some(l) = place.get(&pe).and_then(|&i| labels[i].take()) {
            commands.entity(pe).insert(l).remove::<InFlight>();
            // labelling is not a move: keep the pose from looking changed next tick
            pose.bypass_change_detection();
        }
    }
}
