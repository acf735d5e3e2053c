//! The predictors of the paper built on planned data: D (the pair model), J^R and J^O inside the
//! shared-grasp search with verified answers, and the Table II experiment's figures.

mod common;

use std::path::PathBuf;
use std::sync::OnceLock;

use sharedgrasp::{
    EnergyModel, Experiment, GenerateOptions, LoadedScenario, Method, ModelKind, SearchError,
    Setup, fit, run_experiment,
};

/// A small bottle-57 experiment: every split, tiny networks, few epochs.
fn scenario() -> LoadedScenario {
    common::edited_scenario(
        "table2_quick.ron",
        &[
            (
                "dataset: (train: 40000, test: 10000, validation: 6000, d_train: 40000, d_test: 10000, d_validation: 6000, chunk: 100)",
                "dataset: (train: 11400, test: 2850, validation: 2850, d_train: 11400, d_test: 2850, d_validation: 2850, chunk: 50)",
            ),
            (
                "learning: (hidden: [128, 64, 64], epochs: 60,",
                "learning: (hidden: [64, 64], epochs: 20, batch: 256,",
            ),
            ("fractions: [1.0, 0.5, 0.15, 0.05]", "fractions: [1.0, 0.5]"),
        ],
        "predictors_test.ron",
    )
}

struct Fixture {
    loaded: LoadedScenario,
    setup: Setup,
    dir: PathBuf,
    model: PathBuf,
}

/// The dataset generated once and the feasibility model trained once, for every test here.
fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let loaded = scenario();
        let dir = std::env::temp_dir().join(format!("sg-predictors-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let setup = Setup::build(&loaded, &Default::default()).unwrap();
        let opts = GenerateOptions::default();
        setup
            .generate_dataset(&loaded.scenario.dataset, &dir.join("data"), &opts)
            .unwrap();
        let planned = setup.planned(&dir.join("data")).unwrap();
        let m = fit(
            &planned,
            ModelKind::Feasibility,
            1.0,
            &loaded.scenario.learning,
            false,
        )
        .unwrap();
        let model = dir.join("model.safetensors");
        m.save(&model).unwrap();
        Fixture {
            loaded,
            setup,
            dir,
            model,
        }
    })
}

#[test]
fn the_pair_model_learns_shared_grasps_better_than_chance() {
    let f = fixture();
    let planned = f.setup.planned(&f.dir.join("data")).unwrap();
    let d = fit(
        &planned,
        ModelKind::Pair,
        1.0,
        &f.loaded.scenario.learning,
        false,
    )
    .unwrap();
    assert!(d.meta.encoding.pair);
    let pairs = &planned.data.sets["d_test"];
    let s = sharedgrasp::evaluate_direct(&d, (&planned.grasps).into(), pairs).unwrap();
    let p = (s.tp + s.fn_) as f64 / (pairs.len() / 2 * planned.grasps.len()) as f64;
    let chance = 2.0 * p / (1.0 + p);
    eprintln!(
        "D: P {:.3} R {:.3} F1 {:.3}, chance {chance:.3}",
        s.precision, s.recall, s.f1
    );
    assert!(s.f1 > chance + 0.1, "D F1 {} vs chance {chance}", s.f1);
    // a pose model cannot stand in for D, nor D for J
    let fm = EnergyModel::load(&f.model, None).unwrap();
    assert!(sharedgrasp::evaluate_direct(&fm, (&planned.grasps).into(), pairs).is_err());
    assert!(
        sharedgrasp::evaluate_joint_and_conjunction(&d, (&planned.grasps).into(), pairs).is_err()
    );
}

#[test]
fn h_s_is_the_best_f1_threshold_over_every_pair_of_validation_poses() {
    use sharedgrasp::{best_f1, per_pose_energies};
    let f = fixture();
    let planned = f.setup.planned(&f.dir.join("data")).unwrap();
    let m = EnergyModel::load(&f.model, None).unwrap();
    let val = per_pose_energies(
        &m,
        (&planned.grasps).into(),
        &planned.data.sets["validation"],
    )
    .unwrap();
    let n = planned.grasps.len();
    let poses = val.energies.len() / n;
    let (mut joint, mut shared) = (Vec::new(), Vec::new());
    for a in 0..poses {
        for b in a + 1..poses {
            for g in 0..n {
                joint.push(val.energies[a * n + g] + val.energies[b * n + g]);
                shared.push(val.labels[a * n + g] && val.labels[b * n + g]);
            }
        }
    }
    let (h, best) = best_f1(&joint, &shared);
    let t = &m.meta.thresholds;
    // the scorer's energies and training's forward pass round alike to within a few ulps, so
    // the picked threshold can differ only inside a gap between two joint energies
    let at = sharedgrasp::Scores::at(&joint, &shared, t.h_s as f32);
    assert!(
        (at.f1 - best.f1).abs() < 1e-4,
        "h_s {} gives F1 {} over all {} pairs; the best, at {h}, is {}",
        t.h_s,
        at.f1,
        poses * (poses - 1) / 2,
        best.f1
    );
}

#[test]
fn j_methods_answer_with_verified_shared_grasps() {
    let f = fixture();
    let mut search = f.setup.shared_search_with_model(&f.model).unwrap();
    let planned = f.setup.planned(&f.dir.join("data")).unwrap();
    let set = &planned.data.sets["d_test"];
    let (mut answered, mut first_ok, mut both, mut possible) = (0, 0, 0, 0);
    for k in 0..set.len() / 2 {
        let pose = |i| sharedgrasp::dataset_pose(set, i).0;
        let (a, b) = (pose(2 * k), pose(2 * k + 1));
        let truth = search.query(&a, &b, Method::A, k as u64).unwrap();
        possible += 2 * !truth.shared.is_empty() as usize;
        for m in [Method::JR, Method::JO] {
            let j = search.query(&a, &b, m, k as u64).unwrap();
            assert!(j.feasible_init.is_empty(), "J checks only its picks");
            assert_eq!(
                j.order.len(),
                j.shared.len(),
                "the order walks the predicted set"
            );
            if let Some(g) = j.selected {
                assert!(truth.shared.contains(&g), "{m:?} answered {g}, not shared");
                assert!(j.selected_shared && j.configs.contains_key(&g));
                assert!(j.verified >= 1);
                answered += 1;
            } else {
                assert_eq!(
                    j.verified as usize,
                    j.order.len(),
                    "every candidate was tried"
                );
            }
            // S_G: the first pick is shared exactly when the labels say so
            if let Some(g) = j.first {
                assert_eq!(j.first_shared, truth.shared.contains(&g), "{m:?} pair {k}");
                first_ok += j.first_shared as usize;
            }
            both += 1;
        }
        let jo = search.query(&a, &b, Method::JO, k as u64).unwrap();
        let jr = search.query(&a, &b, Method::JR, k as u64).unwrap();
        let mut sorted = jo.shared.clone();
        sorted.sort();
        let mut shuffled = jr.order.clone();
        shuffled.sort();
        assert_eq!(sorted, shuffled, "J^R and J^O walk one predicted set");
    }
    eprintln!(
        "{answered} J answers of {both} queries, {possible} with a shared grasp; {first_ok} first picks shared"
    );
    assert!(answered > possible / 2, "{answered} of {possible}");
}

#[test]
fn j_methods_refuse_what_they_cannot_answer() {
    let f = fixture();
    let mut plain = f.setup.shared_search().unwrap();
    let up = sharedgrasp::iso_from_xyz_rpy([0.1, 0.4, 0.0], [0.0; 3]);
    let placements = f.setup.placements().unwrap();
    let upright = placements[0].pose;
    let pose = up * upright;
    assert_eq!(
        plain.query(&pose, &pose, Method::JO, 0).unwrap_err(),
        SearchError::NoModel(Method::JO)
    );
    let mut search = f.setup.shared_search_with_model(&f.model).unwrap();
    let tipped = sharedgrasp::iso_from_xyz_rpy([0.1, 0.4, 0.1], [0.3, 0.0, 0.0]) * upright;
    assert!(matches!(
        search.query(&pose, &tipped, Method::JR, 0),
        Err(SearchError::NotResting { which: "goal" })
    ));
    let mut nan = pose;
    nan.translation.x = f64::NAN;
    assert!(matches!(
        search.query(&nan, &pose, Method::A, 0),
        Err(SearchError::NotFinite { which: "initial" })
    ));
}

#[test]
fn table2_reports_every_predictor_with_scores_that_match_their_counts() {
    let f = fixture();
    let out = f.dir.join("table2");
    let r = run_experiment(
        Experiment::Table2,
        &f.loaded,
        &Default::default(),
        &out,
        Some(&f.dir.join("data")),
        false,
    )
    .unwrap();
    let text = std::fs::read_to_string(out.join("table2.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v, r.json);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 8, "J, D, L, F at two fractions");
    common::check_prf_rows(rows, 20.0);
    // the synthesised-pair comparison: J, D and L at each fraction, on the same pairs (so the
    // same positives), many more of them than d_test plans
    let synth = v["synthesised"].as_array().unwrap();
    assert_eq!(synth.len(), 6, "J, D, L at two fractions");
    common::check_prf_rows(synth, 20.0);
    let positives = |r: &serde_json::Value| r["tp"].as_u64().unwrap() + r["fn"].as_u64().unwrap();
    assert!(synth.iter().all(|r| positives(r) == positives(&synth[0])));
    let data = f.setup.planned(&f.dir.join("data")).unwrap();
    let planned = data.data.sets["d_test"].len() / 2;
    let pairs = v["synthesised_pairs"].as_u64().unwrap() as usize;
    assert!(
        pairs > 10 * planned,
        "{pairs} pairs against {planned} planned"
    );
    let md = std::fs::read_to_string(out.join("table2.md")).unwrap();
    assert!(md.contains("| J |") && md.contains("50% P"), "{md}");
    assert!(
        md.contains("pairs synthesised from the d_test poses"),
        "{md}"
    );
}

#[test]
fn shared_says_what_the_j_methods_predicted_and_answered() {
    let f = fixture();
    let planned = f.setup.planned(&f.dir.join("data")).unwrap();
    let set = &planned.data.sets["d_test"];
    let pose = |i: usize| serde_json::to_string(&set.poses[7 * i..7 * i + 7]).unwrap();
    let line = format!(
        "{{\"init\": {}, \"goal\": {}, \"method\": \"JO\"}}\n",
        pose(0),
        pose(1)
    );
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_sharedgrasp"))
        .args(["shared", "--scenario"])
        .arg(common::repo().join("scenarios/bottle_57.ron"))
        .arg("--model")
        .arg(&f.model)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    use std::io::Write;
    child
        .stdin
        .take()
        .unwrap()
        .write_all(line.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.starts_with("JO: ") && text.contains("predicted shared; answer "),
        "{text}"
    );
}

#[test]
fn bench_shared_prints_a_and_j_on_the_same_pairs() {
    // the fixture's scenario is bottle_57's object and grasps, so its model fits bottle_57.ron
    let f = fixture();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_sharedgrasp"))
        .args(["bench", "shared", "--scenario"])
        .arg(common::repo().join("scenarios/bottle_57.ron"))
        .arg("--model")
        .arg(&f.model)
        .args(["--pairs", "5", "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["candidates"], 57);
    assert_eq!(v["pairs"], 5);
    let (a, j) = (v["a_ms"].as_f64().unwrap(), v["j_ms"].as_f64().unwrap());
    assert!(a > 0.0 && j > 0.0);
    assert!((v["j_over_a"].as_f64().unwrap() - j / a).abs() < 1e-9);
    let (am, jm) = (
        v["a_median_ms"].as_f64().unwrap(),
        v["j_median_ms"].as_f64().unwrap(),
    );
    assert!(am > 0.0 && jm > 0.0);
    assert!((v["j_over_a_median"].as_f64().unwrap() - jm / am).abs() < 1e-9);
    // the energy pass is timed inside J^O's answer
    let pass = v["j_pass_median_ms"].as_f64().unwrap();
    assert!(pass > 0.0 && pass < jm, "pass {pass} ms, J^O {jm} ms");
}

#[test]
fn table1_gives_every_method_and_a_is_always_shared() {
    let l = common::edited_scenario(
        "table1_quick.ron",
        &[
            (
                "dataset: (train: 30000, test: 6000, validation: 6000, chunk: 100)",
                "dataset: (train: 2000, test: 400, validation: 400, chunk: 50)",
            ),
            (
                "learning: (hidden: [128, 128, 128], epochs: 30,",
                "learning: (hidden: [16, 16], epochs: 3,",
            ),
            (
                "experiment: (candidate_sets: [57, 109, 352], trials: 200)",
                "experiment: (candidate_sets: [20], trials: 4)",
            ),
        ],
        "table1_test.ron",
    );
    let out = std::env::temp_dir().join(format!("sg-table1-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let r = run_experiment(
        Experiment::Table1,
        &l,
        &Default::default(),
        &out,
        None,
        false,
    )
    .unwrap();
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("table1.json")).unwrap()).unwrap();
    assert_eq!(v, r.json);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4);
    for row in rows {
        let m = row["method"].as_str().unwrap();
        let pct = |k: &str| row[k].as_f64().unwrap();
        assert!((0.0..=100.0).contains(&pct("s_g")) && (0.0..=100.0).contains(&pct("s_m")));
        // S_G counts trials in quarters here
        assert!((pct("s_g") / 25.0).fract().abs() < 1e-9, "{row}");
        if pct("s_m") > 0.0 {
            assert!(pct("n") >= 1.0, "{row}");
        }
        // executed in physics: only planned tasks can put the object down, in quarters too
        assert!(pct("s_e") <= pct("s_m"), "{row}");
        assert!((pct("s_e") / 25.0).fract().abs() < 1e-9, "{row}");
        match m {
            "A" => assert_eq!(pct("s_g"), 100.0, "A picks among the shared: {row}"),
            "R" => assert!(row["t_ms"].is_null()),
            _ => assert!(pct("t_ms") > 0.0),
        }
    }
    assert!(r.markdown.contains("S_G") && r.markdown.contains("20: R"));
    assert!(r.markdown.contains("| S_E (%) |"), "{}", r.markdown);
}

#[test]
fn j_answers_do_not_depend_on_the_thread_count() {
    let f = fixture();
    let planned = f.setup.planned(&f.dir.join("data")).unwrap();
    let set = &planned.data.sets["d_test"];
    let run = |threads: usize| {
        common::on_threads(threads, || {
            let mut search = f.setup.shared_search_with_model(&f.model).unwrap();
            let specs: Vec<sharedgrasp::TaskSpec> = (0..set.len() / 2)
                .map(|k| sharedgrasp::TaskSpec {
                    init: sharedgrasp::dataset_pose(set, 2 * k).0,
                    goal: sharedgrasp::dataset_pose(set, 2 * k + 1).0,
                    method: if k % 2 == 0 { Method::JO } else { Method::JR },
                    seed: k as u64,
                })
                .collect();
            search
                .run_tasks(&specs, None)
                .into_iter()
                .map(|a| {
                    let mut a = a.unwrap().answer;
                    a.time_ms = 0.0;
                    a
                })
                .collect::<Vec<_>>()
        })
    };
    assert_eq!(run(1), run(2));
}
