//! Motion planning on the quickstart scene: one RRT-Connect query between random collision-free
//! configurations, and a whole pick-and-place plan for the bottle with a shared grasp.
//!
//! Run: `cargo bench --bench planning`. Besides criterion's timings, this prints (outside the timed
//! loops) the median and p95 of 500 RRT queries, how many needed no tree at all (the straight edge
//! was free), the checks per query, the tree sizes and the path length, the same on the same
//! pairs for each default turned back (certified edges, the plain joint resolution, every
//! shortcut draw checked, the 0.15 rad step, no shortcuts, all of them at once) and for
//! Cartesian edge resolutions, and the median and p95 of 200 whole plans. Query times are
//! heavy-tailed (most take a millisecond or two, a few hard ones a hundred), so criterion's
//! mean-based estimate for the RRT mix is no median: read the printed figures.

use std::hint::black_box;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sharedgrasp::{
    CollisionQuery, CollisionWorld, Grasp, IkSolver, Iso, LoadedScenario, Method, PackageMap,
    PickPlaceRequest, Planner, PlanningOptions, Setup, Validity, iso_from_xyz_rpy, plan_pick_place,
    rrt_connect,
};

/// RRT queries in the printed statistics.
const QUERIES: usize = 500;
/// Jaw opening for the RRT queries: fully open, metres.
const JAW: f64 = 0.104;

fn scenario() -> LoadedScenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/quickstart.ron");
    LoadedScenario::load(&path).expect("the quickstart scenario loads")
}

/// `n` collision-free configurations, by rejection.
fn free_configs(world: &CollisionWorld, n: usize) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let mut out = Vec::with_capacity(n);
    let mut q = vec![0.0; world.chain.dof()];
    while out.len() < n {
        world.chain.random_config(&mut rng, &mut q);
        if world.check(&CollisionQuery::robot(&q, JAW)).is_none() {
            out.push(q.clone());
        }
    }
    out
}

/// Median and 95th percentile, milliseconds.
fn median_p95(mut ms: Vec<f64>) -> (f64, f64) {
    ms.sort_by(f64::total_cmp);
    (ms[ms.len() / 2], ms[(ms.len() * 95) / 100])
}

/// A pose pair of the upright bottle, a shared grasp of it that plans, and its configurations.
struct Task {
    init: Iso,
    goal: Iso,
    grasp: Grasp,
    q_init: Vec<f64>,
    q_goal: Vec<f64>,
}

fn task(l: &LoadedScenario, p: &Planner, start: &[f64]) -> Task {
    let setup = Setup::build(l, &PackageMap::default()).unwrap();
    let grasps = setup.grasps().unwrap().clone();
    let mut search = setup.shared_search_with(&grasps);
    let init = iso_from_xyz_rpy([0.25, 0.35, 0.0], [0.0, 0.0, 0.3]);
    let goal = iso_from_xyz_rpy([-0.2, 0.3, 0.0], [0.0, 0.0, 1.2]);
    let answer = search.query(&init, &goal, Method::A, 0).unwrap();
    answer
        .configs
        .into_iter()
        .map(|(g, (q_init, q_goal))| Task {
            init,
            goal,
            grasp: grasps.grasps[g as usize].clone(),
            q_init,
            q_goal,
        })
        .find(|t| plan_pick_place(p, &request(t, start, 0)).is_ok())
        .expect("a shared grasp of the pose pair plans")
}

fn request<'a>(t: &'a Task, start: &'a [f64], seed: u64) -> PickPlaceRequest<'a> {
    PickPlaceRequest {
        start,
        object_init: t.init,
        object_goal: t.goal,
        grasp: &t.grasp,
        grasp_q_init: Some(&t.q_init),
        grasp_q_goal: Some(&t.q_goal),
        seed,
    }
}

/// Joint-space length of a path (rad).
fn path_length(p: &[Vec<f64>]) -> f64 {
    p.windows(2)
        .map(|w| {
            w[0].iter()
                .zip(&w[1])
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt()
        })
        .sum()
}

/// Prints the median and p95 time of one RRT query per pair in `free`, the tree sizes, the
/// checks per query and the median path length.
fn rrt_figures(label: &str, v: &mut Validity, opts: &PlanningOptions, free: &[Vec<f64>]) {
    let (mut times, mut direct, mut failed, mut nodes) = (Vec::new(), 0, 0, Vec::new());
    let (mut per_query, mut lengths) = (Vec::new(), Vec::new());
    let checks0 = v.checks();
    for (i, pair) in free.chunks_exact(2).enumerate() {
        let (t, c) = (Instant::now(), v.checks());
        let r = rrt_connect(v, opts, &pair[0], &pair[1], i as u64);
        times.push(t.elapsed().as_secs_f64() * 1e3);
        per_query.push((v.checks() - c) as f64);
        match r {
            Ok((p, s)) => {
                lengths.push(path_length(&p));
                if s.iterations == 0 {
                    direct += 1;
                } else {
                    nodes.push(s.nodes);
                }
            }
            Err(_) => failed += 1,
        }
    }
    let total: f64 = times.iter().sum();
    let checks = v.checks() - checks0;
    let (med, p95) = median_p95(times);
    let (checks_med, _) = median_p95(per_query);
    let (length_med, _) = median_p95(lengths);
    nodes.sort_unstable();
    let at = |f: usize| nodes.get(nodes.len() * f / 100).copied().unwrap_or(0);
    eprintln!(
        "{label}: {QUERIES} queries between random free configurations: median {med:.3} ms, \
         p95 {p95:.3} ms; {direct} straight, {failed} failed; {:.0} checks a query (median \
         {checks_med:.0}), {:.2} us a check (with the rest of the query); tree nodes median {}, \
         p95 {}; path length median {length_med:.2} rad",
        checks as f64 / QUERIES as f64,
        total * 1e3 / checks as f64,
        at(50),
        at(95),
    );
}

fn bench_planning(c: &mut Criterion) {
    let l = scenario();
    let setup = Setup::build(&l, &PackageMap::default()).unwrap();
    let (world, ik, start): (_, IkSolver, _) = (setup.world, setup.solver, setup.seed_config);
    let opts = PlanningOptions::default();

    let free = free_configs(&world, 2 * QUERIES);
    let mut v = Validity::new(&world, &CollisionQuery::robot(&start, JAW));
    eprintln!("joint reach at the open jaw (m): {:.3?}", v.reach());
    rrt_figures("rrt_connect", &mut v, &opts, &free);
    // each default against the alternative, in the same run
    let old_rrt = PlanningOptions {
        step: 0.2,
        spheres_decide: false,
        ..opts.clone()
    };
    let variants = [
        (
            "edges certified by clearance where clear",
            PlanningOptions {
                certified_edges: true,
                ..opts.clone()
            },
        ),
        (
            "every joint at the shoulder's resolution",
            PlanningOptions {
                reach_scaled_resolution: false,
                ..opts.clone()
            },
        ),
        (
            "every shortcut draw checked",
            PlanningOptions {
                shortcut_min_gain: 0.0,
                ..opts.clone()
            },
        ),
        (
            "the exact check deciding",
            PlanningOptions {
                spheres_decide: false,
                ..opts.clone()
            },
        ),
        (
            "step 0.2, the exact check deciding (before)",
            old_rrt.clone(),
        ),
        (
            "no shortcuts",
            PlanningOptions {
                shortcut_iterations: 0,
                ..opts.clone()
            },
        ),
        (
            "the session-4 defaults (step 0.15, certified, plain resolution, every draw)",
            PlanningOptions {
                step: 0.15,
                certified_edges: true,
                reach_scaled_resolution: false,
                shortcut_min_gain: 0.0,
                ..opts.clone()
            },
        ),
    ];
    for (label, o) in &variants {
        rrt_figures(&format!("rrt_connect, {label}"), &mut v, o, &free);
    }
    // the Cartesian edge resolution (sum of every joint's share of the motion)
    let at_shoulder = opts.resolution * v.max_reach();
    for d in [at_shoulder, 0.03] {
        let swept = PlanningOptions {
            cartesian_resolution: Some(d),
            ..opts.clone()
        };
        rrt_figures(&format!("rrt_connect, {d:.4} m"), &mut v, &swept, &free);
    }

    // the pick and place with today's timing against the trajectory as it was before blends
    // (every waypoint a stop, every IK solve of a line a waypoint), alternating in one run
    let before = PlanningOptions {
        blend_deviation: 0.0,
        reduce_lines: false,
        ..opts.clone()
    };
    let planner_with = |o| Planner {
        world: &world,
        ik: &ik,
        opts: o,
        margin: l.scenario.collision.margin,
    };
    let planner = planner_with(&opts);
    let t = task(&l, &planner, &start);
    let mut times = [Vec::new(), Vec::new(), Vec::new()];
    for seed in 0..200 {
        for (k, o) in [&opts, &before, &old_rrt].into_iter().enumerate() {
            let s = Instant::now();
            let r = plan_pick_place(&planner_with(o), &request(&t, &start, seed));
            if let Err(e) = r {
                eprintln!("seed {seed}: {e}");
            }
            times[k].push(s.elapsed().as_secs_f64() * 1e3);
        }
    }
    let [now, then, rrt_then] = times.map(median_p95);
    eprintln!(
        "pick_place: 200 plans of one bottle task: median {:.3} ms, p95 {:.3} ms; before blends \
         and reduced lines {:.3} ms, p95 {:.3} ms ({:.2}x); with the RRT at step 0.2 and the \
         exact check deciding {:.3} ms, p95 {:.3} ms ({:.2}x)",
        now.0,
        now.1,
        then.0,
        then.1,
        now.0 / then.0,
        rrt_then.0,
        rrt_then.1,
        now.0 / rrt_then.0
    );

    let mut g = c.benchmark_group("planning");
    g.bench_function("rrt_connect_random", |b| {
        let mut i = 0;
        b.iter(|| {
            let pair = &free[2 * (i % QUERIES)..];
            i += 1;
            black_box(rrt_connect(&mut v, &opts, &pair[0], &pair[1], i as u64).is_ok())
        })
    });
    g.bench_function("pick_place_bottle", |b| {
        let mut seed = 0;
        b.iter(|| {
            seed += 1;
            black_box(plan_pick_place(&planner, &request(&t, &start, seed)).is_ok())
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = bench_planning
}
criterion_main!(benches);
