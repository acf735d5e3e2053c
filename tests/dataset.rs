//! Planned data: deterministic across thread counts, resumable, shardable, and checked on reading.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use sharedgrasp::{Dataset, GenerateOptions, LoadedScenario, Method, Setup, Shard, iso_from_array};

/// The bundled 57-grasp bottle scenario with a small dataset (100 / 30 / 20 poses, 10-pose D sets).
fn scenario(seed: u64) -> LoadedScenario {
    let seed_line = format!("seed: {seed},");
    common::edited_scenario(
        "bottle_57.ron",
        &[
            (
                "stages: [placements, grasps, poses, label],",
                "stages: [placements, grasps, poses, label],\n dataset: (train: 5700, test: 1710, validation: 1140, d_train: 570, d_test: 570, d_validation: 570, chunk: 16),",
            ),
            ("seed: 1,", &seed_line),
        ],
        "dataset_test.ron",
    )
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sg-ds-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Every final file's bytes (the chunk folder aside).
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| {
            let e = e.unwrap();
            e.file_type().unwrap().is_file().then(|| {
                (
                    e.file_name().to_string_lossy().to_string(),
                    std::fs::read(e.path()).unwrap(),
                )
            })
        })
        .collect()
}

fn run(l: &LoadedScenario, dir: &Path, opts: &GenerateOptions) -> sharedgrasp::GenerateReport {
    Setup::build(l, &Default::default())
        .unwrap()
        .generate_dataset(&l.scenario.dataset, dir, opts)
        .unwrap()
}

#[test]
fn labels_match_the_shared_search_and_threads_do_not_matter() {
    let l = scenario(1);
    let (a, b) = (tmp("t1"), tmp("t2"));
    common::on_threads(1, || run(&l, &a, &GenerateOptions::default()));
    let r = common::on_threads(2, || run(&l, &b, &GenerateOptions::default()));
    assert!(r.header.is_some());
    assert_eq!(
        files(&a),
        files(&b),
        "1 and 2 threads write identical files"
    );

    let ds = Dataset::load(&a, None).unwrap();
    assert_eq!(ds.header.sets["train"], 100);
    assert_eq!(
        ds.header.sets["d_train"], 20,
        "570 (pair, grasp) samples: 10 pairs"
    );
    let train = &ds.sets["train"];
    let n = ds.header.grasps;
    let f = ds.header.feasible_fraction["train"];
    assert!(f > 0.05 && f < 0.95, "a useful mix of labels ({f})");
    // rows agree with the (separately tested) shared-grasp search at the same poses
    let mut search = Setup::build(&l, &Default::default())
        .unwrap()
        .shared_search()
        .unwrap();
    for i in [0usize, 7, 42, 99] {
        let pose = iso_from_array(&train.poses[7 * i..7 * i + 7]).unwrap();
        let ans = search.query(&pose, &pose, Method::A, 0).unwrap();
        let mask: Vec<u32> = (0..n)
            .filter(|&j| train.mask(i, n)[j] == 1)
            .map(|j| j as u32)
            .collect();
        assert_eq!(mask, ans.feasible_init, "row {i}");
    }
    // the grasp set lies beside the masks: column j is its grasp j, and it is the set labelled
    let set = sharedgrasp::GraspSet::load(&a.join(sharedgrasp::GRASPS_FILE)).unwrap();
    assert_eq!(set.len(), n);
    assert_eq!(set.hash_hex(), ds.header.grasp_hash);
    let scenario = Setup::build(&l, &Default::default()).unwrap();
    assert_eq!(set.hash_hex(), scenario.grasps().unwrap().hash_hex());
}

#[test]
fn a_resumed_run_equals_an_uninterrupted_one() {
    let l = scenario(1);
    let (whole, resumed) = (tmp("whole"), tmp("resumed"));
    run(&l, &whole, &GenerateOptions::default());
    let first = run(
        &l,
        &resumed,
        &GenerateOptions {
            max_chunks: Some(5),
            ..Default::default()
        },
    );
    assert_eq!(first.labelled_now, 5);
    assert!(
        first.header.is_none(),
        "an interrupted run does not assemble"
    );
    let second = run(&l, &resumed, &GenerateOptions::default());
    assert_eq!(second.already_done, 5);
    assert_eq!(second.labelled_now, second.chunks - 5);
    assert_eq!(files(&whole), files(&resumed));
}

#[test]
fn shards_merge_into_the_single_run_files() {
    let l = scenario(1);
    let (single, sharded) = (tmp("single"), tmp("sharded"));
    run(&l, &single, &GenerateOptions::default());
    for k in 0..3 {
        let r = run(
            &l,
            &sharded,
            &GenerateOptions {
                shard: Some(Shard { index: k, count: 3 }),
                ..Default::default()
            },
        );
        assert_eq!(
            r.header.is_some(),
            k == 2,
            "only the last shard completes the set"
        );
    }
    assert_eq!(files(&single), files(&sharded));
    assert!(
        "3/3".parse::<Shard>().is_err()
            && "1/0".parse::<Shard>().is_err()
            && "x".parse::<Shard>().is_err()
    );
}

#[test]
fn readers_and_resumes_refuse_what_does_not_match() {
    let l = scenario(1);
    let dir = tmp("refuse");
    let r = run(&l, &dir, &GenerateOptions::default());
    let hash = r.header.unwrap().grasp_hash;
    assert!(Dataset::load(&dir, Some(&hash)).is_ok());
    let e = Dataset::load(&dir, Some("0000000000000000"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("header.json") && e.contains("grasp set"), "{e}");
    // an array whose shape disagrees with the header
    let h = std::fs::read_to_string(dir.join("header.json")).unwrap();
    std::fs::copy(
        dir.join("test_feasible.npy"),
        dir.join("train_feasible.npy"),
    )
    .unwrap();
    let e = Dataset::load(&dir, None).unwrap_err().to_string();
    assert!(
        e.contains("train_feasible.npy") && e.contains("shape"),
        "{e}"
    );
    std::fs::write(
        dir.join("header.json"),
        h.replacen("\"grasps\": 57", "\"grasps\": 58", 1),
    )
    .unwrap();
    assert!(Dataset::load(&dir, None).is_err());
    // resuming into a folder of another dataset (another seed) is refused
    let other = Setup::build(&scenario(2), &Default::default())
        .unwrap()
        .generate_dataset(&l.scenario.dataset, &dir, &GenerateOptions::default());
    assert!(other.unwrap_err().to_string().contains("another dataset"));
}
