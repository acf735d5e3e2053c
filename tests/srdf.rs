//! A scenario's `robot.srdf`: the planning group's chain as base and tip, group states as named
//! configurations, and `disable_collisions` pairs on top of the sampled allowed-collision matrix
//! (honoured in checks, and kept out of the matrix cache).

mod common;

use std::path::{Path, PathBuf};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sharedgrasp::{
    AcmReason, CollisionQuery, CollisionWorld, ConfigSpec, LoadedScenario, PackageMap, Setup,
    UrdfRobot,
};

/// A fresh scratch folder for one test.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sg-srdf-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const STATES: &str = r#"
    <group_state name="home" group="arm">
        <joint name="joint1" value="0"/><joint name="joint2" value="0.4684"/>
        <joint name="joint3" value="-1.3719"/><joint name="joint4" value="0"/>
        <joint name="joint5" value="1.7695"/><joint name="joint6" value="0"/>
        <joint name="finger_joint" value="0.04"/>
    </group_state>
    <group_state name="half" group="arm">
        <joint name="joint1" value="1"/>
    </group_state>"#;

/// An SRDF for our Nova2: group `arm` from `base` to `tip`, the states, and `pairs` disabled.
fn srdf(base: &str, tip: &str, pairs: &[(&str, &str)]) -> String {
    let pairs: String = (pairs.iter())
        .map(|(a, b)| {
            format!("<disable_collisions link1=\"{a}\" link2=\"{b}\" reason=\"User\"/>\n")
        })
        .collect();
    format!(
        "<?xml version=\"1.0\"?>\n<robot name=\"nova2\">\n\
         <group name=\"arm\"><chain base_link=\"{base}\" tip_link=\"{tip}\"/></group>\n\
         {STATES}\n{pairs}</robot>\n"
    )
}

/// A scenario in `dir` over our Nova2 with the WRS gripper and no table; `robot` is extra
/// `robot` fields, `acm` the `collision.acm` options.
fn scenario(dir: &Path, robot: &str, acm: &str) -> Result<LoadedScenario, String> {
    let urdf = common::repo().join("assets/robots/nova2/nova2.urdf");
    let text = format!(
        "(robot: (urdf: {urdf:?}, {robot}), gripper: (preset: wrs), scene: (table: None), \
         collision: (acm: ({acm})))"
    );
    let path = dir.join("s.ron");
    std::fs::write(&path, text).unwrap();
    LoadedScenario::load(&path).map_err(|e| e.to_string())
}

fn setup(s: &LoadedScenario) -> Result<Setup, String> {
    Setup::build(s, &PackageMap::default()).map_err(|e| e.to_string())
}

fn robot(s: &LoadedScenario) -> Result<UrdfRobot, String> {
    setup(s).map(|s| s.robot)
}

fn world(s: &LoadedScenario) -> CollisionWorld {
    setup(s).unwrap().world
}

fn body(w: &CollisionWorld, name: &str) -> usize {
    w.bodies().iter().position(|b| b.name == name).unwrap()
}

#[test]
fn the_groups_chain_gives_base_and_tip_and_must_agree_with_given_ones() {
    let dir = scratch("chain");
    std::fs::write(dir.join("r.srdf"), srdf("Link1", "Link5", &[])).unwrap();
    let s = scenario(&dir, "srdf: \"r.srdf\"", "samples: 0").unwrap();
    let r = robot(&s).unwrap();
    assert_eq!(
        (r.chain.base_link.as_str(), r.chain.tip_link.as_str()),
        ("Link1", "Link5")
    );
    assert_eq!(r.chain.dof(), 4);
    // a given one that agrees is fine, one that differs names both and the file
    let s = scenario(&dir, "srdf: \"r.srdf\", tip: \"Link5\"", "samples: 0").unwrap();
    assert_eq!(robot(&s).unwrap().chain.tip_link, "Link5");
    let s = scenario(&dir, "srdf: \"r.srdf\", tip: \"Link6\"", "samples: 0").unwrap();
    let e = robot(&s).unwrap_err();
    assert!(
        e.contains("robot.tip")
            && e.contains("'Link6'")
            && e.contains("'Link5'")
            && e.contains("r.srdf"),
        "{e}"
    );
    // two chain groups and none chosen: the error names them; choosing one settles it
    let two = srdf("base_link", "Link6", &[]).replace(
        "</group>",
        "</group>\n<group name=\"wrist\"><chain base_link=\"Link4\" tip_link=\"Link6\"/></group>",
    );
    std::fs::write(dir.join("two.srdf"), two).unwrap();
    let s = scenario(&dir, "srdf: \"two.srdf\"", "samples: 0").unwrap();
    let e = robot(&s).unwrap_err();
    assert!(
        e.contains("two.srdf") && e.contains("'arm', 'wrist'") && e.contains("robot.group"),
        "{e}"
    );
    let s = scenario(&dir, "srdf: \"two.srdf\", group: \"wrist\"", "samples: 0").unwrap();
    assert_eq!(robot(&s).unwrap().chain.dof(), 2);
    let s = scenario(&dir, "srdf: \"two.srdf\", group: \"legs\"", "samples: 0").unwrap();
    assert!(robot(&s).unwrap_err().contains("no group named 'legs'"));
    let e = scenario(&dir, "group: \"arm\"", "samples: 0").unwrap_err();
    assert!(e.contains("robot.group: needs robot.srdf"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn group_states_are_configurations_by_name() {
    let dir = scratch("states");
    std::fs::write(dir.join("r.srdf"), srdf("base_link", "Link6", &[])).unwrap();
    let home = [0.0, 0.4684, -1.3719, 0.0, 1.7695, 0.0];
    let s = scenario(
        &dir,
        "srdf: \"r.srdf\", seed_config: \"home\"",
        "samples: 0",
    )
    .unwrap();
    let r = setup(&s).unwrap();
    assert_eq!(r.seed_config, home);
    // as the command line gives them (`plan --start`)
    let named: ConfigSpec = "home".parse().unwrap();
    assert_eq!(r.config(&named, "--start").unwrap(), home);
    let values: ConfigSpec = "0.1,-0.2,0,0,0,1".parse().unwrap();
    assert_eq!(
        r.config(&values, "--start").unwrap(),
        [0.1, -0.2, 0.0, 0.0, 0.0, 1.0]
    );
    assert!("0.1,x".parse::<ConfigSpec>().is_err());
    assert!("a,b".parse::<ConfigSpec>().is_err());
    let short: ConfigSpec = "0.1,0.2".parse().unwrap();
    let e = r.config(&short, "--start").unwrap_err().to_string();
    assert!(e.contains("--start") && e.contains("has 2 values"), "{e}");
    // a name the SRDF lacks, a state missing a chain joint: the file and the state are named
    let e = r
        .config(&ConfigSpec::Named("away".into()), "--start")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("r.srdf") && e.contains("'away'") && e.contains("home, half"),
        "{e}"
    );
    let s = scenario(
        &dir,
        "srdf: \"r.srdf\", seed_config: \"half\"",
        "samples: 0",
    )
    .unwrap();
    let e = robot(&s).unwrap_err();
    assert!(
        e.contains("r.srdf") && e.contains("'half'") && e.contains("'joint2'"),
        "{e}"
    );
    // a name without an SRDF is refused at load; a missing SRDF names the file
    let e = scenario(&dir, "seed_config: \"home\"", "samples: 0").unwrap_err();
    assert!(
        e.contains("robot.seed_config") && e.contains("no robot.srdf"),
        "{e}"
    );
    let s = scenario(&dir, "srdf: \"none.srdf\"", "samples: 0").unwrap();
    let e = robot(&s).unwrap_err();
    assert!(e.contains("none.srdf") && e.contains("cannot read"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The first configuration (by a fixed seed) where `w` reports two links colliding, with the pair.
fn link_collision(w: &CollisionWorld, pair: Option<(usize, usize)>) -> (Vec<f64>, usize, usize) {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut q = vec![0.0; w.chain.dof()];
    for _ in 0..200_000 {
        w.chain.random_config(&mut rng, &mut q);
        if let Some(h) = w.check(&CollisionQuery::robot(&q, 0.0))
            && w.is_link(h.a)
            && w.is_link(h.b)
            && pair.is_none_or(|p| p == (h.a.min(h.b), h.a.max(h.b)))
        {
            return (q, h.a.min(h.b), h.a.max(h.b));
        }
    }
    panic!("no link-link collision in the sample");
}

#[test]
fn an_srdf_exemption_is_honoured_on_top_of_ours() {
    let dir = scratch("exempt");
    let acm = "samples: 2000, cache: false";
    let plain = world(&scenario(&dir, "", acm).unwrap());
    let (_, a, b) = link_collision(&plain, None);
    let (na, nb) = (
        plain.body_name(a).to_string(),
        plain.body_name(b).to_string(),
    );
    assert_eq!(
        plain.acm().reason(a, b),
        None,
        "{na}-{nb} is checked without the SRDF"
    );
    // the SRDF also disables an adjacent pair (ours stays) and names a link we do not model
    let pairs = [
        (na.as_str(), nb.as_str()),
        ("Link1", "Link2"),
        ("Link3", "ghost_link"),
    ];
    std::fs::write(dir.join("r.srdf"), srdf("base_link", "Link6", &pairs)).unwrap();
    let with = world(&scenario(&dir, "srdf: \"r.srdf\"", acm).unwrap());
    assert_eq!(with.acm().reason(a, b), Some(AcmReason::Srdf));
    let (l1, l2) = (body(&with, "Link1"), body(&with, "Link2"));
    assert_eq!(with.acm().reason(l1, l2), Some(AcmReason::Adjacent));
    // a configuration where that pair is the only contact: colliding without, free with
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut q = vec![0.0; plain.chain.dof()];
    let mut found = 0;
    for _ in 0..200_000 {
        plain.chain.random_config(&mut rng, &mut q);
        let hit = plain.check(&CollisionQuery::robot(&q, 0.0));
        if hit.is_some_and(|h| (h.a.min(h.b), h.a.max(h.b)) == (a, b)) {
            let free = with.check(&CollisionQuery::robot(&q, 0.0));
            assert!(
                free.is_none_or(|h| (h.a.min(h.b), h.a.max(h.b)) != (a, b)),
                "the exempt pair {na}-{nb} was reported at {q:?}"
            );
            if free.is_none() {
                found += 1;
                break;
            }
        }
    }
    assert_eq!(found, 1, "a configuration where only {na}-{nb} collides");
    // the warnings: the unknown link, and the pair our sample saw touching
    let mut acm = plain.acm().clone();
    let srdf = sharedgrasp::Srdf::from_file(&dir.join("r.srdf")).unwrap();
    let warnings = acm.apply_srdf(&plain, &srdf);
    assert!(
        plain.acm().partial_contact(a, b).is_some(),
        "the sample saw {na}-{nb} touch"
    );
    assert_eq!(warnings.len(), 2, "{warnings:?}");
    assert!(warnings[0].contains("): ghost_link;"), "{warnings:?}");
    assert!(
        warnings[1].contains(&format!("{na}-{nb}"))
            && warnings[1].contains("may hide real collisions"),
        "{warnings:?}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_matrix_cache_does_not_mix_runs_with_and_without_an_srdf() {
    let dir = scratch("cache");
    let cache = dir.join("cache");
    // SAFETY of the test: the other tests of this binary sample with the cache off
    unsafe { std::env::set_var("SHAREDGRASP_CACHE", &cache) };
    let acm = "samples: 2000, cache: true";
    let fresh_plain = world(&scenario(&dir, "", "samples: 2000, cache: false").unwrap());
    let (_, a, b) = link_collision(&fresh_plain, None);
    let pair = [(fresh_plain.body_name(a), fresh_plain.body_name(b))];
    std::fs::write(dir.join("r.srdf"), srdf("base_link", "Link6", &pair)).unwrap();
    let first = world(&scenario(&dir, "", acm).unwrap());
    assert_eq!(
        std::fs::read_dir(&cache).unwrap().count(),
        1,
        "the matrix was cached"
    );
    let with = world(&scenario(&dir, "srdf: \"r.srdf\"", acm).unwrap());
    let again = world(&scenario(&dir, "", acm).unwrap());
    assert_eq!(
        std::fs::read_dir(&cache).unwrap().count(),
        1,
        "one entry for both"
    );
    assert_eq!(first.acm(), fresh_plain.acm());
    assert_eq!(
        again.acm(),
        fresh_plain.acm(),
        "the SRDF's pair did not leak into the cache"
    );
    assert_eq!(again.acm().reason(a, b), None);
    assert_eq!(with.acm().reason(a, b), Some(AcmReason::Srdf));
    // what the warnings rest on survives the cache
    assert_eq!(
        again.acm().partial_contact(a, b),
        fresh_plain.acm().partial_contact(a, b)
    );
    let mut expected = fresh_plain.acm().clone();
    let srdf = sharedgrasp::Srdf::from_file(&dir.join("r.srdf")).unwrap();
    expected.apply_srdf(&fresh_plain, &srdf);
    assert_eq!(with.acm(), &expected);
    std::fs::remove_dir_all(&dir).unwrap();
}

fn sg(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_sharedgrasp"))
        .args(args)
        .stdin(std::process::Stdio::null())
        .output()
        .expect("the binary starts")
}

#[test]
fn plan_start_takes_a_state_name_and_refuses_unknown_ones_with_code_2() {
    let dir = scratch("cli");
    std::fs::write(dir.join("r.srdf"), srdf("base_link", "Link6", &[])).unwrap();
    scenario(&dir, "srdf: \"r.srdf\"", "samples: 0").unwrap();
    let s = dir.join("s.ron");
    let s = s.to_str().unwrap();
    // a known state gets past the start: the scenario (no grasps) fails only after it
    let ok = sg(&["plan", "--scenario", s, "--start", "home", "--json"]);
    let err = String::from_utf8_lossy(&ok.stderr);
    assert!(
        err.contains("no grasp source") && !err.contains("--start"),
        "{err}"
    );
    for (start, says) in [
        ("away", &["r.srdf", "'away'"][..]),
        ("half", &["r.srdf", "'half'", "'joint2'"][..]),
        ("0.1,x", &["--start", "'x'"][..]),
    ] {
        let out = sg(&["plan", "--scenario", s, "--start", start, "--json"]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{start}: {err}");
        for w in says {
            assert!(err.contains(w), "{start}: {err} lacks {w}");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
