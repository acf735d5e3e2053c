//! What the pictures of a scenario show, as [`Scene`]s:
//!
//! - `scene`: the robot at its seed configuration, the table, the obstacles, and the object at
//!   its initial (orange) and goal (blue) pose;
//! - `grasps`: the object at both poses with every grasp candidate drawn as a small gripper at
//!   its TCP pose, coloured by the analytic answer (method A: IK and collision): green when
//!   feasible at both poses (shared), amber when feasible at that pose only, red when not;
//! - `trajectory`: the pick and place of the first shared grasp that plans, animated at 30 Hz
//!   (links and fingers moving, the object carried between grasp and release), the still showing
//!   the start with the robot at the grasp and at the release, paler, and the TCP's path. Given
//!   poses that no shared grasp connects are planned through intermediate placements (the
//!   scenario's `regrasp` section, analytically), drawn pale, the object carried stage by stage;
//! - `execution`: the same pick and place played in rapier physics (see
//!   [`crate::execution::ExecutionScene::execute_recorded`]) and animated as simulated, through
//!   the settling after the retreat: the object's pose and the pads' opening are the simulation's,
//!   so a slip, a drop or a push shows as it happened.
//!
//! Without given poses, pose pairs are drawn from the scenario's seed with the dataset's sampler
//! (stream `render`) and the first pair that shares a grasp is shown, so that the three pictures
//! of one scenario show the same pair (the scene and the grasps fall back to the first pair when
//! none shares one; a trajectory regrasps only between given poses).

use std::collections::BTreeMap;

use nalgebra::{Point3, Translation3, Vector3};

use super::mesh::from_parry;
use super::{Animation, Color, Mesh, Node, Polyline, Scene, Track, bounds};
use crate::collision::{BodyKind, CollisionQuery, CollisionWorld};
use crate::execution::{Execution, ExecutionError};
use crate::geometry::placement::Placement;
use crate::geometry::poses::TablePose;
use crate::geometry::{Gripper, GripperPart};
use crate::grasps::GraspSet;
use crate::hash::stage_seed;
use crate::math::{Iso, pose_error};
use crate::pick_planner::{PlanTask, plan_in_order};
use crate::planning::{PickPlacePlan, Planner, SegmentKind, Trajectory};
use crate::regrasp::RegraspTask;
use crate::selection::Method;
use crate::setup::{Setup, SetupError};
use crate::shared::{SearchError, SharedAnswer, SharedSearch};

/// Which picture.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Content {
    /// The robot at its seed configuration, the table, obstacles and the object at both poses.
    Scene,
    /// Every grasp candidate at both poses, coloured by feasibility (green: shared).
    Grasps,
    /// The pick and place of the first shared grasp that plans, animated.
    Trajectory,
    /// The same pick and place executed in rapier physics, animated as simulated: the object's
    /// pose and the pads' opening from the simulation, so that a slip or a drop shows.
    Execution,
}

/// What to draw.
#[derive(Debug, Clone, Copy)]
pub struct RenderRequest {
    /// Which picture.
    pub content: Content,
    /// The object's initial and goal pose (world frame); drawn from the scenario's seed when
    /// `None`.
    pub poses: Option<(Iso, Iso)>,
}

/// A scene to write, with what it shows.
#[derive(Debug, Clone)]
pub struct Pictures {
    /// What to write.
    pub scene: Scene,
    /// The object's initial pose, world frame.
    pub init: Iso,
    /// The object's goal pose, world frame.
    pub goal: Iso,
    /// How many grasp candidates the scenario has.
    pub candidates: usize,
    /// The ids of the candidates feasible at both poses.
    pub shared: Vec<u32>,
    /// The grasp the trajectory uses (its first stage's, for a regrasp plan); `None` for the
    /// other pictures.
    pub grasp: Option<u32>,
    /// Every stage's grasp, in order: one for a plain pick and place, one more per regrasp.
    pub grasps: Vec<u32>,
    /// Where a regrasp plan puts the object down between its stages, world frame, in order.
    pub intermediate: Vec<Iso>,
    /// How the execution went (the execution picture only).
    pub execution: Option<Execution>,
    /// The planned pick and place the trajectory shows; `None` for the other pictures. Only the
    /// tests read it (they check the animation against it).
    #[cfg(test)]
    pub plan: Option<PickPlacePlan>,
}

/// Why a picture cannot be made.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The scenario's robot, gripper, object or world could not be built.
    #[error(transparent)]
    Setup(#[from] SetupError),
    /// The shared-grasp search failed.
    #[error(transparent)]
    Search(#[from] SearchError),
    /// A given object pose is not finite, does not rest on the table in a stable placement,
    /// lies off the table or overlaps an obstacle.
    #[error("the {which} pose {why}")]
    BadPose {
        /// Which pose: `"initial"` or `"goal"`.
        which: &'static str,
        /// What is wrong with it.
        why: String,
    },
    /// No pose pair drawn shares a grasp; holds how many pairs were drawn.
    #[error("none of the {0} pose pairs drawn from the scenario's seed shares a grasp")]
    NoSharedPair(usize),
    /// The plan could not be executed in physics.
    #[error(transparent)]
    Execution(#[from] ExecutionError),
    /// No shared grasp plans; holds the last grasp's planning error.
    #[error("no pick and place planned: {0}")]
    NotPlanned(String),
}

/// Pose pairs drawn when none are given.
const PAIRS: usize = 16;
/// Keyframes per second of the trajectory's animation.
const FPS: f64 = 30.0;
/// Size of a drawn grasp candidate relative to the real gripper, about its TCP.
const GRASP_SCALE: f32 = 0.16;
/// How far a given pose may be from resting on the table: metres, radians.
const REST_POSITION: f64 = 5e-3;
const REST_ANGLE: f64 = 2.0 * std::f64::consts::PI / 180.0;

const LINK: Color = [0.45, 0.54, 0.68, 1.0];
const GRIPPER: Color = [0.25, 0.27, 0.30, 1.0];
const TABLE: Color = [0.82, 0.72, 0.56, 1.0];
const OBSTACLE: Color = [0.55, 0.36, 0.30, 1.0];
const OBJECT_INIT: Color = [0.93, 0.48, 0.12, 1.0];
const OBJECT_GOAL: Color = [0.20, 0.50, 0.85, 1.0];
const OBJECT_PLAIN: Color = [0.80, 0.80, 0.78, 1.0];
const SHARED: Color = [0.15, 0.68, 0.25, 1.0];
const ONE_POSE: Color = [0.96, 0.66, 0.10, 1.0];
const INFEASIBLE: Color = [0.82, 0.30, 0.28, 1.0];
const PATH: Color = [0.70, 0.10, 0.55, 1.0];

/// Builds the picture `req` asks for from `setup`. Deterministic for the scenario (its seed
/// included) and the request.
pub fn render(setup: &Setup, req: &RenderRequest) -> Result<Pictures, RenderError> {
    let gripper = &setup.gripper;
    let object = setup.require_object("a picture")?;
    let grasps = setup.grasps()?;
    let mut search = setup.shared_search_with(grasps);
    let placements = setup.placements()?;
    let seed = stage_seed(setup.loaded.scenario.seed, "render");
    let (init, goal, answer) = match req.poses {
        Some((init, goal)) => {
            let world = &search.scene().world;
            check_resting("initial", &init, placements, world)?;
            check_resting("goal", &goal, placements, world)?;
            let a = search.query(&init, &goal, Method::A, seed)?;
            (init, goal, a)
        }
        None => {
            let need = matches!(req.content, Content::Trajectory | Content::Execution);
            first_shared_pair(setup, &mut search, seed, need)?
        }
    };
    let object_mesh = Mesh::from_indexed(&object.mesh.vertices, &object.mesh.triangles, false);
    let world = &search.scene().world;
    let seed_q = search.seed_config().to_vec();
    let jaw = gripper.params.jaw_max;
    let mut grasp = None;
    let mut execution = None;
    let mut intermediate = Vec::new();
    let mut sequence = Vec::new();
    #[cfg(test)]
    let mut planned = None;
    let scene = match req.content {
        Content::Scene => {
            let mut s = Scene::default();
            for (_, n) in body_nodes(world, &CollisionQuery::robot(&seed_q, jaw)) {
                s.push(n);
            }
            s.push(object_node("object_init", &object_mesh, OBJECT_INIT, init));
            s.push(object_node("object_goal", &object_mesh, OBJECT_GOAL, goal));
            s
        }
        Content::Grasps => {
            grasps_scene(world, gripper, grasps, &object_mesh, (init, goal), &answer)
        }
        Content::Trajectory | Content::Execution => {
            let motion = plan_motion(setup, &mut search, grasps, (init, goal), &answer, seed)?;
            let world = &search.scene().world;
            let ghosts = motion
                .stages
                .iter()
                .flat_map(|st| {
                    let (grasped, released) = hold_window(&st.plan);
                    [grasped, released]
                })
                .collect();
            let frames = if req.content == Content::Execution {
                let (frames, outcome) = executed_frames(setup, (init, goal), &motion.trajectory)?;
                execution = Some(outcome);
                frames
            } else {
                planned_frames(world, &motion)
            };
            intermediate = motion.stages[1..].iter().map(|st| st.init).collect();
            let s = motion_scene(world, &object_mesh, goal, &intermediate, &frames, ghosts);
            sequence = motion.stages.iter().map(|st| st.grasp).collect();
            grasp = sequence.first().copied();
            #[cfg(test)]
            {
                planned = motion.stages.into_iter().next().map(|st| st.plan);
            }
            s
        }
    };
    Ok(Pictures {
        scene,
        init,
        goal,
        candidates: grasps.len(),
        shared: answer.shared,
        grasp,
        grasps: sequence,
        intermediate,
        execution,
        #[cfg(test)]
        plan: planned,
    })
}

/// Refuses a pose that does not rest on the table in one of the object's stable placements,
/// lies off the table or overlaps an obstacle.
fn check_resting(
    which: &'static str,
    pose: &Iso,
    placements: &[Placement],
    world: &CollisionWorld,
) -> Result<(), RenderError> {
    let bad = |why: String| RenderError::BadPose { which, why };
    if !crate::math::iso_is_finite(pose) {
        return Err(bad("is not finite".into()));
    }
    let canonical: Vec<Iso> = placements.iter().map(|p| p.pose).collect();
    let tp = TablePose::of(pose, &canonical, REST_ANGLE).ok_or_else(|| {
        bad("does not rest in any stable placement of the object (within 2 degrees)".into())
    })?;
    let resting = tp.iso(&canonical[tp.placement]);
    let (dp, _) = pose_error(pose, &resting);
    if dp > REST_POSITION {
        return Err(bad(format!(
            "is {dp:.3} m from resting on the table (resting there, its frame would be at z = {:.4})",
            resting.translation.z
        )));
    }
    if !world.on_table(tp.x, tp.y) {
        return Err(bad(format!(
            "at ({:.3}, {:.3}) is off the table",
            tp.x, tp.y
        )));
    }
    if let Some(o) = world.object_blocked(pose) {
        return Err(bad(format!("overlaps '{}'", world.body_name(o))));
    }
    Ok(())
}

/// The first of `PAIRS` drawn pose pairs with a shared grasp, and A's answer for it; when none
/// has one, the first pair, or an error if `need_shared`.
fn first_shared_pair(
    setup: &Setup,
    search: &mut SharedSearch,
    seed: u64,
    need_shared: bool,
) -> Result<(Iso, Iso, SharedAnswer), RenderError> {
    let poses = setup.draw("render", 2 * PAIRS)?;
    let mut first = None;
    for pair in poses.chunks_exact(2) {
        let (init, goal) = (pair[0].1, pair[1].1);
        let a = search.query(&init, &goal, Method::A, seed)?;
        if !a.shared.is_empty() {
            return Ok((init, goal, a));
        }
        first.get_or_insert((init, goal, a));
    }
    match first {
        Some(f) if !need_shared => Ok(f),
        _ => Err(RenderError::NoSharedPair(PAIRS)),
    }
}

fn body_color(kind: BodyKind) -> Color {
    match kind {
        BodyKind::Link(_) => LINK,
        BodyKind::Gripper(_) => GRIPPER,
        BodyKind::Table => TABLE,
        BodyKind::Obstacle(_) => OBSTACLE,
        BodyKind::Object | BodyKind::HeldObject => OBJECT_PLAIN,
    }
}

/// One node per body placed by `query` (robot links, gripper parts, table, obstacles; the object
/// too when the query places it), keyed by body. A body's frame is its first element's pose;
/// its other elements are meshed relative to it.
fn body_nodes(world: &CollisionWorld, query: &CollisionQuery) -> BTreeMap<usize, Node> {
    let mut out: BTreeMap<usize, Node> = BTreeMap::new();
    for (body, pose, shape) in world.placed_elements(query) {
        let pose = from_parry(&pose);
        let node = out.entry(body).or_insert_with(|| Node {
            name: world.body_name(body).to_string(),
            mesh: Mesh::default(),
            color: body_color(world.bodies()[body].kind),
            pose,
        });
        let local = node.pose.inverse() * pose;
        node.mesh.append(&Mesh::of_shape(&shape), &local);
    }
    out
}

/// Each body's pose (its first element's) placed by `query`.
fn body_poses(world: &CollisionWorld, query: &CollisionQuery) -> BTreeMap<usize, Iso> {
    let mut out = BTreeMap::new();
    for (body, pose, _) in world.placed_elements(query) {
        out.entry(body).or_insert_with(|| from_parry(&pose));
    }
    out
}

fn object_node(name: &str, mesh: &Mesh, color: Color, pose: Iso) -> Node {
    Node {
        name: name.into(),
        mesh: mesh.clone(),
        color,
        pose,
    }
}

/// The gripper's three boxes at jaw `width`, in the TCP frame, shrunk by `GRASP_SCALE`.
fn small_gripper(gripper: &Gripper, width: f64) -> Mesh {
    let frame = Iso::translation(0.0, 0.0, -gripper.params.tcp_offset);
    let mut m = Mesh::default();
    for part in GripperPart::ALL {
        let b = Mesh::cuboid(gripper.half_extents(part));
        m.append(&b, &(frame * gripper.part_pose(part, width)));
    }
    for p in &mut m.positions {
        *p = p.map(|v| v * GRASP_SCALE);
    }
    m
}

/// How far from `origin` along the unit direction `dir` the ray last leaves `mesh` (0 when it
/// meets no triangle): Moeller-Trumbore against every triangle.
fn exit_distance(mesh: &Mesh, origin: &Vector3<f64>, dir: &Vector3<f64>) -> f64 {
    let v = |i: u32| {
        let p = mesh.positions[i as usize];
        Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64)
    };
    let mut far = 0.0f64;
    for t in mesh.indices.chunks_exact(3) {
        let (a, b, c) = (v(t[0]), v(t[1]), v(t[2]));
        let (e1, e2) = (b - a, c - a);
        let p = dir.cross(&e2);
        let det = e1.dot(&p);
        if det.abs() < 1e-15 {
            continue;
        }
        let s = (origin - a) / det;
        let u = s.dot(&p);
        let q = s.cross(&e1);
        let w = dir.dot(&q);
        if u < 0.0 || w < 0.0 || u + w > 1.0 {
            continue;
        }
        far = far.max(e2.dot(&q));
    }
    far
}

/// The table and obstacles, the object at both poses, and every candidate at both.
fn grasps_scene(
    world: &CollisionWorld,
    gripper: &Gripper,
    grasps: &GraspSet,
    object_mesh: &Mesh,
    (init, goal): (Iso, Iso),
    answer: &SharedAnswer,
) -> Scene {
    let mut s = Scene::default();
    let fixed = body_nodes(world, &CollisionQuery::robot(&[], 0.0));
    for (b, n) in fixed {
        if matches!(
            world.bodies()[b].kind,
            BodyKind::Table | BodyKind::Obstacle(_)
        ) {
            s.push(n);
        }
    }
    s.push(object_node("object_init", object_mesh, OBJECT_PLAIN, init));
    s.push(object_node("object_goal", object_mesh, OBJECT_PLAIN, goal));
    // the TCP lies inside the object: each small gripper is backed out along its approach axis
    // until its fingertips meet the surface, so that it shows around the object, not in it
    let out: Vec<f64> = grasps
        .grasps
        .iter()
        .map(|g| {
            let back = g.pose.rotation * -Vector3::z();
            exit_distance(object_mesh, &g.pose.translation.vector, &back)
        })
        .collect();
    let mut focus: Vec<[f64; 3]> = Vec::new();
    for (which, pose, feasible) in [
        ("init", init, &answer.feasible_init),
        ("goal", goal, &answer.feasible_goal),
    ] {
        focus.extend(object_mesh.points_at(&pose));
        for (i, g) in grasps.grasps.iter().enumerate() {
            let id = i as u32;
            let color = if answer.shared.contains(&id) {
                SHARED
            } else if feasible.contains(&id) {
                ONE_POSE
            } else {
                INFEASIBLE
            };
            let n = Node {
                name: format!("grasp_{which}_{i}"),
                mesh: small_gripper(gripper, g.width),
                color,
                pose: pose * g.pose * Translation3::new(0.0, 0.0, -out[i]),
            };
            focus.extend(n.mesh.points_at(&n.pose));
            s.push(n);
        }
    }
    s.focus = bounds(focus);
    s
}

/// Plans A's shared grasps in its order until one plans (at most the planner's
/// `max_attempts`), from the seed configuration.
fn plan_first(
    search: &SharedSearch,
    grasps: &GraspSet,
    (init, goal): (Iso, Iso),
    answer: &SharedAnswer,
    seed: u64,
) -> Result<(u32, PickPlacePlan), RenderError> {
    let planner = Planner {
        world: &search.scene().world,
        ik: &search.kinematics().solver,
        opts: search.planning(),
        margin: search.scene().margin,
    };
    let task = PlanTask {
        start: search.seed_config(),
        init,
        goal,
        seed,
    };
    let candidates: Vec<u32> = (answer.order.iter().copied())
        .filter(|g| answer.shared.contains(g))
        .collect();
    let known = |g| {
        let known = answer.configs.get(&g);
        (
            known.map(|(a, _)| a.as_slice()),
            known.map(|(_, b)| b.as_slice()),
        )
    };
    let attempts = plan_in_order(
        &planner,
        &task,
        &candidates,
        |g| grasps.grasps.get(g as usize),
        known,
    );
    attempts.planned.ok_or_else(|| {
        let reason = attempts
            .failure
            .unwrap_or_else(|| "no grasp is feasible at both poses".into());
        RenderError::NotPlanned(reason)
    })
}

/// One keyframe of a motion: the arm, the jaw opening and the object's pose (world frame).
struct Frame {
    t: f64,
    q: Vec<f64>,
    jaw: f64,
    object: Iso,
}

/// The grasp's end and the release's start in `plan` (the whole duration without them): the
/// moments a still shows besides the start.
fn hold_window(plan: &PickPlacePlan) -> (f64, f64) {
    let seg = |kind| plan.segments.iter().find(|s| s.kind == kind);
    let duration = plan.trajectory.duration();
    match (seg(SegmentKind::Grasp), seg(SegmentKind::Release)) {
        (Some(g), Some(r)) => (g.t_end, r.t_start),
        _ => (duration, duration),
    }
}

/// One pick and place of a motion: where the object rests before and after it, the grasp it is
/// carried with, and its plan (times on the whole motion's clock).
struct MotionStage {
    init: Iso,
    grasp: u32,
    plan: PickPlacePlan,
}

/// What a motion picture shows: one pick and place, or a regrasp plan's stages, and the whole
/// trajectory.
struct Motion {
    stages: Vec<MotionStage>,
    trajectory: Trajectory,
    goal: Iso,
}

/// The first shared grasp that plans (see [`plan_first`]); when none does and the scenario's
/// `regrasp.max_steps` allows it, a plan through intermediate placements (analytic, as `plan`
/// without a model).
fn plan_motion(
    setup: &Setup,
    search: &mut SharedSearch,
    grasps: &GraspSet,
    (init, goal): (Iso, Iso),
    answer: &SharedAnswer,
    seed: u64,
) -> Result<Motion, RenderError> {
    let why = match plan_first(search, grasps, (init, goal), answer, seed) {
        Ok((grasp, plan)) => {
            return Ok(Motion {
                trajectory: plan.trajectory.clone(),
                stages: vec![MotionStage { init, grasp, plan }],
                goal,
            });
        }
        Err(RenderError::NotPlanned(why)) => why,
        Err(e) => return Err(e),
    };
    let scenario = &setup.loaded.scenario;
    if scenario.regrasp.max_steps == 0 {
        return Err(RenderError::NotPlanned(why));
    }
    let placements: Vec<Iso> = setup.placements()?.iter().map(|p| p.pose).collect();
    let start = search.seed_config().to_vec();
    let task = RegraspTask {
        start: &start,
        init,
        goal,
        seed,
    };
    let ws = &scenario.sampling.workspace;
    let outcome = search.regrasp(&task, &placements, ws, &scenario.regrasp, false)?;
    let Some(plan) = outcome.plan else {
        let again = outcome.reason.unwrap_or_default();
        return Err(RenderError::NotPlanned(format!("{why}; regrasp: {again}")));
    };
    Ok(Motion {
        stages: plan
            .stages
            .iter()
            .zip(plan.plans)
            .map(|(st, plan)| MotionStage {
                init: st.init,
                grasp: st.grasp,
                plan,
            })
            .collect(),
        trajectory: plan.trajectory,
        goal,
    })
}

/// `motion` keyframed at `FPS`, the object carried rigidly between each stage's grasp and
/// release as the planner has it, resting where the last stage put it in between.
fn planned_frames(world: &CollisionWorld, motion: &Motion) -> Vec<Frame> {
    let duration = motion.trajectory.duration();
    let frames = (duration * FPS).ceil() as usize;
    let mut times: Vec<f64> = (0..frames).map(|k| k as f64 / FPS).collect();
    times.push(duration);
    // per stage: its start, grasp and release times, and the object in the TCP frame as it
    // was at the grasp
    let stages: Vec<(f64, f64, f64, Iso)> = (motion.stages.iter())
        .map(|st| {
            let start = st.plan.segments.first().map_or(0.0, |s| s.t_start);
            let (grasped, released) = hold_window(&st.plan);
            let hold = world.tcp_pose(&st.plan.grasp_q_init).inverse() * st.init;
            (start, grasped, released, hold)
        })
        .collect();
    times
        .into_iter()
        .map(|t| {
            let (q, jaw) = motion.trajectory.state_at(t);
            let k = stages.iter().rposition(|s| s.0 <= t).unwrap_or(0);
            let (_, grasped, released, hold) = stages[k];
            let object = if t <= grasped {
                motion.stages[k].init
            } else if t >= released {
                motion.stages.get(k + 1).map_or(motion.goal, |n| n.init)
            } else {
                world.tcp_pose(&q) * hold
            };
            Frame { t, q, jaw, object }
        })
        .collect()
}

/// The robot, table, obstacles and object moving through `frames`, the goal pose and a regrasp
/// plan's `intermediate` placements drawn pale, the TCP's path as a line, and the still's ghosts
/// at `ghosts` (seconds).
fn motion_scene(
    world: &CollisionWorld,
    object_mesh: &Mesh,
    goal: Iso,
    intermediate: &[Iso],
    frames: &[Frame],
    ghosts: Vec<f64>,
) -> Scene {
    let mut s = Scene::default();
    let Some(start) = frames.first() else {
        return s;
    };
    let robot = |b: usize| {
        matches!(
            world.bodies()[b].kind,
            BodyKind::Link(_) | BodyKind::Gripper(_)
        )
    };
    let mut moving: Vec<(usize, usize)> = Vec::new();
    for (b, n) in body_nodes(world, &CollisionQuery::robot(&start.q, start.jaw)) {
        let moves = robot(b);
        let i = s.push(n);
        if moves {
            moving.push((b, i));
        }
    }
    let object = s.push(object_node(
        "object",
        object_mesh,
        OBJECT_INIT,
        start.object,
    ));
    let mut goal_node = object_node("object_goal", object_mesh, OBJECT_GOAL, goal);
    goal_node.color = super::paler(OBJECT_GOAL, 0.5);
    s.push(goal_node);
    for (k, pose) in intermediate.iter().enumerate() {
        let name = format!("object_intermediate_{k}");
        s.push(object_node(
            &name,
            object_mesh,
            super::paler(OBJECT_INIT, 0.6),
            *pose,
        ));
    }
    let mut tracks: Vec<Track> = moving
        .iter()
        .map(|&(_, node)| Track {
            node,
            poses: Vec::with_capacity(frames.len()),
        })
        .chain([Track {
            node: object,
            poses: frames.iter().map(|f| f.object).collect(),
        }])
        .collect();
    let mut path = Vec::with_capacity(frames.len());
    for f in frames {
        let poses = body_poses(world, &CollisionQuery::robot(&f.q, f.jaw));
        for (track, &(b, _)) in tracks.iter_mut().zip(&moving) {
            track
                .poses
                .push(poses.get(&b).copied().unwrap_or_else(Iso::identity));
        }
        let tcp = world.tcp_pose(&f.q) * Point3::origin();
        path.push([tcp.x, tcp.y, tcp.z]);
    }
    s.lines.push(Polyline {
        name: "tcp_path".into(),
        points: path,
        color: PATH,
    });
    s.animation = Some(Animation {
        name: "pick_and_place".into(),
        times: frames.iter().map(|f| f.t).collect(),
        tracks,
    });
    s.ghosts = ghosts;
    s
}

/// `trajectory` executed in rapier (see [`crate::execution::ExecutionScene::execute_recorded`]),
/// keyframed at `FPS`: the object where the simulation had it, the pads at their simulated
/// opening; and the outcome.
fn executed_frames(
    setup: &Setup,
    (init, goal): (Iso, Iso),
    trajectory: &Trajectory,
) -> Result<(Vec<Frame>, Execution), RenderError> {
    let scene = setup.execution_scene()?;
    let (outcome, recorded) = scene.execute_recorded(trajectory, &init, &goal, FPS)?;
    let frames = recorded
        .into_iter()
        .map(|f| Frame {
            t: f.t,
            q: f.q,
            jaw: f.opening,
            object: f.object,
        })
        .collect();
    Ok((frames, outcome))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::PackageMap;
    use crate::scenario::LoadedScenario;

    #[test]
    fn a_ray_leaves_a_box_through_its_far_face() {
        let cube = Mesh::cuboid(Vector3::new(0.5, 0.25, 0.1));
        let o = Vector3::new(0.1, 0.0, 0.0);
        assert!((exit_distance(&cube, &o, &Vector3::x()) - 0.4).abs() < 1e-6);
        assert!((exit_distance(&cube, &o, &-Vector3::x()) - 0.6).abs() < 1e-6);
        assert!((exit_distance(&cube, &o, &Vector3::z()) - 0.1).abs() < 1e-6);
        // from outside, looking away: no exit
        let away = Vector3::new(2.0, 0.0, 0.0);
        assert_eq!(exit_distance(&cube, &away, &Vector3::x()), 0.0);
    }

    fn quickstart() -> Setup {
        let path = crate::test_support::repo().join("scenarios/quickstart.ron");
        Setup::build(
            &LoadedScenario::load(&path).unwrap(),
            &PackageMap::default(),
        )
        .unwrap()
    }

    #[test]
    fn the_animation_follows_the_plan() {
        let setup = quickstart();
        let p = render(
            &setup,
            &RenderRequest {
                content: Content::Trajectory,
                poses: None,
            },
        )
        .unwrap();
        let plan = p.plan.as_ref().expect("a plan");
        let a = p.scene.animation.as_ref().expect("an animation");
        assert_eq!(a.times[0], 0.0);
        assert_eq!(a.duration(), plan.trajectory.duration());
        assert!(a.times.windows(2).all(|w| w[1] > w[0]));
        // the palm at the first and last keyframe is where the plan's first and last
        // configuration put it
        let (gripper, world) = (&setup.gripper, &setup.world);
        let palm = p
            .scene
            .nodes
            .iter()
            .position(|n| n.name == "gripper_palm")
            .unwrap();
        let track = a.tracks.iter().find(|t| t.node == palm).unwrap();
        let (first, last) = (
            &plan.trajectory.points[0],
            plan.trajectory.points.last().unwrap(),
        );
        let at = |q: &[f64], jaw: f64| {
            world.tcp_pose(q)
                * crate::math::Iso::translation(0.0, 0.0, -gripper.params.tcp_offset)
                * gripper.part_pose(crate::geometry::GripperPart::Palm, jaw)
        };
        for (pose, q) in [
            (&track.poses[0], &first.positions),
            (track.poses.last().unwrap(), &last.positions),
        ] {
            let (dp, dr) = crate::math::pose_error(pose, &at(q, gripper.params.jaw_max));
            assert!(dp < 1e-5 && dr < 1e-5, "{dp} {dr}");
        }
        // the object rests at the initial pose until the grasp and at the goal after the release
        let object = p
            .scene
            .nodes
            .iter()
            .position(|n| n.name == "object")
            .unwrap();
        let track = a.tracks.iter().find(|t| t.node == object).unwrap();
        assert_eq!(track.poses[0], p.init);
        assert_eq!(*track.poses.last().unwrap(), p.goal);
        let grasp_end = plan
            .segments
            .iter()
            .find(|s| s.kind == crate::planning::SegmentKind::Lift)
            .unwrap()
            .t_end;
        let carried = track.poses[a.frame_at(grasp_end)];
        let (dp, _) = crate::math::pose_error(&carried, &p.init);
        assert!(dp > 0.01, "the object is lifted: {dp}");
    }

    #[test]
    fn poses_no_grasp_connects_are_drawn_through_their_intermediate_placements() {
        let setup = quickstart();
        // the first drawn pair, both poses clear, that shares no grasp
        let mut search = setup.shared_search().unwrap();
        let poses = setup.draw("test-render-regrasp", 80).unwrap();
        let (init, goal) = poses
            .chunks(2)
            .map(|p| (p[0].1, p[1].1))
            .find(|(a, b)| {
                let clear = [a, b]
                    .iter()
                    .all(|p| setup.world.object_blocked(p).is_none());
                clear && search.query(a, b, Method::A, 0).unwrap().shared.is_empty()
            })
            .expect("a pair with no shared grasp");
        let p = render(
            &setup,
            &RenderRequest {
                content: Content::Trajectory,
                poses: Some((init, goal)),
            },
        )
        .unwrap();
        assert!(p.shared.is_empty());
        assert!(p.grasps.len() >= 2, "{:?}", p.grasps);
        assert_eq!(p.intermediate.len(), p.grasps.len() - 1);
        assert_eq!(p.grasp, p.grasps.first().copied());
        // each intermediate placement is drawn, and the object rests there between its stages
        let a = p.scene.animation.as_ref().unwrap();
        let object = p
            .scene
            .nodes
            .iter()
            .position(|n| n.name == "object")
            .unwrap();
        let track = a.tracks.iter().find(|t| t.node == object).unwrap();
        for (k, pose) in p.intermediate.iter().enumerate() {
            let name = format!("object_intermediate_{k}");
            let node = p.scene.nodes.iter().find(|n| n.name == name).unwrap();
            assert_eq!(node.pose, *pose);
            assert!(track.poses.contains(pose), "the object rests at {name}");
        }
        assert_eq!(track.poses[0], init);
        assert_eq!(*track.poses.last().unwrap(), goal);
        // two ghosts per stage: its grasp and its release
        assert_eq!(p.scene.ghosts.len(), 2 * p.grasps.len());
    }
}
