//! The exact-geometry cross-check: a world of exact meshes (the truth) against a world of the
//! primitives that stand for them, on the same bodies and the same checked pairs.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use sharedgrasp::{
    AcmOptions, AllowedCollisions, CollisionQuery, CollisionWorld, Gripper, GripperPreset, Iso,
    MeshMode, Obstacle, Table, UrdfRobot, cylinder_z,
};

/// What a cross-check found.
#[derive(Debug, Default)]
pub struct CrossCheck {
    pub configurations: usize,
    /// Of those, bisected to the boundary of contact.
    pub bisected: usize,
    /// The exact meshes touch.
    pub exact_touching: usize,
    /// The exact meshes touch and the primitives say free: must be zero.
    pub false_free: Vec<(Vec<f64>, String)>,
    /// The exact meshes are free and the primitives say collision.
    pub conservative: usize,
    /// parry's intersection test on the exact meshes said touching where its distance query
    /// measured a gap (seen on degenerate triangles of third-party meshes): not counted as
    /// touching.
    pub intersection_test_wrong: usize,
}

/// The pair of bodies closest to touching on the exact meshes, by parry's distance query over
/// every element pair the world checks, with their distance (metres).
fn exact_gap(world: &CollisionWorld, query: &CollisionQuery) -> (f64, String) {
    let placed = world.placed_elements(query);
    let mut best = (f64::INFINITY, String::new());
    for (i, (a, pa, sa)) in placed.iter().enumerate() {
        for (b, pb, sb) in &placed[i + 1..] {
            if a == b || world.allowed(*a, *b) {
                continue;
            }
            let d = sharedgrasp::parry3d::query::distance(pa, &*sa.0, pb, &*sb.0)
                .map_or(0.0, |d| d.distance as f64);
            if d < best.0 {
                best = (
                    d,
                    format!("{}-{}", world.body_name(*a), world.body_name(*b)),
                );
            }
        }
    }
    best
}

fn jaw(world: &CollisionWorld, rng: &mut ChaCha8Rng) -> f64 {
    world.gripper.as_ref().map_or(0.0, |g| {
        rng.random_range(g.params.jaw_min..=g.params.jaw_max)
    })
}

/// Checks `n` configurations: uniform ones, ones with some link near the table, ones near
/// `near` (a point, e.g. an obstacle's), and a quarter bisected from a free configuration to a
/// touching one down to the first contact (the configuration just past it).
pub fn cross_check(
    exact: &CollisionWorld,
    ours: &CollisionWorld,
    near: [f64; 3],
    n: usize,
    rng: &mut ChaCha8Rng,
) -> CrossCheck {
    let names =
        |w: &CollisionWorld| -> Vec<String> { w.bodies().iter().map(|b| b.name.clone()).collect() };
    assert_eq!(
        names(exact),
        names(ours),
        "the same bodies, in the same order, in both worlds"
    );
    let chain = &ours.chain;
    let mut out = CrossCheck::default();
    let mut q = vec![0.0; chain.dof()];
    let test = |q: &[f64], w: f64, out: &mut CrossCheck| {
        let query = CollisionQuery::robot(q, w);
        out.configurations += 1;
        let truth = exact.check(&query);
        let mine = ours.check(&query);
        match (truth, mine) {
            // confirmed by the distance query before it counts
            (Some(_), None) => match exact_gap(exact, &query) {
                (d, pair) if d <= 0.0 => out.false_free.push((q.to_vec(), pair)),
                _ => {
                    out.intersection_test_wrong += 1;
                    return false;
                }
            },
            (Some(_), Some(_)) => out.exact_touching += 1,
            (None, Some(_)) => out.conservative += 1,
            (None, None) => {}
        }
        truth.is_some()
    };
    let low = |q: &[f64]| {
        chain
            .link_poses(q)
            .iter()
            .map(|p| p.translation.vector.z)
            .fold(f64::INFINITY, f64::min)
    };
    let close = |q: &[f64]| {
        chain
            .link_poses(q)
            .iter()
            .map(|p| {
                let t = p.translation.vector;
                ((t.x - near[0]).powi(2) + (t.y - near[1]).powi(2) + (t.z - near[2]).powi(2)).sqrt()
            })
            .fold(f64::INFINITY, f64::min)
    };
    let quarter = n / 4;
    // uniform
    for _ in 0..quarter {
        chain.random_config(rng, &mut q);
        let w = jaw(ours, rng);
        test(&q, w, &mut out);
    }
    // some link frame within 12 cm of the table top, or of the point
    for filter in [0, 1] {
        let mut kept = 0;
        while kept < quarter {
            chain.random_config(rng, &mut q);
            let ok = if filter == 0 {
                low(&q) < 0.12
            } else {
                close(&q) < 0.15
            };
            if ok {
                kept += 1;
                let w = jaw(ours, rng);
                test(&q, w, &mut out);
            }
        }
    }
    // bisected: free start, touching end, 20 halvings; the touching side is checked
    let mut b = vec![0.0; chain.dof()];
    while out.bisected < n - 3 * quarter {
        chain.random_config(rng, &mut q);
        chain.random_config(rng, &mut b);
        let w = jaw(ours, rng);
        let (free, touch) = (
            exact.check(&CollisionQuery::robot(&q, w)).is_none(),
            exact.check(&CollisionQuery::robot(&b, w)).is_some(),
        );
        if !(free && touch) {
            continue;
        }
        let (mut lo, mut hi) = (0.0, 1.0);
        let at = |t: f64| -> Vec<f64> { q.iter().zip(&b).map(|(x, y)| x + (y - x) * t).collect() };
        for _ in 0..20 {
            let mid = (lo + hi) / 2.0;
            if exact.check(&CollisionQuery::robot(&at(mid), w)).is_some() {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        out.bisected += 1;
        test(&at(hi), w, &mut out);
    }
    out
}

/// The quickstart scene's table and post.
pub fn scene() -> (Table, Obstacle) {
    let table = Table {
        size: [1.6, 1.2, 0.05],
        center: [0.0, 0.3],
    };
    let post = Obstacle {
        name: "post".into(),
        pose: Iso::translation(-0.35, 0.45, 0.2),
        shape: cylinder_z(0.04, 0.4),
    };
    (table, post)
}

/// The world of `robot` in the quickstart scene; the exact one samples no matrix of its own
/// (the cross-check gives it ours).
pub fn quickstart_world(robot: &UrdfRobot, mode: MeshMode) -> CollisionWorld {
    let (table, post) = scene();
    let gripper = Gripper::new(GripperPreset::Wrs.params(), Iso::identity()).unwrap();
    let acm = AcmOptions {
        cache: false,
        samples: if mode == MeshMode::Exact { 0 } else { 10_000 },
        ..Default::default()
    };
    CollisionWorld::new(
        robot,
        mode,
        Some(gripper),
        Some(&table),
        vec![post],
        None,
        |w| AllowedCollisions::sample(w, &acm),
    )
    .unwrap()
}
