//! A host program embeds our systems in its own World and Schedule, next to a system of its own,
//! and gets the same answers as a direct, ECS-free computation.

mod common;

use bevy_ecs::prelude::*;
use sharedgrasp::{
    CollisionQuery, CollisionScene, Feasibility, IkSolutions, Kinematics, LoadedScenario, ObjectAt,
    RobotState, Scratch, Setup, SharedGraspPlugin, SharedGraspSystems, WorldGrasp,
    iso_from_xyz_rpy, spawn_grasps,
};

/// The host's own state: how far its conveyor has moved.
#[derive(Resource, Default)]
struct Conveyor {
    ticks: u32,
}

/// The host's own system: slides every target 2 cm along x each tick and asks again.
fn move_targets(mut conveyor: ResMut<Conveyor>, mut q: Query<(&mut WorldGrasp, &mut Feasibility)>) {
    conveyor.ticks += 1;
    for (mut g, mut f) in &mut q {
        g.tcp.translation.vector.x += 0.02;
        *f = Feasibility::Pending;
    }
}

fn load() -> (LoadedScenario, Kinematics, CollisionScene) {
    let loaded = LoadedScenario::load(&common::repo().join("scenarios/quickstart.ron")).unwrap();
    let (kin, scene) = Setup::build(&loaded, &Default::default())
        .unwrap()
        .ecs_resources();
    (loaded, kin, scene)
}

/// The same question answered without the ECS.
fn direct(kin: &Kinematics, scene: &CollisionScene, g: &WorldGrasp) -> (bool, Vec<f64>) {
    if scene
        .world
        .check_gripper_at(&g.tcp, g.jaw, None, 0.0)
        .is_some()
    {
        return (false, vec![]);
    }
    let flange = g.tcp
        * scene
            .world
            .gripper
            .as_ref()
            .unwrap()
            .tcp_in_flange()
            .inverse();
    let sols = kin
        .solver
        .solve(&scene.world.chain, &flange, &kin.seed_config);
    let mut s = Scratch::default();
    for q in sols {
        if scene
            .world
            .check_with(&CollisionQuery::robot(&q, g.jaw), &mut s)
            .is_none()
        {
            return (true, q);
        }
    }
    (false, vec![])
}

#[test]
fn host_world_with_its_own_system_gets_standalone_answers() {
    let (_, kin, scene) = load();
    let mut world = World::new();
    let mut schedule = Schedule::default();
    world.insert_resource(Conveyor::default());
    SharedGraspPlugin {
        kinematics: kin,
        scene,
    }
    .install(&mut world, &mut schedule);
    schedule.add_systems(move_targets.before(SharedGraspSystems::Screen));

    let starts: Vec<_> = (0..12)
        .map(|i| {
            let x = -0.4 + 0.05 * i as f64;
            WorldGrasp {
                tcp: iso_from_xyz_rpy(
                    [x, 0.3 + 0.02 * i as f64, 0.1],
                    [std::f64::consts::PI, 0.0, 0.3 * i as f64],
                ),
                jaw: 0.05,
            }
        })
        .collect();
    let entities: Vec<Entity> = starts
        .iter()
        .map(|g| {
            world
                .spawn((
                    g.clone(),
                    ObjectAt(None),
                    IkSolutions::default(),
                    RobotState::default(),
                    Feasibility::Pending,
                ))
                .id()
        })
        .collect();
    for _ in 0..5 {
        schedule.run(&mut world);
    }
    assert_eq!(world.resource::<Conveyor>().ticks, 5);

    let (_, kin, scene) = load();
    let mut feasible = 0;
    for (e, start) in entities.iter().zip(&starts) {
        let g = world.get::<WorldGrasp>(*e).unwrap();
        assert!((g.tcp.translation.vector.x - start.tcp.translation.vector.x - 0.10).abs() < 1e-12);
        let (ok, q) = direct(&kin, &scene, g);
        let f = world.get::<Feasibility>(*e).unwrap();
        assert_eq!(
            f.is_feasible(),
            ok,
            "verdict for {:?}: {f:?}",
            g.tcp.translation
        );
        if ok {
            feasible += 1;
            assert_eq!(world.get::<RobotState>(*e).unwrap().q, q);
        }
    }
    assert!(
        feasible >= 4,
        "the test exercises feasible targets ({feasible})"
    );
}

#[test]
fn one_thread_and_two_threads_agree() {
    let run = |threads: usize| {
        common::on_threads(threads, || {
            let (loaded, _, _) = load();
            sharedgrasp::run_scenario(&loaded, &Default::default(), None)
                .unwrap()
                .targets
        })
    };
    assert_eq!(run(1), run(2));
}

/// The host's conveyor for object poses: slides the goal pose 3 cm along y each tick.
fn move_goal(mut q: Query<(&mut sharedgrasp::ObjectPose, &Goal)>) {
    for (mut p, _) in &mut q {
        p.0.translation.vector.y += 0.03;
    }
}

#[derive(Component)]
struct Goal;

#[test]
fn host_moves_an_object_each_tick_and_gets_fresh_shared_grasps() {
    use sharedgrasp::{Method, ObjectPose, PickPlaceTask, SelectedGrasp, SharedGrasps};
    let loaded = LoadedScenario::load(&common::repo().join("scenarios/bottle_57.ron")).unwrap();
    let setup = Setup::build(&loaded, &Default::default()).unwrap();
    let grasps = setup.grasps().unwrap().clone();
    let (kin, scene) = setup.ecs_resources();

    let mut world = World::new();
    let mut schedule = Schedule::default();
    SharedGraspPlugin {
        kinematics: kin,
        scene,
    }
    .install(&mut world, &mut schedule);
    schedule.add_systems(move_goal.before(SharedGraspSystems::Spawn));
    spawn_grasps(&mut world, &grasps);
    let init_pose = iso_from_xyz_rpy([0.25, 0.3, 0.0], [0.0, 0.0, 0.4]);
    let goal_start = iso_from_xyz_rpy([-0.2, 0.15, 0.0], [0.0, 0.0, 2.0]);
    let init = world.spawn(ObjectPose(init_pose)).id();
    let goal = world.spawn((ObjectPose(goal_start), Goal)).id();
    let task = world
        .spawn((
            PickPlaceTask {
                init,
                goal,
                method: Method::A,
                seed: 3,
            },
            SharedGrasps::default(),
            SelectedGrasp::default(),
        ))
        .id();
    let mut seen = Vec::new();
    for _ in 0..6 {
        schedule.run(&mut world);
        seen.push(world.get::<SharedGrasps>(task).unwrap().0.clone());
    }
    // the goal moved 6 x 3 cm; the answer is that of a fresh search at the final poses
    let final_goal = world.get::<ObjectPose>(goal).unwrap().0;
    assert!((final_goal.translation.vector.y - 0.15 - 0.18).abs() < 1e-12);
    let mut fresh = Setup::build(&loaded, &Default::default())
        .unwrap()
        .shared_search()
        .unwrap();
    let want = fresh.query(&init_pose, &final_goal, Method::A, 3).unwrap();
    assert_eq!(seen.last().unwrap(), &want.shared);
    assert_eq!(world.get::<SelectedGrasp>(task).unwrap().id, want.selected);
    // the answers changed as the object moved, so they were recomputed
    assert!(seen.windows(2).any(|w| w[0] != w[1]), "{seen:?}");
    // no query is left unanswered, and the first tick's queries (both poses) served every
    // later tick's (the moved goal alone): idle in the pool, none spawned beyond them
    let left: Vec<_> = (world.query::<(&sharedgrasp::QueryOf, &sharedgrasp::Feasibility)>())
        .iter(&world)
        .map(|(_, f)| *f)
        .collect();
    assert_eq!(left.len(), 2 * grasps.grasps.len());
    assert!(left.iter().all(|f| *f == sharedgrasp::Feasibility::Idle));
    assert_eq!(world.resource::<sharedgrasp::QueryPool>().len(), left.len());
}

/// A host's world with our plugin and `scenarios/bottle_57.ron`'s grasps, the object at an
/// initial and a goal pose, and a method-A task (seed 3) between them: the world, its schedule,
/// the setup, the grasp count, and the task and goal entities.
struct HostTask {
    world: World,
    schedule: Schedule,
    setup: Setup,
    grasps: usize,
    task: Entity,
    goal: Entity,
}

/// The initial pose of [`host_task`]'s object.
fn host_init() -> sharedgrasp::Iso {
    iso_from_xyz_rpy([0.25, 0.3, 0.0], [0.0, 0.0, 0.4])
}

fn host_task(goal: sharedgrasp::Iso) -> HostTask {
    use sharedgrasp::{Method, ObjectPose, PickPlaceTask, SelectedGrasp, SharedGrasps};
    let loaded = LoadedScenario::load(&common::repo().join("scenarios/bottle_57.ron")).unwrap();
    let setup = Setup::build(&loaded, &Default::default()).unwrap();
    let grasps = setup.grasps().unwrap().clone();
    let (kinematics, scene) = setup.ecs_resources();
    let (mut world, mut schedule) = (World::new(), Schedule::default());
    SharedGraspPlugin { kinematics, scene }.install(&mut world, &mut schedule);
    spawn_grasps(&mut world, &grasps);
    let init = world.spawn(ObjectPose(host_init())).id();
    let goal = world.spawn(ObjectPose(goal)).id();
    let (method, seed) = (Method::A, 3);
    let task = PickPlaceTask {
        init,
        goal,
        method,
        seed,
    };
    let task = (world.spawn((task, SharedGrasps::default(), SelectedGrasp::default()))).id();
    HostTask {
        world,
        schedule,
        setup,
        grasps: grasps.grasps.len(),
        task,
        goal,
    }
}

impl HostTask {
    /// The shared grasps a fresh session finds between the initial pose and `goal`.
    fn fresh_answer(&self, goal: &sharedgrasp::Iso) -> Vec<u32> {
        let mut search = self.setup.shared_search().unwrap();
        let want = search.query(&host_init(), goal, sharedgrasp::Method::A, 3);
        want.unwrap().shared
    }

    /// The task's shared grasps.
    fn answer(&self) -> &[u32] {
        &self
            .world
            .get::<sharedgrasp::SharedGrasps>(self.task)
            .unwrap()
            .0
    }
}

#[test]
fn without_the_pool_every_query_is_despawned() {
    let goal = iso_from_xyz_rpy([-0.2, 0.15, 0.0], [0.0, 0.0, 2.0]);
    let mut host = host_task(goal);
    host.world.remove_resource::<sharedgrasp::QueryPool>();
    host.schedule.run(&mut host.world);
    let left = (host.world.query::<&sharedgrasp::QueryOf>())
        .iter(&host.world)
        .count();
    assert_eq!(left, 0);
    // the same answer as a session's, which pools its queries
    assert_eq!(host.answer(), host.fresh_answer(&goal));
}

#[test]
fn pooled_queries_the_host_despawned_are_passed_over() {
    use sharedgrasp::{ObjectPose, QueryOf};
    let (b0, b1) = (
        iso_from_xyz_rpy([-0.2, 0.15, 0.0], [0.0, 0.0, 2.0]),
        iso_from_xyz_rpy([-0.1, 0.35, 0.0], [0.0, 0.0, 1.1]),
    );
    let mut host = host_task(b0);
    host.schedule.run(&mut host.world);
    // the host clears out every query entity, idle ones included, and moves the goal
    let world = &mut host.world;
    let queries: Vec<Entity> = (world.query_filtered::<Entity, With<QueryOf>>())
        .iter(world)
        .collect();
    assert_eq!(queries.len(), 2 * host.grasps);
    for q in queries {
        world.despawn(q);
    }
    world.get_mut::<ObjectPose>(host.goal).unwrap().0 = b1;
    host.schedule.run(&mut host.world);
    // the goal's queries were spawned afresh, and answer as a fresh session does
    assert_eq!(host.answer(), host.fresh_answer(&b1));
    let pool = host.world.resource::<sharedgrasp::QueryPool>().len();
    assert_eq!(pool, host.grasps);
}

#[test]
fn pose_requests_become_labelled_object_poses() {
    use sharedgrasp::{
        Labels, ObjectPose, OnTable, PlacementOptions, PoseRequest, SampleMethod, TablePlacements,
        Workspace, kept_placements, placements, sample_poses,
    };
    let loaded = LoadedScenario::load(&common::repo().join("scenarios/quickstart.ron")).unwrap();
    let setup = Setup::build(&loaded, &Default::default()).unwrap();
    let object = setup.object().unwrap();
    let (list, rep) = placements(
        object,
        &PlacementOptions {
            merge_rolls: true,
            ..Default::default()
        },
        &Default::default(),
    );
    let kept = kept_placements(list, &rep);
    let grasps = setup.grasps().unwrap();
    let (kin, scene) = setup.ecs_resources();

    let mut world = World::new();
    let mut schedule = Schedule::default();
    SharedGraspPlugin {
        kinematics: kin,
        scene,
    }
    .install(&mut world, &mut schedule);
    world.insert_resource(TablePlacements {
        placements: kept.clone(),
        workspace: Workspace::default(),
        method: SampleMethod::Uniform,
    });
    spawn_grasps(&mut world, grasps);
    world.spawn(PoseRequest { count: 40, seed: 9 });
    schedule.run(&mut world);
    let mut got: Vec<(f64, f64, usize)> = world
        .query::<(&ObjectPose, &OnTable, &Labels)>()
        .iter(&world)
        .map(|(_, t, l)| {
            assert_eq!(l.feasible.len(), grasps.len());
            (t.0.x, t.0.y, t.0.placement)
        })
        .collect();
    got.sort_by(|a, b| a.partial_cmp(b).unwrap());
    // the same draw, filtered by hand: the post in the quickstart scene removes the poses it covers
    let post = (-0.35f64, 0.45f64);
    let mut want: Vec<(f64, f64, usize)> = sample_poses(
        kept.len(),
        &Workspace::default(),
        40,
        SampleMethod::Uniform,
        9,
    )
    .into_iter()
    .map(|t| (t.x, t.y, t.placement))
    .collect();
    want.sort_by(|a, b| a.partial_cmp(b).unwrap());
    assert!(
        got.len() <= want.len() && got.len() >= want.len() - 5,
        "{} of {}",
        got.len(),
        want.len()
    );
    for g in &got {
        assert!(want.contains(g));
    }
    for w in want.iter().filter(|w| !got.contains(w)) {
        let d = ((w.0 - post.0).powi(2) + (w.1 - post.1).powi(2)).sqrt();
        assert!(
            d < 0.2,
            "pose at ({}, {}) was dropped far from the post",
            w.0,
            w.1
        );
    }
    assert_eq!(world.query::<&PoseRequest>().iter(&world).count(), 0);
}

#[test]
fn energies_are_scored_in_one_batch_and_rescored_when_a_pose_moves() {
    use sharedgrasp::{
        Encoding, EnergyModelResource, EnergyScorer, Mlp, ObjectPose, OnTable, PoseEnergies,
        TablePose, Thresholds,
    };
    let loaded = LoadedScenario::load(&common::repo().join("scenarios/bottle_57.ron")).unwrap();
    let setup = Setup::build(&loaded, &Default::default()).unwrap();
    let gripper = setup.gripper.clone();
    let grasps = setup.grasps().unwrap().clone();
    let enc = Encoding::pose(3, gripper.params.jaw_max);
    let scorer = EnergyScorer::new(Mlp::random(&[enc.row_len(), 32, 1], 5), enc, &grasps).unwrap();
    let (kin, scene) = Setup::build(&loaded, &Default::default())
        .unwrap()
        .ecs_resources();
    let mut world = World::new();
    let mut schedule = Schedule::default();
    SharedGraspPlugin {
        kinematics: kin,
        scene,
    }
    .install(&mut world, &mut schedule);
    world.insert_resource(EnergyModelResource {
        scorer: scorer.clone(),
        thresholds: Thresholds { h_f: 0.0, h_s: 0.0 },
    });
    let poses: Vec<_> = (0..5)
        .map(|k| {
            let t = TablePose {
                placement: k % 3,
                x: -0.3 + 0.15 * k as f64,
                y: 0.4,
                yaw: 0.5 * k as f64,
            };
            let pose = iso_from_xyz_rpy([t.x, t.y, 0.0], [0.0, 0.0, t.yaw]);
            world.spawn((ObjectPose(pose), OnTable(t))).id()
        })
        .collect();
    schedule.run(&mut world);
    for &e in &poses {
        let (p, t) = (
            world.get::<ObjectPose>(e).unwrap().0,
            world.get::<OnTable>(e).unwrap().0,
        );
        let got = &world.get::<PoseEnergies>(e).unwrap().0;
        let want = scorer.energies(&[(p, t.placement)]);
        assert_eq!(got.len(), grasps.len());
        for (a, b) in got.iter().zip(&want) {
            assert!((a - b).abs() < 1e-5, "batched {a} vs alone {b}");
        }
    }
    // the host moves one object: only its energies change
    let before: Vec<Vec<f32>> = poses
        .iter()
        .map(|&e| world.get::<PoseEnergies>(e).unwrap().0.clone())
        .collect();
    world
        .get_mut::<ObjectPose>(poses[2])
        .unwrap()
        .0
        .translation
        .vector
        .y += 0.1;
    schedule.run(&mut world);
    for (k, &e) in poses.iter().enumerate() {
        let now = &world.get::<PoseEnergies>(e).unwrap().0;
        assert_eq!(now != &before[k], k == 2, "pose {k}");
    }
}
