//! `sharedgrasp fk`: forward kinematics, a tip pose per stdin line of joint values.

use crate::math::iso_to_array;
use anyhow::Result;

use super::args::RobotArgs;
use super::lines::{each_line, fmt_numbers, parse_numbers, sorted_json};

/// `sharedgrasp fk`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    robot: RobotArgs,
    /// Print JSON lines ({"pose": [x, y, z, qx, qy, qz, qw]}) instead of text.
    #[arg(long)]
    json: bool,
}

/// A `--json` line: the tip pose, base frame, metres.
#[derive(serde::Serialize)]
struct FkLine {
    pose: [f64; 7],
}

/// Answers each stdin line of joint values (radians or metres) with the tip's pose.
pub fn run(args: Args) -> Result<()> {
    let r = args.robot.load()?;
    each_line(|_, line| {
        let q = parse_numbers(line)?;
        r.chain.check_config(&q)?;
        let pose = iso_to_array(&r.chain.tip_pose(&q));
        if args.json {
            sorted_json(&FkLine { pose })
        } else {
            Ok(fmt_numbers(&pose))
        }
    })
}
