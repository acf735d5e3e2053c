//! `sharedgrasp placements`: a mesh's stable placements on the table, each checked by a drop.

use std::path::PathBuf;

use crate::scenario::LoadedScenario;
use anyhow::Result;

use super::args::MeshArgs;
use super::lines::{fmt_numbers, say};

/// `sharedgrasp placements`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    mesh: MeshArgs,
    /// Take placement and physics settings from this scenario's `object`.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// Finds the placements with the scenario's settings (the defaults without one).
pub fn run(args: Args) -> Result<()> {
    args.mesh.check_scale()?;
    let loaded = args
        .scenario
        .as_deref()
        .map(LoadedScenario::load)
        .transpose()?;
    let spec = loaded.as_ref().and_then(|l| l.scenario.object.clone());
    let (opts, drop, density) = match &spec {
        Some(o) => (o.placements.clone(), o.physics.clone(), o.density),
        None => Default::default(),
    };
    let density = if spec.is_some() { density } else { 1000.0 };
    let object =
        crate::objects::ObjectModel::load(&args.mesh.mesh, args.mesh.scale, None, density)?;
    for w in object.warnings() {
        eprintln!("warning: {w}");
    }
    let (_, report) = crate::objects::placements(&object, &opts, &drop);
    if args.json {
        return say(serde_json::to_string(&report)?);
    }
    say(format!("centre of mass {:?}", report.com))?;
    for (i, p) in report.placements.iter().enumerate() {
        say(format!(
            "{i:>3}  p = {:.4}  margin {:.3}  physics {}  pose {}",
            p.probability,
            p.margin,
            if p.physics_ok {
                "ok"
            } else {
                p.reason.as_deref().unwrap_or("failed")
            },
            fmt_numbers(&p.pose)
        ))?;
    }
    Ok(())
}
