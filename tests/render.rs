//! `sharedgrasp render` on the quickstart scenario: each picture is a GLB the `gltf` crate reads
//! (nodes, materials, an animation over the plan's time or over its physics run) and a PNG of
//! the asked size that is not all background; same scenario, same bytes; bad input is exit code
//! 2 with one line.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use common::repo;
use serde_json::Value;
use sharedgrasp::{BodyKind, LoadedScenario, Method, PackageMap, Setup, iso_from_array};

struct Out {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

fn sg(args: &[&str]) -> Out {
    let out = Command::new(env!("CARGO_BIN_EXE_sharedgrasp"))
        .args(args)
        .current_dir(repo())
        .output()
        .expect("the binary runs");
    Out {
        code: out.status.code(),
        stdout: String::from_utf8(out.stdout).expect("stdout is UTF-8"),
        stderr: String::from_utf8(out.stderr).expect("stderr is UTF-8"),
    }
}

fn tmp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sharedgrasp-render-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp folder");
    d
}

/// Renders `what` of the quickstart into `dir` and returns the JSON summary.
fn render(what: &str, dir: &Path, extra: &[&str]) -> Value {
    let glb = dir.join(format!("{what}.glb"));
    let mut args = vec![
        "render",
        "--scenario",
        "scenarios/quickstart.ron",
        "--what",
        what,
        "--out",
        glb.to_str().unwrap(),
        "--json",
    ];
    args.extend(extra);
    let o = sg(&args);
    assert_eq!(o.code, Some(0), "{}", o.stderr);
    serde_json::from_str(o.stdout.trim()).expect("one JSON line")
}

/// Share of pixels that are not white.
fn drawn_share(rgb: &[u8]) -> f64 {
    let px = rgb.chunks(3);
    let n = px.len();
    px.filter(|p| p != &[255, 255, 255]).count() as f64 / n as f64
}

fn gltf_of(path: &Path) -> gltf::Gltf {
    gltf::Gltf::from_slice(&std::fs::read(path).expect("the GLB exists")).expect("a valid glTF")
}

/// Node name -> its material's colour, for the nodes with a mesh.
fn colours(g: &gltf::Gltf) -> BTreeMap<String, [f32; 4]> {
    g.nodes()
        .filter_map(|n| {
            let m = n.mesh()?;
            let p = m.primitives().next()?;
            Some((
                n.name()?.to_string(),
                p.material().pbr_metallic_roughness().base_color_factor(),
            ))
        })
        .collect()
}

fn quickstart() -> LoadedScenario {
    LoadedScenario::load(&repo().join("scenarios/quickstart.ron")).unwrap()
}

#[test]
fn scene_is_a_gltf_and_a_png_and_the_same_twice() {
    let dir = tmp_dir("scene");
    let j = render("scene", &dir, &[]);
    let glb = dir.join("scene.glb");
    let png = dir.join("scene.png");
    assert_eq!(j["glb"], glb.to_str().unwrap());
    assert_eq!(
        j["png"],
        png.to_str().unwrap(),
        "the PNG goes beside the GLB"
    );
    assert!(j["animation_seconds"].is_null());
    let g = gltf_of(&glb);
    // the root, one node per robot body, the table, the post and the object at both poses
    let setup = Setup::build(&quickstart(), &PackageMap::default()).unwrap();
    let world = &setup.world;
    let bodies = world
        .bodies()
        .iter()
        .filter(|b| !matches!(b.kind, BodyKind::Object | BodyKind::HeldObject))
        .count();
    assert_eq!(g.nodes().count(), 1 + bodies + 2);
    assert_eq!(j["nodes"], g.nodes().count());
    let c = colours(&g);
    for name in [
        "table",
        "post",
        "gripper_palm",
        "object_init",
        "object_goal",
    ] {
        assert!(c.contains_key(name), "no node {name}: {:?}", c.keys());
    }
    assert_ne!(c["object_init"], c["object_goal"]);
    // links, gripper, table, obstacle, and the object at each pose
    assert_eq!(g.materials().count(), 6);
    let blob = g.blob.as_deref().expect("a BIN chunk");
    let mut triangles = 0;
    for m in g.meshes() {
        let p = m.primitives().next().unwrap();
        let pos = p.get(&gltf::Semantic::Positions).unwrap();
        assert!(pos.min().is_some() && pos.max().is_some());
        let r = p.reader(|_| Some(blob));
        let n = r.read_positions().unwrap().count();
        assert_eq!(r.read_normals().unwrap().count(), n);
        triangles += r.read_indices().unwrap().into_u32().count() / 3;
    }
    assert_eq!(j["triangles"], triangles);
    let (w, h, rgb) = common::png_rgb(&png);
    assert_eq!((w, h), (800, 600));
    assert!(drawn_share(&rgb) > 0.2, "{}", drawn_share(&rgb));
    // same scenario, same bytes
    let (a, b) = (std::fs::read(&glb).unwrap(), std::fs::read(&png).unwrap());
    render("scene", &dir, &[]);
    assert!(std::fs::read(&glb).unwrap() == a, "the GLB changed");
    assert!(std::fs::read(&png).unwrap() == b, "the PNG changed");
}

#[test]
fn grasps_are_coloured_by_the_analytic_answer() {
    let dir = tmp_dir("grasps");
    let png = dir.join("g.png");
    let j = render(
        "grasps",
        &dir,
        &["--png", png.to_str().unwrap(), "--size", "320x240"],
    );
    let g = gltf_of(&dir.join("grasps.glb"));
    let n = j["candidates"].as_u64().unwrap() as usize;
    // root, table, post, the object twice, every candidate at both poses
    assert_eq!(g.nodes().count(), 1 + 2 + 2 + 2 * n);
    let c = colours(&g);
    let pose = |k: &str| iso_from_array(&serde_json::from_value::<Vec<f64>>(j[k].clone()).unwrap());
    let (init, goal) = (pose("init").unwrap(), pose("goal").unwrap());
    let answer = Setup::build(&quickstart(), &PackageMap::default())
        .unwrap()
        .shared_search()
        .unwrap()
        .query(&init, &goal, Method::A, 0)
        .unwrap();
    assert!(!answer.shared.is_empty());
    assert_eq!(j["shared"], serde_json::json!(answer.shared));
    for (which, feasible) in [
        ("init", &answer.feasible_init),
        ("goal", &answer.feasible_goal),
    ] {
        // one colour per class: shared, here only, nowhere
        let mut class: BTreeMap<u8, [f32; 4]> = BTreeMap::new();
        for i in 0..n as u32 {
            let k = if answer.shared.contains(&i) {
                0
            } else if feasible.contains(&i) {
                1
            } else {
                2
            };
            let col = c[&format!("grasp_{which}_{i}")];
            let seen = *class.entry(k).or_insert(col);
            assert_eq!(seen, col, "grasp {i} at {which}");
        }
        let cols: Vec<_> = class.values().collect();
        for a in 0..cols.len() {
            for b in a + 1..cols.len() {
                assert_ne!(cols[a], cols[b], "two classes share a colour");
            }
        }
        // shared is green
        let s = class[&0];
        assert!(s[1] > s[0] && s[1] > s[2], "{s:?}");
    }
    let (w, h, rgb) = common::png_rgb(&png);
    assert_eq!((w, h), (320, 240));
    assert!(drawn_share(&rgb) > 0.2);
}

#[test]
fn trajectory_animates_the_planned_pick_and_place() {
    let dir = tmp_dir("trajectory");
    let j = render("trajectory", &dir, &["--size", "200x150"]);
    let seconds = j["animation_seconds"].as_f64().expect("an animation");
    assert!(seconds > 1.0, "{seconds}");
    assert!(j["grasp"].is_u64());
    let shared: Vec<u64> = serde_json::from_value(j["shared"].clone()).unwrap();
    assert!(shared.contains(&j["grasp"].as_u64().unwrap()));
    let g = gltf_of(&dir.join("trajectory.glb"));
    let blob = g.blob.as_deref().unwrap();
    let anim = g.animations().next().expect("an animation");
    let mut moved: BTreeMap<String, Vec<[f32; 3]>> = BTreeMap::new();
    for ch in anim.channels() {
        let input = ch.sampler().input();
        let lo = input.min().unwrap()[0].as_f64().unwrap() as f32;
        let hi = input.max().unwrap()[0].as_f64().unwrap() as f32;
        assert_eq!(lo, 0.0);
        assert!((hi as f64 - seconds).abs() < 1e-4, "{hi} vs {seconds}");
        let r = ch.reader(|_| Some(blob));
        let times: Vec<f32> = r.read_inputs().unwrap().collect();
        // 30 keyframes a second, and the end
        assert_eq!(times.len(), (seconds * 30.0).ceil() as usize + 1);
        if let Some(gltf::animation::util::ReadOutputs::Translations(t)) = r.read_outputs() {
            let name = ch.target().node().name().unwrap().to_string();
            moved.insert(name, t.collect());
        }
    }
    // the object goes from its initial to its goal pose; the fingers move
    let pose = |k: &str| serde_json::from_value::<Vec<f64>>(j[k].clone()).unwrap();
    let (init, goal) = (pose("init"), pose("goal"));
    let object = &moved["object"];
    let near = |p: [f32; 3], q: &[f64]| (0..3).all(|i| (p[i] as f64 - q[i]).abs() < 1e-3);
    assert!(near(object[0], &init), "{:?} vs {init:?}", object[0]);
    assert!(near(*object.last().unwrap(), &goal), "{:?}", object.last());
    for name in ["gripper_finger_left", "gripper_palm"] {
        let t = &moved[name];
        assert!(t.windows(2).any(|w| w[0] != w[1]), "{name} never moves");
    }
    assert!(!moved.contains_key("table"), "the table stays put");
    let (w, h, rgb) = common::png_rgb(&dir.join("trajectory.png"));
    assert_eq!((w, h), (200, 150));
    assert!(drawn_share(&rgb) > 0.2);
    // planned again from the same seed: the same motion, byte for byte
    let glb = std::fs::read(dir.join("trajectory.glb")).unwrap();
    render("trajectory", &dir, &["--size", "200x150"]);
    assert!(std::fs::read(dir.join("trajectory.glb")).unwrap() == glb);
}

#[test]
fn execution_animates_the_physics_run() {
    let dir = tmp_dir("execution");
    let planned = render("trajectory", &dir, &["--size", "200x150"]);
    let j = render("execution", &dir, &["--size", "200x150"]);
    // the same task and grasp as the plan's picture, played through the settling after it
    for k in ["init", "goal", "grasp"] {
        assert_eq!(j[k], planned[k], "{k}");
    }
    let e = &j["execution"];
    assert_eq!(e["executed"], true, "{e}");
    let seconds = j["animation_seconds"].as_f64().expect("an animation");
    let simulated = e["simulated_s"].as_f64().unwrap();
    assert!(
        (seconds - simulated).abs() < 1e-6,
        "{seconds} vs {simulated}"
    );
    assert!(seconds > planned["animation_seconds"].as_f64().unwrap());
    // the object's last keyframe is where the simulation left it, near but not at the goal
    let g = gltf_of(&dir.join("execution.glb"));
    let blob = g.blob.as_deref().unwrap();
    let anim = g.animations().next().expect("an animation");
    let object = anim
        .channels()
        .filter(|ch| ch.target().node().name() == Some("object"))
        .find_map(|ch| match ch.reader(|_| Some(blob)).read_outputs() {
            Some(gltf::animation::util::ReadOutputs::Translations(t)) => {
                Some(t.collect::<Vec<_>>())
            }
            _ => None,
        })
        .expect("the object moves");
    let rest: Vec<f64> = serde_json::from_value(e["final_pose"].clone()).unwrap();
    let last = object.last().unwrap();
    assert!(
        (0..3).all(|i| (last[i] as f64 - rest[i]).abs() < 1e-5),
        "{last:?} vs {rest:?}"
    );
    let goal: Vec<f64> = serde_json::from_value(j["goal"].clone()).unwrap();
    assert!(
        (0..3).any(|i| last[i] as f64 != goal[i]),
        "the simulation's own pose"
    );
    let (w, h, _) = common::png_rgb(&dir.join("execution.png"));
    assert_eq!((w, h), (200, 150));
    // the text line says how it went
    let glb = dir.join("x.glb");
    let o = sg(&[
        "render",
        "--scenario",
        "scenarios/quickstart.ron",
        "--what",
        "execution",
        "--out",
        glb.to_str().unwrap(),
        "--size",
        "64x48",
    ]);
    assert_eq!(o.code, Some(0), "{}", o.stderr);
    assert!(
        o.stdout.contains("executed: the object rests"),
        "{}",
        o.stdout
    );
}

#[test]
fn given_poses_are_checked() {
    let dir = tmp_dir("bad");
    let out = dir.join("x.glb");
    let out = out.to_str().unwrap();
    let base = [
        "render",
        "--scenario",
        "scenarios/quickstart.ron",
        "--what",
        "scene",
    ];
    let run = |extra: &[&str]| {
        let mut a = base.to_vec();
        a.extend(["--out", out]);
        a.extend(extra);
        sg(&a)
    };
    let one_line = |o: &Out, needles: &[&str]| {
        assert_eq!(o.code, Some(2), "{}", o.stderr);
        assert!(!o.stderr.contains("panicked"), "{}", o.stderr);
        assert_eq!(o.stderr.lines().count(), 1, "{}", o.stderr);
        for n in needles {
            assert!(o.stderr.contains(n), "{n:?} not in {}", o.stderr);
        }
    };
    let missing = sg(&[
        "render",
        "--scenario",
        "scenarios/nowhere.ron",
        "--what",
        "scene",
        "--out",
        out,
    ]);
    one_line(&missing, &["nowhere.ron"]);
    let upright = "[0.1, 0.3, 0.0, 0, 0, 0, 1]";
    one_line(
        &run(&["--init", "[0.1, 0.3, NaN, 0, 0, 0, 1]", "--goal", upright]),
        &["--init", "non-finite"],
    );
    one_line(
        &run(&["--init", "[1, 2]", "--goal", upright]),
        &["--init", "7 numbers"],
    );
    one_line(&run(&["--init", upright]), &["--goal"]);
    // floating half a metre above the table
    one_line(
        &run(&[
            "--init",
            "[0.1, 0.3, 0.5, 0, 0, 0.38268343, 0.92387953]",
            "--goal",
            upright,
        ]),
        &["quickstart.ron", "initial pose"],
    );
    assert!(!Path::new(out).exists(), "nothing written for bad input");
}

#[test]
fn a_resting_pose_from_the_json_is_taken_back() {
    // the poses the summary reports render the same picture when given back
    let dir = tmp_dir("given");
    let j = render("scene", &dir, &["--size", "64x48"]);
    let arr = |k: &str| j[k].to_string();
    let (init, goal) = (arr("init"), arr("goal"));
    let again = render(
        "scene",
        &dir,
        &["--size", "64x48", "--init", &init, "--goal", &goal],
    );
    assert_eq!(again["shared"], j["shared"]);
    assert_eq!(again["triangles"], j["triangles"]);
}
