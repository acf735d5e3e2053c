//! The robot as spheres (the model of a vectorised check) on the quickstart scene: never "free"
//! where the exact check finds a contact, and how often it is conservative.

mod common;

use rand::Rng;
use sharedgrasp::{CollisionQuery, RobotSpheres};

#[test]
fn spheres_never_call_a_contact_free_and_say_how_often_they_are_cautious() {
    let setup = common::quickstart();
    let world = &setup.world;
    let jaw_max = setup.gripper.params.jaw_max;
    let poses = setup.draw("test-spheres", 50).expect("poses");
    for excess in [0.005, 0.01] {
        let spheres = RobotSpheres::new(world, excess);
        let counts: Vec<String> = spheres
            .bodies()
            .iter()
            .map(|b| format!("{} {}", world.body_name(b.body), b.spheres.len()))
            .collect();
        let total: usize = spheres.bodies().iter().map(|b| b.spheres.len()).sum();
        let mut rng = common::rng(7);
        let (mut free, mut cautious, mut contacts) = (0usize, 0usize, 0usize);
        let mut pairs = std::collections::BTreeMap::new();
        for k in 0..1500 {
            let q = common::random_q(&world.chain, &mut rng);
            let jaw = rng.random_range(0.0..=jaw_max);
            let query = CollisionQuery {
                object: Some(poses[k % poses.len()].1),
                ..CollisionQuery::robot(&q, jaw)
            };
            let exact = world.check(&query);
            let rough = spheres.check(world, &query);
            match (exact, rough) {
                (Some(hit), None) => panic!(
                    "spheres at excess {excess} call {q:?} (jaw {jaw}) free; exact: {} - {}",
                    world.body_name(hit.a),
                    world.body_name(hit.b)
                ),
                (Some(_), Some(_)) => contacts += 1,
                (None, Some(h)) => {
                    cautious += 1;
                    *pairs
                        .entry(format!(
                            "{} - {}",
                            world.body_name(h.a),
                            world.body_name(h.b)
                        ))
                        .or_insert(0usize) += 1;
                }
                (None, None) => free += 1,
            }
        }
        let rate = cautious as f64 / (free + cautious).max(1) as f64;
        eprintln!(
            "excess {excess}: {total} spheres ({}); of 1500 configurations {contacts} in contact, \
             {free} free on both, {cautious} free only on the exact shapes ({:.1} % conservative)",
            counts.join(", "),
            100.0 * rate
        );
        eprintln!("cautious pairs: {pairs:?}");
        assert!(free > 0, "some configurations are free");
        if excess == 0.005 {
            // the bound, at a count the lanes can afford
            assert!(rate <= 0.03, "{:.1} % conservative", 100.0 * rate);
            assert!(total < 150, "{total} spheres");
        }
    }
}

#[test]
fn every_robot_shape_lies_in_its_bodys_spheres() {
    use sharedgrasp::{nalgebra, parry3d};
    let setup = common::quickstart();
    let world = &setup.world;
    let mut rng = common::rng(11);
    for excess in [0.005, 0.01] {
        let spheres = RobotSpheres::new(world, excess);
        for (body, local, shape) in world.robot_shapes() {
            let b = (spheres.bodies().iter())
                .find(|b| b.body == body)
                .expect("every robot body has spheres");
            let support = shape.as_support_map().expect("robot shapes are convex");
            let bb = shape.compute_local_aabb();
            let mut points = Vec::new();
            // the farthest points along many directions (the surface, its rims and corners),
            // and points inside
            while points.len() < 6000 {
                let d = parry3d::math::Vector::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                );
                if points.len() % 2 == 0 {
                    points.push(support.local_support_point(d.normalize()));
                } else {
                    let p = bb.center() + d * bb.half_extents();
                    if shape.contains_local_point(p) {
                        points.push(p);
                    }
                }
            }
            for p in points {
                let p = nalgebra::Point3::new(p.x as f64, p.y as f64, p.z as f64);
                let at = (local * p).coords;
                assert!(
                    b.spheres.iter().any(|s| s.holds(&at)) && b.bound.holds(&at),
                    "excess {excess}: {at:?} of {} is outside its spheres",
                    world.body_name(body)
                );
            }
        }
    }
}

#[test]
fn eight_lanes_answer_as_the_scalar_path_and_the_spheres_in_lanes_and_never_call_a_contact_free() {
    let setup = common::quickstart();
    let world = &setup.world;
    let jaw_max = setup.gripper.params.jaw_max;
    let poses = setup.draw("test-spheres", 50).expect("poses");
    let lanes = world.sphere_lanes();
    let mut rng = common::rng(9);
    let (mut free, mut cautious, mut agree) = (0usize, 0usize, 0usize);
    for k in 0..400 {
        // one setting per batch (the lanes share the jaw, the object and the margin)
        let jaw = rng.random_range(0.0..=jaw_max);
        let template = CollisionQuery {
            object: Some(poses[k % poses.len()].1),
            grasp_clear: k % 3 == 0,
            margin: if k % 4 == 0 { 0.003 } else { 0.0 },
            ..CollisionQuery::robot(&[], jaw)
        };
        let scene = lanes.scene(world, &template).expect("no held object");
        let n = 1 + k % sharedgrasp::LANES;
        let qs: Vec<Vec<f64>> = (0..n)
            .map(|_| common::random_q(&world.chain, &mut rng))
            .collect();
        let refs: Vec<&[f64]> = qs.iter().map(|q| q.as_slice()).collect();
        let bits = scene.may_touch8(&refs);
        assert_eq!(
            u16::from(bits) >> n,
            0,
            "lanes past the configurations stay clear"
        );
        for (i, q) in qs.iter().enumerate() {
            let lane = bits >> i & 1 != 0;
            assert_eq!(
                lane,
                scene.may_touch_scalar(q),
                "lane {i} of {n} vs the scalar path at {q:?}"
            );
            assert_eq!(
                lane,
                scene.may_touch(q),
                "lane {i} of {n} vs the spheres in lanes at {q:?}"
            );
            agree += 1;
            let exact = world.check(&CollisionQuery { q, ..template });
            assert!(
                lane || exact.is_none(),
                "the lanes call {q:?} free; exact: {exact:?}"
            );
            if exact.is_none() {
                free += 1;
                cautious += lane as usize;
            }
        }
    }
    let rate = cautious as f64 / free as f64;
    eprintln!(
        "{agree} configurations, lanes = scalar = spheres in lanes on all; {free} free, {cautious} cautious ({:.1} %)",
        100.0 * rate
    );
    assert!(free > 100 && rate <= 0.05, "{cautious} of {free}");
    // a held object is not modelled: the lanes decline
    let held = CollisionQuery {
        held: Some(sharedgrasp::Iso::identity()),
        ..CollisionQuery::robot(&[], 0.05)
    };
    assert!(lanes.scene(world, &held).is_none());
}
