//! The collision query against a brute-force check of every shape pair.

mod common;

use common::{nova2, random_q, repo, rng};
use rand::Rng;
use sharedgrasp::{
    AcmOptions, AllowedCollisions, CollisionQuery, CollisionWorld, Gripper, GripperPreset, Iso,
    MeshMode, Obstacle, ObstacleShape, Table, cylinder_z, iso_from_xyz_rpy,
};

fn world_with_object() -> CollisionWorld {
    let robot = nova2();
    let gripper = Gripper::new(GripperPreset::Wrs.params(), Iso::identity()).unwrap();
    let obstacles = vec![
        Obstacle {
            name: "post".into(),
            pose: iso_from_xyz_rpy([-0.35, 0.45, 0.2], [0.0; 3]),
            shape: ObstacleShape::Cylinder {
                radius: 0.04,
                length: 0.4,
            }
            .build(&repo())
            .unwrap(),
        },
        Obstacle {
            name: "shelf".into(),
            pose: iso_from_xyz_rpy([0.3, 0.35, 0.45], [0.0, 0.0, 0.3]),
            shape: ObstacleShape::Box {
                size: [0.3, 0.2, 0.02],
            }
            .build(&repo())
            .unwrap(),
        },
    ];
    // a bottle-sized cylinder standing on its base, frame at the bottom centre
    let mut bottle = cylinder_z(0.0375, 0.168);
    bottle.local = Iso::translation(0.0, 0.0, 0.084) * bottle.local;
    CollisionWorld::new(
        &robot,
        MeshMode::ConvexHull,
        Some(gripper),
        Some(&Table::default()),
        obstacles,
        Some(bottle),
        |w| sharedgrasp::cached_or_sampled_acm(w, &AcmOptions::default()),
    )
    .unwrap()
}

/// Every pair of placed shapes of bodies that the world does not exempt and `keep` keeps,
/// tested without early outs: the pairs parry calls touching, each, when `measure`, with the gap
/// [`separating_gap`] finds between them (minus infinity where it does not apply: a margin, a
/// shape that is not convex, or not `measure`).
fn brute_force(
    world: &CollisionWorld,
    q: &CollisionQuery,
    measure: bool,
    keep: impl Fn(usize, usize) -> bool,
) -> Vec<((usize, usize), f64)> {
    let placed = world.placed_elements(q);
    let mut hits = Vec::new();
    for (i, (a, pa, sa)) in placed.iter().enumerate() {
        for (b, pb, sb) in &placed[i + 1..] {
            if world.allowed(*a, *b) || !keep(*a, *b) {
                continue;
            }
            let hit = if q.margin > 0.0 {
                // by the best support planes (parry's distance can overstate, by at most a
                // millimetre in what we have seen: pairs it puts a centimetre past the margin
                // are not searched), within what the search resolves
                let parry = parry3d_distance(pa, sa, pb, sb);
                let sweep = if parry < q.margin + 0.01 {
                    separating_gap(pa, sa, pb, sb)
                } else {
                    f64::INFINITY
                };
                let touching = if sweep == f64::NEG_INFINITY {
                    parry < q.margin
                } else {
                    sweep < q.margin + 1e-5
                };
                // how far short of the margin the pair lies
                touching.then_some(sweep - q.margin)
            } else {
                let touching =
                    sharedgrasp::parry3d::query::intersection_test(pa, &*sa.0, pb, &*sb.0)
                        .unwrap()
                        .intersecting;
                touching.then(|| {
                    if measure {
                        separating_gap(pa, sa, pb, sb)
                    } else {
                        f64::NEG_INFINITY
                    }
                })
            };
            if let Some(gap) = hit {
                hits.push(((*a.min(b), *a.max(b)), gap));
            }
        }
    }
    hits
}

/// A lower bound of the distance between two convex shapes, found without GJK: the largest gap
/// between their support planes over many directions (a grid over the sphere, then a local
/// search round the best), any of which bounds the distance below. Minus infinity for a shape
/// that is not convex.
fn separating_gap(
    pa: &sharedgrasp::parry3d::math::Pose,
    sa: &sharedgrasp::parry3d::shape::SharedShape,
    pb: &sharedgrasp::parry3d::math::Pose,
    sb: &sharedgrasp::parry3d::shape::SharedShape,
) -> f64 {
    use sharedgrasp::nalgebra::Vector3;
    use sharedgrasp::parry3d::math::Vector;
    let (Some(a), Some(b)) = (sa.as_support_map(), sb.as_support_map()) else {
        return f64::NEG_INFINITY;
    };
    let gap = |n: &Vector3<f64>| {
        let n = n.normalize();
        let m = Vector::new(n.x as f32, n.y as f32, n.z as f32);
        let low = a.support_point(pa, -m);
        let high = b.support_point(pb, m);
        let d = low - high;
        // either side: the pair may lie either way along n
        let along = (d.x as f64) * n.x + (d.y as f64) * n.y + (d.z as f64) * n.z;
        let back = {
            let low = b.support_point(pb, -m);
            let high = a.support_point(pa, m);
            let d = low - high;
            (d.x as f64) * n.x + (d.y as f64) * n.y + (d.z as f64) * n.z
        };
        along.max(back)
    };
    let count = 4_000;
    let mut best = (f64::NEG_INFINITY, Vector3::x());
    for i in 0..count {
        let z = 1.0 - (2 * i + 1) as f64 / count as f64;
        let t = i as f64 * 2.399_963_229_728_653;
        let r = (1.0 - z * z).sqrt();
        let n = Vector3::new(r * t.cos(), r * t.sin(), z);
        let g = gap(&n);
        if g > best.0 {
            best = (g, n);
        }
    }
    // a pattern search round the best direction, the step halved when no neighbour improves
    let mut step = 0.05;
    while step > 1e-7 {
        let (g, n) = best;
        let (u, v) = {
            let u = n.cross(&Vector3::x());
            let u = if u.norm() < 0.5 {
                n.cross(&Vector3::y())
            } else {
                u
            }
            .normalize();
            (u, n.cross(&u))
        };
        let better = [u, -u, v, -v, u + v, u - v, v - u, -u - v]
            .iter()
            .map(|d| (n + d * step).normalize())
            .map(|m| (gap(&m), m))
            .filter(|c| c.0 > g)
            .max_by(|x, y| x.0.total_cmp(&y.0));
        match better {
            Some(c) => best = c,
            None => step /= 2.0,
        }
    }
    best.0
}

fn parry3d_distance(
    pa: &sharedgrasp::parry3d::math::Pose,
    sa: &sharedgrasp::parry3d::shape::SharedShape,
    pb: &sharedgrasp::parry3d::math::Pose,
    sb: &sharedgrasp::parry3d::shape::SharedShape,
) -> f64 {
    sharedgrasp::parry3d::query::distance(pa, &*sa.0, pb, &*sb.0)
        .unwrap()
        .distance as f64
}

#[test]
fn query_agrees_with_brute_force() {
    let world = world_with_object();
    let mut rng = rng(11);
    let (mut free, mut hit) = (0, 0);
    for k in 0..3_000 {
        let q = random_q(&world.chain, &mut rng);
        let object = (k % 2 == 0).then(|| {
            iso_from_xyz_rpy(
                [
                    rng.random_range(-0.45..0.45),
                    rng.random_range(0.1..0.6),
                    0.0,
                ],
                [0.0, 0.0, rng.random_range(0.0..std::f64::consts::TAU)],
            )
        });
        // sometimes hold the object between the fingers instead
        let held = (k % 3 == 0)
            .then(|| iso_from_xyz_rpy([0.0, 0.0, -0.02], [std::f64::consts::FRAC_PI_2, 0.0, 0.0]));
        let margin = if k % 5 == 0 { 0.01 } else { 0.0 };
        let query = CollisionQuery {
            q: &q,
            jaw: rng.random_range(0.0..0.104),
            object,
            held,
            margin,
            grasp_clear: false,
        };
        let fast = world.check(&query);
        let slow = brute_force(&world, &query, fast.is_none(), |_, _| true);
        match fast {
            None => {
                // free only where parry finds no contact, or where the shapes are apart by
                // support planes this search finds without the world's proof (by the margin,
                // within what the search resolves, where there is one)
                let tol = if margin > 0.0 { -1e-5 } else { 1e-6 };
                assert!(
                    slow.iter().all(|(_, gap)| *gap > tol),
                    "query says free, brute force finds {slow:?} at {q:?}"
                );
                free += 1;
            }
            Some(h) => {
                let pair = (h.a.min(h.b), h.a.max(h.b));
                assert!(
                    slow.iter().any(|(p, _)| *p == pair),
                    "reported {pair:?} not among {slow:?}"
                );
                hit += 1;
            }
        }
    }
    // both outcomes are exercised
    assert!(free > 300 && hit > 300, "free {free}, hit {hit}");
}

/// parry's intersection test calls some pairs of convex shapes touching that are millimetres
/// apart (its GJK stalls, see `CollisionWorld`'s `touches`); the check frees them only with a
/// proof. Over random configurations of the robot: every pair parry calls touching in a
/// configuration the check calls free is apart by a gap the brute-force search of support planes
/// finds on its own, and such pairs occur (the rule is exercised).
#[test]
fn contacts_parry_stalls_on_are_freed_only_where_the_shapes_are_apart() {
    use sharedgrasp::parry3d::bounding_volume::BoundingVolume;
    let world = world_with_object();
    let mut rng = rng(23);
    let (mut freed, mut free) = (0, 0);
    let mut gaps = Vec::new();
    for _ in 0..60_000 {
        let q = random_q(&world.chain, &mut rng);
        let query = CollisionQuery::robot(&q, rng.random_range(0.0..0.104));
        if world.check(&query).is_some() {
            continue;
        }
        free += 1;
        let placed = world.placed_elements(&query);
        for (i, (a, pa, sa)) in placed.iter().enumerate() {
            for (b, pb, sb) in &placed[i + 1..] {
                let boxes = (sa.compute_aabb(pa), sb.compute_aabb(pb));
                if world.allowed(*a, *b) || !boxes.0.intersects(&boxes.1) {
                    continue;
                }
                let raw = sharedgrasp::parry3d::query::intersection_test(pa, &*sa.0, pb, &*sb.0)
                    .unwrap()
                    .intersecting;
                if raw {
                    let gap = separating_gap(pa, sa, pb, sb);
                    assert!(
                        gap > 1e-6,
                        "{} - {} freed at {q:?}, gap {gap}",
                        world.body_name(*a),
                        world.body_name(*b)
                    );
                    freed += 1;
                    gaps.push(gap);
                }
            }
        }
    }
    gaps.sort_by(f64::total_cmp);
    eprintln!(
        "{free} free configurations, {freed} pairs in them parry calls touching; gaps {:?} m",
        gaps
    );
    assert!(freed >= 3, "{freed} pairs freed");
}

#[test]
fn gripper_screen_agrees_with_the_full_check_on_the_gripper() {
    let world = world_with_object();
    let mut rng = rng(12);
    let gripper_bodies: Vec<usize> = world
        .bodies()
        .iter()
        .enumerate()
        .filter(|(_, b)| b.name.starts_with("gripper_"))
        .map(|(i, _)| i)
        .collect();
    for _ in 0..2_000 {
        let q = random_q(&world.chain, &mut rng);
        let object = iso_from_xyz_rpy(
            [
                rng.random_range(-0.45..0.45),
                rng.random_range(0.1..0.6),
                0.0,
            ],
            [0.0; 3],
        );
        let query = CollisionQuery {
            object: Some(object),
            ..CollisionQuery::robot(&q, 0.05)
        };
        let screen = world.check_gripper_at(&world.tcp_pose(&q), 0.05, Some(&object), 0.0);
        // brute force restricted to gripper parts against the scene and the object
        let slow = brute_force(&world, &query, screen.is_none(), |a, b| {
            let ga = gripper_bodies.contains(&a);
            let gb = gripper_bodies.contains(&b);
            (ga || gb) && !(ga && gb) && {
                let other = if ga { b } else { a };
                !world.bodies()[other].name.starts_with("Link")
                    && world.bodies()[other].name != "base_link"
            }
        });
        // free where parry finds no contact, or where the shapes are apart (see
        // `query_agrees_with_brute_force`)
        let apart = slow.iter().all(|(_, gap)| *gap > 1e-6);
        match screen {
            None => assert!(apart, "screen free vs {slow:?}"),
            Some(_) => assert!(!slow.is_empty(), "screen {screen:?} vs none"),
        }
    }
}

#[test]
fn acm_exempts_adjacent_links_and_checks_the_rest() {
    let world = world_with_object();
    let idx = |n: &str| world.bodies().iter().position(|b| b.name == n).unwrap();
    use sharedgrasp::AcmReason;
    assert_eq!(
        world.acm().reason(idx("Link1"), idx("Link2")),
        Some(AcmReason::Adjacent)
    );
    assert_eq!(
        world.acm().reason(idx("Link6"), idx("gripper_palm")),
        Some(AcmReason::Adjacent)
    );
    // the gripper can swing into the upper arm and the base
    assert_eq!(world.acm().reason(idx("Link2"), idx("gripper_palm")), None);
    assert_eq!(
        world
            .acm()
            .reason(idx("base_link"), idx("gripper_finger_left")),
        None
    );
    // the base stands on the table; nothing else may touch it
    assert!(world.allowed(idx("base_link"), idx("table")));
    assert!(!world.allowed(idx("Link3"), idx("table")));
}

#[test]
fn acm_is_deterministic_and_the_cache_returns_what_sampling_gives() {
    let a = world_with_object();
    let fresh = AllowedCollisions::sample(&a, &AcmOptions::default());
    assert_eq!(a.acm(), &fresh);
    let dir = std::env::temp_dir().join(format!("sg-acm-{}", std::process::id()));
    // SAFETY of the test: no other test in this binary reads SHAREDGRASP_CACHE concurrently in a
    // way that matters; both paths give identical matrices anyway.
    unsafe { std::env::set_var("SHAREDGRASP_CACHE", &dir) };
    let first = sharedgrasp::cached_or_sampled_acm(&a, &AcmOptions::default());
    assert!(
        std::fs::read_dir(&dir).unwrap().count() == 1,
        "the matrix was cached"
    );
    let second = sharedgrasp::cached_or_sampled_acm(&a, &AcmOptions::default());
    assert_eq!(first, fresh);
    assert_eq!(second, fresh);
}
