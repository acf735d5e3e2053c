//! `sharedgrasp run`: a scenario's stages (placements, grasps, poses, targets), as a report and
//! result files.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use bevy_ecs::prelude::*;

use crate::components::{Feasibility, IkSolutions, Label, ObjectAt, RobotState, WorldGrasp};
use crate::geometry::poses::{TablePose, sample_poses};
use crate::grasps::antipodal::AntipodalStats;
use crate::hash::stage_seed;
use crate::math::iso_to_array;
use crate::objects::PlacementReport;
use crate::robot::PackageMap;
use crate::scenario::{GraspSource, ScenarioError, StageName};
use crate::selection::Method;
use crate::setup::{Setup, SetupError};
use crate::systems::SharedGraspPlugin;

/// One target's outcome.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TargetReport {
    /// The target's `name` in the scenario (`target<i>` when it has none).
    pub name: String,
    /// TCP pose `[x, y, z, qx, qy, qz, qw]`, world frame.
    pub tcp: [f64; 7],
    /// The jaw opening it was checked with, metres.
    pub jaw: f64,
    /// `feasible`, `unreachable`, `in_collision` or `gripper_blocked`.
    pub status: &'static str,
    /// IK solutions inside the limits.
    pub solutions: usize,
    /// The collision-free configuration, when there is one.
    pub q: Option<Vec<f64>>,
    /// The first contact found, when there is no free configuration.
    pub pair: Option<(String, String)>,
}

/// The grasp candidate set a run made or loaded.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GraspSummary {
    /// Candidates in the set.
    pub count: usize,
    /// The set's content hash (see `GraspSet::hash`), as hex.
    pub hash: String,
    /// Sampler statistics, when the set was sampled.
    pub stats: Option<AntipodalStats>,
}

/// The object poses a run drew.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PoseSummary {
    /// Poses drawn (`sampling.count`).
    pub drawn: usize,
    /// Poses kept: on the table and clear of every obstacle.
    pub kept: usize,
    /// Poses dropped because the object would overlap an obstacle.
    pub overlapping_obstacles: usize,
    /// Poses dropped because they lie off the table.
    pub off_the_table: usize,
}

/// One object pose, as `poses.json` lists it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PoseEntry {
    /// The placement and its SE(2) shift and turn on the table.
    #[serde(flatten)]
    pub table: TablePose,
    /// The object's pose in the world, `[x, y, z, qx, qy, qz, qw]`.
    pub pose: [f64; 7],
}

/// What a run reports.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RunReport {
    /// The scenario file, as given.
    pub scenario: String,
    /// The robot's name in its URDF.
    pub robot: String,
    /// The chain's joint names, in the order of every configuration.
    pub joints: Vec<String>,
    /// The IK solver in use (`analytic` or `numeric`).
    pub ik_solver: &'static str,
    /// Robot body pairs the allowed-collision matrix leaves to check.
    pub checked_self_pairs: usize,
    /// The placements stage: every stable placement with its drop test.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub placements: Option<PlacementReport>,
    /// The grasps stage: the candidate set.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub grasps: Option<GraspSummary>,
    /// The poses stage: what was drawn and kept.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub poses: Option<PoseSummary>,
    /// The label stage: feasible (pose, grasp) pairs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub labelled: Option<LabelSummary>,
    /// The shared stage: each pose pair's answer (method A).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub pairs: Vec<PairReport>,
    /// The plan stage's outcome per pair (the trajectories are in `plans.json`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub plans: Vec<PlanSummary>,
    /// The dataset stage: what was labelled and assembled.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dataset: Option<crate::dataset::GenerateReport>,
    /// The targets stage: each TCP target's outcome.
    pub targets: Vec<TargetReport>,
    /// What the user should know about the inputs (mesh defects, hulls standing in).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
    /// Milliseconds: `setup` (loading, allowed-collision matrix), then each stage run.
    pub timings_ms: BTreeMap<String, f64>,
}

/// The number of (initial, goal) pairs `sampling.pairs` asks for, when the poses stage kept enough.
fn pairs_of(setup: &Setup, products: &Products) -> Result<usize, SetupError> {
    let n = setup.loaded.scenario.sampling.pairs;
    if products.poses.len() < 2 * n {
        return Err(setup.invalid(
            "sampling.pairs",
            format!(
                "{n} pairs need {} kept poses from the poses stage, there are {}",
                2 * n,
                products.poses.len()
            ),
        ));
    }
    Ok(n)
}

/// What the stages hand on to each other.
#[derive(Default)]
struct Products {
    /// Whether a stage has used the object (its mesh warnings are reported from then on).
    object_used: bool,
    poses: Vec<crate::math::Iso>,
}

/// What the label stage found.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LabelSummary {
    /// Poses labelled.
    pub poses: usize,
    /// Grasp candidates per pose.
    pub grasps: usize,
    /// Feasible (pose, grasp) pairs.
    pub feasible: usize,
}

/// One pair's pick and place in a report.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PlanSummary {
    /// Whether a pick and place was planned.
    pub success: bool,
    /// Grasps tried, in the method's order, until one planned (or the limit).
    pub attempts: u32,
    /// The grasp the plan uses.
    pub grasp: Option<u32>,
    /// Duration of the timed trajectory (s) and its points.
    pub duration_s: Option<f64>,
    /// Points in the timed trajectory (0 when none).
    pub points: usize,
    /// Why no plan was found, when none was.
    pub reason: Option<String>,
}

/// One pair of the shared stage.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PairReport {
    /// The initial object pose `[x, y, z, qx, qy, qz, qw]`, world frame.
    pub init: [f64; 7],
    /// The goal object pose, world frame.
    pub goal: [f64; 7],
    /// Grasps feasible at the initial pose.
    pub feasible_init: usize,
    /// Grasps feasible at the goal pose.
    pub feasible_goal: usize,
    /// The shared grasps' ids.
    pub shared: Vec<u32>,
    /// Method A's pick and its configurations at both poses.
    pub selected: Option<u32>,
    /// The pick's configuration at the initial pose.
    pub init_q: Option<Vec<f64>>,
    /// The pick's configuration at the goal pose.
    pub goal_q: Option<Vec<f64>>,
    /// Time to the answer, milliseconds.
    pub time_ms: f64,
}

fn need_object(setup: &Setup, p: &mut Products, stage: &str) -> Result<(), SetupError> {
    setup.require_object(&format!("the {stage} stage"))?;
    p.object_used = true;
    Ok(())
}

fn write(dir: Option<&Path>, name: &str, text: &str) -> Result<(), SetupError> {
    let Some(dir) = dir else { return Ok(()) };
    let p = dir.join(name);
    crate::output::write_atomic(&p, text.as_bytes())
        .map_err(|source| ScenarioError::Io { path: p, source })?;
    Ok(())
}

/// Runs the scenario's stages in order; result files go to `out` when given. `packages`
/// override the scenario's own package folders.
pub fn run(
    loaded: &crate::scenario::LoadedScenario,
    packages: &PackageMap,
    out: Option<&Path>,
) -> Result<RunReport, SetupError> {
    let t0 = Instant::now();
    let setup = Setup::build(loaded, packages)?;
    let (robot, world, solver) = (&setup.robot, &setup.world, &setup.solver);
    let bodies: Vec<usize> = world.robot_bodies().collect();
    let checked_self_pairs = bodies
        .iter()
        .enumerate()
        .flat_map(|(i, &a)| bodies[i + 1..].iter().map(move |&b| (a, b)))
        .filter(|&(a, b)| !world.allowed(a, b))
        .count();
    let mut report = RunReport {
        scenario: loaded.path.display().to_string(),
        robot: robot.chain.name.clone(),
        joints: robot.chain.joint_names(),
        ik_solver: solver.name(),
        checked_self_pairs,
        placements: None,
        grasps: None,
        poses: None,
        labelled: None,
        pairs: Vec::new(),
        plans: Vec::new(),
        dataset: None,
        targets: Vec::new(),
        warnings: Vec::new(),
        timings_ms: BTreeMap::new(),
    };
    report
        .timings_ms
        .insert("setup".into(), t0.elapsed().as_secs_f64() * 1e3);
    let s = &setup.loaded.scenario;
    let mut products = Products::default();
    let mut targets_done = false;
    for &stage in &s.stages {
        let t = Instant::now();
        match stage {
            StageName::Placements => {
                need_object(&setup, &mut products, "placements")?;
                let (_, rep) = setup.placement_report()?;
                write(
                    out,
                    "placements.json",
                    &serde_json::to_string_pretty(rep).expect("serialises"),
                )?;
                report.placements = Some(rep.clone());
            }
            StageName::Grasps => {
                if matches!(s.grasps, Some(GraspSource::Sample(_))) {
                    need_object(&setup, &mut products, "grasps")?;
                }
                let (set, stats) = setup.grasps_with_stats()?;
                write(out, "grasps.ron", &set.to_ron())?;
                write(out, "grasps.csv", &set.to_csv())?;
                report.grasps = Some(GraspSummary {
                    count: set.len(),
                    hash: set.hash_hex(),
                    stats: stats.clone(),
                });
            }
            StageName::Poses => {
                need_object(&setup, &mut products, "poses")?;
                let kept = setup.placements()?;
                if kept.is_empty() {
                    return Err(setup.invalid("object", "no placement passed the drop test"));
                }
                let sp = &s.sampling;
                let drawn = sample_poses(
                    kept.len(),
                    &sp.workspace,
                    sp.count,
                    sp.method,
                    stage_seed(s.seed, "poses"),
                );
                let w = world;
                let mut summary = PoseSummary {
                    drawn: drawn.len(),
                    kept: 0,
                    overlapping_obstacles: 0,
                    off_the_table: 0,
                };
                let mut entries = Vec::new();
                for tp in drawn {
                    let pose = tp.iso(&kept[tp.placement].pose);
                    if !w.on_table(tp.x, tp.y) {
                        summary.off_the_table += 1;
                    } else if w.object_blocked(&pose).is_some() {
                        summary.overlapping_obstacles += 1;
                    } else {
                        products.poses.push(pose);
                        entries.push(PoseEntry {
                            table: tp,
                            pose: iso_to_array(&pose),
                        });
                    }
                }
                summary.kept = entries.len();
                write(
                    out,
                    "poses.json",
                    &serde_json::to_string_pretty(&entries).expect("serialises"),
                )?;
                report.poses = Some(summary);
            }
            StageName::Label => {
                if products.poses.is_empty() {
                    return Err(setup.invalid("stages", "label needs the poses stage before it"));
                }
                let mut search = setup.shared_search()?;
                let labels = search.label(&products.poses);
                let n = labels.first().map_or(0, |l| l.feasible.len());
                let mask: Vec<u8> = labels
                    .iter()
                    .flat_map(|l| l.feasible.iter().map(|&f| f as u8))
                    .collect();
                if let Some(dir) = out {
                    crate::dataset::write_npy(
                        &dir.join("labels.npy"),
                        &[labels.len() as u64, n as u64],
                        &mask,
                    )
                    .map_err(|e| setup.invalid("stages", e.to_string()))?;
                }
                report.labelled = Some(LabelSummary {
                    poses: labels.len(),
                    grasps: n,
                    feasible: mask.iter().filter(|&&v| v == 1).count(),
                });
            }
            StageName::Shared => {
                let n = pairs_of(&setup, &products)?;
                let mut search = setup.shared_search()?;
                let seed = stage_seed(s.seed, "select");
                for k in 0..n {
                    let (a, b) = (products.poses[2 * k], products.poses[2 * k + 1]);
                    let ans = search
                        .query(&a, &b, Method::A, seed ^ k as u64)
                        .map_err(|e| setup.invalid("sampling.pairs", e.to_string()))?;
                    let cfg = ans.selected.and_then(|g| ans.configs.get(&g).cloned());
                    report.pairs.push(PairReport {
                        init: iso_to_array(&a),
                        goal: iso_to_array(&b),
                        feasible_init: ans.feasible_init.len(),
                        feasible_goal: ans.feasible_goal.len(),
                        shared: ans.shared,
                        selected: ans.selected,
                        init_q: cfg.as_ref().map(|c| c.0.clone()),
                        goal_q: cfg.map(|c| c.1),
                        time_ms: ans.time_ms,
                    });
                }
                write(
                    out,
                    "shared.json",
                    &serde_json::to_string_pretty(&report.pairs).expect("serialises"),
                )?;
            }
            StageName::Plan => {
                let n = pairs_of(&setup, &products)?;
                let mut search = setup.shared_search()?;
                let start = setup.seed_config.clone();
                let seed = stage_seed(s.seed, "select");
                let specs: Vec<crate::shared::TaskSpec> = (0..n)
                    .map(|k| crate::shared::TaskSpec {
                        init: products.poses[2 * k],
                        goal: products.poses[2 * k + 1],
                        method: Method::A,
                        seed: seed ^ k as u64,
                    })
                    .collect();
                let mut lines = Vec::new();
                for (spec, a) in specs.iter().zip(search.run_tasks(&specs, Some(&start))) {
                    let a = a.map_err(|e| setup.invalid("sampling.pairs", e.to_string()))?;
                    let line = crate::tasks::PlanLine::new(spec, &a);
                    report.plans.push(PlanSummary {
                        success: line.success,
                        attempts: line.attempts,
                        grasp: line.grasp,
                        duration_s: line.trajectory.as_ref().map(|t| t.duration()),
                        points: line.trajectory.as_ref().map_or(0, |t| t.points.len()),
                        reason: line.reason.clone(),
                    });
                    lines.push(line);
                }
                write(
                    out,
                    "plans.json",
                    &serde_json::to_string_pretty(&lines).expect("serialises"),
                )?;
            }
            StageName::Dataset => {
                let spec = &s.dataset;
                let dir = match (out, &spec.out) {
                    (Some(o), _) => o.join("dataset"),
                    (None, Some(d)) => setup.loaded.resolve(d),
                    (None, None) => {
                        return Err(setup.invalid(
                            "dataset.out",
                            "the dataset stage needs --out or dataset.out",
                        ));
                    }
                };
                let opts = crate::dataset::GenerateOptions {
                    progress: true,
                    ..Default::default()
                };
                report.dataset = Some(setup.generate_dataset(spec, &dir, &opts)?);
            }
            StageName::Targets => {
                if std::mem::replace(&mut targets_done, true) {
                    return Err(setup.invalid("stages", "targets may run once"));
                }
                report.targets = run_targets(&setup);
            }
        }
        if let Some(o) = setup.object().filter(|_| products.object_used)
            && report.warnings.is_empty()
        {
            report.warnings = o.warnings();
        }
        let name = format!("{stage:?}").to_lowercase();
        report
            .timings_ms
            .insert(name, t.elapsed().as_secs_f64() * 1e3);
    }
    Ok(report)
}

/// The scenario's TCP targets through the ECS stages.
fn run_targets(setup: &Setup) -> Vec<TargetReport> {
    let mut ecs = World::new();
    let mut schedule = Schedule::default();
    let (kinematics, scene) = setup.ecs_resources();
    SharedGraspPlugin { kinematics, scene }.install(&mut ecs, &mut schedule);
    let gripper = &setup.gripper;
    let entities: Vec<Entity> = (setup.loaded.scenario)
        .targets
        .iter()
        .enumerate()
        .map(|(i, t)| {
            ecs.spawn((
                Label(t.name.clone().unwrap_or_else(|| format!("target{i}"))),
                WorldGrasp {
                    tcp: t.pose.iso(),
                    jaw: gripper.clamp_jaw(t.jaw.unwrap_or(gripper.params.jaw_max)),
                },
                ObjectAt(setup.object_pose()),
                IkSolutions::default(),
                RobotState::default(),
                Feasibility::Pending,
            ))
            .id()
        })
        .collect();
    schedule.run(&mut ecs);
    entities
        .iter()
        .map(|&e| {
            let label = ecs.get::<Label>(e).expect("spawned with a label");
            let g = ecs.get::<WorldGrasp>(e).expect("spawned with a grasp");
            let sols = ecs.get::<IkSolutions>(e).expect("spawned with solutions");
            let f = ecs.get::<Feasibility>(e).expect("spawned with a verdict");
            let state = ecs.get::<RobotState>(e).expect("spawned with a state");
            let (status, q, pair) = match *f {
                Feasibility::Feasible { .. } => ("feasible", Some(state.q.clone()), None),
                Feasibility::Unreachable => ("unreachable", None, None),
                Feasibility::InCollision { pair, .. } => ("in_collision", None, Some(pair)),
                Feasibility::GripperBlocked { pair } => ("gripper_blocked", None, Some(pair)),
                Feasibility::Pending | Feasibility::Idle => ("pending", None, None),
            };
            let name = |b| setup.world.body_name(b).to_string();
            let pair = pair.map(|h| (name(h.a), name(h.b)));
            TargetReport {
                name: label.0.clone(),
                tcp: iso_to_array(&g.tcp),
                jaw: g.jaw,
                status,
                solutions: sols.0.len(),
                q,
                pair,
            }
        })
        .collect()
}
