//! The sphere pre-pass of the planner's checks, on by default: with it and without it, the same
//! verdicts and the same first blocked sample of an edge (the same reason, after the same count
//! of checks), and the same RRT-Connect paths on a fixed set of seeds. The exact check no longer
//! calls touching the pairs parry's GJK stalls on (it confirms them, see `CollisionWorld`'s
//! `touches`), so on this draw the two answer alike everywhere; they could differ only on a pair
//! closer than 0.1 mm that the spheres clear. Also: a share of the checks the spheres settle
//! without the exact check, and the exact checker of a plan's final checks never asks the
//! spheres. And where the spheres decide RRT-Connect's search (the default), its paths are free
//! by the exact check, the same for the same seed, and a query whose end the spheres do not
//! clear is searched exactly.

mod common;

use sharedgrasp::{CollisionQuery, PlanningOptions, Validity, rrt_connect};

#[test]
fn plans_and_verdicts_are_the_same_with_and_without_the_sphere_prepass() {
    let setup = common::quickstart();
    let with_spheres = &setup.world;
    assert!(with_spheres.sphere_prepass(), "on by default");
    let mut without = with_spheres.clone();
    without.set_sphere_prepass(false);
    let world = &without;
    let poses = setup.draw("test-prepass", 8).expect("poses");
    // the exact check decides what the spheres do not clear: the same paths
    let opts = PlanningOptions {
        spheres_decide: false,
        ..PlanningOptions::default()
    };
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
    let setup = common::quickstart();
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

#[test]
fn paths_the_spheres_decide_are_free_by_the_exact_check() {
    let setup = common::quickstart();
    let world = &setup.world;
    let opts = PlanningOptions::default();
    assert!(opts.spheres_decide, "on by default");
    let exact_search = PlanningOptions {
        spheres_decide: false,
        ..opts.clone()
    };
    let poses = setup.draw("test-prepass", 4).expect("poses");
    let mut rng = common::rng(8);
    let (mut plans, mut uncleared_ends) = (0, 0);
    // exact checks, and all checks, of the queries whose ends the spheres clear
    let mut decided = (0, 0);
    for (k, (_, pose)) in poses.iter().enumerate() {
        let template = CollisionQuery {
            object: Some(*pose),
            ..CollisionQuery::robot(&[], 0.03 + 0.02 * k as f64)
        };
        let mut planner = Validity::new(world, &template);
        let mut exact = Validity::exact(world, &template);
        // free ends by the exact check; every fourth one a hair from contact (bisected
        // between a free and a blocked configuration), where the spheres do not clear it
        let mut free: Vec<Vec<f64>> = Vec::new();
        for tries in 0.. {
            let q = common::random_q(&world.chain, &mut rng);
            match exact.blocked(&q) {
                None if free.len() % 4 == 3 => {
                    let Some(at) = free.last().map(|f| near_contact(&mut exact, f, &q)) else {
                        continue;
                    };
                    free.extend(at);
                }
                None => free.push(q),
                Some(b) => assert!(tries < 2000, "{} free of {tries}: {b:?}", free.len()),
            }
            if free.len() == 16 {
                break;
            }
        }
        for (i, pair) in free.chunks_exact(2).enumerate() {
            let (a, b) = (&pair[0], &pair[1]);
            let seed = i as u64;
            let (checks, exact_checks) = (planner.checks(), planner.exact_checks());
            let Ok((path, _)) = rrt_connect(&mut planner, &opts, a, b, seed) else {
                panic!("no path {a:?} - {b:?}");
            };
            let cleared = planner.spheres_clear(a) && planner.spheres_clear(b);
            if cleared {
                decided.0 += planner.exact_checks() - exact_checks;
                decided.1 += planner.checks() - checks;
            } else {
                uncleared_ends += 1;
                // searched by the exact check alone: as with the setting off
                let off = rrt_connect(&mut planner, &exact_search, a, b, seed).expect("plans");
                assert_eq!(off.0, path);
            }
            assert_eq!(path.first(), Some(a));
            assert_eq!(path.last(), Some(b));
            for w in path.windows(2) {
                assert_eq!(
                    exact.edge_blocked(&w[0], &w[1], 0.002),
                    None,
                    "edge {:?} - {:?} of a decided path",
                    w[0],
                    w[1]
                );
            }
            let again = rrt_connect(&mut planner, &opts, a, b, seed).expect("plans");
            assert_eq!(again.0, path, "same seed, same path");
            // the setting does not outlive the query: the checker answers exactly again
            assert_eq!(planner.blocked(a), None);
            plans += 1;
        }
    }
    eprintln!(
        "{plans} paths checked, {uncleared_ends} with an end the spheres do not clear; the \
         others took {} exact checks of {}",
        decided.0, decided.1
    );
    assert!(plans == 32 && uncleared_ends > 0, "{uncleared_ends}");
    // the exact check saw their ends (and any search the spheres failed)
    assert!(decided.0 * 10 < decided.1, "{decided:?}");
}

/// A configuration on the segment `a - b` at most 1e-4 of its length before its first contact,
/// when it has one (bisected from its first blocked sample at 0.01 rad).
fn near_contact(exact: &mut Validity, a: &[f64], b: &[f64]) -> Option<Vec<f64>> {
    exact.edge_blocked(a, b, 0.01)?;
    let at = |s: f64| -> Vec<f64> { a.iter().zip(b).map(|(x, y)| x + s * (y - x)).collect() };
    let (mut lo, mut hi) = (0.0, 1.0);
    // the first blocked sample along the edge, then bisect below it
    let n = 1
        + (a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
            / 0.01) as usize;
    for i in 1..=n {
        let s = i as f64 / n as f64;
        if exact.blocked(&at(s)).is_some() {
            (lo, hi) = ((i - 1) as f64 / n as f64, s);
            break;
        }
    }
    while hi - lo > 1e-4 {
        let mid = 0.5 * (lo + hi);
        if exact.blocked(&at(mid)).is_some() {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(at(lo))
}
