//! The command line's contracts, through the built binary: output formats, agreement with the
//! library, and exit code 2 with one line on stderr naming the culprit for bad input.

mod common;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use common::{nova2, repo};
use serde_json::Value;
use sharedgrasp::{
    CollisionQuery, IkKind, IkSolver, LoadedScenario, NumericOptions, PackageMap, Setup,
    iso_from_array, iso_to_array, pose_error,
};

/// What one run of the binary left behind.
#[derive(Debug)]
struct Out {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

/// Runs `sharedgrasp ARGS` in the repository root with `stdin` piped in.
fn run_binary(args: &[&str], stdin: &[u8]) -> std::process::Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_sharedgrasp"))
        .args(args)
        .current_dir(repo())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    let mut pipe = child.stdin.take().expect("stdin is piped");
    let input = stdin.to_vec();
    // a separate writer keeps a full stdout pipe from deadlocking us; a process that exits
    // before reading (a bad file) closes the pipe, which is fine
    let writer = std::thread::spawn(move || {
        let _ = pipe.write_all(&input);
    });
    let out = child.wait_with_output().expect("the binary runs");
    writer.join().expect("stdin writer");
    out
}

/// Runs `sharedgrasp ARGS` with `stdin`; its output must be UTF-8.
fn sg(args: &[&str], stdin: &str) -> Out {
    let out = run_binary(args, stdin.as_bytes());
    Out {
        code: out.status.code(),
        stdout: String::from_utf8(out.stdout).expect("stdout is UTF-8"),
        stderr: String::from_utf8(out.stderr).expect("stderr is UTF-8"),
    }
}

/// Asserts exit code 0 and returns stdout.
fn ok(o: Out) -> String {
    assert_eq!(o.code, Some(0), "expected success: {o:#?}");
    assert!(!o.stderr.contains("panicked"), "{o:#?}");
    o.stdout
}

/// Asserts the bad-input contract: exit code 2, no panic, exactly one stderr line, containing
/// every needle. Returns that line.
fn bad_input(o: &Out, needles: &[&str]) -> String {
    assert_eq!(o.code, Some(2), "expected exit code 2: {o:#?}");
    assert!(
        !o.stderr.contains("panicked"),
        "the binary panicked: {o:#?}"
    );
    let lines: Vec<&str> = o.stderr.lines().collect();
    assert_eq!(lines.len(), 1, "expected exactly one stderr line: {o:#?}");
    for n in needles {
        assert!(
            lines[0].contains(n),
            "stderr should mention {n:?}: {:?}",
            lines[0]
        );
    }
    lines[0].to_string()
}

/// A fresh, empty folder for one test.
fn tmp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sharedgrasp-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp folder");
    d
}

fn s(p: &Path) -> &str {
    p.to_str().expect("UTF-8 path")
}

fn urdf_path() -> PathBuf {
    repo().join("assets/robots/nova2/nova2.urdf")
}

fn quickstart() -> PathBuf {
    repo().join("scenarios/quickstart.ron")
}

/// Our Nova2 URDF with one piece of text replaced (which must be there).
fn nova2_with(from: &str, to: &str) -> String {
    let text = std::fs::read_to_string(urdf_path()).expect("Nova2 URDF");
    assert!(text.contains(from), "the Nova2 URDF contains {from:?}");
    text.replacen(from, to, 1)
}

/// The collision element of Link6, the one the mesh tests replace.
const LINK6_GEOMETRY: &str =
    r#"<geometry><cylinder radius="0.03550" length="0.03640"/></geometry>"#;

fn json_lines(stdout: &str) -> Vec<Value> {
    stdout
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("not JSON ({e}): {l:?}")))
        .collect()
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap_or_else(|| panic!("not a number: {x}")))
        .collect()
}

fn json_array(v: &[f64]) -> String {
    serde_json::to_string(v).unwrap()
}

fn dist2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum()
}

const HOME: [f64; 6] = [0.0, 0.4684, -1.3719, 0.0, 1.7695, 0.0];

/// Configurations inside the limits, away from singularities.
const CONFIGS: [[f64; 6]; 4] = [
    [0.1, 0.2, 0.3, 0.4, 0.5, 0.6],
    [1.0, -0.5, 1.2, -0.3, 0.8, 2.0],
    [-2.0, 0.7, -1.5, 1.0, -1.2, 0.3],
    HOME,
];

/// Runs `fk --json` on the configurations; returns the pose lines as the binary wrote them.
fn fk_poses(qs: &[[f64; 6]]) -> Vec<Vec<f64>> {
    let input: String = qs.iter().map(|q| json_array(q) + "\n").collect();
    let out = ok(sg(&["fk", "--robot", s(&urdf_path()), "--json"], &input));
    json_lines(&out)
        .iter()
        .map(|v| numbers(&v["pose"]))
        .collect()
}

// ---------------------------------------------------------------------------------------------
// fk

#[test]
fn fk_json_matches_the_library() {
    let r = nova2();
    let mut qs = vec![[0.0; 6]];
    qs.extend_from_slice(&CONFIGS);
    let input: String = qs.iter().map(|q| json_array(q) + "\n").collect();
    let out = ok(sg(&["fk", "--robot", s(&urdf_path()), "--json"], &input));
    let lines = json_lines(&out);
    assert_eq!(lines.len(), qs.len(), "one line per input line: {out}");
    for (q, line) in qs.iter().zip(&lines) {
        let obj = line.as_object().expect("an object");
        assert_eq!(obj.len(), 1, "only a pose: {line}");
        let got = numbers(&line["pose"]);
        assert_eq!(got.len(), 7, "[x, y, z, qx, qy, qz, qw]: {line}");
        let want = iso_to_array(&r.chain.tip_pose(q));
        for (g, w) in got.iter().zip(want) {
            assert!(
                (g - w).abs() < 1e-9,
                "q = {q:?}: CLI {got:?}, library {want:?}"
            );
        }
        assert!(got[6] >= 0.0, "qw >= 0: {got:?}");
    }
}

#[test]
fn fk_skips_blank_lines() {
    let input = "\n[0, 0, 0, 0, 0, 0]\n\n   \n[0.1, 0.2, 0.3, 0.4, 0.5, 0.6]\n\n";
    let out = ok(sg(&["fk", "--robot", s(&urdf_path()), "--json"], input));
    let lines = json_lines(&out);
    assert_eq!(lines.len(), 2, "blank lines give no output: {out}");
    let r = nova2();
    let want = iso_to_array(&r.chain.tip_pose(&[0.1, 0.2, 0.3, 0.4, 0.5, 0.6]));
    for (g, w) in numbers(&lines[1]["pose"]).iter().zip(want) {
        assert!((g - w).abs() < 1e-9);
    }
}

#[test]
fn fk_empty_input_is_empty_output() {
    let out = ok(sg(&["fk", "--robot", s(&urdf_path()), "--json"], ""));
    assert_eq!(out, "");
}

// ---------------------------------------------------------------------------------------------
// ik

/// Runs `ik --json` with extra arguments on pose lines; returns each line's solutions.
fn ik(extra: &[&str], poses: &[Vec<f64>]) -> Vec<Vec<Vec<f64>>> {
    let input: String = poses.iter().map(|p| json_array(p) + "\n").collect();
    let robot = urdf_path();
    let mut args = vec!["ik", "--robot", s(&robot), "--json"];
    args.extend_from_slice(extra);
    let out = ok(sg(&args, &input));
    let lines = json_lines(&out);
    assert_eq!(lines.len(), poses.len(), "one line per pose: {out}");
    lines
        .iter()
        .map(|l| {
            let obj = l.as_object().expect("an object");
            assert_eq!(obj.len(), 1, "only solutions: {l}");
            l["solutions"]
                .as_array()
                .unwrap_or_else(|| panic!("solutions is an array: {l}"))
                .iter()
                .map(numbers)
                .collect()
        })
        .collect()
}

/// Every solution reaches the pose within the tolerances, lies in the limits, and the list is
/// sorted by distance to `seed`.
fn check_solutions(pose: &[f64], sols: &[Vec<f64>], seed: &[f64], tol_m: f64, tol_rad: f64) {
    let r = nova2();
    let target = iso_from_array(pose).expect("a valid pose");
    let mut prev = -1.0;
    for q in sols {
        assert_eq!(q.len(), 6, "{q:?}");
        assert!(r.chain.within_limits(q), "{q:?} outside the limits");
        let (dp, dr) = pose_error(&r.chain.tip_pose(q), &target);
        assert!(
            dp < tol_m && dr < tol_rad,
            "FK({q:?}) is {dp:e} m, {dr:e} rad off {pose:?}"
        );
        let d = dist2(q, seed);
        assert!(
            d >= prev - 1e-12,
            "not sorted by distance to {seed:?}: {sols:?}"
        );
        prev = d;
    }
}

#[test]
fn ik_analytic_solutions_reach_the_fk_pose() {
    let poses = fk_poses(&CONFIGS);
    let all = ik(&["--solver", "analytic"], &poses);
    let r = nova2();
    let solver = IkSolver::new(&r.chain, IkKind::Analytic, NumericOptions::default()).unwrap();
    for ((q, pose), sols) in CONFIGS.iter().zip(&poses).zip(&all) {
        assert!(!sols.is_empty(), "FK of {q:?} is reachable");
        check_solutions(pose, sols, &[0.0; 6], 1e-9, 1e-9);
        // the configuration that made the pose is among them, up to whole turns
        assert!(
            sols.iter().any(|sol| sol.iter().zip(q).all(|(a, b)| {
                let d = (a - b).rem_euclid(std::f64::consts::TAU);
                !(1e-6..=std::f64::consts::TAU - 1e-6).contains(&d)
            })),
            "{q:?} is not among {sols:?}"
        );
        // and the CLI answers what the library answers
        let lib = solver.solve(&r.chain, &iso_from_array(pose).unwrap(), &[0.0; 6]);
        assert_eq!(lib.len(), sols.len(), "CLI {sols:?}, library {lib:?}");
        for (a, b) in lib.iter().zip(sols) {
            assert!(dist2(a, b) < 1e-20, "CLI {sols:?}, library {lib:?}");
        }
    }
}

#[test]
fn ik_numeric_solutions_reach_the_fk_pose() {
    let poses = fk_poses(&CONFIGS);
    let all = ik(&["--solver", "numeric"], &poses);
    for ((q, pose), sols) in CONFIGS.iter().zip(&poses).zip(&all) {
        assert!(!sols.is_empty(), "FK of {q:?} is reachable");
        check_solutions(pose, sols, &[0.0; 6], 1e-5, 1e-4);
    }
}

#[test]
fn ik_auto_is_analytic_for_nova2() {
    let poses = fk_poses(&CONFIGS);
    let auto = ik(&[], &poses);
    let analytic = ik(&["--solver", "analytic"], &poses);
    assert_eq!(auto, analytic);
    let explicit = ik(&["--solver", "auto"], &poses);
    assert_eq!(explicit, analytic);
}

#[test]
fn ik_unreachable_pose_has_no_solutions() {
    let far = vec![3.0, 0.0, 0.3, 0.0, 0.0, 0.0, 1.0];
    for solver in ["analytic", "numeric", "auto"] {
        let out = ok(sg(
            &[
                "ik",
                "--robot",
                s(&urdf_path()),
                "--json",
                "--solver",
                solver,
            ],
            &(json_array(&far) + "\n"),
        ));
        let lines = json_lines(&out);
        assert_eq!(lines.len(), 1, "{solver}: {out}");
        assert_eq!(lines[0], serde_json::json!({ "solutions": [] }), "{solver}");
    }
}

#[test]
fn ik_skips_blank_lines() {
    let poses = fk_poses(&CONFIGS[..2]);
    let input = format!(
        "\n{}\n\n  \n{}\n",
        json_array(&poses[0]),
        json_array(&poses[1])
    );
    let out = ok(sg(&["ik", "--robot", s(&urdf_path()), "--json"], &input));
    assert_eq!(json_lines(&out).len(), 2, "{out}");
}

/// The seed as the command line takes it: comma-separated, full precision.
fn seed_arg(q: &[f64]) -> String {
    q.iter()
        .map(|v| format!("{v:?}"))
        .collect::<Vec<_>>()
        .join(",")
}

#[test]
fn ik_seed_config_with_negative_values_sorts_the_solutions() {
    let poses = fk_poses(&CONFIGS);
    let seed = [-0.1, 0.2, -0.3, 0.4, -0.5, 0.6];
    let arg = seed_arg(&seed);
    let joined = format!("--seed-config={arg}");
    let with_eq = ik(&["--solver", "analytic", &joined], &poses);
    let separate = ik(&["--solver", "analytic", "--seed-config", &arg], &poses);
    assert_eq!(with_eq, separate, "both spellings of --seed-config agree");
    for (pose, sols) in poses.iter().zip(&with_eq) {
        assert!(!sols.is_empty());
        check_solutions(pose, sols, &seed, 1e-9, 1e-9);
    }
    let numeric = ik(&["--solver", "numeric", "--seed-config", &arg], &poses);
    for (pose, sols) in poses.iter().zip(&numeric) {
        check_solutions(pose, sols, &seed, 1e-5, 1e-4);
    }
}

#[test]
fn ik_seed_config_changes_which_solution_comes_first() {
    let poses = fk_poses(&CONFIGS[1..2]);
    let default = ik(&["--solver", "analytic"], &poses).remove(0);
    assert!(
        default.len() >= 2,
        "this pose has several solutions: {default:?}"
    );
    let last = default.last().unwrap().clone();
    assert!(
        last.iter().any(|v| *v < 0.0),
        "the test wants a negative seed value: {last:?}"
    );
    let arg = seed_arg(&last);
    let joined = format!("--seed-config={arg}");
    for args in [
        vec!["--solver", "analytic", joined.as_str()],
        vec!["--solver", "analytic", "--seed-config", arg.as_str()],
    ] {
        let sols = ik(&args, &poses).remove(0);
        assert_eq!(sols.len(), default.len(), "{args:?}");
        assert!(
            dist2(&sols[0], &last) < 1e-18,
            "{args:?}: {last:?} first, got {sols:?}"
        );
        check_solutions(&poses[0], &sols, &last, 1e-9, 1e-9);
    }
}

#[test]
fn ik_seed_config_of_the_wrong_length_is_refused() {
    let out = sg(
        &[
            "ik",
            "--robot",
            s(&urdf_path()),
            "--json",
            "--seed-config=-0.1,0.2",
        ],
        "",
    );
    bad_input(&out, &["--seed-config"]);
}

// ---------------------------------------------------------------------------------------------
// check-collision

/// What the library says about `q` in the quickstart scene: the pair's names, or None.
fn library_check(q: &[f64], jaw: Option<f64>) -> Option<[String; 2]> {
    let loaded = LoadedScenario::load(&quickstart()).expect("quickstart loads");
    let setup = Setup::build(&loaded, &PackageMap::default()).expect("set-up");
    let jaw = jaw.unwrap_or(setup.gripper.params.jaw_max);
    let world = &setup.world;
    world
        .check(&CollisionQuery {
            margin: loaded.scenario.collision.margin,
            ..CollisionQuery::robot(q, jaw)
        })
        .map(|h| {
            [
                world.body_name(h.a).to_string(),
                world.body_name(h.b).to_string(),
            ]
        })
}

fn check_collision(input: &str) -> Vec<Value> {
    let out = ok(sg(
        &["check-collision", "--scenario", s(&quickstart()), "--json"],
        input,
    ));
    json_lines(&out)
}

fn verdict(v: &Value) -> Option<[String; 2]> {
    let obj = v.as_object().expect("an object");
    assert_eq!(obj.len(), 2, "free and pair only: {v}");
    let free = v["free"]
        .as_bool()
        .unwrap_or_else(|| panic!("free is a bool: {v}"));
    if free {
        assert!(v["pair"].is_null(), "a free configuration has no pair: {v}");
        None
    } else {
        let p = v["pair"]
            .as_array()
            .unwrap_or_else(|| panic!("pair is an array: {v}"));
        assert_eq!(p.len(), 2, "{v}");
        Some([0, 1].map(|i| p[i].as_str().expect("names").to_string()))
    }
}

/// Joint 2 folds the arm down into the table.
const FOLDED: [f64; 6] = [0.0, 2.0, 0.0, 0.0, 0.0, 0.0];

#[test]
fn check_collision_home_is_free() {
    assert_eq!(
        library_check(&HOME, None),
        None,
        "the library agrees home is free"
    );
    let input = format!(
        "{}\n{{\"q\": {}, \"jaw\": 0.05}}\n{{\"q\": {}}}\n",
        json_array(&HOME),
        json_array(&HOME),
        json_array(&HOME)
    );
    let lines = check_collision(&input);
    assert_eq!(lines.len(), 3);
    for l in &lines {
        assert_eq!(verdict(l), None, "{l}");
        assert_eq!(*l, serde_json::json!({ "free": true, "pair": null }));
    }
}

#[test]
fn check_collision_folded_arm_hits_the_table() {
    let lib = library_check(&FOLDED, None).expect("the library finds the folded arm in collision");
    let input = format!(
        "{}\n{{\"q\": {}, \"jaw\": 0.05}}\n",
        json_array(&FOLDED),
        json_array(&FOLDED)
    );
    let lines = check_collision(&input);
    assert_eq!(lines.len(), 2);
    let link_names: Vec<String> = nova2().chain.links.iter().map(|l| l.name.clone()).collect();
    for l in &lines {
        let pair = verdict(l).unwrap_or_else(|| panic!("folded arm reported free: {l}"));
        assert!(
            pair.iter().any(|n| n == "table" || link_names.contains(n)),
            "pair names the table or a link: {pair:?}"
        );
    }
    assert_eq!(verdict(&lines[0]), Some(lib), "CLI and library agree");
    assert_eq!(verdict(&lines[1]), library_check(&FOLDED, Some(0.05)));
}

#[test]
fn check_collision_agrees_with_the_library() {
    let qs: Vec<(Vec<f64>, Option<f64>)> = vec![
        (HOME.to_vec(), None),
        (FOLDED.to_vec(), Some(0.02)),
        (vec![0.0; 6], None),
        (vec![0.0, -2.0, 0.0, 0.0, 0.0, 0.0], None),
        (vec![0.5, 1.0, 2.5, 0.0, 1.0, 0.0], Some(0.0)),
        (vec![0.0, 0.3, -2.7, 0.0, 0.0, 0.0], None),
    ];
    let input: String = qs
        .iter()
        .map(|(q, jaw)| match jaw {
            None => json_array(q) + "\n\n",
            Some(w) => format!("{{\"q\": {}, \"jaw\": {w}}}\n", json_array(q)),
        })
        .collect();
    let lines = check_collision(&input);
    assert_eq!(lines.len(), qs.len(), "one line per non-blank input line");
    for ((q, jaw), l) in qs.iter().zip(&lines) {
        assert_eq!(
            verdict(l),
            library_check(q, *jaw),
            "q = {q:?}, jaw = {jaw:?}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// run

#[test]
fn run_json_and_report_file_agree() {
    let dir = tmp_dir("run-out");
    let out = ok(sg(
        &["run", s(&quickstart()), "--json", "--out", s(&dir)],
        "",
    ));
    assert_eq!(out.lines().count(), 1, "one JSON object: {out}");
    let printed: Value = serde_json::from_str(&out).expect("stdout is JSON");
    let file = std::fs::read_to_string(dir.join("report.json")).expect("report.json written");
    let written: Value = serde_json::from_str(&file).expect("report.json is JSON");
    assert_eq!(
        printed, written,
        "stdout and report.json hold the same report"
    );
    let targets = printed["targets"].as_array().expect("a targets array");
    let loaded = LoadedScenario::load(&quickstart()).unwrap();
    assert_eq!(targets.len(), loaded.scenario.targets.len());
    for (t, spec) in targets.iter().zip(&loaded.scenario.targets) {
        assert_eq!(t["name"].as_str(), spec.name.as_deref(), "{t}");
        assert!(t["status"].is_string(), "{t}");
    }
    // the plan stage: a summary per pair in the report, the trajectories in plans.json, each
    // from the seed configuration, with the shared stage's pick when it planned first time
    let plans: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("plans.json")).unwrap()).unwrap();
    let plans = plans.as_array().unwrap();
    let summaries = printed["plans"].as_array().unwrap();
    assert_eq!(plans.len(), loaded.scenario.sampling.pairs);
    assert_eq!(summaries.len(), plans.len());
    let start = Setup::build(&loaded, &PackageMap::default())
        .unwrap()
        .seed_config;
    for (p, sum) in plans.iter().zip(summaries) {
        assert_eq!(p["success"], sum["success"]);
        if p["success"] == true {
            let points = p["trajectory"]["points"].as_array().unwrap();
            assert_eq!(points.len() as u64, sum["points"].as_u64().unwrap());
            assert!(dist2(&numbers(&points[0]["positions"]), &start) < 1e-18);
        }
    }
    assert!(plans.iter().any(|p| p["success"] == true), "{plans:?}");
}

#[test]
fn run_text_prints_a_summary() {
    let out = ok(sg(&["run", s(&quickstart()), "--threads", "1"], ""));
    assert!(
        out.lines().any(|l| l.contains("targets feasible")),
        "summary line: {out}"
    );
}

// ---------------------------------------------------------------------------------------------
// bad input: exit code 2, one stderr line naming the culprit, no panic

#[test]
fn missing_urdf_is_bad_input() {
    let p = tmp_dir("missing-urdf").join("nowhere.urdf");
    for cmd in ["fk", "ik"] {
        let out = sg(&[cmd, "--robot", s(&p), "--json"], "[0, 0, 0, 0, 0, 0]\n");
        bad_input(&out, &[s(&p)]);
    }
}

#[test]
fn malformed_urdf_is_bad_input() {
    let dir = tmp_dir("malformed-urdf");
    let p = dir.join("broken.urdf");
    std::fs::write(&p, "<robot name='x'><link").unwrap();
    let out = sg(&["fk", "--robot", s(&p), "--json"], "[0, 0, 0, 0, 0, 0]\n");
    bad_input(&out, &[s(&p)]);
}

#[test]
fn missing_parent_link_names_the_joint() {
    let dir = tmp_dir("missing-parent");
    let p = dir.join("arm.urdf");
    std::fs::write(
        &p,
        nova2_with(r#"<parent link="Link3"/>"#, r#"<parent link="nope"/>"#),
    )
    .unwrap();
    let out = sg(&["fk", "--robot", s(&p), "--json"], "[0, 0, 0, 0, 0, 0]\n");
    bad_input(&out, &[s(&p), "joint4", "nope"]);
}

#[test]
fn dae_collision_mesh_names_the_link() {
    let dir = tmp_dir("dae");
    let p = dir.join("arm.urdf");
    std::fs::write(
        &p,
        nova2_with(
            LINK6_GEOMETRY,
            r#"<geometry><mesh filename="link6.dae"/></geometry>"#,
        ),
    )
    .unwrap();
    let out = sg(&["fk", "--robot", s(&p), "--json"], "[0, 0, 0, 0, 0, 0]\n");
    bad_input(&out, &[s(&p), "Link6", "dae"]);
}

#[test]
fn unknown_package_names_the_package() {
    let dir = tmp_dir("unknown-package");
    let p = dir.join("arm.urdf");
    std::fs::write(
        &p,
        nova2_with(
            LINK6_GEOMETRY,
            r#"<geometry><mesh filename="package://mystery_pkg/meshes/link6.stl"/></geometry>"#,
        ),
    )
    .unwrap();
    let out = sg(&["fk", "--robot", s(&p), "--json"], "[0, 0, 0, 0, 0, 0]\n");
    bad_input(&out, &[s(&p), "mystery_pkg"]);
}

/// A URDF whose Link6 collision mesh is a binary STL promising 1000 triangles but holding 2, and
/// a scenario using it. Returns (scenario, STL).
fn truncated_stl_scenario(name: &str) -> (PathBuf, PathBuf) {
    let dir = tmp_dir(name);
    let stl = dir.join("link6_truncated.stl");
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&1000u32.to_le_bytes());
    b.extend_from_slice(&[0u8; 100]);
    std::fs::write(&stl, b).unwrap();
    std::fs::write(
        dir.join("arm.urdf"),
        nova2_with(
            LINK6_GEOMETRY,
            r#"<geometry><mesh filename="link6_truncated.stl"/></geometry>"#,
        ),
    )
    .unwrap();
    let scenario = dir.join("scene.ron");
    std::fs::write(&scenario, r#"(robot: (urdf: "arm.urdf"))"#).unwrap();
    (scenario, stl)
}

#[test]
fn truncated_stl_names_the_file_in_check_collision() {
    let (scenario, stl) = truncated_stl_scenario("stl-check");
    let out = sg(
        &["check-collision", "--scenario", s(&scenario), "--json"],
        "[0, 0, 0, 0, 0, 0]\n",
    );
    bad_input(&out, &[s(&stl)]);
}

#[test]
fn truncated_stl_names_the_file_in_run() {
    let (scenario, stl) = truncated_stl_scenario("stl-run");
    let out = sg(&["run", s(&scenario), "--json"], "");
    bad_input(&out, &[s(&stl)]);
}

#[test]
fn fk_wrong_length_names_the_stdin_line() {
    let input = "[0, 0, 0, 0, 0, 0]\n\n[0, 0, 0, 0, 0]\n";
    let out = sg(&["fk", "--robot", s(&urdf_path()), "--json"], input);
    // the line number counts the blank line
    bad_input(&out, &["<stdin>:3", "5"]);
}

#[test]
fn fk_non_numbers_name_the_stdin_line() {
    for input in [
        "[1, 2, \"x\"]\n",
        "[0, 0, 0, zero, 0, 0]\n",
        "not json\n",
        "{\"q\": [0, 0, 0, 0, 0, 0]}\n",
    ] {
        let out = sg(&["fk", "--robot", s(&urdf_path()), "--json"], input);
        bad_input(&out, &["<stdin>:1"]);
    }
}

#[test]
fn ik_quaternion_of_norm_two_is_bad_input() {
    let input = "[0.3, 0.0, 0.3, 0.0, 0.0, 0.0, 2.0]\n";
    for solver in ["analytic", "numeric"] {
        let out = sg(
            &[
                "ik",
                "--robot",
                s(&urdf_path()),
                "--json",
                "--solver",
                solver,
            ],
            input,
        );
        bad_input(&out, &["<stdin>:1", "quaternion"]);
    }
}

#[test]
fn ik_wrong_pose_length_is_bad_input() {
    let out = sg(
        &["ik", "--robot", s(&urdf_path()), "--json"],
        "\n[0.3, 0.0, 0.3, 0.0, 0.0, 1.0]\n",
    );
    bad_input(&out, &["<stdin>:2"]);
}

#[test]
fn check_collision_bad_lines_name_the_stdin_line() {
    for (input, line) in [
        ("[0, 0, 0, 0, 0]\n", "<stdin>:1"),
        (
            &*format!("{}\n{{\"q\": [0, 0], \"jaw\": 0.05}}\n", json_array(&HOME)),
            "<stdin>:2",
        ),
        (
            "{\"q\": [0, 0, 0, 0, 0, 0], \"width\": 0.05}\n",
            "<stdin>:1",
        ),
        ("[0, 0, \"x\", 0, 0, 0]\n", "<stdin>:1"),
    ] {
        let out = sg(
            &["check-collision", "--scenario", s(&quickstart()), "--json"],
            input,
        );
        bad_input(&out, &[line]);
    }
}

/// Writes a scenario next to a copy of the Nova2 URDF.
fn scenario_file(name: &str, text: &str) -> PathBuf {
    let dir = tmp_dir(name);
    std::fs::copy(urdf_path(), dir.join("arm.urdf")).unwrap();
    let p = dir.join("scene.ron");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn scenario_unknown_field_names_file_line_column_and_field() {
    let p = scenario_file(
        "unknown-field",
        "(\n  robot: (urdf: \"arm.urdf\", colour: 3),\n)\n",
    );
    for args in [
        vec!["run", s(&p), "--json"],
        vec!["check-collision", "--scenario", s(&p), "--json"],
    ] {
        let line = bad_input(&sg(&args, ""), &["colour"]);
        let prefix = format!("{}:2:", p.display());
        let at = line
            .find(&prefix)
            .unwrap_or_else(|| panic!("{prefix}COL in {line:?}"));
        let rest = &line[at + prefix.len()..];
        let digits = rest.chars().take_while(char::is_ascii_digit).count();
        assert!(
            digits > 0 && rest[digits..].starts_with(':'),
            "FILE:LINE:COL in {line:?}"
        );
    }
}

#[test]
fn scenario_unknown_enum_value_lists_the_allowed_values() {
    let p = scenario_file(
        "unknown-enum",
        "(\n  robot: (urdf: \"arm.urdf\", ik: magic),\n)\n",
    );
    let out = sg(&["run", s(&p), "--json"], "");
    bad_input(&out, &[s(&p), "magic", "analytic", "numeric", "auto"]);
}

#[test]
fn missing_scenario_is_bad_input() {
    let p = tmp_dir("missing-scenario").join("nowhere.ron");
    bad_input(&sg(&["run", s(&p), "--json"], ""), &[s(&p)]);
    bad_input(
        &sg(
            &["check-collision", "--scenario", s(&p), "--json"],
            "[0, 0, 0, 0, 0, 0]\n",
        ),
        &[s(&p)],
    );
}

#[test]
fn zero_threads_is_bad_input() {
    let out = sg(&["run", s(&quickstart()), "--threads", "0"], "");
    bad_input(&out, &["--threads"]);
}

/// The one stderr line states each cause once: the loaders' messages already include their
/// sources, so appending the error chain again repeats them.
#[test]
fn missing_file_message_states_the_cause_once() {
    let missing = tmp_dir("repeat-io").join("nowhere.urdf");
    let out = sg(&["fk", "--robot", s(&missing), "--json"], "");
    let line = bad_input(&out, &[s(&missing)]);
    assert_eq!(
        line.matches("No such file or directory").count(),
        1,
        "{line:?}"
    );
}

#[test]
fn mesh_error_message_states_the_cause_once() {
    let (scenario, stl) = truncated_stl_scenario("repeat-stl");
    let out = sg(&["run", s(&scenario), "--json"], "");
    let line = bad_input(&out, &[s(&stl)]);
    assert_eq!(
        line.matches("binary header promises").count(),
        1,
        "{line:?}"
    );
}

const PLAN_TASKS: &str = concat!(
    r#"{"init": [0.2, 0.35, 0, 0, 0, 0, 1], "goal": [-0.2, 0.4, 0, 0, 0, 0.3826834, 0.9238795], "method": "A"}"#,
    "\n",
    r#"{"init": [0.3, 0.3, 0, 0, 0, 0, 1], "goal": [-0.35, 0.45, 0, 0, 0, 0, 1]}"#,
    "\n",
    r#"{"init": [0.3, 0.3, 0, 0, 0, 0, 1], "goal": [0.0, 0.3, 0, 0, 0, 0, 1], "method": "R"}"#,
    "\n"
);

#[test]
fn plan_writes_one_trajectory_line_per_task() {
    let csv = tmp_dir("plan-csv");
    let out = ok(sg(
        &[
            "plan",
            "--scenario",
            s(&quickstart()),
            "--json",
            "--csv",
            s(&csv),
        ],
        PLAN_TASKS,
    ));
    let lines = json_lines(&out);
    assert_eq!(lines.len(), 3);
    let l = LoadedScenario::load(&quickstart()).unwrap();
    let start = Setup::build(&l, &PackageMap::default())
        .unwrap()
        .seed_config;
    // the first task plans: from the start configuration, timed, in joint order
    let t = &lines[0]["trajectory"];
    assert_eq!(lines[0]["success"], true, "{}", lines[0]);
    assert!(lines[0]["attempts"].as_u64().unwrap() >= 1);
    assert!(lines[0]["grasp"].is_u64());
    assert_eq!(t["joint_names"].as_array().unwrap().len(), 6);
    let points = t["points"].as_array().unwrap();
    assert!(dist2(&numbers(&points[0]["positions"]), &start) < 1e-18);
    let times: Vec<f64> = points.iter().map(|p| p["t"].as_f64().unwrap()).collect();
    assert!(times[0] == 0.0 && times.windows(2).all(|w| w[1] > w[0]));
    // the goal in the post fails cleanly, with the reason
    assert_eq!(lines[1]["success"], false);
    assert!(lines[1]["trajectory"].is_null());
    let why = lines[1]["reason"].as_str().unwrap();
    assert!(why.contains("post"), "{why}");
    assert_eq!(lines[2]["method"], "R");
    // the CSV of the first task: a header, then one row per point
    let text = std::fs::read_to_string(csv.join("task-1.csv")).unwrap();
    let rows: Vec<&str> = text.lines().collect();
    assert!(
        rows[0].starts_with("t,time_from_start.sec,time_from_start.nanosec,positions.joint1,"),
        "{}",
        rows[0]
    );
    assert!(
        rows[0].ends_with(",accelerations.joint6,gripper"),
        "{}",
        rows[0]
    );
    assert_eq!(rows.len(), points.len() + 1);
    assert_eq!(rows[1].split(',').count(), 3 + 3 * 6 + 1);
    documented_trajectory_fields(t);
    replay_is_free(points);
}

/// The fields README documents for a planned trajectory, with their types and units' ranges.
fn documented_trajectory_fields(t: &serde_json::Value) {
    let names = t["joint_names"].as_array().unwrap();
    let points = t["points"].as_array().unwrap();
    for p in points {
        let obj = p.as_object().unwrap();
        let mut keys: Vec<&str> = obj.keys().map(|k| k.as_str()).collect();
        keys.sort_unstable();
        assert_eq!(
            keys,
            [
                "accelerations",
                "gripper",
                "positions",
                "t",
                "time_from_start",
                "velocities"
            ]
        );
        for field in ["positions", "velocities", "accelerations"] {
            assert_eq!(numbers(&p[field]).len(), names.len(), "{field}");
        }
        let (sec, nanosec) = (
            p["time_from_start"]["sec"].as_u64().unwrap(),
            p["time_from_start"]["nanosec"].as_u64().unwrap(),
        );
        assert!(nanosec < 1_000_000_000);
        let secs = sec as f64 + nanosec as f64 * 1e-9;
        assert!((secs - p["t"].as_f64().unwrap()).abs() < 1e-9);
        let g = p["gripper"].as_f64().unwrap();
        assert!(g > 0.0 && g < 0.2, "{g} m");
    }
    let actions: Vec<&str> = t["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| {
            assert!(e["t"].is_f64() || e["t"].is_u64());
            assert!(e["width"].as_f64().unwrap() > 0.0);
            e["action"].as_str().unwrap()
        })
        .collect();
    assert_eq!(actions, ["open", "close", "attach", "detach", "open"]);
}

/// Each planned state, with the opening the trajectory commands, sent to `check-collision` as
/// an outside check would: all free.
fn replay_is_free(points: &[serde_json::Value]) {
    let input: String = points
        .iter()
        .map(|p| format!("{{\"q\": {}, \"jaw\": {}}}\n", p["positions"], p["gripper"]))
        .collect();
    let out = ok(sg(
        &["check-collision", "--scenario", s(&quickstart()), "--json"],
        &input,
    ));
    let answers = json_lines(&out);
    assert_eq!(answers.len(), points.len());
    for (a, p) in answers.iter().zip(points) {
        assert_eq!(a["free"], true, "{a} at t = {}", p["t"]);
    }
}

#[test]
fn plan_refuses_bad_lines_and_j_without_a_model() {
    let bad = sg(
        &["plan", "--scenario", s(&quickstart())],
        "{\"init\": [0.2, 0.35, 0, 0, 0, 0, 1]}\n",
    );
    bad_input(&bad, &["<stdin>:1", "goal"]);
    let j = sg(
        &["plan", "--scenario", s(&quickstart())],
        "{\"init\": [0.2, 0.35, 0, 0, 0, 0, 1], \"goal\": [0, 0.4, 0, 0, 0, 0, 1], \"method\": \"JO\"}\n",
    );
    bad_input(&j, &["<stdin>:1", "--model"]);
    let nan = sg(
        &[
            "plan",
            "--scenario",
            s(&quickstart()),
            "--start",
            "0,0,0,0,0",
        ],
        "",
    );
    bad_input(&nan, &["--start"]);
}

/// `execute` takes a plan line as `plan --json` writes it, or a task it plans first; both give
/// the same outcome as `plan --execute`, in the fields the issue names. A plan line that is not
/// one is refused naming its line.
#[test]
fn execute_runs_plan_lines_and_task_lines_alike() {
    let task = r#"{"init": [0.2, 0.35, 0, 0, 0, 0, 1], "goal": [-0.2, 0.4, 0, 0, 0, 0.3826834, 0.9238795]}"#;
    let placed = ok(sg(
        &[
            "plan",
            "--scenario",
            s(&quickstart()),
            "--json",
            "--execute",
        ],
        &format!("{task}\n"),
    ));
    let planned = &json_lines(&placed)[0];
    assert_eq!(planned["success"], true, "{planned}");
    let outcome = &planned["execution"];
    for field in [
        "executed",
        "final_pose",
        "position_error_m",
        "angle_error_deg",
        "slip_m",
        "reason",
    ] {
        assert!(
            outcome.get(field).is_some(),
            "{field} missing from {outcome}"
        );
    }
    let mut plan_only = planned.clone();
    plan_only.as_object_mut().unwrap().remove("execution");
    // the task first: a task's seed is its line's index, as in `plan`
    let input = format!("{task}\n{plan_only}\n");
    let out = ok(sg(
        &["execute", "--scenario", s(&quickstart()), "--json"],
        &input,
    ));
    let lines = json_lines(&out);
    assert_eq!(lines.len(), 2);
    for l in &lines {
        for (k, v) in outcome.as_object().unwrap() {
            assert_eq!(&l[k], v, "{k}: {l} against {outcome}");
        }
    }
    let text = ok(sg(&["execute", "--scenario", s(&quickstart())], &input));
    assert_eq!(text.lines().count(), 2, "{text}");

    let mut broken = plan_only.clone();
    broken["trajectory"]["joint_names"][0] = "elbow".into();
    let bad = sg(
        &["execute", "--scenario", s(&quickstart())],
        &format!("{task}\n{broken}\n"),
    );
    bad_input(&bad, &["<stdin>:2", "joints"]);
    let nothing = sg(
        &["execute", "--scenario", s(&quickstart())],
        "{\"trajectory\": null}\n",
    );
    bad_input(&nothing, &["<stdin>:1"]);
}

/// Runs `sharedgrasp ARGS` with raw bytes on stdin (for input that is not UTF-8).
fn sg_bytes(args: &[&str], stdin: &[u8]) -> Out {
    let out = run_binary(args, stdin);
    Out {
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// Every command that reads a scenario refuses a bad value in it the same way, at load: exit
/// code 2, one line naming the file and the field.
#[test]
fn every_scenario_command_refuses_a_bad_option_at_load() {
    for (name, option, field) in [
        (
            "reversed-workspace",
            "sampling: (workspace: (x: (0.45, -0.45))),",
            "sampling.workspace.x",
        ),
        (
            "nan-workspace",
            "sampling: (workspace: (yaw: (NaN, 1.0))),",
            "sampling.workspace.yaw",
        ),
        (
            "huge-train",
            "dataset: (train: 1000000000000000000),",
            "dataset.train",
        ),
        (
            "huge-iterations",
            "robot: (urdf: \"arm.urdf\", numeric: (max_iterations: 1000000000000, restarts: 1000000000000)),",
            "robot.numeric.max_iterations",
        ),
        (
            "huge-acm",
            "collision: (acm: (samples: 100000000000)),",
            "collision.acm.samples",
        ),
        (
            "nan-friction",
            "object: (mesh: \"b.obj\", physics: (friction: NaN)),",
            "object.physics.friction",
        ),
    ] {
        let robot = if option.starts_with("robot:") {
            ""
        } else {
            "robot: (urdf: \"arm.urdf\"),"
        };
        let p = scenario_file(name, &format!("({robot} {option})"));
        let dir = p.parent().unwrap();
        let (out, glb, model) = (dir.join("out"), dir.join("x.glb"), dir.join("m.st"));
        let commands: Vec<Vec<&str>> = vec![
            vec!["run", s(&p)],
            vec!["dataset", "--scenario", s(&p), "--out", s(&out)],
            vec![
                "render",
                "--scenario",
                s(&p),
                "--what",
                "scene",
                "--out",
                s(&glb),
            ],
            vec!["bench", "plan", "--scenario", s(&p), "--methods", "A"],
            vec!["shared", "--scenario", s(&p)],
            vec!["plan", "--scenario", s(&p)],
            vec!["check-collision", "--scenario", s(&p)],
            vec![
                "train",
                "--scenario",
                s(&p),
                "--data",
                s(&out),
                "--out",
                s(&model),
            ],
            vec![
                "experiment",
                "table1",
                "--scenario",
                s(&p),
                "--out",
                s(&out),
            ],
        ];
        for args in commands {
            let o = sg(&args, "");
            let line = bad_input(&o, &[s(&p), field]);
            assert!(
                line.contains(&format!("{}: {field}: ", s(&p))),
                "{args:?}: {line}"
            );
        }
    }
}

#[test]
fn a_target_jaw_outside_the_gripper_is_refused() {
    for jaw in ["-1.0", "5.0"] {
        let p = scenario_file(
            &format!("target-jaw{jaw}"),
            &format!(
                "(robot: (urdf: \"arm.urdf\"), targets: [(pose: (xyz: (0.0, 0.35, 0.12))), (pose: (xyz: (0.0, 0.35, 0.12)), jaw: {jaw})])"
            ),
        );
        let line = bad_input(
            &sg(&["run", s(&p), "--json"], ""),
            &[s(&p), "targets[1].jaw"],
        );
        assert!(line.contains("0.104"), "names the range: {line}");
    }
}

#[test]
fn check_collision_refuses_a_jaw_outside_the_gripper() {
    let home = json_array(&HOME);
    for jaw in ["-1", "100", "0.105"] {
        let input = format!("{home}\n{{\"q\": {home}, \"jaw\": {jaw}}}\n");
        let out = sg(
            &["check-collision", "--scenario", s(&quickstart()), "--json"],
            &input,
        );
        bad_input(&out, &["<stdin>:2", "jaw", "[0, 0.104]"]);
        assert_eq!(out.stdout.lines().count(), 1, "line 1 is answered");
    }
    // the range's ends are fine
    let input = format!("{{\"q\": {home}, \"jaw\": 0}}\n{{\"q\": {home}, \"jaw\": 0.104}}\n");
    let lines = check_collision(&input);
    assert_eq!(lines.len(), 2);
}

#[test]
fn a_seed_config_of_the_wrong_length_is_refused_by_every_robot_command() {
    let p = scenario_file(
        "seed-length",
        "(robot: (urdf: \"arm.urdf\", seed_config: [0.0, 0.1, 0.2]))",
    );
    for args in [
        vec!["run", s(&p)],
        vec!["check-collision", "--scenario", s(&p)],
        vec!["plan", "--scenario", s(&p)],
    ] {
        bad_input(&sg(&args, ""), &[s(&p), "robot.seed_config", "3 values"]);
    }
}

#[test]
fn a_bad_joint_limits_yaml_or_override_is_refused_by_every_robot_command() {
    let p = scenario_file(
        "limits-yaml",
        "(robot: (urdf: \"arm.urdf\", joint_limits: \"limits.yaml\"))",
    );
    let yaml = p.with_file_name("limits.yaml");
    std::fs::write(
        &yaml,
        "joint_limits:\n  joint1:\n    has_velocity_limits: true\n    max_velocity: -2\n",
    )
    .unwrap();
    let lengths = scenario_file(
        "limits-override",
        "(robot: (urdf: \"arm.urdf\"), planning: (acceleration: [1.0, 2.0]))",
    );
    for args in [
        vec!["run", s(&p)],
        vec!["check-collision", "--scenario", s(&p)],
        vec!["plan", "--scenario", s(&p)],
    ] {
        bad_input(
            &sg(&args, ""),
            &[
                &format!("{}:4", s(&yaml)),
                "joint_limits.joint1.max_velocity",
            ],
        );
    }
    let args = ["check-collision", "--scenario", s(&lengths)];
    bad_input(
        &sg(&args, ""),
        &[s(&lengths), "planning.acceleration", "2 values"],
    );
}

#[test]
fn shared_and_plan_refuse_a_line_that_is_not_an_object() {
    let pose = "[0.2, 0.35, 0, 0, 0, 0, 1]";
    for cmd in ["shared", "plan"] {
        for line in [
            format!("[{pose}, {pose}]"),
            format!("[{pose}, {pose}, \"A\"]"),
        ] {
            let out = sg(
                &[cmd, "--scenario", s(&quickstart()), "--json"],
                &format!("{line}\n"),
            );
            bad_input(&out, &["<stdin>:1", "JSON object"]);
            assert!(
                out.stdout.is_empty(),
                "{cmd} answered {line}: {}",
                out.stdout
            );
        }
    }
}

#[test]
fn stdin_that_is_not_utf8_names_its_line() {
    let mut input = b"[0, 0, 0, 0, 0, 0]\n".to_vec();
    input.extend_from_slice(b"[0, 0, \xff\xfe, 0, 0, 0]\n");
    let out = sg_bytes(&["fk", "--robot", s(&urdf_path()), "--json"], &input);
    bad_input(&out, &["<stdin>:2", "UTF-8", "byte 8"]);
    assert_eq!(out.stdout.lines().count(), 1, "line 1 is answered");
    let out = sg_bytes(
        &["check-collision", "--scenario", s(&quickstart())],
        b"\xc3\n",
    );
    bad_input(&out, &["<stdin>:1", "UTF-8"]);
    // a line without end is not read into memory whole
    let mut long = b"[0, 0, 0, 0, 0, 0]\n[".to_vec();
    long.resize(3 << 20, b' ');
    let out = sg_bytes(&["fk", "--robot", s(&urdf_path()), "--json"], &long);
    bad_input(&out, &["<stdin>:2", "longer than 1048576 bytes"]);
}

#[test]
fn grasps_and_placements_refuse_bad_count_and_scale_flags() {
    let mesh = repo().join("assets/objects/bottle.obj");
    let m = s(&mesh);
    bad_input(
        &sg(&["grasps", "--mesh", m, "--count", "0", "--json"], ""),
        &["--count"],
    );
    for scale in ["-1", "0", "nan", "inf", "-inf"] {
        for cmd in ["grasps", "placements"] {
            let out = sg(&[cmd, "--mesh", m, "--scale", scale, "--json"], "");
            bad_input(&out, &["--scale"]);
        }
    }
}

#[test]
fn bench_refuses_more_pairs_than_a_draw_may_hold() {
    let out = sg(
        &[
            "bench",
            "plan",
            "--scenario",
            s(&quickstart()),
            "--pairs",
            "1000000000000000000",
        ],
        "",
    );
    bad_input(&out, &["--pairs", "500000"]);
}

/// A dataset's pose count is known once the grasp set is: refused then, before any pose is drawn.
#[test]
fn dataset_refuses_more_poses_than_its_limit_before_drawing() {
    let mesh = repo().join("assets/objects/bottle.obj");
    let p = scenario_file(
        "dataset-size",
        &format!(
            "(robot: (urdf: \"arm.urdf\"), object: (mesh: {:?}), grasps: Sample((count: 5)), dataset: (train: 100000000))",
            s(&mesh)
        ),
    );
    let out = p.parent().unwrap().join("data");
    let o = sg(&["dataset", "--scenario", s(&p), "--out", s(&out)], "");
    bad_input(&o, &[s(&p), "dataset.train", "20000000 poses", "1000000"]);
    assert!(!out.join("chunks").exists(), "nothing was written");
}

#[test]
fn plan_scales_the_limits_per_request() {
    let task = "{\"init\": [0.25, 0.35, 0, 0, 0, 0.1494, 0.9888], \"goal\": [-0.2, 0.3, 0, 0, 0, 0.5646, 0.8253]}\n";
    let scenario = quickstart();
    let duration = |extra: &[&str]| {
        let mut args = vec!["plan", "--scenario", s(&scenario), "--json"];
        args.extend_from_slice(extra);
        let line = json_lines(&ok(sg(&args, task))).remove(0);
        let points = line["trajectory"]["points"].as_array().unwrap().clone();
        let fastest = points
            .iter()
            .flat_map(|p| numbers(&p["velocities"]))
            .fold(0.0f64, |m, v| m.max(v.abs()));
        (points.last().unwrap()["t"].as_f64().unwrap(), fastest)
    };
    let (full, full_speed) = duration(&[]);
    let (slow, slow_speed) = duration(&[
        "--velocity-scaling",
        "0.25",
        "--acceleration-scaling",
        "0.25",
    ]);
    // a quarter of each limit: the motion takes twice as long (the jaw waits do not scale)
    assert!(slow > 1.5 * full, "{slow} s against {full} s");
    // our joint_limits.yaml: 3.14 rad/s for every joint
    let limit = 0.25 * "3.14".parse::<f64>().unwrap();
    assert!(slow_speed <= limit + 1e-9 && slow_speed < full_speed);
    for bad in ["0", "1.5", "nan"] {
        let out = sg(
            &[
                "plan",
                "--scenario",
                s(&quickstart()),
                "--velocity-scaling",
                bad,
            ],
            task,
        );
        bad_input(&out, &["--velocity-scaling", "(0, 1]"]);
    }
}

/// The commands of `sharedgrasp --help`.
const COMMANDS: [&str; 15] = [
    "run",
    "fk",
    "ik",
    "placements",
    "grasps",
    "shared",
    "dataset",
    "train",
    "experiment",
    "report",
    "plan",
    "bench",
    "render",
    "plot",
    "check-collision",
];

#[test]
fn every_argument_has_a_help_text() {
    for cmd in COMMANDS {
        let help = ok(sg(&[cmd, "-h"], ""));
        // an argument without help is its name alone on its line, with no more indented help
        // line below it (clap moves all help there when a name is long)
        let lines: Vec<&str> = help.lines().collect();
        let indent = |l: &str| l.len() - l.trim_start().len();
        let bare = lines.iter().enumerate().find(|&(i, l)| {
            let t = l.trim();
            let name = t.starts_with("--") || t.starts_with('<') || t.starts_with("-h");
            let below = lines.get(i + 1).is_some_and(|n| {
                indent(n) > indent(l) && !n.trim().is_empty() && !n.trim().starts_with('-')
            });
            name && !t.contains("  ") && !below
        });
        assert_eq!(
            bare, None,
            "`{cmd} -h` has an argument without help:\n{help}"
        );
    }
}

#[test]
fn choices_are_listed_in_the_help() {
    let ik = ok(sg(&["ik", "-h"], ""));
    assert!(
        ik.contains("[possible values: analytic, numeric, auto]"),
        "{ik}"
    );
    let render = ok(sg(&["render", "--help"], ""));
    assert!(render.contains("- trajectory:"), "{render}");
    // an unknown solver keeps the library's own message
    let o = sg(&["ik", "--robot", "x.urdf", "--solver", "fast"], "");
    assert_eq!(o.code, Some(2));
    assert!(
        o.stderr.contains("allowed: analytic, numeric, auto"),
        "{o:#?}"
    );
}

#[test]
fn shared_json_keys_are_in_alphabetical_order() {
    let pair = "{\"init\": [0.0, 0.4, 0.0, 0, 0, 0, 1], \"goal\": [0.1, 0.45, 0.0, 0, 0, 0, 1]}";
    let out = ok(sg(
        &["shared", "--scenario", s(&quickstart()), "--json"],
        pair,
    ));
    let keys = top_level_keys(out.trim());
    let mut sorted = keys.clone();
    sorted.sort();
    assert_eq!(keys, sorted, "{out}");
    assert!(keys.contains(&"time_ms".to_string()) && keys.contains(&"method".to_string()));
}

/// The keys of a JSON object's own fields, in the order the text has them.
fn top_level_keys(json: &str) -> Vec<String> {
    let (mut keys, mut depth, mut expect_key) = (Vec::new(), 0, false);
    let mut chars = json.chars();
    while let Some(c) = chars.next() {
        match c {
            '{' | '[' => {
                depth += 1;
                expect_key = c == '{' && depth == 1;
            }
            '}' | ']' => depth -= 1,
            ',' => expect_key = depth == 1,
            '"' => {
                let mut text = String::new();
                while let Some(c) = chars.next() {
                    match c {
                        '\\' => {
                            chars.next();
                        }
                        '"' => break,
                        c => text.push(c),
                    }
                }
                if expect_key {
                    keys.push(text);
                    expect_key = false;
                }
            }
            _ => {}
        }
    }
    keys
}
