//! The analytic shared-grasp search (method A) on the bundled bottle with 57, 109 and 352
//! candidates, and labelling throughput with the share of time in each stage.
//!
//! Run: `cargo bench --bench shared`. Besides criterion's timings, this prints (outside the timed
//! loops) labelling throughput in (pose, grasp) pairs per second, of the first pass and of the
//! passes after it, and the stage shares.

use std::hint::black_box;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sharedgrasp::{Iso, LoadedScenario, Method, SharedSearch, iso_from_xyz_rpy};

fn search(n: usize) -> SharedSearch {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("scenarios/bottle_{n}.ron"));
    let l = LoadedScenario::load(&p).expect("bundled scenario");
    sharedgrasp::Setup::build(&l, &Default::default())
        .and_then(|s| s.shared_search())
        .expect("the scenario builds")
}

/// Upright bottles over the paper's workspace.
fn poses(count: usize, seed: u64) -> Vec<Iso> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            iso_from_xyz_rpy(
                [
                    rng.random_range(-0.45..0.45),
                    rng.random_range(0.1..0.6),
                    0.0,
                ],
                [0.0, 0.0, rng.random_range(0.0..std::f64::consts::TAU)],
            )
        })
        .collect()
}

fn bench_shared(c: &mut Criterion) {
    let mut g = c.benchmark_group("method_a");
    for n in [57usize, 109, 352] {
        let mut s = search(n);
        let p = poses(128, 7);
        g.bench_function(format!("bottle_{n}_both_poses"), |b| {
            let mut i = 0;
            b.iter(|| {
                let (a, z) = (&p[i % 128], &p[(i + 1) % 128]);
                i += 2;
                black_box(s.query(a, z, Method::A, i as u64).unwrap().shared.len())
            })
        });
    }
    g.finish();

    // labelling throughput: 200 poses x 352 grasps, the first pass (every query entity spawned)
    // and the median of the next seven (the pool's idle queries reused, as in a dataset's
    // chunks after the first)
    let mut s = search(352);
    let p = poses(200, 8);
    s.label(&p[..8]);
    let pairs = p.len() * 352;
    let mut times = Vec::new();
    let mut labels = Vec::new();
    for pass in 0..8 {
        if pass == 1 {
            s.reset_stage_times();
        }
        let t = Instant::now();
        labels = s.label(&p);
        times.push(t.elapsed().as_secs_f64());
    }
    let first = times[0];
    let mut rest = times[1..].to_vec();
    rest.sort_by(f64::total_cmp);
    let dt = rest[rest.len() / 2];
    let feasible: usize = labels
        .iter()
        .map(|l| l.feasible.iter().filter(|&&f| f).count())
        .sum();
    eprintln!(
        "labelling: {pairs} (pose, grasp) pairs in {:.1} ms = {:.0} pairs/s on {} threads (the \
         first pass, queries spawned: {:.1} ms = {:.0} pairs/s); {:.1} % feasible; stage shares \
         {:?}",
        dt * 1e3,
        pairs as f64 / dt,
        rayon::current_num_threads(),
        first * 1e3,
        pairs as f64 / first,
        100.0 * feasible as f64 / pairs as f64,
        s.stage_times()
            .shares()
            .iter()
            .map(|(k, v)| format!("{k} {v:.1} %"))
            .collect::<Vec<_>>()
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = bench_shared
}
criterion_main!(benches);
