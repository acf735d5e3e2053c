//! FK, Jacobian and IK of our Nova2, of a UR5, and of a Nova2 tilted off the closed form's shape
//! (joint 3 by 2 micro-radians), whose solutions need the Newton polish: its cost.
//!
//! Run: `cargo bench --bench kinematics`. Besides criterion's timings, this prints (once, outside
//! the timed loops) the numeric solver's success rate and mean time over 10,000 reachable poses.

use std::hint::black_box;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sharedgrasp::{
    Chain, ChainSpec, IkKind, IkSolver, Iso, NumericOptions, PackageMap, Solutions, UrdfRobot,
    pose_error,
};

/// Configurations and targets per bench; the timed loops cycle through them.
const N: usize = 1024;
/// Poses for the numeric success-rate report.
const N_RATE: usize = 10_000;
/// The fixed home configuration used as the IK seed.
const HOME: [f64; 6] = [0.0, 0.4684, -1.3719, 0.0, 1.7695, 0.0];

fn nova2() -> Chain {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/robots/nova2/nova2.urdf");
    UrdfRobot::from_file(&path, &PackageMap::default(), &ChainSpec::default())
        .expect("our Nova2 URDF loads")
        .chain
}

/// Our Nova2 with joint 3 tilted by 2 micro-radians: axes 2 and 3 not quite parallel, so the
/// closed form's solutions are polished on the chain (`tests/kinematics.rs` has the same).
fn tilted_nova2() -> Chain {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/robots/nova2/nova2.urdf");
    let text = std::fs::read_to_string(&path).expect("our Nova2 URDF reads");
    let tilted = text.replace(
        r#"<origin xyz="-0.28 0 0" rpy="0 0 0"/>"#,
        r#"<origin xyz="-0.28 0 0" rpy="0 2e-6 0"/>"#,
    );
    UrdfRobot::from_str(
        &tilted,
        &path,
        &PackageMap::default(),
        &ChainSpec::default(),
    )
    .expect("the tilted Nova2 loads")
    .chain
}

fn ur5() -> Chain {
    UrdfRobot::from_file(
        &PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/robots/ur5/ur5.urdf"),
        &PackageMap::default(),
        &ChainSpec::default(),
    )
    .expect("the UR5 URDF loads")
    .chain
}

/// A uniformly random configuration inside the joint limits (unbounded joints: one turn).
fn random_q(chain: &Chain, rng: &mut ChaCha8Rng) -> Vec<f64> {
    let mut q = vec![0.0; chain.dof()];
    chain.random_config(rng, &mut q);
    q
}

fn random_configs(chain: &Chain, n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| random_q(chain, &mut rng)).collect()
}

/// Reachable targets: the tip poses of random in-limit configurations.
fn reachable_targets(chain: &Chain, n: usize, seed: u64) -> Vec<Iso> {
    random_configs(chain, n, seed)
        .iter()
        .map(|q| chain.tip_pose(q))
        .collect()
}

/// Short runs: 1 s warm-up, 3 s measurement per bench.
fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
}

fn bench_fk(c: &mut Criterion) {
    let chain = nova2();
    let qs = random_configs(&chain, N, 1);
    let mut g = c.benchmark_group("fk");
    g.bench_function("tip_pose", |b| {
        let mut i = 0;
        b.iter(|| {
            let q = &qs[i % N];
            i += 1;
            black_box(chain.tip_pose(black_box(q)))
        })
    });
    let mut frames = Vec::new();
    let mut out = Vec::new();
    g.bench_function("all_links", |b| {
        let mut i = 0;
        b.iter(|| {
            let q = &qs[i % N];
            i += 1;
            chain.link_poses_into(black_box(q), &mut frames, &mut out);
            black_box(&out);
        })
    });
    g.finish();
}

fn bench_jacobian(c: &mut Criterion) {
    let chain = nova2();
    let qs = random_configs(&chain, N, 2);
    c.bench_function("jacobian", |b| {
        let mut i = 0;
        b.iter(|| {
            let q = &qs[i % N];
            i += 1;
            black_box(chain.jacobian(black_box(q)))
        })
    });
}

/// Mean number of solutions per target, for the record.
fn mean_solutions(chain: &Chain, solver: &IkSolver, targets: &[Iso]) -> f64 {
    let mut sols = Solutions::new(chain.dof());
    let mut total = 0;
    for t in targets {
        solver.solve_into(chain, t, &HOME, &mut sols);
        total += sols.len();
    }
    total as f64 / targets.len() as f64
}

/// Success rate and mean wall time of the numeric solver over `N_RATE` reachable poses.
fn numeric_report(chain: &Chain, solver: &IkSolver) {
    let targets = reachable_targets(chain, N_RATE, 7);
    let opts = NumericOptions::default();
    let mut sols = Solutions::new(chain.dof());
    let mut ok = 0usize;
    let mut times = Vec::with_capacity(N_RATE);
    for t in &targets {
        let start = Instant::now();
        solver.solve_into(chain, t, &HOME, &mut sols);
        times.push(start.elapsed());
        if let Some(q) = sols.iter().next() {
            let (dp, dr) = pose_error(&chain.tip_pose(q), t);
            if dp <= opts.position_tolerance
                && dr <= opts.orientation_tolerance
                && chain.within_limits(q)
            {
                ok += 1;
            }
        }
    }
    let mean = times.iter().sum::<Duration>().as_secs_f64() / N_RATE as f64;
    times.sort_unstable();
    let us = |d: Duration| d.as_secs_f64() * 1e6;
    eprintln!(
        "ik/numeric: success {ok}/{N_RATE} = {:.2} %, mean {:.2} us, median {:.2} us, p99 {:.2} us, \
         max {:.2} us per pose (seed = home, default options, {N_RATE} random reachable Nova2 poses)",
        100.0 * ok as f64 / N_RATE as f64,
        mean * 1e6,
        us(times[N_RATE / 2]),
        us(times[N_RATE * 99 / 100]),
        us(times[N_RATE - 1]),
    );
}

fn bench_ik(c: &mut Criterion) {
    let nova = nova2();
    let targets = reachable_targets(&nova, N, 3);
    let analytic = IkSolver::new(&nova, IkKind::Analytic, NumericOptions::default())
        .expect("Nova2 is UR-family");
    let numeric = IkSolver::new(&nova, IkKind::Numeric, NumericOptions::default())
        .expect("numeric IK builds for any chain");
    let ur = ur5();
    let ur_targets = reachable_targets(&ur, N, 4);
    let ur_analytic = IkSolver::new(&ur, IkKind::Analytic, NumericOptions::default())
        .expect("the UR5 is UR-family");

    let tilted = tilted_nova2();
    let polished = IkSolver::new(&tilted, IkKind::Analytic, NumericOptions::default())
        .expect("the tilted Nova2 is UR-family");
    if let (IkSolver::Analytic(a), IkSolver::Analytic(t), IkSolver::Analytic(b)) =
        (&analytic, &polished, &ur_analytic)
    {
        assert!(!a.polishes() && t.polishes() && !b.polishes());
        eprintln!(
            "ik/analytic: {:.2} solutions per pose on the Nova2 (no polish), {:.2} on the tilted \
             Nova2 (polished), {:.2} on the UR5 (no polish)",
            mean_solutions(&nova, &analytic, &targets),
            mean_solutions(&tilted, &polished, &targets),
            mean_solutions(&ur, &ur_analytic, &ur_targets),
        );
    }
    numeric_report(&nova, &numeric);

    let mut g = c.benchmark_group("ik");
    let mut sols = Solutions::new(6);
    g.bench_function("analytic_all_solutions", |b| {
        let mut i = 0;
        b.iter(|| {
            let t = &targets[i % N];
            i += 1;
            analytic.solve_into(&nova, black_box(t), &HOME, &mut sols);
            black_box(sols.len())
        })
    });
    g.bench_function("analytic_all_solutions_polished", |b| {
        let mut i = 0;
        b.iter(|| {
            let t = &targets[i % N];
            i += 1;
            polished.solve_into(&tilted, black_box(t), &HOME, &mut sols);
            black_box(sols.len())
        })
    });
    g.bench_function("analytic_all_solutions_ur5_exact", |b| {
        let mut i = 0;
        b.iter(|| {
            let t = &ur_targets[i % N];
            i += 1;
            ur_analytic.solve_into(&ur, black_box(t), &HOME, &mut sols);
            black_box(sols.len())
        })
    });
    g.bench_function("numeric", |b| {
        let mut i = 0;
        b.iter(|| {
            let t = &targets[i % N];
            i += 1;
            numeric.solve_into(&nova, black_box(t), &HOME, &mut sols);
            black_box(sols.len())
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = config();
    targets = bench_fk, bench_jacobian, bench_ik
}
criterion_main!(benches);
