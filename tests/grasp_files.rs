//! Grasp files read back as written: sampled sets on every bundled object, and random rotations
//! (ties and half turns among them), through RON and the paper's CSV keep their hash and poses.

mod common;

use std::path::Path;

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rand::Rng;
use sharedgrasp::{
    AntipodalOptions, Grasp, GraspSet, Gripper, GripperPreset, Iso, ObjectModel, sample_antipodal,
};

/// Writes `set` to `name` (its extension picks the format) and reads it back: the same hash,
/// positions and widths bit for bit, rotation matrices within 1e-12, and a file written from
/// what was read is the file read.
fn assert_round_trip(set: &GraspSet, dir: &Path, name: &str) {
    let path = dir.join(name);
    set.save(&path).unwrap();
    let back = GraspSet::load(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(back.hash_hex(), set.hash_hex(), "{name}");
    assert_eq!(back.len(), set.len(), "{name}");
    for (i, (a, b)) in set.grasps.iter().zip(&back.grasps).enumerate() {
        assert_eq!(a.width.to_bits(), b.width.to_bits(), "{name} grasp {i}");
        let (ta, tb) = (a.pose.translation.vector, b.pose.translation.vector);
        assert!(
            ta.iter().zip(&tb).all(|(x, y)| x.to_bits() == y.to_bits()),
            "{name} grasp {i}"
        );
        let (ra, rb) = (a.pose.rotation, b.pose.rotation);
        let d = (ra.to_rotation_matrix().matrix() - rb.to_rotation_matrix().matrix()).amax();
        assert!(d <= 1e-12, "{name} grasp {i}: rotation off by {d:e}");
    }
    back.save(&path).unwrap();
    let again = std::fs::read_to_string(&path).unwrap();
    let text = match name.ends_with(".ron") {
        true => set.to_ron(),
        false => set.to_csv(),
    };
    assert_eq!(again, text, "{name}: written again, the file changed");
}

fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("sg-grasp-files-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn sampled_sets_on_every_bundled_object_round_trip() {
    let gripper = Gripper::new(GripperPreset::Wrs.params(), Default::default()).unwrap();
    let dir = scratch("sampled");
    // (object, count, seed); the organic shape gives few candidates, so its count is small
    let cases = [
        ("bottle", None, 0),
        ("bottle", Some(109), 5),
        ("mug", None, 0), // the set of the report: `grasps --mesh assets/objects/mug.obj`
        ("mug", Some(60), 3),
        ("drill", None, 0),
        ("drill", Some(80), 11),
        ("organic", None, 0),
        ("organic", Some(30), 2),
    ];
    for (object, count, seed) in cases {
        let mesh = common::repo().join(format!("assets/objects/{object}.obj"));
        let mesh = ObjectModel::load(&mesh, 1.0, None, 1000.0).unwrap().mesh;
        let opts = AntipodalOptions {
            count,
            seed,
            ..Default::default()
        };
        let (set, _) = sample_antipodal(&mesh, &gripper, &opts).unwrap();
        assert!(!set.is_empty(), "{object}");
        let stem = format!("{object}-{count:?}-{seed}");
        assert_round_trip(&set, &dir, &format!("{stem}.ron"));
        assert_round_trip(&set, &dir, &format!("{stem}.csv"));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Rotations where reading back is most likely to go astray: the identity, quarter and half
/// turns, equal components (`stored_rotation`'s ties) and components a hair from equal, and
/// uniformly random ones.
fn awkward_rotations() -> Vec<UnitQuaternion<f64>> {
    let mut rng = common::rng(15);
    let h = 2f64.powi(-45);
    let mut qs = vec![
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
        [0.5, 0.5, 0.5, 0.5],
        [0.5, -0.5, 0.5, -0.5],
        [1.0, 1.0, 0.0, 0.0],
        [0.0, 1.0, -1.0, 0.0],
        [1e-17, 1.0, 1e-17, -1e-17],
    ];
    for k in 0..2000 {
        let mut c: [f64; 4] = std::array::from_fn(|_| rng.random_range(-0.8..0.8));
        // a second component within a few grid steps of the largest
        let (p, o) = (k % 4, (k % 4 + 1 + k / 4 % 3) % 4);
        c[p] = 0.9;
        c[o] = 0.9 * (1.0 - (k % 9) as f64 * h / 4.0) * if k % 2 == 0 { 1.0 } else { -1.0 };
        qs.push(c);
        qs.push(std::array::from_fn(|_| rng.random_range(-1.0..1.0)));
    }
    qs.iter()
        .map(|&[w, i, j, k]| UnitQuaternion::from_quaternion(Quaternion::new(w, i, j, k)))
        .collect()
}

#[test]
fn awkward_rotations_round_trip() {
    let mut rng = common::rng(16);
    let grasps = awkward_rotations()
        .into_iter()
        .map(|q| {
            let p: Vector3<f64> = Vector3::from_fn(|_, _| rng.random_range(-0.2..0.2));
            Grasp {
                pose: Iso::from_parts(p.into(), q),
                width: rng.random_range(0.0..0.1),
            }
        })
        .collect();
    let set = GraspSet { grasps };
    let dir = scratch("awkward");
    assert_round_trip(&set, &dir, "awkward.ron");
    assert_round_trip(&set, &dir, "awkward.csv");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_file_that_cannot_be_written_or_read_says_which() {
    let dir = std::env::temp_dir().join(format!("sg-grasp-io-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // a path under a regular file can be neither written nor read
    let blocker = dir.join("not-a-folder");
    std::fs::write(&blocker, "x").unwrap();
    let path = blocker.join("grasps.ron");
    let set = GraspSet {
        grasps: vec![Grasp {
            pose: Iso::identity(),
            width: 0.05,
        }],
    };
    let written = set.save(&path).unwrap_err().to_string();
    assert!(
        written.contains("cannot write") && written.contains("grasps.ron"),
        "{written}"
    );
    let read = GraspSet::load(&path).unwrap_err().to_string();
    assert!(
        read.contains("cannot read") && read.contains("grasps.ron"),
        "{read}"
    );
}
