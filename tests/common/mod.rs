//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sharedgrasp::{Chain, ChainSpec, LoadedScenario, PackageMap, Setup, UrdfRobot};

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The bundled quickstart scenario, built.
pub fn quickstart() -> Setup {
    let loaded = LoadedScenario::load(&repo().join("scenarios/quickstart.ron")).expect("loads");
    Setup::build(&loaded, &PackageMap::default()).expect("builds")
}

pub fn nova2() -> UrdfRobot {
    UrdfRobot::from_file(
        &repo().join("assets/robots/nova2/nova2.urdf"),
        &PackageMap::default(),
        &ChainSpec::default(),
    )
    .expect("our Nova2 URDF loads")
}

/// `../shared`, when the checks against it are asked for (SHAREDGRASP_SHARED=1 or a path).
pub fn shared() -> Option<PathBuf> {
    let v = std::env::var("SHAREDGRASP_SHARED").ok()?;
    let p = if v == "1" {
        repo().join("../shared")
    } else {
        PathBuf::from(v)
    };
    assert!(
        p.is_dir(),
        "SHAREDGRASP_SHARED points at {}, which is not a folder",
        p.display()
    );
    Some(p)
}

pub fn official_nova2(shared: &Path) -> UrdfRobot {
    let mut packages = PackageMap::default();
    packages.insert(
        "dobot_rviz",
        shared.join("assets/nova2_official/dobot_rviz"),
    );
    UrdfRobot::from_file(
        &shared.join("assets/nova2_official/dobot_rviz/urdf/nova2_robot.urdf"),
        &packages,
        &ChainSpec::default(),
    )
    .expect("the official Nova2 URDF loads")
}

/// A uniformly random configuration inside the joint limits.
pub fn random_q(chain: &Chain, rng: &mut ChaCha8Rng) -> Vec<f64> {
    let mut q = vec![0.0; chain.dof()];
    chain.random_config(rng, &mut q);
    q
}

/// A binary STL of a tetrahedron with corners `v`, faces wound outward for the default corners.
pub fn tetra_stl(v: [[f32; 3]; 4]) -> Vec<u8> {
    let faces = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&(faces.len() as u32).to_le_bytes());
    for f in faces {
        b.extend_from_slice(&[0u8; 12]);
        for i in f {
            for c in v[i] {
                b.extend_from_slice(&c.to_le_bytes());
            }
        }
        b.extend_from_slice(&[0u8; 2]);
    }
    b
}

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// A bundled scenario with text edits applied, parsed as if it were the file `as_name` in
/// `scenarios/`. Every pattern must occur: an edit that no longer matches the bundled file fails
/// the test instead of silently testing the unedited scenario.
pub fn edited_scenario(
    file: &str,
    edits: &[(&str, &str)],
    as_name: &str,
) -> sharedgrasp::LoadedScenario {
    let mut text = std::fs::read_to_string(repo().join("scenarios").join(file)).unwrap();
    for (from, to) in edits {
        assert!(
            text.contains(from),
            "scenarios/{file} no longer contains {from:?}"
        );
        text = text.replacen(from, to, 1);
    }
    sharedgrasp::LoadedScenario::parse(&text, &repo().join("scenarios").join(as_name)).unwrap()
}

/// Runs `f` on a rayon pool of `threads` threads (for the same-output-at-any-thread-count tests).
pub fn on_threads<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a thread pool")
        .install(f)
}

/// Checks a table's classification rows: P, R and F1 (percent) agree with the tp / fp / fn
/// counts (0/0 counting as 0), the method is one of the paper's four, and every F1 is at least
/// `floor`.
pub fn check_prf_rows(rows: &[serde_json::Value], floor: f64) {
    for row in rows {
        let n = |k: &str| row[k].as_f64().unwrap();
        let (tp, fp, fn_) = (n("tp"), n("fp"), n("fn"));
        let pct = |a: f64, b: f64| if b > 0.0 { 100.0 * a / b } else { 0.0 };
        let (p, r) = (pct(tp, tp + fp), pct(tp, tp + fn_));
        assert!(
            (n("precision") - p).abs() < 1e-9 && (n("recall") - r).abs() < 1e-9,
            "{row}"
        );
        let f1 = if p + r > 0.0 {
            2.0 * p * r / (p + r)
        } else {
            0.0
        };
        assert!((n("f1") - f1).abs() < 1e-9, "{row}");
        assert!(["J", "D", "L", "F"].contains(&row["method"].as_str().unwrap()));
        assert!(n("f1") >= floor, "at least {floor}: {row}");
    }
}

/// A PNG file decoded: (width, height, RGB bytes); the pictures are written as RGB.
pub fn png_rgb(path: &Path) -> (u32, u32, Vec<u8>) {
    let file = std::fs::File::open(path).expect("the PNG exists");
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .expect("a PNG");
    let mut buf = vec![0; reader.output_buffer_size().expect("a size")];
    let info = reader.next_frame(&mut buf).expect("one frame");
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}
pub mod enclosure;
