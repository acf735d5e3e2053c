//! The `sharedgrasp` command line: [`run_command_line`] parses the arguments, runs the command
//! and alone decides the exit code: 0 on success, 2 for bad input (a file that cannot be read or
//! parsed, a malformed input line), with one line on stderr.
//!
//! The commands live one module each with their clap arguments and the function that runs them,
//! beside what several of them share: [`args`] (flattened argument groups and value parsers) and
//! [`lines`] (stdin lines in, text or JSON lines out). A command reads its inputs, calls the
//! library and prints what it returns; its errors go back to [`run_command_line`].

use std::process::ExitCode;

use clap::{Parser, Subcommand};

pub mod args;
pub mod bench;
pub mod check_collision;
pub mod dataset;
pub mod execute;
pub mod experiment;
pub mod fk;
pub mod grasps;
pub mod ik;
pub mod lines;
pub mod placements;
pub mod plan;
pub mod plot;
pub mod render;
pub mod report;
pub mod run;
pub mod shared;
pub mod train;

/// How a task picks its grasp, imported here alone so that the commands do not depend on which
/// library module holds it.
pub use crate::selection::Method;

/// A search error as the command line says it: a J method without a model is told the flag that
/// loads one.
pub fn search_error(e: &crate::SearchError) -> String {
    match e {
        crate::SearchError::NoModel(m) => {
            format!("method {m:?} needs an energy model: give --model")
        }
        e => e.to_string(),
    }
}

#[derive(Parser)]
#[command(
    name = "sharedgrasp",
    version,
    about = "Shared grasps and pick-and-place planning"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario file and report.
    Run(run::Args),
    /// Forward kinematics: JSON lines of joint values on stdin, tip poses out.
    Fk(fk::Args),
    /// Inverse kinematics: JSON lines of tip poses [x, y, z, qx, qy, qz, qw] on stdin.
    Ik(ik::Args),
    /// Stable placements of a mesh on the table, each checked by a rapier drop.
    Placements(placements::Args),
    /// Antipodal grasp candidates on a mesh.
    Grasps(grasps::Args),
    /// Shared grasps of object pose pairs: JSON lines {"init": pose, "goal": pose} on stdin.
    Shared(shared::Args),
    /// Planned data: object poses labelled with feasible masks over G0 (resumable; shardable).
    Dataset(dataset::Args),
    /// Train the feasibility energy model on a dataset; writes a safetensors model file.
    Train(train::Args),
    /// Run one of the paper's experiments from a scenario (writes JSON and Markdown results).
    Experiment(experiment::Args),
    /// Gather the experiments' results into one Markdown report (EXPERIMENTS.md), each table
    /// beside the paper's with a line on each difference.
    Report(report::Args),
    /// Plan pick-and-place motions: JSON lines of tasks on stdin
    /// ({"init": pose, "goal": pose, "method": "A"|"R"|"JR"|"JO"}), one result line per task.
    Plan(plan::Args),
    /// Execute plans in rapier physics: JSON lines of plans (as `plan --json` writes them) or of
    /// tasks (planned first) on stdin, one outcome line per line.
    Execute(execute::Args),
    /// Figures compared in one process: `bench shared` times method A against J^O; `bench plan`
    /// gives each method's pick-and-place planning success (S_M) and attempts (N).
    Bench(bench::Args),
    /// 3-D pictures of a scenario: a glTF 2.0 binary (.glb) and a PNG still of the scene, the
    /// grasp candidates coloured by feasibility, or an animated pick and place.
    Render(render::Args),
    /// Figures, each written as <out>/<what>.png and .svg: `thresholds` (F1 against h_f and h_s),
    /// `pr` (precision-recall of J, D, L, F), `energy` (one grasp's energy over the table beside
    /// its true feasibility), `timing` (time against candidate count for A and J).
    Plot(plot::Args),
    /// Collision check: JSON lines of joint configurations on stdin (or {"q": [..], "jaw": w}).
    CheckCollision(check_collision::Args),
}

/// Runs the `sharedgrasp` command line on this process's arguments: parses them (clap prints
/// help, version and usage errors itself and exits), runs the command, prints an error as one
/// line on stderr, and returns the exit code: success, or 2 for bad input. A reader that closes
/// the output pipe early (`| head`) ends the command successfully.
///
/// ```no_run
/// fn main() -> std::process::ExitCode {
///     sharedgrasp::run_command_line()
/// }
/// ```
pub fn run_command_line() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        // a reader that closed the pipe early (`| head`) is not an error of ours
        Err(e)
            if e.chain().any(|c| {
                c.downcast_ref::<std::io::Error>()
                    .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            }) =>
        {
            ExitCode::SUCCESS
        }
        Err(e) => {
            // Library errors print their own source; a context layer (such as `<stdin>:LINE`)
            // does not. Append each cause only when the message does not already say it.
            let mut msg = e.to_string();
            for cause in e.chain().skip(1) {
                let c = cause.to_string();
                if !msg.contains(&c) {
                    msg += &format!(": {c}");
                }
            }
            eprintln!("error: {msg}");
            ExitCode::from(2)
        }
    }
}

fn dispatch(command: Command) -> anyhow::Result<()> {
    match command {
        Command::Run(args) => run::run(args),
        Command::Fk(args) => fk::run(args),
        Command::Ik(args) => ik::run(args),
        Command::Placements(args) => placements::run(args),
        Command::Grasps(args) => grasps::run(args),
        Command::Shared(args) => shared::run(args),
        Command::Dataset(args) => dataset::run(args),
        Command::Train(args) => train::run(args),
        Command::Experiment(args) => experiment::run(args),
        Command::Report(args) => report::run(args),
        Command::Plan(args) => plan::run(args),
        Command::Execute(args) => execute::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Render(args) => render::run(args),
        Command::Plot(args) => plot::run(args),
        Command::CheckCollision(args) => check_collision::run(args),
    }
}
