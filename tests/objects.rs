//! Objects end to end: the bundled meshes, their placements and drop tests, antipodal grasps on
//! the bottle, pose sampling around obstacles, and determinism across thread counts.

mod common;

use common::repo;
use sharedgrasp::parry3d::math::Pose;
use sharedgrasp::parry3d::math::Vector;
use sharedgrasp::parry3d::query::Ray;
use sharedgrasp::parry3d::shape::SharedShape;
use sharedgrasp::parry3d::shape::TriMeshFlags;
use sharedgrasp::{
    AntipodalOptions, DropOptions, Gripper, GripperPreset, LoadedScenario, ObjectModel,
    PlacementOptions, TriMesh, cuboid, placements, sample_antipodal, stable_placements,
};

fn object(name: &str) -> ObjectModel {
    ObjectModel::load(
        &repo().join(format!("assets/objects/{name}.obj")),
        1.0,
        None,
        1000.0,
    )
    .unwrap()
}

#[test]
fn bundled_objects_have_placements_that_pass_the_drop() {
    for name in ["bottle", "mug", "drill", "organic"] {
        let o = object(name);
        assert!(o.report.watertight, "{name} is closed");
        // every placement, the fragile ones too
        let every = PlacementOptions {
            min_margin: 0.0,
            ..Default::default()
        };
        let raw = stable_placements(&o.mesh, &o.mass.com, &every);
        let total: f64 = raw.iter().map(|p| p.probability).sum();
        assert!(
            (total - 1.0).abs() < 1e-9,
            "{name}: probabilities sum to {total}"
        );
        let (_, report) = placements(
            &o,
            &PlacementOptions {
                merge_rolls: true,
                ..Default::default()
            },
            &DropOptions::default(),
        );
        // the most probable placement of each object is a real resting pose
        assert!(
            report.placements[0].physics_ok,
            "{name}: {:?}",
            report.placements[0].reason
        );
        for p in &report.placements {
            assert!(p.physics_ok || p.reason.is_some(), "a failed drop says why");
        }
    }
}

#[test]
fn placements_a_small_tilt_topples_are_left_out() {
    let o = object("mug");
    let placed = |merge_rolls, min_margin| {
        stable_placements(
            &o.mesh,
            &o.mass.com,
            &PlacementOptions {
                merge_rolls,
                min_margin,
                ..Default::default()
            },
        )
    };
    // the mug on its side, its handle at a slant, rests on facets that a tilt of a tenth of a
    // degree topples
    let every = placed(false, 0.0);
    assert!(every.iter().any(|p| p.margin < 0.005), "{every:?}");
    let default = PlacementOptions::default().min_margin;
    assert!(placed(false, default).iter().all(|p| p.margin > 0.02));
    // merged, each roll family rests as its most stable member, and keeps its probability
    let kept = placed(true, default);
    assert!(kept.iter().all(|p| p.margin > 0.02), "{kept:?}");
    let p_kept: f64 = kept.iter().map(|p| p.probability).sum();
    assert!(p_kept > 0.95, "{p_kept}");
    // the bottle's lying sides (a tilt of 3.7 degrees rolls them) all stay
    let b = object("bottle");
    let opts = PlacementOptions {
        merge_rolls: true,
        ..Default::default()
    };
    assert_eq!(stable_placements(&b.mesh, &b.mass.com, &opts).len(), 3);
}

#[test]
fn bottle_merges_into_upright_side_and_cap() {
    let o = object("bottle");
    let (list, report) = placements(
        &o,
        &PlacementOptions {
            merge_rolls: true,
            ..Default::default()
        },
        &DropOptions::default(),
    );
    assert_eq!(list.len(), 3, "upright, lying on its side, on its cap");
    assert!(report.placements.iter().all(|p| p.physics_ok));
    let side = list.iter().max_by_key(|p| p.merged).unwrap();
    assert!(
        side.merged >= 40,
        "the side facets are one roll family ({})",
        side.merged
    );
}

#[test]
fn bottle_grasps_touch_the_surface_antipodally_and_miss_the_gripper() {
    let o = object("bottle");
    let g = Gripper::new(GripperPreset::Wrs.params(), Default::default()).unwrap();
    let opts = AntipodalOptions {
        count: Some(352),
        ..Default::default()
    };
    let (set, _) = sample_antipodal(&o.mesh, &g, &opts).unwrap();
    assert_eq!(set.len(), 352);
    let shape = SharedShape::trimesh_with_flags(
        o.mesh.parry_vertices(),
        o.mesh.triangles.clone(),
        TriMeshFlags::ORIENTED,
    )
    .unwrap();
    let normal = |tri: u32| {
        let [a, b, c] = o.mesh.triangles[tri as usize].map(|i| o.mesh.vertices[i as usize]);
        (b - a).cross(&(c - a)).normalize()
    };
    let cos = opts.cone.half_angle().cos();
    let v = |p: nalgebra::Vector3<f64>| Vector::new(p.x as f32, p.y as f32, p.z as f32);
    for gr in &set.grasps {
        let y = gr.pose.rotation * nalgebra::Vector3::y();
        let half = (gr.width - opts.width_margin) / 2.0;
        for sign in [-1.0, 1.0] {
            let c = gr.pose.translation.vector + y * (sign * half);
            let d = shape.distance_to_point(&Pose::IDENTITY, v(c), false) as f64;
            assert!(d < 1e-3, "contact {:.2} mm off the surface", d * 1e3);
            let ray = Ray::new(v(c + y * (sign * 0.02)), v(-y * sign));
            let hit = shape
                .cast_ray_and_get_normal(&Pose::IDENTITY, &ray, 0.03, false)
                .expect("the jaw axis meets the surface");
            assert!(
                normal(hit.subshape).dot(&(y * sign)) >= cos - 1e-6,
                "normal outside the friction cone"
            );
        }
        // the gripper's boxes at this width miss the object
        let frame = gr.pose * nalgebra::Translation3::new(0.0, 0.0, -g.params.tcp_offset);
        for part in sharedgrasp::GripperPart::ALL {
            let he = g.half_extents(part);
            let b = cuboid([2.0 * he.x, 2.0 * he.y, 2.0 * he.z]);
            let p = sharedgrasp::to_parry(&(frame * g.part_pose(part, gr.width)));
            let hit = sharedgrasp::parry3d::query::intersection_test(
                &p,
                &*b.shape.0,
                &Pose::IDENTITY,
                &*shape.0,
            )
            .unwrap();
            assert!(!hit.intersecting && !shape.contains_point(&Pose::IDENTITY, p.translation));
        }
    }
}

fn run_on(threads: usize, scenario: &str) -> sharedgrasp::RunReport {
    let loaded = LoadedScenario::load(&repo().join(scenario)).unwrap();
    common::on_threads(threads, || {
        sharedgrasp::run_scenario(&loaded, &Default::default(), None).unwrap()
    })
}

#[test]
fn bottle_scenarios_give_the_paper_sizes_identically_on_one_and_two_threads() {
    for (n, file) in [
        (57, "scenarios/bottle_57.ron"),
        (352, "scenarios/bottle_352.ron"),
    ] {
        let (a, b) = (run_on(1, file), run_on(2, file));
        assert_eq!(a.grasps.as_ref().unwrap().count, n);
        assert_eq!(a.grasps, b.grasps);
        assert_eq!(a.placements, b.placements);
        assert_eq!(a.poses, b.poses);
        assert_eq!(a.labelled, b.labelled);
        assert!(a.labelled.as_ref().unwrap().feasible > 0);
    }
}

#[test]
fn poses_that_overlap_an_obstacle_are_dropped() {
    let loaded = common::edited_scenario(
        "bottle_57.ron",
        &[
            (
                "stages: [placements, grasps, poses, label]",
                "stages: [poses]",
            ),
            (
                "gripper: (preset: wrs),",
                "gripper: (preset: wrs),\n scene: (obstacles: [(name: \"crate\", shape: Box(size: (0.4, 0.2, 0.3)), pose: (xyz: (0.0, 0.35, 0.15)))]),",
            ),
        ],
        "obstacle.ron",
    );
    let dir = std::env::temp_dir().join(format!("sg-poses-{}", std::process::id()));
    let report = sharedgrasp::run_scenario(&loaded, &Default::default(), Some(&dir)).unwrap();
    let p = report.poses.unwrap();
    assert_eq!(p.drawn, 1000);
    // the crate covers about 0.08 of the 0.45 m^2 workspace, more with the bottle's own size
    assert!(p.overlapping_obstacles > 100, "{p:?}");
    assert_eq!(p.kept + p.overlapping_obstacles + p.off_the_table, p.drawn);
    let kept: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(dir.join("poses.json")).unwrap()).unwrap();
    assert_eq!(kept.len(), p.kept);
    // no kept bottle stands inside the crate's footprint
    for k in &kept {
        let (x, y) = (k["x"].as_f64().unwrap(), k["y"].as_f64().unwrap());
        assert!(
            !(x.abs() < 0.2 && (y - 0.35).abs() < 0.1),
            "bottle at ({x}, {y}) inside the crate"
        );
    }
}

#[test]
fn open_mesh_warns_and_uses_its_hull() {
    let mut m: TriMesh = object("bottle").mesh;
    m.triangles.truncate(m.triangles.len() - 5);
    let o = ObjectModel::from_mesh(m, std::path::Path::new("open.obj"), 1000.0).unwrap();
    assert!(o.mass.from_hull);
    let w = o.warnings().join("\n");
    assert!(
        w.contains("open.obj") && w.contains("not watertight") && w.contains("convex hull"),
        "{w}"
    );
}
