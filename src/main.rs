//! The `sharedgrasp` command line. It alone decides exit codes: 0 on success, 2 for bad input
//! (a file that cannot be read or parsed, a malformed input line), with one line on stderr.
//! Each command lives in its own module of [`cli`].

mod cli;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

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
    Run(cli::run::Args),
    /// Forward kinematics: JSON lines of joint values on stdin, tip poses out.
    Fk(cli::fk::Args),
    /// Inverse kinematics: JSON lines of tip poses [x, y, z, qx, qy, qz, qw] on stdin.
    Ik(cli::ik::Args),
    /// Stable placements of a mesh on the table, each checked by a rapier drop.
    Placements(cli::placements::Args),
    /// Antipodal grasp candidates on a mesh.
    Grasps(cli::grasps::Args),
    /// Shared grasps of object pose pairs: JSON lines {"init": pose, "goal": pose} on stdin.
    Shared(cli::shared::Args),
    /// Planned data: object poses labelled with feasible masks over G0 (resumable; shardable).
    Dataset(cli::dataset::Args),
    /// Train the feasibility energy model on a dataset; writes a safetensors model file.
    Train(cli::train::Args),
    /// Run one of the paper's experiments from a scenario (writes JSON and Markdown results).
    Experiment(cli::experiment::Args),
    /// Gather the experiments' results into one Markdown report (EXPERIMENTS.md), each table
    /// beside the paper's with a line on each difference.
    Report(cli::report::Args),
    /// Execute plans in rapier physics: JSON lines of plans (as `plan --json` writes them) or of
    /// tasks (planned first) on stdin, one outcome line per line.
    Execute(cli::execute::Args),
    /// Plan pick-and-place motions: JSON lines of tasks on stdin
    /// ({"init": pose, "goal": pose, "method": "A"|"R"|"JR"|"JO"}), one result line per task.
    Plan(cli::plan::Args),
    /// Figures compared in one process: `bench shared` times method A against J^O; `bench plan`
    /// gives each method's pick-and-place planning success (S_M) and attempts (N).
    Bench(cli::bench::Args),
    /// 3-D pictures of a scenario: a glTF 2.0 binary (.glb) and a PNG still of the scene, the
    /// grasp candidates coloured by feasibility, or an animated pick and place.
    Render(cli::render::Args),
    /// Figures, each written as <out>/<what>.png and .svg: `thresholds` (F1 against h_f and h_s),
    /// `pr` (precision-recall of J, D, L, F), `energy` (one grasp's energy over the table beside
    /// its true feasibility), `timing` (time against candidate count for A and J).
    Plot(cli::plot::Args),
    /// Collision check: JSON lines of joint configurations on stdin (or {"q": [..], "jaw": w}).
    CheckCollision(cli::check_collision::Args),
}

fn main() -> ExitCode {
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
        Command::Run(args) => cli::run::run(args),
        Command::Fk(args) => cli::fk::run(args),
        Command::Ik(args) => cli::ik::run(args),
        Command::Placements(args) => cli::placements::run(args),
        Command::Grasps(args) => cli::grasps::run(args),
        Command::Shared(args) => cli::shared::run(args),
        Command::Dataset(args) => cli::dataset::run(args),
        Command::Train(args) => cli::train::run(args),
        Command::Experiment(args) => cli::experiment::run(args),
        Command::Report(args) => cli::report::run(args),
        Command::Plan(args) => cli::plan::run(args),
        Command::Execute(args) => cli::execute::run(args),
        Command::Bench(args) => cli::bench::run(args),
        Command::Render(args) => cli::render::run(args),
        Command::Plot(args) => cli::plot::run(args),
        Command::CheckCollision(args) => cli::check_collision::run(args),
    }
}
