//! `sharedgrasp plan`: pick-and-place motions, one result line per stdin task line.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::execution::ExecutionScene;
use crate::scenario::{ConfigSpec, LoadedScenario};
use crate::setup::Setup;
use crate::shared::{SharedSearch, TaskSpec};
use crate::tasks::PlanLine;
use anyhow::{Context, Result, anyhow, bail};
use rayon::prelude::*;

use super::args::ScenarioArgs;
use super::execute::execute_line;
use super::lines::{TASK_FIELDS, expect_object, stdin_lines};

/// `sharedgrasp plan`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    common: ScenarioArgs,
    /// Feasibility energy model (from `train`) for the JR and JO methods.
    #[arg(long)]
    model: Option<PathBuf>,
    /// Start configuration: comma-separated joint values, or the name of a group state of
    /// the scenario's `robot.srdf` (default: the scenario's `robot.seed_config`).
    #[arg(long, allow_hyphen_values = true)]
    start: Option<ConfigSpec>,
    /// Tasks planned together (in parallel) per batch.
    #[arg(long, default_value_t = 32)]
    batch: usize,
    /// The share of the robot's velocity limits the trajectories may use, in (0, 1], as
    /// MoveIt's `max_velocity_scaling_factor` (default: `planning.velocity_scaling`, else the
    /// joint_limits.yaml's default factor, else 1).
    #[arg(long)]
    velocity_scaling: Option<f64>,
    /// The share of the acceleration limits, in (0, 1], as `--velocity-scaling`.
    #[arg(long)]
    acceleration_scaling: Option<f64>,
    /// Also execute each plan in rapier physics (the scenario's `execution` section) and add
    /// its outcome to the line as `execution` (see `sharedgrasp execute`).
    #[arg(long)]
    execute: bool,
    /// Give up on a task whose poses share no grasp that plans, instead of planning it through
    /// intermediate placements (the scenario's `regrasp` section; guided by the energies with
    /// `--model`).
    #[arg(long)]
    no_regrasp: bool,
    /// Also write each planned trajectory as CSV (the JSON point fields: `t,time_from_start.sec,..,positions.J..,velocities.J..,accelerations.J..,gripper`) to DIR/task-LINE.csv.
    #[arg(long)]
    csv: Option<PathBuf>,
}

/// Plans the stdin tasks in batches of `--batch`, from `--start`.
pub fn run(args: Args) -> Result<()> {
    let common = &args.common;
    common.start_threads()?;
    if args.batch == 0 {
        bail!("--batch must be at least 1");
    }
    let scaling = (args.velocity_scaling, args.acceleration_scaling);
    let mut session = Session::open(
        common,
        args.model.as_deref(),
        args.start.as_ref(),
        Some(scaling),
    )?
    .with_regrasp(!args.no_regrasp)?;
    let scene = (args.execute)
        .then(|| session.setup.execution_scene())
        .transpose()?;
    let mut batch = Batch {
        session: &mut session,
        scene: scene.as_ref(),
        csv: args.csv.as_deref(),
        json: common.json,
        out: std::io::BufWriter::new(std::io::stdout().lock()),
        pending: Vec::new(),
    };
    for line in stdin_lines() {
        let (n, line) = line?;
        if line.trim().is_empty() {
            continue;
        }
        let spec = parse_task(batch.session, n, &line, args.model.is_some())?;
        batch.pending.push((n, spec));
        if batch.pending.len() == args.batch {
            batch.flush()?;
        }
    }
    batch.flush()?;
    batch.out.flush()?;
    Ok(())
}

/// What planning stdin's tasks needs: the set-up, the search over its grasps (with the model,
/// when given), the start configuration and the tasks' seed.
pub struct Session {
    /// The scenario's set-up.
    pub setup: Setup,
    search: SharedSearch,
    start: Vec<f64>,
    seed: u64,
    /// The placements' canonical poses, when tasks that fail are regrasped.
    regrasp: Option<Vec<crate::math::Iso>>,
    /// Whether the session has an energy model (which then guides regrasps).
    guided: bool,
}

impl Session {
    /// Loads the scenario of `common` with `model` for the J methods, from `start` (default the
    /// seed configuration); `scaling` gives `plan`'s velocity and acceleration scaling factors
    /// over the scenario's.
    pub fn open(
        common: &ScenarioArgs,
        model: Option<&Path>,
        start: Option<&ConfigSpec>,
        scaling: Option<(Option<f64>, Option<f64>)>,
    ) -> Result<Self> {
        let mut loaded = LoadedScenario::load(&common.scenario)?;
        if let Some((velocity, acceleration)) = scaling {
            // the request's factors over the scenario's, in the range the options state
            let planning = &mut loaded.scenario.planning;
            planning.velocity_scaling = velocity.or(planning.velocity_scaling);
            planning.acceleration_scaling = acceleration.or(planning.acceleration_scaling);
            planning
                .validate()
                .map_err(|e| anyhow!("--{}: {}", e.field.replace('_', "-"), e.message))?;
        }
        let setup = Setup::build(&loaded, &common.packages.map())?;
        let start = match start {
            Some(q) => setup.config(q, "--start")?,
            None => setup.seed_config.clone(),
        };
        setup
            .robot
            .chain
            .check_config(&start)
            .map_err(|e| anyhow!("--start: {e}"))?;
        let search = match model {
            Some(m) => setup.shared_search_with_model(m)?,
            None => setup.shared_search()?,
        };
        let seed = crate::hash::stage_seed(loaded.scenario.seed, "plan");
        Ok(Self {
            setup,
            search,
            start,
            seed,
            regrasp: None,
            guided: model.is_some(),
        })
    }

    /// Plans tasks that fail (their poses share no grasp, or none that planned) through
    /// intermediate placements when `on` and the scenario's `regrasp.max_steps` allows one.
    pub fn with_regrasp(mut self, on: bool) -> Result<Self> {
        if on && self.setup.loaded.scenario.regrasp.max_steps > 0 {
            let placements = self.setup.placements()?;
            self.regrasp = Some(placements.iter().map(|p| p.pose).collect());
        }
        Ok(self)
    }

    /// Plans `tasks` together, one line each, in order; with regrasping on, each task that
    /// failed on poses clear of obstacles is then planned through intermediate placements.
    pub fn plan(&mut self, tasks: &[TaskSpec]) -> Vec<PlanLine> {
        let answers = self.search.run_tasks(tasks, Some(&self.start));
        let mut searched = Vec::with_capacity(tasks.len());
        let mut lines: Vec<PlanLine> = (tasks.iter().zip(answers))
            .map(|(spec, a)| {
                searched.push(a.is_ok());
                match a {
                    Ok(a) => PlanLine::new(spec, &a),
                    Err(e) => PlanLine::refused(spec, super::search_error(&e)),
                }
            })
            .collect();
        let Some(placements) = &self.regrasp else {
            return lines;
        };
        let world = &self.setup.world;
        let scenario = &self.setup.loaded.scenario;
        for ((line, spec), searched) in lines.iter_mut().zip(tasks).zip(searched) {
            let clear = [spec.init, spec.goal]
                .iter()
                .all(|p| world.object_blocked(p).is_none());
            if line.success || !searched || !clear {
                continue;
            }
            let task = crate::regrasp::RegraspTask {
                start: &self.start,
                init: spec.init,
                goal: spec.goal,
                seed: spec.seed,
            };
            let (ws, opts) = (&scenario.sampling.workspace, &scenario.regrasp);
            match self
                .search
                .regrasp(&task, placements, ws, opts, self.guided)
            {
                Ok(outcome) => line.regrasped(outcome, self.guided),
                Err(e) => {
                    let before = line.reason.take().unwrap_or_default();
                    line.reason = Some(format!("{before}; regrasp: {}", super::search_error(&e)));
                }
            }
        }
        lines
    }
}

/// Reads the task on stdin line `n` (its seed is the 0-based line index unless it gives one);
/// refuses a J method without a model.
pub fn parse_task(session: &Session, n: usize, line: &str, has_model: bool) -> Result<TaskSpec> {
    let spec = expect_object(line, TASK_FIELDS)
        .map_err(|e| e.to_string())
        .and_then(|()| crate::tasks::parse(line, session.seed ^ (n - 1) as u64))
        .map_err(|e| anyhow!("<stdin>:{n}: {e}"))?;
    if spec.method.predicts() && !has_model {
        bail!("<stdin>:{n}: method {:?} needs --model", spec.method);
    }
    Ok(spec)
}

/// The tasks read and not yet planned, with what planning them needs.
struct Batch<'a, W> {
    session: &'a mut Session,
    /// The physics scene, with `--execute`.
    scene: Option<&'a ExecutionScene>,
    /// The `--csv` folder.
    csv: Option<&'a Path>,
    json: bool,
    out: W,
    /// Tasks with their 1-based stdin line numbers.
    pending: Vec<(usize, TaskSpec)>,
}

impl<W: Write> Batch<'_, W> {
    /// Plans the pending tasks together (and executes their plans, in parallel, with
    /// `--execute`), and writes their lines (and CSV files), in input order.
    fn flush(&mut self) -> Result<()> {
        let specs: Vec<_> = self.pending.iter().map(|(_, t)| *t).collect();
        let mut lines = self.session.plan(&specs);
        if let Some(scene) = self.scene {
            lines
                .par_iter_mut()
                .zip(&specs)
                .zip(&self.pending)
                .try_for_each(|((line, spec), (n, _))| -> Result<()> {
                    let (t, why) = (line.trajectory.as_ref(), line.reason.as_deref());
                    let e = execute_line(scene, *n, t, &spec.init, &spec.goal, why)?;
                    line.execution = Some(e);
                    Ok(())
                })?;
        }
        for ((n, _), line) in self.pending.drain(..).zip(lines) {
            if let (Some(dir), Some(t)) = (self.csv, &line.trajectory) {
                let mut text = Vec::new();
                t.write_csv(&mut text)?;
                let p = dir.join(format!("task-{n}.csv"));
                crate::output::write_atomic(&p, &text)
                    .with_context(|| format!("{}", p.display()))?;
            }
            if self.json {
                writeln!(self.out, "{}", serde_json::to_string(&line)?)?;
            } else {
                writeln!(self.out, "task {n}: {}", summary(&line))?;
            }
        }
        Ok(())
    }
}

/// A task's outcome in words.
fn summary(line: &PlanLine) -> String {
    let stages = line.regrasp.as_ref().map_or(&[][..], |r| &r.stages[..]);
    let planned = match (&line.trajectory, line.grasp) {
        (Some(t), Some(_)) if !stages.is_empty() => format!(
            "planned with {} regrasp(s), grasps {}: {} points, {:.2} s",
            stages.len() - 1,
            stages
                .iter()
                .map(|s| s.grasp.to_string())
                .collect::<Vec<_>>()
                .join(" then "),
            t.points.len(),
            t.duration()
        ),
        (Some(t), Some(g)) => format!(
            "planned with grasp {g} after {} attempt(s): {} points, {:.2} s",
            line.attempts,
            t.points.len(),
            t.duration()
        ),
        _ => format!(
            "failed after {} attempt(s): {}",
            line.attempts,
            line.reason.as_deref().unwrap_or("no reason given")
        ),
    };
    match &line.execution {
        Some(e) if line.trajectory.is_some() => {
            format!("{planned}; {}", super::execute::summary(e))
        }
        _ => planned,
    }
}
