//! Checks against the third-party files in `../shared` (Dobot's Nova2 description). They are
//! ignored by default; `.ci/run` runs them with `--ignored`, pointing SHAREDGRASP_SHARED at the
//! folder (default `../shared`).

mod common;

use common::{nova2, official_nova2, random_q, rng};
use sharedgrasp::collision::{MeshMode, shapes};
use sharedgrasp::geometry::TriMesh;
use sharedgrasp::math::{pose_error, to_parry};
use sharedgrasp::robot::{GeometrySpec, IkKind, IkSolver, NumericOptions};

fn shared_dir() -> std::path::PathBuf {
    common::shared().unwrap_or_else(|| common::repo().join("../shared"))
}

#[test]
#[ignore = "reads ../shared"]
fn official_urdf_loads_with_its_stl_meshes() {
    let official = official_nova2(&shared_dir());
    assert_eq!(official.chain.dof(), 6);
    assert_eq!(official.chain.tip_link, "Link6");
    let meshes: usize = official.collision.iter().map(|c| c.elements.len()).sum();
    assert_eq!(meshes, 7, "one STL per link");
    for c in &official.collision {
        for (_, spec) in &c.elements {
            for mode in [MeshMode::ConvexHull, MeshMode::Exact] {
                shapes::from_spec(spec, mode).expect("every official mesh becomes a shape");
            }
        }
    }
}

#[test]
#[ignore = "reads ../shared"]
fn our_fk_equals_the_official_fk() {
    let ours = nova2();
    let official = official_nova2(&shared_dir());
    let mut rng = rng(21);
    for _ in 0..1_000 {
        let q = random_q(&ours.chain, &mut rng);
        let (dp, dr) = pose_error(&ours.chain.tip_pose(&q), &official.chain.tip_pose(&q));
        assert!(
            dp < 1e-9 && dr < 1e-9,
            "tip differs by {dp:e} m {dr:e} rad at {q:?}"
        );
        // every link, not only the tip
        let (a, b) = (ours.chain.link_poses(&q), official.chain.link_poses(&q));
        for (i, l) in ours.chain.links.iter().enumerate() {
            let j = official.chain.link_index(&l.name).expect("same link names");
            let (dp, dr) = pose_error(&a[i], &b[j]);
            assert!(dp < 1e-9 && dr < 1e-9, "link {} differs", l.name);
        }
    }
    for (a, b) in ours.chain.joints.iter().zip(&official.chain.joints) {
        assert_eq!(
            (a.lower, a.upper),
            (b.lower, b.upper),
            "limits of {}",
            a.name
        );
    }
}

#[test]
#[ignore = "reads ../shared"]
fn our_primitives_enclose_the_official_meshes() {
    let ours = nova2();
    let official = official_nova2(&shared_dir());
    let mut report = Vec::new();
    for oc in &official.collision {
        let name = &official.chain.links[oc.link].name;
        let mine = ours
            .collision
            .iter()
            .find(|c| &ours.chain.links[c.link].name == name)
            .unwrap_or_else(|| panic!("our URDF has no collision geometry for {name}"));
        let prims: Vec<_> = mine
            .elements
            .iter()
            .map(|(origin, spec)| {
                let p = shapes::from_spec(spec, MeshMode::ConvexHull).unwrap();
                (to_parry(&(origin * p.local)), p.shape)
            })
            .collect();
        let mut worst: f64 = 0.0;
        for (origin, spec) in &oc.elements {
            let GeometrySpec::Mesh { path, scale } = spec else {
                panic!("official geometry is meshes")
            };
            let mesh = TriMesh::load(path, *scale).unwrap();
            for v in &mesh.vertices {
                let v = origin * v;
                let pt =
                    sharedgrasp::parry3d::math::Vector::new(v.x as f32, v.y as f32, v.z as f32);
                let d = prims
                    .iter()
                    .map(|(pose, s)| s.distance_to_point(pose, pt, true) as f64)
                    .fold(f64::INFINITY, f64::min);
                worst = worst.max(d);
            }
        }
        report.push(format!(
            "{name}: worst vertex {:.1} mm outside",
            worst * 1e3
        ));
        assert!(
            worst <= 0.005,
            "{name}: an official vertex lies {:.1} mm outside our shapes",
            worst * 1e3
        );
    }
    eprintln!("{}", report.join("\n"));
}

#[test]
#[ignore = "reads ../shared"]
fn official_chain_gets_the_closed_form_too() {
    let official = official_nova2(&shared_dir());
    let s = IkSolver::new(&official.chain, IkKind::Auto, NumericOptions::default()).unwrap();
    assert_eq!(s.name(), "analytic");
    let mut rng = rng(22);
    for _ in 0..1_000 {
        let q = random_q(&official.chain, &mut rng);
        let p = official.chain.tip_pose(&q);
        let sols = s.solve(&official.chain, &p, &q);
        assert!(!sols.is_empty());
        for sol in sols {
            let (dp, dr) = pose_error(&official.chain.tip_pose(&sol), &p);
            assert!(dp < 1e-9 && dr < 1e-9);
        }
    }
}

#[test]
#[ignore = "reads ../shared"]
fn paper_meshes_have_placements_that_pass_physics() {
    use sharedgrasp::geometry::placement::PlacementOptions;
    use sharedgrasp::objects::{ObjectModel, placements};
    use sharedgrasp::physics::DropOptions;
    let dir = shared_dir().join("assets/paper_objects");
    for name in ["bottle.stl", "bunny.stl", "mug.stl", "power_drill.obj"] {
        let object = ObjectModel::load(&dir.join(name), 1.0, None, 1000.0).unwrap();
        let opts = PlacementOptions {
            merge_rolls: true,
            ..Default::default()
        };
        let (_, report) = placements(&object, &opts, &DropOptions::default());
        let ok = report.placements.iter().filter(|p| p.physics_ok).count();
        let total: f64 = report.placements.iter().map(|p| p.probability).sum();
        eprintln!(
            "{name}: {} placements, {ok} pass the drop, probability {total:.3}",
            report.placements.len()
        );
        assert!(ok >= 1, "{name}: no placement passes physics");
    }
}

#[test]
#[ignore = "reads ../shared"]
fn our_sampler_covers_the_papers_bottle_grasps() {
    use sharedgrasp::geometry::{Gripper, GripperPreset, TriMesh};
    use sharedgrasp::grasps::{AntipodalOptions, GraspSet, antipodal, coverage};
    let shared = shared_dir();
    let paper = GraspSet::load(&shared.join("assets/paper_grasps/bottle_grasp_352.csv")).unwrap();
    assert_eq!(paper.len(), 352);
    let mesh = TriMesh::load(&shared.join("assets/paper_objects/bottle.stl"), [1.0; 3]).unwrap();
    let g = Gripper::new(GripperPreset::Wrs.params(), Default::default()).unwrap();
    // The paper's points are random too: covering its grasps within 5 mm needs a denser pool than
    // its own 260 points (about 12 mm apart on this bottle) and a finer sweep than 60 degrees.
    let dense = AntipodalOptions {
        surface_samples: 3000,
        min_spacing: 0.002,
        rotation_step_deg: 15.0,
        ..Default::default()
    };
    let (pool, _) = antipodal::sample(&mesh, &g, &dense).unwrap();
    let (ours, _) = antipodal::sample(
        &mesh,
        &g,
        &AntipodalOptions {
            count: Some(352),
            ..Default::default()
        },
    )
    .unwrap();
    let tol = (0.005, 15f64.to_radians());
    let c_pool = coverage(&paper, &pool, tol.0, tol.1);
    let c_352 = coverage(&paper, &ours, tol.0, tol.1);
    eprintln!(
        "paper bottle grasps covered within 5 mm / 15 deg: {:.1} % by our {} candidates, {:.1} % by our 352",
        100.0 * c_pool,
        pool.len(),
        100.0 * c_352
    );
    assert!(c_pool >= 0.9, "coverage {c_pool}");
}

#[test]
#[ignore = "reads ../shared"]
fn the_paper_table4_scenario_gets_180_candidates_on_each_paper_mesh() {
    use sharedgrasp::scenario::LoadedScenario;
    let loaded = LoadedScenario::load(&common::repo().join("scenarios/paper/paper_table4.ron"))
        .unwrap()
        .with_mesh_dir(&shared_dir().join("assets/paper_objects"));
    let gripper = loaded.gripper().unwrap();
    for named in &loaded.scenario.experiment.objects {
        let mut l = loaded.clone();
        l.scenario.object = Some(named.object.clone());
        let object = l.object_model().unwrap().expect("an object");
        let (set, _) = l.grasp_set(Some(&object), &gripper).unwrap();
        assert_eq!(set.len(), 180, "{}", named.name);
        assert!(!l.table_placements().unwrap().is_empty(), "{}", named.name);
    }
}
