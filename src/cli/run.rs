//! `sharedgrasp run`: a scenario's stages, as a report on stdout and result files in `--out`.

use std::io::Write;
use std::path::PathBuf;

use crate::run::RunReport;
use crate::scenario::LoadedScenario;
use anyhow::{Context, Result};

use super::args::{PackageArgs, set_threads};
use super::lines::say;

/// `sharedgrasp run SCENARIO`.
#[derive(clap::Args)]
pub struct Args {
    /// The scenario file (.ron) to run.
    scenario: PathBuf,
    /// Folder for result files: report.json, and each stage's (placements.json, grasps.ron,
    /// poses.json, shared.json, plans.json, ...). Without it, nothing is written.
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
}

/// Runs the scenario's stages; writes `report.json` beside the stages' files in `--out`.
pub fn run(args: Args) -> Result<()> {
    set_threads(args.threads)?;
    let loaded = LoadedScenario::load(&args.scenario)?;
    let report = crate::run::run(&loaded, &args.packages.map(), args.out.as_deref())?;
    let text = serde_json::to_string_pretty(&report)?;
    if let Some(dir) = args.out {
        let p = dir.join("report.json");
        crate::output::write_atomic(&p, text.as_bytes())
            .with_context(|| format!("cannot write {}", p.display()))?;
    }
    if args.json {
        say(serde_json::to_string(&report)?)?;
    } else {
        write!(std::io::stdout().lock(), "{}", summary(&report))?;
    }
    Ok(())
}

/// The report as a short human-readable summary: a line per stage, pair, plan and target.
fn summary(report: &RunReport) -> String {
    let mut s = format!(
        "scenario {}\nrobot {} ({} joints), IK {}, {} robot pairs checked for self-collision\n",
        report.scenario,
        report.robot,
        report.joints.len(),
        report.ik_solver,
        report.checked_self_pairs
    );
    if let Some(p) = &report.placements {
        let ok = p.placements.iter().filter(|e| e.physics_ok).count();
        s += &format!(
            "placements: {} stable, {ok} pass the drop test\n",
            p.placements.len()
        );
    }
    if let Some(g) = &report.grasps {
        s += &format!("grasps: {} candidates, hash {}\n", g.count, g.hash);
    }
    if let Some(p) = &report.poses {
        s += &format!(
            "poses: {} drawn, {} kept ({} overlap an obstacle, {} off the table)\n",
            p.drawn, p.kept, p.overlapping_obstacles, p.off_the_table
        );
    }
    if let Some(l) = &report.labelled {
        s += &format!(
            "labels: {} poses x {} grasps, {} feasible pairs ({:.1} %)\n",
            l.poses,
            l.grasps,
            l.feasible,
            100.0 * l.feasible as f64 / (l.poses * l.grasps).max(1) as f64
        );
    }
    for (i, p) in report.pairs.iter().enumerate() {
        s += &format!(
            "  pair {i}: object at ({:+.3}, {:+.3}) -> ({:+.3}, {:+.3}): {} feasible at init, {} at goal, {} shared; method A picks {}  ({:.2} ms)\n",
            p.init[0],
            p.init[1],
            p.goal[0],
            p.goal[1],
            p.feasible_init,
            p.feasible_goal,
            p.shared.len(),
            p.selected
                .map_or("none".to_string(), |g| format!("grasp {g}")),
            p.time_ms
        );
    }
    for (i, p) in report.plans.iter().enumerate() {
        s += &match (p.grasp, p.duration_s) {
            (Some(g), Some(d)) if p.success => format!(
                "  plan {i}: pick and place with grasp {g} after {} attempt(s): {} points, {d:.2} s\n",
                p.attempts, p.points
            ),
            _ => format!(
                "  plan {i}: failed after {} attempt(s): {}\n",
                p.attempts,
                p.reason.as_deref().unwrap_or("no reason given")
            ),
        };
    }
    if let Some(d) = &report.dataset {
        s += &format!(
            "dataset: {} chunks ({} labelled now, {} already done){}\n",
            d.chunks,
            d.labelled_now,
            d.already_done,
            if d.header.is_some() {
                ", assembled"
            } else {
                ""
            }
        );
    }
    for t in &report.targets {
        s += &format!(
            "  {:<12} tcp ({:+.3}, {:+.3}, {:+.3})  {:>2} IK solutions  {}",
            t.name, t.tcp[0], t.tcp[1], t.tcp[2], t.solutions, t.status
        );
        if let Some(q) = &t.q {
            let q: Vec<String> = q.iter().map(|v| format!("{v:+.3}")).collect();
            s += &format!("  q = [{}]", q.join(", "));
        }
        if let Some((a, b)) = &t.pair {
            s += &format!("  ({a} touches {b})");
        }
        s += "\n";
    }
    if !report.targets.is_empty() {
        let ok = report
            .targets
            .iter()
            .filter(|t| t.status == "feasible")
            .count();
        s += &format!("{ok}/{} targets feasible\n", report.targets.len());
    }
    for w in &report.warnings {
        s += &format!("warning: {w}\n");
    }
    let times: Vec<String> = report
        .timings_ms
        .iter()
        .map(|(k, v)| format!("{k} {v:.1} ms"))
        .collect();
    s += &format!("time: {}\n", times.join(", "));
    s
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;
    use std::process::Command;

    use clap::Parser;

    use super::super::{Cli, dispatch};

    /// A fresh folder holding a copy of the Nova2 URDF and `text` as the scenario beside it.
    fn scenario_file(name: &str, text: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("sharedgrasp-cli-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp folder");
        let urdf = crate::test_support::repo().join("assets/robots/nova2/nova2.urdf");
        std::fs::copy(urdf, dir.join("arm.urdf")).unwrap();
        let p = dir.join("scene.ron");
        std::fs::write(&p, text).unwrap();
        p
    }

    /// The PID of a process that has ended.
    fn dead_pid() -> u32 {
        let mut c = Command::new("true").spawn().expect("true runs");
        c.wait().expect("true ends");
        c.id()
    }

    /// `sharedgrasp run --out` in this process (the temporary file's name is the library's
    /// business, not the binary's).
    #[test]
    fn a_run_removes_the_temporary_files_a_killed_run_left() {
        let p = scenario_file("stale-tmp", "(robot: (urdf: \"arm.urdf\"))");
        let out = p.parent().unwrap().join("out");
        std::fs::create_dir_all(&out).unwrap();
        let stale = crate::output::temp_path(&out.join("report.json"), dead_pid()).unwrap();
        std::fs::write(&stale, b"half a report").unwrap();
        let unrelated = out.join(".notes.txt");
        std::fs::write(&unrelated, b"ours to keep").unwrap();
        let (p, o) = (p.to_str().unwrap(), out.to_str().unwrap());
        let cli = Cli::try_parse_from(["sharedgrasp", "run", p, "--out", o, "--json"]).unwrap();
        dispatch(cli.command).expect("the run succeeds");
        assert!(!stale.exists(), "{} is left", stale.display());
        assert!(unrelated.exists(), "a file not of ours is kept");
        assert!(out.join("report.json").exists());
    }
}
