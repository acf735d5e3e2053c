//! The energy model's inference: J's joint energy of 352 candidates (one pass of 704 rows) for
//! three hidden layers of each width, and for tapered layers (a wide first layer, whose grasp
//! part is cached, then narrow ones), with the world-grasp encoding, on the current thread pool;
//! and training throughput.
//!
//! Run: `cargo bench --bench energy`. The weights are random: the cost of a pass does not depend
//! on their values.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use sharedgrasp::{
    Encoding, EnergyScorer, Grasp, GraspSet, Mlp, TrainOptions, iso_from_xyz_rpy, train,
};

fn grasps(n: usize) -> GraspSet {
    GraspSet {
        grasps: (0..n)
            .map(|i| Grasp {
                pose: iso_from_xyz_rpy(
                    [0.01 * (i % 7) as f64, 0.0, 0.02 * (i % 9) as f64],
                    [0.3 * i as f64, 0.1, 0.7 * i as f64],
                ),
                width: 0.03 + 0.0001 * i as f64,
            })
            .collect(),
    }
}

fn bench_energy(c: &mut Criterion) {
    let set = grasps(352);
    let mut g = c.benchmark_group("energy");
    let shapes: [&[usize]; 6] = [
        &[64, 64, 64],
        &[128, 128, 128],
        &[256, 256, 256],
        &[512, 512, 512],
        &[128, 64, 64],
        &[256, 64, 64],
    ];
    for hidden in shapes {
        let enc = Encoding {
            world_grasp: true,
            world_approach: true,
            ..Encoding::pose(3, 0.104)
        };
        let mut sizes = vec![enc.row_len()];
        sizes.extend(hidden);
        sizes.push(1);
        let mlp = Mlp::random(&sizes, 1);
        let scorer = EnergyScorer::new(mlp, enc, &set).unwrap();
        let poses: Vec<_> = (0..64)
            .map(|k| {
                (
                    iso_from_xyz_rpy(
                        [-0.4 + 0.0125 * k as f64, 0.35, 0.0],
                        [0.0, 0.0, 0.1 * k as f64],
                    ),
                    k % 3,
                )
            })
            .collect();
        let name: Vec<String> = hidden.iter().map(|h| h.to_string()).collect();
        g.bench_function(format!("joint_352_h{}", name.join("-")), |b| {
            let mut i = 0;
            b.iter(|| {
                i += 2;
                black_box(scorer.joint(poses[i % 64], poses[(i + 1) % 64]))
            })
        });
    }
    g.finish();

    // training throughput: 20,480 rows of the bottle-57 width, 128 x 3, two epochs
    let enc = Encoding {
        world_grasp: true,
        ..Encoding::pose(3, 0.104)
    };
    let d = enc.row_len();
    let rows = 20_480;
    let x: Vec<f32> = (0..rows * d)
        .map(|i| ((i * 7919) % 997) as f32 / 997.0 - 0.5)
        .collect();
    let y: Vec<bool> = (0..rows).map(|i| (i * 31) % 4 == 0).collect();
    let opts = TrainOptions {
        epochs: 2,
        ..Default::default()
    };
    let t = std::time::Instant::now();
    black_box(train(&x, d, &y, &opts));
    let s = t.elapsed().as_secs_f64();
    println!(
        "training 128 x 3, dropout 0.1, batches of 1024: {:.0} samples/s",
        (rows * opts.epochs) as f64 / s
    );
}

criterion_group!(benches, bench_energy);
criterion_main!(benches);
