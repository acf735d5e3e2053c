//! One plan from several pick-and-place stages: each stage's trajectory after the previous
//! one's in time, the jaw moved at rest between them where the next stage opens it to another
//! width.

use super::search::Sequence;
use crate::grasps::Grasp;
use crate::math::Iso;
use crate::pick_planner::{PlanTask, plan_in_order};
use crate::planning::{
    GripperAction, Load, PickPlacePlan, Planner, RosDuration, Setting, Trajectory,
};

/// One pick and place of a regrasp plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Stage {
    /// Where the object rests before the stage, world frame.
    pub init: Iso,
    /// Where the stage puts it down, world frame.
    pub goal: Iso,
    /// The grasp it is carried with (its id).
    pub grasp: u32,
    /// When the stage starts in the whole trajectory, seconds.
    pub t_start: f64,
    /// When it ends, seconds.
    pub t_end: f64,
}

/// A plan through intermediate placements.
#[derive(Debug, Clone, PartialEq)]
pub struct RegraspPlan {
    /// The stages in order: the first from the initial pose, the last to the goal.
    pub stages: Vec<Stage>,
    /// Each stage's own plan, its segments' times moved to the whole trajectory's clock.
    pub plans: Vec<PickPlacePlan>,
    /// The whole motion: every stage's trajectory one after another, with all their gripper
    /// events.
    pub trajectory: Trajectory,
}

impl RegraspPlan {
    /// Intermediate placements.
    pub fn regrasps(&self) -> usize {
        self.stages.len().saturating_sub(1)
    }
}

/// Plans every move of `seq` over `poses` in turn, each from where the previous one ended
/// (the first from `start`), each move's grasps in order (at most the planner's
/// `max_attempts`), and stitches the stages into one plan; or says which stage failed and why.
/// Stage `k` plans with seed stream `stage/{k}` of `seed`.
pub fn plan_sequence(
    planner: &Planner,
    seq: &Sequence,
    poses: &[Iso],
    start: &[f64],
    seed: u64,
    grasp: impl Fn(u32) -> Option<Grasp>,
) -> Result<RegraspPlan, String> {
    let mut parts: Vec<(Stage, PickPlacePlan)> = Vec::new();
    let mut from = start.to_vec();
    for (k, (w, mv)) in seq.nodes.windows(2).zip(&seq.moves).enumerate() {
        let (a, b) = (poses[w[0]], poses[w[1]]);
        let task = PlanTask {
            start: &from,
            init: a,
            goal: b,
            seed: crate::hash::stage_seed(seed, &format!("stage/{k}")),
        };
        let order: Vec<u32> = mv.iter().map(|m| m.0).collect();
        let table: Vec<(u32, Grasp)> = order.iter().filter_map(|&g| Some((g, grasp(g)?))).collect();
        let lookup = |g: u32| table.iter().find(|t| t.0 == g).map(|t| &t.1);
        let known = |g: u32| {
            mv.iter()
                .find(|m| m.0 == g)
                .map_or((None, None), |m| (Some(&m.1[..]), Some(&m.2[..])))
        };
        let attempts = plan_in_order(planner, &task, &order, lookup, known);
        let Some((g, plan)) = attempts.planned else {
            let why = attempts
                .failure
                .unwrap_or_else(|| "no grasp to plan with".into());
            return Err(format!("stage {} of {}: {why}", k + 1, seq.moves.len()));
        };
        from = plan.trajectory.last_q().to_vec();
        let stage = Stage {
            init: a,
            goal: b,
            grasp: g,
            t_start: 0.0,
            t_end: 0.0,
        };
        parts.push((stage, plan));
    }
    stitch(planner, parts)
}

/// Jaw openings between two checks of the jaw moving at a seam (m).
const JAW_STEP: f64 = 1e-3;

/// The stages' trajectories one after another, with their events and segment times moved to
/// the whole clock. Where a stage starts with the jaw at another opening than the previous one
/// left it, the jaw moves there first with the arm at rest (in the planner's `jaw_time`),
/// checked every millimetre with the object resting where the previous stage put it (by the
/// exact check: a finished plan's final check).
fn stitch(planner: &Planner, parts: Vec<(Stage, PickPlacePlan)>) -> Result<RegraspPlan, String> {
    let opts = planner.opts;
    let mut parts = parts.into_iter();
    let (mut first_stage, first) = parts.next().ok_or("a plan needs one stage at least")?;
    let mut trajectory = first.trajectory.clone();
    first_stage.t_end = trajectory.duration();
    let (mut stages, mut plans) = (vec![first_stage], vec![first]);
    for (k, (mut stage, mut plan)) in parts.enumerate() {
        let next = &plan.trajectory;
        let (was, opens) = (trajectory.last_gripper(), next.points[0].gripper);
        let q = trajectory.last_q().to_vec();
        // the stage's opening command comes at the seam, before the jaw moves
        let mut events = next.events.iter().peekable();
        while let Some(e) = events.next_if(|e| e.t <= 0.0) {
            trajectory.event(e.action, e.width);
        }
        if (was - opens).abs() > 1e-9 {
            let steps = ((was - opens).abs() / JAW_STEP).ceil() as usize;
            for s in 0..=steps {
                let jaw = was + (opens - was) * s as f64 / steps as f64;
                let setting = Setting {
                    jaw,
                    load: Load::Resting(stage.init),
                    grasp_clear: false,
                };
                if let Some(b) = setting
                    .exact_validity(planner.world, planner.margin)
                    .blocked(&q)
                {
                    return Err(format!(
                        "stage {}: the jaw cannot open to {opens:.4} m before it: {b}",
                        k + 2
                    ));
                }
            }
            trajectory.move_jaw(opens, opts.jaw_time, opts.sample_period);
        }
        let offset = trajectory.duration();
        for p in &next.points[1..] {
            let mut p = p.clone();
            p.t += offset;
            p.time_from_start = RosDuration::from_secs(p.t);
            trajectory.points.push(p);
        }
        for e in events {
            trajectory.events.push(crate::planning::GripperEvent {
                t: e.t + offset,
                ..*e
            });
        }
        for s in &mut plan.segments {
            s.t_start += offset;
            s.t_end += offset;
        }
        stage.t_start = offset;
        stage.t_end = trajectory.duration();
        stages.push(stage);
        plans.push(plan);
    }
    debug_assert!(
        trajectory
            .events
            .iter()
            .filter(|e| e.action == GripperAction::Attach)
            .count()
            == stages.len()
    );
    Ok(RegraspPlan {
        stages,
        plans,
        trajectory,
    })
}
