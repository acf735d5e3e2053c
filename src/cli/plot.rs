//! `sharedgrasp plot`: the paper's figures, each as PNG and SVG.

use std::path::PathBuf;

use crate::plots::data::grid::GridSpec;
use crate::plots::make::{Inputs, What};
use crate::scenario::LoadedScenario;
use crate::setup::Setup;
use anyhow::Result;

use super::args::{PackageArgs, set_threads};
use super::lines::say;

/// The figures, as `plot` spells them (the library's [`What`]).
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum Figure {
    /// F1, precision and recall against h_f and h_s (validation split).
    Thresholds,
    /// Precision-recall curves of J, D, L and F (test splits).
    Pr,
    /// One grasp's energy over the table beside its true feasibility.
    Energy,
    /// Time against candidate count for A and J (from table1.json or `bench shared` JSON).
    Timing,
}

impl From<Figure> for What {
    fn from(f: Figure) -> What {
        match f {
            Figure::Thresholds => What::Thresholds,
            Figure::Pr => What::Pr,
            Figure::Energy => What::Energy,
            Figure::Timing => What::Timing,
        }
    }
}

/// `sharedgrasp plot WHAT`.
#[derive(clap::Args)]
pub struct Args {
    /// The figure.
    what: Figure,
    /// The scenario (thresholds, pr, energy).
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Folder the figures are written to.
    #[arg(long)]
    out: PathBuf,
    /// Feasibility energy model (from `train`): thresholds, pr, energy.
    #[arg(long)]
    model: Option<PathBuf>,
    /// Pair model (from `train --model pair`): adds D to `pr`.
    #[arg(long)]
    pair_model: Option<PathBuf>,
    /// The dataset folder the models were trained on (thresholds, pr).
    #[arg(long)]
    data: Option<PathBuf>,
    /// table1.json or `bench shared --json` output files (timing; repeatable).
    #[arg(long, num_args = 1..)]
    table1: Vec<PathBuf>,
    /// Grasp id mapped by `energy` (default: the one of lowest mean energy over the workspace).
    #[arg(long)]
    grasp: Option<usize>,
    /// Stable placement index mapped by `energy`.
    #[arg(long, default_value_t = 0)]
    placement: usize,
    /// Object yaw for `energy`, degrees.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    yaw: f64,
    /// Grid cells along the longer side of the map (`energy`).
    #[arg(long, default_value_t = 60)]
    cells: usize,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    packages: PackageArgs,
}

/// Makes the figure and writes `<out>/<what>.png` and `.svg`.
pub fn run(args: Args) -> Result<()> {
    set_threads(args.threads)?;
    let loaded = args
        .scenario
        .as_deref()
        .map(LoadedScenario::load)
        .transpose()?;
    let setup = (loaded.as_ref())
        .map(|l| Setup::build(l, &args.packages.map()))
        .transpose()?;
    let inputs = Inputs {
        setup: setup.as_ref(),
        model: args.model.as_deref(),
        pair_model: args.pair_model.as_deref(),
        data: args.data.as_deref(),
        table1: &args.table1,
        grid: GridSpec {
            grasp: args.grasp,
            placement: args.placement,
            yaw: args.yaw.to_radians(),
            cells: args.cells,
        },
    };
    let r = crate::plots::make::make(args.what.into(), &inputs, &args.out)?;
    if args.json {
        return say(serde_json::to_string(&r)?);
    }
    let files: Vec<String> = r.files.iter().map(|f| f.display().to_string()).collect();
    say(format!("{}\nwrote {}", r.summary, files.join(", ")))
}
