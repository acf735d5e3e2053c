//! `sharedgrasp experiment`: one of the paper's experiments, its JSON and Markdown results.

use std::path::PathBuf;

use crate::experiment::Which;
use crate::scenario::LoadedScenario;
use anyhow::Result;

use super::args::ScenarioArgs;
use super::lines::say;

/// The experiments, as `experiment` spells them (the library's [`Which`]).
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum Experiment {
    /// Table I: S_G, T, S_M and N of R, A, J^R and J^O per candidate set.
    Table1,
    /// Table II: data efficiency of J, D, L and F.
    Table2,
    /// Table III: J, D, L and F on unseen grasps.
    Table3,
    /// Table IV: J, D, L and F on unseen objects.
    Table4,
    /// Hidden width against F1 and inference time.
    Widths,
    /// Regrasping through intermediate placements: energy-guided against analytic-only.
    Regrasp,
}

impl From<Experiment> for Which {
    fn from(e: Experiment) -> Which {
        match e {
            Experiment::Table1 => Which::Table1,
            Experiment::Table2 => Which::Table2,
            Experiment::Table3 => Which::Table3,
            Experiment::Table4 => Which::Table4,
            Experiment::Widths => Which::Widths,
            Experiment::Regrasp => Which::Regrasp,
        }
    }
}

/// `sharedgrasp experiment WHICH`.
#[derive(clap::Args)]
pub struct Args {
    /// The experiment.
    which: Experiment,
    #[command(flatten)]
    common: ScenarioArgs,
    /// Results folder (default: `experiment.out`, else results/<scenario name>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Dataset folder to use or fill (default: <out>/data).
    #[arg(long)]
    data: Option<PathBuf>,
    /// Folder the scenario's relative object meshes are read from, instead of the
    /// scenario's own (for scenarios/paper/*.ron over the paper's meshes).
    #[arg(long)]
    mesh_dir: Option<PathBuf>,
}

/// Runs the experiment; its results are written to the results folder and printed.
pub fn run(args: Args) -> Result<()> {
    let common = &args.common;
    common.start_threads()?;
    let mut loaded = LoadedScenario::load(&common.scenario)?;
    if let Some(d) = &args.mesh_dir {
        loaded = loaded.with_mesh_dir(d);
    }
    let out = crate::experiment::out_dir(&loaded, args.out.as_deref());
    let r = crate::experiment::run(
        args.which.into(),
        &loaded,
        &common.packages.map(),
        &out,
        args.data.as_deref(),
        true,
    )?;
    if common.json {
        say(serde_json::to_string(&r.json)?)
    } else {
        say(format!("{}\nwritten to {}", r.markdown, r.out.display()))
    }
}
