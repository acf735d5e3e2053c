//! `sharedgrasp dataset`: planned data, object poses labelled with feasible masks over G0.

use std::path::PathBuf;

use crate::dataset::{GenerateOptions, Shard};
use crate::scenario::LoadedScenario;
use crate::setup::Setup;
use anyhow::{Result, bail};

use super::args::ScenarioArgs;
use super::lines::say;

/// `sharedgrasp dataset`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    common: ScenarioArgs,
    /// Output folder (default: the scenario's `dataset.out`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Label only chunks K, K+N, K+2N, ... (a job array's task K of N).
    #[arg(long)]
    shard: Option<Shard>,
}

/// Labels the chunks still missing (of this shard) and assembles the dataset once all are there.
pub fn run(args: Args) -> Result<()> {
    let common = &args.common;
    common.start_threads()?;
    let loaded = LoadedScenario::load(&common.scenario)?;
    let spec = loaded.scenario.dataset.clone();
    let dir = match (args.out, &spec.out) {
        (Some(d), _) => d,
        (None, Some(d)) => loaded.resolve(d),
        (None, None) => bail!(
            "{}: give --out DIR or dataset.out",
            common.scenario.display()
        ),
    };
    let opts = GenerateOptions {
        shard: args.shard,
        progress: true,
        max_chunks: None,
    };
    let r = Setup::build(&loaded, &common.packages.map())?.generate_dataset(&spec, &dir, &opts)?;
    if common.json {
        return say(serde_json::to_string(&r)?);
    }
    say(format!(
        "{} chunks: {} labelled now, {} already done, {} left to other shards; {}",
        r.chunks,
        r.labelled_now,
        r.already_done,
        r.left_to_other_shards,
        match &r.header {
            Some(h) => format!("assembled in {} ({:?} poses)", dir.display(), h.sets),
            None => "not assembled yet: chunks missing".into(),
        }
    ))
}
