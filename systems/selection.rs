//! Shared grasps of each task, and the grasp its method picks: the systems gather each task's
//! labels or energies, call [`crate::selection`] and write its answer back.

use bevy_ecs::prelude::*;
use rayon::prelude::*;

use super::StageClock;
use crate::collision::Scratch;
use crate::components::{
    GraspCandidate, GraspClearance, GraspOrder, Labels, ObjectPose, PickPlaceTask, PoseEnergies,
    SelectedGrasp, SharedGrasps,
};
use crate::resources::{CollisionScene, EnergyModelResource, Kinematics, StageTimes};
use crate::selection::{Candidate, PoseLabels, Selection, select_labelled, select_predicted};

/// What the selection systems write on a task.
type TaskOut = (
    &'static PickPlaceTask,
    &'static mut SharedGrasps,
    &'static mut SelectedGrasp,
    Option<&'static mut GraspOrder>,
);

fn write_back(
    new: Selection,
    shared: &mut Mut<SharedGrasps>,
    selected: &mut Mut<SelectedGrasp>,
    order: Option<&mut Mut<GraspOrder>>,
) {
    let sel = SelectedGrasp(new.pick);
    // write only what changed, so hosts watching for changes see real ones
    if **selected != sel {
        **selected = sel;
    }
    if shared.0 != new.shared {
        shared.0 = new.shared;
    }
    if let Some(o) = order
        && o.0 != new.order
    {
        o.0 = new.order;
    }
}

fn pose_labels(l: &Labels) -> PoseLabels<'_> {
    PoseLabels {
        feasible: &l.feasible,
        q: &l.q,
    }
}

/// For every A or R task whose two poses are labelled: the grasps feasible at both, the method's
/// order and its pick.
pub fn select_labelled_tasks(
    grasps: Query<&GraspCandidate>,
    labels: Query<&Labels>,
    mut tasks: Query<TaskOut>,
    times: Option<ResMut<StageTimes>>,
) {
    let _clock = StageClock::start("select", times);
    let n = grasps.iter().count();
    for (task, mut shared, mut selected, mut order) in &mut tasks {
        if task.method.predicts() {
            continue;
        }
        let (Ok(a), Ok(b)) = (labels.get(task.init), labels.get(task.goal)) else {
            continue;
        };
        let new = select_labelled(task.method, pose_labels(a), pose_labels(b), n, task.seed);
        write_back(new, &mut shared, &mut selected, order.as_mut());
    }
}

/// For every J^R or J^O task that is new or whose poses have new energies: the grasps predicted
/// shared (joint energy below h_s), in the method's order, each verified with IK and collision
/// at both poses until one passes. Tasks run in parallel.
#[allow(clippy::too_many_arguments)]
pub fn select_predicted_tasks(
    kin: Res<Kinematics>,
    scene: Res<CollisionScene>,
    model: Option<Res<EnergyModelResource>>,
    grasps: Query<(&GraspCandidate, Option<&GraspClearance>)>,
    poses: Query<(&ObjectPose, Ref<PoseEnergies>)>,
    mut tasks: Query<(
        Ref<PickPlaceTask>,
        &mut SharedGrasps,
        &mut SelectedGrasp,
        Option<&mut GraspOrder>,
    )>,
    times: Option<ResMut<StageTimes>>,
) {
    let Some(model) = model else { return };
    let _clock = StageClock::start("select", times);
    let h_s = model.thresholds.h_s as f32;
    let checker = scene.checker(&kin);
    let candidates = super::by_grasp_id(grasps.iter().map(|(g, c)| {
        let clear = c.is_some_and(GraspClearance::is_clear);
        (
            g.id,
            Candidate {
                pose: g.pose,
                jaw: g.jaw,
                clear,
            },
        )
    }));
    let mut work: Vec<_> = tasks
        .iter_mut()
        .filter(|(task, ..)| task.method.predicts())
        .filter_map(|t| {
            let (Ok(a), Ok(b)) = (poses.get(t.0.init), poses.get(t.0.goal)) else {
                return None;
            };
            let fresh = a.1.is_changed() || b.1.is_changed() || t.0.is_changed();
            fresh.then(|| (t, (a.0.0, a.1.0.clone()), (b.0.0, b.1.0.clone())))
        })
        .collect();
    let results: Vec<Selection> = work
        .par_iter()
        .map_init(
            Scratch::default,
            |scratch, ((task, ..), (pa, ea), (pb, eb))| {
                select_predicted(task.method, task.seed, (ea, eb), h_s, &candidates, |c| {
                    c.reach_both(&checker, (pa, pb), scratch)
                })
            },
        )
        .collect();
    for (((_, shared, selected, order), ..), new) in work.iter_mut().zip(results) {
        write_back(new, shared, selected, order.as_mut());
    }
}
