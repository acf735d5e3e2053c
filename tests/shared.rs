//! The analytic shared-grasp search (method A) in the ECS against direct IK and collision calls.

mod common;

use common::repo;
use rand::Rng;
use sharedgrasp::{CollisionQuery, Iso, LoadedScenario, Method, Scratch, Setup, iso_from_xyz_rpy};

fn scenario() -> LoadedScenario {
    LoadedScenario::load(&repo().join("scenarios/bottle_57.ron")).unwrap()
}

/// Feasibility of one grasp at one object pose, computed without the ECS: the gripper screen,
/// then the IK solutions nearest the seed first, each checked for collision.
fn feasible_direct(l: &LoadedScenario, pose: &Iso) -> Vec<bool> {
    let setup = Setup::build(l, &Default::default()).unwrap();
    let (gripper, grasps) = (&setup.gripper, setup.grasps().unwrap());
    let (solver, seed, world) = (&setup.solver, &setup.seed_config, &setup.world);
    let flange_from_tcp = gripper.tcp_in_flange().inverse();
    let mut s = Scratch::default();
    grasps
        .grasps
        .iter()
        .map(|g| {
            let tcp = pose * g.pose;
            if world
                .check_gripper_at(&tcp, g.width, Some(pose), 0.0)
                .is_some()
            {
                return false;
            }
            solver
                .solve(&setup.robot.chain, &(tcp * flange_from_tcp), seed)
                .iter()
                .any(|q| {
                    world
                        .check_with(
                            &CollisionQuery {
                                object: Some(*pose),
                                ..CollisionQuery::robot(q, g.width)
                            },
                            &mut s,
                        )
                        .is_none()
                })
        })
        .collect()
}

fn random_pose(rng: &mut rand_chacha::ChaCha8Rng) -> Iso {
    iso_from_xyz_rpy(
        [
            rng.random_range(-0.45..0.45),
            rng.random_range(0.1..0.6),
            0.0,
        ],
        [0.0, 0.0, rng.random_range(0.0..std::f64::consts::TAU)],
    )
}

#[test]
fn ecs_labels_agree_with_direct_calls_and_a_picks_a_shared_grasp() {
    let l = scenario();
    let mut search = Setup::build(&l, &Default::default())
        .unwrap()
        .shared_search()
        .unwrap();
    let mut rng = common::rng(31);
    let mut any_shared = 0;
    for k in 0..6 {
        let (a, b) = (random_pose(&mut rng), random_pose(&mut rng));
        let ans = search.query(&a, &b, Method::A, k).unwrap();
        let (da, db) = (feasible_direct(&l, &a), feasible_direct(&l, &b));
        let ids = |v: &[bool]| {
            (0..v.len())
                .filter(|&i| v[i])
                .map(|i| i as u32)
                .collect::<Vec<_>>()
        };
        assert_eq!(ans.feasible_init, ids(&da));
        assert_eq!(ans.feasible_goal, ids(&db));
        let both: Vec<u32> = ids(&da).into_iter().filter(|i| db[*i as usize]).collect();
        assert_eq!(ans.shared, both);
        assert_eq!(ans.configs.len(), ans.shared.len());
        if ans.shared.is_empty() {
            assert_eq!(ans.selected, None);
        } else {
            // method A: 100 % success by construction
            assert!(ans.selected_shared && ans.shared.contains(&ans.selected.unwrap()));
            any_shared += 1;
        }
        // the configurations reach the grasp at each pose
        let setup = Setup::build(&l, &Default::default()).unwrap();
        let (robot, gripper) = (&setup.robot, &setup.gripper);
        let grasps = setup.grasps().unwrap();
        for (g, (qi, qg)) in &ans.configs {
            let want = a * grasps.grasps[*g as usize].pose;
            let got = robot.chain.tip_pose(qi) * gripper.tcp_in_flange();
            let (dp, dr) = sharedgrasp::pose_error(&want, &got);
            assert!(dp < 1e-6 && dr < 1e-6);
            let want = b * grasps.grasps[*g as usize].pose;
            let got = robot.chain.tip_pose(qg) * gripper.tcp_in_flange();
            assert!(sharedgrasp::pose_error(&want, &got).0 < 1e-6);
        }
    }
    assert!(
        any_shared >= 3,
        "the test exercises shared sets ({any_shared})"
    );
}

#[test]
fn method_r_picks_any_candidate_and_reports_whether_it_was_shared() {
    let l = scenario();
    let mut search = Setup::build(&l, &Default::default())
        .unwrap()
        .shared_search()
        .unwrap();
    let mut rng = common::rng(32);
    let mut hits = 0;
    for k in 0..20 {
        let (a, b) = (random_pose(&mut rng), random_pose(&mut rng));
        let ans = search.query(&a, &b, Method::R, k).unwrap();
        let g = ans.selected.expect("R always picks");
        assert!(g < 57);
        assert_eq!(ans.selected_shared, ans.shared.contains(&g));
        hits += ans.selected_shared as usize;
    }
    assert!(hits < 20, "R is not always right");
}

#[test]
fn one_and_two_threads_give_identical_answers() {
    let l = scenario();
    let run = |t: usize| {
        common::on_threads(t, || {
            let mut search = Setup::build(&l, &Default::default())
                .unwrap()
                .shared_search()
                .unwrap();
            let mut rng = common::rng(33);
            (0..4)
                .map(|k| {
                    let (a, b) = (random_pose(&mut rng), random_pose(&mut rng));
                    let mut ans = search.query(&a, &b, Method::A, k).unwrap();
                    ans.time_ms = 0.0;
                    ans
                })
                .collect::<Vec<_>>()
        })
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn a_grasp_whose_gripper_meets_the_object_is_never_feasible() {
    use sharedgrasp::Grasp;
    let l = scenario();
    let setup = Setup::build(&l, &Default::default()).unwrap();
    let mut grasps = setup.grasps().unwrap().clone();
    // a top-down grasp with the palm sunk into the bottle's body
    grasps.grasps.push(Grasp {
        pose: iso_from_xyz_rpy([0.0, 0.0, 0.05], [std::f64::consts::PI, 0.0, 0.0]),
        width: 0.08,
    });
    let bad = (grasps.len() - 1) as u32;
    let mut search = setup.shared_search_with(&grasps);
    let mut plain = setup.shared_search().unwrap();
    let mut rng = common::rng(34);
    for k in 0..4 {
        let (a, b) = (random_pose(&mut rng), random_pose(&mut rng));
        let with = search.query(&a, &b, Method::A, k).unwrap();
        let without = plain.query(&a, &b, Method::A, k).unwrap();
        assert!(!with.feasible_init.contains(&bad) && !with.feasible_goal.contains(&bad));
        assert_eq!(with.feasible_init, without.feasible_init);
        assert_eq!(with.shared, without.shared);
    }
}
