//! Tables III and IV on tiny scenarios: well-formed JSON whose figures agree with their counts,
//! Markdown laid out like the paper's, and clear errors for what the tables cannot run.

mod common;

use sharedgrasp::{Experiment, ExperimentOutcome, LoadedScenario, run_experiment};

fn out_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("sg-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Runs experiment `which` of `l` into `out`, with no extra packages, its own data folder and
/// no progress bar.
fn run(
    which: Experiment,
    l: &LoadedScenario,
    out: &std::path::Path,
) -> Result<ExperimentOutcome, sharedgrasp::SetupError> {
    run_experiment(which, l, &Default::default(), out, None, false)
}

fn tiny_learning() -> (&'static str, &'static str) {
    (
        "learning: (hidden: [128, 128, 128], epochs: 60, plateau: 3, patience: 8,",
        "learning: (hidden: [32, 32], epochs: 6, batch: 256,",
    )
}

fn table3_scenario() -> LoadedScenario {
    common::edited_scenario(
        "table3_quick.ron",
        &[
            (
                "dataset: (train: 40000, test: 10000, validation: 6000, d_train: 40000, d_test: 10000, d_validation: 6000, chunk: 100)",
                "dataset: (train: 3000, test: 600, validation: 600, d_train: 3000, d_test: 600, d_validation: 600, chunk: 50)",
            ),
            tiny_learning(),
            (
                "experiment: (train_sets: [57, 83, 109, 352], eval_set: 922, eval_samples: 46100)",
                "experiment: (train_sets: [20, 30], eval_set: 60, eval_samples: 1200)",
            ),
        ],
        "table3_test.ron",
    )
}

#[test]
fn table3_scores_each_model_on_the_unseen_set_and_the_report_shows_it() {
    let l = table3_scenario();
    let results = out_dir("table3");
    let out = results.join("table3_test");
    let r = run(Experiment::Table3, &l, &out).unwrap();
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("table3.json")).unwrap()).unwrap();
    assert_eq!(v, r.json);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 8, "J, D, L, F for two models");
    common::check_prf_rows(rows, 5.0);
    assert_eq!(v["eval_candidates"], 60);
    // 1,200 samples over 60 grasps: 20 poses for F, 20 pairs for the pair methods
    assert_eq!(v["eval_poses"], 20);
    assert_eq!(v["eval_pairs"], 20);
    for row in rows.iter().filter(|r| r["method"] != "F") {
        let n = |k: &str| row[k].as_u64().unwrap();
        assert!(
            n("tp") + n("fn") <= 20 * 60,
            "at most every (pair, grasp) is shared: {row}"
        );
    }
    let overlap = v["overlap"].as_array().unwrap();
    assert_eq!(overlap.len(), 2);
    for o in overlap {
        let d = o["near_duplicates"].as_f64().unwrap();
        assert!(
            (0.0..100.0).contains(&d),
            "a fresh draw is not the training set: {o}"
        );
    }
    assert!(r.markdown.contains("| J |") && r.markdown.contains("20: P"));
    assert!(out.join("model-20.safetensors").is_file());

    // the report gathers it beside the paper's table, through the command line
    let md = results.join("EXPERIMENTS.md");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_sharedgrasp"))
        .arg("report")
        .arg("--results")
        .arg(&results)
        .arg("--out")
        .arg(&md)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(v["found"][0]["table"], "table3");
    assert_eq!(v["found"][0]["run"], "table3_test");
    let text = std::fs::read_to_string(&md).unwrap();
    assert!(text.contains("## Table III: unseen grasps"), "{text}");
    assert!(text.contains("The paper's:") && text.contains("| J | 72.7 | 62.7 | 67.3 |"));
    assert!(
        text.contains(&r.markdown),
        "our table as the experiment wrote it"
    );
    assert!(text.contains("Machine: "));
}

#[test]
fn a_report_over_nothing_is_an_error() {
    let empty = out_dir("report-empty");
    std::fs::create_dir_all(&empty).unwrap();
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_sharedgrasp"))
        .arg("report")
        .arg("--results")
        .arg(&empty)
        .arg("--out")
        .arg(empty.join("x.md"))
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&run.stderr).contains("no experiment results"));
    assert!(!empty.join("x.md").exists());
}

#[test]
fn table3_on_fresh_grasps_trains_each_size_at_the_fixed_sets_poses_and_samples() {
    let mut l = table3_scenario();
    l.scenario.experiment.grasp_pool = Some(90);
    let out = out_dir("table3-fresh");
    let r = run(Experiment::Table3, &l, &out).unwrap();
    assert_eq!(r.json["grasp_pool"], 90);
    assert_eq!(r.json["rows"].as_array().unwrap().len(), 8);
    common::check_prf_rows(r.json["rows"].as_array().unwrap(), 0.0);
    assert!(r.markdown.contains("Fresh grasps"));
    for n in [20usize, 30] {
        // 3,000 training samples: 3000 / n poses, each with n grasps of the pool of 90
        let m = sharedgrasp::EnergyModel::load(&out.join(format!("model-{n}.safetensors")), None)
            .unwrap();
        assert_eq!(m.meta.grasps, 90, "the model's data labels the pool");
        assert_eq!(m.meta.samples, 3000usize.div_ceil(n) * n, "size {n}");
        assert!(out.join(format!("pool90-{n}/header.json")).is_file());
    }
}

fn table4_scenario(edits: &[(&str, &str)]) -> LoadedScenario {
    let mut all = vec![
        (
            "dataset: (train: 30000, test: 6000, validation: 4000, d_train: 30000, d_test: 6000, d_validation: 4000, chunk: 100)",
            "dataset: (train: 2000, test: 500, validation: 500, d_train: 2000, d_test: 500, d_validation: 500, chunk: 50)",
        ),
        (
            "learning: (hidden: [128, 128, 128], epochs: 30, plateau: 3, patience: 6,",
            "learning: (hidden: [32, 32], epochs: 5, batch: 256,",
        ),
        ("count: 180,", "count: 24,"),
    ];
    all.extend_from_slice(edits);
    common::edited_scenario("table4_quick.ron", &all, "table4_test.ron")
}

#[test]
fn table4_trains_on_object_combinations_and_marks_the_seen_ones() {
    let l = table4_scenario(&[
        (
            r#"train_combos: [["Bt"], ["Bt", "Bn"], ["Bt", "Mg"], ["Bt", "Pd"], ["Bt", "Bn", "Mg"], ["Bt", "Mg", "Pd"], ["Bt", "Bn", "Pd"]]"#,
            r#"train_combos: [["Bt"], ["Bt", "Mg"]]"#,
        ),
        (
            r#"test_objects: ["Bn", "Mg", "Pd"]"#,
            r#"test_objects: ["Mg"]"#,
        ),
    ]);
    let out = out_dir("table4");
    let r = run(Experiment::Table4, &l, &out).unwrap();
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("table4.json")).unwrap()).unwrap();
    assert_eq!(v, r.json);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 8, "J, D, L, F of two models on one object");
    common::check_prf_rows(rows, 0.0);
    for row in rows {
        assert_eq!(row["object"], "Mg");
        let seen = row["train"] == "Bt+Mg";
        assert_eq!(row["seen"], seen, "{row}");
    }
    let objects = v["objects"].as_array().unwrap();
    assert_eq!(objects.len(), 4, "every object gets its data");
    for o in objects {
        assert_eq!(o["candidates"], 24);
        assert!(o["placements"].as_u64().unwrap() >= 1);
    }
    // the bottle's placements are not the mug's, yet one model scores both: no one-hot
    assert_ne!(objects[0]["placements"], objects[2]["placements"]);
    assert!(r.markdown.contains("| J | Bt+Mg |") && r.markdown.contains(" _"));
}

#[test]
fn table4_across_objects_reads_shape_patches_and_fresh_grasps() {
    let l = table4_scenario(&[
        (
            "learning: (hidden: [32, 32], epochs: 5, batch: 256,",
            "learning: (hidden: [32, 32], epochs: 5, batch: 256, object_pose: false, \
             object_grasp: false, geometry: Some((grid: 3)),",
        ),
        (
            r#"train_combos: [["Bt"], ["Bt", "Bn"], ["Bt", "Mg"], ["Bt", "Pd"], ["Bt", "Bn", "Mg"], ["Bt", "Mg", "Pd"], ["Bt", "Bn", "Pd"]]"#,
            r#"train_combos: [["Bt"]]"#,
        ),
        (
            r#"test_objects: ["Bn", "Mg", "Pd"]"#,
            r#"test_objects: ["Mg"]"#,
        ),
        ("experiment: (", "experiment: (grasp_pool: Some(40), "),
    ]);
    let out = out_dir("table4-fresh");
    let r = run(Experiment::Table4, &l, &out).unwrap();
    assert_eq!(r.json["grasp_pool"], 40);
    let rows = r.json["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4, "J, D, L, F of one model on the mug");
    common::check_prf_rows(rows, 0.0);
    // scored on the mug's own 24 candidates; trained on the bottle's pool of 40
    assert_eq!(r.json["objects"][2]["candidates"], 24);
    assert!(out.join("pool40-Bt/header.json").is_file());
    assert!(r.markdown.contains("Fresh grasps"));
}

#[test]
fn table4_refuses_names_that_are_not_its_objects() {
    let l = table4_scenario(&[(
        r#"test_objects: ["Bn", "Mg", "Pd"]"#,
        r#"test_objects: ["Xx"]"#,
    )]);
    let e = run(Experiment::Table4, &l, &out_dir("table4-bad"))
        .err()
        .expect("an unknown object is an error");
    assert!(e.to_string().contains("'Xx'"), "{e}");
}

#[test]
fn the_paper_scenario_reads_its_meshes_from_the_folder_given() {
    let out = out_dir("table4-paper");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_sharedgrasp"))
        .current_dir(common::repo())
        .args([
            "experiment",
            "table4",
            "--scenario",
            "scenarios/paper/paper_table4.ron",
        ])
        .args(["--mesh-dir", "/nonexistent-meshes", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(2));
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("/nonexistent-meshes/bottle.stl"), "{err}");
}
