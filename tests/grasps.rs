//! The antipodal sampler on meshes the bundled objects do not cover, checked independently of its
//! own code: an open bottle with a pushed-in bottom, a closed block with a V-groove, and the
//! bundled (closed, convex) bottle; and the sampler's option ranges.

mod common;

use nalgebra::{Point3, Vector3};
use sharedgrasp::{
    AntipodalOptions, AntipodalStats, ConeSpec, Grasp, GraspSet, Gripper, GripperPreset,
    ObjectModel, SampleError, TriMesh, sample_antipodal,
};

fn wrs() -> Gripper {
    Gripper::new(GripperPreset::Wrs.params(), Default::default()).unwrap()
}

/// A surface of revolution about z: each `(radius, height)` of `profile` revolved in `sides`
/// steps, a radius of 0 being a pole. Walking the profile from the axis outwards along the
/// bottom and then up, the faces point outwards. Nothing closes the profile's ends.
fn revolve(profile: &[(f64, f64)], sides: usize) -> TriMesh {
    let mut vertices = Vec::new();
    let mut rings = Vec::new();
    for &(r, z) in profile {
        let start = vertices.len() as u32;
        let n = if r == 0.0 { 1 } else { sides };
        for i in 0..n {
            let a = std::f64::consts::TAU * i as f64 / sides as f64;
            vertices.push(Point3::new(r * a.cos(), r * a.sin(), z));
        }
        rings.push((start, n as u32));
    }
    let at = |(start, n): (u32, u32), i: usize| start + (i as u32 % n);
    let mut triangles = Vec::new();
    for w in rings.windows(2) {
        let (a, b) = (w[0], w[1]);
        for i in 0..sides {
            let (a0, a1, b0, b1) = (at(a, i), at(a, i + 1), at(b, i), at(b, i + 1));
            if a0 != a1 {
                triangles.push([a0, a1, b1]);
            }
            if b0 != b1 {
                triangles.push([a0, b1, b0]);
            }
        }
    }
    TriMesh {
        vertices,
        triangles,
    }
}

/// An open-topped wine bottle, one sheet thick: the bottom pushed in 30 mm (the punt) inside a
/// 4 mm standing ring, a 70 mm body, a shoulder and a 30 mm neck.
fn punted_bottle() -> TriMesh {
    let profile = [
        (0.0, 0.03),
        (0.01, 0.0225),
        (0.02, 0.012),
        (0.031, 0.0),
        (0.035, 0.004),
        (0.035, 0.13),
        (0.025, 0.155),
        (0.015, 0.17),
        (0.015, 0.21),
    ];
    revolve(&profile, 48)
}

/// A closed 60 x 100 x 50 mm block with a V-groove 25 mm deep and 50 mm wide along its top (y):
/// a sharp concave crease, and groove walls 45 degrees off any grasp across the block.
fn grooved_block() -> TriMesh {
    // the cross-section in (x, z), counter-clockwise seen from -y (x right, z up); the fan from the groove's
    // apex (index 4) covers it, the section being star-shaped about that point
    let section = [
        (-0.03, 0.0),
        (0.03, 0.0),
        (0.03, 0.05),
        (0.025, 0.05),
        (0.0, 0.025),
        (-0.025, 0.05),
        (-0.03, 0.05),
    ];
    let n = section.len() as u32;
    let mut vertices = Vec::new();
    for y in [-0.05, 0.05] {
        vertices.extend(section.iter().map(|&(x, z)| Point3::new(x, y, z)));
    }
    let mut triangles = Vec::new();
    for i in 0..n {
        let j = (i + 1) % n;
        // the side walls, facing out of the section
        triangles.push([i, j + n, j]);
        triangles.push([i, i + n, j + n]);
        if i != 4 && j != 4 {
            // the end caps: the front one (y < 0) faces -y, the back one +y
            triangles.push([4, i, j]);
            triangles.push([4 + n, j + n, i + n]);
        }
    }
    TriMesh {
        vertices,
        triangles,
    }
}

/// Where a ray first meets `mesh` (any side of any triangle) and that triangle's unit normal,
/// by trying every triangle (Moeller-Trumbore in f64): no acceleration structure, no parry.
fn first_hit(
    mesh: &TriMesh,
    from: &Point3<f64>,
    dir: &Vector3<f64>,
) -> Option<(f64, Vector3<f64>)> {
    mesh.triangles
        .iter()
        .filter_map(|t| {
            let [a, b, c] = t.map(|i| mesh.vertices[i as usize]);
            let (e1, e2) = (b - a, c - a);
            let p = dir.cross(&e2);
            let det = e1.dot(&p);
            if det.abs() < 1e-15 {
                return None;
            }
            let s = from - a;
            let u = s.dot(&p) / det;
            let q = s.cross(&e1);
            let v = dir.dot(&q) / det;
            let t = e2.dot(&q) / det;
            (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t > 0.0)
                .then(|| (t, e1.cross(&e2).normalize()))
        })
        .min_by(|x, y| x.0.total_cmp(&y.0))
}

/// Why a grasp fails the finger test, if it does: from the TCP along +y and -y of its frame, the
/// first surface must lie within the open finger (half the jaw the gripper opens to for this
/// width) and its normal within `cone` (radians) of the jaw axis.
fn finger_fault(mesh: &TriMesh, gripper: &Gripper, g: &Grasp, cone: f64) -> Option<String> {
    let tcp = Point3::from(g.pose.translation.vector);
    let y = g.pose.rotation * Vector3::y();
    let reach = gripper.clear_jaw(g.width) / 2.0;
    for dir in [y, -y] {
        let Some((t, n)) = first_hit(mesh, &tcp, &dir) else {
            return Some(format!("nothing along {dir:?} from {tcp:?}"));
        };
        let off = n.dot(&dir).abs().clamp(0.0, 1.0).acos();
        if t > reach + 1e-4 {
            return Some(format!(
                "first surface {:.1} mm out, the finger reaches {:.1}",
                t * 1e3,
                reach * 1e3
            ));
        }
        if off > cone + 1e-6 {
            return Some(format!(
                "normal {:.1} degrees off the jaw axis at {tcp:?}",
                off.to_degrees()
            ));
        }
    }
    None
}

fn sample(mesh: &TriMesh, opts: &AntipodalOptions) -> (GraspSet, AntipodalStats) {
    sample_antipodal(mesh, &wrs(), opts).unwrap()
}

/// Every grasp in `set` passes the finger test; the number that do.
fn assert_all_pass(name: &str, mesh: &TriMesh, set: &GraspSet, opts: &AntipodalOptions) {
    let cone = opts.cone.half_angle();
    let faults: Vec<String> = set
        .grasps
        .iter()
        .enumerate()
        .filter_map(|(i, g)| finger_fault(mesh, &wrs(), g, cone).map(|f| format!("#{i}: {f}")))
        .collect();
    assert!(
        faults.is_empty(),
        "{name}: {} of {} grasps fail the finger test:\n{}",
        faults.len(),
        set.len(),
        faults.join("\n")
    );
}

#[test]
fn open_bottle_with_a_punt_keeps_only_grasps_the_fingers_meet() {
    // (before the finger test the sampler kept 740 grasps here, 148 of them failing it)
    let mesh = punted_bottle();
    let report = mesh.inspect();
    assert!(
        report.boundary_edges == 48 && report.non_manifold_edges == 0,
        "{report:?}"
    );
    let opts = AntipodalOptions::default();
    let (set, stats) = sample(&mesh, &opts);
    // the pairs across the punt, which the sampler's own ray test admits, are there and dropped
    assert!(stats.bad_contacts > 0, "{stats:?}");
    assert!(
        set.len() > 100,
        "the body and neck keep their grasps: {stats:?}"
    );
    assert_all_pass("punted bottle", &mesh, &set, &opts);
}

#[test]
fn grooved_block_keeps_only_grasps_the_fingers_meet() {
    // (before the finger test: 834 grasps, 201 of them with a finger on a groove wall)
    let mesh = grooved_block();
    assert!(mesh.inspect().watertight);
    // outward faces: the signed volume is the block's less the groove's
    let volume: f64 = mesh
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| mesh.vertices[i as usize].coords);
            a.dot(&b.cross(&c)) / 6.0
        })
        .sum();
    assert!(
        (volume - (0.06 * 0.05 - 0.05 * 0.025 / 2.0) * 0.1).abs() < 1e-12,
        "{volume}"
    );
    let opts = AntipodalOptions::default();
    let (set, stats) = sample(&mesh, &opts);
    assert!(stats.bad_contacts > 0, "{stats:?}");
    assert!(
        set.len() > 50,
        "grasps through the block's flanks stay: {stats:?}"
    );
    assert_all_pass("grooved block", &mesh, &set, &opts);
}

#[test]
fn the_bundled_bottle_loses_no_grasp_to_the_finger_test() {
    let o = ObjectModel::load(
        &common::repo().join("assets/objects/bottle.obj"),
        1.0,
        None,
        1000.0,
    )
    .unwrap();
    let opts = AntipodalOptions::default();
    let (set, stats) = sample(&o.mesh, &opts);
    assert_eq!(stats.bad_contacts, 0, "{stats:?}");
    assert_eq!(set.len(), 835, "{stats:?}");
    assert_all_pass("bundled bottle", &o.mesh, &set, &opts);
    // the quickstart's 109, as the sampler gave them before it had the finger test
    let (set, _) = sample(
        &o.mesh,
        &AntipodalOptions {
            count: Some(109),
            ..opts
        },
    );
    assert_eq!(set.hash_hex(), "035ef254290d99fd");
}

#[test]
fn dropping_grasps_keeps_the_set_the_same_on_one_and_two_threads() {
    let mesh = punted_bottle();
    let opts = AntipodalOptions {
        count: Some(109),
        ..Default::default()
    };
    let run = |t| common::on_threads(t, || sample(&mesh, &opts));
    let (a, b) = (run(1), run(2));
    assert!(a.1.bad_contacts > 0);
    assert_eq!(a.0.hash(), b.0.hash());
    assert_eq!(a.1, b.1);
}

fn refusal(opts: AntipodalOptions) -> (String, String) {
    let err = opts.validate().expect_err("refused");
    let via_sample = sample_antipodal(&punted_bottle(), &wrs(), &opts).expect_err("refused");
    assert!(matches!(&via_sample, SampleError::Options(e) if *e == err));
    (err.field.to_string(), err.to_string())
}

/// A change to the default options.
type Edit = fn(&mut AntipodalOptions);

fn with(edit: Edit) -> AntipodalOptions {
    let mut o = AntipodalOptions::default();
    edit(&mut o);
    o
}

#[test]
fn options_out_of_range_are_refused_naming_the_field_and_range() {
    let cases: [(Edit, &str, &str); 17] = [
        (|o| o.count = Some(0), "count", "at least 1"),
        (|o| o.surface_samples = 0, "surface_samples", "1..=100000"),
        (
            |o| o.surface_samples = 1_000_000_000_000,
            "surface_samples",
            "1..=100000",
        ),
        (
            |o| o.rotation_step_deg = 1e-12,
            "rotation_step_deg",
            "[0.1, 360]",
        ),
        (
            |o| o.rotation_step_deg = 361.0,
            "rotation_step_deg",
            "[0.1, 360]",
        ),
        (
            |o| o.rotation_step_deg = f64::NAN,
            "rotation_step_deg",
            "[0.1, 360]",
        ),
        (|o| o.min_spacing = f64::NAN, "min_spacing", ">= 0"),
        (|o| o.min_spacing = -0.001, "min_spacing", ">= 0"),
        (|o| o.width_margin = f64::INFINITY, "width_margin", ">= 0"),
        (|o| o.dedup_distance = -1.0, "dedup_distance", ">= 0"),
        (|o| o.dedup_angle_deg = 181.0, "dedup_angle_deg", "[0, 180]"),
        (|o| o.cone = ConeSpec::HalfAngleDeg(90.0), "cone", "[0, 90)"),
        (|o| o.cone = ConeSpec::HalfAngleDeg(-5.0), "cone", "[0, 90)"),
        (
            |o| o.cone = ConeSpec::HalfAngleDeg(f64::NAN),
            "cone",
            "[0, 90)",
        ),
        (|o| o.cone = ConeSpec::Friction(-0.3), "cone", ">= 0"),
        (|o| o.cone = ConeSpec::Friction(f64::NAN), "cone", ">= 0"),
        (
            |o| o.cone = ConeSpec::Friction(f64::INFINITY),
            "cone",
            ">= 0",
        ),
    ];
    for (edit, field, range) in cases {
        let (f, text) = refusal(with(edit));
        assert_eq!(f, field, "{text}");
        assert!(text.contains(field) && text.contains(range), "{text}");
    }
}

#[test]
fn options_at_the_ends_of_their_ranges_are_accepted() {
    let edits: [Edit; 10] = [
        |_| {},
        |o| o.count = Some(1),
        |o| o.surface_samples = 100_000,
        |o| o.surface_samples = 1,
        |o| o.rotation_step_deg = 0.1,
        |o| o.rotation_step_deg = 360.0,
        |o| {
            (o.min_spacing, o.width_margin, o.dedup_distance) = (0.0, 0.0, 0.0);
            o.dedup_angle_deg = 180.0;
        },
        |o| o.cone = ConeSpec::HalfAngleDeg(0.0),
        |o| o.cone = ConeSpec::HalfAngleDeg(89.9),
        |o| o.cone = ConeSpec::Friction(0.0),
    ];
    for edit in edits {
        let opts = with(edit);
        assert_eq!(opts.validate(), Ok(()), "{opts:?}");
    }
}

#[test]
fn count_one_gives_one_grasp() {
    let opts = AntipodalOptions {
        count: Some(1),
        ..Default::default()
    };
    assert_eq!(sample(&punted_bottle(), &opts).0.len(), 1);
}
