//! The shared-grasp search as a reusable session: one ECS world holding the robot, the scene and
//! the grasp candidates (and, for J^R and J^O, the energy model), asked pose pair after pose pair.
//! A checks every candidate at both poses; R picks blindly; J^R and J^O score every candidate in
//! one batched pass and verify their picks one at a time.

use std::collections::BTreeMap;
use std::time::Instant;

use bevy_ecs::prelude::*;

use crate::components::{
    GraspCandidate, GraspOrder, Labels, MotionPlan, ObjectPose, OnTable, PickPlaceTask, PlanMotion,
    PoseEnergies, ScoreGrasps, ScoreOnly, SelectedGrasp, SharedGrasps,
};
use crate::geometry::poses::TablePose;
use crate::grasps::GraspSet;
use crate::math::Iso;
use crate::resources::{CollisionScene, EnergyModelResource, Kinematics};
use crate::selection::Method;
use crate::systems::{SharedGraspPlugin, spawn_grasps};

/// The answer for one (initial, goal) pair.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SharedAnswer {
    /// Grasps feasible at the initial pose (A and R; empty for the J methods, which check only
    /// picks).
    pub feasible_init: Vec<u32>,
    /// Grasps feasible at the goal pose (A and R).
    pub feasible_goal: Vec<u32>,
    /// Grasps feasible at both poses (for J^R and J^O: predicted shared).
    pub shared: Vec<u32>,
    /// For each shared grasp, its configuration at the initial and at the goal pose (for the J
    /// methods: the verified answer's).
    pub configs: BTreeMap<u32, (Vec<f64>, Vec<f64>)>,
    /// The method's answer.
    pub selected: Option<u32>,
    /// Whether the answer is truly shared.
    pub selected_shared: bool,
    /// The method's first pick.
    pub first: Option<u32>,
    /// Whether the first pick is truly shared (the paper's S_G).
    pub first_shared: bool,
    /// Candidates verified with IK and collision before the answer (J methods).
    pub verified: u32,
    /// The order the method tries candidates in (a planner's fall-backs).
    pub order: Vec<u32>,
    /// Wall time of the search to a verified answer, milliseconds.
    pub time_ms: f64,
}

/// Why a pose pair cannot be answered.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SearchError {
    /// A J method was asked for without an energy model.
    #[error("method {0:?} needs an energy model (a search made with `SharedSearch::with_model`)")]
    NoModel(Method),
    /// A J method's pose rests in no stable placement, so the model cannot score it.
    #[error(
        "the {which} pose does not rest in any stable placement of the object (within 2 degrees)"
    )]
    NotResting {
        /// `initial` or `goal`.
        which: &'static str,
    },
    /// A pose has a NaN or infinite component.
    #[error("the {which} pose is not finite")]
    NotFinite {
        /// `initial` or `goal`.
        which: &'static str,
    },
}

/// How far (radians) a pose's up direction may be from its placement's for the energy model.
const RESTING_TOLERANCE: f64 = 2.0 * std::f64::consts::PI / 180.0;

/// A world with our systems, the robot, the scene and G0, ready for pose pairs.
pub struct SharedSearch {
    world: World,
    schedule: Schedule,
    /// The placements' canonical poses, when an energy model is loaded.
    placements: Option<Vec<Iso>>,
    /// Where poses are scored alone (a regrasp's intermediate poses), when a model is loaded.
    scoring: Option<Scoring>,
    /// The grasp candidates by id as a regrasp's checks need them, made on its first use.
    regrasp_grasps: Option<Vec<crate::selection::Candidate>>,
}

/// One pass of `schedule`, then the world's trackers cleared as bevy's `App` clears them after
/// each update: every despawned entity leaves a removed-component message per component, and
/// without this they pile up for the life of the session (80 kB per method-A query, and the
/// time to write them, before its queries were pooled; now each query's poses and task).
fn step(schedule: &mut Schedule, world: &mut World) {
    schedule.run(world);
    world.clear_trackers();
}

/// A world of its own with the energy model and the energy system alone, for scoring poses
/// while the session's world is borrowed by a regrasp's checks.
struct Scoring {
    world: World,
    schedule: Schedule,
    /// The placements' canonical poses.
    placements: Vec<Iso>,
}

impl Scoring {
    fn new(model: EnergyModelResource, placements: Vec<Iso>) -> Self {
        let mut world = World::new();
        world.insert_resource(model);
        world.insert_resource(crate::resources::StageTimes::default());
        let mut schedule = Schedule::default();
        schedule.add_systems(crate::systems::energy::score_energies);
        Self {
            world,
            schedule,
            placements,
        }
    }

    /// See [`SharedSearch::energies`].
    fn energies(
        &mut self,
        poses: &[Iso],
        grasps: Option<&[u32]>,
    ) -> Result<Vec<Vec<f32>>, SearchError> {
        let mut spawned = Vec::with_capacity(poses.len());
        for p in poses {
            if !crate::math::iso_is_finite(p) {
                return Err(SearchError::NotFinite { which: "scored" });
            }
            let tp = TablePose::of(p, &self.placements, RESTING_TOLERANCE)
                .ok_or(SearchError::NotResting { which: "scored" })?;
            spawned.push((ObjectPose(*p), OnTable(tp), ScoreOnly));
        }
        let es: Vec<Entity> = spawned
            .into_iter()
            .map(|b| {
                let mut e = self.world.spawn(b);
                if let Some(g) = grasps {
                    e.insert(ScoreGrasps(g.to_vec()));
                }
                e.id()
            })
            .collect();
        step(&mut self.schedule, &mut self.world);
        Ok(es
            .into_iter()
            .map(|e| {
                let v = self.world.entity_mut(e).take::<PoseEnergies>();
                self.world.despawn(e);
                v.map(|v| v.0).unwrap_or_default()
            })
            .collect())
    }
}

impl SharedSearch {
    /// Builds the session; the scene's collision world must hold the object's shape.
    pub fn new(kinematics: Kinematics, scene: CollisionScene, grasps: &GraspSet) -> Self {
        let mut world = World::new();
        let mut schedule = Schedule::default();
        SharedGraspPlugin { kinematics, scene }.install(&mut world, &mut schedule);
        spawn_grasps(&mut world, grasps);
        Self {
            world,
            schedule,
            placements: None,
            scoring: None,
            regrasp_grasps: None,
        }
    }

    /// Loads an energy model for J^R and J^O; `placements` are the canonical poses of the stable
    /// placements it was trained on (their order is the encoding's one-hot).
    pub fn with_model(mut self, model: EnergyModelResource, placements: Vec<Iso>) -> Self {
        self.scoring = Some(Scoring::new(model.clone(), placements.clone()));
        self.world.insert_resource(model);
        self.placements = Some(placements);
        self
    }

    /// Sets the motion planner's settings for tasks that ask for a plan.
    pub fn with_planning(mut self, opts: crate::planning::PlanningOptions) -> Self {
        self.world.insert_resource(crate::resources::Planning(opts));
        self
    }

    /// The motion planner's settings.
    pub fn planning(&self) -> &crate::planning::PlanningOptions {
        &self.world.resource::<crate::resources::Planning>().0
    }

    /// The session's collision scene (robot, gripper, table, obstacles, the object's shape).
    pub fn scene(&self) -> &CollisionScene {
        self.world.resource::<CollisionScene>()
    }

    /// The session's kinematics (the IK solver and the seed configuration).
    pub fn kinematics(&self) -> &Kinematics {
        self.world.resource::<Kinematics>()
    }

    /// The configuration IK solutions are sorted by, and plans start from by default.
    pub fn seed_config(&self) -> &[f64] {
        &self.world.resource::<Kinematics>().seed_config
    }

    /// Grasp candidates in the session.
    pub fn candidates(&mut self) -> usize {
        self.world
            .query::<&GraspCandidate>()
            .iter(&self.world)
            .count()
    }

    /// Time spent in each stage so far, and each stage's share.
    pub fn stage_times(&self) -> crate::resources::StageTimes {
        self.world
            .get_resource::<crate::resources::StageTimes>()
            .cloned()
            .unwrap_or_default()
    }

    /// Starts the stage clock afresh.
    pub fn reset_stage_times(&mut self) {
        self.world
            .insert_resource(crate::resources::StageTimes::default());
    }

    /// Labels of every grasp at each object pose (world frame), in order.
    pub fn label(&mut self, poses: &[Iso]) -> Vec<Labels> {
        let es: Vec<Entity> = poses
            .iter()
            .map(|p| self.world.spawn(ObjectPose(*p)).id())
            .collect();
        step(&mut self.schedule, &mut self.world);
        es.into_iter()
            .map(|e| {
                let l = self
                    .world
                    .entity_mut(e)
                    .take::<Labels>()
                    .unwrap_or_default();
                self.world.despawn(e);
                l
            })
            .collect()
    }

    /// The energy model's energies at object poses (world frame, each resting in a placement),
    /// one list per pose: of every grasp (id order), or with `grasps` of those alone in that
    /// order. The poses are entities of the session's scoring world, scored in one batched pass
    /// of the energy system, then despawned.
    pub fn energies(
        &mut self,
        poses: &[Iso],
        grasps: Option<&[u32]>,
    ) -> Result<Vec<Vec<f32>>, SearchError> {
        let scoring = self
            .scoring
            .as_mut()
            .ok_or(SearchError::NoModel(Method::JO))?;
        scoring.energies(poses, grasps)
    }

    /// Plans `task` through intermediate placements (see [`crate::Regrasper`]) over this
    /// session's grasps, robot and scene: guided by the energy model when `guided` (a session
    /// made with [`SharedSearch::with_model`]; each search level's intermediate poses scored
    /// together as entities), else analytically. `placements` are the canonical poses of the
    /// object's stable placements.
    pub fn regrasp(
        &mut self,
        task: &crate::regrasp::RegraspTask,
        placements: &[Iso],
        workspace: &crate::geometry::poses::Workspace,
        opts: &crate::regrasp::RegraspOptions,
        guided: bool,
    ) -> Result<crate::regrasp::RegraspOutcome, SearchError> {
        if guided && self.scoring.is_none() {
            return Err(SearchError::NoModel(Method::JO));
        }
        let scoring = self.scoring.as_mut().filter(|_| guided);
        let out = with_regrasper(
            &self.world,
            &mut self.regrasp_grasps,
            (placements, workspace, opts),
            |r| {
                let guide = match scoring {
                    Some(scoring) => {
                        let score = |p: &[Iso], g: Option<&[u32]>| {
                            scoring.energies(p, g).map_err(|e| e.to_string())
                        };
                        crate::regrasp::Guide::Energies(Box::new(score))
                    }
                    None => crate::regrasp::Guide::Analytic,
                };
                r.plan(task, guide)
            },
        );
        Ok(out)
    }

    /// The fewest intermediate placements any sequence over `task`'s candidates needs (those
    /// [`SharedSearch::regrasp`] draws), every grasp checked at every pose: 0 when the poses
    /// share a grasp, `None` when no sequence connects them.
    pub fn fewest_regrasps(
        &mut self,
        task: &crate::regrasp::RegraspTask,
        placements: &[Iso],
        workspace: &crate::geometry::poses::Workspace,
        opts: &crate::regrasp::RegraspOptions,
    ) -> Option<usize> {
        with_regrasper(
            &self.world,
            &mut self.regrasp_grasps,
            (placements, workspace, opts),
            |r| crate::regrasp::fewest_regrasps(&mut r.verifier(), &r.poses(task)),
        )
    }
}

/// What a regrasp is given besides the session: the placements' canonical poses, where
/// intermediate poses go, and the search's settings.
type RegraspInputs<'a> = (
    &'a [Iso],
    &'a crate::geometry::poses::Workspace,
    &'a crate::regrasp::RegraspOptions,
);

/// Runs `f` on a regrasper over `world`'s robot, scene, planning settings and grasps (kept in
/// `grasps`, made on first use).
fn with_regrasper<R>(
    world: &World,
    grasps: &mut Option<Vec<crate::selection::Candidate>>,
    (placements, workspace, opts): RegraspInputs,
    f: impl FnOnce(&crate::regrasp::Regrasper) -> R,
) -> R {
    let grasps = grasps.get_or_insert_with(|| candidates_by_id(world));
    let (kin, scene) = (
        world.resource::<Kinematics>(),
        world.resource::<CollisionScene>(),
    );
    let planning = world
        .get_resource::<crate::resources::Planning>()
        .map(|p| p.0.clone())
        .unwrap_or_default();
    let regrasper = crate::regrasp::Regrasper {
        checker: scene.checker(kin),
        planner: crate::planning::Planner {
            world: &scene.world,
            ik: &kin.solver,
            opts: &planning,
            margin: scene.margin,
        },
        grasps,
        placements,
        workspace,
        opts,
    };
    f(&regrasper)
}

/// The grasp candidates of `world` by id as a regrasp's checks need them.
fn candidates_by_id(world: &World) -> Vec<crate::selection::Candidate> {
    let grasps: Vec<GraspCandidate> = world
        .try_query::<&GraspCandidate>()
        .map(|mut q| q.iter(world).cloned().collect())
        .unwrap_or_default();
    let scene = world.resource::<CollisionScene>();
    let mut v: Vec<(u32, crate::selection::Candidate)> = grasps
        .iter()
        .map(|g| {
            let clear = !scene.world.gripper_touches_object(&g.pose, g.jaw);
            let c = crate::selection::Candidate {
                pose: g.pose,
                jaw: g.jaw,
                clear,
            };
            (g.id, c)
        })
        .collect();
    v.sort_by_key(|(id, _)| *id);
    v.into_iter().map(|(_, c)| c).collect()
}

impl SharedSearch {
    /// Feasible and shared grasps between object poses `init` and `goal` (world frame), and the
    /// pick of `method` (seeded by `seed`).
    pub fn query(
        &mut self,
        init: &Iso,
        goal: &Iso,
        method: Method,
        seed: u64,
    ) -> Result<SharedAnswer, SearchError> {
        let task = TaskSpec {
            init: *init,
            goal: *goal,
            method,
            seed,
        };
        let mut out = self.run_tasks(&[task], None);
        out.pop()
            .expect("one task in, one answer out")
            .map(|t| t.answer)
    }

    /// Answers a batch of tasks in one pass of the schedule (each system runs its entities in
    /// parallel); with `start`, also plans each task's pick and place from that configuration
    /// with the planning settings (see [`SharedSearch::with_planning`]). A task that cannot be
    /// answered gets its own error; the others are unaffected. The answers' `time_ms` is the
    /// whole batch's.
    pub fn run_tasks(
        &mut self,
        tasks: &[TaskSpec],
        start: Option<&[f64]>,
    ) -> Vec<Result<TaskAnswer, SearchError>> {
        let t = Instant::now();
        let spawned: Vec<Result<(Entity, Entity, Entity), SearchError>> = tasks
            .iter()
            .map(|task| self.spawn_task(task, start))
            .collect();
        step(&mut self.schedule, &mut self.world);
        let time_ms = t.elapsed().as_secs_f64() * 1e3;
        spawned
            .into_iter()
            .zip(tasks)
            .map(|(s, spec)| s.map(|(a, b, task)| self.collect(a, b, task, spec.method, time_ms)))
            .collect()
    }

    /// As [`SharedSearch::run_tasks`] over many tasks, in batches of 64 (one pass of the
    /// schedule each, so the entities alive stay bounded), calling `done` with each batch's size.
    pub fn run_batched(
        &mut self,
        tasks: &[TaskSpec],
        start: Option<&[f64]>,
        mut done: impl FnMut(usize),
    ) -> Vec<Result<TaskAnswer, SearchError>> {
        let mut out = Vec::with_capacity(tasks.len());
        for chunk in tasks.chunks(64) {
            out.extend(self.run_tasks(chunk, start));
            done(chunk.len());
        }
        out
    }

    fn spawn_task(
        &mut self,
        task: &TaskSpec,
        start: Option<&[f64]>,
    ) -> Result<(Entity, Entity, Entity), SearchError> {
        let (init, goal, method) = (&task.init, &task.goal, task.method);
        for (which, p) in [("initial", init), ("goal", goal)] {
            if !crate::math::iso_is_finite(p) {
                return Err(SearchError::NotFinite { which });
            }
        }
        let (a, b) = if method.predicts() {
            let placements = self
                .placements
                .as_ref()
                .ok_or(SearchError::NoModel(method))?;
            let on_table = |which, p: &Iso| {
                TablePose::of(p, placements, RESTING_TOLERANCE)
                    .map(|tp| (ObjectPose(*p), OnTable(tp), ScoreOnly))
                    .ok_or(SearchError::NotResting { which })
            };
            let (ia, ib) = (on_table("initial", init)?, on_table("goal", goal)?);
            (self.world.spawn(ia).id(), self.world.spawn(ib).id())
        } else {
            (
                self.world.spawn(ObjectPose(*init)).id(),
                self.world.spawn(ObjectPose(*goal)).id(),
            )
        };
        let mut e = self.world.spawn((
            PickPlaceTask {
                init: a,
                goal: b,
                method,
                seed: task.seed,
            },
            SharedGrasps::default(),
            SelectedGrasp::default(),
            GraspOrder::default(),
        ));
        if let Some(q) = start {
            e.insert(PlanMotion { start: q.to_vec() });
        }
        Ok((a, b, e.id()))
    }

    /// Reads a task's answer and despawns it with its poses.
    fn collect(
        &mut self,
        a: Entity,
        b: Entity,
        task: Entity,
        method: Method,
        time_ms: f64,
    ) -> TaskAnswer {
        // the poses are despawned below: their labels are moved out, not copied
        let mut la = self
            .world
            .entity_mut(a)
            .take::<Labels>()
            .unwrap_or_default();
        let mut lb = self
            .world
            .entity_mut(b)
            .take::<Labels>()
            .unwrap_or_default();
        let plan = self.world.entity_mut(task).take::<MotionPlan>();
        let (shared, sel, order) = self
            .world
            .entity_mut(task)
            .take::<(SharedGrasps, SelectedGrasp, GraspOrder)>()
            .unwrap_or_default();
        for e in [a, b, task] {
            self.world.despawn(e);
        }
        let ids = |l: &Labels| {
            (0..l.feasible.len())
                .filter(|&i| l.feasible[i])
                .map(|i| i as u32)
                .collect()
        };
        let configs = if method.predicts() {
            sel.id
                .zip(sel.init_q.clone().zip(sel.goal_q.clone()))
                .into_iter()
                .collect()
        } else {
            shared
                .0
                .iter()
                .filter_map(|&g| Some((g, (la.q[g as usize].take()?, lb.q[g as usize].take()?))))
                .collect()
        };
        TaskAnswer {
            answer: SharedAnswer {
                feasible_init: ids(&la),
                feasible_goal: ids(&lb),
                shared: shared.0,
                configs,
                selected: sel.id,
                selected_shared: sel.shared,
                first: sel.first,
                first_shared: sel.first_shared,
                verified: sel.verified,
                order: order.0,
                time_ms,
            },
            plan,
        }
    }
}

/// One pick-and-place task of a batch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskSpec {
    /// The object's initial pose, world frame.
    pub init: Iso,
    /// The object's goal pose, world frame.
    pub goal: Iso,
    /// How the task picks its grasp.
    pub method: Method,
    /// Seed of the task's random choices.
    pub seed: u64,
}

/// A task's answer, with its motion plan when one was asked for.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskAnswer {
    /// The shared grasps and the pick.
    pub answer: SharedAnswer,
    /// The motion plan, when one was asked for.
    pub plan: Option<MotionPlan>,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The removed-component messages bevy keeps for every despawned query stay bounded over
    /// many queries (they were kept for the life of the session).
    #[test]
    fn removed_component_messages_do_not_pile_up() {
        let p = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/bottle_57.ron");
        let l = crate::LoadedScenario::load(p.as_ref()).expect("bundled scenario");
        let mut s = crate::Setup::build(&l, &Default::default())
            .and_then(|s| s.shared_search())
            .expect("the scenario builds");
        // without the pool of idle queries, as a host may run the systems, every query is
        // despawned once answered
        s.world
            .remove_resource::<crate::resources::QueryPool>()
            .expect("the plugin inserts the pool");
        // upright bottles over the paper's workspace
        let poses: Vec<Iso> = (0..8)
            .map(|k| {
                let k = k as f64;
                crate::iso_from_xyz_rpy([-0.4 + 0.1 * k, 0.15 + 0.05 * k, 0.0], [0.0, 0.0, 0.8 * k])
            })
            .collect();
        let kept = |s: &SharedSearch| -> usize {
            s.world
                .removed_components()
                .iter()
                .map(|(_, m)| m.len())
                .sum()
        };
        let mut after = Vec::new();
        for i in 0..24 {
            s.query(&poses[i % 8], &poses[(i + 3) % 8], Method::A, i as u64)
                .expect("a query answers");
            after.push(kept(&s));
        }
        // each query despawns 2 x 57 queries of about seven components: bevy's double buffer
        // holds the last two runs' messages at most
        let one_run = 2 * 57 * 7;
        assert!(after.iter().all(|&k| k <= 3 * one_run), "{after:?}");
        assert!(after[23] <= after[3] + one_run, "{after:?}");
    }
}
