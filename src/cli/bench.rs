//! `sharedgrasp bench`: figures compared in one process (see [`measure`]), as JSON or a line of
//! text each.

mod measure;

use std::path::PathBuf;

use crate::scenario::LoadedScenario;
use crate::setup::Setup;
use anyhow::{Context, Result, anyhow, bail};

use super::Method;
use super::args::ScenarioArgs;
use super::lines::say;

/// What `bench` measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum BenchWhich {
    /// Method A against J^O on the same pose pairs.
    Shared,
    /// Pick-and-place planning success and attempts per method.
    Plan,
    /// Trajectory durations, blended and time-optimal against stopping at every waypoint, over
    /// the same task paths (method A).
    Timing,
}

/// `sharedgrasp bench WHICH`.
#[derive(clap::Args)]
pub struct Args {
    /// The figure.
    which: BenchWhich,
    #[command(flatten)]
    common: ScenarioArgs,
    /// Feasibility energy model (from `train`) for J^O (needed by `shared`, and by `plan`
    /// when a J method is asked for).
    #[arg(long)]
    model: Option<PathBuf>,
    /// Pose pairs (tasks).
    #[arg(long, default_value_t = 200)]
    pairs: usize,
    /// Methods `bench plan` runs, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "A,JO")]
    methods: Vec<String>,
    /// `bench plan` without executing the plans in physics (no S_E).
    #[arg(long)]
    no_execute: bool,
    /// `bench plan` without planning the failed tasks again through intermediate placements.
    #[arg(long)]
    no_regrasp: bool,
}

/// Measures the figure over `--pairs` pose pairs drawn from the scenario.
pub fn run(args: Args) -> Result<()> {
    let common = &args.common;
    common.start_threads()?;
    let loaded = LoadedScenario::load(&common.scenario)?;
    let most = crate::geometry::poses::MAX_POSES / 2;
    let pairs = args.pairs;
    if !(1..=most).contains(&pairs) {
        bail!("--pairs must lie in [1, {most}], got {pairs}");
    }
    let setup = Setup::build(&loaded, &common.packages.map())?;
    match args.which {
        BenchWhich::Shared => {
            let model = args
                .model
                .context("bench shared needs --model (a feasibility model)")?;
            let b = measure::shared(&setup, &model, pairs)?;
            if common.json {
                return say(serde_json::to_string(&b)?);
            }
            say(format!(
                "{} candidates, {} pairs, {} threads: A {:.3} ms, J^O {:.3} ms to a verified answer ({:.2}x A's time; medians {:.3} and {:.3} ms, {:.2}x; J's energy pass {:.3} ms of it), {:.2} candidates verified; J^O's first pick shared in {:.1} % of the pairs A answered",
                b.candidates,
                b.pairs,
                b.threads,
                b.a_ms,
                b.j_ms,
                b.j_over_a,
                b.a_median_ms,
                b.j_median_ms,
                b.j_over_a_median,
                b.j_pass_median_ms,
                b.j_verified,
                100.0 * b.j_first_shared
            ))
        }
        BenchWhich::Timing => {
            let b = measure::timing(&setup, pairs)?;
            if common.json {
                return say(serde_json::to_string(&b)?);
            }
            say(format!(
                "{} of {} tasks compared: {:.1} s blended (deviation {} rad), {:.1} s stopping at every waypoint ({:.3}x), {:.1} s before this timing ({:.3}x; median {:.3}x, worst {:.3}x); the motion alone, without the jaw waits: {:.3}x and {:.3}x; {:.0} points per trajectory",
                b.compared,
                b.tasks,
                b.blended_s,
                b.blend_deviation,
                b.stop_at_waypoints_s,
                b.ratio_to_stops,
                b.before_s,
                b.ratio_to_before,
                b.median_ratio_to_before,
                b.worst_ratio_to_before,
                b.motion_ratio_to_stops,
                b.motion_ratio_to_before,
                b.points
            ))
        }
        BenchWhich::Plan => {
            let methods = args
                .methods
                .iter()
                .map(|m| {
                    serde_json::from_value::<Method>(serde_json::Value::String(m.clone()))
                        .map_err(|_| anyhow!("--methods: '{m}' is not one of A, R, JR, JO"))
                })
                .collect::<Result<Vec<_>>>()?;
            if methods.iter().any(|m| m.predicts()) && args.model.is_none() {
                bail!("--methods: JR and JO need --model");
            }
            let b = measure::plan(
                &setup,
                args.model.as_deref(),
                pairs,
                &methods,
                !args.no_execute,
                !args.no_regrasp,
            )?;
            if common.json {
                return say(serde_json::to_string(&b)?);
            }
            for m in &b.methods {
                let executed = match (m.s_e, m.s_e_planned, m.execute_ms_per_plan) {
                    (Some(all), Some(planned), Some(ms)) => format!(
                        "; S_E {:.1} % ({:.1} % of the plans; failures {:?}), {:.1} ms per execution",
                        100.0 * all,
                        100.0 * planned,
                        m.execution_failures,
                        ms
                    ),
                    _ => String::new(),
                };
                let regrasped = match (m.s_m_with_regrasp, m.regrasp_share) {
                    (Some(s), Some(share)) => format!(
                        "; with regrasps S_M {:.1} % ({:.1} % of the tasks through a regrasp{})",
                        100.0 * s,
                        100.0 * share,
                        m.s_e_regrasp.map_or(String::new(), |e| format!(
                            ", S_E {:.1} % of them",
                            100.0 * e
                        ))
                    ),
                    _ => String::new(),
                };
                say(format!(
                    "{:?}: S_M {:.1} % ({:.1} % of the {} tasks with a shared grasp), N {:.2}, {:.1} ms per task{executed}{regrasped}",
                    m.method,
                    100.0 * m.s_m,
                    100.0 * m.s_m_possible,
                    b.possible,
                    m.n,
                    m.ms_per_task
                ))?;
            }
            Ok(())
        }
    }
}
