//! Motion planning on the quickstart scene: RRT-Connect around the post, whole pick-and-place
//! plans for the bottle checked densely, and the clean failures.

mod common;

use std::sync::OnceLock;

use sharedgrasp::{
    Blocked, CollisionWorld, Grasp, GripperAction, IkSolver, Iso, JointLimits, JointPath,
    LoadedScenario, Method, PackageMap, PickPlacePlan, PickPlaceRequest, PlanError, Planner,
    PlanningOptions, Segment, SegmentKind, Setup, Trajectory, Validity, distance_to_polyline,
    iso_from_xyz_rpy, plan_pick_place, rrt_connect, segments,
};

/// A shared grasp of a pose pair with its configurations at both poses.
struct SharedGrasp {
    grasp: Grasp,
    q_init: Vec<f64>,
    q_goal: Vec<f64>,
}

/// A pose pair of the bottle and its shared grasps.
struct Task {
    init: Iso,
    goal: Iso,
    shared: Vec<SharedGrasp>,
}

struct Fixture {
    world: CollisionWorld,
    ik: IkSolver,
    start: Vec<f64>,
    tasks: Vec<Task>,
}

/// The quickstart scene, and upright bottle pose pairs with their shared grasps (method A).
fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let l = LoadedScenario::load(&common::repo().join("scenarios/quickstart.ron")).unwrap();
        let setup = Setup::build(&l, &PackageMap::default()).unwrap();
        let grasps = setup.grasps().unwrap().clone();
        let mut search = setup.shared_search_with(&grasps);
        let upright = |x: f64, y: f64, yaw: f64| iso_from_xyz_rpy([x, y, 0.0], [0.0, 0.0, yaw]);
        let pairs = [
            (upright(0.25, 0.35, 0.3), upright(-0.2, 0.3, 1.2)),
            (upright(0.1, 0.5, 2.0), upright(0.35, 0.2, -0.7)),
            (upright(-0.1, 0.25, 0.0), upright(0.2, 0.55, 2.5)),
        ];
        let tasks = pairs
            .into_iter()
            .map(|(init, goal)| {
                let a = search.query(&init, &goal, Method::A, 0).unwrap();
                let shared = a
                    .configs
                    .into_iter()
                    .map(|(g, (q_init, q_goal))| SharedGrasp {
                        grasp: grasps.grasps[g as usize].clone(),
                        q_init,
                        q_goal,
                    })
                    .collect();
                Task { init, goal, shared }
            })
            .collect();
        Fixture {
            ik: setup.solver.clone(),
            start: setup.seed_config.clone(),
            world: setup.world,
            tasks,
        }
    })
}

fn planner<'a>(f: &'a Fixture, opts: &'a PlanningOptions) -> Planner<'a> {
    Planner {
        world: &f.world,
        ik: &f.ik,
        opts,
        margin: 0.0,
    }
}

/// The request to move `task`'s object with its shared grasp `s`, from the start configuration.
fn request<'a>(f: &'a Fixture, task: &Task, s: &'a SharedGrasp, seed: u64) -> PickPlaceRequest<'a> {
    PickPlaceRequest {
        start: &f.start,
        object_init: task.init,
        object_goal: task.goal,
        grasp: &s.grasp,
        grasp_q_init: Some(&s.q_init),
        grasp_q_goal: Some(&s.q_goal),
        seed,
    }
}

/// The first shared grasp of `task` that plans, trying at most `opts.max_attempts`.
fn plan_task(f: &Fixture, opts: &PlanningOptions, task: &Task, seed: u64) -> Option<PickPlacePlan> {
    (task.shared.iter().take(opts.max_attempts))
        .find_map(|s| plan_pick_place(&planner(f, opts), &request(f, task, s, seed)).ok())
}

/// The segments whose time window overlaps `[t0, t1]`.
fn segments_at(plan: &PickPlacePlan, t0: f64, t1: f64) -> Vec<&Segment> {
    plan.segments
        .iter()
        .filter(|s| s.t_start <= t1 + 1e-12 && t0 <= s.t_end + 1e-12)
        .collect()
}

fn max_step(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn segment(plan: &PickPlacePlan, kind: SegmentKind) -> &Segment {
    plan.segments.iter().find(|s| s.kind == kind).unwrap()
}

/// Everything a returned plan promises. Its points must be 1 ms apart (`sample_period` 0.001):
/// the limits are checked on that resampling.
fn check_plan(f: &Fixture, opts: &PlanningOptions, plan: &PickPlacePlan) {
    let t: &Trajectory = &plan.trajectory;
    let chain = &f.world.chain;
    assert_eq!(t.joint_names, chain.joint_names());
    assert_eq!(
        t.points[0].positions, f.start,
        "starts at the start configuration"
    );
    let kinds: Vec<SegmentKind> = plan.segments.iter().map(|s| s.kind).collect();
    assert_eq!(
        kinds,
        [
            SegmentKind::ToPreGrasp,
            SegmentKind::Approach,
            SegmentKind::Grasp,
            SegmentKind::Lift,
            SegmentKind::Transfer,
            SegmentKind::Lower,
            SegmentKind::Release,
            SegmentKind::Retreat,
        ]
    );
    let retreat = plan.segments.last().unwrap().path.last().unwrap();
    assert_eq!(t.last_q(), retreat.as_slice(), "ends at the retreat");
    for w in plan.segments.windows(2) {
        assert_eq!(w[0].path.last(), w[1].path.first(), "segments join");
        assert_eq!(w[0].t_end, w[1].t_start);
    }
    // the Cartesian segments: straight, as long as the options say (or shortened as they
    // allow), no joint jump above the bound, the TCP on its line
    for s in &plan.segments {
        let full = match s.kind {
            SegmentKind::Approach | SegmentKind::Retreat => opts.approach_distance,
            SegmentKind::Lift | SegmentKind::Lower => opts.depart_distance,
            _ => continue,
        };
        let a = f.world.tcp_pose(&s.path[0]).translation.vector;
        let b = f.world.tcp_pose(s.path.last().unwrap()).translation.vector;
        let moved = (a - b).norm();
        assert!(
            opts.line_lengths(full).any(|l| (moved - l).abs() < 1e-6),
            "{:?} of {moved} m",
            s.kind
        );
        for w in s.path.windows(2) {
            assert!(max_step(&w[0], &w[1]) <= opts.max_joint_jump);
        }
    }
    check_limits(f, opts, plan);
    check_deviation(opts, plan);
    check_gripper(plan);
    // collision-free at 5x the planning resolution, in the scenes of the segments it is in, by
    // the exact check (the reference: never the sphere pre-pass)
    for w in t.points.windows(2) {
        let segs = segments_at(plan, w[0].t, w[1].t);
        assert!(!segs.is_empty(), "every stretch lies in a segment");
        if w[0].positions == w[1].positions {
            continue;
        }
        for s in segs {
            for setting in &s.settings {
                let mut check = setting.exact_validity(&f.world, 0.0);
                assert!(!check.has_spheres());
                let (a, b) = (&w[0].positions, &w[1].positions);
                assert!(check.blocked(a).is_none() && check.blocked(b).is_none());
                let blocked = check.edge_blocked(a, b, opts.resolution / 5.0);
                assert!(blocked.is_none(), "{:?}: {blocked:?}", s.kind);
            }
        }
    }
}

/// On the 1 ms points: inside the joint limits, velocity and acceleration within their limits,
/// velocity continuous (it changes by at most the acceleration limit over each millisecond) and
/// the positions moving as the velocities say.
fn check_limits(f: &Fixture, opts: &PlanningOptions, plan: &PickPlacePlan) {
    let chain = &f.world.chain;
    let JointLimits {
        velocity: v,
        acceleration: a,
    } = opts.joint_limits(chain.dof()).unwrap();
    let t = &plan.trajectory;
    for p in &t.points {
        assert!(chain.within_limits(&p.positions), "inside the joint limits");
        for j in 0..chain.dof() {
            assert!(
                p.velocities[j].abs() <= v[j] * (1.0 + 1e-9),
                "velocity at {}",
                p.t
            );
            assert!(
                p.accelerations[j].abs() <= a[j] * (1.0 + 1e-9),
                "acceleration at {}",
                p.t
            );
        }
    }
    for w in t.points.windows(2) {
        let dt = w[1].t - w[0].t;
        assert!(dt > 0.0 && dt <= 0.001 + 1e-12, "1 ms points");
        for (j, aj) in a.iter().enumerate() {
            let dv = w[1].velocities[j] - w[0].velocities[j];
            assert!(
                dv.abs() <= aj * dt * (1.0 + 1e-6) + 1e-9,
                "velocity jumps at {}",
                w[0].t
            );
            let mean = 0.5 * (w[0].velocities[j] + w[1].velocities[j]);
            let dq = w[1].positions[j] - w[0].positions[j];
            assert!(
                (dq - mean * dt).abs() <= aj * dt * dt,
                "positions follow velocities"
            );
        }
    }
}

/// Every point lies within `blend_deviation` of the planned waypoints' polyline.
fn check_deviation(opts: &PlanningOptions, plan: &PickPlacePlan) {
    let mut waypoints: Vec<Vec<f64>> = Vec::new();
    for s in &plan.segments {
        waypoints.extend(
            s.path
                .iter()
                .skip(usize::from(!waypoints.is_empty()))
                .cloned(),
        );
    }
    let mut cut = 0.0f64;
    for p in &plan.trajectory.points {
        let d = distance_to_polyline(&p.positions, &waypoints);
        assert!(
            d <= opts.blend_deviation + 1e-9,
            "{d} rad off the path at {}",
            p.t
        );
        cut = cut.max(d);
    }
    assert!(cut > 1e-4, "the corners are blended");
}

/// The events agree with the segments: the jaw opens at the start, closes at the grasp, the
/// object is attached once it has closed, detached and let go at the release; and every point's
/// opening agrees with them.
fn check_gripper(plan: &PickPlacePlan) {
    let t = &plan.trajectory;
    let (grasp, release) = (
        segment(plan, SegmentKind::Grasp),
        segment(plan, SegmentKind::Release),
    );
    let open = plan.segments[0].settings[0].jaw;
    let width = grasp.settings.last().unwrap().jaw;
    let reopen = segment(plan, SegmentKind::Retreat).settings[0].jaw;
    let events: Vec<(f64, GripperAction, f64)> =
        t.events.iter().map(|e| (e.t, e.action, e.width)).collect();
    assert_eq!(
        events,
        [
            (0.0, GripperAction::Open, open),
            (grasp.t_start, GripperAction::Close, width),
            (grasp.t_end, GripperAction::Attach, width),
            (release.t_start, GripperAction::Detach, width),
            (release.t_start, GripperAction::Open, reopen),
        ]
    );
    assert!(width < open && width < reopen);
    for p in &t.points {
        let expected = if p.t <= grasp.t_start {
            Some(open)
        } else if p.t >= grasp.t_end && p.t <= release.t_start {
            Some(width)
        } else if p.t >= release.t_end {
            Some(reopen)
        } else {
            None
        };
        match expected {
            Some(w) => assert!((p.gripper - w).abs() < 1e-12, "gripper at {}", p.t),
            // moving between the two openings, the arm still
            None => {
                let (lo, hi) = if p.t < release.t_start {
                    (width, open)
                } else {
                    (width, reopen)
                };
                assert!(p.gripper >= lo - 1e-12 && p.gripper <= hi + 1e-12);
                assert!(p.velocities.iter().all(|v| *v == 0.0));
            }
        }
    }
}

/// The default options with the trajectory sampled every millisecond.
fn fine() -> PlanningOptions {
    PlanningOptions {
        sample_period: 0.001,
        ..Default::default()
    }
}

#[test]
fn pick_and_place_plans_are_dense_checked_and_within_limits() {
    let f = fixture();
    let opts = fine();
    let mut planned = 0;
    for task in &f.tasks {
        assert!(!task.shared.is_empty(), "the pose pair has shared grasps");
        if let Some(plan) = plan_task(f, &opts, task, 3) {
            check_plan(f, &opts, &plan);
            planned += 1;
        }
    }
    assert_eq!(
        planned,
        f.tasks.len(),
        "every task plans within 50 attempts"
    );
}

#[test]
fn plans_with_and_without_the_sphere_prepass_are_the_same_and_exact_verified() {
    let f = fixture();
    assert!(f.world.sphere_prepass(), "on by default");
    let mut off = f.world.clone();
    off.set_sphere_prepass(false);
    // where the exact check decides what the spheres do not clear, the same plans; where the
    // spheres decide the searches (the default), other paths, as dense-checked
    let deciding = fine();
    assert!(deciding.spheres_decide);
    let opts = PlanningOptions {
        spheres_decide: false,
        ..fine()
    };
    let without = Planner {
        world: &off,
        ..planner(f, &opts)
    };
    let (mut with_count, mut without_count, mut decided_count) = (0, 0, 0);
    for task in &f.tasks {
        for s in task.shared.iter().take(4) {
            for seed in [3, 8] {
                let req = request(f, task, s, seed);
                let with = plan_pick_place(&planner(f, &opts), &req);
                let plain = plan_pick_place(&without, &req);
                if let Ok(plan) = &with {
                    check_plan(f, &opts, plan);
                    with_count += 1;
                }
                without_count += plain.is_ok() as usize;
                assert_eq!(with, plain, "seed {seed}");
                if let Ok(plan) = plan_pick_place(&planner(f, &deciding), &req) {
                    check_plan(f, &deciding, &plan);
                    decided_count += 1;
                }
            }
        }
    }
    eprintln!(
        "{with_count} of the requests plan with the pre-pass, {without_count} without, \
         {decided_count} with the spheres deciding"
    );
    assert!(with_count >= 12, "{with_count} plans");
    assert!(decided_count >= 12, "{decided_count} plans");
}

#[test]
fn grasp_configurations_are_found_by_ik_when_not_given() {
    let f = fixture();
    let opts = fine();
    let task = &f.tasks[0];
    let plan = task
        .shared
        .iter()
        .find_map(|s| {
            plan_pick_place(
                &planner(f, &opts),
                &PickPlaceRequest {
                    grasp_q_init: None,
                    grasp_q_goal: None,
                    ..request(f, task, s, 5)
                },
            )
            .ok()
        })
        .expect("a shared grasp plans with IK of its own");
    check_plan(f, &opts, &plan);
}

#[test]
fn same_seed_same_plan() {
    let f = fixture();
    let opts = PlanningOptions::default();
    let a = plan_task(f, &opts, &f.tasks[1], 11).unwrap();
    let b = plan_task(f, &opts, &f.tasks[1], 11).unwrap();
    assert_eq!(a.trajectory, b.trajectory);
}

#[test]
fn goal_inside_the_post_fails_with_a_reason() {
    let f = fixture();
    let opts = PlanningOptions::default();
    let task = &f.tasks[0];
    let s = &task.shared[0];
    let e = plan_pick_place(
        &planner(f, &opts),
        &PickPlaceRequest {
            object_goal: iso_from_xyz_rpy([-0.35, 0.45, 0.0], [0.0; 3]),
            grasp_q_goal: None,
            ..request(f, task, s, 0)
        },
    )
    .unwrap_err();
    assert_eq!(
        e,
        PlanError::GoalOccupied {
            obstacle: "post".into()
        }
    );
    assert!(e.to_string().contains("post"), "{e}");
}

/// Configurations with the TCP pointing down on either side of the post (0.5 m from the base,
/// 0.15 m above the table, 0.4 rad either side of the post's bearing), where the straight
/// joint-space edge between them is blocked.
#[test]
fn the_continuous_final_check_finds_what_samples_miss_and_certifies_only_free_edges() {
    use sharedgrasp::{Blocked, CollisionQuery};
    let f = fixture();
    let mut rng = common::rng(9);
    let mut free = Vec::new();
    while free.len() < 240 {
        let q = common::random_q(&f.world.chain, &mut rng);
        if f.world.check(&CollisionQuery::robot(&q, 0.104)).is_none() {
            free.push(q);
        }
    }
    let mut v = Validity::new(&f.world, &CollisionQuery::robot(&f.start, 0.104));
    let (mut missed, mut certified, mut blocked) = (0, 0, 0);
    for pair in free.chunks_exact(2) {
        let (a, b) = (&pair[0], &pair[1]);
        // samples 0.3 rad apart, as a coarse final check would take them
        let sampled = v.edge_blocked(a, b, 0.3);
        let continuous = v.edge_blocked_continuous(a, b, 0.3);
        let truly = blocked_and_confirmed(&f.world, a, b, 0.104);
        match &continuous {
            None => {
                certified += 1;
                assert!(!truly, "certified free, in contact by parry's distance");
            }
            Some(why) => {
                blocked += 1;
                // the reason is a sample's where one is blocked
                if sampled.is_some() {
                    assert_eq!(sampled.as_ref(), Some(why));
                } else {
                    assert!(matches!(
                        why,
                        Blocked::Collision { .. } | Blocked::Uncertified { .. }
                    ));
                }
            }
        }
        missed += (sampled.is_none() && truly) as usize;
    }
    assert!(missed >= 3, "{missed} collisions between samples to find");
    assert!(
        certified >= 10 && blocked >= 10,
        "{certified} certified, {blocked} blocked"
    );
}

fn across_the_post(f: &Fixture) -> (Vec<f64>, Vec<f64>) {
    let tcp_in_flange = f.world.gripper.as_ref().unwrap().tcp_in_flange();
    let mut v = Validity::new(
        &f.world,
        &sharedgrasp::CollisionQuery::robot(&f.start, 0.104),
    );
    let bearing = 0.45f64.atan2(-0.35);
    let mut free = |da: f64| {
        let (x, y) = (0.5 * (bearing + da).cos(), 0.5 * (bearing + da).sin());
        let flange = iso_from_xyz_rpy([x, y, 0.15], [std::f64::consts::PI, 0.0, 0.0])
            * tcp_in_flange.inverse();
        f.ik.solve(&f.world.chain, &flange, &f.start)
            .into_iter()
            .find(|q| v.is_free(q))
            .expect("a free IK solution beside the post")
    };
    let (a, b) = (free(-0.4), free(0.4));
    assert!(
        !v.edge_free(&a, &b, 0.02),
        "the straight edge hits the post"
    );
    (a, b)
}

fn check_path(v: &mut Validity, path: &JointPath, a: &[f64], b: &[f64], resolution: f64) {
    assert_eq!(path[0], a);
    assert_eq!(path.last().unwrap(), b);
    for w in path.windows(2) {
        assert!(v.edge_blocked(&w[0], &w[1], resolution).is_none());
    }
    for q in path {
        assert!(v.blocked(q).is_none());
    }
}

#[test]
fn rrt_goes_around_the_post_deterministically() {
    let f = fixture();
    let opts = PlanningOptions::default();
    let (a, b) = across_the_post(f);
    let mut v = Validity::new(&f.world, &sharedgrasp::CollisionQuery::robot(&a, 0.104));
    let (path, stats) = rrt_connect(&mut v, &opts, &a, &b, 1).unwrap();
    assert!(stats.iterations > 0 && path.len() > 2);
    // what the query promises: free at the planning resolution (a plan is re-checked finer)
    check_path(&mut v, &path, &a, &b, opts.resolution);
    let (again, _) = rrt_connect(&mut v, &opts, &a, &b, 1).unwrap();
    assert_eq!(path, again, "same seed, same path");
}

#[test]
fn impossible_time_limit_fails_cleanly() {
    let f = fixture();
    let opts = PlanningOptions {
        time_limit: 1e-9,
        ..Default::default()
    };
    let (a, b) = across_the_post(f);
    let mut v = Validity::new(&f.world, &sharedgrasp::CollisionQuery::robot(&a, 0.104));
    let e = rrt_connect(&mut v, &opts, &a, &b, 1).unwrap_err();
    assert!(matches!(e, PlanError::TimeLimit { .. }), "{e}");
    let few = PlanningOptions {
        max_iterations: 1,
        ..Default::default()
    };
    let e = rrt_connect(&mut v, &few, &a, &b, 1).unwrap_err();
    assert_eq!(e, PlanError::IterationLimit { iterations: 1 });
}

#[test]
fn start_in_collision_names_the_pair() {
    let f = fixture();
    let opts = PlanningOptions::default();
    let (_, b) = across_the_post(f);
    // fingertips 5 cm into the table
    let tcp = iso_from_xyz_rpy([0.0, 0.4, -0.05], [std::f64::consts::PI, 0.0, 0.0]);
    let flange = tcp * f.world.gripper.as_ref().unwrap().tcp_in_flange().inverse();
    let bad = f.ik.solve(&f.world.chain, &flange, &f.start).remove(0);
    let mut v = Validity::new(&f.world, &sharedgrasp::CollisionQuery::robot(&bad, 0.104));
    let e = rrt_connect(&mut v, &opts, &bad, &b, 1).unwrap_err();
    let PlanError::StartInvalid(blocked) = &e else {
        panic!("{e}")
    };
    assert!(
        matches!(blocked, Blocked::Collision { b, .. } if b == "table"),
        "{e}"
    );
    assert!(e.to_string().contains("touches 'table'"), "{e}");
    let bad_opts = PlanningOptions {
        step: f64::NAN,
        ..Default::default()
    };
    let e = rrt_connect(&mut v, &bad_opts, &b, &b, 1).unwrap_err();
    assert!(e.to_string().contains("'step'"), "{e}");
}

/// The largest distance any of the shapes' points in `dirs` (their support points) moves between
/// the two queries' placements, metres.
fn largest_displacement(
    world: &CollisionWorld,
    a: &sharedgrasp::CollisionQuery,
    b: &sharedgrasp::CollisionQuery,
) -> f64 {
    use parry3d::math::Vector;
    let mut dirs = Vec::new();
    for x in [-1.0f32, 0.0, 1.0] {
        for y in [-1.0f32, 0.0, 1.0] {
            for z in [-1.0f32, 0.0, 1.0] {
                if (x, y, z) != (0.0, 0.0, 0.0) {
                    dirs.push(Vector::new(x, y, z).normalize());
                }
            }
        }
    }
    let (pa, pb) = (world.placed_elements(a), world.placed_elements(b));
    let mut worst = 0.0f64;
    for ((body, p0, shape), (_, p1, _)) in pa.iter().zip(&pb) {
        // the fixed scene and the object on the table do not move
        if !world.robot_bodies().any(|r| r == *body)
            && world.bodies()[*body].kind != sharedgrasp::BodyKind::HeldObject
        {
            continue;
        }
        let support = shape.0.as_support_map().expect("convex robot shapes");
        for d in &dirs {
            let local = support.local_support_point(*d);
            let moved = p1.transform_point(local) - p0.transform_point(local);
            worst = worst.max(moved.length() as f64);
        }
    }
    worst
}

/// A random edge from `a` to `b`: between two random configurations when `long`, else to within
/// `spread` of `a` on every joint.
fn random_edge(
    chain: &sharedgrasp::Chain,
    rng: &mut rand_chacha::ChaCha8Rng,
    long: bool,
    spread: f64,
    a: &mut [f64],
    b: &mut [f64],
) {
    use rand::Rng;
    chain.random_config(rng, a);
    if long {
        chain.random_config(rng, b);
    } else {
        for (x, y) in b.iter_mut().zip(a.iter()) {
            *x = y + rng.random_range(-spread..spread);
        }
    }
}

#[test]
fn joint_reach_bounds_every_points_displacement() {
    use rand::SeedableRng;
    let f = fixture();
    let chain = &f.world.chain;
    let held = iso_from_xyz_rpy([0.01, -0.02, 0.04], [0.3, -0.2, 0.5]);
    let settings = [
        sharedgrasp::CollisionQuery::robot(&f.start, 0.104),
        sharedgrasp::CollisionQuery {
            held: Some(held),
            ..sharedgrasp::CollisionQuery::robot(&f.start, 0.03)
        },
    ];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
    let (mut a, mut b) = (vec![0.0; chain.dof()], vec![0.0; chain.dof()]);
    for template in settings {
        let v = Validity::new(&f.world, &template);
        assert_eq!(v.reach().len(), chain.dof());
        assert!(
            v.reach().windows(2).all(|w| w[0] >= w[1]),
            "{:?}",
            v.reach()
        );
        let mut tightest = 0.0f64;
        for k in 0..2000 {
            // long edges, and short ones where the first-order bound is tight
            random_edge(chain, &mut rng, k % 2 == 0, 0.05, &mut a, &mut b);
            let moved = largest_displacement(
                &f.world,
                &sharedgrasp::CollisionQuery { q: &a, ..template },
                &sharedgrasp::CollisionQuery { q: &b, ..template },
            );
            let bound = v.sweep(&a, &b);
            assert!(moved <= bound + 1e-5, "moved {moved} m, bound {bound} m");
            tightest = tightest.max(moved / bound);
        }
        // and the bound is not vacuous
        assert!(tightest > 0.3, "largest moved/bound {tightest}");
    }
}

#[test]
fn reach_scaled_edges_move_no_point_farther_per_joint_than_the_shoulder_step() {
    use rand::SeedableRng;
    let f = fixture();
    let chain = &f.world.chain;
    let v = Validity::new(
        &f.world,
        &sharedgrasp::CollisionQuery::robot(&f.start, 0.104),
    );
    let (r, top) = (0.02, v.max_reach());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let (mut a, mut b) = (vec![0.0; chain.dof()], vec![0.0; chain.dof()]);
    for k in 0..500 {
        random_edge(chain, &mut rng, k % 2 == 0, 0.3, &mut a, &mut b);
        let n = v.reach_scaled_segments(&a, &b, r);
        let share = |n: usize| {
            a.iter()
                .zip(&b)
                .zip(v.reach())
                .map(|((x, y), reach)| reach * (x - y).abs() / n as f64)
                .fold(0.0, f64::max)
        };
        // every joint's share of a piece's motion is within the shoulder's step, and one piece
        // fewer would not be
        assert!(share(n) <= r * top * (1.0 + 1e-9), "edge {k}: {n} pieces");
        assert!(
            n == 1 || share(n - 1) > r * top,
            "edge {k}: {n} pieces, too many"
        );
        // never more pieces than the plain joint rule
        assert!(n <= segments(&a, &b, r), "edge {k}");
    }
    // one joint at a time: the shoulder is checked as by the plain rule, the last wrist joint in
    // steps longer by the reach ratio, and no point moves farther in one of them than that
    for j in [0, chain.dof() - 1] {
        let mut b = f.start.clone();
        b[j] += 0.5;
        let n = v.reach_scaled_segments(&f.start, &b, r);
        assert_eq!(
            n,
            (0.5 * v.reach()[j] / (r * top)).ceil() as usize,
            "joint {j}"
        );
        let mut step = f.start.clone();
        step[j] += 0.5 / n as f64;
        let moved = largest_displacement(
            &f.world,
            &sharedgrasp::CollisionQuery::robot(&f.start, 0.104),
            &sharedgrasp::CollisionQuery::robot(&step, 0.104),
        );
        assert!(
            moved <= r * top + 1e-5,
            "joint {j}: a piece moves a point {moved} m"
        );
    }
    let mut wrist = f.start.clone();
    wrist[chain.dof() - 1] += 0.5;
    assert!(v.reach_scaled_segments(&f.start, &wrist, r) * 3 < segments(&f.start, &wrist, r));
}

#[test]
fn swept_edges_meet_their_distance_and_plan_around_the_post() {
    let f = fixture();
    let (a, b) = across_the_post(f);
    let mut v = Validity::new(&f.world, &sharedgrasp::CollisionQuery::robot(&a, 0.104));
    let d = 0.01;
    let n = v.swept_segments(&a, &b, d);
    assert!(v.sweep(&a, &b) / n as f64 <= d);
    assert!(
        !v.edge_free_swept(&a, &b, d),
        "the straight edge hits the post"
    );
    let opts = PlanningOptions {
        cartesian_resolution: Some(d),
        ..Default::default()
    };
    let (path, _) = rrt_connect(&mut v, &opts, &a, &b, 1).unwrap();
    check_path(&mut v, &path, &a, &b, opts.resolution / 5.0);
    let (again, _) = rrt_connect(&mut v, &opts, &a, &b, 1).unwrap();
    assert_eq!(path, again, "same seed, same path");
}

#[test]
fn a_fast_but_continuous_cartesian_step_is_halved_and_a_jump_is_refused() {
    use sharedgrasp::{Load, Setting, cartesian_line};
    let f = fixture();
    let task = &f.tasks[0];
    let g = &task.shared[0];
    let setting = Setting {
        jaw: g.grasp.width,
        load: Load::Resting(task.init),
        grasp_clear: true,
    };
    let up = nalgebra::Vector3::new(0.0, 0.0, 0.07);
    let line = |opts: &PlanningOptions| {
        cartesian_line(
            &mut setting.validity(&f.world, 0.0),
            &f.ik,
            opts,
            &g.q_init,
            &up,
        )
    };
    // every IK solve kept: the steps themselves
    let plain = PlanningOptions {
        reduce_lines: false,
        ..Default::default()
    };
    let path = line(&plain).unwrap();
    assert_eq!(path.len(), 5, "4 steps of 2 cm");
    let widest = path
        .windows(2)
        .map(|w| max_step(&w[0], &w[1]))
        .fold(0.0, f64::max);
    // a bound a third of the widest step: the steps are halved until each piece fits
    let tight = PlanningOptions {
        max_joint_jump: widest / 3.0,
        ..plain.clone()
    };
    let halved = line(&tight).unwrap();
    assert!(halved.len() > path.len(), "{} points", halved.len());
    assert!(
        halved
            .windows(2)
            .all(|w| max_step(&w[0], &w[1]) <= tight.max_joint_jump)
    );
    let end = |p: &JointPath| f.world.tcp_pose(p.last().unwrap()).translation.vector;
    assert!(
        (end(&halved) - end(&path)).norm() < 1e-6,
        "both end 7 cm up"
    );
    // a bound no three halvings can meet is a jump
    let impossible = PlanningOptions {
        max_joint_jump: widest / 20.0,
        ..plain
    };
    assert!(matches!(
        line(&impossible),
        Err(PlanError::JointJump { .. })
    ));
}

#[test]
fn a_reduced_line_keeps_the_tcp_on_it() {
    use sharedgrasp::{Load, Setting, cartesian_line};
    let f = fixture();
    let opts = PlanningOptions::default();
    let up = nalgebra::Vector3::new(0.0, 0.0, 0.07);
    let mut reduced_some = false;
    for task in &f.tasks {
        let g = &task.shared[0];
        let setting = Setting {
            jaw: g.grasp.width,
            load: Load::Resting(task.init),
            grasp_clear: true,
        };
        let mut v = setting.validity(&f.world, 0.0);
        let full = cartesian_line(
            &mut v,
            &f.ik,
            &PlanningOptions {
                reduce_lines: false,
                ..opts.clone()
            },
            &g.q_init,
            &up,
        )
        .unwrap();
        let path = cartesian_line(&mut v, &f.ik, &opts, &g.q_init, &up).unwrap();
        assert_eq!((path.first(), path.last()), (full.first(), full.last()));
        assert!(
            path.iter().all(|q| full.contains(q)),
            "a subset of the solves"
        );
        reduced_some |= path.len() < full.len();
        // the TCP within max_deviation of the line all along every edge, and the edges free
        let start = f.world.tcp_pose(&g.q_init).translation.vector;
        for w in path.windows(2) {
            assert!(
                v.edge_blocked(&w[0], &w[1], opts.verify_resolution)
                    .is_none()
            );
            for k in 0..=200 {
                let t = k as f64 / 200.0;
                let q: Vec<f64> = w[0]
                    .iter()
                    .zip(&w[1])
                    .map(|(a, b)| a + t * (b - a))
                    .collect();
                let p = f.world.tcp_pose(&q).translation.vector - start;
                let along = p.dot(&up) / up.norm();
                let off = (p - up * (along.clamp(0.0, up.norm()) / up.norm())).norm();
                assert!(off <= opts.max_deviation + 1e-4, "{off} m off the line");
            }
        }
    }
    assert!(reduced_some, "some line needs fewer waypoints");
}

/// Random configurations with the robot alone, with the bottle on the table, and holding it.
fn clearance_settings(f: &Fixture) -> Vec<sharedgrasp::CollisionQuery<'_>> {
    use sharedgrasp::CollisionQuery;
    let held = iso_from_xyz_rpy([0.0, 0.0, 0.06], [0.0, 0.0, 0.4]);
    vec![
        CollisionQuery::robot(&f.start, 0.104),
        CollisionQuery {
            object: Some(f.tasks[0].init),
            ..CollisionQuery::robot(&f.start, 0.104)
        },
        CollisionQuery {
            held: Some(held),
            ..CollisionQuery::robot(&f.start, 0.03)
        },
    ]
}

#[test]
fn clearance_is_a_stretch_of_the_edge_free_of_collision() {
    use rand::SeedableRng;
    use sharedgrasp::{CollisionQuery, EdgeRates, Scratch};
    let f = fixture();
    let chain = &f.world.chain;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let (mut a, mut b, mut q) = (vec![0.0; 6], vec![0.0; 6], vec![0.0; 6]);
    let (mut s, mut rates) = (Scratch::default(), EdgeRates::default());
    for template in clearance_settings(f) {
        let reach = f.world.element_reach(template.jaw, template.held.as_ref());
        let (mut measured, mut blocked, mut sum) = (0, 0, 0.0);
        for k in 0..600 {
            random_edge(chain, &mut rng, k % 2 == 0, 0.3, &mut a, &mut b);
            rates.set(&reach, &a, &b);
            let at_a = CollisionQuery { q: &a, ..template };
            let c = f.world.clearance_with(&at_a, &mut s, &rates, 1.0);
            // the clearance walk and the plain check agree on whether `a` is free
            assert_eq!(c.is_none(), f.world.check(&at_a).is_some());
            let Some(c) = c else {
                blocked += 1;
                continue;
            };
            measured += 1;
            sum += c.min(1.0);
            for i in 1..=60 {
                let t = c.min(1.0) * i as f64 / 60.0;
                for ((o, x), y) in q.iter_mut().zip(&a).zip(&b) {
                    *o = x + t * (y - x);
                }
                let hit = f.world.check(&CollisionQuery { q: &q, ..template });
                assert!(
                    hit.is_none(),
                    "clearance {c} of the edge, hit at {t}: {hit:?}"
                );
            }
        }
        assert!(
            measured > 100 && blocked > 10,
            "{measured} free, {blocked} blocked"
        );
        // not vacuous: on average a configuration clears a visible share of a random edge
        assert!(
            sum / measured as f64 > 0.005,
            "mean clearance {}",
            sum / measured as f64
        );
    }
}

#[test]
fn certified_edges_are_free_when_sampled_finely_and_cost_fewer_checks() {
    use sharedgrasp::{CollisionQuery, segments};
    let f = fixture();
    let mut rng = common::rng(5);
    let mut free = Vec::new();
    while free.len() < 120 {
        let q = common::random_q(&f.world.chain, &mut rng);
        if f.world.check(&CollisionQuery::robot(&q, 0.104)).is_none() {
            free.push(q);
        }
    }
    let mut v = Validity::new(&f.world, &CollisionQuery::robot(&f.start, 0.104));
    let (mut certified_checks, mut sampled_checks, mut both_free) = (0, 0, 0);
    let mut unconfirmed = 0;
    for pair in free.chunks_exact(2) {
        let (a, b) = (&pair[0], &pair[1]);
        let n = segments(a, b, 0.02);
        let c0 = v.checks();
        let certified = v.edge_free_certified(a, b, n);
        let c1 = v.checks();
        let sampled = v.edge_free(a, b, 0.02);
        if certified && !v.edge_free(a, b, 0.002) {
            // parry's intersection test can call a pair touching that its distance query puts
            // millimetres apart (seen: a cylinder against the palm, 4.7 mm apart by brute
            // force): a blocked configuration counts only when the distance confirms it
            let confirmed = blocked_and_confirmed(&f.world, a, b, 0.104);
            assert!(!confirmed, "certified free, blocked at 10x the samples");
            unconfirmed += 1;
        }
        if certified && sampled {
            both_free += 1;
            certified_checks += c1 - c0;
            sampled_checks += n - 1;
        }
    }
    assert!(both_free > 10, "{both_free} edges free both ways");
    assert!(
        unconfirmed <= 2,
        "{unconfirmed} blocked edges parry's distance did not confirm"
    );
    assert!(
        2 * certified_checks < sampled_checks,
        "{certified_checks} certified checks against {sampled_checks} samples"
    );
}

#[test]
fn a_pre_grasp_beyond_reach_is_tried_closer() {
    let f = fixture();
    // a pre-grasp 1.2 m back from any grasp of the bottle lies beyond the arm's reach
    let far = PlanningOptions {
        approach_distance: 1.2,
        min_line_fraction: 1.0,
        ..fine()
    };
    let task = &f.tasks[0];
    let e = plan_pick_place(&planner(f, &far), &request(f, task, &task.shared[0], 1)).unwrap_err();
    assert!(e.to_string().contains("approach"), "{e}");
    // halving down to 1/16 of it (7.5 cm) finds a line that plans
    let closer = PlanningOptions {
        min_line_fraction: 1.0 / 16.0,
        ..far
    };
    let plan = plan_task(f, &closer, task, 1).expect("a shorter approach plans");
    check_plan(f, &closer, &plan);
    let approach = plan
        .segments
        .iter()
        .find(|s| s.kind == SegmentKind::Approach)
        .unwrap();
    let tcp = |q: &[f64]| f.world.tcp_pose(q).translation.vector;
    let moved = (tcp(&approach.path[0]) - tcp(approach.path.last().unwrap())).norm();
    assert!(moved < 1.2 - 1e-6, "approach of {moved} m");
}

/// Whether a dense scan of the edge (2,000 configurations) meets a configuration where some pair
/// the world checks is in contact by parry's distance query as well as by its intersection test.
fn blocked_and_confirmed(world: &CollisionWorld, a: &[f64], b: &[f64], jaw: f64) -> bool {
    use sharedgrasp::CollisionQuery;
    (0..=2_000).any(|k| {
        let t = k as f64 / 2_000.0;
        let q: Vec<f64> = a.iter().zip(b).map(|(x, y)| x + (y - x) * t).collect();
        let query = CollisionQuery::robot(&q, jaw);
        let Some(hit) = world.check(&query) else {
            return false;
        };
        let placed = world.placed_elements(&query);
        let of = |body: usize| placed.iter().filter(move |(e, _, _)| *e == body);
        of(hit.a).any(|(_, pa, sa)| {
            of(hit.b).any(|(_, pb, sb)| {
                sharedgrasp::parry3d::query::distance(pa, &*sa.0, pb, &*sb.0)
                    .map_or(true, |d| d.distance <= 0.0)
            })
        })
    })
}

#[test]
fn blends_that_would_hit_the_post_are_shrunk() {
    use sharedgrasp::{BlendedPath, CollisionQuery, Load, Setting, Timing, time_path};
    let f = fixture();
    let opts = PlanningOptions::default();
    let (a, b) = across_the_post(f);
    let jaw = 0.104;
    let mut v = Validity::new(&f.world, &CollisionQuery::robot(&a, jaw));
    // a wide detour (from the middle of the blocked edge, along a joint axis), and the bottle
    // stood where the detour's widest blend sweeps the gripper through it while the detour
    // itself passes it by
    let mid: Vec<f64> = a.iter().zip(&b).map(|(x, y)| 0.5 * (x + y)).collect();
    let free = |v: &mut Validity, p: &[Vec<f64>]| {
        p.windows(2)
            .all(|w| v.edge_free(&w[0], &w[1], opts.resolution / 5.0))
    };
    let bottle_at = |path: &[Vec<f64>], share: f64| {
        let wide = BlendedPath::new(path, &[10.0]);
        let tcp = f
            .world
            .tcp_pose(&wide.at(wide.length() * share))
            .translation
            .vector;
        Setting {
            jaw,
            load: Load::Resting(iso_from_xyz_rpy([tcp.x, tcp.y, 0.0], [0.0; 3])),
            grasp_clear: false,
        }
    };
    let (path, setting) = (8..=30)
        .flat_map(|k| (0..6).map(move |i| (k, i)))
        .filter_map(|(k, i)| {
            let mut c = mid.clone();
            c[i / 2] += if i % 2 == 0 { 0.05 } else { -0.05 } * k as f64;
            let path = vec![a.clone(), c, b.clone()];
            free(&mut v, &path).then_some(path)
        })
        .find_map(|path| {
            [0.5, 0.4, 0.6].into_iter().find_map(|share| {
                let s = bottle_at(&path, share);
                free(&mut s.validity(&f.world, 0.0), &path).then(|| (path.clone(), s))
            })
        })
        .expect("a detour and a place for the bottle that it misses");
    let wide = BlendedPath::new(&path, &[10.0]);
    let mut check = setting.validity(&f.world, 0.0);
    let hits = (0..=2000)
        .filter(|k| {
            check
                .blocked(&wide.at(wide.length() * *k as f64 / 2000.0))
                .is_some()
        })
        .count();
    assert!(hits > 0, "an unchecked blend would collide");
    let limits = opts.joint_limits(f.world.chain.dof()).unwrap();
    let timing = Timing {
        world: &f.world,
        margin: 0.0,
        limits: &limits,
        resolution: opts.verify_resolution,
        period: 0.001,
    };
    let t = time_path(&timing, &path, &[setting], 10.0, jaw);
    assert_eq!(t.last_q(), b.as_slice());
    for w in t.points.windows(2) {
        let blocked = check.edge_blocked(&w[0].positions, &w[1].positions, opts.resolution / 5.0);
        assert!(blocked.is_none(), "{blocked:?} at {}", w[0].t);
    }
    // and it still blends where it can: faster than stopping at every waypoint
    let stops = time_path(&timing, &path, &[setting], 0.0, jaw);
    assert!(
        t.duration() < stops.duration(),
        "{} s against {} s",
        t.duration(),
        stops.duration()
    );
}
