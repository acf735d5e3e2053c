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

/// Every pair of placed shapes that the world does not exempt, tested without early outs.
fn brute_force(world: &CollisionWorld, q: &CollisionQuery) -> Vec<(usize, usize)> {
    let placed = world.placed_elements(q);
    let mut hits = Vec::new();
    for (i, (a, pa, sa)) in placed.iter().enumerate() {
        for (b, pb, sb) in &placed[i + 1..] {
            if world.allowed(*a, *b) {
                continue;
            }
            let touching = if q.margin > 0.0 {
                parry3d_distance(pa, sa, pb, sb) < q.margin
            } else {
                sharedgrasp::parry3d::query::intersection_test(pa, &*sa.0, pb, &*sb.0)
                    .unwrap()
                    .intersecting
            };
            if touching {
                hits.push((*a.min(b), *a.max(b)));
            }
        }
    }
    hits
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
        let slow = brute_force(&world, &query);
        match fast {
            None => {
                assert!(
                    slow.is_empty(),
                    "query says free, brute force finds {slow:?} at {q:?}"
                );
                free += 1;
            }
            Some(h) => {
                let pair = (h.a.min(h.b), h.a.max(h.b));
                assert!(slow.contains(&pair), "reported {pair:?} not among {slow:?}");
                hit += 1;
            }
        }
    }
    // both outcomes are exercised
    assert!(free > 300 && hit > 300, "free {free}, hit {hit}");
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
        let slow: Vec<_> = brute_force(&world, &query)
            .into_iter()
            .filter(|(a, b)| {
                let ga = gripper_bodies.contains(a);
                let gb = gripper_bodies.contains(b);
                (ga || gb) && !(ga && gb) && {
                    let other = if ga { *b } else { *a };
                    !world.bodies()[other].name.starts_with("Link")
                        && world.bodies()[other].name != "base_link"
                }
            })
            .collect();
        assert_eq!(
            screen.is_none(),
            slow.is_empty(),
            "screen {screen:?} vs {slow:?}"
        );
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
