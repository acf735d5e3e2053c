//! A task's pick and place, planned with its candidates in order: the first grasp for which a
//! whole pick and place plans (at most `PlanningOptions::max_attempts` tried), or why none did.
//! The J methods may fall back on every other candidate by joint energy.

use crate::collision::CollisionWorld;
use crate::grasps::Grasp;
use crate::math::Iso;
use crate::planning::{PickPlacePlan, PickPlaceRequest, Planner, PlanningOptions, plan_pick_place};
use crate::selection::Method;

/// What every attempt of a task shares.
#[derive(Debug, Clone, Copy)]
pub struct PlanTask<'a> {
    /// Joint values (chain order) the arm starts from.
    pub start: &'a [f64],
    /// The object's initial pose, world frame.
    pub init: Iso,
    /// The object's goal pose, world frame.
    pub goal: Iso,
    /// The task's seed; attempt `k` plans with the stream `plan/{k}` of it.
    pub seed: u64,
}

/// The configurations known to reach a candidate at the initial and the goal pose (the planner
/// solves IK for those not given).
pub type KnownConfigs<'q> = (Option<&'q [f64]>, Option<&'q [f64]>);

/// How a task's attempts went.
#[derive(Debug, Clone)]
pub struct Attempts {
    /// Candidates tried, the one that planned included (the paper's N when one did).
    pub tried: u32,
    /// The first candidate that planned, and its plan.
    pub planned: Option<(u32, PickPlacePlan)>,
    /// When none planned, why the last one tried failed (`grasp {id}: {error}`).
    pub failure: Option<String>,
}

/// The order a task's planning tries its candidates in: the method's `order`, and for J^R and
/// J^O, when `opts.energy_fallback` is on and both poses' energies (grasp id order) are known,
/// every other candidate after it by joint energy.
pub fn attempt_order(
    method: Method,
    order: &[u32],
    energies: Option<(&[f32], &[f32])>,
    opts: &PlanningOptions,
) -> Vec<u32> {
    match energies {
        Some((ea, eb)) if method.predicts() && opts.energy_fallback => with_fallback(order, ea, eb),
        _ => order.to_vec(),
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

/// Plans `task` with each grasp of `order` in turn until one plans, at most
/// `planner.opts.max_attempts` of the order's entries. `grasp` looks a candidate up by id (one it
/// does not know is skipped, uncounted); `known` gives a candidate's configurations where they are
/// known already.
pub fn plan_in_order<'g, 'q>(
    planner: &Planner,
    task: &PlanTask,
    order: &[u32],
    grasp: impl Fn(u32) -> Option<&'g Grasp>,
    known: impl Fn(u32) -> KnownConfigs<'q>,
) -> Attempts {
    let mut attempts = Attempts {
        tried: 0,
        planned: None,
        failure: None,
    };
    for (k, &g) in order.iter().take(planner.opts.max_attempts).enumerate() {
        let Some(grasp) = grasp(g) else {
            continue;
        };
        attempts.tried += 1;
        let (qa, qb) = known(g);
        let request = PickPlaceRequest {
            start: task.start,
            object_init: task.init,
            object_goal: task.goal,
            grasp,
            grasp_q_init: qa,
            grasp_q_goal: qb,
            seed: crate::hash::stage_seed(task.seed, &format!("plan/{k}")),
        };
        match plan_pick_place(planner, &request) {
            Ok(p) => {
                attempts.planned = Some((g, p));
                attempts.failure = None;
                break;
            }
            Err(e) => attempts.failure = Some(format!("grasp {g}: {e}")),
        }
    }
    attempts
}

/// Why a task of `method` has no candidate to plan with: an object pose (world frame) that
/// overlaps a body of `world`, else what an empty order means for the method.
pub fn why_no_candidates(world: &CollisionWorld, init: &Iso, goal: &Iso, method: Method) -> String {
    let occupied = [("initial", init), ("goal", goal)]
        .into_iter()
        .find_map(|(which, p)| world.object_blocked(p).map(|b| (which, world.body_name(b))));
    match (occupied, method) {
        (Some((which, body)), _) => {
            format!("the {which} pose is occupied: the object would overlap '{body}'")
        }
        (None, Method::A) => "no grasp is feasible at both poses".into(),
        (None, Method::R) => "no grasp candidates".into(),
        (None, Method::JR | Method::JO) => "no grasp is predicted shared".into(),
    }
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

    #[test]
    fn only_the_j_methods_fall_back_and_only_when_asked() {
        let (ea, eb) = ([0.0, -1.0], [0.0, 0.0]);
        let on = PlanningOptions::default();
        let off = PlanningOptions {
            energy_fallback: false,
            ..PlanningOptions::default()
        };
        let e = Some((&ea[..], &eb[..]));
        assert_eq!(attempt_order(Method::JO, &[0], e, &on), vec![0, 1]);
        assert_eq!(attempt_order(Method::JO, &[0], e, &off), vec![0]);
        assert_eq!(attempt_order(Method::JR, &[0], None, &on), vec![0]);
        assert_eq!(attempt_order(Method::A, &[0], e, &on), vec![0]);
    }
}
