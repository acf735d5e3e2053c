//! Motion planning over task entities: each task with a `PlanMotion` request and a selection
//! gets its candidates planned in order by `pick_planner`.

use bevy_ecs::prelude::*;
use rayon::prelude::*;

use super::StageClock;
use crate::components::{
    GraspCandidate, GraspOrder, Labels, MotionPlan, ObjectPose, PickPlaceTask, PlanMotion,
    PoseEnergies, SelectedGrasp,
};
use crate::grasps::Grasp;
use crate::pick_planner::{
    KnownConfigs, PlanTask, attempt_order, plan_in_order, why_no_candidates,
};
use crate::planning::Planner;
use crate::resources::{CollisionScene, Kinematics, Planning, StageTimes};
use crate::selection::Method;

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
    scene: Res<CollisionScene>,
    planning: Option<Res<Planning>>,
    grasps: Query<&GraspCandidate>,
    poses: Query<(&ObjectPose, Option<&Labels>, Option<&PoseEnergies>)>,
    tasks: Query<TaskIn, Without<MotionPlan>>,
    times: Option<ResMut<StageTimes>>,
) {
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
            let energies = a.2.zip(b.2).map(|(ea, eb)| (&ea.0[..], &eb.0[..]));
            let order = attempt_order(task.method, &order.0, energies, &opts);
            ready.then_some((e, task, req, sel, order, (a.0, a.1), (b.0, b.1)))
        })
        .collect();
    if work.is_empty() {
        return;
    }
    let _clock = StageClock::start("plan", times);
    let planner = Planner {
        world: &scene.world,
        ik: &kin.solver,
        opts: &opts,
        margin: scene.margin,
    };
    let plans: Vec<(Entity, MotionPlan)> = work
        .par_iter()
        .map(|(e, task, req, sel, order, (pa, la), (pb, lb))| {
            let known = |g: u32| -> KnownConfigs {
                match task.method {
                    Method::A => (labelled_q(*la, g), labelled_q(*lb, g)),
                    Method::JR | Method::JO if sel.id == Some(g) => {
                        (sel.init_q.as_deref(), sel.goal_q.as_deref())
                    }
                    _ => (None, None),
                }
            };
            let plan_task = PlanTask {
                start: &req.start,
                init: pa.0,
                goal: pb.0,
                seed: task.seed,
            };
            let grasp = |g: u32| table.get(g as usize).and_then(Option::as_ref);
            let attempts = plan_in_order(&planner, &plan_task, order, grasp, known);
            let reason = if order.is_empty() {
                Some(why_no_candidates(&scene.world, &pa.0, &pb.0, task.method))
            } else {
                attempts.failure
            };
            let plan = MotionPlan {
                success: attempts.planned.is_some(),
                attempts: attempts.tried,
                grasp: attempts.planned.as_ref().map(|(g, _)| *g),
                trajectory: attempts.planned.map(|(_, p)| p.trajectory),
                reason,
            };
            (*e, plan)
        })
        .collect();
    for (e, plan) in plans {
        commands.entity(e).insert(plan);
    }
}

/// The configuration that reaches grasp `g` at a labelled pose, when the labels have one.
fn labelled_q(labels: Option<&Labels>, g: u32) -> Option<&[f64]> {
    labels?.q.get(g as usize)?.as_deref()
}
