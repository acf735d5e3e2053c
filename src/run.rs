//! `sharedgrasp run`: a scenario's targets through the ECS stages, as a report.

use std::time::Instant;

use bevy_ecs::prelude::*;

use crate::components::{Feasibility, IkSolutions, Label, ObjectAt, RobotState, WorldGrasp};
use crate::math::iso_to_array;
use crate::resources::{Kinematics, Scene};
use crate::robot::PackageMap;
use crate::scenario::{LoadedScenario, ScenarioError};

/// One target's outcome.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TargetReport {
    pub name: String,
    /// TCP pose `[x, y, z, qx, qy, qz, qw]`, world frame.
    pub tcp: [f64; 7],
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

/// What a run reports.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RunReport {
    pub scenario: String,
    pub robot: String,
    pub joints: Vec<String>,
    pub ik_solver: &'static str,
    /// Robot body pairs the allowed-collision matrix leaves to check.
    pub checked_self_pairs: usize,
    pub targets: Vec<TargetReport>,
    /// Set-up (loading, allowed-collision sampling) and query time, milliseconds.
    pub setup_ms: f64,
    pub query_ms: f64,
}

/// Loads the scenario's robot, gripper and scene, and runs every target through the stages.
pub fn run(loaded: &LoadedScenario, packages: &PackageMap) -> Result<RunReport, ScenarioError> {
    let t0 = Instant::now();
    let robot = loaded.robot(packages)?;
    let gripper = loaded.gripper()?;
    let solver = loaded.ik_solver(&robot)?;
    let seed_config = loaded.seed_config(&robot)?;
    let world = loaded.collision_world(&robot, Some(gripper.clone()))?;
    let bodies: Vec<usize> = world.robot_bodies().collect();
    let checked_self_pairs = bodies
        .iter()
        .enumerate()
        .flat_map(|(i, &a)| bodies[i + 1..].iter().map(move |&b| (a, b)))
        .filter(|&(a, b)| !world.allowed(a, b))
        .count();
    let ik_solver = solver.name();
    let joints = robot.chain.joint_names();

    let mut ecs = World::new();
    let mut schedule = Schedule::default();
    crate::systems::install(
        &mut ecs,
        &mut schedule,
        Kinematics {
            solver,
            seed_config,
        },
        Scene {
            world,
            margin: loaded.scenario.collision.margin,
        },
    );
    let setup_ms = t0.elapsed().as_secs_f64() * 1e3;

    let entities: Vec<Entity> = loaded
        .scenario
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
                ObjectAt(loaded.object_pose()),
                IkSolutions::default(),
                RobotState::default(),
                Feasibility::Pending,
            ))
            .id()
        })
        .collect();
    let t1 = Instant::now();
    schedule.run(&mut ecs);
    let query_ms = t1.elapsed().as_secs_f64() * 1e3;

    let targets = entities
        .iter()
        .map(|&e| {
            let label = ecs.get::<Label>(e).expect("spawned with a label");
            let g = ecs.get::<WorldGrasp>(e).expect("spawned with a grasp");
            let sols = ecs.get::<IkSolutions>(e).expect("spawned with solutions");
            let f = ecs.get::<Feasibility>(e).expect("spawned with a verdict");
            let state = ecs.get::<RobotState>(e).expect("spawned with a state");
            let (status, q, pair) = match f {
                Feasibility::Feasible { .. } => ("feasible", Some(state.q.clone()), None),
                Feasibility::Unreachable => ("unreachable", None, None),
                Feasibility::InCollision { pair, .. } => ("in_collision", None, Some(pair.clone())),
                Feasibility::GripperBlocked { pair } => {
                    ("gripper_blocked", None, Some(pair.clone()))
                }
                Feasibility::Pending => ("pending", None, None),
            };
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
        .collect();
    Ok(RunReport {
        scenario: loaded.path.display().to_string(),
        robot: robot.chain.name.clone(),
        joints,
        ik_solver,
        checked_self_pairs,
        targets,
        setup_ms,
        query_ms,
    })
}

impl RunReport {
    /// A short human-readable summary.
    pub fn text(&self) -> String {
        let mut s = format!(
            "scenario {}\nrobot {} ({} joints), IK {}, {} robot pairs checked for self-collision\n",
            self.scenario,
            self.robot,
            self.joints.len(),
            self.ik_solver,
            self.checked_self_pairs
        );
        for t in &self.targets {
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
        let ok = self
            .targets
            .iter()
            .filter(|t| t.status == "feasible")
            .count();
        s += &format!(
            "{ok}/{} targets feasible; set-up {:.1} ms, queries {:.2} ms\n",
            self.targets.len(),
            self.setup_ms,
            self.query_ms
        );
        s
    }
}
