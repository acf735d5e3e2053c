//! `sharedgrasp plan`: pick-and-place motions, one result line per stdin task line.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::scenario::{ConfigSpec, LoadedScenario};
use crate::setup::Setup;
use crate::shared::{SharedSearch, TaskSpec};
use crate::tasks::PlanLine;
use anyhow::{Context, Result, anyhow, bail};

use super::args::ScenarioArgs;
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
    let mut loaded = LoadedScenario::load(&common.scenario)?;
    // the request's factors over the scenario's, in the range the options state
    let planning = &mut loaded.scenario.planning;
    planning.velocity_scaling = args.velocity_scaling.or(planning.velocity_scaling);
    planning.acceleration_scaling = args.acceleration_scaling.or(planning.acceleration_scaling);
    planning
        .validate()
        .map_err(|e| anyhow!("--{}: {}", e.field.replace('_', "-"), e.message))?;
    let packages = common.packages.map();
    let setup = Setup::build(&loaded, &packages)?;
    let start = match &args.start {
        Some(q) => setup.config(q, "--start")?,
        None => setup.seed_config.clone(),
    };
    setup
        .robot
        .chain
        .check_config(&start)
        .map_err(|e| anyhow!("--start: {e}"))?;
    let mut search = match &args.model {
        Some(m) => setup.shared_search_with_model(m)?,
        None => setup.shared_search()?,
    };
    let seed = crate::hash::stage_seed(loaded.scenario.seed, "plan");
    let mut batch = Batch {
        search: &mut search,
        start: &start,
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
        // the task seed stays the 0-based line index it always was
        let spec = expect_object(&line, TASK_FIELDS)
            .map_err(|e| e.to_string())
            .and_then(|()| crate::tasks::parse(&line, seed ^ (n - 1) as u64))
            .map_err(|e| anyhow!("<stdin>:{n}: {e}"))?;
        if spec.method.predicts() && args.model.is_none() {
            bail!("<stdin>:{n}: method {:?} needs --model", spec.method);
        }
        batch.pending.push((n, spec));
        if batch.pending.len() == args.batch {
            batch.flush()?;
        }
    }
    batch.flush()?;
    batch.out.flush()?;
    Ok(())
}

/// The tasks read and not yet planned, with what planning them needs.
struct Batch<'a, W> {
    search: &'a mut SharedSearch,
    start: &'a [f64],
    /// The `--csv` folder.
    csv: Option<&'a Path>,
    json: bool,
    out: W,
    /// Tasks with their 1-based stdin line numbers.
    pending: Vec<(usize, TaskSpec)>,
}

impl<W: Write> Batch<'_, W> {
    /// Plans the pending tasks together and writes their lines (and CSV files), in input order.
    fn flush(&mut self) -> Result<()> {
        let specs: Vec<_> = self.pending.iter().map(|(_, t)| *t).collect();
        let answers = self.search.run_tasks(&specs, Some(self.start));
        for ((n, spec), a) in self.pending.drain(..).zip(answers) {
            let line = match a {
                Ok(a) => PlanLine::new(spec.method, &a),
                Err(e) => PlanLine::refused(spec.method, super::search_error(&e)),
            };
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
    match (&line.trajectory, line.grasp) {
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
    }
}
