//! Damaged input files give errors, never panics: truncations, byte flips and bad numbers in URDF,
//! scenario, mesh and joint_limits.yaml files.

mod common;

use std::path::Path;

use proptest::prelude::*;
use sharedgrasp::{ChainSpec, LoadedScenario, MoveitLimits, PackageMap, TriMesh, UrdfRobot};

fn nova2_text() -> String {
    std::fs::read_to_string(common::repo().join("assets/robots/nova2/nova2.urdf")).unwrap()
}

fn quickstart_text() -> String {
    std::fs::read_to_string(common::repo().join("scenarios/quickstart.ron")).unwrap()
}

/// A small binary STL: a tetrahedron.
fn tetra_stl() -> Vec<u8> {
    common::tetra_stl([
        [0.0f32, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ])
}

fn urdf(text: &str) -> Result<UrdfRobot, sharedgrasp::RobotError> {
    UrdfRobot::from_str(
        text,
        Path::new("mut.urdf"),
        &PackageMap::default(),
        &ChainSpec::default(),
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn truncated_urdf_is_an_error_or_a_valid_robot(cut in 0usize..6000) {
        let t = nova2_text();
        let cut = cut.min(t.len());
        let _ = urdf(&t[..cut]);
    }

    #[test]
    fn urdf_with_a_replaced_number_never_panics(k in 0usize..200, bad in prop::sample::select(vec!["nan", "inf", "-inf", "1e400", "x", "", "0 0", "--1"])) {
        let t = nova2_text();
        // replace the k-th quoted value
        let mut out = String::new();
        let mut n = 0;
        let mut rest = t.as_str();
        while let Some(i) = rest.find("=\"") {
            let (head, tail) = rest.split_at(i + 2);
            out += head;
            let j = tail.find('"').unwrap();
            if n == k { out += bad } else { out += &tail[..j] }
            rest = &tail[j..];
            n += 1;
        }
        out += rest;
        if let Ok(r) = urdf(&out) {
            // a robot that loads has finite kinematics
            let p = r.chain.tip_pose(&vec![0.1; r.chain.dof()]);
            prop_assert!(p.translation.vector.iter().all(|v| v.is_finite()));
        }
    }

    #[test]
    fn damaged_scenario_is_an_error_or_valid(cut in 0usize..3000, flip in 0usize..3000, byte in any::<u8>()) {
        let mut t = quickstart_text().into_bytes();
        if flip < t.len() { t[flip] = byte; }
        let cut = cut.min(t.len());
        let text = String::from_utf8_lossy(&t[..cut]).to_string();
        let _ = LoadedScenario::parse(&text, Path::new("mut.ron"));
    }

    #[test]
    fn damaged_stl_is_an_error_or_valid(cut in 0usize..300, flip in 0usize..300, byte in any::<u8>()) {
        let mut b = tetra_stl();
        if flip < b.len() { b[flip] = byte; }
        let cut = cut.min(b.len());
        if let Ok(m) = TriMesh::from_bytes(&b[..cut], "stl", Path::new("mut.stl"), [1.0; 3]) {
            prop_assert!(m.vertices.iter().all(|v| v.coords.iter().all(|c| c.is_finite())));
        }
    }

    #[test]
    fn garbage_obj_is_an_error_or_valid(text in "[vf0-9 .\\-\\n/#a-z]{0,200}") {
        let _ = TriMesh::from_bytes(text.as_bytes(), "obj", Path::new("mut.obj"), [1.0; 3]);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn damaged_joint_limits_yaml_is_an_error_naming_the_file_or_valid(cut in 0usize..2000, flip in 0usize..2000, byte in any::<u8>()) {
        let mut t = std::fs::read(common::repo().join("assets/robots/nova2/joint_limits.yaml")).unwrap();
        if flip < t.len() { t[flip] = byte; }
        let cut = cut.min(t.len());
        let text = String::from_utf8_lossy(&t[..cut]).to_string();
        if let Err(e) = MoveitLimits::from_str(&text, Path::new("mut.yaml")) {
            prop_assert!(e.to_string().starts_with("mut.yaml:"), "{e}");
        }
    }
}

#[test]
fn negative_or_nan_joint_limits_name_the_file_and_key() {
    for bad in ["-1", "nan", ".nan", "[1]"] {
        let t = format!(
            "joint_limits:\n  joint3:\n    has_acceleration_limits: true\n    max_acceleration: {bad}\n"
        );
        let e = MoveitLimits::from_str(&t, Path::new("mut.yaml"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("mut.yaml:4:"), "{bad}: {e}");
        // the parser's own refusal (.nan) names the place by line and column, ours by key
        assert!(
            bad == ".nan" || e.contains("joint_limits.joint3.max_acceleration"),
            "{bad}: {e}"
        );
    }
}

#[test]
fn nan_in_a_joint_origin_is_refused_with_the_joint_name() {
    let t = nova2_text().replace(r#"xyz="-0.28 0 0""#, r#"xyz="nan 0 0""#);
    let e = urdf(&t).unwrap_err().to_string();
    assert!(e.contains("joint3") && e.contains("non-finite"), "{e}");
}

#[test]
fn objects_with_a_bad_scale_or_no_volume_are_errors_naming_the_file() {
    use sharedgrasp::ObjectModel;
    let dir = std::env::temp_dir().join(format!("sg-malformed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let stl = dir.join("tetra.stl");
    std::fs::write(&stl, tetra_stl()).unwrap();
    for scale in [0.0, 1e-30, -1.0, f64::NAN] {
        let e = ObjectModel::load(&stl, scale, None, 1000.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("tetra.stl"), "{scale}: {e}");
    }
    // every vertex at one point: parry's hull used to panic on it
    let obj = dir.join("point.obj");
    std::fs::write(&obj, "v 1 2 3\nv 1 2 3\nv 1 2 3\nf 1 2 3\n").unwrap();
    let e = ObjectModel::load(&obj, 1.0, None, 1000.0)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("point.obj") && e.contains("no 3-D extent"),
        "{e}"
    );
}

#[test]
fn a_urdf_nested_20000_deep_is_an_error_not_a_stack_overflow() {
    let t = format!("<robot name=\"x\">{}", "<link>".repeat(20_000));
    let e = urdf(&t).unwrap_err().to_string();
    assert!(e.contains("mut.urdf") && e.contains("nest deeper"), "{e}");
}

#[test]
fn an_srdf_nested_20000_deep_is_an_error_not_a_stack_overflow() {
    let t = format!(
        "<robot name=\"x\">\n<group name=\"g\">{}",
        "<chain>".repeat(20_000)
    );
    let e = sharedgrasp::Srdf::from_str(&t, Path::new("mut.srdf"))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("mut.srdf:2:") && e.contains("<chain>"), "{e}");
    // inside a skipped element, the depth is only counted
    let t = format!("<robot name=\"x\"><end_effector>{}", "<a>".repeat(20_000));
    let e = sharedgrasp::Srdf::from_str(&t, Path::new("mut.srdf"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("mut.srdf") && e.contains("never closed"), "{e}");
}

#[test]
fn a_scenario_naming_a_damaged_srdf_is_an_error_naming_the_srdf() {
    let dir = std::env::temp_dir().join(format!("sg-malformed-srdf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let urdf = common::repo().join("assets/robots/nova2/nova2.urdf");
    let scenario = format!("(robot: (urdf: {urdf:?}, srdf: \"bad.srdf\"), gripper: (preset: wrs))");
    std::fs::write(dir.join("s.ron"), scenario).unwrap();
    let good = "<robot><group name=\"arm\"><chain base_link=\"base_link\" tip_link=\"Link6\"/>\
                </group><disable_collisions link1=\"Link1\" link2=\"Link2\"/></robot>";
    let loaded = LoadedScenario::load(&dir.join("s.ron")).unwrap();
    for cut in 0..good.len() {
        std::fs::write(dir.join("bad.srdf"), &good[..cut]).unwrap();
        let e = sharedgrasp::Setup::build(&loaded, &PackageMap::default())
            .map(|_| ())
            .expect_err("a cut SRDF loaded")
            .to_string();
        assert!(e.contains("bad.srdf"), "cut at {cut}: {e}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
