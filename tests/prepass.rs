//! The sphere pre-pass of the planner's checks, on by default: with it and without it, the same
//! verdicts and the same first blocked sample of an edge (the same reason, after the same count
//! of checks), and the same RRT-Connect paths on a fixed set of seeds. The exact check no longer
//! calls touching the pairs parry's GJK stalls on (it confirms them, see `CollisionWorld`'s
//! `touches`), so on this draw the two answer alike everywhere; they could differ only on a pair
//! closer than 0.1 mm that the spheres clear. Also: a share of the checks the spheres settle
//! without the exact check, and the exact checker of a plan's final checks never asks the
//! spheres.

mod common;

use sharedgrasp::{CollisionQuery, LoadedScenario, PlanningOptions, Setup, Validity, rrt_connect};

#[test]
fn plans_and_verdicts_are_the_same_with_and_without_the_sphere_prepass() {
    let loaded =
        LoadedScenario::load(&common::repo().join("scenarios/quickstart.ron")).expect("loads");
    let setup = Setup::build(&loaded, &Default::default()).expect("builds");
    let with_spheres = &setup.world;
    assert!(with_spheres.sphere_prepass(), "on by default");
    let mut without = with_spheres.clone();
    without.set_sphere_prepass(false);
    let world = &without;
    let poses = setup.draw("test-prepass", 8).expect("poses");
    let opts = PlanningOptions::default();
    let mut rng = common::rng(21);
    let (mut plans, mut blocked_edges, mut blocked_configurations) = (0, 0, 0);
    let (mut settled, mut checks) = (0, 0);
    for (k, (_, pose)) in poses.iter().enumerate() {
        let template = CollisionQuery {
            object: Some(*pose),
            ..CollisionQuery::robot(&[], 0.02 + 0.01 * k as f64)
        };
        let mut fast = Validity::new(with_spheres, &template);
        assert!(fast.has_spheres());
        let mut exact = Validity::new(world, &template);
        assert!(!exact.has_spheres());
        // free ends, by the exact check
        let mut free = Vec::new();
        while free.len() < 12 {
            let q = common::random_q(&world.chain, &mut rng);
            let without = exact.blocked(&q);
            assert_eq!(fast.blocked(&q), without, "{q:?}");
            blocked_configurations += without.is_some() as usize;
            if without.is_none() {
                free.push(q);
            }
        }
        for pair in free.chunks_exact(2) {
            let (a, b) = (&pair[0], &pair[1]);
            for resolution in [0.05, 0.01] {
                let (c_with, c_without) = (fast.checks(), exact.checks());
                let with = fast.edge_blocked(a, b, resolution);
                let without = exact.edge_blocked(a, b, resolution);
                assert_eq!(with, without, "edge {a:?} - {b:?} at {resolution}");
                // the lanes take the samples in the scan's order and stop at the same first
                // blocked one: the same count of checks (the blocked one rechecked once)
                assert_eq!(
                    fast.checks() - c_with,
                    exact.checks() - c_without,
                    "edge {a:?} - {b:?} at {resolution}"
                );
                blocked_edges += without.is_some() as usize;
            }
            for seed in 0..3 {
                let with = rrt_connect(&mut fast, &opts, a, b, seed);
                let without = rrt_connect(&mut exact, &opts, a, b, seed);
                assert_eq!(with.is_ok(), without.is_ok(), "seed {seed}");
                if let (Ok(w), Ok(o)) = (with, without) {
                    assert_eq!(w, o, "seed {seed}: {a:?} - {b:?}");
                    plans += 1;
                }
            }
        }
        settled += fast.checks() - fast.exact_checks();
        checks += fast.checks();
    }
    eprintln!(
        "{plans} plans, all the same; {blocked_configurations} blocked configurations and \
         {blocked_edges} blocked edges, the same; {settled} of {checks} checks settled by the \
         spheres"
    );
    assert!(
        plans > 50 && blocked_edges > 10 && blocked_configurations > 10,
        "{plans} plans, {blocked_edges} blocked edges, {blocked_configurations} blocked"
    );
    // today 53 %: the rest are mostly configurations that collide, which only the exact check
    // can confirm
    assert!(
        settled * 3 > checks,
        "the spheres settle only {settled} of {checks} checks"
    );
}

#[test]
fn the_exact_checker_never_asks_the_spheres() {
    let loaded =
        LoadedScenario::load(&common::repo().join("scenarios/quickstart.ron")).expect("loads");
    let setup = Setup::build(&loaded, &Default::default()).expect("builds");
    let world = &setup.world;
    assert!(world.sphere_prepass());
    let template = CollisionQuery::robot(&[], 0.05);
    let mut planning = Validity::new(world, &template);
    let mut exact = Validity::exact(world, &template);
    assert!(planning.has_spheres() && !exact.has_spheres());
    let mut rng = common::rng(5);
    let qs: Vec<Vec<f64>> = (0..40)
        .map(|_| common::random_q(&world.chain, &mut rng))
        .collect();
    for (a, b) in qs.iter().zip(&qs[1..]) {
        assert_eq!(
            planning.edge_blocked(a, b, 0.02),
            exact.edge_blocked(a, b, 0.02)
        );
        assert_eq!(planning.blocked(a), exact.blocked(a));
    }
    // every configuration the exact checker took (all inside the limits: the random ones and
    // the samples between them) went to the exact check; the planner's checker settled some on
    // the spheres
    assert!(exact.checks() > 100);
    assert_eq!(exact.exact_checks(), exact.checks());
    assert!(planning.exact_checks() < planning.checks());
}
