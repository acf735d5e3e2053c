//! `sharedgrasp render`: 3-D pictures of a scenario, a glTF binary and a PNG still.

use std::path::PathBuf;

use crate::math::{Iso, iso_from_array, iso_to_array};
use crate::render::{Content, RenderRequest, glb, raster};
use crate::scenario::LoadedScenario;
use crate::setup::Setup;
use anyhow::{Context, Result, anyhow, bail};

use super::args::PackageArgs;
use super::lines::{say, sorted_json};

/// What the picture shows, as `--what` spells it (the library's [`Content`]).
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum What {
    /// The robot at its seed configuration, the table, obstacles and the object at both poses.
    Scene,
    /// Every grasp candidate at both poses, coloured by feasibility (green: shared).
    Grasps,
    /// The pick and place of the first shared grasp that plans, animated (through intermediate
    /// placements when no shared grasp plans and the scenario allows regrasps).
    Trajectory,
    /// That pick and place executed in rapier physics, animated as simulated.
    Execution,
}

impl From<What> for Content {
    fn from(w: What) -> Content {
        match w {
            What::Scene => Content::Scene,
            What::Grasps => Content::Grasps,
            What::Trajectory => Content::Trajectory,
            What::Execution => Content::Execution,
        }
    }
}

/// `sharedgrasp render`.
#[derive(clap::Args)]
pub struct Args {
    /// The scenario file (.ron).
    #[arg(long)]
    scenario: PathBuf,
    /// What the picture shows.
    #[arg(long)]
    what: What,
    /// The .glb file to write.
    #[arg(long)]
    out: PathBuf,
    /// The PNG still to write (default: beside --out, same stem).
    #[arg(long)]
    png: Option<PathBuf>,
    /// The object's initial pose, "[x, y, z, qx, qy, qz, qw]" (world frame, metres; with
    /// --goal; default: drawn from the scenario's seed).
    #[arg(long, allow_hyphen_values = true)]
    init: Option<String>,
    /// The object's goal pose, as --init.
    #[arg(long, allow_hyphen_values = true)]
    goal: Option<String>,
    /// The PNG's size, WIDTHxHEIGHT pixels.
    #[arg(long, default_value = "800x600", value_parser = parse_size)]
    size: (u32, u32),
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    packages: PackageArgs,
}

/// The `--json` output: the files written and what they show.
#[derive(serde::Serialize)]
struct RenderOutput<'a> {
    glb: &'a PathBuf,
    png: &'a PathBuf,
    what: Content,
    nodes: usize,
    triangles: usize,
    /// The animation's length, seconds (a trajectory only).
    animation_seconds: Option<f64>,
    /// The object's poses `[x, y, z, qx, qy, qz, qw]`, world frame.
    init: [f64; 7],
    goal: [f64; 7],
    candidates: usize,
    shared: &'a [u32],
    grasp: Option<u32>,
    /// Every stage's grasp: one for a plain pick and place, one more per regrasp.
    grasps: &'a [u32],
    /// Where a regrasp plan puts the object down between its stages, `[x, y, z, qx, qy, qz, qw]`.
    intermediate: Vec<[f64; 7]>,
    /// How the physics run went (`--what execution` only).
    execution: Option<&'a crate::execution::Execution>,
    size: [u32; 2],
}

/// Renders the picture and writes the .glb and the PNG.
pub fn run(args: Args) -> Result<()> {
    let poses = match (&args.init, &args.goal) {
        (Some(i), Some(g)) => Some((parse_pose("--init", i)?, parse_pose("--goal", g)?)),
        (None, None) => None,
        _ => bail!("give both --init and --goal, or neither"),
    };
    let out = &args.out;
    let png = args
        .png
        .clone()
        .unwrap_or_else(|| out.with_extension("png"));
    if &png == out {
        bail!("--png {} is the same file as --out", png.display());
    }
    let (width, height) = args.size;
    let loaded = LoadedScenario::load(&args.scenario)?;
    let content = args.what.into();
    let request = RenderRequest { content, poses };
    let setup = Setup::build(&loaded, &args.packages.map())?;
    let p = crate::render::render(&setup, &request)
        .with_context(|| format!("{}", args.scenario.display()))?;
    crate::output::write_atomic(out, &glb::write(&p.scene))
        .with_context(|| format!("cannot write {}", out.display()))?;
    let image = raster::render_png(&p.scene, width, height)
        .with_context(|| format!("cannot encode {}", png.display()))?;
    crate::output::write_atomic(&png, &image)
        .with_context(|| format!("cannot write {}", png.display()))?;
    let seconds = p.scene.animation.as_ref().map(|a| a.duration());
    if args.json {
        return say(sorted_json(&RenderOutput {
            glb: out,
            png: &png,
            what: content,
            nodes: glb::node_count(&p.scene),
            triangles: p.scene.triangles(),
            animation_seconds: seconds,
            init: iso_to_array(&p.init),
            goal: iso_to_array(&p.goal),
            candidates: p.candidates,
            shared: &p.shared,
            grasp: p.grasp,
            grasps: &p.grasps,
            intermediate: p.intermediate.iter().map(iso_to_array).collect(),
            execution: p.execution.as_ref(),
            size: [width, height],
        })?);
    }
    say(format!(
        "wrote {} ({} nodes, {} triangles{}) and {} ({width}x{height})",
        out.display(),
        glb::node_count(&p.scene),
        p.scene.triangles(),
        match (seconds, p.grasp) {
            (Some(t), Some(_)) if p.grasps.len() > 1 => format!(
                ", {t:.2} s pick and place with {} regrasp(s), grasps {:?}{}",
                p.grasps.len() - 1,
                p.grasps,
                p.execution.as_ref().map_or(String::new(), executed)
            ),
            (Some(t), Some(g)) => format!(
                ", {t:.2} s pick and place with grasp {g}{}",
                p.execution.as_ref().map_or(String::new(), executed)
            ),
            (Some(t), None) => format!(", {t:.2} s animation"),
            _ => String::new(),
        },
        png.display()
    ))
}

/// How an execution went, for the text line.
fn executed(e: &crate::execution::Execution) -> String {
    match e.reason {
        None => format!(
            ", executed: the object rests {:.1} mm and {:.1} degrees from the goal",
            1e3 * e.position_error_m,
            e.angle_error_deg
        ),
        Some(why) => match &e.detail {
            Some(d) => format!(", not executed: {} ({d})", why.name()),
            None => format!(", not executed: {}", why.name()),
        },
    }
}

/// `WIDTHxHEIGHT`, each 16 to 8192 pixels.
fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("'{s}' is not WIDTHxHEIGHT with each 16 to 8192 pixels");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let n = |v: &str| {
        v.trim()
            .parse::<u32>()
            .ok()
            .filter(|v| (16..=8192).contains(v))
    };
    Ok((n(w).ok_or_else(bad)?, n(h).ok_or_else(bad)?))
}

/// A pose given on the command line as `[x, y, z, qx, qy, qz, qw]`. The numbers are read one by
/// one rather than as JSON, so that a `NaN` or `inf` is refused as what it is, not as bad JSON.
fn parse_pose(flag: &str, text: &str) -> Result<Iso> {
    let expected = || anyhow!("{flag}: expected [x, y, z, qx, qy, qz, qw], got '{text}'");
    let inner = text
        .trim()
        .strip_prefix('[')
        .and_then(|t| t.strip_suffix(']'))
        .ok_or_else(expected)?;
    let v = inner
        .split(',')
        .map(|n| n.trim().parse::<f64>().map_err(|_| expected()))
        .collect::<Result<Vec<f64>>>()?;
    iso_from_array(&v).with_context(|| flag.to_string())
}
