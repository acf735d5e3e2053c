//! `sharedgrasp ik`: inverse kinematics, the joint solutions per stdin line of tip poses.

use crate::math::iso_from_array;
use crate::robot::{IkKind, IkSolver, NumericOptions};
use anyhow::{Context, Result};

use super::args::{Listed, RobotArgs};
use super::lines::{each_line, fmt_numbers, parse_numbers, sorted_json};

/// The spellings `--solver` accepts.
const SOLVERS: Listed<IkKind> = Listed::new(&[
    (
        "analytic",
        "Closed form; an error when the chain is not UR-family",
    ),
    ("numeric", "Damped least squares with random restarts"),
    (
        "auto",
        "Closed form when the chain's geometry allows it, numeric otherwise",
    ),
]);

/// `sharedgrasp ik`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    robot: RobotArgs,
    /// The IK solver.
    #[arg(long, default_value = "auto", value_parser = SOLVERS)]
    solver: IkKind,
    /// Configuration the solutions are sorted against, comma-separated.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    seed_config: Option<Vec<f64>>,
    /// Print JSON lines ({"solutions": [[..], ..]}) instead of text.
    #[arg(long)]
    json: bool,
}

/// A `--json` line: every solution within the joint limits, nearest the seed first.
#[derive(serde::Serialize)]
struct IkLine {
    solutions: Vec<Vec<f64>>,
}

/// Answers each stdin line `[x, y, z, qx, qy, qz, qw]` (base frame, metres) with its solutions.
pub fn run(args: Args) -> Result<()> {
    let r = args.robot.load()?;
    let s = IkSolver::new(&r.chain, args.solver, NumericOptions::default())
        .with_context(|| format!("{}", args.robot.robot.display()))?;
    let seed = match args.seed_config {
        Some(q) => {
            r.chain.check_config(&q).context("--seed-config")?;
            q
        }
        None => vec![0.0; r.chain.dof()],
    };
    each_line(|_, line| {
        let p = iso_from_array(&parse_numbers(line)?)?;
        let solutions = s.solve(&r.chain, &p, &seed);
        if args.json {
            sorted_json(&IkLine { solutions })
        } else if solutions.is_empty() {
            Ok("unreachable".into())
        } else {
            Ok(solutions
                .iter()
                .map(|q| fmt_numbers(q))
                .collect::<Vec<_>>()
                .join("\n"))
        }
    })
}
