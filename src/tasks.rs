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
        }
    }
}
