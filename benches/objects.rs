//! Object preparation on the bundled bottle: stable placements with their rapier drop tests, and
//! antipodal grasp sets of the paper's sizes.
//!
//! Run: `cargo bench --bench objects`.

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use sharedgrasp::{
    AntipodalOptions, DropOptions, Gripper, GripperPreset, ObjectModel, PlacementOptions,
    placements, sample_antipodal,
};

fn bottle() -> ObjectModel {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/objects/bottle.obj");
    ObjectModel::load(&path, 1.0, None, 1000.0).expect("the bundled bottle loads")
}

fn bench_objects(c: &mut Criterion) {
    let o = bottle();
    let merged = PlacementOptions {
        merge_rolls: true,
        ..Default::default()
    };
    let mut g = c.benchmark_group("objects");
    g.sample_size(20);
    g.bench_function("bottle_placements_with_drops", |b| {
        b.iter(|| black_box(placements(&o, &merged, &DropOptions::default()).1))
    });
    g.bench_function("bottle_placements_unmerged_with_drops", |b| {
        b.iter(|| {
            black_box(placements(&o, &PlacementOptions::default(), &DropOptions::default()).1)
        })
    });
    let gripper = Gripper::new(GripperPreset::Wrs.params(), Default::default()).expect("preset");
    for n in [57usize, 352, 922] {
        let opts = AntipodalOptions {
            count: Some(n),
            ..Default::default()
        };
        g.bench_function(format!("bottle_grasps_{n}"), |b| {
            b.iter(|| black_box(sample_antipodal(&o.mesh, &gripper, &opts).expect("enough grasps")))
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    targets = bench_objects
}
criterion_main!(benches);
