//! Fuzzing the inputs a user hands us: bad input is refused, never a panic, an abort, a hang, or
//! an answer to a line that cannot be answered.
//!
//! - Scenario files: the bundled `scenarios/*.ron` (and `scenarios/paper/*.ron`) truncated, with
//!   bytes flipped, numbers replaced (nan, inf, -1, 0, 1e300, 1e18, ..), lines dropped or
//!   duplicated, parsed in-process with `LoadedScenario::parse`: never a panic. Values out of
//!   range by construction (a NaN, a negative, a reversed range, a count past its limit, written
//!   into a parsed scenario and serialised back) are errors naming the file and the field.
//! - The JSON-lines stdin of `fk`, `ik`, `check-collision`, `shared`, `plan` and `execute`, through the
//!   binary: valid lines, lines invalid by construction and randomly damaged ones, many fed to
//!   one process. A command stops at its first bad line, so the next process starts after it.
//!   Each must exit 0 or 2 (never a panic or a signal) within a time limit, answer each line
//!   before the one it refuses, never answer a line invalid by construction and never refuse one
//!   valid by construction.
//!
//! Cases: `SHAREDGRASP_FUZZ_CASES` per reader when set; by default 2000 scenarios, and 200 lines
//! each for fk, ik and check-collision, 40 for shared, 20 for plan and 12 for execute (about 40 s
//! on 2 cores).
//! A deeper run:
//!
//! ```text
//! SHAREDGRASP_FUZZ_CASES=50000 cargo test --release --test fuzz_inputs
//! ```
//!
//! Every case is drawn from a fixed seed (`SHAREDGRASP_FUZZ_SEED` changes it), so a failure
//! repeats; its message shows the input.

mod common;

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use rand::seq::IndexedRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sharedgrasp::{ConfigSpec, GeometryPatch, LoadedScenario, Scenario, TargetSpec};

/// Cases for one reader: `SHAREDGRASP_FUZZ_CASES`, else `default`.
fn cases(default: usize) -> usize {
    std::env::var("SHAREDGRASP_FUZZ_CASES")
        .ok()
        .map(|v| v.parse().expect("SHAREDGRASP_FUZZ_CASES is a count"))
        .unwrap_or(default)
}

fn rng(stream: u64) -> ChaCha8Rng {
    let seed: u64 = std::env::var("SHAREDGRASP_FUZZ_SEED")
        .ok()
        .map(|v| v.parse().expect("SHAREDGRASP_FUZZ_SEED is a number"))
        .unwrap_or(15);
    ChaCha8Rng::seed_from_u64(seed ^ stream.wrapping_mul(0x9e37_79b9_7f4a_7c15))
}

/// What a number in an input is replaced by.
const BAD_NUMBERS: [&str; 14] = [
    "nan",
    "NaN",
    "inf",
    "-inf",
    "-1",
    "0",
    "1e300",
    "-1e300",
    "1e18",
    "1e999",
    "-0.0",
    "0.5",
    "18446744073709551616",
    "1",
];

/// The byte ranges of the numbers in `text`.
fn numbers(text: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < text.len() {
        let starts = text[i].is_ascii_digit()
            || (text[i] == b'-' && text.get(i + 1).is_some_and(u8::is_ascii_digit));
        // a digit inside a name (link6, d_train) is not a number
        let in_word = i > 0 && (text[i - 1].is_ascii_alphanumeric() || text[i - 1] == b'_');
        if starts && !in_word {
            let mut j = i + 1;
            while j < text.len()
                && (text[j].is_ascii_digit()
                    || matches!(text[j], b'.' | b'e' | b'E')
                    || (matches!(text[j], b'-' | b'+') && matches!(text[j - 1], b'e' | b'E')))
            {
                j += 1;
            }
            out.push((i, j));
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

/// One random damage of `text`: truncation, a flipped byte, a replaced number, a range deleted
/// or repeated. `keep_lines`: never create a line break (for one JSON line).
fn damage(text: &[u8], rng: &mut ChaCha8Rng, keep_lines: bool) -> Vec<u8> {
    let mut t = text.to_vec();
    let len = t.len().max(1);
    match rng.random_range(0..5) {
        0 => t.truncate(rng.random_range(0..len)),
        1 if !t.is_empty() => {
            let i = rng.random_range(0..t.len());
            t[i] = rng.random();
        }
        2 => {
            let nums = numbers(&t);
            if let Some(&(a, b)) = nums.choose(rng) {
                let bad = BAD_NUMBERS.choose(rng).expect("not empty");
                t.splice(a..b, bad.bytes());
            }
        }
        3 if !t.is_empty() => {
            let a = rng.random_range(0..t.len());
            let b = rng.random_range(a..=t.len().min(a + 12));
            t.drain(a..b);
        }
        _ if !t.is_empty() => {
            let a = rng.random_range(0..t.len());
            let b = rng.random_range(a..=t.len().min(a + 12));
            let piece = t[a..b].to_vec();
            t.splice(b..b, piece);
        }
        _ => {}
    }
    if keep_lines {
        for b in &mut t {
            if matches!(*b, b'\n' | b'\r') {
                *b = b' ';
            }
        }
    }
    t
}

// ---- scenarios, in process ----

fn bundled_scenarios() -> Vec<(PathBuf, String)> {
    let root = common::repo().join("scenarios");
    let mut out = Vec::new();
    for dir in [root.clone(), root.join("paper")] {
        for e in std::fs::read_dir(&dir).expect("scenarios folder") {
            let p = e.expect("entry").path();
            if p.extension().is_some_and(|x| x == "ron") {
                let text = std::fs::read_to_string(&p).expect("readable");
                out.push((p, text));
            }
        }
    }
    out.sort();
    assert!(out.len() >= 10, "the bundled scenarios");
    out
}

/// Lines dropped or repeated: fields that go missing or come twice.
fn damage_lines(text: &str, rng: &mut ChaCha8Rng) -> String {
    let mut lines: Vec<&str> = text.lines().collect();
    let i = rng.random_range(0..lines.len());
    if rng.random_bool(0.5) {
        lines.remove(i);
    } else {
        lines.insert(i, lines[i]);
    }
    lines.join("\n")
}

/// Parses `text` as `name`, failing the test with the input on a panic.
fn parse_or_report(text: &str, name: &Path) -> Result<LoadedScenario, String> {
    std::panic::catch_unwind(|| LoadedScenario::parse(text, name).map_err(|e| e.to_string()))
        .unwrap_or_else(|_| panic!("parsing panicked on:\n{text}"))
}

#[test]
fn damaged_scenarios_never_panic() {
    let files = bundled_scenarios();
    let mut rng = rng(1);
    let mut refused = 0;
    let n = cases(2000);
    for _ in 0..n {
        let (path, text) = files.choose(&mut rng).expect("scenarios");
        let damaged = if rng.random_bool(0.25) {
            damage_lines(text, &mut rng)
        } else {
            String::from_utf8_lossy(&damage(text.as_bytes(), &mut rng, false)).into_owned()
        };
        let name = Path::new("fuzz").join(path.file_name().expect("a file name"));
        if let Err(e) = parse_or_report(&damaged, &name) {
            assert!(e.starts_with(name.to_str().unwrap()), "names the file: {e}");
            refused += 1;
        }
    }
    // the damage is real: many cases are refused
    assert!(
        refused * 4 > n,
        "only {refused} of {n} damaged scenarios refused"
    );
}

/// A value out of range, written into a parsed scenario: the field's path and the bad value.
type Breaker = fn(&mut Scenario, &mut ChaCha8Rng) -> &'static str;

fn any_of(rng: &mut ChaCha8Rng, values: &[f64]) -> f64 {
    *values.choose(rng).expect("not empty")
}

const NOT_FINITE: [f64; 3] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
const NEGATIVE: [f64; 5] = [-1.0, -1e-9, -1e300, f64::NAN, f64::NEG_INFINITY];
const HUGE: [usize; 3] = [1_000_000_000_000, 1 << 40, usize::MAX];

fn breakers() -> Vec<Breaker> {
    vec![
        |s, r| {
            let w = &mut s.sampling.workspace;
            match r.random_range(0..3) {
                0 => w.x = [w.x[1] + 0.1, w.x[0]],
                1 => w.x[r.random_range(0..2)] = any_of(r, &NOT_FINITE),
                _ => w.x = [-f64::MAX, f64::MAX],
            }
            "sampling.workspace.x"
        },
        |s, r| {
            s.sampling.workspace.yaw[r.random_range(0..2)] = any_of(r, &NOT_FINITE);
            "sampling.workspace.yaw"
        },
        |s, r| {
            s.sampling.workspace.position_resolution = any_of(r, &NEGATIVE);
            "sampling.workspace.position_resolution"
        },
        |s, r| {
            s.sampling.count = *HUGE.choose(r).expect("not empty");
            "sampling.count"
        },
        |s, r| {
            s.dataset.train = *HUGE.choose(r).expect("not empty");
            "dataset.train"
        },
        |s, r| {
            s.dataset.d_test = *HUGE.choose(r).expect("not empty");
            "dataset.d_test"
        },
        |s, _| {
            s.dataset.chunk = 0;
            "dataset.chunk"
        },
        |s, r| {
            s.robot.numeric.max_iterations = *HUGE.choose(r).expect("not empty");
            "robot.numeric.max_iterations"
        },
        |s, r| {
            s.robot.numeric.restarts = *HUGE.choose(r).expect("not empty");
            "robot.numeric.restarts"
        },
        |s, r| {
            s.robot.numeric.position_tolerance = any_of(r, &[0.0, -1.0, f64::NAN, 2.0]);
            "robot.numeric.position_tolerance"
        },
        |s, r| {
            s.robot.numeric.orientation_tolerance = any_of(r, &[0.0, -1.0, f64::NAN, 4.0]);
            "robot.numeric.orientation_tolerance"
        },
        |s, r| {
            s.robot.analytic_tolerance = Some((any_of(r, &NEGATIVE), 0.0));
            "robot.analytic_tolerance"
        },
        |s, r| {
            s.robot.seed_config = Some(ConfigSpec::Values(vec![0.0, any_of(r, &NOT_FINITE), 0.0]));
            "robot.seed_config"
        },
        |s, r| {
            s.collision.margin = any_of(r, &NEGATIVE);
            "collision.margin"
        },
        |s, r| {
            s.collision.acm.samples = *[1_000_001, 100_000_000_000, usize::MAX]
                .choose(r)
                .expect("3");
            "collision.acm.samples"
        },
        |s, r| {
            s.collision.acm.clearance = any_of(r, &NEGATIVE);
            "collision.acm.clearance"
        },
        |s, r| {
            let jaw = any_of(r, &[-1.0, 5.0, 100.0, f64::NAN, 0.2]);
            s.targets.push(TargetSpec {
                name: None,
                pose: Default::default(),
                jaw: Some(jaw),
            });
            // the message names the index too: `targets[K].jaw`
            "].jaw"
        },
        |s, r| {
            s.planning.step = any_of(r, &NEGATIVE);
            "planning.step"
        },
        |s, r| {
            s.learning.dropout = any_of(r, &[1.0, -0.1, f64::NAN]);
            "learning.dropout"
        },
        |s, _| {
            s.learning.grasps_per_pose = Some(0);
            "learning.grasps_per_pose"
        },
        |s, _| {
            // the object-frame grasp on, so that the pose block's rule is the one broken
            (s.learning.object_pose, s.learning.world_grasp) = (false, false);
            s.learning.object_grasp = true;
            "learning.object_pose"
        },
        |s, r| {
            let mut g = GeometryPatch::default();
            match r.random_range(0..3) {
                0 => g.grid = *[0, 17, usize::MAX].choose(r).expect("3"),
                1 => g.half_width = any_of(r, &[0.0, -0.1, f64::NAN, 5.0]),
                _ => g.front = any_of(r, &[-0.1, f64::INFINITY, 3.0]),
            }
            s.learning.geometry = Some(g);
            "learning.geometry"
        },
        |s, _| {
            s.experiment.grasp_pool = Some(0);
            "experiment.grasp_pool"
        },
        |s, r| {
            s.gripper.padding = Some(any_of(r, &NEGATIVE));
            "gripper"
        },
        |s, r| {
            s.execution.grip_force = any_of(r, &NEGATIVE);
            "execution.grip_force"
        },
        |s, r| {
            s.execution.rate = any_of(r, &[0.0, 1e9, f64::NAN]);
            "execution.rate"
        },
        |s, r| {
            s.execution.tolerance.angle_deg = any_of(r, &[0.0, 200.0, f64::INFINITY]);
            "execution.tolerance.angle_deg"
        },
    ]
}

/// Breakers that need the scenario's object.
fn object_breakers() -> Vec<Breaker> {
    vec![
        |s, r| {
            s.object.as_mut().expect("an object").physics.friction = any_of(r, &NEGATIVE);
            "object.physics.friction"
        },
        |s, r| {
            s.object.as_mut().expect("an object").physics.drop_height =
                any_of(r, &[-1.0, 2.0, f64::NAN]);
            "object.physics.drop_height"
        },
        |s, r| {
            s.object.as_mut().expect("an object").physics.tolerance_deg =
                any_of(r, &[-1.0, 200.0, f64::NAN]);
            "object.physics.tolerance_deg"
        },
        |s, r| {
            s.object.as_mut().expect("an object").physics.max_time =
                any_of(r, &[0.0, 1e12, f64::NAN, -2.0]);
            "object.physics.max_time"
        },
        |s, r| {
            s.object.as_mut().expect("an object").placements.min_margin = any_of(r, &NEGATIVE);
            "object.placements.min_margin"
        },
        |s, r| {
            s.object
                .as_mut()
                .expect("an object")
                .placements
                .min_probability = any_of(r, &[-0.5, 1.5, f64::NAN]);
            "object.placements.min_probability"
        },
        |s, r| {
            s.object.as_mut().expect("an object").placements.merge_angle =
                any_of(r, &[-0.1, 3.0, f64::NAN]);
            "object.placements.merge_angle"
        },
        |s, r| {
            s.object.as_mut().expect("an object").density = any_of(r, &[0.0, -1.0, f64::NAN]);
            "object.density"
        },
    ]
}

#[test]
fn values_out_of_range_are_refused_naming_file_and_field() {
    let files: Vec<(PathBuf, LoadedScenario)> = bundled_scenarios()
        .into_iter()
        .map(|(p, text)| {
            let l = LoadedScenario::parse(&text, &p).expect("a bundled scenario loads");
            (p, l)
        })
        .collect();
    let (common, object) = (breakers(), object_breakers());
    let mut rng = rng(2);
    for _ in 0..cases(2000) / 4 {
        let (path, loaded) = files.choose(&mut rng).expect("scenarios");
        let mut s = loaded.scenario.clone();
        let pool = if s.object.is_some() && rng.random_bool(0.4) {
            &object
        } else {
            &common
        };
        let field = pool.choose(&mut rng).expect("breakers")(&mut s, &mut rng);
        let text = ron::to_string(&s).expect("a scenario serialises");
        let name = Path::new("fuzz").join(path.file_name().expect("a file name"));
        let e = parse_or_report(&text, &name)
            .map(|_| ())
            .expect_err(&format!("{field} out of range was accepted"));
        let prefix = format!("{}: ", name.display());
        assert!(e.starts_with(&prefix), "names the file: {e}");
        let named = e[prefix.len()..].split(": ").next().unwrap_or("");
        assert!(named.ends_with(field), "{field} expected, got: {e}");
    }
}

#[test]
fn serialised_scenarios_load_back_unchanged() {
    // the breakers above rely on this: an unbroken scenario survives serialisation
    for (p, text) in bundled_scenarios() {
        let l = LoadedScenario::parse(&text, &p).expect("a bundled scenario loads");
        let again = ron::to_string(&l.scenario).expect("serialises");
        let back = LoadedScenario::parse(&again, &p).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(back.scenario, l.scenario, "{}", p.display());
    }
}

// ---- stdin readers, through the binary ----

/// What one line is, by construction.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Valid,
    Invalid,
    /// Randomly damaged: either may be right.
    Unknown,
}

/// One stdin reader: its command line, lines valid by construction and a maker of lines invalid
/// by construction.
struct Reader {
    args: Vec<String>,
    valid: Vec<String>,
    invalid: fn(&mut ChaCha8Rng, &str) -> Vec<u8>,
}

/// No process may take longer than this.
const PROCESS_LIMIT: Duration = Duration::from_secs(60);

/// What one process did.
struct Outcome {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

/// Runs the binary on `input`, killing it (and failing) past [`PROCESS_LIMIT`].
fn run_limited(args: &[String], input: Vec<u8>) -> Outcome {
    let mut child = Command::new(env!("CARGO_BIN_EXE_sharedgrasp"))
        .args(args)
        .current_dir(common::repo())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    let mut pipe = child.stdin.take().expect("stdin is piped");
    let writer = std::thread::spawn(move || {
        let _ = pipe.write_all(&input);
    });
    let read = |mut r: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut b = Vec::new();
            let _ = r.read_to_end(&mut b);
            String::from_utf8_lossy(&b).into_owned()
        })
    };
    let out = read(Box::new(child.stdout.take().expect("piped")));
    let err = read(Box::new(child.stderr.take().expect("piped")));
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break s;
        }
        if start.elapsed() > PROCESS_LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{args:?} hung (killed after {PROCESS_LIMIT:?})");
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    writer.join().expect("stdin writer");
    Outcome {
        code: status.code(),
        stdout: out.join().expect("stdout reader"),
        stderr: err.join().expect("stderr reader"),
    }
}

/// Whether the binary skips `line` as blank.
fn blank(line: &[u8]) -> bool {
    std::str::from_utf8(line).is_ok_and(|s| s.trim().is_empty())
}

/// The line a refusal names: `<stdin>:N`.
fn refused_line(stderr: &str) -> Option<usize> {
    let at = stderr.find("<stdin>:")? + "<stdin>:".len();
    let digits: String = stderr[at..]
        .chars()
        .take_while(char::is_ascii_digit)
        .collect();
    digits.parse().ok()
}

/// Draws `n` lines for `reader` and feeds them through as few processes as the refusals allow.
fn fuzz_reader(reader: &Reader, n: usize, stream: u64) {
    let mut rng = rng(stream);
    let lines: Vec<(Kind, Vec<u8>)> = (0..n)
        .map(|_| {
            let base = reader.valid.choose(&mut rng).expect("valid lines");
            match rng.random_range(0..20) {
                0..5 => (Kind::Valid, base.clone().into_bytes()),
                5..12 => (Kind::Invalid, (reader.invalid)(&mut rng, base)),
                _ => (Kind::Unknown, damage(base.as_bytes(), &mut rng, true)),
            }
        })
        .collect();
    let mut at = 0;
    while at < lines.len() {
        let rest = &lines[at..];
        let mut input = Vec::new();
        for (_, l) in rest {
            input.extend_from_slice(l);
            input.push(b'\n');
        }
        let o = run_limited(&reader.args, input);
        let show = |k: usize| String::from_utf8_lossy(&rest[k].1).into_owned();
        assert!(
            matches!(o.code, Some(0 | 2)),
            "{:?} exited {:?} at line {} ({}): {}",
            reader.args,
            o.code,
            at + 1,
            show(0),
            o.stderr
        );
        assert!(!o.stderr.contains("panicked"), "{}", o.stderr);
        let answered = o.stdout.lines().count();
        let stop = if o.code == Some(0) {
            assert!(o.stderr.trim().is_empty(), "{}", o.stderr);
            rest.len()
        } else {
            assert_eq!(o.stderr.lines().count(), 1, "one stderr line: {}", o.stderr);
            let k = refused_line(&o.stderr)
                .unwrap_or_else(|| panic!("the refusal names no line: {}", o.stderr));
            assert!((1..=rest.len()).contains(&k), "{}", o.stderr);
            assert_ne!(
                rest[k - 1].0,
                Kind::Valid,
                "a valid line was refused: {} -> {}",
                show(k - 1),
                o.stderr
            );
            k - 1
        };
        if let Some(bad) = rest[..stop]
            .iter()
            .position(|(kind, _)| *kind == Kind::Invalid)
        {
            panic!(
                "{:?} answered a line invalid by construction: {}",
                reader.args,
                show(bad)
            );
        }
        let expected = rest[..stop].iter().filter(|(_, l)| !blank(l)).count();
        assert_eq!(
            answered, expected,
            "one answer per line before the refused one: {}",
            o.stdout
        );
        for l in o.stdout.lines() {
            serde_json::from_str::<serde_json::Value>(l)
                .unwrap_or_else(|e| panic!("an answer that is not JSON ({e}): {l}"));
        }
        at += stop + 1;
    }
}

/// Invalid by construction in any reader: not JSON, not UTF-8, the wrong JSON type.
fn invalid_anywhere(rng: &mut ChaCha8Rng, base: &str) -> Option<Vec<u8>> {
    Some(match rng.random_range(0..8) {
        0 => b"not json".to_vec(),
        1 => {
            let mut b = base.as_bytes().to_vec();
            let i = rng.random_range(0..b.len());
            b.insert(i, *[0xff, 0xc3, 0x80, 0xfe].choose(rng).expect("4"));
            b
        }
        2 => base.as_bytes()[..base.len() - 1].to_vec(),
        3 => format!("{base} {base}").into_bytes(),
        4 => b"null".to_vec(),
        _ => return None,
    })
}

/// A JSON array of numbers with one element made wrong (a string, null, too big for f64) or
/// the length changed.
fn broken_array(rng: &mut ChaCha8Rng, v: &[f64]) -> Vec<u8> {
    let mut items: Vec<String> = v.iter().map(|x| x.to_string()).collect();
    let i = rng.random_range(0..items.len());
    match rng.random_range(0..4) {
        0 => {
            items[i] = ["\"1\"", "null", "true", "1e999", "[]", "NaN"]
                .choose(rng)
                .expect("6")
                .to_string()
        }
        1 => {
            items.remove(i);
        }
        2 => items.push("0.1".into()),
        _ => items.truncate(rng.random_range(0..items.len())),
    }
    format!("[{}]", items.join(", ")).into_bytes()
}

fn parse_array(line: &str) -> Vec<f64> {
    serde_json::from_str(line).expect("a valid line is an array")
}

fn urdf() -> String {
    common::repo()
        .join("assets/robots/nova2/nova2.urdf")
        .display()
        .to_string()
}

fn quickstart() -> String {
    common::repo()
        .join("scenarios/quickstart.ron")
        .display()
        .to_string()
}

const CONFIGS: [&str; 4] = [
    "[0.1, 0.2, 0.3, 0.4, 0.5, 0.6]",
    "[1.0, -0.5, 1.2, -0.3, 0.8, 2.0]",
    "[-2.0, 0.7, -1.5, 1.0, -1.2, 0.3]",
    "[0.0, 0.4684, -1.3719, 0.0, 1.7695, 0.0]",
];

#[test]
fn fk_stdin_fuzz() {
    let reader = Reader {
        args: vec!["fk".into(), "--robot".into(), urdf(), "--json".into()],
        valid: CONFIGS.iter().map(|s| s.to_string()).collect(),
        invalid: |rng, base| {
            invalid_anywhere(rng, base).unwrap_or_else(|| match rng.random_range(0..2) {
                0 => broken_array(rng, &parse_array(base)),
                _ => format!("{{\"q\": {base}}}").into_bytes(),
            })
        },
    };
    fuzz_reader(&reader, cases(200), 10);
}

#[test]
fn ik_stdin_fuzz() {
    let poses = [
        "[0.3, 0.2, 0.3, 1.0, 0.0, 0.0, 0.0]",
        "[0.0, 0.4, 0.2, 0.7071068, 0.7071068, 0.0, 0.0]",
        "[0.9, 0.6, 0.2, 1.0, 0.0, 0.0, 0.0]",
        "[-0.25, 0.5, 0.15, 0.0, 0.0, 0.0, 1.0]",
    ];
    for (solver, stream) in [("analytic", 20), ("numeric", 21)] {
        let reader = Reader {
            args: vec![
                "ik".into(),
                "--robot".into(),
                urdf(),
                "--solver".into(),
                solver.into(),
                "--json".into(),
            ],
            valid: poses.iter().map(|s| s.to_string()).collect(),
            invalid: |rng, base| {
                invalid_anywhere(rng, base).unwrap_or_else(|| {
                    let mut v = parse_array(base);
                    match rng.random_range(0..2) {
                        // a quaternion far from unit length
                        0 => {
                            let k = *[0.0, 2.0, 0.5].choose(rng).expect("3");
                            v[3..].iter_mut().for_each(|q| *q *= k);
                            serde_json::to_vec(&v).expect("serialises")
                        }
                        _ => broken_array(rng, &v),
                    }
                })
            },
        };
        fuzz_reader(&reader, cases(200) / 2, stream);
    }
}

#[test]
fn check_collision_stdin_fuzz() {
    let mut valid: Vec<String> = CONFIGS.iter().map(|s| s.to_string()).collect();
    valid.extend(
        CONFIGS
            .iter()
            .map(|q| format!("{{\"q\": {q}, \"jaw\": 0.05}}")),
    );
    valid.push(format!("{{\"q\": {}, \"jaw\": 0}}", CONFIGS[3]));
    valid.push(format!("{{\"q\": {}, \"jaw\": 0.104}}", CONFIGS[0]));
    let reader = Reader {
        args: vec![
            "check-collision".into(),
            "--scenario".into(),
            quickstart(),
            "--json".into(),
        ],
        valid,
        invalid: |rng, base| {
            invalid_anywhere(rng, base).unwrap_or_else(|| {
                let q = CONFIGS.choose(rng).expect("configs");
                match rng.random_range(0..4) {
                    0 => {
                        let jaw = ["-1", "100", "0.105", "-1e-9", "1e300", "\"0.05\""]
                            .choose(rng)
                            .expect("6");
                        format!("{{\"q\": {q}, \"jaw\": {jaw}}}").into_bytes()
                    }
                    1 => format!("{{\"q\": {q}, \"width\": 0.05}}").into_bytes(),
                    2 => b"{\"jaw\": 0.05}".to_vec(),
                    _ => broken_array(rng, &parse_array(q)),
                }
            })
        },
    };
    fuzz_reader(&reader, cases(200), 30);
}

/// Task lines of `shared` and `plan`, invalid by construction: the array form, a field missing,
/// unknown or of the wrong type, a method that does not exist or needs a model, a bad pose.
fn invalid_task(rng: &mut ChaCha8Rng, base: &str) -> Vec<u8> {
    invalid_anywhere(rng, base).unwrap_or_else(|| {
        let v: serde_json::Value = serde_json::from_str(base).expect("a valid task");
        let init = v["init"].to_string();
        let goal = v["goal"].to_string();
        let line = match rng.random_range(0..8) {
            0 => format!("[{init}, {goal}]"),
            1 => format!("[{init}, {goal}, \"A\"]"),
            2 => format!("{{\"init\": {init}}}"),
            3 => format!("{{\"init\": {init}, \"goal\": {goal}, \"extra\": 1}}"),
            4 => format!("{{\"init\": {init}, \"goal\": {goal}, \"method\": \"Z\"}}"),
            5 => format!("{{\"init\": {init}, \"goal\": {goal}, \"method\": \"JO\"}}"),
            6 => format!("{{\"init\": {init}, \"goal\": [0, 0, 0, 0, 0, 0, 2]}}"),
            _ => {
                let bad = String::from_utf8(broken_array(rng, &parse_array(&init))).expect("UTF-8");
                format!("{{\"init\": {bad}, \"goal\": {goal}}}")
            }
        };
        line.into_bytes()
    })
}

const TASKS: [&str; 3] = [
    r#"{"init": [0.2, 0.35, 0, 0, 0, 0, 1], "goal": [-0.2, 0.4, 0, 0, 0, 0.3826834, 0.9238795], "method": "A"}"#,
    r#"{"init": [0.3, 0.3, 0, 0, 0, 0, 1], "goal": [-0.35, 0.45, 0, 0, 0, 0, 1]}"#,
    r#"{"init": [0.3, 0.3, 0, 0, 0, 0, 1], "goal": [0.0, 0.3, 0, 0, 0, 0, 1], "method": "R"}"#,
];

#[test]
fn shared_stdin_fuzz() {
    let reader = Reader {
        args: vec![
            "shared".into(),
            "--scenario".into(),
            quickstart(),
            "--json".into(),
        ],
        valid: TASKS.iter().map(|s| s.to_string()).collect(),
        invalid: invalid_task,
    };
    fuzz_reader(&reader, cases(40), 40);
}

#[test]
fn execute_stdin_fuzz() {
    let reader = Reader {
        // one line a batch: every line before a refused one is answered
        args: vec![
            "execute".into(),
            "--scenario".into(),
            quickstart(),
            "--batch".into(),
            "1".into(),
            "--json".into(),
        ],
        valid: TASKS.iter().map(|s| s.to_string()).collect(),
        invalid: invalid_task,
    };
    fuzz_reader(&reader, cases(12), 60);
}

#[test]
fn plan_stdin_fuzz() {
    let reader = Reader {
        // one task a batch: every line before a refused one is answered
        args: vec![
            "plan".into(),
            "--scenario".into(),
            quickstart(),
            "--batch".into(),
            "1".into(),
            "--json".into(),
        ],
        valid: TASKS.iter().map(|s| s.to_string()).collect(),
        invalid: invalid_task,
    };
    fuzz_reader(&reader, cases(20), 50);
}
