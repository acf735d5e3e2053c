//! Regrasping: a task whose initial and goal poses share no grasp is planned through
//! intermediate placements, as in the regrasp graph of Wan et al. The object is picked, put
//! down at a stable placement elsewhere on the table (placed in SE(2)), grasped again with
//! another grasp, and so on to the goal.
//!
//! Nodes are (object pose, grasp); an edge is a pick and place whose grasp is feasible at both
//! of its poses. [`Regrasper::plan`] searches sequences with the fewest regrasps first (at most
//! [`RegraspOptions::max_steps`] intermediate poses, drawn per task over every placement and the
//! workspace), verifies each move analytically, plans the stages in order and stitches them into
//! one trajectory ([`RegraspPlan`]); of the first [`RegraspOptions::shortest_of`] sequences with
//! the fewest regrasps that plan, it keeps the shortest in time. Guided by the energy model
//! ([`Guide::Energies`]) it ranks the sequences by their summed joint energies and verifies only the most promising (then,
//! with [`RegraspOptions::fallback`], goes on as the analytic search does); the analytic-only
//! search ([`Guide::Analytic`]) checks every grasp at every pose it reaches.

mod candidates;
mod options;
mod search;
mod stitch;
mod verify;

use std::time::Instant;

pub use candidates::intermediate_poses;
pub use options::{MAX_CANDIDATES, MAX_STEPS, RegraspOptions};
pub use search::{
    Analytic, GOAL, Guided, INIT, Move, Scorer, Search, Sequence, Then, fewest_regrasps,
};
pub use stitch::{RegraspPlan, Stage, plan_sequence};
pub use verify::{Checks, Verifier};

use crate::feasibility::Checker;
use crate::geometry::poses::Workspace;
use crate::grasps::Grasp;
use crate::math::Iso;
use crate::planning::Planner;
use crate::selection::Candidate;

/// What regrasp planning works in: the checks, the planner, the grasps, the placements and
/// where intermediate poses may go.
#[derive(Clone, Copy)]
pub struct Regrasper<'a> {
    /// The analytic check of a grasp at a pose.
    pub checker: Checker<'a>,
    /// The stages' pick-and-place planner.
    pub planner: Planner<'a>,
    /// The grasp candidates, by id.
    pub grasps: &'a [Candidate],
    /// The canonical poses of the object's stable placements.
    pub placements: &'a [Iso],
    /// Where intermediate poses are drawn.
    pub workspace: &'a Workspace,
    /// The search's settings.
    pub opts: &'a RegraspOptions,
}

/// One task to regrasp: from `start` (joint values, chain order), the object from `init` to
/// `goal` (world frame), with the task's `seed`.
#[derive(Debug, Clone, Copy)]
pub struct RegraspTask<'a> {
    /// The arm's configuration at the start.
    pub start: &'a [f64],
    /// The object's initial pose, world frame.
    pub init: Iso,
    /// Its goal pose, world frame.
    pub goal: Iso,
    /// The task's seed.
    pub seed: u64,
}

/// How the search ranks what it verifies.
pub enum Guide<'e> {
    /// By the energy model, through this scorer.
    Energies(Box<Scorer<'e>>),
    /// By no model: every grasp checked at every pose reached (method A at each).
    Analytic,
}

/// How a regrasp went.
#[derive(Debug, Clone, PartialEq)]
pub struct RegraspOutcome {
    /// The plan, when one planned.
    pub plan: Option<RegraspPlan>,
    /// Wall time from the start of the search to its first verified sequence (the candidates'
    /// draw, scoring and checks), milliseconds.
    pub first_ms: Option<f64>,
    /// Intermediate placements of the first verified sequence.
    pub first_regrasps: Option<usize>,
    /// IK solves and collision checks spent to the first verified sequence.
    pub checks_first: Option<Checks>,
    /// Those spent by the whole search (the stages' planning not included).
    pub checks: Checks,
    /// Verified sequences whose stages were planned, those that failed included.
    pub sequences: u32,
    /// The trajectory durations of the sequences that planned, in the order planned (s); the
    /// plan kept is the shortest (see [`RegraspOptions::shortest_of`]).
    pub durations: Vec<f64>,
    /// Why no plan was found: the last sequence's failing stage, or that none was verified.
    pub reason: Option<String>,
}

impl Regrasper<'_> {
    /// The task's intermediate pose candidates (world frame), drawn from its seed.
    pub fn candidates(&self, task: &RegraspTask) -> Vec<Iso> {
        let seed = crate::hash::stage_seed(task.seed ^ self.opts.seed, "regrasp/poses");
        let world = self.planner.world;
        let n = self.opts.candidates;
        intermediate_poses(world, self.placements, self.workspace, n, seed)
            .into_iter()
            .map(|(_, p)| p)
            .collect()
    }

    /// The task's poses as the search numbers them: initial, goal, then the candidates.
    pub fn poses(&self, task: &RegraspTask) -> Vec<Iso> {
        [task.init, task.goal]
            .into_iter()
            .chain(self.candidates(task))
            .collect()
    }

    /// A verifier of this set-up's grasps.
    pub fn verifier(&self) -> Verifier<'_> {
        Verifier::new(self.checker, self.grasps)
    }

    /// Plans `task` through intermediate poses, fewest regrasps first (see the module): the
    /// verified sequences in the search's order, each planned stage by stage until one plans.
    pub fn plan(&self, task: &RegraspTask, guide: Guide) -> RegraspOutcome {
        let t = Instant::now();
        let poses = self.poses(task);
        let mut v = self.verifier();
        let mut search: Box<dyn Search + '_> = match guide {
            Guide::Energies(score) if self.opts.fallback => Box::new(Then::new(
                Guided::new(score, self.opts),
                Analytic::default(),
            )),
            Guide::Energies(score) => Box::new(Guided::new(score, self.opts)),
            Guide::Analytic => Box::new(Analytic::default()),
        };
        let mut out = RegraspOutcome {
            plan: None,
            first_ms: None,
            first_regrasps: None,
            checks_first: None,
            checks: Checks::default(),
            sequences: 0,
            durations: Vec::new(),
            reason: None,
        };
        let grasp = |g: u32| {
            self.grasps.get(g as usize).map(|c| Grasp {
                pose: c.pose,
                width: c.jaw,
            })
        };
        let seed = crate::hash::stage_seed(task.seed ^ self.opts.seed, "regrasp/plan");
        let mut tried = 0usize;
        let mut seen: Vec<Vec<usize>> = Vec::new();
        loop {
            let seq = match search.next(&mut v, &poses, self.opts.max_steps) {
                // a sequence of poses planned before (the guided search's, met again by the
                // analytic fall-back) fails again
                Ok(Some(s)) if seen.contains(&s.nodes) => continue,
                Ok(Some(s)) => s,
                Ok(None) => break,
                Err(e) => {
                    if out.plan.is_none() {
                        out.reason = Some(e);
                    }
                    break;
                }
            };
            // fewest regrasps first: the search hands out no fewer than it has, so past the
            // plans' count there is nothing left to compare them with
            if (out.plan.as_ref()).is_some_and(|p| seq.regrasps() > p.regrasps()) {
                break;
            }
            if out.first_ms.is_none() {
                out.first_ms = Some(t.elapsed().as_secs_f64() * 1e3);
                out.checks_first = Some(v.spent);
                out.first_regrasps = Some(seq.regrasps());
            }
            out.sequences += 1;
            seen.push(seq.nodes.clone());
            let s = crate::hash::stage_seed(seed, &format!("sequence/{tried}"));
            tried += 1;
            match plan_sequence(&self.planner, &seq, &poses, task.start, s, grasp) {
                Ok(p) => {
                    out.durations.push(p.trajectory.duration());
                    // then the shortest time (the first of equals)
                    if (out.plan.as_ref())
                        .is_none_or(|b| p.trajectory.duration() < b.trajectory.duration())
                    {
                        out.plan = Some(p);
                    }
                    out.reason = None;
                    if out.durations.len() >= self.opts.shortest_of {
                        break;
                    }
                }
                Err(e) if out.plan.is_none() => out.reason = Some(e),
                Err(_) => {}
            }
            if tried >= self.planner.opts.max_attempts {
                break;
            }
        }
        out.checks = v.spent;
        if out.plan.is_none() && out.reason.is_none() {
            out.reason = Some(format!(
                "no sequence of at most {} regrasp(s) through {} intermediate pose(s) was verified",
                self.opts.max_steps,
                poses.len() - 2
            ));
        }
        out
    }
}
