//! `sharedgrasp grasps`: antipodal grasp candidates on a mesh.

use std::path::PathBuf;

use crate::geometry::{Gripper, GripperPreset};
use crate::grasps::AntipodalOptions;
use crate::grasps::antipodal::AntipodalStats;
use crate::math::iso_to_array;
use crate::scenario::{GraspSource, LoadedScenario};
use anyhow::{Context, Result, bail};

use super::args::{Listed, MeshArgs};
use super::lines::{say, sorted_json};

/// The spellings `--gripper` accepts.
const GRIPPERS: Listed<GripperPreset> = Listed::new(&[
    (
        "wrs",
        "The paper's WRS gripper v3: jaw 0-0.104 m, TCP 0.16 m",
    ),
    (
        "robotiq",
        "Robotiq 2F-85: stroke 0-0.085 m, grasp point 0.156 m (also robotiq2f85, robotiq_2f85)",
    ),
]);

/// `sharedgrasp grasps`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    mesh: MeshArgs,
    /// Gripper preset (default: the scenario's, else wrs).
    #[arg(long, value_parser = GRIPPERS)]
    gripper: Option<GripperPreset>,
    /// Exact number of candidates (at least 1).
    #[arg(long)]
    count: Option<usize>,
    /// Seed of the sampler (default: the scenario's, else 0).
    #[arg(long)]
    seed: Option<u64>,
    /// Take sampler and gripper settings from this scenario.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Also write the set to this file (.ron or the paper's .csv).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// The `--json` output: every candidate, the set's hash and the sampler's statistics.
#[derive(serde::Serialize)]
struct GraspsOutput<'a> {
    grasps: Vec<GraspEntry>,
    hash: String,
    stats: &'a AntipodalStats,
}

/// One candidate: the TCP pose in the object frame `[x, y, z, qx, qy, qz, qw]`, the jaw width (m).
#[derive(serde::Serialize)]
struct GraspEntry {
    pose: [f64; 7],
    width: f64,
}

/// Samples the candidates with the scenario's settings, the flags over them.
pub fn run(args: Args) -> Result<()> {
    args.mesh.check_scale()?;
    if args.count == Some(0) {
        bail!("--count must be at least 1");
    }
    let loaded = args
        .scenario
        .as_deref()
        .map(LoadedScenario::load)
        .transpose()?;
    let mut opts = match loaded.as_ref().and_then(|l| l.scenario.grasps.clone()) {
        Some(GraspSource::Sample(o)) => o,
        _ => AntipodalOptions::default(),
    };
    if args.count.is_some() {
        opts.count = args.count;
    }
    if let Some(k) = args.seed {
        opts.seed = k;
    }
    let g = match (args.gripper, &loaded) {
        (Some(p), _) => Gripper::new(p.params(), Default::default())?,
        (None, Some(l)) => Gripper::new(l.gripper_params()?, l.scenario.gripper.mount.iso())?,
        (None, None) => Gripper::new(GripperPreset::Wrs.params(), Default::default())?,
    };
    let mesh = &args.mesh.mesh;
    let object = crate::objects::ObjectModel::load(mesh, args.mesh.scale, None, 1000.0)?;
    for w in object.warnings() {
        eprintln!("warning: {w}");
    }
    let (set, stats) = crate::grasps::antipodal::sample(&object.mesh, &g, &opts)
        .with_context(|| format!("{}", mesh.display()))?;
    if let Some(p) = &args.out {
        set.save(p)?;
    }
    if args.json {
        let grasps = set
            .grasps
            .iter()
            .map(|x| GraspEntry {
                pose: iso_to_array(&x.pose),
                width: x.width,
            })
            .collect();
        return say(sorted_json(&GraspsOutput {
            grasps,
            hash: set.hash_hex(),
            stats: &stats,
        })?);
    }
    say(format!(
        "{} grasps (hash {}) from {} surface points, {} antipodal pairs, {} poses tried, {} in collision, {} merged",
        set.len(),
        set.hash_hex(),
        stats.surface_points,
        stats.antipodal_pairs,
        stats.poses_tried,
        stats.in_collision,
        stats.merged
    ))
}
