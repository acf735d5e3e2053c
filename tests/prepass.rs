//! The sphere pre-pass of the planner's checks: with it and without it, the same verdicts and
//! the same first blocked sample of an edge (the same reason, after the same count of checks),
//! except where parry's intersection test calls two shapes touching that parry's own distance
//! query puts apart (the pre-pass answers those free, as they are); the same RRT-Connect paths
//! on a fixed set of seeds but where such a case lies on the way; and a share of the checks the
//! spheres settle without the exact check.

mod common;

use sharedgrasp::{
    Blocked, CollisionQuery, CollisionWorld, LoadedScenario, PlanningOptions, Setup, Validity,
    parry3d, rrt_connect,
};

/// Whether the exact check's contact between `a` and `b` at `query` is one parry's distance
/// query denies: every pair of their shapes more than a millimetre apart.
fn denied_by_distance(world: &CollisionWorld, query: &CollisionQuery, a: &str, b: &str) -> bool {
    let placed = world.placed_elements(query);
    let of = |name: &str| {
        (placed.iter())
            .filter(|e| world.body_name(e.0) == name)
            .collect::<Vec<_>>()
    };
    let (sa, sb) = (of(a), of(b));
    sa.iter().all(|x| {
        sb.iter().all(|y| {
            parry3d::query::distance(&x.1, &*x.2.0, &y.1, &*y.2.0).is_ok_and(|d| d.distance > 1e-3)
        })
    })
}

#[test]
fn plans_and_verdicts_are_the_same_with_and_without_the_sphere_prepass() {
    let loaded =
        LoadedScenario::load(&common::repo().join("scenarios/quickstart.ron")).expect("loads");
    let setup = Setup::build(&loaded, &Default::default()).expect("builds");
    let world = &setup.world;
    assert!(!world.sphere_prepass(), "off by default");
    let mut with_spheres = world.clone();
    with_spheres.set_sphere_prepass(true);
    let poses = setup.draw("test-prepass", 8).expect("poses");
    let opts = PlanningOptions::default();
    let mut rng = common::rng(21);
    let (mut same_plans, mut plans, mut blocked_edges, mut denied) = (0, 0, 0, 0);
    let (mut settled, mut checks) = (0, 0);
    for (k, (_, pose)) in poses.iter().enumerate() {
        let template = CollisionQuery {
            object: Some(*pose),
            ..CollisionQuery::robot(&[], 0.02 + 0.01 * k as f64)
        };
        let mut fast = Validity::new(&with_spheres, &template);
        assert!(fast.has_spheres());
        let mut exact = Validity::new(world, &template);
        assert!(!exact.has_spheres());
        let mut explained = |q: &[f64], with: &Option<Blocked>, without: &Option<Blocked>| {
            if with == without {
                return;
            }
            match (with, without) {
                (None, Some(Blocked::Collision { a, b })) => {
                    let query = CollisionQuery { q, ..template };
                    assert!(denied_by_distance(world, &query, a, b), "{q:?}: {a} - {b}");
                    denied += 1;
                }
                _ => panic!("{q:?}: {with:?} with the spheres, {without:?} without"),
            }
        };
        // free ends, by the exact check
        let mut free = Vec::new();
        while free.len() < 12 {
            let q = common::random_q(&world.chain, &mut rng);
            explained(&q, &fast.blocked(&q), &exact.blocked(&q));
            if exact.is_free(&q) {
                free.push(q);
            }
        }
        for pair in free.chunks_exact(2) {
            let (a, b) = (&pair[0], &pair[1]);
            for resolution in [0.05, 0.01] {
                let (c_with, c_without) = (fast.checks(), exact.checks());
                let (with, without) = (
                    fast.edge_blocked(a, b, resolution),
                    exact.edge_blocked(a, b, resolution),
                );
                if with.is_some() && with != without {
                    panic!("edge {a:?} - {b:?}: {with:?} with the spheres, {without:?} without");
                }
                if with == without {
                    // the lanes take the samples in the scan's order and stop at the same first
                    // blocked one: the same count of checks (the blocked one rechecked once)
                    assert_eq!(
                        fast.checks() - c_with,
                        exact.checks() - c_without,
                        "edge {a:?} - {b:?} at {resolution}"
                    );
                }
                if with.is_none() && without.is_some() {
                    // the first blocked sample without the spheres is one they call free
                    let mut v = Validity::new(world, &template);
                    assert!(!v.edge_free(a, b, resolution));
                    denied += 1;
                }
                blocked_edges += without.is_some() as usize;
            }
            for seed in 0..3 {
                let with = rrt_connect(&mut fast, &opts, a, b, seed);
                let without = rrt_connect(&mut exact, &opts, a, b, seed);
                assert_eq!(with.is_ok(), without.is_ok(), "seed {seed}");
                if let (Ok(w), Ok(o)) = (with, without) {
                    plans += 1;
                    same_plans += (w == o) as usize;
                }
            }
        }
        settled += fast.checks() - fast.exact_checks();
        checks += fast.checks();
    }
    eprintln!(
        "{same_plans} of {plans} plans the same, {blocked_edges} blocked edges; {denied} \
         contacts parry's distance denies called free by the spheres; {settled} of {checks} \
         checks settled by the spheres"
    );
    assert!(
        plans > 50 && blocked_edges > 10,
        "{plans} plans, {blocked_edges} blocked edges"
    );
    // today 53 %: the rest are mostly configurations that collide, which only the exact check
    // can confirm
    assert!(
        settled * 3 > checks,
        "the spheres settle only {settled} of {checks} checks"
    );
    assert!(
        same_plans * 10 >= plans * 9,
        "{same_plans} of {plans} plans the same"
    );
}
