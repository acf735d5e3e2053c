//! Collision shapes enclose what they stand for: a robot of our own making whose links are bumpy
//! meshes, checked on the primitives our covering rule fits to them against the exact meshes,
//! and the allowed-collision matrix exempting only what it can prove.

mod common;

use common::enclosure::{cross_check, quickstart_world as world, scene};
use common::rng;
use nalgebra::Point3;
use rand::Rng;
use sharedgrasp::{
    AcmOptions, AllowedCollisions, ChainSpec, CollisionWorld, GeometrySpec, Gripper, GripperPreset,
    Iso, MeshMode, PackageMap, TriMesh, UrdfRobot, fitted_primitives, link_mesh, primitives_cover,
    primitives_excursion, substitute_primitives,
};

/// A closed cylinder along z with `n` sides and `rings` rings, each vertex pushed out by up to a
/// fifth of the radius: a link shape no primitive matches.
fn bumpy_cylinder(radius: f64, length: f64, n: usize, rings: usize, r: &mut impl Rng) -> TriMesh {
    let mut m = TriMesh {
        vertices: Vec::new(),
        triangles: Vec::new(),
    };
    for k in 0..rings {
        let z = -length / 2.0 + length * k as f64 / (rings - 1) as f64;
        for i in 0..n {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            let rr = radius * (0.9 + 0.3 * r.random::<f64>());
            m.vertices.push(Point3::new(rr * a.cos(), rr * a.sin(), z));
        }
    }
    let ring = |k: usize, i: usize| (k * n + i % n) as u32;
    for k in 0..rings - 1 {
        for i in 0..n {
            m.triangles
                .push([ring(k, i), ring(k, i + 1), ring(k + 1, i + 1)]);
            m.triangles
                .push([ring(k, i), ring(k + 1, i + 1), ring(k + 1, i)]);
        }
    }
    for (k, z, flip) in [(0, -length / 2.0, true), (rings - 1, length / 2.0, false)] {
        let c = m.vertices.len() as u32;
        m.vertices.push(Point3::new(0.0, 0.0, z));
        for i in 0..n {
            let (a, b) = (ring(k, i), ring(k, i + 1));
            m.triangles.push(if flip { [c, b, a] } else { [c, a, b] });
        }
    }
    m
}

/// Our Nova2's kinematics with each link's primitives replaced by one bumpy mesh standing in for
/// them (written into `dir` as OBJ files): a mesh robot of our own making.
fn mesh_robot(dir: &std::path::Path) -> UrdfRobot {
    let nova = common::nova2();
    let mut text =
        std::fs::read_to_string(common::repo().join("assets/robots/nova2/nova2.urdf")).unwrap();
    let mut r = rng(5);
    for lc in &nova.collision {
        let name = &nova.chain.links[lc.link].name;
        let mut all = TriMesh {
            vertices: Vec::new(),
            triangles: Vec::new(),
        };
        for (origin, spec) in &lc.elements {
            let part = match spec {
                GeometrySpec::Cylinder { radius, length } => {
                    bumpy_cylinder(*radius, *length, 24, 6, &mut r)
                }
                GeometrySpec::Box { size } => {
                    let mut b = TriMesh::cuboid(*size);
                    for v in &mut b.vertices {
                        v.coords *= 0.95 + 0.1 * r.random::<f64>();
                    }
                    b
                }
                other => panic!("{name}: unexpected {other:?}"),
            };
            let base = all.vertices.len() as u32;
            all.vertices
                .extend(part.vertices.iter().map(|v| origin * v));
            all.triangles
                .extend(part.triangles.iter().map(|t| t.map(|i| i + base)));
        }
        let file = format!("{name}.obj");
        std::fs::write(dir.join(&file), all.to_obj("test link")).unwrap();
        // the link's collision elements become the one mesh
        let open = format!("<link name=\"{name}\">");
        let start = text.find(&open).unwrap() + open.len();
        let end = start + text[start..].find("</link>").unwrap();
        text.replace_range(
            start..end,
            &format!("<collision><geometry><mesh filename=\"{file}\"/></geometry></collision>"),
        );
    }
    let path = dir.join("mesh_robot.urdf");
    std::fs::write(&path, &text).unwrap();
    UrdfRobot::from_file(&path, &PackageMap::default(), &ChainSpec::default()).unwrap()
}

#[test]
fn fitted_primitives_hold_every_triangle_of_each_link() {
    let dir = tempdir("fit");
    let robot = mesh_robot(&dir);
    for lc in &robot.collision {
        let mesh = link_mesh(&lc.elements).unwrap().expect("a mesh");
        let prims = fitted_primitives(&lc.elements).unwrap();
        assert!(!prims.is_empty());
        assert!(
            primitives_cover(&prims, &mesh, 1e-9),
            "link {}: {prims:?} excursion {}",
            lc.link,
            primitives_excursion(&prims, &mesh)
        );
        assert!(primitives_excursion(&prims, &mesh) <= 1e-9);
    }
}

#[test]
fn primitives_never_say_free_where_the_exact_meshes_touch() {
    let dir = tempdir("cross");
    let robot = mesh_robot(&dir);
    let ours = world(&robot, MeshMode::Primitives);
    let mut exact = world(&robot, MeshMode::Exact);
    // the same checked pairs in both: those our matrix checks
    exact.set_acm(ours.acm().clone());
    let report = cross_check(&exact, &ours, [-0.35, 0.45, 0.2], 5_200, &mut rng(77));
    eprintln!(
        "{} configurations ({} bisected to contact): exact touching {}, false free {}, \
         conservative {} ({:.1} %)",
        report.configurations,
        report.bisected,
        report.exact_touching,
        report.false_free.len(),
        report.conservative,
        100.0 * report.conservative as f64 / report.configurations as f64
    );
    assert!(report.configurations >= 5_000);
    assert!(report.bisected >= 1_000);
    assert!(
        report.exact_touching >= 1_000,
        "the check must meet contacts"
    );
    assert!(
        report.false_free.is_empty(),
        "free on primitives, touching on meshes: {:?}",
        &report.false_free[..report.false_free.len().min(5)]
    );
}

#[test]
fn given_primitives_are_measured_and_grown_to_cover_the_meshes() {
    let dir = tempdir("grow");
    let mut meshes = mesh_robot(&dir);
    // our Nova2's primitives, which the bumps (up to a fifth of each radius) stick out of
    let given = common::nova2();
    let report = substitute_primitives(&mut meshes.clone(), &given, false).unwrap();
    assert_eq!(report.len(), given.collision.len());
    assert!(
        report.iter().all(|r| r.excursion_m > 1e-3 && !r.grown),
        "{report:?}"
    );
    let grown = substitute_primitives(&mut meshes, &given, true).unwrap();
    assert!(grown.iter().all(|r| r.grown));
    let originals = mesh_robot(&dir);
    for (lc, orig) in meshes.collision.iter().zip(&originals.collision) {
        let mesh = link_mesh(&orig.elements).unwrap().unwrap();
        assert!(primitives_cover(&lc.elements, &mesh, 1e-9));
    }
}

#[test]
fn the_matrix_exempts_a_never_touching_pair_only_when_proven() {
    // Nova2's wrist pairs that the sample never sees near each other are proven apart
    let nova = common::nova2();
    let w = world(&nova, MeshMode::ConvexHull);
    let id = |n: &str| w.bodies().iter().position(|b| b.name == n).unwrap();
    use sharedgrasp::AcmReason;
    assert_eq!(
        w.acm().reason(id("Link4"), id("gripper_palm")),
        Some(AcmReason::Never)
    );
    // A pair that touches only in a sliver of joint space: with a sample far too small to meet
    // it and no clearance margin, the sample alone would call it never touching; the proof
    // finds the contact and keeps the pair checked.
    let (table, post) = scene();
    let gripper = Gripper::new(GripperPreset::Wrs.params(), Iso::identity()).unwrap();
    let thin = AcmOptions {
        samples: 3,
        clearance: 0.0,
        cache: false,
        ..Default::default()
    };
    let w = CollisionWorld::new(
        &nova,
        MeshMode::ConvexHull,
        Some(gripper),
        Some(&table),
        vec![post],
        None,
        |w| AllowedCollisions::sample(w, &thin),
    )
    .unwrap();
    let (a, b) = (id("Link2"), id("gripper_palm"));
    assert_eq!(w.acm().reason(a, b), None, "Link2 and the gripper can meet");
    for (x, y) in [("base_link", "Link3"), ("Link1", "gripper_palm")] {
        assert_ne!(
            w.acm().reason(id(x), id(y)),
            Some(AcmReason::Never),
            "{x}-{y}"
        );
    }
}

fn tempdir(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!(
        "sharedgrasp-enclosure-{tag}-{}",
        std::process::id()
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn a_scenario_checks_a_mesh_urdf_on_given_primitives_grown_to_cover_it() {
    use sharedgrasp::LoadedScenario;
    let dir = tempdir("scenario");
    mesh_robot(&dir);
    let nova = common::repo().join("assets/robots/nova2/nova2.urdf");
    let text = |grow: bool| {
        format!(
            "(robot: (urdf: \"mesh_robot.urdf\", collision_urdf: {nova:?}, grow_primitives: {grow}))"
        )
    };
    let meshes = mesh_robot(&dir);
    for grow in [true, false] {
        let l = LoadedScenario::parse(&text(grow), &dir.join("s.ron")).unwrap();
        let robot = sharedgrasp::Setup::build(&l, &PackageMap::default())
            .unwrap()
            .robot;
        for (lc, m) in robot.collision.iter().zip(&meshes.collision) {
            assert!(
                lc.elements
                    .iter()
                    .all(|(_, s)| !matches!(s, GeometrySpec::Mesh { .. }))
            );
            let mesh = link_mesh(&m.elements).unwrap().unwrap();
            // grown, they hold the bumps; as given, they do not
            assert_eq!(primitives_cover(&lc.elements, &mesh, 1e-9), grow);
        }
    }
}
