//! Checks against the third-party files in `../shared` (Dobot's Nova2 description). They are
//! ignored by default; `.ci/run` runs them with `--ignored`, pointing SHAREDGRASP_SHARED at the
//! folder (default `../shared`).

mod common;

use common::{nova2, official_nova2, random_q, rng};
use sharedgrasp::{
    DEFAULT_ACCELERATION, DEFAULT_VELOCITY, IkKind, IkSolver, LimitSource, MeshMode, MoveitLimits,
    NumericOptions, PlanningOptions, link_mesh, pose_error, primitives_cover, resolve_limits,
    sample_antipodal, shape_from_spec, substitute_primitives,
};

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
                shape_from_spec(spec, mode).expect("every official mesh becomes a shape");
            }
        }
    }
}

/// Dobot's MoveIt files turn every limit off and scale by 0.1, and its URDF gives velocity 0:
/// every joint gets the stated defaults (one warning per kind) and the file's factors.
#[test]
#[ignore = "reads ../shared"]
fn the_official_joint_limits_give_the_defaults_and_a_tenth() {
    let official = official_nova2(&shared_dir());
    let yaml = MoveitLimits::from_file(
        &shared_dir().join("assets/nova2_official/nova2_moveit/config/joint_limits.yaml"),
    )
    .unwrap();
    assert!(yaml.warnings.is_empty(), "{:?}", yaml.warnings);
    let r = resolve_limits(&official.chain, Some(&yaml), &PlanningOptions::default()).unwrap();
    assert_eq!(r.velocity.limits, vec![DEFAULT_VELOCITY; 6]);
    assert_eq!(r.acceleration.limits, vec![DEFAULT_ACCELERATION; 6]);
    assert_eq!(r.velocity.sources, vec![LimitSource::Default; 6]);
    assert_eq!(r.warnings.len(), 2, "{:?}", r.warnings);
    assert!(r.warnings.iter().all(|w| w.contains("every joint")));
    assert_eq!((r.velocity.scaling, r.acceleration.scaling), (0.1, 0.1));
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
    let mut official = official_nova2(&shared_dir());
    let meshes = official.clone();
    // measured as a user's mesh URDF with our primitives as its collision model, kept as given
    let report = substitute_primitives(&mut official, &ours, false).unwrap();
    assert_eq!(report.len(), 7, "every official link has a mesh");
    for r in &report {
        eprintln!(
            "{}: worst vertex {:.4} mm outside",
            r.link,
            r.excursion_m * 1e3
        );
        assert!(
            r.excursion_m <= 1e-9,
            "{}: an official vertex lies {:.3} mm outside our shapes",
            r.link,
            r.excursion_m * 1e3
        );
    }
    // and every triangle, not only every vertex
    for (lc, m) in official.collision.iter().zip(&meshes.collision) {
        let mesh = link_mesh(&m.elements).unwrap().unwrap();
        assert!(
            primitives_cover(&lc.elements, &mesh, 1e-9),
            "{}: a triangle leaves our shapes",
            official.chain.links[lc.link].name
        );
    }
}

#[test]
#[ignore = "reads ../shared"]
fn our_nova2_never_says_free_where_the_official_meshes_touch() {
    use common::enclosure::quickstart_world;
    let ours = quickstart_world(&nova2(), MeshMode::ConvexHull);
    // the exact world takes our matrix: it samples none of its own
    let mut exact = quickstart_world(&official_nova2(&shared_dir()), MeshMode::Exact);
    exact.set_acm(ours.acm().clone());
    let r = common::enclosure::cross_check(&exact, &ours, [-0.35, 0.45, 0.2], 5_200, &mut rng(78));
    eprintln!(
        "official meshes against our Nova2: {} configurations ({} bisected to contact), exact \
         touching {}, false free {}, conservative {} ({:.1} %), intersection test contradicted \
         by the distance query {}",
        r.configurations,
        r.bisected,
        r.exact_touching,
        r.false_free.len(),
        r.conservative,
        100.0 * r.conservative as f64 / r.configurations as f64,
        r.intersection_test_wrong
    );
    assert!(r.configurations >= 5_000 && r.exact_touching >= 1_000);
    assert!(
        r.false_free.is_empty(),
        "free on our primitives, touching on the official meshes: {:?}",
        &r.false_free[..r.false_free.len().min(5)]
    );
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
    use sharedgrasp::{DropOptions, ObjectModel, PlacementOptions, placements};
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
    use sharedgrasp::{
        AntipodalOptions, GraspSet, Gripper, GripperPreset, TriMesh, grasp_coverage,
    };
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
    let (pool, _) = sample_antipodal(&mesh, &g, &dense).unwrap();
    let (ours, _) = sample_antipodal(
        &mesh,
        &g,
        &AntipodalOptions {
            count: Some(352),
            ..Default::default()
        },
    )
    .unwrap();
    let tol = (0.005, 15f64.to_radians());
    let c_pool = grasp_coverage(&paper, &pool, tol.0, tol.1);
    let c_352 = grasp_coverage(&paper, &ours, tol.0, tol.1);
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
    use sharedgrasp::LoadedScenario;
    let loaded = LoadedScenario::load(&common::repo().join("scenarios/paper/paper_table4.ron"))
        .unwrap()
        .with_mesh_dir(&shared_dir().join("assets/paper_objects"));
    for named in &loaded.scenario.experiment.objects {
        let mut l = loaded.clone();
        l.scenario.object = Some(named.object.clone());
        let setup = sharedgrasp::Setup::build(&l, &Default::default()).unwrap();
        assert_eq!(setup.grasps().unwrap().len(), 180, "{}", named.name);
        assert!(!setup.placements().unwrap().is_empty(), "{}", named.name);
    }
}

#[test]
#[ignore = "reads ../shared"]
fn official_srdf_gives_the_chain_the_home_state_and_pairs_we_model() {
    use common::enclosure::quickstart_world;
    use sharedgrasp::{AcmReason, Srdf};
    let file = shared_dir().join("assets/nova2_official/nova2_moveit/config/nova2_robot.srdf");
    let srdf = Srdf::from_file(&file).expect("the official SRDF reads");
    let group = srdf
        .planning_group(None)
        .unwrap()
        .expect("one group with a chain");
    assert_eq!(group.name, "nova2_group");
    let chain = group.chain().unwrap();
    assert_eq!(
        (chain.base_link.as_str(), chain.tip_link.as_str()),
        ("base_link", "Link6")
    );
    assert_eq!(srdf.state_names("nova2_group"), ["home"]);
    let official = official_nova2(&shared_dir());
    let joints: Vec<&str> = official
        .chain
        .joints
        .iter()
        .map(|j| j.name.as_str())
        .collect();
    assert_eq!(
        srdf.state_config("nova2_group", "home", &joints).unwrap(),
        [0.0, 0.4684, -1.3719, 0.0, 1.7695, 0.0],
        "the quickstart's seed"
    );
    assert_eq!(srdf.disabled.len(), 11);
    // on our Nova2 (the same link names), every pair is one of our bodies'
    let world = quickstart_world(&nova2(), MeshMode::ConvexHull);
    let mut acm = world.acm().clone();
    let warnings = acm.apply_srdf(&world, &srdf);
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    assert!(
        warnings.iter().all(|w| !w.contains("not robot bodies")),
        "{warnings:?}"
    );
    let id = |n: &str| world.bodies().iter().position(|b| b.name == n).unwrap();
    for p in &srdf.disabled {
        let (a, b) = (id(&p.link1), id(&p.link2));
        let ours = world.acm().reason(a, b);
        assert_eq!(
            acm.reason(a, b),
            ours.or(Some(AcmReason::Srdf)),
            "{}-{}",
            p.link1,
            p.link2
        );
        if p.reason.as_deref() == Some("Adjacent") {
            assert_eq!(ours, Some(AcmReason::Adjacent), "{}-{}", p.link1, p.link2);
        }
    }
}

#[test]
#[ignore = "reads ../shared"]
fn official_packages_resolve_through_ros_package_path() {
    use sharedgrasp::{ChainSpec, PackageMap, PackageSearch, UrdfRobot};
    let root = shared_dir().join("assets/nova2_official");
    let search = PackageSearch {
        ros_package_path: vec![root.clone()],
        ament_prefix_path: vec![],
    };
    // by its package.xml, and (no package.xml) by the folder's name
    assert_eq!(search.find("nova2_moveit"), Some(root.join("nova2_moveit")));
    assert_eq!(search.find("dobot_rviz"), Some(root.join("dobot_rviz")));
    let packages = PackageMap::default().with_search(search);
    let robot = UrdfRobot::from_file(
        &root.join("dobot_rviz/urdf/nova2_robot.urdf"),
        &packages,
        &ChainSpec::default(),
    )
    .expect("the official URDF loads with no --package");
    assert_eq!(robot, official_nova2(&shared_dir()));
}
