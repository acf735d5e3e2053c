//! `sharedgrasp check-collision`: a collision verdict per stdin line of joint configurations.

use std::path::PathBuf;

use crate::collision::CollisionQuery;
use crate::scenario::LoadedScenario;
use crate::setup::Setup;
use anyhow::{Context, Result, anyhow};

use super::args::PackageArgs;
use super::lines::{each_line, parse_numbers, sorted_json};

/// `sharedgrasp check-collision`.
#[derive(clap::Args)]
pub struct Args {
    /// The scenario file (.ron).
    #[arg(long)]
    scenario: PathBuf,
    /// Print JSON lines ({"free": bool, "pair": [a, b] or null}) instead of text.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    packages: PackageArgs,
}

/// A stdin line in its object form: joint values and the jaw opening (m).
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Input {
    q: Vec<f64>,
    jaw: Option<f64>,
}

/// A `--json` line: whether the configuration is free, else the first pair of bodies in contact.
#[derive(serde::Serialize)]
struct Verdict<'a> {
    free: bool,
    pair: Option<[&'a str; 2]>,
}

/// Checks each stdin configuration (with the jaw fully open unless a line says otherwise) against
/// the scenario's scene, the object at its pose.
pub fn run(args: Args) -> Result<()> {
    let loaded = LoadedScenario::load(&args.scenario)?;
    let setup = Setup::build(&loaded, &args.packages.map())?;
    let (robot, world) = (&setup.robot, &setup.world);
    let params = setup.gripper.params.clone();
    let margin = loaded.scenario.collision.margin;
    let object = setup.object_pose();
    each_line(|_, line| {
        let (q, jaw) = if line.trim_start().starts_with('{') {
            let i: Input =
                serde_json::from_str(line).context("expected {\"q\": [..], \"jaw\": w}")?;
            (i.q, i.jaw.unwrap_or(params.jaw_max))
        } else {
            (parse_numbers(line)?, params.jaw_max)
        };
        robot.chain.check_config(&q)?;
        crate::scenario::check_jaw(&params, jaw).map_err(|m| anyhow!(m))?;
        let hit = world.check(&CollisionQuery {
            margin,
            object,
            ..CollisionQuery::robot(&q, jaw)
        });
        let pair = hit.map(|h| [world.body_name(h.a), world.body_name(h.b)]);
        if args.json {
            return sorted_json(&Verdict {
                free: hit.is_none(),
                pair,
            });
        }
        Ok(match pair {
            None => "free".into(),
            Some([a, b]) => format!("collision {a} {b}"),
        })
    })
}
