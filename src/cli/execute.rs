//! `sharedgrasp execute`: plans executed in rapier physics, one outcome line per stdin line.
//!
//! A line is either a plan as `plan --json` writes it (its `init`, `goal` and `trajectory`), or a
//! task `{"init": pose, "goal": pose, "method": ..}`, which is planned first.

use std::io::Write;
use std::path::PathBuf;

use crate::execution::{Execution, ExecutionScene};
use crate::math::iso_from_array;
use crate::planning::Trajectory;
use crate::scenario::ConfigSpec;
use crate::shared::TaskSpec;
use crate::tasks::PlanLine;
use anyhow::{Result, anyhow, bail};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::Method;
use super::args::ScenarioArgs;
use super::lines::stdin_lines;
use super::plan::{Session, parse_task};

/// `sharedgrasp execute`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    common: ScenarioArgs,
    /// Feasibility energy model (from `train`) for task lines of the JR and JO methods.
    #[arg(long)]
    model: Option<PathBuf>,
    /// Start configuration of task lines: comma-separated joint values, or the name of a group
    /// state of the scenario's `robot.srdf` (default: the scenario's `robot.seed_config`).
    #[arg(long, allow_hyphen_values = true)]
    start: Option<ConfigSpec>,
    /// Lines planned and executed together (in parallel) per batch.
    #[arg(long, default_value_t = 32)]
    batch: usize,
}

/// A plan line as `plan --json` writes it: what executing it needs.
#[derive(Deserialize)]
struct PlannedLine {
    init: Vec<f64>,
    goal: Vec<f64>,
    trajectory: Option<Trajectory>,
    #[serde(default)]
    method: Option<Method>,
    #[serde(default)]
    grasp: Option<u32>,
    #[serde(default)]
    reason: Option<String>,
}

/// One outcome line.
#[derive(Serialize)]
struct ExecuteLine {
    /// How the task picked its grasp, when the line says.
    method: Option<Method>,
    /// The grasp the plan uses.
    grasp: Option<u32>,
    #[serde(flatten)]
    execution: Execution,
}

/// A plan to execute (or a line without one, with the planner's reason).
struct Job {
    /// The stdin line number.
    n: usize,
    init: crate::math::Iso,
    goal: crate::math::Iso,
    trajectory: Option<Trajectory>,
    method: Option<Method>,
    grasp: Option<u32>,
    reason: Option<String>,
}

/// A line read and not yet executed.
enum Pending {
    /// A task to plan first, with its line number.
    Task(usize, TaskSpec),
    /// A plan.
    Plan(Job),
}

/// The outcome of stdin line `n`'s plan, or of its having none (`reason` says why).
pub fn execute_line(
    scene: &ExecutionScene,
    n: usize,
    trajectory: Option<&Trajectory>,
    init: &crate::math::Iso,
    goal: &crate::math::Iso,
    reason: Option<&str>,
) -> Result<Execution> {
    match trajectory {
        Some(t) => scene
            .execute(t, init, goal)
            .map_err(|e| anyhow!("<stdin>:{n}: {e}")),
        None => Ok(scene.not_planned(init, goal, reason.unwrap_or("no plan"))),
    }
}

/// Executes the stdin lines in batches of `--batch`.
pub fn run(args: Args) -> Result<()> {
    let common = &args.common;
    common.start_threads()?;
    if args.batch == 0 {
        bail!("--batch must be at least 1");
    }
    let mut session = Session::open(common, args.model.as_deref(), args.start.as_ref(), None)?;
    let scene = session.setup.execution_scene()?;
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    let mut pending: Vec<Pending> = Vec::new();
    for line in stdin_lines() {
        let (n, line) = line?;
        if line.trim().is_empty() {
            continue;
        }
        pending.push(read_line(&session, n, &line, args.model.is_some())?);
        if pending.len() == args.batch {
            flush(&mut session, &scene, &mut pending, common.json, &mut out)?;
        }
    }
    flush(&mut session, &scene, &mut pending, common.json, &mut out)?;
    out.flush()?;
    Ok(())
}

/// A plan line (it has a `trajectory` field) or a task line.
fn read_line(session: &Session, n: usize, line: &str, has_model: bool) -> Result<Pending> {
    let value: serde_json::Value =
        serde_json::from_str(line).map_err(|e| anyhow!("<stdin>:{n}: {e}"))?;
    if value.get("trajectory").is_none() {
        return Ok(Pending::Task(n, parse_task(session, n, line, has_model)?));
    }
    let p: PlannedLine = serde_json::from_value(value).map_err(|e| {
        anyhow!("<stdin>:{n}: {e}: expected a plan line as `plan --json` writes it")
    })?;
    let pose = |v: &[f64], which: &str| {
        iso_from_array(v).map_err(|e| anyhow!("<stdin>:{n}: {which}: {e}"))
    };
    Ok(Pending::Plan(Job {
        n,
        init: pose(&p.init, "init")?,
        goal: pose(&p.goal, "goal")?,
        trajectory: p.trajectory,
        method: p.method,
        grasp: p.grasp,
        reason: p.reason,
    }))
}

/// Plans the pending tasks, executes every plan in parallel, and writes the lines in input
/// order.
fn flush(
    session: &mut Session,
    scene: &ExecutionScene,
    pending: &mut Vec<Pending>,
    json: bool,
    out: &mut impl Write,
) -> Result<()> {
    let specs: Vec<TaskSpec> = pending
        .iter()
        .filter_map(|p| match p {
            Pending::Task(_, t) => Some(*t),
            Pending::Plan(_) => None,
        })
        .collect();
    let mut planned = session.plan(&specs).into_iter();
    let jobs: Vec<Job> = pending
        .drain(..)
        .map(|p| match p {
            Pending::Task(n, spec) => {
                let line: PlanLine = planned.next().expect("one plan line per task");
                Job {
                    n,
                    init: spec.init,
                    goal: spec.goal,
                    trajectory: line.trajectory,
                    method: Some(line.method),
                    grasp: line.grasp,
                    reason: line.reason,
                }
            }
            Pending::Plan(job) => job,
        })
        .collect();
    let lines: Vec<Result<ExecuteLine>> = jobs
        .into_par_iter()
        .map(|job| {
            let t = job.trajectory.as_ref();
            let reason = job.reason.as_deref();
            let execution = execute_line(scene, job.n, t, &job.init, &job.goal, reason)?;
            Ok(ExecuteLine {
                method: job.method,
                grasp: job.grasp,
                execution,
            })
        })
        .collect();
    for line in lines {
        let line = line?;
        if json {
            writeln!(out, "{}", serde_json::to_string(&line)?)?;
        } else {
            writeln!(out, "{}", summary(&line.execution))?;
        }
    }
    Ok(())
}

/// An outcome in words.
pub fn summary(e: &Execution) -> String {
    let at = format!(
        "{:.1} mm and {:.1} deg from the goal, slip {:.1} mm",
        1e3 * e.position_error_m,
        e.angle_error_deg,
        1e3 * e.slip_m
    );
    match e.reason {
        None => format!("executed: came to rest {at}"),
        Some(r) => format!(
            "not executed ({:?}): {}; {at}",
            r.name(),
            e.detail.as_deref().unwrap_or("")
        ),
    }
}
