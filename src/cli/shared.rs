//! `sharedgrasp shared`: the shared grasps of each stdin line's object pose pair.

use std::collections::BTreeMap;
use std::path::PathBuf;

use crate::math::iso_from_array;
use crate::scenario::LoadedScenario;
use crate::setup::Setup;
use crate::shared::SharedAnswer;
use anyhow::{Context, Result, anyhow};

use super::Method;
use super::args::ScenarioArgs;
use super::lines::{TASK_FIELDS, each_line, expect_object, sorted_json};

/// `sharedgrasp shared`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    common: ScenarioArgs,
    /// Feasibility energy model (from `train`) for the JR and JO methods.
    #[arg(long)]
    model: Option<PathBuf>,
}

/// A stdin line: the object's initial and goal pose `[x, y, z, qx, qy, qz, qw]` (world frame).
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Pair {
    init: Vec<f64>,
    goal: Vec<f64>,
    #[serde(default = "method_a")]
    method: Method,
}

fn method_a() -> Method {
    Method::A
}

/// A `--json` line: the fields of the search's [`SharedAnswer`] (all but its candidate order)
/// and the method that gave it.
#[derive(serde::Serialize)]
struct SharedLine<'a> {
    feasible_init: &'a [u32],
    feasible_goal: &'a [u32],
    shared: &'a [u32],
    configs: BTreeMap<u32, Configs<'a>>,
    method: Method,
    selected: Option<u32>,
    selected_shared: bool,
    first: Option<u32>,
    first_shared: bool,
    verified: u32,
    time_ms: f64,
}

/// A shared grasp's configurations at the initial and at the goal pose.
#[derive(serde::Serialize)]
struct Configs<'a> {
    init: &'a [f64],
    goal: &'a [f64],
}

impl<'a> SharedLine<'a> {
    fn new(a: &'a SharedAnswer, method: Method) -> Self {
        SharedLine {
            feasible_init: &a.feasible_init,
            feasible_goal: &a.feasible_goal,
            shared: &a.shared,
            configs: a
                .configs
                .iter()
                .map(|(&g, (init, goal))| (g, Configs { init, goal }))
                .collect(),
            method,
            selected: a.selected,
            selected_shared: a.selected_shared,
            first: a.first,
            first_shared: a.first_shared,
            verified: a.verified,
            time_ms: a.time_ms,
        }
    }
}

/// Answers each stdin pose pair with the scenario's search (and the model, for the J methods).
pub fn run(args: Args) -> Result<()> {
    let common = &args.common;
    common.start_threads()?;
    let loaded = LoadedScenario::load(&common.scenario)?;
    let setup = Setup::build(&loaded, &common.packages.map())?;
    let mut search = match &args.model {
        Some(m) => setup.shared_search_with_model(m)?,
        None => setup.shared_search()?,
    };
    let seed = crate::hash::stage_seed(loaded.scenario.seed, "select");
    each_line(|n, line| {
        expect_object(line, TASK_FIELDS)?;
        let p: Pair =
            serde_json::from_str(line).with_context(|| format!("expected {TASK_FIELDS}"))?;
        let init = iso_from_array(&p.init).context("init")?;
        let goal = iso_from_array(&p.goal).context("goal")?;
        let a = search
            .query(&init, &goal, p.method, seed ^ n as u64)
            .map_err(|e| anyhow!(super::search_error(&e)))?;
        if common.json {
            // sorted_json: keys alphabetical at every level, as this line has always had them
            return sorted_json(&SharedLine::new(&a, p.method));
        }
        Ok(if p.method.predicts() {
            // the J methods check only their picks: say what they predicted and chose
            let pick = match a.selected {
                Some(g) => format!("grasp {g}"),
                None => "none".into(),
            };
            format!(
                "{:?}: {} predicted shared; answer {pick} after {} verified ({:.2} ms)",
                p.method,
                a.shared.len(),
                a.verified,
                a.time_ms
            )
        } else {
            format!(
                "{} feasible at init, {} at goal, {} shared: {:?}",
                a.feasible_init.len(),
                a.feasible_goal.len(),
                a.shared.len(),
                a.shared
            )
        })
    })
}
