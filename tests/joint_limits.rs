//! The robot's joint limits: reading MoveIt's `joint_limits.yaml`, the precedence of the
//! scenario, the yaml, the URDF and the defaults, the scaling factors, and the scenario's
//! `robot.joint_limits`.

mod common;

use std::path::Path;

use common::{nova2, repo};
use sharedgrasp::{
    Chain, DEFAULT_ACCELERATION, DEFAULT_VELOCITY, JointLimit, LimitSource, LoadedScenario,
    MoveitLimits, PlanningOptions, ScalingSource, Setup, resolve_limits,
};

/// Our URDF's `<limit velocity>` for every joint: 3.14 as written, not pi.
#[allow(clippy::approx_constant)]
const URDF_VELOCITY: f64 = 3.14;

fn yaml(text: &str) -> MoveitLimits {
    MoveitLimits::from_str(text, Path::new("limits.yaml")).unwrap()
}

fn chain() -> Chain {
    nova2().chain
}

/// A chain whose URDF gives velocity 0 everywhere, as Dobot's official file does.
fn chain_without_velocities() -> Chain {
    let mut c = chain();
    c.joints.iter_mut().for_each(|j| j.velocity = 0.0);
    c
}

/// In the format of Dobot's MoveIt package: every limit off, every maximum 0, scaling 0.1.
fn official_style() -> String {
    let mut s = String::from(
        "default_velocity_scaling_factor: 0.1\ndefault_acceleration_scaling_factor: 0.1\njoint_limits:\n",
    );
    for i in 1..=6 {
        s += &format!(
            "  joint{i}:\n    has_velocity_limits: false\n    max_velocity: 0\n    \
             has_acceleration_limits: false\n    max_acceleration: 0\n"
        );
    }
    s
}

const PARTIAL: &str = "\
joint_limits:
  joint1:
    has_velocity_limits: true
    max_velocity: 2.0
    has_acceleration_limits: true
    max_acceleration: 5.0
  joint2:
    has_velocity_limits: false
    max_velocity: 1.0
  gripper_finger_joint:
    has_velocity_limits: true
    max_velocity: 0.1
    vendor_extra: 3
";

#[test]
fn without_a_yaml_the_urdf_gives_velocity_and_the_default_acceleration() {
    let r = resolve_limits(&chain(), None, &PlanningOptions::default()).unwrap();
    assert_eq!(r.velocity.limits, vec![URDF_VELOCITY; 6]);
    assert_eq!(r.velocity.sources, vec![LimitSource::Urdf; 6]);
    assert_eq!(r.acceleration.limits, vec![DEFAULT_ACCELERATION; 6]);
    assert_eq!(r.acceleration.sources, vec![LimitSource::Default; 6]);
    assert_eq!(r.warnings.len(), 1, "{:?}", r.warnings);
    let w = &r.warnings[0];
    assert!(
        w.contains("every joint") && w.contains("joint6") && w.contains("acceleration"),
        "{w}"
    );
    assert!(w.contains("6.0000 rad/s^2"), "{w}");
    assert_eq!((r.velocity.scaling, r.acceleration.scaling), (1.0, 1.0));
    assert_eq!(r.velocity.scaling_source, ScalingSource::Default);
}

#[test]
fn the_yaml_wins_over_the_urdf_where_it_sets_a_limit() {
    let y = yaml(PARTIAL);
    let r = resolve_limits(&chain(), Some(&y), &PlanningOptions::default()).unwrap();
    // joint1 from the yaml; joint2's has_velocity_limits: false leaves the URDF's
    assert_eq!(
        r.velocity.limits,
        vec![
            2.0,
            URDF_VELOCITY,
            URDF_VELOCITY,
            URDF_VELOCITY,
            URDF_VELOCITY,
            URDF_VELOCITY
        ]
    );
    assert_eq!(r.velocity.sources[0], LimitSource::Yaml);
    assert_eq!(r.velocity.sources[1], LimitSource::Urdf);
    assert_eq!(r.acceleration.limits[0], 5.0);
    assert_eq!(r.acceleration.sources[0], LimitSource::Yaml);
    // not every joint is on the default: one line per joint, naming it and the value
    let defaults: Vec<&String> = r
        .warnings
        .iter()
        .filter(|w| w.contains("default"))
        .collect();
    assert_eq!(defaults.len(), 5, "{:?}", r.warnings);
    for (w, j) in defaults.iter().zip(2..=6) {
        assert!(
            w.contains(&format!("joint 'joint{j}'")) && w.contains("6.0000"),
            "{w}"
        );
    }
    // the gripper's entry is ignored, its unknown key too
    assert!(
        !r.warnings.iter().any(|w| w.contains("gripper")),
        "{:?}",
        r.warnings
    );
}

#[test]
fn the_scenario_override_wins_over_everything() {
    let y = yaml(PARTIAL);
    let opts = PlanningOptions {
        velocity: Some(JointLimit::All(1.5)),
        acceleration: Some(JointLimit::Each(vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0])),
        ..Default::default()
    };
    let r = resolve_limits(&chain(), Some(&y), &opts).unwrap();
    assert_eq!(r.velocity.limits, vec![1.5; 6]);
    assert_eq!(r.velocity.sources, vec![LimitSource::Scenario; 6]);
    assert_eq!(r.acceleration.limits, vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    assert_eq!(r.acceleration.sources, vec![LimitSource::Scenario; 6]);
    assert!(
        !r.warnings.iter().any(|w| w.contains("default")),
        "{:?}",
        r.warnings
    );
}

#[test]
fn an_override_of_the_wrong_length_or_range_names_the_option() {
    let opts = PlanningOptions {
        velocity: Some(JointLimit::Each(vec![1.0, 2.0])),
        ..Default::default()
    };
    let e = resolve_limits(&chain(), None, &opts).unwrap_err();
    assert_eq!(e.field, "velocity");
    assert!(e.message.contains("2 values"), "{e}");
    let opts = PlanningOptions {
        acceleration_scaling: Some(1.5),
        ..Default::default()
    };
    assert_eq!(
        resolve_limits(&chain(), None, &opts).unwrap_err().field,
        "acceleration_scaling"
    );
}

#[test]
fn a_urdf_velocity_of_zero_gets_the_default_and_a_warning() {
    let mut c = chain();
    c.joints[2].velocity = 0.0;
    let r = resolve_limits(&c, None, &PlanningOptions::default()).unwrap();
    assert_eq!(r.velocity.limits[2], DEFAULT_VELOCITY);
    assert_eq!(r.velocity.sources[2], LimitSource::Default);
    assert_eq!(r.velocity.sources[1], LimitSource::Urdf);
    let w: Vec<&String> = r
        .warnings
        .iter()
        .filter(|w| w.contains("velocity"))
        .collect();
    assert_eq!(w.len(), 1, "{:?}", r.warnings);
    assert!(
        w[0].contains("joint 'joint3'") && w[0].contains("3.1416 rad/s"),
        "{}",
        w[0]
    );
}

#[test]
fn the_official_style_file_gives_defaults_warnings_and_its_factors() {
    let y = yaml(&official_style());
    let r = resolve_limits(
        &chain_without_velocities(),
        Some(&y),
        &PlanningOptions::default(),
    )
    .unwrap();
    assert_eq!(r.velocity.limits, vec![DEFAULT_VELOCITY; 6]);
    assert_eq!(r.acceleration.limits, vec![DEFAULT_ACCELERATION; 6]);
    assert_eq!(r.velocity.sources, vec![LimitSource::Default; 6]);
    assert_eq!(r.acceleration.sources, vec![LimitSource::Default; 6]);
    // one line per kind, not per joint
    assert_eq!(r.warnings.len(), 2, "{:?}", r.warnings);
    assert!(r.warnings[0].contains("every joint") && r.warnings[0].contains("velocity"));
    assert!(r.warnings[1].contains("every joint") && r.warnings[1].contains("acceleration"));
    assert_eq!((r.velocity.scaling, r.acceleration.scaling), (0.1, 0.1));
    assert_eq!(r.velocity.scaling_source, ScalingSource::Yaml);
    let (v, a) = r.scaled();
    assert!(v.iter().all(|x| (x - 0.1 * DEFAULT_VELOCITY).abs() < 1e-12));
    assert!(
        a.iter()
            .all(|x| (x - 0.1 * DEFAULT_ACCELERATION).abs() < 1e-12)
    );
}

#[test]
fn a_request_factor_wins_over_the_files_and_scales_the_limits() {
    let y = yaml(&official_style());
    let opts = PlanningOptions {
        velocity_scaling: Some(0.5),
        ..Default::default()
    };
    let r = resolve_limits(&chain(), Some(&y), &opts).unwrap();
    assert_eq!(r.velocity.scaling, 0.5);
    assert_eq!(r.velocity.scaling_source, ScalingSource::Request);
    // acceleration keeps the file's
    assert_eq!(r.acceleration.scaling, 0.1);
    assert_eq!(r.scaled().0, vec![0.5 * URDF_VELOCITY; 6]);
    assert_eq!(
        r.velocity.limits,
        vec![URDF_VELOCITY; 6],
        "limits stay unscaled"
    );
}

#[test]
fn unknown_keys_and_ignored_maxima_are_warnings_naming_file_and_line() {
    let y = yaml(
        "robot_name: nova2\njoint_limits:\n  joint1:\n    max_velocity: 2.0\n    colour: red\n",
    );
    assert_eq!(
        y.warnings,
        vec!["limits.yaml:1: robot_name: unknown key, ignored"]
    );
    let j = y.joint("joint1").unwrap();
    assert!(
        j.warnings
            .iter()
            .any(|w| w == "limits.yaml:5: joint_limits.joint1.colour: unknown key, ignored"),
        "{:?}",
        j.warnings
    );
    // as MoveIt, a maximum without has_velocity_limits: true is not a limit
    assert_eq!(j.velocity(), None);
    assert!(j.warnings.iter().any(|w| w.contains("max_velocity")));
    let r = resolve_limits(&chain(), Some(&y), &PlanningOptions::default()).unwrap();
    assert_eq!(r.velocity.sources[0], LimitSource::Urdf);
    assert!(r.warnings.iter().any(|w| w.contains("colour")));
}

#[test]
fn bad_files_name_the_file_the_line_and_the_key() {
    for (text, needles) in [
        (
            "joint_limits:\n  joint1:\n    max_velocity: -1\n",
            &["limits.yaml:3", "joint_limits.joint1.max_velocity", ">= 0"][..],
        ),
        (
            "joint_limits:\n  joint1:\n    max_acceleration: nan\n",
            &["limits.yaml:3", "joint_limits.joint1.max_acceleration"],
        ),
        (
            "joint_limits:\n  joint1:\n    max_acceleration: .nan\n",
            &["limits.yaml:3:", "non-finite"],
        ),
        (
            "default_velocity_scaling_factor: 0\njoint_limits: {}\n",
            &["limits.yaml:1", "default_velocity_scaling_factor", "(0, 1]"],
        ),
        (
            "default_acceleration_scaling_factor: 1.5\njoint_limits: {}\n",
            &["limits.yaml:1", "default_acceleration_scaling_factor"],
        ),
        (
            "joint_limits:\n  joint1:\n    has_velocity_limits: maybe\n",
            &[
                "limits.yaml:3",
                "joint_limits.joint1.has_velocity_limits",
                "true or false",
            ],
        ),
        (
            "joint_limits:\n  joint1:\n    has_acceleration_limits: true\n",
            &[
                "limits.yaml:3",
                "joint_limits.joint1.max_acceleration",
                "missing",
            ],
        ),
        (
            "joint_limits:\n  joint1:\n    min_position: 2\n    max_position: 1\n",
            &["limits.yaml:3", "joint_limits.joint1.min_position"],
        ),
        (
            "joint_limits:\n  joint1: 5\n",
            &["limits.yaml:2", "joint_limits.joint1", "mapping"],
        ),
        (
            "default_velocity_scaling_factor: 1\n",
            &["limits.yaml:1", "joint_limits", "missing"],
        ),
        (
            "joint_limits: [1",
            &["limits.yaml:1:", "not a valid joint_limits.yaml"],
        ),
        (
            "joint_limits:\n  joint1: {}\n  joint1: {}\n",
            &["limits.yaml:3:", "duplicate", "joint1"],
        ),
    ] {
        let e = MoveitLimits::from_str(text, Path::new("limits.yaml"))
            .unwrap_err()
            .to_string();
        for n in needles {
            assert!(e.contains(n), "{text:?}: {e} should mention {n}");
        }
        assert!(!e.contains('\n'), "one line: {e}");
    }
}

#[test]
fn our_nova2_file_sets_every_limit_so_nothing_is_defaulted() {
    let y = MoveitLimits::from_file(&repo().join("assets/robots/nova2/joint_limits.yaml")).unwrap();
    let r = resolve_limits(&chain(), Some(&y), &PlanningOptions::default()).unwrap();
    assert_eq!(r.velocity.sources, vec![LimitSource::Yaml; 6]);
    assert_eq!(r.acceleration.sources, vec![LimitSource::Yaml; 6]);
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
    assert_eq!((r.velocity.scaling, r.acceleration.scaling), (1.0, 1.0));
}

#[test]
fn the_quickstart_scenario_resolves_its_limits_without_warnings() {
    let s = LoadedScenario::load(&repo().join("scenarios/quickstart.ron")).unwrap();
    let setup = sharedgrasp::Setup::build(&s, &Default::default()).unwrap();
    let (robot, r) = (&setup.robot, &setup.limits);
    assert_eq!(r.joints, robot.chain.joint_names());
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
    assert_eq!(r.velocity.sources, vec![LimitSource::Yaml; 6]);
}

#[test]
fn a_scenario_naming_a_missing_or_bad_file_fails_at_load_naming_it() {
    let dir = std::env::temp_dir().join(format!("sg-limits-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let urdf = repo().join("assets/robots/nova2/nova2.urdf");
    let scenario = |limits: &str| {
        let text = format!("(robot: (urdf: {urdf:?}, joint_limits: {limits:?}))");
        LoadedScenario::parse(&text, &dir.join("s.ron")).unwrap()
    };
    let build = |s| Setup::build(&s, &Default::default()).map(|_| ());
    let e = build(scenario("nowhere.yaml")).unwrap_err().to_string();
    assert!(e.contains("nowhere.yaml"), "{e}");
    std::fs::write(
        dir.join("bad.yaml"),
        "joint_limits:\n  joint2:\n    max_jerk: -3\n",
    )
    .unwrap();
    let e = build(scenario("bad.yaml")).unwrap_err().to_string();
    assert!(
        e.contains("bad.yaml:3") && e.contains("joint_limits.joint2.max_jerk"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn plans_keep_the_robots_own_limits_scaled_per_request() {
    // the quickstart with a slow joint1 in its joint_limits.yaml and half the acceleration asked
    let dir = std::env::temp_dir().join(format!("sg-limits-plan-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let ours = repo().join("assets/robots/nova2/joint_limits.yaml");
    let slow = std::fs::read_to_string(&ours).unwrap().replacen(
        "max_velocity: 3.14",
        "max_velocity: 0.5",
        1,
    );
    std::fs::write(dir.join("slow.yaml"), slow).unwrap();
    let text = std::fs::read_to_string(repo().join("scenarios/quickstart.ron"))
        .unwrap()
        .replace(
            "../assets/robots/nova2/joint_limits.yaml",
            &dir.join("slow.yaml").display().to_string(),
        )
        .replace(
            "seed: 1,\n)",
            "planning: (acceleration_scaling: 0.5),\n    seed: 1,\n)",
        );
    let s = LoadedScenario::parse(&text, &repo().join("scenarios/slow.ron")).unwrap();
    let mut search = Setup::build(&s, &Default::default())
        .unwrap()
        .shared_search()
        .unwrap();
    let opts = search.planning().clone();
    let limits = opts.joint_limits(6).unwrap();
    assert_eq!(limits.velocity[0], 0.5);
    assert_eq!(limits.velocity[1], URDF_VELOCITY);
    assert_eq!(limits.acceleration, vec![3.0; 6], "6 rad/s^2 scaled by 0.5");
    let upright =
        |x: f64, y: f64, yaw: f64| sharedgrasp::iso_from_xyz_rpy([x, y, 0.0], [0.0, 0.0, yaw]);
    let task = sharedgrasp::TaskSpec {
        init: upright(0.25, 0.35, 0.3),
        goal: upright(-0.2, 0.3, 1.2),
        method: sharedgrasp::Method::A,
        seed: 3,
    };
    let start = search.seed_config().to_vec();
    let answer = search.run_tasks(&[task], Some(&start)).remove(0).unwrap();
    let t = answer.plan.unwrap().trajectory.expect("the task plans");
    let (mut fastest, mut hardest) = (0.0f64, 0.0f64);
    for p in &t.points {
        assert!(p.velocities[0].abs() <= 0.5 + 1e-9, "{}", p.velocities[0]);
        for j in 0..6 {
            assert!(p.velocities[j].abs() <= limits.velocity[j] + 1e-9);
            assert!(p.accelerations[j].abs() <= 3.0 + 1e-9);
        }
        fastest = fastest.max(p.velocities[0].abs());
        hardest = hardest.max(p.accelerations.iter().fold(0.0, |m, a| m.max(a.abs())));
    }
    assert!(
        fastest > 0.25 && hardest > 2.9,
        "{fastest} {hardest}: the limits are used"
    );
}
