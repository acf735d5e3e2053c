//! `sharedgrasp train`: fits the feasibility energy model on a dataset and saves it.

use std::path::PathBuf;

use crate::learning::fit::ModelKind;
use crate::scenario::LoadedScenario;
use crate::setup::Setup;
use anyhow::Result;

use super::args::{PackageArgs, set_threads};
use super::lines::say;

/// `sharedgrasp train`.
#[derive(clap::Args)]
pub struct Args {
    /// The scenario file (.ron) the dataset was made from (its `learning` settings).
    #[arg(long)]
    scenario: PathBuf,
    /// The dataset folder (from `sharedgrasp dataset`).
    #[arg(long)]
    data: PathBuf,
    /// The model file to write.
    #[arg(long)]
    out: PathBuf,
    /// Share of the training poses to use.
    #[arg(long, default_value_t = 1.0)]
    fraction: f64,
    /// `feasibility` (F, J and L use it) or `pair` (the D model, on the d_* splits).
    #[arg(long, default_value = "feasibility")]
    model: ModelKind,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Print the model's metadata as JSON instead of a summary.
    #[arg(long)]
    json: bool,
    // the set-up that gives the grasp set loads the robot too, which may need packages
    #[command(flatten)]
    packages: PackageArgs,
}

/// Trains the model and writes it to `--out` (safetensors).
pub fn run(args: Args) -> Result<()> {
    set_threads(args.threads)?;
    let loaded = LoadedScenario::load(&args.scenario)?;
    let planned = Setup::build(&loaded, &args.packages.map())?.planned(&args.data)?;
    let model = crate::learning::fit::fit(
        &planned,
        args.model,
        args.fraction,
        &loaded.scenario.learning,
        true,
    )?;
    model.save(&args.out)?;
    let m = &model.meta;
    if args.json {
        return say(serde_json::to_string(m)?);
    }
    let best = m.epochs.iter().map(|e| e.test_f1).fold(0.0, f64::max);
    say(format!(
        "{} samples, {} epochs, best test F1 {:.3}; h_f = {:.3}, h_s = {:.3}; {:.0} samples/s; wrote {}",
        m.samples,
        m.epochs.len(),
        best,
        m.thresholds.h_f,
        m.thresholds.h_s,
        m.samples_per_second,
        args.out.display()
    ))
}
