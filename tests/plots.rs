//! `sharedgrasp plot` draws the figures from a small dataset and models, with the numbers
//! `evaluate` gives, and refuses missing inputs. (The figures drawn from hand-made data are the
//! unit tests of `src/plots/tests.rs`.)

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use sharedgrasp::{
    EnergyModel, GenerateOptions, ModelKind, Scores, Setup, evaluate_direct, evaluate_feasibility,
    evaluate_joint_and_conjunction, fit,
};

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sg-plots-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Checks the PNG at `path` has `size` and is not blank: a good share of non-white pixels in
/// several colours.
fn assert_drawn(path: &Path, size: (u32, u32)) {
    let (w, h, rgb) = common::png_rgb(path);
    assert_eq!((w, h), size, "{}", path.display());
    let pixels: Vec<&[u8]> = rgb.chunks_exact(3).collect();
    let inked = pixels.iter().filter(|p| **p != [255, 255, 255]).count();
    assert!(
        inked * 50 > pixels.len(),
        "{}: only {inked} of {} pixels drawn",
        path.display(),
        pixels.len()
    );
    let mut colours: Vec<&[u8]> = pixels.clone();
    colours.sort();
    colours.dedup();
    assert!(
        colours.len() > 5,
        "{}: {} colours",
        path.display(),
        colours.len()
    );
}

/// Checks the SVG at `path` is one well-formed-looking document holding `texts`.
fn assert_svg(path: &Path, texts: &[&str]) -> String {
    let s = std::fs::read_to_string(path).unwrap();
    assert!(
        s.trim_start().starts_with("<svg"),
        "{}",
        &s[..80.min(s.len())]
    );
    assert!(s.trim_end().ends_with("</svg>"));
    assert_eq!(s.matches('<').count(), s.matches('>').count());
    for t in texts {
        assert!(s.contains(t), "{} lacks {t:?}", path.display());
    }
    s
}

fn run(args: &[&str], envs: &[(&str, &str)]) -> std::process::Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_sharedgrasp"));
    c.args(args);
    for (k, v) in envs {
        c.env(k, v);
    }
    c.output().unwrap()
}

fn json_of(out: &std::process::Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn plot_timing_reads_table1_and_bench_files_with_or_without_a_font() {
    let dir = temp("timing-cli");
    std::fs::create_dir_all(&dir).unwrap();
    let t1 = dir.join("table1.json");
    std::fs::write(
        &t1,
        r#"{"rows": [{"candidates": 57, "method": "R", "t_ms": null},
            {"candidates": 57, "method": "A", "t_ms": 2.5}, {"candidates": 57, "method": "JO", "t_ms": 0.5},
            {"candidates": 109, "method": "A", "t_ms": 5.0}, {"candidates": 109, "method": "JO", "t_ms": 0.7}]}"#,
    )
    .unwrap();
    let bench = dir.join("bench.json");
    std::fs::write(&bench, r#"{"candidates": 352, "a_ms": 16.0, "j_ms": 1.5}"#).unwrap();
    let (t1s, bs) = (t1.to_str().unwrap(), bench.to_str().unwrap());
    for (font, sub) in [(None, "font"), (Some("none"), "nofont")] {
        let out_dir = dir.join(sub);
        let envs: Vec<(&str, &str)> = font.map(|f| ("SHAREDGRASP_FONT", f)).into_iter().collect();
        let out = run(
            &[
                "plot",
                "timing",
                "--out",
                out_dir.to_str().unwrap(),
                "--table1",
                t1s,
                bs,
                "--json",
            ],
            &envs,
        );
        let v = json_of(&out);
        assert_eq!(v["plot"], "timing");
        assert_eq!(v["series"][0]["method"], "A");
        assert_eq!(
            v["series"][0]["points"],
            serde_json::json!([[57, 2.5], [109, 5.0], [352, 16.0]])
        );
        assert_eq!(v["series"][1]["points"][2], serde_json::json!([352, 1.5]));
        assert_drawn(&out_dir.join("timing.png"), (760, 540));
        // the SVG keeps its text either way
        assert_svg(&out_dir.join("timing.svg"), &["J^O", "grasp candidates"]);
        if font.is_some() {
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(err.contains("drawn without text"), "{err}");
        }
    }

    // a missing or unreadable input names its file
    let missing = dir.join("nope.json");
    let out = run(
        &[
            "plot",
            "timing",
            "--out",
            dir.to_str().unwrap(),
            "--table1",
            missing.to_str().unwrap(),
        ],
        &[],
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("nope.json"));
    std::fs::write(&missing, "{\"rows\": 3}").unwrap();
    let out = run(
        &[
            "plot",
            "timing",
            "--out",
            dir.to_str().unwrap(),
            "--table1",
            missing.to_str().unwrap(),
        ],
        &[],
    );
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("nope.json") && err.contains("table1.json"),
        "{err}"
    );
    let out = run(&["plot", "timing", "--out", dir.to_str().unwrap()], &[]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--table1"));
}

/// A tiny bottle-57 dataset with every split, a feasibility and a pair model.
struct Fixture {
    setup: Setup,
    scenario: PathBuf,
    data: PathBuf,
    model: PathBuf,
    pair: PathBuf,
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let dir = temp("fixture");
        std::fs::create_dir_all(&dir).unwrap();
        let edits = [
            (
                "dataset: (train: 40000, test: 10000, validation: 6000, d_train: 40000, d_test: 10000, d_validation: 6000, chunk: 100)",
                "dataset: (train: 2850, test: 1140, validation: 1140, d_train: 1140, d_test: 1140, d_validation: 1140, chunk: 50)",
            ),
            (
                "learning: (hidden: [128, 64, 64], epochs: 60,",
                "learning: (hidden: [16, 16], epochs: 4, batch: 256,",
            ),
        ];
        let loaded = common::edited_scenario("table2_quick.ron", &edits, "plots_test.ron");
        // the edits change only the dataset's sizes and the training: the bundled scenario has
        // the same grasps and placements, so the CLI reads the fixture's data and models with it
        let scenario = common::repo().join("scenarios/table2_quick.ron");
        let data = dir.join("data");
        let setup = Setup::build(&loaded, &Default::default()).unwrap();
        let opts = GenerateOptions::default();
        setup.generate_dataset(&loaded.scenario.dataset, &data, &opts).unwrap();
        let planned = setup.planned(&data).unwrap();
        let fit = |kind, name: &str| {
            let m = fit(&planned, kind, 1.0, &loaded.scenario.learning, false).unwrap();
            let p = dir.join(name);
            m.save(&p).unwrap();
            p
        };
        let model = fit(ModelKind::Feasibility, "model.safetensors");
        let pair = fit(ModelKind::Pair, "pair.safetensors");
        Fixture {
            setup,
            scenario,
            data,
            model,
            pair,
        }
    })
}

fn args<'a>(f: &'a Fixture, what: &'a str, out: &'a Path) -> Vec<&'a str> {
    vec![
        "plot",
        what,
        "--scenario",
        f.scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]
}

fn scores_of(v: &serde_json::Value) -> Scores {
    serde_json::from_value(v.clone()).unwrap()
}

#[test]
fn plot_pr_scores_each_predictor_as_evaluate_does() {
    let f = fixture();
    let out = temp("pr-cli");
    let mut a = args(f, "pr", &out);
    let (data, model, pair) = (
        f.data.to_str().unwrap(),
        f.model.to_str().unwrap(),
        f.pair.to_str().unwrap(),
    );
    a.extend(["--data", data, "--model", model, "--pair-model", pair]);
    let v = json_of(&run(&a, &[]));
    let files: Vec<&str> = v["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap())
        .collect();
    assert_eq!(files.len(), 2);
    assert_drawn(Path::new(files[0]), (720, 620));
    assert_svg(
        Path::new(files[1]),
        &["J: AUC", "D: AUC", "L: AUC", "F: AUC"],
    );

    let planned = f.setup.planned(&f.data).unwrap();
    let fm = EnergyModel::load(&f.model, None).unwrap();
    let dm = EnergyModel::load(&f.pair, None).unwrap();
    let g = &planned.grasps;
    let (j, l) =
        evaluate_joint_and_conjunction(&fm, g.into(), &planned.data.sets["d_test"]).unwrap();
    let d = evaluate_direct(&dm, g.into(), &planned.data.sets["d_test"]).unwrap();
    let fe = evaluate_feasibility(&fm, g.into(), &planned.data.sets["test"]).unwrap();
    let curves = v["curves"].as_array().unwrap();
    let names: Vec<&str> = curves
        .iter()
        .map(|c| c["predictor"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["J", "D", "L", "F"]);
    for (c, want) in curves.iter().zip([j, d, l, fe]) {
        let got = scores_of(&c["operating"]);
        assert_eq!(
            (got.tp, got.fp, got.fn_),
            (want.tp, want.fp, want.fn_),
            "{c}"
        );
        let auc = c["auc"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&auc), "{c}");
    }
    assert_eq!(
        curves[0]["threshold"].as_f64().unwrap(),
        fm.meta.thresholds.h_s
    );
    assert_eq!(
        curves[2]["threshold"].as_f64().unwrap(),
        fm.meta.thresholds.h_f
    );
    assert_eq!(
        curves[1]["threshold"].as_f64().unwrap(),
        dm.meta.thresholds.h_s
    );

    // same inputs, same files
    let png = std::fs::read(files[0]).unwrap();
    json_of(&run(&a, &[]));
    assert_eq!(std::fs::read(files[0]).unwrap(), png);

    // what pr cannot start without
    let bare = args(f, "pr", &out);
    let o = run(&bare, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("needs --model"));
    let mut no_data = bare.clone();
    no_data.extend(["--model", model]);
    let o = run(&no_data, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("needs --data"));
    // the pair model where the feasibility model belongs
    let mut swapped = bare.clone();
    swapped.extend(["--data", data, "--model", pair]);
    let o = run(&swapped, &[]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("pair.safetensors") && err.contains("feasibility"),
        "{err}"
    );
}

#[test]
fn plot_thresholds_marks_the_models_thresholds_near_their_best_f1() {
    let f = fixture();
    let out = temp("thresholds-cli");
    let mut a = args(f, "thresholds", &out);
    a.extend([
        "--data",
        f.data.to_str().unwrap(),
        "--model",
        f.model.to_str().unwrap(),
    ]);
    let v = json_of(&run(&a, &[]));
    assert_drawn(&out.join("thresholds.png"), (1120, 480));
    assert_svg(&out.join("thresholds.svg"), &["h_f = ", "h_s = "]);
    let fm = EnergyModel::load(&f.model, None).unwrap();
    let curves = v["curves"].as_array().unwrap();
    assert_eq!(
        curves[0]["chosen"].as_f64().unwrap(),
        fm.meta.thresholds.h_f
    );
    assert_eq!(
        curves[1]["chosen"].as_f64().unwrap(),
        fm.meta.thresholds.h_s
    );
    for c in curves {
        // the model picked its thresholds by best F1 on these very samples
        let (at, best) = (scores_of(&c["at_chosen"]), scores_of(&c["best"]["scores"]));
        assert!(best.f1 >= at.f1 && best.f1 - at.f1 < 0.02, "{c}");
    }
}

#[test]
fn plot_energy_maps_one_grasp_against_its_true_feasibility() {
    let f = fixture();
    let out = temp("energy-cli");
    let mut a = args(f, "energy", &out);
    a.extend([
        "--model",
        f.model.to_str().unwrap(),
        "--grasp",
        "50",
        "--yaw",
        "-30",
        "--cells",
        "10",
        "--threads",
        "2",
    ]);
    let v = json_of(&run(&a, &[]));
    assert_drawn(&out.join("energy.png"), (1320, 560));
    assert_svg(&out.join("energy.svg"), &["grasp 50", "yaw -30.0 deg"]);
    let cells = v["cells"].as_array().unwrap();
    let n = cells[0].as_u64().unwrap() * cells[1].as_u64().unwrap();
    assert_eq!(cells[0].as_u64().unwrap(), 10);
    assert!(v["feasible_cells"].as_u64().unwrap() <= n);
    assert!((0.0..=1.0).contains(&v["agreement"].as_f64().unwrap()));
    assert!((0.0..=1.0).contains(&v["workspace_agreement"].as_f64().unwrap()));
    assert!((v["yaw_deg"].as_f64().unwrap() + 30.0).abs() < 1e-9);

    // without --grasp: the model's favourite, a valid id
    let mut a = args(f, "energy", &out);
    a.extend(["--model", f.model.to_str().unwrap(), "--cells", "6"]);
    let v = json_of(&run(&a, &[]));
    assert!(v["grasp"].as_u64().unwrap() < 57, "{v}");

    let mut bad = args(f, "energy", &out);
    bad.extend(["--model", f.model.to_str().unwrap(), "--grasp", "57"]);
    let o = run(&bad, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--grasp 57"));
}
