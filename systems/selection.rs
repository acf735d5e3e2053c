//! Shared grasps of each task, and the grasp its method picks: A and R from the poses' labels,
//! J^R and J^O from their energies, verified one candidate at a time.

use bevy_ecs::prelude::*;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::collision::Scratch;
use crate::components::{
    GraspCandidate, GraspClearance, GraspOrder, Labels, Method, ObjectPose, PickPlaceTask,
    PoseEnergies, SelectedGrasp, SharedGrasps,
};
use crate::learning::predict::{energy_order, predicted_shared};
use crate::resources::{EnergyModelResource, Kinematics, Scene};

/// What the selection systems write on a task.
type TaskOut = (
    &'static PickPlaceTask,
    &'static mut SharedGrasps,
    &'static mut SelectedGrasp,
    Option<&'static mut GraspOrder>,
);

fn write_back(
    new: (Vec<u32>, Vec<u32>, SelectedGrasp),
    shared: &mut Mut<SharedGrasps>,
    selected: &mut Mut<SelectedGrasp>,
    order: Option<&mut Mut<GraspOrder>>,
) {
    let (ids, ord, sel) = new;
    // write only what changed, so hosts watching for changes see real ones
    if **selected != sel {
        **selected = sel;
    }
    if shared.0 != ids {
        shared.0 = ids;
    }
    if let Some(o) = order
        && o.0 != ord
    {
        o.0 = ord;
    }
}

/// For every A or R task whose two poses are labelled: the grasps feasible at both, the method's
/// order and its pick.
pub fn select_grasps(
    grasps: Query<&GraspCandidate>,
    labels: Query<&Labels>,
    mut tasks: Query<TaskOut>,
    times: Option<ResMut<crate::resources::StageTimes>>,
) {
    let started = std::time::Instant::now();
    let n = grasps.iter().count();
    for (task, mut shared, mut selected, mut order) in &mut tasks {
        if task.method.predicts() {
            continue;
        }
        let (Ok(a), Ok(b)) = (labels.get(task.init), labels.get(task.goal)) else {
            continue;
        };
        let ids: Vec<u32> = (0..a.feasible.len().min(b.feasible.len()))
            .filter(|&i| a.feasible[i] && b.feasible[i])
            .map(|i| i as u32)
            .collect();
        let mut ord = match task.method {
            Method::R => (0..n as u32).collect(),
            _ => ids.clone(),
        };
        ord.shuffle(&mut ChaCha8Rng::seed_from_u64(task.seed));
        let pick = ord.first().copied();
        let truly = pick.is_some_and(|g| ids.contains(&g));
        let q = |l: &Labels| pick.filter(|_| truly).and_then(|g| l.q[g as usize].clone());
        let sel = SelectedGrasp {
            id: pick,
            shared: truly,
            init_q: q(a),
            goal_q: q(b),
            first: pick,
            first_shared: truly,
            verified: 0,
        };
        write_back((ids, ord, sel), &mut shared, &mut selected, order.as_mut());
    }
    if let Some(mut t) = times {
        t.add("select", started.elapsed());
    }
}

/// For every J^R or J^O task that is new or whose poses have new energies: the grasps predicted
/// shared
/// (joint energy below h_s), in the method's order, each verified with IK and collision at both
/// poses until one passes. Tasks run in parallel.
#[allow(clippy::too_many_arguments)]
pub fn select_predicted(
    kin: Res<Kinematics>,
    scene: Res<Scene>,
    model: Option<Res<EnergyModelResource>>,
    grasps: Query<(&GraspCandidate, Option<&GraspClearance>)>,
    poses: Query<(&ObjectPose, Ref<PoseEnergies>)>,
    mut tasks: Query<(
        Ref<PickPlaceTask>,
        &mut SharedGrasps,
        &mut SelectedGrasp,
        Option<&mut GraspOrder>,
    )>,
    times: Option<ResMut<crate::resources::StageTimes>>,
) {
    let started = std::time::Instant::now();
    let Some(model) = model else { return };
    let h_s = model.thresholds.h_s as f32;
    let table = super::by_grasp_id(
        grasps
            .iter()
            .map(|(g, c)| (g.id, (g.pose, g.jaw, c.is_some_and(|c| c.0)))),
    );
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
    let results: Vec<_> = work
        .par_iter()
        .map_init(
            Scratch::default,
            |scratch, ((task, ..), (pa, ea), (pb, eb))| {
                let joint: Vec<f32> = ea.iter().zip(eb).map(|(x, y)| x + y).collect();
                let predicted = predicted_shared(&joint, h_s);
                let ord = match task.method {
                    Method::JO => energy_order(&joint, &predicted),
                    _ => {
                        let mut v = predicted.clone();
                        v.shuffle(&mut ChaCha8Rng::seed_from_u64(task.seed));
                        v
                    }
                };
                let mut sel = SelectedGrasp {
                    first: ord.first().copied(),
                    ..Default::default()
                };
                for &g in &ord {
                    let Some(Some((pose, jaw, clear))) = table.get(g as usize) else {
                        continue;
                    };
                    sel.verified += 1;
                    let mut reach = |object| {
                        crate::feasibility::reach(&kin, &scene, object, pose, *jaw, *clear, scratch)
                    };
                    let Some(qa) = reach(pa) else { continue };
                    let Some(qb) = reach(pb) else { continue };
                    sel.first_shared = sel.verified == 1;
                    sel.id = Some(g);
                    sel.shared = true;
                    sel.init_q = Some(qa);
                    sel.goal_q = Some(qb);
                    break;
                }
                (predicted, ord, sel)
            },
        )
        .collect();
    for (((_, shared, selected, order), ..), new) in work.iter_mut().zip(results) {
        write_back(new, shared, selected, order.as_mut());
    }
    if let Some(mut t) = times {
        t.add("select", started.elapsed());
    }
}
