//! Fuzzing every file reader with mutated valid files: URDF, SRDF, ROS `package.xml`, STL (binary
//! and ASCII), OBJ, energy models (safetensors and their metadata), datasets (`.npy` arrays and
//! `header.json`), grasp files (CSV and RON) and MoveIt's `joint_limits.yaml`.
//!
//! Seeds are our own assets (`assets/robots/nova2/nova2.urdf`, `assets/objects/drill.obj`,
//! `assets/robots/nova2/joint_limits.yaml`) or files written here (the SRDF, the `package.xml`);
//! nothing is read from `../shared`. Mutations: truncation, byte flips, removed, duplicated and
//! inserted lines, and numbers replaced by `nan`, `inf`, `-1`, `1e300`, huge integers and the
//! like. Every case must return (no panic) within [`LIMIT`], an error must
//! name the file, and an input that is invalid by construction (a NaN where a number must be
//! finite, a truncated binary file, a missing required element) must be an error.
//!
//! Cases per property test come from `SHAREDGRASP_FUZZ_CASES` (default 2000, for every reader but
//! `package.xml`, which takes an eighth as each case searches a folder on disk; the whole file
//! took 15 s in release on 2 shared cores); the finite sets of defects (every
//! coordinate of an STL, every cell of a grasp CSV, every field of a dataset header) are tried
//! in full by plain tests. A deeper run is opt in:
//!
//! ```text
//! SHAREDGRASP_FUZZ_CASES=20000 SHAREDGRASP_FUZZ_SEED=7 cargo test --release --test fuzz_readers
//! ```
//!
//! The seed is fixed (15, or `SHAREDGRASP_FUZZ_SEED`), so a run is repeatable.

mod common;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{OnceLock, mpsc};
use std::time::Duration;

use common::repo;
use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::RngSeed;
use sharedgrasp::{
    ChainSpec, DATASET_FORMAT, Dataset, Encoding, EnergyModel, Grasp, GraspSet, Header,
    MODEL_FORMAT, Mlp, ModelMeta, MoveitLimits, PackageMap, PackageSearch, PlanningOptions, Srdf,
    Thresholds, TriMesh, UrdfRobot, iso_from_xyz_rpy, write_npy,
};

/// How long one case may take: generous, as the machine may be loaded; a reader that hangs or
/// goes quadratic on a small file misses it by far.
const LIMIT: Duration = Duration::from_secs(20);

fn cases() -> u32 {
    std::env::var("SHAREDGRASP_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2000)
}

/// A fixed seed, so that a run is repeatable; `SHAREDGRASP_FUZZ_SEED` picks another.
fn seed() -> u64 {
    std::env::var("SHAREDGRASP_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(15)
}

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: cases(),
        rng_seed: RngSeed::Fixed(seed()),
        // the seed reproduces a failure; no regression files are written into tests/
        failure_persistence: None,
        // a failing case is reported as found: shrinking a hang would take LIMIT per step
        max_shrink_iters: 64,
        ..ProptestConfig::default()
    }
}

/// A new scratch folder (tests run in parallel, so each call gets its own); the caller removes
/// it.
fn scratch(name: &str) -> PathBuf {
    static NEXT: AtomicUsize = AtomicUsize::new(0);
    let k = NEXT.fetch_add(1, Ordering::Relaxed);
    let d = std::env::temp_dir().join(format!("sg-fuzz-{}-{k}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `f` on its own thread, failing the case if it panics or takes longer than [`LIMIT`].
fn guarded<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    match rx.recv_timeout(LIMIT) {
        Ok(v) => v,
        Err(mpsc::RecvTimeoutError::Timeout) => panic!("the reader took longer than {LIMIT:?}"),
        Err(mpsc::RecvTimeoutError::Disconnected) => panic!("the reader panicked"),
    }
}

/// A reader's result with its error as text.
fn run<T: Send + 'static, E: std::fmt::Display>(
    f: impl FnOnce() -> Result<T, E> + Send + 'static,
) -> Result<T, String> {
    guarded(move || f().map_err(|e| e.to_string()))
}

/// What may replace a number.
const BAD_NUMBERS: [&str; 10] = [
    "nan",
    "inf",
    "-inf",
    "-1",
    "0",
    "1e300",
    "-1e300",
    "99999999999999999999999",
    "1e-300",
    "",
];

/// Replacements that can never be a finite number.
const NON_FINITE: [&str; 4] = ["nan", "inf", "-inf", "1e400"];

/// Byte spans of the numbers in `text`: a digit run (with sign, point and exponent) not glued
/// to a preceding letter, so that `link1` is a name, not a number.
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = (b[i].is_ascii_digit()
            || (b[i] == b'-' && b.get(i + 1).is_some_and(|c| c.is_ascii_digit())))
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_'));
        if !starts {
            i += 1;
            continue;
        }
        let mut j = i + 1;
        while j < b.len()
            && (b[j].is_ascii_digit()
                || b[j] == b'.'
                || ((b[j] == b'e' || b[j] == b'E') && j + 1 < b.len())
                || ((b[j] == b'-' || b[j] == b'+') && matches!(b[j - 1], b'e' | b'E')))
        {
            j += 1;
        }
        out.push((i, j));
        i = j;
    }
    out
}

/// `text` with the span `at` replaced by `with`.
fn splice(text: &str, (a, b): (usize, usize), with: &str) -> String {
    format!("{}{with}{}", &text[..a], &text[b..])
}

/// A generic mutation of a text or binary file.
#[derive(Debug, Clone)]
enum Mutation {
    Truncate(Index),
    Flip(Index, u8),
    RemoveLine(Index),
    DuplicateLine(Index),
    InsertLine(Index, &'static str),
    Number(Index, &'static str),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        any::<Index>().prop_map(Mutation::Truncate),
        (any::<Index>(), any::<u8>()).prop_map(|(i, b)| Mutation::Flip(i, b)),
        any::<Index>().prop_map(Mutation::RemoveLine),
        any::<Index>().prop_map(Mutation::DuplicateLine),
        (
            any::<Index>(),
            prop::sample::select(vec![
                "",
                "<",
                "<joint name=\"j\" type=\"revolute\">",
                "</robot>",
                "v 0 0 0",
                "f 1 1 1",
                "f 0 -1 99999",
                "vertex nan 0 0",
                "endsolid",
                "0,0.05,0,0,0,1,0,0,0,1,0,0,0,1",
                "(p: (0, 0, 0)",
                "{\"a\": 1}",
            ])
        )
            .prop_map(|(i, l)| Mutation::InsertLine(i, l)),
        (any::<Index>(), prop::sample::select(BAD_NUMBERS.to_vec()))
            .prop_map(|(i, n)| Mutation::Number(i, n)),
    ]
}

/// Applies `m` to `bytes`; line and number mutations work on the text (lossily decoded).
fn apply(bytes: &[u8], m: &Mutation) -> Vec<u8> {
    let lines = || -> Vec<String> {
        String::from_utf8_lossy(bytes)
            .split('\n')
            .map(str::to_string)
            .collect()
    };
    match m {
        Mutation::Truncate(i) => bytes[..i.index(bytes.len() + 1)].to_vec(),
        Mutation::Flip(i, b) => {
            let mut v = bytes.to_vec();
            if !v.is_empty() {
                let k = i.index(v.len());
                v[k] = *b;
            }
            v
        }
        Mutation::RemoveLine(i) => {
            let mut l = lines();
            l.remove(i.index(l.len()));
            l.join("\n").into_bytes()
        }
        Mutation::DuplicateLine(i) => {
            let mut l = lines();
            let k = i.index(l.len());
            l.insert(k, l[k].clone());
            l.join("\n").into_bytes()
        }
        Mutation::InsertLine(i, s) => {
            let mut l = lines();
            l.insert(i.index(l.len() + 1), s.to_string());
            l.join("\n").into_bytes()
        }
        Mutation::Number(i, n) => {
            let text = String::from_utf8_lossy(bytes).to_string();
            let spans = number_spans(&text);
            if spans.is_empty() {
                return bytes.to_vec();
            }
            splice(&text, spans[i.index(spans.len())], n).into_bytes()
        }
    }
}

/// An error must name the file it is about.
fn names(r: &Result<impl Sized, String>, file: &str) -> Result<(), TestCaseError> {
    if let Err(e) = r {
        prop_assert!(e.contains(file), "error does not name {file}: {e}");
    }
    Ok(())
}

// ---------------------------------------------------------------- URDF

fn nova2() -> String {
    std::fs::read_to_string(repo().join("assets/robots/nova2/nova2.urdf")).unwrap()
}

fn urdf(text: String) -> Result<UrdfRobot, String> {
    run(move || {
        UrdfRobot::from_str(
            &text,
            Path::new("fuzz.urdf"),
            &PackageMap::default(),
            &ChainSpec::default(),
        )
    })
}

/// A defect that makes a generated URDF invalid, with what its error must say.
#[derive(Debug, Clone, Copy)]
enum UrdfDefect {
    OriginNumber(usize, &'static str),
    AxisNumber(usize, &'static str),
    LimitNumber(&'static str, &'static str),
    NoLimit,
    NegativeLimit(&'static str),
    DuplicateJoint,
    DuplicateLink,
    MissingParent,
    BoxSize(usize, &'static str),
}

fn urdf_defect() -> impl Strategy<Value = UrdfDefect> {
    let non_finite = || prop::sample::select(NON_FINITE.to_vec());
    prop_oneof![
        (0usize..6, non_finite()).prop_map(|(k, v)| UrdfDefect::OriginNumber(k, v)),
        (0usize..3, non_finite()).prop_map(|(k, v)| UrdfDefect::AxisNumber(k, v)),
        (
            prop::sample::select(vec!["lower", "upper"]),
            prop::sample::select(vec!["nan", "x", ""])
        )
            .prop_map(|(a, v)| UrdfDefect::LimitNumber(a, v)),
        Just(UrdfDefect::NoLimit),
        prop::sample::select(vec!["velocity", "effort"]).prop_map(UrdfDefect::NegativeLimit),
        Just(UrdfDefect::DuplicateJoint),
        Just(UrdfDefect::DuplicateLink),
        Just(UrdfDefect::MissingParent),
        (
            0usize..3,
            prop::sample::select(vec!["0", "-1", "nan", "inf"])
        )
            .prop_map(|(k, v)| UrdfDefect::BoxSize(k, v)),
    ]
}

/// A chain of `n` joints (revolute or prismatic by the bits of `kinds`), joint `bad` (< n)
/// given `defect` when there is one.
fn generated_urdf(n: usize, kinds: u32, bad: usize, defect: Option<UrdfDefect>) -> String {
    use UrdfDefect::*;
    let mut s = String::from("<robot name=\"g\">\n<link name=\"l0\"/>\n");
    for i in 1..=n {
        let mut origin = ["0", "0", "0.1", "0", "0", "0.5"].map(str::to_string);
        let mut axis = ["0", "0", "1"].map(str::to_string);
        let mut size = ["0.1", "0.1", "0.1"].map(str::to_string);
        let mut limit = [
            ("lower", "-1"),
            ("upper", "1"),
            ("effort", "10"),
            ("velocity", "2"),
        ]
        .map(|(a, v)| (a, v.to_string()));
        let mut has_limit = true;
        let mut name = format!("j{i}");
        let mut link = format!("l{i}");
        let mut parent = format!("l{}", i - 1);
        match defect {
            Some(d) if i - 1 == bad => match d {
                OriginNumber(k, v) => origin[k] = v.into(),
                AxisNumber(k, v) => axis[k] = v.into(),
                BoxSize(k, v) => size[k] = v.into(),
                LimitNumber(a, v) => limit
                    .iter_mut()
                    .filter(|l| l.0 == a)
                    .for_each(|l| l.1 = v.into()),
                NegativeLimit(a) => limit
                    .iter_mut()
                    .filter(|l| l.0 == a)
                    .for_each(|l| l.1 = "-1".into()),
                NoLimit => has_limit = false,
                // the next joint's name, or the previous one's for the last
                DuplicateJoint => name = format!("j{}", if i < n { i + 1 } else { i - 1 }),
                DuplicateLink => link = "l0".into(),
                MissingParent => parent = "nowhere".into(),
            },
            _ => {}
        }
        let kind = if (kinds >> (i % 32)) & 1 == 1 {
            "prismatic"
        } else {
            "revolute"
        };
        let limit = if has_limit {
            let attrs: String = limit.iter().map(|(a, v)| format!("{a}=\"{v}\" ")).collect();
            format!("<limit {attrs}/>")
        } else {
            String::new()
        };
        s += &format!(
            "<link name=\"{link}\"><collision><geometry><box size=\"{}\"/></geometry></collision></link>\n\
             <joint name=\"{name}\" type=\"{kind}\"><parent link=\"{parent}\"/><child link=\"{link}\"/>\
             <origin xyz=\"{}\" rpy=\"{}\"/><axis xyz=\"{}\"/>{limit}</joint>\n",
            size.join(" "),
            origin[..3].join(" "),
            origin[3..].join(" "),
            axis.join(" "),
        );
    }
    s + "</robot>\n"
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn urdf_mutations_are_errors_or_finite_robots(ms in prop::collection::vec(mutation(), 1..4)) {
        let seed = nova2();
        let mut bytes = seed.clone().into_bytes();
        for m in &ms {
            bytes = apply(&bytes, m);
        }
        let text = String::from_utf8_lossy(&bytes).to_string();
        let cut_early = !text.contains("</robot>");
        let r = urdf(text);
        names(&r, "fuzz.urdf")?;
        if cut_early {
            prop_assert!(r.is_err(), "a URDF without </robot> loaded");
        }
        if let Ok(robot) = r {
            let p = robot.chain.tip_pose(&vec![0.1; robot.chain.dof()]);
            prop_assert!(p.translation.vector.iter().all(|v| v.is_finite()));
            for j in &robot.chain.joints {
                prop_assert!(j.lower <= j.upper && j.velocity >= 0.0, "{j:?}");
            }
        }
    }

    #[test]
    fn generated_urdf_defects_are_refused(
        n in 1usize..8,
        kinds in any::<u32>(),
        bad in any::<Index>(),
        defect in urdf_defect(),
    ) {
        let bad = bad.index(n);
        // a duplicate joint name needs a second joint
        prop_assume!(n > 1 || !matches!(defect, UrdfDefect::DuplicateJoint));
        prop_assert!(urdf(generated_urdf(n, kinds, bad, None)).is_ok());
        let r = urdf(generated_urdf(n, kinds, bad, Some(defect)));
        names(&r, "fuzz.urdf")?;
        let joint = format!("j{}", bad + 1);
        let e = match r {
            Err(e) => e,
            Ok(_) => return Err(TestCaseError::fail(format!("{defect:?} at {joint} loaded"))),
        };
        let want: &str = match defect {
            UrdfDefect::NoLimit | UrdfDefect::NegativeLimit(_) | UrdfDefect::OriginNumber(..) => &joint,
            UrdfDefect::DuplicateJoint => "two joints",
            UrdfDefect::DuplicateLink => "two links",
            UrdfDefect::MissingParent => "nowhere",
            _ => "",
        };
        prop_assert!(e.contains(want), "{defect:?}: {e}");
    }
}

// ---------------------------------------------------------------- SRDF

/// A MoveIt-style SRDF for our Nova2, with one of each element the reader knows.
const NOVA2_SRDF: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<!-- written for the fuzz test -->
<robot name="nova2">
    <virtual_joint name="world_joint" type="fixed" parent_frame="world" child_link="base_link"/>
    <group name="arm">
        <chain base_link="base_link" tip_link="Link6"/>
    </group>
    <group name="wrist">
        <joint name="joint5"/>
        <link name="Link6"/>
    </group>
    <group name="all"><group name="arm"/><group name="wrist"/></group>
    <group_state name="home" group="arm">
        <joint name="joint1" value="0"/>
        <joint name="joint2" value="0.4684"/>
        <joint name="joint3" value="-1.3719"/>
        <joint name="joint4" value="0"/>
        <joint name="joint5" value="1.7695"/>
        <joint name="joint6" value="0"/>
    </group_state>
    <group_state name="tilted" group="wrist">
        <joint name="joint5" value="0.5"/>
    </group_state>
    <end_effector name="hand" parent_link="Link6" group="wrist"/>
    <passive_joint name="joint6"/>
    <disable_collisions link1="Link1" link2="Link2" reason="Adjacent"/>
    <disable_collisions link1="Link1" link2="Link4" reason="Never"/>
    <disable_collisions link1="base_link" link2="Link1" reason="Adjacent"/>
    <enable_collisions link1="Link4" link2="Link1"/>
</robot>
"#;

fn srdf(text: String) -> Result<Srdf, String> {
    run(move || Srdf::from_str(&text, Path::new("fuzz.srdf")))
}

/// A loaded SRDF is consistent: finite values, states of groups that exist.
fn consistent(s: &Srdf) -> Result<(), TestCaseError> {
    for st in &s.states {
        prop_assert!(s.group(&st.group).is_some(), "{st:?}");
        prop_assert!(
            st.joints.values().flatten().all(|v| v.is_finite()),
            "{st:?}"
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn srdf_mutations_are_errors_or_consistent(ms in prop::collection::vec(mutation(), 1..4)) {
        let mut bytes = NOVA2_SRDF.as_bytes().to_vec();
        for m in &ms {
            bytes = apply(&bytes, m);
        }
        let text = String::from_utf8_lossy(&bytes).to_string();
        let cut_early = !text.contains("</robot>");
        let r = srdf(text);
        names(&r, "fuzz.srdf")?;
        if let Err(e) = &r {
            prop_assert!(e.starts_with("fuzz.srdf:"), "no line: {e}");
        }
        if cut_early {
            prop_assert!(r.is_err(), "an SRDF without </robot> loaded");
        }
        if let Ok(s) = r {
            consistent(&s)?;
        }
    }
}

proptest! {
    // an eighth of the cases: each writes a file and searches a folder (about 4 ms on 2 shared
    // cores, where a text reader takes a tenth of that)
    #![proptest_config(ProptestConfig { cases: cases().div_ceil(8), ..config() })]

    #[test]
    fn package_xml_mutations_never_panic(ms in prop::collection::vec(mutation(), 1..4)) {
        let xml = "<?xml version=\"1.0\"?>\n<package format=\"3\">\n  <name>nova2_moveit</name>\n  \
                   <version>0.3.0</version>\n  <export><name>x</name></export>\n</package>\n";
        let mut bytes = xml.as_bytes().to_vec();
        for m in &ms {
            bytes = apply(&bytes, m);
        }
        // one folder for all cases (they run one after another), rewritten each time
        static DIR: OnceLock<PathBuf> = OnceLock::new();
        let dir = DIR.get_or_init(|| {
            let d = scratch("package");
            std::fs::create_dir_all(d.join("pkg")).unwrap();
            d
        });
        std::fs::write(dir.join("pkg/package.xml"), &bytes).unwrap();
        let search = PackageSearch { ros_package_path: vec![dir.clone()], ament_prefix_path: vec![] };
        let found = guarded(move || [search.find("nova2_moveit"), search.find("pkg")]);
        // the folder is found by the name its package.xml gives, or by its own when it gives none
        prop_assert!(
            found.iter().filter(|f| f.is_some()).count() <= 1,
            "one folder, two names: {found:?}"
        );
    }
}

/// Every joint value made non-finite, every required attribute removed: each is refused, naming
/// the file and a line.
#[test]
fn srdf_defects_are_refused_with_their_line() {
    let spans: Vec<(usize, usize)> = number_spans(NOVA2_SRDF)
        .into_iter()
        .filter(|&(a, _)| NOVA2_SRDF[..a].ends_with("value=\""))
        .collect();
    assert_eq!(spans.len(), 7, "every group_state value");
    for &span in &spans {
        for bad in NON_FINITE {
            let e = srdf(splice(NOVA2_SRDF, span, bad)).unwrap_err();
            let line = 1 + NOVA2_SRDF[..span.0].matches('\n').count();
            assert!(
                e.starts_with(&format!("fuzz.srdf:{line}:")) && e.contains(bad),
                "{e}"
            );
        }
    }
    for attr in [
        "base_link=",
        "tip_link=",
        "link1=",
        "link2=",
        "group=",
        "value=",
    ] {
        let at = NOVA2_SRDF.find(&format!(" {attr}\"")).unwrap();
        let end = at + 1 + NOVA2_SRDF[at + 1..].find('"').unwrap();
        let end = end + 1 + NOVA2_SRDF[end + 1..].find('"').unwrap() + 1;
        let e = srdf(splice(NOVA2_SRDF, (at, end), "")).unwrap_err();
        let name = attr.trim_end_matches('=');
        assert!(
            e.starts_with("fuzz.srdf:") && e.contains(&format!("'{name}'")),
            "{attr}: {e}"
        );
    }
}

// ---------------------------------------------------------------- meshes

const TETRA: [[f32; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [0.1, 0.0, 0.0],
    [0.0, 0.1, 0.0],
    [0.0, 0.0, 0.1],
];

fn ascii_stl() -> String {
    let faces = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
    let mut s = String::from("solid t\n");
    for f in faces {
        s += "facet normal 0 0 0\nouter loop\n";
        for i in f {
            s += &format!("vertex {} {} {}\n", TETRA[i][0], TETRA[i][1], TETRA[i][2]);
        }
        s += "endloop\nendfacet\n";
    }
    s + "endsolid t\n"
}

fn drill() -> String {
    std::fs::read_to_string(repo().join("assets/objects/drill.obj")).unwrap()
}

fn mesh(bytes: Vec<u8>, ext: &'static str, scale: [f64; 3]) -> Result<TriMesh, String> {
    run(move || TriMesh::from_bytes(&bytes, ext, Path::new(&format!("fuzz.{ext}")), scale))
}

/// A loaded mesh is usable: finite, indices in range, a 3-D hull parry can build.
fn usable(m: &TriMesh) -> Result<(), TestCaseError> {
    prop_assert!(
        m.vertices
            .iter()
            .all(|v| v.coords.iter().all(|c| c.is_finite()))
    );
    prop_assert!(!m.triangles.is_empty());
    prop_assert!(
        m.triangles
            .iter()
            .all(|t| t.iter().all(|&i| (i as usize) < m.vertices.len()))
    );
    prop_assert!(
        sharedgrasp::parry3d::transformation::try_convex_hull(&m.parry_vertices()).is_ok()
    );
    Ok(())
}

fn scale() -> impl Strategy<Value = [f64; 3]> {
    prop_oneof![
        4 => Just([1.0; 3]),
        1 => prop::sample::select(vec![0.0, -1.0, 1e-30, f64::NAN, f64::INFINITY, 1e300])
            .prop_map(|s| [1.0, s, 1.0]),
    ]
}

fn bad_scale(s: &[f64; 3]) -> bool {
    !s.iter().all(|v| v.is_finite() && *v > 0.0)
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn binary_stl_mutations(ms in prop::collection::vec(mutation(), 1..3), scale in scale()) {
        let seed = common::tetra_stl(TETRA);
        let mut b = seed.clone();
        for m in &ms {
            b = apply(&b, m);
        }
        // a binary STL shorter or longer than its count says is refused
        let truncated = b.len() < seed.len() && b.len() >= 84 && b[80..84] == seed[80..84];
        let r = mesh(b, "stl", scale);
        names(&r, "fuzz.stl")?;
        if truncated || bad_scale(&scale) {
            prop_assert!(r.is_err());
        }
        if let Ok(m) = &r {
            usable(m)?;
        }
    }

    #[test]
    fn degenerate_stl_is_refused(
        // all corners at one point, on a line, or in a plane
        kind in 0usize..3,
        t in prop::array::uniform3(-1.0f32..1.0),
    ) {
        let p = |k: f32| -> [f32; 3] {
            match kind {
                0 => t,
                1 => [t[0] + k, t[1] + 2.0 * k, t[2] - k],
                _ => [t[0] + k, t[1] + (k * 7.0).sin(), t[2]],
            }
        };
        let r = mesh(common::tetra_stl([p(0.0), p(0.3), p(0.5), p(0.9)]), "stl", [1.0; 3]);
        names(&r, "fuzz.stl")?;
        prop_assert!(r.is_err());
    }

    #[test]
    fn ascii_stl_mutations(ms in prop::collection::vec(mutation(), 1..3)) {
        let mut b = ascii_stl().into_bytes();
        for m in &ms {
            b = apply(&b, m);
        }
        let r = mesh(b, "stl", [1.0; 3]);
        names(&r, "fuzz.stl")?;
        if let Ok(m) = &r {
            usable(m)?;
        }
    }

    #[test]
    fn ascii_stl_with_a_non_finite_number_is_refused(
        k in any::<Index>(),
        bad in prop::sample::select(NON_FINITE.to_vec()),
    ) {
        let text = ascii_stl();
        // the numbers of the vertex lines (normals are not read)
        let spans: Vec<_> = number_spans(&text)
            .into_iter()
            .filter(|&(a, _)| text[..a].rsplit('\n').next().unwrap().starts_with("vertex"))
            .collect();
        let r = mesh(splice(&text, spans[k.index(spans.len())], bad).into_bytes(), "stl", [1.0; 3]);
        names(&r, "fuzz.stl")?;
        prop_assert!(r.is_err());
    }

    #[test]
    fn obj_mutations(ms in prop::collection::vec(mutation(), 1..4), scale in scale()) {
        let mut b = drill().into_bytes();
        for m in &ms {
            b = apply(&b, m);
        }
        let r = mesh(b, "obj", scale);
        names(&r, "fuzz.obj")?;
        if bad_scale(&scale) {
            prop_assert!(r.is_err());
        }
        if let Ok(m) = &r {
            usable(m)?;
        }
    }

    #[test]
    fn obj_with_a_non_finite_vertex_or_a_bad_index_is_refused(
        k in any::<Index>(),
        bad in prop::sample::select(NON_FINITE.to_vec()),
        face in any::<bool>(),
    ) {
        let text = drill();
        let (prefix, with) = if face { ("f ", "99999") } else { ("v ", bad) };
        let spans: Vec<_> = number_spans(&text)
            .into_iter()
            .filter(|&(a, _)| text[..a].rsplit('\n').next().unwrap().starts_with(prefix))
            .collect();
        prop_assert!(!spans.is_empty());
        let r = mesh(splice(&text, spans[k.index(spans.len())], with).into_bytes(), "obj", [1.0; 3]);
        names(&r, "fuzz.obj")?;
        prop_assert!(r.is_err());
    }
}

#[test]
fn binary_stl_with_a_bad_coordinate_is_refused() {
    for at in (0..4).flat_map(|face| (0..9).map(move |k| 84 + 50 * face + 12 + 4 * k)) {
        for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            let mut b = common::tetra_stl(TETRA);
            b[at..at + 4].copy_from_slice(&bad.to_le_bytes());
            let e = mesh(b, "stl", [1.0; 3]).unwrap_err();
            assert!(e.contains("fuzz.stl"), "{e}");
        }
    }
}

// ---------------------------------------------------------------- energy models

fn model() -> EnergyModel {
    let encoding = Encoding::pose(3, 0.104);
    let sizes = vec![encoding.row_len(), 8, 4, 1];
    EnergyModel {
        mlp: Mlp::random(&sizes, 3),
        meta: ModelMeta {
            format: MODEL_FORMAT.into(),
            encoding,
            sizes,
            grasp_hash: "0123456789abcdef".into(),
            grasps: 5,
            thresholds: Thresholds {
                h_f: -0.2,
                h_s: -0.5,
            },
            epochs: vec![],
            samples: 10,
            samples_per_second: 100.0,
        },
    }
}

/// The model file's bytes, and where its tensor data starts (after the 8-byte length and the
/// JSON header).
fn model_bytes() -> (Vec<u8>, usize) {
    static SEED: OnceLock<(Vec<u8>, usize)> = OnceLock::new();
    SEED.get_or_init(write_model_seed).clone()
}

fn write_model_seed() -> (Vec<u8>, usize) {
    let dir = scratch("model-seed");
    let p = dir.join("seed.safetensors");
    model().save(&p).unwrap();
    let b = std::fs::read(&p).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    let n = u64::from_le_bytes(b[..8].try_into().unwrap()) as usize;
    (b, 8 + n)
}

/// Loads `bytes` as a model file named `fuzz.safetensors` in a folder of its own.
fn load_model(bytes: Vec<u8>) -> Result<EnergyModel, String> {
    let dir = scratch("model");
    run(move || {
        let p = dir.join("fuzz.safetensors");
        std::fs::write(&p, &bytes).unwrap();
        let r = EnergyModel::load(&p, None);
        std::fs::remove_dir_all(&dir).unwrap();
        r
    })
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn model_mutations(ms in prop::collection::vec(mutation(), 1..3)) {
        let (seed, _) = model_bytes();
        let mut b = seed.clone();
        for m in &ms {
            b = apply(&b, m);
        }
        let truncated = b.len() < seed.len() && seed.starts_with(&b);
        let r = load_model(b);
        names(&r, "fuzz.safetensors")?;
        if truncated {
            prop_assert!(r.is_err(), "a truncated model loaded");
        }
        if let Ok(m) = r {
            // what loads scores finitely
            let x = vec![0.5f32; m.meta.encoding.row_len()];
            prop_assert!(m.mlp.forward(&x, 1).iter().all(|e| e.is_finite()));
        }
    }

    #[test]
    fn model_weights_that_are_not_usable_are_refused(
        k in any::<Index>(),
        bad in prop::sample::select(vec![f32::NAN, f32::INFINITY, -f32::INFINITY, 1e31, -3e38]),
    ) {
        let (mut b, data) = model_bytes();
        let words = (b.len() - data) / 4;
        let at = data + 4 * k.index(words);
        b[at..at + 4].copy_from_slice(&bad.to_le_bytes());
        let r = load_model(b);
        names(&r, "fuzz.safetensors")?;
        prop_assert!(r.is_err(), "weight {bad} loaded");
    }
}

/// Defects of the metadata JSON, as (text to find, replacements).
const META_DEFECTS: [(&str, &[&str]); 5] = [
    (
        "\"jaw_max\":0.104",
        &["\"jaw_max\":0", "\"jaw_max\":-0.1", "\"jaw_max\":-1e300"],
    ),
    (
        "\"h_s\":-0.5",
        &["\"h_s\":null", "\"h_s\":\"x\"", "\"h_s\":1e400"],
    ),
    (
        "\"sizes\":[22,8,4,1]",
        &[
            "\"sizes\":[22,0,4,1]",
            "\"sizes\":[22,8,4,2]",
            "\"sizes\":[22,8,5,1]",
            "\"sizes\":[22]",
            "\"sizes\":[]",
            "\"sizes\":[21,8,4,1]",
        ],
    ),
    (
        "\"format\":\"sharedgrasp-energy-1\"",
        &["\"format\":\"other\""],
    ),
    ("\"grasps\":5", &["\"grasps\":0"]),
];

#[test]
fn model_metadata_defects_are_refused() {
    let (seed, data) = model_bytes();
    let header = String::from_utf8(seed[8..data].to_vec()).unwrap();
    for (find, withs) in META_DEFECTS {
        for with in withs {
            // the metadata is JSON inside a JSON string: its quotes are escaped
            let (find, with) = (find.replace('"', "\\\""), with.replace('"', "\\\""));
            assert!(header.contains(&find), "{find} not in {header}");
            let header = header.replacen(&find, &with, 1);
            let mut b = (header.len() as u64).to_le_bytes().to_vec();
            b.extend_from_slice(header.as_bytes());
            b.extend_from_slice(&seed[data..]);
            let e = load_model(b).unwrap_err();
            assert!(e.contains("fuzz.safetensors"), "{e}");
        }
    }
}

// ---------------------------------------------------------------- datasets

const POSES: usize = 6;
const GRASPS: usize = 4;

/// A one-set dataset (`train`) written to `dir`.
fn write_dataset(dir: &Path) {
    let m = POSES as u64;
    let n = GRASPS as u64;
    let mut poses = Vec::new();
    for i in 0..POSES {
        let a = 0.3 * i as f64;
        poses.extend([
            0.1 * i as f64,
            0.2,
            0.0,
            0.0,
            0.0,
            (a / 2.0).sin(),
            (a / 2.0).cos(),
        ]);
    }
    let table: Vec<f64> = (0..POSES)
        .flat_map(|i| [0.1 * i as f64, 0.2, 0.3 * i as f64])
        .collect();
    let placement: Vec<u32> = (0..POSES as u32).map(|i| i % 2).collect();
    let feasible: Vec<u8> = (0..POSES * GRASPS).map(|i| (i % 3 == 0) as u8).collect();
    write_npy(&dir.join("train_poses.npy"), &[m, 7], &poses).unwrap();
    write_npy(&dir.join("train_table.npy"), &[m, 3], &table).unwrap();
    write_npy(&dir.join("train_placement.npy"), &[m], &placement).unwrap();
    write_npy(&dir.join("train_feasible.npy"), &[m, n], &feasible).unwrap();
    let header = Header {
        format: DATASET_FORMAT.into(),
        grasp_hash: "0123456789abcdef".into(),
        grasps: GRASPS,
        robot: "r".into(),
        joints: vec!["j1".into()],
        scenario: "s".into(),
        seed: 1,
        placements: 2,
        sets: [("train".to_string(), POSES)].into(),
        arrays: [
            ("train_poses.npy".to_string(), vec![m, 7]),
            ("train_table.npy".to_string(), vec![m, 3]),
            ("train_placement.npy".to_string(), vec![m]),
            ("train_feasible.npy".to_string(), vec![m, n]),
        ]
        .into(),
        feasible_fraction: [("train".to_string(), 0.33)].into(),
    };
    std::fs::write(
        dir.join("header.json"),
        serde_json::to_string_pretty(&header).unwrap(),
    )
    .unwrap();
}

const DATASET_FILES: [&str; 5] = [
    "header.json",
    "train_poses.npy",
    "train_table.npy",
    "train_placement.npy",
    "train_feasible.npy",
];

/// The seed dataset's files.
fn dataset_seed() -> Vec<(&'static str, Vec<u8>)> {
    static SEED: OnceLock<Vec<(&'static str, Vec<u8>)>> = OnceLock::new();
    SEED.get_or_init(write_dataset_seed).clone()
}

fn write_dataset_seed() -> Vec<(&'static str, Vec<u8>)> {
    let dir = scratch("dataset-seed");
    write_dataset(&dir);
    let files = DATASET_FILES
        .iter()
        .map(|f| (*f, std::fs::read(dir.join(f)).unwrap()))
        .collect();
    std::fs::remove_dir_all(&dir).unwrap();
    files
}

/// Loads a dataset made of `files` from a folder named `fuzz-dataset`.
fn load_dataset(files: Vec<(&'static str, Vec<u8>)>) -> Result<Dataset, String> {
    let top = scratch("ds");
    let dir = top.join("fuzz-dataset");
    std::fs::create_dir_all(&dir).unwrap();
    run(move || {
        for (f, b) in &files {
            std::fs::write(dir.join(f), b).unwrap();
        }
        let r = Dataset::load(&dir, None);
        std::fs::remove_dir_all(&top).unwrap();
        r
    })
}

/// Where the data of an `.npy` file starts.
fn npy_data(b: &[u8]) -> usize {
    10 + u16::from_le_bytes([b[8], b[9]]) as usize
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn dataset_mutations(file in 0usize..5, ms in prop::collection::vec(mutation(), 1..3)) {
        let mut files = dataset_seed();
        let seed = files[file].1.clone();
        for m in &ms {
            files[file].1 = apply(&files[file].1, m);
        }
        let b = &files[file].1;
        let truncated = file > 0 && b.len() < seed.len() && seed.starts_with(b);
        let r = load_dataset(files);
        names(&r, "fuzz-dataset")?;
        if truncated {
            prop_assert!(r.is_err(), "a truncated array loaded");
        }
        // (a header whose `sets` lost its line loads with no sets: it claims none)
        if let Ok(d) = r {
            for set in d.sets.values() {
                prop_assert_eq!(set.poses.len(), 7 * set.len());
                prop_assert_eq!(set.feasible.len(), d.header.grasps * set.len());
                for i in 0..set.len() {
                    let _ = sharedgrasp::dataset_pose(set, i);
                }
            }
        }
    }
}

#[test]
fn dataset_poses_that_are_not_poses_are_refused() {
    for row in 0..POSES {
        // a NaN or an infinity anywhere in the row, or a quaternion of norm 0 or 5
        let mut defects: Vec<Vec<(usize, f64)>> = (0..7)
            .flat_map(|col| [f64::NAN, f64::INFINITY].map(|v| vec![(col, v)]))
            .collect();
        defects.push(vec![(3, 0.0), (4, 0.0), (5, 0.0), (6, 0.0)]);
        defects.push(vec![(3, 5.0), (4, 0.0), (5, 0.0), (6, 0.0)]);
        for defect in defects {
            let mut files = dataset_seed();
            let b = &mut files[1].1;
            let data = npy_data(b);
            for &(col, v) in &defect {
                let at = data + 8 * (7 * row + col);
                b[at..at + 8].copy_from_slice(&v.to_le_bytes());
            }
            let e = load_dataset(files).unwrap_err();
            assert!(
                e.contains("train_poses.npy") && e.contains(&format!("row {row}")),
                "{e}"
            );
        }
    }
}

#[test]
fn dataset_header_claims_beyond_the_files_are_refused() {
    for field in ["\"placements\": 2", "\"grasps\": 4", "\"train\": 6"] {
        for value in ["0", "10000000", "18446744073709551615", "4000000000"] {
            let mut files = dataset_seed();
            let text = String::from_utf8(files[0].1.clone()).unwrap();
            assert!(text.contains(field), "{field} not in {text}");
            let name = field.split(':').next().unwrap();
            files[0].1 = text
                .replacen(field, &format!("{name}: {value}"), 1)
                .into_bytes();
            let e = load_dataset(files).unwrap_err();
            assert!(e.contains("fuzz-dataset"), "{field} -> {value}: {e}");
        }
    }
}

#[test]
fn fortran_order_arrays_are_read_transposed() {
    let mut files = dataset_seed();
    let b = &mut files[4].1;
    let data = npy_data(b);
    let header = String::from_utf8(b[10..data].to_vec()).unwrap();
    assert!(header.contains("'fortran_order': False"), "{header}");
    let row_major: Vec<u8> = b[data..].to_vec();
    // the same matrix written column by column, as numpy does with fortran_order
    let mut col_major = Vec::new();
    for j in 0..GRASPS {
        for i in 0..POSES {
            col_major.push(row_major[i * GRASPS + j]);
        }
    }
    let header = header.replace("'fortran_order': False", "'fortran_order': True ");
    let mut out = b[..10].to_vec();
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(&col_major);
    *b = out;
    let d = load_dataset(files).unwrap();
    assert_eq!(d.sets["train"].feasible, row_major);
}

// ---------------------------------------------------------------- grasp files

fn grasps() -> GraspSet {
    GraspSet {
        grasps: (0..6)
            .map(|i| Grasp {
                pose: iso_from_xyz_rpy([0.01 * i as f64, -0.02, 0.1], [0.3 * i as f64, 0.2, -1.0]),
                width: 0.05 + 0.001 * i as f64,
            })
            .collect(),
    }
}

fn grasp_file(text: String, ext: &'static str) -> Result<GraspSet, String> {
    run(move || {
        let p = PathBuf::from(format!("fuzz.{ext}"));
        if ext == "csv" {
            GraspSet::from_csv(&text, &p)
        } else {
            GraspSet::from_ron(&text, &p)
        }
    })
}

/// A loaded grasp set is usable: non-empty, finite, widths >= 0.
fn usable_grasps(g: &GraspSet) -> Result<(), TestCaseError> {
    prop_assert!(!g.is_empty());
    for x in &g.grasps {
        prop_assert!(
            sharedgrasp::iso_is_finite(&x.pose) && x.width >= 0.0,
            "{x:?}"
        );
        prop_assert!((x.pose.rotation.norm() - 1.0).abs() < 1e-9);
    }
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn grasp_csv_mutations(ms in prop::collection::vec(mutation(), 1..4)) {
        let mut b = grasps().to_csv().into_bytes();
        for m in &ms {
            b = apply(&b, m);
        }
        let r = grasp_file(String::from_utf8_lossy(&b).to_string(), "csv");
        names(&r, "fuzz.csv")?;
        if let Ok(g) = &r {
            usable_grasps(g)?;
        }
    }

    #[test]
    fn grasp_ron_mutations(ms in prop::collection::vec(mutation(), 1..4)) {
        let seed = grasps().to_ron();
        let mut b = seed.clone().into_bytes();
        for m in &ms {
            b = apply(&b, m);
        }
        let non_finite = matches!(&ms[..], [Mutation::Number(_, n)] if NON_FINITE.contains(n));
        let r = grasp_file(String::from_utf8_lossy(&b).to_string(), "ron");
        names(&r, "fuzz.ron")?;
        if non_finite {
            prop_assert!(r.is_err());
        }
        if let Ok(g) = &r {
            usable_grasps(g)?;
        }
    }
}

#[test]
fn grasp_csv_with_a_non_finite_or_negative_number_is_refused() {
    let text = grasps().to_csv();
    for row in 0..6 {
        for col in 1..14 {
            // a negative number is only invalid as a width (column 1)
            let bads: &[&str] = if col == 1 {
                &["nan", "inf", "-inf", "1e400", "-0.5", "x"]
            } else {
                &["nan", "inf", "-inf", "1e400", "x"]
            };
            for bad in bads {
                let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
                let mut cells: Vec<&str> = lines[row + 1].split(',').collect();
                cells[col] = bad;
                lines[row + 1] = cells.join(",");
                let e = grasp_file(lines.join("\n"), "csv").unwrap_err();
                assert!(e.starts_with(&format!("fuzz.csv:{}:", row + 2)), "{e}");
            }
        }
    }
}

#[test]
fn grasp_files_without_grasps_are_refused() {
    let header = "id,jaw_width,px,py,pz,r00,r01,r02,r10,r11,r12,r20,r21,r22\n".to_string();
    let e = grasp_file(header, "csv").unwrap_err();
    assert!(e.contains("fuzz.csv") && e.contains("no grasps"), "{e}");
    let e = grasp_file(GraspSet::default().to_ron(), "ron").unwrap_err();
    assert!(e.contains("fuzz.ron") && e.contains("no grasps"), "{e}");
}

// ---------------------------------------------------------------- joint_limits.yaml

/// Our Nova2 file without its comments (so that every number is a value), plus a gripper joint
/// with every other key MoveIt knows and one it does not.
fn limits_yaml() -> String {
    let ours =
        std::fs::read_to_string(repo().join("assets/robots/nova2/joint_limits.yaml")).unwrap();
    let mut s: String = ours
        .lines()
        .filter(|l| !l.trim_start().starts_with('#'))
        .map(|l| format!("{l}\n"))
        .collect();
    s += "  gripper_joint:\n    has_position_limits: true\n    min_position: -0.5\n    \
          max_position: 0.5\n    has_jerk_limits: true\n    max_jerk: 100\n    \
          has_effort_limits: true\n    max_effort: 20\n    vendor_note: spare\n";
    s
}

fn load_limits(text: String) -> Result<MoveitLimits, String> {
    run(move || MoveitLimits::from_str(&text, Path::new("fuzz.yaml")))
}

/// A file that loads resolves for our Nova2 into positive, finite limits and factors in (0, 1].
fn usable_limits(y: &MoveitLimits) -> Result<(), TestCaseError> {
    let chain = common::nova2().chain;
    let r = sharedgrasp::resolve_limits(&chain, Some(y), &PlanningOptions::default())
        .map_err(|e| TestCaseError::fail(e.to_string()))?;
    for k in [&r.velocity, &r.acceleration] {
        prop_assert!(k.limits.iter().all(|v| v.is_finite() && *v > 0.0), "{r:?}");
        prop_assert!(k.scaling > 0.0 && k.scaling <= 1.0, "{r:?}");
    }
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn joint_limits_yaml_mutations(ms in prop::collection::vec(mutation(), 1..4)) {
        let mut b = limits_yaml().into_bytes();
        for m in &ms {
            b = apply(&b, m);
        }
        // every number of the seed is a maximum, a position or a factor: none may be non-finite
        let refused = matches!(&ms[..], [Mutation::Number(_, n)] if NON_FINITE.contains(n));
        let r = load_limits(String::from_utf8_lossy(&b).to_string());
        names(&r, "fuzz.yaml")?;
        if refused {
            prop_assert!(r.is_err(), "{ms:?}");
        }
        if let Ok(y) = &r {
            usable_limits(y)?;
        }
    }
}

#[test]
fn joint_limits_yaml_with_a_bad_maximum_or_factor_is_refused_at_its_line() {
    let text = limits_yaml();
    for span in number_spans(&text) {
        let line = text[..span.0].matches('\n').count() + 1;
        let key = text[..span.0]
            .rsplit('\n')
            .next()
            .unwrap()
            .trim()
            .trim_end_matches(':');
        // a position may be negative; a maximum or factor may not
        let bads: &[&str] = if key.ends_with("position") {
            &["nan", "inf", "x", ""]
        } else {
            &["nan", "inf", "-1", "-0.5", "x", ""]
        };
        for bad in bads {
            let e = load_limits(splice(&text, span, bad)).unwrap_err();
            assert!(
                e.starts_with(&format!("fuzz.yaml:{line}")),
                "{key} = {bad}: {e}"
            );
            assert!(e.contains(key), "{key} = {bad}: {e}");
        }
    }
}
