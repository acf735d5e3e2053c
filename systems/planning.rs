//! Motion planning over task entities: each task with a `PlanMotion` request and a selection
//! walks its candidates in its method's order and keeps the first that plans.

use bevy_ecs::prelude::*;
use rayon::prelude::*;

use crate::components::{
    GraspCandidate, GraspOrder, Labels, Method, MotionPlan, PickPlaceTask, PlanMotion,
    PoseEnergies, SelectedGrasp,
};
use crate::grasps::Grasp;
use crate::math::Iso;
use crate::planning::{PickPlaceRequest, Planner, plan_pick_place};
use crate::resources::{Kinematics, Planning, Scene};

/// What the planning system reads of a task.
type TaskIn = (
    Entity,
    &'static PickPlaceTask,
    &'static PlanMotion,
    &'static SelectedGrasp,
    &'static GraspOrder,
);

/// Plans every task that asks for a motion and has a selection but no plan yet; tasks run in
/// parallel, each deterministic for its seed. A's candidates carry their configurations from
/// the labels; J^R's, J^O's and R's are solved by the planner (J's verified answer carries its
/// own).
#[allow(clippy::too_many_arguments)]
pub fn plan_motions(
    mut commands: Commands,
    kin: Res<Kinematics>,
    scene: Res<Scene>,
    planning: Option<Res<Planning>>,
    grasps: Query<&GraspCandidate>,
    poses: Query<(
        &crate::components::ObjectPose,
        Option<&Labels>,
        Option<&PoseEnergies>,
    )>,
    tasks: Query<TaskIn, Without<MotionPlan>>,
    times: Option<ResMut<crate::resources::StageTimes>>,
) {
    let started = std::time::Instant::now();
    let opts = planning.map(|p| p.0.clone()).unwrap_or_default();
    let table = super::by_grasp_id(grasps.iter().map(|g| {
        (
            g.id,
            Grasp {
                pose: g.pose,
                width: g.jaw,
            },
        )
    }));
    let work: Vec<_> = tasks
        .iter()
        .filter_map(|(e, task, req, sel, order)| {
            let (Ok(a), Ok(b)) = (poses.get(task.init), poses.get(task.goal)) else {
                return None;
            };
            // A and R wait for their labels; the J methods for their verification
            let ready = if task.method.predicts() {
                sel.first.is_some() || order.0.is_empty()
            } else {
                a.1.is_some() && b.1.is_some()
            };
            let order = match (a.2, b.2) {
                (Some(ea), Some(eb)) if task.method.predicts() && opts.energy_fallback => {
                    with_fallback(&order.0, &ea.0, &eb.0)
                }
                _ => order.0.clone(),
            };
            ready.then_some((e, task, req, sel, order, (a.0, a.1), (b.0, b.1)))
        })
        .collect();
    if work.is_empty() {
        return;
    }
    let planner = Planner {
        world: &scene.world,
        ik: &kin.solver,
        opts: &opts,
        margin: scene.margin,
    };
    let plans: Vec<(Entity, MotionPlan)> = work
        .par_iter()
        .map(|(e, task, req, sel, order, (pa, la), (pb, lb))| {
            let known = |g: u32| -> (Option<Vec<f64>>, Option<Vec<f64>>) {
                let from_labels =
                    |l: &Option<&Labels>| l.and_then(|l| l.q.get(g as usize).cloned().flatten());
                match task.method {
                    Method::A => (from_labels(la), from_labels(lb)),
                    Method::JR | Method::JO if sel.id == Some(g) => {
                        (sel.init_q.clone(), sel.goal_q.clone())
                    }
                    _ => (None, None),
                }
            };
            let plan = plan_task(&planner, &table, task, req, order, (pa.0, pb.0), known);
            (*e, plan)
        })
        .collect();
    for (e, plan) in plans {
        commands.entity(e).insert(plan);
    }
    if let Some(mut t) = times {
        t.add("plan", started.elapsed());
    }
}

/// `order` followed by every other candidate by joint energy, lowest first (ties by id).
fn with_fallback(order: &[u32], ea: &[f32], eb: &[f32]) -> Vec<u32> {
    let mut rest: Vec<u32> = (0..ea.len().min(eb.len()) as u32)
        .filter(|g| !order.contains(g))
        .collect();
    let joint = |g: u32| ea[g as usize] + eb[g as usize];
    rest.sort_by(|&a, &b| joint(a).total_cmp(&joint(b)).then(a.cmp(&b)));
    order.iter().copied().chain(rest).collect()
}

/// Walks `order` until a grasp plans, at most `opts.max_attempts` of them.
fn plan_task(
    planner: &Planner,
    table: &[Option<Grasp>],
    task: &PickPlaceTask,
    req: &PlanMotion,
    order: &[u32],
    (init, goal): (Iso, Iso),
    known: impl Fn(u32) -> (Option<Vec<f64>>, Option<Vec<f64>>),
) -> MotionPlan {
    let none = || {
        let w = planner.world;
        let occupied = [("initial", &init), ("goal", &goal)]
            .into_iter()
            .find_map(|(which, p)| w.object_blocked(p).map(|b| (which, w.body_name(b))));
        Some(match (occupied, task.method) {
            (Some((which, body)), _) => {
                format!("the {which} pose is occupied: the object would overlap '{body}'")
            }
            (None, Method::A) => "no grasp is feasible at both poses".into(),
            (None, Method::R) => "no grasp candidates".into(),
            (None, Method::JR | Method::JO) => "no grasp is predicted shared".into(),
        })
    };
    let mut plan = MotionPlan {
        success: false,
        attempts: 0,
        grasp: None,
        trajectory: None,
        reason: if order.is_empty() { none() } else { None },
    };
    for (k, &g) in order.iter().take(planner.opts.max_attempts).enumerate() {
        let Some(Some(grasp)) = table.get(g as usize) else {
            continue;
        };
        plan.attempts += 1;
        let (qa, qb) = known(g);
        let request = PickPlaceRequest {
            start: &req.start,
            object_init: init,
            object_goal: goal,
            grasp,
            grasp_q_init: qa.as_deref(),
            grasp_q_goal: qb.as_deref(),
            seed: crate::scenario::stage_seed(task.seed, &format!("plan/{k}")),
        };
        match plan_pick_place(planner, &request) {
            Ok(p) => {
                plan.success = true;
                plan.grasp = Some(g);
                plan.trajectory = Some(p.trajectory);
                plan.reason = None;
                break;
            }
            Err(e) => plan.reason = Some(format!("grasp {g}: {e}")),
        }
    }
    plan
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fallback_keeps_the_method_order_then_goes_by_joint_energy() {
        let (ea, eb) = ([0.5, -1.0, 0.2, 3.0, -0.4], [0.0, 0.1, -0.9, -2.0, 0.3]);
        // joint energies: 0.5, -0.9, -0.7, 1.0, -0.1
        assert_eq!(with_fallback(&[4, 1], &ea, &eb), vec![4, 1, 2, 0, 3]);
        assert_eq!(with_fallback(&[], &ea, &eb), vec![1, 2, 4, 0, 3]);
    }
}
