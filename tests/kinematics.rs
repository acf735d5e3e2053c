//! FK and IK of our Nova2: closed form against numeric, FK(IK(p)) = p, limits.

mod common;

use common::{nova2, random_q, rng};

/// Whether two configurations agree joint by joint within `tol`, up to whole turns.
fn same_up_to_turns(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.iter().zip(b).all(|(x, y)| {
        let d = (x - y).rem_euclid(std::f64::consts::TAU);
        d.min(std::f64::consts::TAU - d) < tol
    })
}
use sharedgrasp::{IkKind, IkSolver, NumericOptions, pose_error};

#[test]
fn nova2_is_detected_as_ur_family() {
    let r = nova2();
    let s = IkSolver::new(&r.chain, IkKind::Auto, NumericOptions::default()).unwrap();
    assert_eq!(s.name(), "analytic");
    let IkSolver::Analytic(g) = &s else {
        unreachable!()
    };
    let l = g.lengths();
    // d1, a2, a3, d4, d5, d6 of the published table (signs depend on the frame choice)
    let want = [0.2234, 0.280, 0.22501, 0.1175, 0.120, 0.088004];
    for (a, b) in l.iter().zip(want) {
        assert!((a.abs() - b).abs() < 1e-4, "lengths {l:?}");
    }
}

#[test]
fn fk_of_ik_is_the_target_for_every_solution() {
    let r = nova2();
    let chain = &r.chain;
    let s = IkSolver::new(chain, IkKind::Analytic, NumericOptions::default()).unwrap();
    let mut rng = rng(1);
    let mut total = 0;
    let mut found_original = 0;
    for _ in 0..10_000 {
        let q = random_q(chain, &mut rng);
        let p = chain.tip_pose(&q);
        let seed = random_q(chain, &mut rng);
        let sols = s.solve(chain, &p, &seed);
        assert!(
            !sols.is_empty(),
            "a reachable pose has a solution: q = {q:?}"
        );
        assert!(sols.len() <= 8);
        let mut prev = -1.0;
        for sol in &sols {
            assert!(chain.within_limits(sol), "{sol:?} outside the limits");
            let (dp, dr) = pose_error(&chain.tip_pose(sol), &p);
            assert!(
                dp < 1e-9 && dr < 1e-9,
                "FK(IK(p)) off by {dp:e} m, {dr:e} rad"
            );
            let d: f64 = sol.iter().zip(&seed).map(|(a, b)| (a - b).powi(2)).sum();
            assert!(d >= prev, "solutions sorted by distance to the seed");
            prev = d;
        }
        total += sols.len();
        // the configuration that made the pose is among the solutions, up to whole turns
        if sols.iter().any(|sol| same_up_to_turns(sol, &q, 1e-6)) {
            found_original += 1;
        }
    }
    assert!(total > 10_000 * 4, "about 8 solutions a pose, got {total}");
    assert!(
        found_original >= 9_990,
        "the generating configuration is found: {found_original}"
    );
}

#[test]
fn numeric_agrees_with_closed_form() {
    let r = nova2();
    let chain = &r.chain;
    let analytic = IkSolver::new(chain, IkKind::Analytic, NumericOptions::default()).unwrap();
    let numeric = IkSolver::new(chain, IkKind::Numeric, NumericOptions::default()).unwrap();
    let mut rng = rng(2);
    let mut solved = 0;
    let mut singular = 0;
    let n = 2_000;
    for _ in 0..n {
        let q = random_q(chain, &mut rng);
        let p = chain.tip_pose(&q);
        let seed = random_q(chain, &mut rng);
        let num = numeric.solve(chain, &p, &seed);
        let ana = analytic.solve(chain, &p, &seed);
        if let Some(qn) = num.first() {
            solved += 1;
            let (dp, dr) = pose_error(&chain.tip_pose(qn), &p);
            assert!(
                dp <= 1e-5 && dr <= 1e-4,
                "numeric tolerance: {dp:e} m {dr:e} rad"
            );
            assert!(chain.within_limits(qn));
            // the numeric answer is one of the closed-form branches (up to whole turns; near a
            // singularity a pose within the numeric tolerance can sit a few mrad from the branch)
            let matches = ana.iter().any(|qa| same_up_to_turns(qa, qn, 1e-2));
            if !matches {
                // Then the numeric answer must be a near-singular pose the numeric tolerance
                // accepts but that has no exact solution on its branch.
                let sv = chain.jacobian(qn).svd(false, false).singular_values;
                assert!(
                    sv.min() < 0.02,
                    "numeric {qn:?} is not among the closed-form solutions {ana:?}"
                );
                singular += 1;
            }
        }
    }
    assert!(
        solved as f64 >= 0.999 * n as f64,
        "numeric solved {solved}/{n}"
    );
    assert!(singular * 100 < n, "{singular} near-singular mismatches");
}

#[test]
fn unreachable_pose_has_no_solution() {
    let r = nova2();
    let s = IkSolver::new(&r.chain, IkKind::Auto, NumericOptions::default()).unwrap();
    let far = sharedgrasp::iso_from_xyz_rpy([2.0, 0.0, 0.5], [0.0; 3]);
    assert!(s.solve(&r.chain, &far, &[0.0; 6]).is_empty());
    let n = IkSolver::new(&r.chain, IkKind::Numeric, NumericOptions::default()).unwrap();
    assert!(n.solve(&r.chain, &far, &[0.0; 6]).is_empty());
}

#[test]
fn jacobian_matches_finite_differences_on_nova2() {
    let r = nova2();
    let chain = &r.chain;
    let mut rng = rng(3);
    for _ in 0..50 {
        let q = random_q(chain, &mut rng);
        let j = chain.jacobian(&q);
        let p0 = chain.tip_pose(&q);
        for i in 0..6 {
            let mut qp = q.clone();
            qp[i] += 1e-7;
            let p1 = chain.tip_pose(&qp);
            let lin = (p1.translation.vector - p0.translation.vector) / 1e-7;
            let ang = (p1.rotation * p0.rotation.inverse()).scaled_axis() / 1e-7;
            assert!((j.fixed_view::<3, 1>(0, i) - lin).norm() < 1e-5);
            assert!((j.fixed_view::<3, 1>(3, i) - ang).norm() < 1e-5);
        }
    }
}

/// Our UR5 (`assets/robots/ur5/ur5.urdf`) is written in the ROS-Industrial style (shoulder offsets
/// along y, axes about y), with exact right angles: the closed form needs no polish there.
fn ur5_text() -> String {
    std::fs::read_to_string(common::repo().join("assets/robots/ur5/ur5.urdf")).unwrap()
}

#[test]
fn ur5_in_ros_industrial_style_is_solved_in_closed_form() {
    use sharedgrasp::{ChainSpec, PackageMap, UrdfRobot};
    let r = UrdfRobot::from_str(
        &ur5_text(),
        std::path::Path::new("ur5.urdf"),
        &PackageMap::default(),
        &ChainSpec::default(),
    )
    .unwrap();
    assert_eq!(r.chain.tip_link, "tool0");
    let s = IkSolver::new(&r.chain, IkKind::Auto, NumericOptions::default()).unwrap();
    let IkSolver::Analytic(g) = &s else {
        panic!("UR5 not detected as UR-family")
    };
    assert!(!g.polishes(), "exact right angles need no polish");
    let mut rng = rng(4);
    let mut count = 0;
    for _ in 0..2_000 {
        let q = random_q(&r.chain, &mut rng);
        let p = r.chain.tip_pose(&q);
        let sols = s.solve(&r.chain, &p, &q);
        assert!(!sols.is_empty());
        // nearest to the generating configuration comes first, and is it
        let d: f64 = sols[0]
            .iter()
            .zip(&q)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(d < 1e-6, "first solution {:?} vs {q:?}", sols[0]);
        for sol in &sols {
            let (dp, dr) = pose_error(&r.chain.tip_pose(sol), &p);
            assert!(dp < 1e-9 && dr < 1e-9);
        }
        count += sols.len();
    }
    assert!(count > 2_000 * 6, "{count}");
}

#[test]
fn analytic_on_a_non_ur_chain_is_an_error() {
    use sharedgrasp::{ChainSpec, PackageMap, UrdfRobot};
    // drop the last joint: five joints
    let five = ur5_text().replace(
        r#"type="revolute"><parent link="wrist_2_link"/>"#,
        r#"type="fixed"><parent link="wrist_2_link"/>"#,
    );
    let r = UrdfRobot::from_str(
        &five,
        std::path::Path::new("x.urdf"),
        &PackageMap::default(),
        &ChainSpec::default(),
    )
    .unwrap();
    assert_eq!(r.chain.dof(), 5);
    assert!(IkSolver::new(&r.chain, IkKind::Analytic, NumericOptions::default()).is_err());
    let auto = IkSolver::new(&r.chain, IkKind::Auto, NumericOptions::default()).unwrap();
    assert_eq!(auto.name(), "numeric");
}

#[test]
fn nova2_rounded_right_angles_are_solved_exactly_without_a_polish() {
    // Dobot's 1.5708 for pi/2 tilts axes 4-5 and 5-6 by 3.7 micro-radians (and 1-2 by its
    // square): the closed form takes the twists as they are, so it needs no Newton polish
    let r = nova2();
    let s = IkSolver::new(&r.chain, IkKind::Analytic, NumericOptions::default()).unwrap();
    let IkSolver::Analytic(g) = &s else {
        unreachable!()
    };
    let (mp, mr) = g.mismatch();
    assert!(
        mp < 1e-12 && mr < 1e-12,
        "model vs chain ({mp:e} m, {mr:e} rad)"
    );
    assert!(!g.polishes());
    let mut rng = rng(6);
    for _ in 0..5_000 {
        let q = random_q(&r.chain, &mut rng);
        let p = r.chain.tip_pose(&q);
        let sols = s.solve(&r.chain, &p, &q);
        assert!(
            same_up_to_turns(&sols[0], &q, 1e-9),
            "{:?} vs {q:?}",
            sols[0]
        );
        for sol in &sols {
            let (dp, dr) = pose_error(&r.chain.tip_pose(sol), &p);
            assert!(dp < 1e-11 && dr < 1e-11, "{dp:e} m {dr:e} rad");
        }
    }
}

/// Our Nova2 with joint 3 tilted by 2 micro-radians: axes 2 and 3 no longer quite parallel, a
/// departure from the shape the closed form cannot take in.
fn tilted_nova2() -> sharedgrasp::UrdfRobot {
    use sharedgrasp::{ChainSpec, PackageMap, UrdfRobot};
    let path = common::repo().join("assets/robots/nova2/nova2.urdf");
    let text = std::fs::read_to_string(&path).unwrap();
    let joint3 = r#"<origin xyz="-0.28 0 0" rpy="0 0 0"/>"#;
    assert!(text.contains(joint3));
    let tilted = text.replace(joint3, r#"<origin xyz="-0.28 0 0" rpy="0 2e-6 0"/>"#);
    UrdfRobot::from_str(
        &tilted,
        &path,
        &PackageMap::default(),
        &ChainSpec::default(),
    )
    .unwrap()
}

#[test]
fn a_chain_off_the_shape_is_polished_and_a_loose_tolerance_skips_the_polish() {
    let r = tilted_nova2();
    let chain = &r.chain;
    let mut s = IkSolver::new(chain, IkKind::Analytic, NumericOptions::default()).unwrap();
    let IkSolver::Analytic(g) = &mut s else {
        unreachable!()
    };
    let (mp, mr) = g.mismatch();
    assert!(
        mp > 1e-8 && mp < 1e-5 && mr < 1e-4,
        "tilt error bound ({mp:e}, {mr:e})"
    );
    assert!(g.polishes());
    let exact = s.clone();
    let IkSolver::Analytic(g) = &mut s else {
        unreachable!()
    };
    g.set_tolerance(1e-5, 1e-4);
    assert!(!g.polishes());
    let mut rng = rng(5);
    for _ in 0..5_000 {
        let q = random_q(chain, &mut rng);
        let p = chain.tip_pose(&q);
        for (solver, (tp, tr)) in [(&exact, (1e-9, 1e-9)), (&s, (1e-5, 1e-4))] {
            let sols = solver.solve(chain, &p, &q);
            assert!(!sols.is_empty());
            for sol in sols {
                let (dp, dr) = pose_error(&chain.tip_pose(&sol), &p);
                assert!(dp <= tp && dr <= tr, "{dp:e} m {dr:e} rad");
                assert!(chain.within_limits(&sol));
            }
        }
    }
}
