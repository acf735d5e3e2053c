//! Collision checks in the quickstart scene: our Nova2 with the WRS gripper, the table and a post.
//!
//! Groups: `collision` (the exact check), `spheres` (the sphere pre-pass: eight configurations
//! in lanes, one at a time on the scalar path, one at a time with its spheres in lanes, and the
//! exact check of the same eight; RRT-Connect with and without the pre-pass).
//!
//! Run: `cargo bench --bench collision`. Prints (once, outside the timed loops) how many random
//! configurations the rejection sampling needed, what share of the mixed set collides, and the
//! median and p95 of RRT-Connect with and without the pre-pass over the pairs of the free set.

use std::hint::black_box;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sharedgrasp::{
    Chain, CollisionQuery, CollisionWorld, Iso, LoadedScenario, PackageMap, PlanningOptions,
    Scratch, Setup, Validity, rrt_connect,
};

/// Configurations per bench; the timed loops cycle through them.
const N: usize = 1024;
/// Jaw opening for every query, metres.
const JAW: f64 = 0.06;

fn world() -> CollisionWorld {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/quickstart.ron");
    let s = LoadedScenario::load(&path).expect("the quickstart scenario loads");
    Setup::build(&s, &PackageMap::default())
        .expect("its set-up builds")
        .world
}

/// A uniformly random configuration inside the joint limits (unbounded joints: one turn).
fn random_q(chain: &Chain, rng: &mut ChaCha8Rng) -> Vec<f64> {
    let mut q = vec![0.0; chain.dof()];
    chain.random_config(rng, &mut q);
    q
}

/// `N` collision-free configurations, by rejection.
fn free_configs(world: &CollisionWorld) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut out = Vec::with_capacity(N);
    let mut tried = 0usize;
    while out.len() < N {
        assert!(tried < 1_000 * N, "too few free configurations");
        tried += 1;
        let q = random_q(&world.chain, &mut rng);
        if world.check(&CollisionQuery::robot(&q, JAW)).is_none() {
            out.push(q);
        }
    }
    eprintln!(
        "collision: {N} free configurations from {tried} random ones ({:.1} % free)",
        100.0 * N as f64 / tried as f64
    );
    out
}

fn bench_collision(c: &mut Criterion) {
    let world = world();
    let free = free_configs(&world);
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let mixed: Vec<Vec<f64>> = (0..N).map(|_| random_q(&world.chain, &mut rng)).collect();
    let colliding = mixed
        .iter()
        .filter(|q| world.check(&CollisionQuery::robot(q, JAW)).is_some())
        .count();
    let tcps: Vec<Iso> = free.iter().map(|q| world.tcp_pose(q)).collect();
    let screened = tcps
        .iter()
        .filter(|t| world.check_gripper_at(t, JAW, None, 0.0).is_some())
        .count();
    eprintln!(
        "collision: mixed set {colliding}/{N} colliding; gripper screen hits {screened}/{N} TCP \
         poses of the free set"
    );

    let mut g = c.benchmark_group("collision");
    let mut scratch = Scratch::default();
    g.bench_function("check_free", |b| {
        let mut i = 0;
        b.iter(|| {
            let q = &free[i % N];
            i += 1;
            black_box(world.check_with(&CollisionQuery::robot(black_box(q), JAW), &mut scratch))
        })
    });
    g.bench_function("check_mixed", |b| {
        let mut i = 0;
        b.iter(|| {
            let q = &mixed[i % N];
            i += 1;
            black_box(world.check_with(&CollisionQuery::robot(black_box(q), JAW), &mut scratch))
        })
    });
    g.bench_function("gripper_screen", |b| {
        let mut i = 0;
        b.iter(|| {
            let t = &tcps[i % N];
            i += 1;
            black_box(world.check_gripper_at(black_box(t), JAW, None, 0.0))
        })
    });
    g.finish();

    // the sphere pre-pass: eight configurations in lanes against one exact check, and
    // RRT-Connect with and without it (one query per iteration, cycling through start-goal
    // pairs of the free set; the same seeds, so the same work but for the checks)
    let lanes = world.sphere_lanes();
    let scene = lanes
        .scene(&world, &CollisionQuery::robot(&[], JAW))
        .expect("the robot alone is modelled");
    let mut g = c.benchmark_group("spheres");
    g.bench_function("exact_free_x8", |b| {
        let mut i = 0;
        b.iter(|| {
            let mut n = 0;
            for q in &free[(i % (N / 8)) * 8..][..8] {
                n += world
                    .check_with(&CollisionQuery::robot(black_box(q), JAW), &mut scratch)
                    .is_some() as usize;
            }
            i += 1;
            black_box(n)
        })
    });
    g.bench_function("lanes_free_x8", |b| {
        let mut i = 0;
        b.iter(|| {
            let qs: [&[f64]; 8] = std::array::from_fn(|k| free[(i % (N / 8)) * 8 + k].as_slice());
            i += 1;
            black_box(scene.may_touch8(black_box(&qs)))
        })
    });
    // one configuration at a time: the scalar reference, and the lanes over one's spheres
    type Check<'s> = &'s dyn Fn(&[f64]) -> bool;
    let single: [(&str, Check); 2] = [
        ("scalar_free_x8", &|q| scene.may_touch_scalar(q)),
        ("single_free_x8", &|q| scene.may_touch(q)),
    ];
    for (name, check) in single {
        g.bench_function(name, |b| {
            let mut i = 0;
            b.iter(|| {
                let mut n = 0;
                for q in &free[(i % (N / 8)) * 8..][..8] {
                    n += check(black_box(q)) as usize;
                }
                i += 1;
                black_box(n)
            })
        });
    }
    // the world's own setting is the pre-pass (on by default); both ways, set explicitly
    let mut exact_world = world.clone();
    exact_world.set_sphere_prepass(false);
    let mut with_spheres = world.clone();
    with_spheres.set_sphere_prepass(true);
    let opts = PlanningOptions::default();
    let exact_deciding = PlanningOptions {
        spheres_decide: false,
        ..opts.clone()
    };
    // the planner's settings before the spheres decided and the step grew
    let before = PlanningOptions {
        step: 0.2,
        ..exact_deciding.clone()
    };
    // criterion's estimate is mean-based and the queries heavy-tailed: the median and p95 of
    // one pass over the pairs in each setting, alternating query by query
    let settings = [
        ("exact", &exact_world, &opts),
        (
            "pre-pass, the exact check deciding",
            &with_spheres,
            &exact_deciding,
        ),
        (
            "pre-pass, the spheres deciding (the default)",
            &with_spheres,
            &opts,
        ),
        (
            "step 0.2, the exact check deciding (before)",
            &with_spheres,
            &before,
        ),
    ];
    let mut times = vec![Vec::new(); settings.len()];
    let mut checkers: Vec<_> = (settings.iter())
        .map(|(_, w, _)| Validity::new(w, &CollisionQuery::robot(&[], JAW)))
        .collect();
    for (i, pair) in free.chunks_exact(2).enumerate() {
        for ((v, t), (_, _, o)) in checkers.iter_mut().zip(&mut times).zip(&settings) {
            let s = Instant::now();
            black_box(rrt_connect(v, o, &pair[0], &pair[1], i as u64 + 1).is_ok());
            t.push(s.elapsed().as_secs_f64() * 1e6);
        }
    }
    let exact = median_p95(times[0].clone());
    for (((name, _, _), t), v) in settings.iter().zip(times).zip(&checkers) {
        let (median, p95) = median_p95(t);
        eprintln!(
            "spheres: RRT-Connect on {} pairs of the free set, {name}: median {median:.0} us \
             ({:.2}x exact), p95 {p95:.0} us ({:.2}x); {:.0} checks a query, {:.1} % exact",
            N / 2,
            median / exact.0,
            p95 / exact.1,
            v.checks() as f64 / (N / 2) as f64,
            100.0 * v.exact_checks() as f64 / v.checks() as f64
        );
    }
    for (name, w) in [("rrt_exact", &exact_world), ("rrt_prepass", &with_spheres)] {
        let mut v = Validity::new(w, &CollisionQuery::robot(&[], JAW));
        // the pair count runs on across criterion's samples (each sample calls this closure
        // anew), so the timed queries cycle through all pairs rather than repeat the first few
        let mut i = 0;
        g.bench_function(name, |b| {
            b.iter(|| {
                let (a, z) = (&free[(2 * i) % N], &free[(2 * i + 1) % N]);
                i += 1;
                black_box(rrt_connect(&mut v, &opts, a, z, i as u64).is_ok())
            })
        });
    }
    g.finish();
}

/// Median and 95th percentile.
fn median_p95(mut t: Vec<f64>) -> (f64, f64) {
    t.sort_by(f64::total_cmp);
    (t[t.len() / 2], t[(t.len() * 95) / 100])
}

/// Short runs: 1 s warm-up, 3 s measurement per bench.
fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
}

criterion_group! {
    name = benches;
    config = config();
    targets = bench_collision
}
criterion_main!(benches);
