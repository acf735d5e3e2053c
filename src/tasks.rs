//! Pick-and-place tasks as JSON lines, for `sharedgrasp plan`: one task in per line,
//! `{"init": pose, "goal": pose, "method": "A"|"R"|"JR"|"JO"}` (poses as `[x, y, z, qx, qy, qz,
//! qw]`, world frame; `method` defaults to A; an optional `"seed"`), one result out per line.

use crate::components::MotionPlan;
use crate::math::{iso_from_array, iso_to_array};
use crate::selection::Method;
use crate::shared::{TaskAnswer, TaskSpec};

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct TaskLine {
    init: Vec<f64>,
    goal: Vec<f64>,
    #[serde(default = "method_a")]
    method: Method,
    #[serde(default)]
    seed: Option<u64>,
}

fn method_a() -> Method {
    Method::A
}

/// Reads one task line; `seed` is the task's seed unless the line gives one.
pub fn parse(line: &str, seed: u64) -> Result<TaskSpec, String> {
    let t: TaskLine = serde_json::from_str(line).map_err(|e| {
        format!(
            "{e}: expected {{\"init\": [7 numbers], \"goal\": [7 numbers], \"method\": \"A\"|\"R\"|\"JR\"|\"JO\"}}"
        )
    })?;
    let pose = |v: &[f64], which: &str| iso_from_array(v).map_err(|e| format!("{which}: {e}"));
    Ok(TaskSpec {
        init: pose(&t.init, "init")?,
        goal: pose(&t.goal, "goal")?,
        method: t.method,
        seed: t.seed.unwrap_or(seed),
    })
}

/// One result line.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PlanLine {
    /// Whether a whole pick and place planned.
    pub success: bool,
    /// Grasps tried, the successful one included.
    pub attempts: u32,
    /// The grasp that planned.
    pub grasp: Option<u32>,
    /// How the task picked its grasps.
    pub method: Method,
    /// Why the task failed (the last grasp's reason).
    pub reason: Option<String>,
    /// The method's first pick was truly shared (the paper's S_G).
    pub first_shared: bool,
    /// The object's initial pose, world frame, `[x, y, z, qx, qy, qz, qw]`.
    pub init: [f64; 7],
    /// The object's goal pose, world frame.
    pub goal: [f64; 7],
    /// The planned motion.
    pub trajectory: Option<crate::planning::Trajectory>,
    /// The plan executed in physics, when asked for (`plan --execute`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub execution: Option<crate::execution::Execution>,
    /// When the poses share no grasp that planned: the regrasp through intermediate
    /// placements (absent when no regrasp was tried).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub regrasp: Option<RegraspLine>,
}

/// A task's regrasp: the search and, when one planned, its stages.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RegraspLine {
    /// Whether the search was guided by the energy model (else analytic only).
    pub guided: bool,
    /// Intermediate placements of the plan (absent when none planned).
    pub regrasps: Option<usize>,
    /// The pick-and-place stages in order (empty when none planned).
    pub stages: Vec<StageLine>,
    /// Time from the search's start to its first verified sequence, ms.
    pub first_ms: Option<f64>,
    /// IK solves and collision checks the search spent.
    pub checks: crate::regrasp::Checks,
    /// Verified sequences whose stages were planned (those that failed included).
    pub sequences: u32,
    /// The trajectory durations of those that planned, in order (s); the plan is the
    /// shortest.
    pub durations: Vec<f64>,
}

/// One stage of a regrasp plan.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StageLine {
    /// Where the object rests before the stage, world frame, `[x, y, z, qx, qy, qz, qw]`.
    pub init: [f64; 7],
    /// Where the stage puts it, world frame.
    pub goal: [f64; 7],
    /// The grasp it carries the object with.
    pub grasp: u32,
    /// When the stage starts in the trajectory, seconds.
    pub t_start: f64,
    /// When it ends, seconds.
    pub t_end: f64,
}

impl RegraspLine {
    /// The line's form of a regrasp outcome.
    pub fn new(outcome: &crate::regrasp::RegraspOutcome, guided: bool) -> Self {
        let stages = outcome.plan.as_ref().map_or_else(Vec::new, |p| {
            p.stages
                .iter()
                .map(|s| StageLine {
                    init: iso_to_array(&s.init),
                    goal: iso_to_array(&s.goal),
                    grasp: s.grasp,
                    t_start: s.t_start,
                    t_end: s.t_end,
                })
                .collect()
        });
        Self {
            guided,
            regrasps: outcome.plan.as_ref().map(|p| p.regrasps()),
            stages,
            first_ms: outcome.first_ms,
            checks: outcome.checks,
            sequences: outcome.sequences,
            durations: outcome.durations.clone(),
        }
    }
}

impl PlanLine {
    /// Takes a regrasp's outcome: its plan, when one planned, becomes the line's (the first
    /// stage's grasp its `grasp`); else the line keeps failing with both reasons.
    pub fn regrasped(&mut self, outcome: crate::regrasp::RegraspOutcome, guided: bool) {
        let line = RegraspLine::new(&outcome, guided);
        match outcome.plan {
            Some(p) => {
                self.success = true;
                self.grasp = p.stages.first().map(|s| s.grasp);
                self.reason = None;
                self.trajectory = Some(p.trajectory);
            }
            None => {
                let why = outcome.reason.unwrap_or_else(|| "no reason given".into());
                let before = self.reason.take().unwrap_or_default();
                self.reason = Some(format!("{before}; regrasp: {why}"));
            }
        }
        self.regrasp = Some(line);
    }
}

impl PlanLine {
    /// The line for `task` from its answer (a task never planned: "not planned").
    pub fn new(task: &TaskSpec, answer: &TaskAnswer) -> Self {
        let plan = answer.plan.clone().unwrap_or(MotionPlan {
            success: false,
            attempts: 0,
            grasp: None,
            trajectory: None,
            reason: Some("not planned".into()),
        });
        Self {
            success: plan.success,
            attempts: plan.attempts,
            grasp: plan.grasp,
            method: task.method,
            reason: plan.reason,
            first_shared: answer.answer.first_shared,
            init: iso_to_array(&task.init),
            goal: iso_to_array(&task.goal),
            trajectory: plan.trajectory,
            execution: None,
            regrasp: None,
        }
    }

    /// A failed line for a task that could not even be searched.
    pub fn refused(task: &TaskSpec, reason: String) -> Self {
        Self {
            success: false,
            attempts: 0,
            grasp: None,
            method: task.method,
            reason: Some(reason),
            first_shared: false,
            init: iso_to_array(&task.init),
            goal: iso_to_array(&task.goal),
            trajectory: None,
            execution: None,
            regrasp: None,
        }
    }
}
