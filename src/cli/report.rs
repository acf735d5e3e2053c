//! `sharedgrasp report`: the experiments' results gathered into one Markdown report.

use std::path::PathBuf;

use anyhow::{Context, Result};

use super::lines::say;

/// `sharedgrasp report`.
#[derive(clap::Args)]
pub struct Args {
    /// The folder of experiment results, one subfolder per scenario.
    #[arg(long, default_value = "results")]
    results: PathBuf,
    /// Where the report goes.
    #[arg(long, default_value = "EXPERIMENTS.md")]
    out: PathBuf,
    /// Hand-written notes appended to the report, when the file exists.
    #[arg(long, default_value = "docs/experiments-notes.md")]
    notes: PathBuf,
    /// The pictures the report shows (its PNGs).
    #[arg(long, default_value = "docs")]
    docs: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// Builds the report and writes it to `--out`.
pub fn run(args: Args) -> Result<()> {
    let r = crate::report::build(&args.results, Some(&args.notes), &args.docs)?;
    let out = &args.out;
    crate::output::write_atomic(out, r.markdown.as_bytes())
        .with_context(|| out.display().to_string())?;
    if args.json {
        return say(serde_json::to_string(&r)?);
    }
    say(format!(
        "{} results ({}) gathered into {}",
        r.found.len(),
        r.found
            .iter()
            .map(|f| format!("{}/{}", f.run, f.table))
            .collect::<Vec<_>>()
            .join(", "),
        out.display()
    ))
}
