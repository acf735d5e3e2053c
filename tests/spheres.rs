//! The robot as spheres (the model of a vectorised check) on the quickstart scene: never "free"
//! where the exact check finds a contact, and how often it is conservative.

mod common;

use rand::Rng;
use sharedgrasp::{CollisionQuery, LoadedScenario, RobotSpheres, Setup};

#[test]
fn spheres_never_call_a_contact_free_and_say_how_often_they_are_cautious() {
    let loaded =
        LoadedScenario::load(&common::repo().join("scenarios/quickstart.ron")).expect("loads");
    let setup = Setup::build(&loaded, &Default::default()).expect("builds");
    let world = &setup.world;
    let jaw_max = setup.gripper.params.jaw_max;
    let poses = setup.draw("test-spheres", 50).expect("poses");
    for excess in [0.005, 0.02] {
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
    }
}
