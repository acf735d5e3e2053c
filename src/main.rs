//! The `sharedgrasp` command line. It alone decides exit codes: 0 on success, 2 for bad input
//! (a file that cannot be read or parsed, a malformed input line), with one line on stderr.

use std::io::{BufRead, Read, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, anyhow, bail};
use clap::{Parser, Subcommand};
use sharedgrasp::collision::CollisionQuery;
use sharedgrasp::geometry::{Gripper, GripperPreset};
use sharedgrasp::grasps::AntipodalOptions;
use sharedgrasp::math::{iso_from_array, iso_to_array};
use sharedgrasp::robot::{ChainSpec, IkKind, IkSolver, NumericOptions, PackageMap, UrdfRobot};
use sharedgrasp::scenario::GraspSource;
use sharedgrasp::scenario::LoadedScenario;
use sharedgrasp::selection::Method;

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

/// `--package NAME=DIR`, repeatable: ROS package folders for `package://` mesh names.
#[derive(clap::Args)]
struct PackageArgs {
    /// ROS package folder for package:// mesh names, as NAME=DIR (repeatable).
    #[arg(long = "package", value_parser = PackageMap::parse_entry)]
    packages: Vec<(String, PathBuf)>,
}

impl PackageArgs {
    fn map(&self) -> PackageMap {
        let mut m = PackageMap::default();
        for (k, v) in &self.packages {
            m.insert(k.clone(), v.clone());
        }
        m
    }
}

#[derive(clap::Args)]
struct RobotArgs {
    /// URDF file of the arm.
    #[arg(long)]
    robot: PathBuf,
    #[command(flatten)]
    packages: PackageArgs,
    /// Base link of the chain (default: the root).
    #[arg(long)]
    base: Option<String>,
    /// Tip link of the chain (default: the last link of the longest chain).
    #[arg(long)]
    tip: Option<String>,
}

impl RobotArgs {
    fn load(&self) -> Result<UrdfRobot> {
        let spec = ChainSpec {
            base: self.base.clone(),
            tip: self.tip.clone(),
        };
        Ok(UrdfRobot::from_file(
            &self.robot,
            &self.packages.map(),
            &spec,
        )?)
    }
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario file and report.
    Run {
        scenario: PathBuf,
        /// Folder for result files (report.json).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        packages: PackageArgs,
    },
    /// Forward kinematics: JSON lines of joint values on stdin, tip poses out.
    Fk {
        #[command(flatten)]
        robot: RobotArgs,
        #[arg(long)]
        json: bool,
    },
    /// Inverse kinematics: JSON lines of tip poses [x, y, z, qx, qy, qz, qw] on stdin.
    Ik {
        #[command(flatten)]
        robot: RobotArgs,
        #[arg(long, default_value = "auto")]
        solver: IkKind,
        /// Configuration the solutions are sorted against, comma-separated.
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
        seed_config: Option<Vec<f64>>,
        #[arg(long)]
        json: bool,
    },
    /// Stable placements of a mesh on the table, each checked by a rapier drop.
    Placements {
        #[arg(long)]
        mesh: PathBuf,
        /// Factor from file units to metres (positive).
        #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
        scale: f64,
        /// Take placement and physics settings from this scenario's `object`.
        #[arg(long)]
        scenario: Option<PathBuf>,
        #[arg(long)]
        json: bool,
    },
    /// Antipodal grasp candidates on a mesh.
    Grasps {
        #[arg(long)]
        mesh: PathBuf,
        /// Factor from file units to metres (positive).
        #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
        scale: f64,
        /// Gripper preset (default: the scenario's, else wrs).
        #[arg(long)]
        gripper: Option<GripperPreset>,
        /// Exact number of candidates (at least 1).
        #[arg(long)]
        count: Option<usize>,
        #[arg(long)]
        seed: Option<u64>,
        /// Take sampler and gripper settings from this scenario.
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Also write the set to this file (.ron or the paper's .csv).
        #[arg(long)]
        out: Option<PathBuf>,
        #[arg(long)]
        json: bool,
    },
    /// Shared grasps of object pose pairs: JSON lines {"init": pose, "goal": pose} on stdin.
    Shared {
        #[arg(long)]
        scenario: PathBuf,
        /// Feasibility energy model (from `train`) for the JR and JO methods.
        #[arg(long)]
        model: Option<PathBuf>,
        #[arg(long)]
        threads: Option<usize>,
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        packages: PackageArgs,
    },
    /// Planned data: object poses labelled with feasible masks over G0 (resumable; shardable).
    Dataset {
        #[arg(long)]
        scenario: PathBuf,
        /// Output folder (default: the scenario's `dataset.out`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Label only chunks K, K+N, K+2N, ... (a job array's task K of N).
        #[arg(long)]
        shard: Option<sharedgrasp::dataset::Shard>,
        #[arg(long)]
        threads: Option<usize>,
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        packages: PackageArgs,
    },
    /// Train the feasibility energy model on a dataset; writes a safetensors model file.
    Train {
        #[arg(long)]
        scenario: PathBuf,
        /// The dataset folder (from `sharedgrasp dataset`).
        #[arg(long)]
        data: PathBuf,
        /// The model file to write.
        #[arg(long)]
        out: PathBuf,
        /// Share of the training poses to use.
        #[arg(long, default_value_t = 1.0)]
        fraction: f64,
        /// `feasibility` (F, J and L use it) or `pair` (the D model, on the d_* splits).
        #[arg(long, default_value = "feasibility")]
        model: sharedgrasp::learning::fit::ModelKind,
        #[arg(long)]
        threads: Option<usize>,
        #[arg(long)]
        json: bool,
    },
    /// Run one of the paper's experiments from a scenario (writes JSON and Markdown results).
    Experiment {
        which: sharedgrasp::experiment::Which,
        #[arg(long)]
        scenario: PathBuf,
        /// Results folder (default: `experiment.out`, else results/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Dataset folder to use or fill (default: <out>/data).
        #[arg(long)]
        data: Option<PathBuf>,
        /// Folder the scenario's relative object meshes are read from, instead of the
        /// scenario's own (for scenarios/paper/*.ron over the paper's meshes).
        #[arg(long)]
        mesh_dir: Option<PathBuf>,
        #[arg(long)]
        threads: Option<usize>,
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        packages: PackageArgs,
    },
    /// Gather the experiments' results into one Markdown report (EXPERIMENTS.md), each table
    /// beside the paper's with a line on each difference.
    Report {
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
        #[arg(long)]
        json: bool,
    },
    /// Plan pick-and-place motions: JSON lines of tasks on stdin
    /// ({"init": pose, "goal": pose, "method": "A"|"R"|"JR"|"JO"}), one result line per task.
    Plan {
        #[arg(long)]
        scenario: PathBuf,
        /// Feasibility energy model (from `train`) for the JR and JO methods.
        #[arg(long)]
        model: Option<PathBuf>,
        /// Start configuration: comma-separated joint values, or the name of a group state of
        /// the scenario's `robot.srdf` (default: the scenario's `robot.seed_config`).
        #[arg(long, allow_hyphen_values = true)]
        start: Option<sharedgrasp::scenario::ConfigSpec>,
        /// Tasks planned together (in parallel) per batch.
        #[arg(long, default_value_t = 32)]
        batch: usize,
        /// The share of the robot's velocity limits the trajectories may use, in (0, 1], as
        /// MoveIt's `max_velocity_scaling_factor` (default: `planning.velocity_scaling`, else the
        /// joint_limits.yaml's default factor, else 1).
        #[arg(long)]
        velocity_scaling: Option<f64>,
        /// The share of the acceleration limits, in (0, 1], as `--velocity-scaling`.
        #[arg(long)]
        acceleration_scaling: Option<f64>,
        /// Also write each planned trajectory as CSV (the JSON point fields: `t,time_from_start.sec,..,positions.J..,velocities.J..,accelerations.J..,gripper`) to DIR/task-LINE.csv.
        #[arg(long)]
        csv: Option<PathBuf>,
        #[arg(long)]
        threads: Option<usize>,
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        packages: PackageArgs,
    },
    /// Figures compared in one process: `bench shared` times method A against J^O; `bench plan`
    /// gives each method's pick-and-place planning success (S_M) and attempts (N).
    Bench {
        which: BenchWhich,
        #[arg(long)]
        scenario: PathBuf,
        /// Feasibility energy model (from `train`) for J^O (needed by `shared`, and by `plan`
        /// when a J method is asked for).
        #[arg(long)]
        model: Option<PathBuf>,
        /// Pose pairs (tasks).
        #[arg(long, default_value_t = 200)]
        pairs: usize,
        /// Methods `bench plan` runs, comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "A,JO")]
        methods: Vec<String>,
        #[arg(long)]
        threads: Option<usize>,
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        packages: PackageArgs,
    },
    /// 3-D pictures of a scenario: a glTF 2.0 binary (.glb) and a PNG still of the scene, the
    /// grasp candidates coloured by feasibility, or an animated pick and place.
    Render {
        #[arg(long)]
        scenario: PathBuf,
        /// What the picture shows.
        #[arg(long, value_enum)]
        what: sharedgrasp::render::Content,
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
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        packages: PackageArgs,
    },
    /// Figures, each written as <out>/<what>.png and .svg: `thresholds` (F1 against h_f and h_s),
    /// `pr` (precision-recall of J, D, L, F), `energy` (one grasp's energy over the table beside
    /// its true feasibility), `timing` (time against candidate count for A and J).
    Plot {
        what: sharedgrasp::plots::make::What,
        /// The scenario (thresholds, pr, energy).
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Folder the figures are written to.
        #[arg(long)]
        out: PathBuf,
        /// Feasibility energy model (from `train`): thresholds, pr, energy.
        #[arg(long)]
        model: Option<PathBuf>,
        /// Pair model (from `train --model pair`): adds D to `pr`.
        #[arg(long)]
        pair_model: Option<PathBuf>,
        /// The dataset folder the models were trained on (thresholds, pr).
        #[arg(long)]
        data: Option<PathBuf>,
        /// table1.json or `bench shared --json` output files (timing; repeatable).
        #[arg(long, num_args = 1..)]
        table1: Vec<PathBuf>,
        /// Grasp id mapped by `energy` (default: the one of lowest mean energy over the workspace).
        #[arg(long)]
        grasp: Option<usize>,
        /// Stable placement index mapped by `energy`.
        #[arg(long, default_value_t = 0)]
        placement: usize,
        /// Object yaw for `energy`, degrees.
        #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
        yaw: f64,
        /// Grid cells along the longer side of the map (`energy`).
        #[arg(long, default_value_t = 60)]
        cells: usize,
        #[arg(long)]
        threads: Option<usize>,
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        packages: PackageArgs,
    },
    /// Collision check: JSON lines of joint configurations on stdin (or {"q": [..], "jaw": w}).
    CheckCollision {
        #[arg(long)]
        scenario: PathBuf,
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        packages: PackageArgs,
    },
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

/// What `bench` measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum BenchWhich {
    /// Method A against J^O on the same pose pairs.
    Shared,
    /// Pick-and-place planning success and attempts per method.
    Plan,
    /// Trajectory durations, blended and time-optimal against stopping at every waypoint, over
    /// the same task paths (method A).
    Timing,
}

/// The fields of a `shared` or `plan` line.
const TASK_FIELDS: &str =
    "{\"init\": [7 numbers], \"goal\": [7 numbers], \"method\": \"A\"|\"R\"|\"JR\"|\"JO\"}";

fn method_a() -> Method {
    Method::A
}

/// Writes a line to stdout, as an error rather than a panic when the reader has gone.
fn say(line: impl std::fmt::Display) -> Result<()> {
    writeln!(std::io::stdout().lock(), "{line}")?;
    Ok(())
}

fn set_threads(threads: Option<usize>) -> Result<()> {
    if let Some(n) = threads {
        if n == 0 {
            bail!("--threads must be at least 1");
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .context("cannot start the thread pool")?;
    }
    Ok(())
}

/// The longest stdin line read, in bytes (a task line is well under a kilobyte).
const MAX_LINE: u64 = 1 << 20;

/// Stdin's lines with their 1-based numbers, without the line end. Each line is decoded on its
/// own, so bytes that are not UTF-8, or a line past [`MAX_LINE`], are refused naming their line.
fn stdin_lines() -> impl Iterator<Item = Result<(usize, String)>> {
    let mut stdin = std::io::stdin().lock();
    let mut n = 0;
    std::iter::from_fn(move || {
        let mut buf = Vec::new();
        match stdin
            .by_ref()
            .take(MAX_LINE + 1)
            .read_until(b'\n', &mut buf)
        {
            Ok(0) => None,
            Err(e) => Some(Err(anyhow!(e).context("cannot read stdin"))),
            Ok(len) => {
                n += 1;
                if len as u64 > MAX_LINE {
                    return Some(Err(anyhow!("<stdin>:{n}: longer than {MAX_LINE} bytes")));
                }
                if buf.last() == Some(&b'\n') {
                    buf.pop();
                    if buf.last() == Some(&b'\r') {
                        buf.pop();
                    }
                }
                Some(String::from_utf8(buf).map(|s| (n, s)).map_err(|e| {
                    anyhow!(
                        "<stdin>:{n}: not UTF-8 (byte {})",
                        e.utf8_error().valid_up_to() + 1
                    )
                }))
            }
        }
    })
}

/// Calls `f` on every non-empty stdin line (1-based line number), writing what it returns.
fn each_line(mut f: impl FnMut(usize, &str) -> Result<String>) -> Result<()> {
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    for line in stdin_lines() {
        let (n, line) = line?;
        if line.trim().is_empty() {
            continue;
        }
        let s = f(n, &line).with_context(|| format!("<stdin>:{n}"))?;
        writeln!(out, "{s}")?;
    }
    out.flush()?;
    Ok(())
}

/// Refuses a line that is not a JSON object: serde reads a struct from an array of its fields
/// too, which would take `[[..], [..]]` for `{"init": [..], "goal": [..]}`.
fn expect_object(line: &str, expected: &str) -> Result<()> {
    if line.trim_start().starts_with('{') {
        Ok(())
    } else {
        bail!("expected a JSON object {expected}")
    }
}

/// `--scale`, the factor from file units to metres.
fn check_scale(scale: f64) -> Result<()> {
    if scale.is_finite() && scale > 0.0 {
        Ok(())
    } else {
        bail!("--scale must be positive and finite, got {scale}")
    }
}

fn parse_numbers(line: &str) -> Result<Vec<f64>> {
    let v: Vec<f64> = serde_json::from_str(line).context("expected a JSON array of numbers")?;
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        bail!("value {i} is not finite");
    }
    Ok(v)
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
fn parse_pose(flag: &str, text: &str) -> Result<sharedgrasp::math::Iso> {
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

fn fmt_numbers(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.9}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn dispatch(cmd: Command) -> Result<()> {
    match cmd {
        Command::Run {
            scenario,
            out,
            threads,
            json,
            packages,
        } => {
            set_threads(threads)?;
            let loaded = LoadedScenario::load(&scenario)?;
            let report = sharedgrasp::run::run(&loaded, &packages.map(), out.as_deref())?;
            let text = serde_json::to_string_pretty(&report)?;
            if let Some(dir) = out {
                let p = dir.join("report.json");
                sharedgrasp::output::write_atomic(&p, text.as_bytes())
                    .with_context(|| format!("cannot write {}", p.display()))?;
            }
            if json {
                say(serde_json::to_string(&report)?)?;
            } else {
                write!(std::io::stdout().lock(), "{}", report.text())?;
            }
            Ok(())
        }
        Command::Fk { robot, json } => {
            let r = robot.load()?;
            each_line(|_, line| {
                let q = parse_numbers(line)?;
                r.chain.check_config(&q)?;
                let pose = iso_to_array(&r.chain.tip_pose(&q));
                Ok(if json {
                    serde_json::json!({ "pose": pose }).to_string()
                } else {
                    fmt_numbers(&pose)
                })
            })
        }
        Command::Ik {
            robot,
            solver,
            seed_config,
            json,
        } => {
            let r = robot.load()?;
            let s = IkSolver::new(&r.chain, solver, NumericOptions::default())
                .with_context(|| format!("{}", robot.robot.display()))?;
            let seed = match seed_config {
                Some(q) => {
                    r.chain.check_config(&q).context("--seed-config")?;
                    q
                }
                None => vec![0.0; r.chain.dof()],
            };
            each_line(|_, line| {
                let p = iso_from_array(&parse_numbers(line)?)?;
                let sols = s.solve(&r.chain, &p, &seed);
                Ok(if json {
                    serde_json::json!({ "solutions": sols }).to_string()
                } else if sols.is_empty() {
                    "unreachable".into()
                } else {
                    sols.iter()
                        .map(|q| fmt_numbers(q))
                        .collect::<Vec<_>>()
                        .join("\n")
                })
            })
        }
        Command::Placements {
            mesh,
            scale,
            scenario,
            json,
        } => {
            check_scale(scale)?;
            let loaded = scenario.as_deref().map(LoadedScenario::load).transpose()?;
            let spec = loaded.as_ref().and_then(|l| l.scenario.object.clone());
            let (opts, drop, density) = match &spec {
                Some(o) => (o.placements.clone(), o.physics.clone(), o.density),
                None => Default::default(),
            };
            let density = if spec.is_some() { density } else { 1000.0 };
            let object = sharedgrasp::objects::ObjectModel::load(&mesh, scale, None, density)?;
            for w in object.warnings() {
                eprintln!("warning: {w}");
            }
            let (_, report) = sharedgrasp::objects::placements(&object, &opts, &drop);
            if json {
                say(serde_json::to_string(&report)?)?;
            } else {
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
            }
            Ok(())
        }
        Command::Grasps {
            mesh,
            scale,
            gripper,
            count,
            seed,
            scenario,
            out,
            json,
        } => {
            check_scale(scale)?;
            if count == Some(0) {
                bail!("--count must be at least 1");
            }
            let loaded = scenario.as_deref().map(LoadedScenario::load).transpose()?;
            let mut opts = match loaded.as_ref().and_then(|l| l.scenario.grasps.clone()) {
                Some(GraspSource::Sample(o)) => o,
                _ => AntipodalOptions::default(),
            };
            if count.is_some() {
                opts.count = count;
            }
            if let Some(k) = seed {
                opts.seed = k;
            }
            let g = match (gripper, &loaded) {
                (Some(p), _) => Gripper::new(p.params(), Default::default())?,
                (None, Some(l)) => l.gripper()?,
                (None, None) => Gripper::new(GripperPreset::Wrs.params(), Default::default())?,
            };
            let object = sharedgrasp::objects::ObjectModel::load(&mesh, scale, None, 1000.0)?;
            for w in object.warnings() {
                eprintln!("warning: {w}");
            }
            let (set, stats) = sharedgrasp::grasps::antipodal::sample(&object.mesh, &g, &opts)
                .with_context(|| format!("{}", mesh.display()))?;
            if let Some(p) = &out {
                set.save(p)?;
            }
            if json {
                let grasps: Vec<_> = set
                    .grasps
                    .iter()
                    .map(|x| serde_json::json!({ "pose": iso_to_array(&x.pose), "width": x.width }))
                    .collect();
                say(
                    serde_json::json!({ "grasps": grasps, "hash": set.hash_hex(), "stats": stats }),
                )?;
            } else {
                say(format!(
                    "{} grasps (hash {}) from {} surface points, {} antipodal pairs, {} poses tried, {} in collision, {} merged",
                    set.len(),
                    set.hash_hex(),
                    stats.surface_points,
                    stats.antipodal_pairs,
                    stats.poses_tried,
                    stats.in_collision,
                    stats.merged
                ))?;
            }
            Ok(())
        }
        Command::Shared {
            scenario,
            model,
            threads,
            json,
            packages,
        } => {
            set_threads(threads)?;
            let loaded = LoadedScenario::load(&scenario)?;
            let mut search = match &model {
                Some(m) => loaded.shared_search_with_model(&packages.map(), m)?,
                None => loaded.shared_search(&packages.map())?,
            };
            let seed = sharedgrasp::scenario::stage_seed(loaded.scenario.seed, "select");
            each_line(|n, line| {
                #[derive(serde::Deserialize)]
                #[serde(deny_unknown_fields)]
                struct Pair {
                    init: Vec<f64>,
                    goal: Vec<f64>,
                    #[serde(default = "method_a")]
                    method: Method,
                }
                expect_object(line, TASK_FIELDS)?;
                let p: Pair = serde_json::from_str(line)
                    .with_context(|| format!("expected {TASK_FIELDS}"))?;
                let init = iso_from_array(&p.init).context("init")?;
                let goal = iso_from_array(&p.goal).context("goal")?;
                let a = search.query(&init, &goal, p.method, seed ^ n as u64)?;
                Ok(if json {
                    let configs: serde_json::Map<String, serde_json::Value> = a
                        .configs
                        .iter()
                        .map(|(g, (qi, qg))| {
                            (g.to_string(), serde_json::json!({ "init": qi, "goal": qg }))
                        })
                        .collect();
                    serde_json::json!({
                        "feasible_init": a.feasible_init,
                        "feasible_goal": a.feasible_goal,
                        "shared": a.shared,
                        "configs": configs,
                        "method": p.method,
                        "selected": a.selected,
                        "selected_shared": a.selected_shared,
                        "first": a.first,
                        "first_shared": a.first_shared,
                        "verified": a.verified,
                        "time_ms": a.time_ms,
                    })
                    .to_string()
                } else if p.method.predicts() {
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
        Command::Dataset {
            scenario,
            out,
            shard,
            threads,
            json,
            packages,
        } => {
            set_threads(threads)?;
            let loaded = LoadedScenario::load(&scenario)?;
            let spec = loaded.scenario.dataset.clone();
            let dir = match (out, &spec.out) {
                (Some(d), _) => d,
                (None, Some(d)) => loaded.resolve(d),
                (None, None) => bail!("{}: give --out DIR or dataset.out", scenario.display()),
            };
            let opts = sharedgrasp::dataset::GenerateOptions {
                shard,
                progress: true,
                max_chunks: None,
            };
            let r = sharedgrasp::dataset::generate(&loaded, &packages.map(), &spec, &dir, &opts)?;
            if json {
                say(serde_json::to_string(&r)?)?;
            } else {
                say(format!(
                    "{} chunks: {} labelled now, {} already done, {} left to other shards; {}",
                    r.chunks,
                    r.labelled_now,
                    r.already_done,
                    r.left_to_other_shards,
                    match &r.header {
                        Some(h) => format!("assembled in {} ({:?} poses)", dir.display(), h.sets),
                        None => "not assembled yet: chunks missing".into(),
                    }
                ))?;
            }
            Ok(())
        }
        Command::Plan {
            scenario,
            model,
            start,
            batch,
            velocity_scaling,
            acceleration_scaling,
            csv,
            threads,
            json,
            packages,
        } => {
            set_threads(threads)?;
            if batch == 0 {
                bail!("--batch must be at least 1");
            }
            let mut loaded = LoadedScenario::load(&scenario)?;
            // the request's factors over the scenario's, in the range the options state
            let planning = &mut loaded.scenario.planning;
            planning.velocity_scaling = velocity_scaling.or(planning.velocity_scaling);
            planning.acceleration_scaling = acceleration_scaling.or(planning.acceleration_scaling);
            planning
                .validate()
                .map_err(|e| anyhow!("--{}: {}", e.field.replace('_', "-"), e.message))?;
            let robot = loaded.robot(&packages.map())?;
            let start = match start {
                Some(q) => loaded.config(&robot, &q, "--start")?,
                None => loaded.seed_config(&robot)?,
            };
            robot
                .chain
                .check_config(&start)
                .map_err(|e| anyhow!("--start: {e}"))?;
            let mut search = match &model {
                Some(m) => loaded.shared_search_with_model(&packages.map(), m)?,
                None => loaded.shared_search(&packages.map())?,
            };
            let seed = sharedgrasp::scenario::stage_seed(loaded.scenario.seed, "plan");
            let mut out = std::io::BufWriter::new(std::io::stdout().lock());
            let mut pending: Vec<(usize, sharedgrasp::shared::TaskSpec)> = Vec::new();
            let mut flush = |pending: &mut Vec<(usize, sharedgrasp::shared::TaskSpec)>,
                             out: &mut dyn Write|
             -> Result<()> {
                let specs: Vec<_> = pending.iter().map(|(_, t)| *t).collect();
                let answers = search.run_tasks(&specs, Some(&start));
                for ((n, spec), a) in pending.drain(..).zip(answers) {
                    let line = match a {
                        Ok(a) => sharedgrasp::tasks::PlanLine::new(spec.method, &a),
                        Err(e) => sharedgrasp::tasks::PlanLine::refused(spec.method, e.to_string()),
                    };
                    if let (Some(dir), Some(t)) = (&csv, &line.trajectory) {
                        let mut text = Vec::new();
                        t.write_csv(&mut text)?;
                        let p = dir.join(format!("task-{n}.csv"));
                        sharedgrasp::output::write_atomic(&p, &text)
                            .with_context(|| format!("{}", p.display()))?;
                    }
                    if json {
                        writeln!(out, "{}", serde_json::to_string(&line)?)?;
                    } else {
                        writeln!(
                            out,
                            "task {n}: {}",
                            match (&line.trajectory, line.grasp) {
                                (Some(t), Some(g)) => format!(
                                    "planned with grasp {g} after {} attempt(s): {} points, {:.2} s",
                                    line.attempts,
                                    t.points.len(),
                                    t.duration()
                                ),
                                _ => format!(
                                    "failed after {} attempt(s): {}",
                                    line.attempts,
                                    line.reason.as_deref().unwrap_or("no reason given")
                                ),
                            }
                        )?;
                    }
                }
                Ok(())
            };
            for line in stdin_lines() {
                let (n, line) = line?;
                if line.trim().is_empty() {
                    continue;
                }
                // the task seed stays the 0-based line index it always was
                let spec = expect_object(&line, TASK_FIELDS)
                    .map_err(|e| e.to_string())
                    .and_then(|()| sharedgrasp::tasks::parse(&line, seed ^ (n - 1) as u64))
                    .map_err(|e| anyhow!("<stdin>:{n}: {e}"))?;
                if spec.method.predicts() && model.is_none() {
                    bail!("<stdin>:{n}: method {:?} needs --model", spec.method);
                }
                pending.push((n, spec));
                if pending.len() == batch {
                    flush(&mut pending, &mut out)?;
                }
            }
            flush(&mut pending, &mut out)?;
            out.flush()?;
            Ok(())
        }
        Command::Bench {
            which,
            scenario,
            model,
            pairs,
            methods,
            threads,
            json,
            packages,
        } => {
            set_threads(threads)?;
            let loaded = LoadedScenario::load(&scenario)?;
            let most = sharedgrasp::geometry::poses::MAX_POSES / 2;
            if !(1..=most).contains(&pairs) {
                bail!("--pairs must lie in [1, {most}], got {pairs}");
            }
            match which {
                BenchWhich::Shared => {
                    let model =
                        model.context("bench shared needs --model (a feasibility model)")?;
                    let b = sharedgrasp::bench::shared(&loaded, &packages.map(), &model, pairs)?;
                    if json {
                        return say(serde_json::to_string(&b)?);
                    }
                    say(format!(
                        "{} candidates, {} pairs, {} threads: A {:.3} ms, J^O {:.3} ms to a verified answer ({:.2}x A's time; medians {:.3} and {:.3} ms, {:.2}x; J's energy pass {:.3} ms of it), {:.2} candidates verified; J^O's first pick shared in {:.1} % of the pairs A answered",
                        b.candidates,
                        b.pairs,
                        b.threads,
                        b.a_ms,
                        b.j_ms,
                        b.j_over_a,
                        b.a_median_ms,
                        b.j_median_ms,
                        b.j_over_a_median,
                        b.j_pass_median_ms,
                        b.j_verified,
                        100.0 * b.j_first_shared
                    ))
                }
                BenchWhich::Timing => {
                    let b = sharedgrasp::bench::timing(&loaded, &packages.map(), pairs)?;
                    if json {
                        return say(serde_json::to_string(&b)?);
                    }
                    say(format!(
                        "{} of {} tasks compared: {:.1} s blended (deviation {} rad), {:.1} s stopping at every waypoint ({:.3}x), {:.1} s before this timing ({:.3}x; median {:.3}x, worst {:.3}x); the motion alone, without the jaw waits: {:.3}x and {:.3}x; {:.0} points per trajectory",
                        b.compared,
                        b.tasks,
                        b.blended_s,
                        b.blend_deviation,
                        b.stop_at_waypoints_s,
                        b.ratio_to_stops,
                        b.before_s,
                        b.ratio_to_before,
                        b.median_ratio_to_before,
                        b.worst_ratio_to_before,
                        b.motion_ratio_to_stops,
                        b.motion_ratio_to_before,
                        b.points
                    ))
                }
                BenchWhich::Plan => {
                    let methods = methods
                        .iter()
                        .map(|m| {
                            serde_json::from_value::<Method>(serde_json::Value::String(m.clone()))
                                .map_err(|_| anyhow!("--methods: '{m}' is not one of A, R, JR, JO"))
                        })
                        .collect::<Result<Vec<_>>>()?;
                    if methods.iter().any(|m| m.predicts()) && model.is_none() {
                        bail!("--methods: JR and JO need --model");
                    }
                    let b = sharedgrasp::bench::plan(
                        &loaded,
                        &packages.map(),
                        model.as_deref(),
                        pairs,
                        &methods,
                    )?;
                    if json {
                        return say(serde_json::to_string(&b)?);
                    }
                    for m in &b.methods {
                        say(format!(
                            "{:?}: S_M {:.1} % ({:.1} % of the {} tasks with a shared grasp), N {:.2}, {:.1} ms per task",
                            m.method,
                            100.0 * m.s_m,
                            100.0 * m.s_m_possible,
                            b.possible,
                            m.n,
                            m.ms_per_task
                        ))?;
                    }
                    Ok(())
                }
            }
        }
        Command::Experiment {
            which,
            scenario,
            out,
            data,
            mesh_dir,
            threads,
            json,
            packages,
        } => {
            set_threads(threads)?;
            let mut loaded = LoadedScenario::load(&scenario)?;
            if let Some(d) = &mesh_dir {
                loaded = loaded.with_mesh_dir(d);
            }
            let out = sharedgrasp::experiment::out_dir(&loaded, out.as_deref());
            let r = sharedgrasp::experiment::run(
                which,
                &loaded,
                &packages.map(),
                &out,
                data.as_deref(),
                true,
            )?;
            if json {
                say(serde_json::to_string(&r.json)?)?;
            } else {
                say(format!("{}\nwritten to {}", r.markdown, r.out.display()))?;
            }
            Ok(())
        }
        Command::Report {
            results,
            out,
            notes,
            docs,
            json,
        } => {
            let r = sharedgrasp::report::build(&results, Some(&notes), &docs)?;
            sharedgrasp::output::write_atomic(&out, r.markdown.as_bytes())
                .with_context(|| out.display().to_string())?;
            if json {
                say(serde_json::to_string(&r)?)?;
            } else {
                say(format!(
                    "{} results ({}) gathered into {}",
                    r.found.len(),
                    r.found
                        .iter()
                        .map(|f| format!("{}/{}", f.run, f.table))
                        .collect::<Vec<_>>()
                        .join(", "),
                    out.display()
                ))?;
            }
            Ok(())
        }
        Command::Train {
            scenario,
            data,
            out,
            fraction,
            model,
            threads,
            json,
        } => {
            set_threads(threads)?;
            let loaded = LoadedScenario::load(&scenario)?;
            let planned = sharedgrasp::learning::fit::Planned::load(&loaded, &data)?;
            let model = sharedgrasp::learning::fit::fit_on(
                &loaded,
                &planned,
                model,
                fraction,
                &loaded.scenario.learning,
                true,
            )?;
            model.save(&out)?;
            let m = &model.meta;
            if json {
                say(serde_json::to_string(m)?)?;
            } else {
                let best = m.epochs.iter().map(|e| e.test_f1).fold(0.0, f64::max);
                say(format!(
                    "{} samples, {} epochs, best test F1 {:.3}; h_f = {:.3}, h_s = {:.3}; {:.0} samples/s; wrote {}",
                    m.samples,
                    m.epochs.len(),
                    best,
                    m.thresholds.h_f,
                    m.thresholds.h_s,
                    m.samples_per_second,
                    out.display()
                ))?;
            }
            Ok(())
        }
        Command::Render {
            scenario,
            what,
            out,
            png,
            init,
            goal,
            size: (width, height),
            json,
            packages,
        } => {
            let poses = match (init, goal) {
                (Some(i), Some(g)) => Some((parse_pose("--init", &i)?, parse_pose("--goal", &g)?)),
                (None, None) => None,
                _ => bail!("give both --init and --goal, or neither"),
            };
            let png = png.unwrap_or_else(|| out.with_extension("png"));
            if png == out {
                bail!("--png {} is the same file as --out", png.display());
            }
            let loaded = LoadedScenario::load(&scenario)?;
            let request = sharedgrasp::render::RenderRequest {
                content: what,
                poses,
                packages: &packages.map(),
            };
            let p = sharedgrasp::render::render(&loaded, &request)
                .with_context(|| format!("{}", scenario.display()))?;
            let glb = sharedgrasp::render::glb::write(&p.scene);
            sharedgrasp::output::write_atomic(&out, &glb)
                .with_context(|| format!("cannot write {}", out.display()))?;
            let image = sharedgrasp::render::raster::render_png(&p.scene, width, height)
                .with_context(|| format!("cannot encode {}", png.display()))?;
            sharedgrasp::output::write_atomic(&png, &image)
                .with_context(|| format!("cannot write {}", png.display()))?;
            let seconds = p.scene.animation.as_ref().map(|a| a.duration());
            if json {
                say(serde_json::json!({
                    "glb": out,
                    "png": png,
                    "what": what,
                    "nodes": sharedgrasp::render::glb::node_count(&p.scene),
                    "triangles": p.scene.triangles(),
                    "animation_seconds": seconds,
                    "init": iso_to_array(&p.init),
                    "goal": iso_to_array(&p.goal),
                    "candidates": p.candidates,
                    "shared": p.shared,
                    "grasp": p.grasp,
                    "size": [width, height],
                }))
            } else {
                say(format!(
                    "wrote {} ({} nodes, {} triangles{}) and {} ({width}x{height})",
                    out.display(),
                    sharedgrasp::render::glb::node_count(&p.scene),
                    p.scene.triangles(),
                    match (seconds, p.grasp) {
                        (Some(t), Some(g)) => format!(", {t:.2} s pick and place with grasp {g}"),
                        (Some(t), None) => format!(", {t:.2} s animation"),
                        _ => String::new(),
                    },
                    png.display()
                ))
            }
        }
        Command::Plot {
            what,
            scenario,
            out,
            model,
            pair_model,
            data,
            table1,
            grasp,
            placement,
            yaw,
            cells,
            threads,
            json,
            packages,
        } => {
            set_threads(threads)?;
            let loaded = scenario.as_deref().map(LoadedScenario::load).transpose()?;
            let packages = packages.map();
            let inputs = sharedgrasp::plots::make::Inputs {
                scenario: loaded.as_ref(),
                packages: &packages,
                model: model.as_deref(),
                pair_model: pair_model.as_deref(),
                data: data.as_deref(),
                table1: &table1,
                grid: sharedgrasp::plots::data::grid::GridSpec {
                    grasp,
                    placement,
                    yaw: yaw.to_radians(),
                    cells,
                },
            };
            let r = sharedgrasp::plots::make::make(what, &inputs, &out)?;
            if json {
                say(serde_json::to_string(&r)?)
            } else {
                let files: Vec<String> = r.files.iter().map(|f| f.display().to_string()).collect();
                say(format!("{}\nwrote {}", r.summary, files.join(", ")))
            }
        }
        Command::CheckCollision {
            scenario,
            json,
            packages,
        } => {
            let loaded = LoadedScenario::load(&scenario)?;
            let robot = loaded.robot(&packages.map())?;
            let gripper = loaded.gripper()?;
            let params = gripper.params.clone();
            let world = loaded.collision_world(&robot, Some(gripper))?;
            let margin = loaded.scenario.collision.margin;
            let object = loaded.object_pose();
            each_line(|_, line| {
                #[derive(serde::Deserialize)]
                #[serde(deny_unknown_fields)]
                struct Input {
                    q: Vec<f64>,
                    jaw: Option<f64>,
                }
                let (q, jaw) = if line.trim_start().starts_with('{') {
                    let i: Input =
                        serde_json::from_str(line).context("expected {\"q\": [..], \"jaw\": w}")?;
                    (i.q, i.jaw.unwrap_or(params.jaw_max))
                } else {
                    (parse_numbers(line)?, params.jaw_max)
                };
                robot.chain.check_config(&q)?;
                sharedgrasp::scenario::check_jaw(&params, jaw).map_err(|m| anyhow!(m))?;
                let hit = world.check(&CollisionQuery {
                    margin,
                    object,
                    ..CollisionQuery::robot(&q, jaw)
                });
                let pair = hit.map(|h| [world.body_name(h.a), world.body_name(h.b)]);
                Ok(if json {
                    serde_json::json!({ "free": hit.is_none(), "pair": pair }).to_string()
                } else {
                    match pair {
                        None => "free".into(),
                        Some([a, b]) => format!("collision {a} {b}"),
                    }
                })
            })
        }
    }
}
