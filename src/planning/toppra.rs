//! Time-optimal timing along a blended path under joint velocity and acceleration limits, by
//! reachability analysis (TOPP-RA: Pham and Pham, "A New Approach to Time-Optimal Path
//! Parameterization Based on Reachability Analysis", IEEE T-RO 2018), from rest to rest.
//!
//! Along the path `q(s)`, `qd = q'(s) sd` and `qdd = q'(s) sdd + q''(s) sd^2`. On a grid of `s`,
//! with `x = sd^2` and the path acceleration `u = sdd` constant on each step (so `x` is linear in
//! `s` there, `x_{i+1} = x_i + 2 ds u`), every joint's limits are linear in `(u, x)`. A backward
//! pass finds at each grid point the interval of `x` from which the end can still be reached at
//! rest; a forward pass then takes the greatest `u` that stays inside those intervals.
//!
//! Unlike the textbook method, which checks the limits at the grid points only, each step here
//! is checked over its whole length: on an arc `q'` and `q''` turn with `s`, and each step's
//! constraints are tightened by the most they can change within it (`|q'| ` by at most
//! `ds / (2 r)` from the step's middle, `|q''|` by `ds / (2 r^2)`), and are imposed at both ends
//! of the step, where `x` takes its extremes. So the limits hold at every instant, not only at
//! the grid points. On lines the constraints are constant and exact.

use super::blend::{BlendedPath, Piece, eval_piece};

/// Grid step on lines (radians of path): there the constraints are constant, and the step only
/// places the switch from speeding up to braking, to within a step.
const LINE_STEP: f64 = 0.01;

/// Grid step on arcs, as a share of the radius: `q'` turns by at most this (radians) per step,
/// so each step's limits are tightened by at most 2 % of the tangent and of the curvature.
const ARC_STEP: f64 = 0.04;

/// Timing along a path: grid points `s`, speeds `sd` there, path accelerations `u` per step, and
/// the time at each grid point.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    s: Vec<f64>,
    sd: Vec<f64>,
    u: Vec<f64>,
    t: Vec<f64>,
}

/// One linear constraint `a u + b x <= c`.
type Constraint = [f64; 3];

/// The time-optimal profile along `path` from rest to rest, under per-joint `velocity` and
/// `acceleration` limits (positive).
pub fn time_optimal(path: &BlendedPath, velocity: &[f64], acceleration: &[f64]) -> Profile {
    let steps = grid(path);
    let n = steps.len();
    let constraints: Vec<Vec<Constraint>> = steps
        .iter()
        .map(|st| step_constraints(st, velocity, acceleration))
        .collect();
    // backward: the x at each grid point from which the end is reachable at rest
    let mut reach = vec![(0.0, 0.0); n + 1];
    let mut with_next = Vec::new();
    let mut bounds = Bounds::default();
    for i in (0..n).rev() {
        let (lo, hi) = reach[i + 1];
        let two_ds = 2.0 * steps[i].ds;
        with_next.clear();
        with_next.extend_from_slice(&constraints[i]);
        with_next.push([two_ds, 1.0, hi]);
        with_next.push([-two_ds, -1.0, -lo]);
        // x = 0 with u = 0 always satisfies the step, so the interval is never empty
        reach[i] = x_range(&with_next, &mut bounds).unwrap_or((0.0, 0.0));
    }
    // forward: the greatest path acceleration that stays reachable
    let mut x = vec![0.0; n + 1];
    let mut u = vec![0.0; n];
    for i in 0..n {
        let (lo, hi) = reach[i + 1];
        let two_ds = 2.0 * steps[i].ds;
        let mut ui = (hi - x[i]) / two_ds;
        for &[a, b, c] in &constraints[i] {
            if a > 0.0 {
                ui = ui.min((c - b * x[i]) / a);
            }
        }
        // round-off only: keep x inside the reachable interval
        let next = (x[i] + two_ds * ui).clamp(lo.max(0.0), hi);
        u[i] = (next - x[i]) / two_ds;
        x[i + 1] = if i + 1 == n { 0.0 } else { next };
    }
    let mut s = Vec::with_capacity(n + 1);
    let mut t = Vec::with_capacity(n + 1);
    s.push(0.0);
    t.push(0.0);
    let sd: Vec<f64> = x.iter().map(|v| v.max(0.0).sqrt()).collect();
    for (i, st) in steps.iter().enumerate() {
        s.push(st.s0 + st.ds);
        // constant path acceleration: the mean speed is the mean of the end speeds
        t.push(t[i] + 2.0 * st.ds / (sd[i] + sd[i + 1]));
    }
    Profile { s, sd, u, t }
}

/// One grid step: where it starts, its length, and the path's tangent and curvature vector at
/// its middle, with the most they can change from there within the step.
struct Step {
    s0: f64,
    ds: f64,
    tangent: Vec<f64>,
    curvature: Vec<f64>,
    tangent_change: f64,
    curvature_change: f64,
}

fn grid(path: &BlendedPath) -> Vec<Step> {
    let mut steps = Vec::new();
    for (piece, range, _) in path.pieces() {
        let len = range.end - range.start;
        let (most, r) = match piece {
            Piece::Line { .. } => (LINE_STEP, f64::INFINITY),
            Piece::Arc { r, .. } => (LINE_STEP.min(ARC_STEP * r), *r),
        };
        let k = (len / most).ceil().max(1.0) as usize;
        let ds = len / k as f64;
        for i in 0..k {
            let (_, tangent, curvature) = eval_piece(piece, (i as f64 + 0.5) * ds);
            steps.push(Step {
                s0: range.start + i as f64 * ds,
                ds,
                tangent,
                curvature,
                tangent_change: 0.5 * ds / r,
                curvature_change: 0.5 * ds / (r * r),
            });
        }
    }
    steps
}

/// The limits on `(u, x)` at the start of `st` that keep every joint within its limits over the
/// whole step.
fn step_constraints(st: &Step, velocity: &[f64], acceleration: &[f64]) -> Vec<Constraint> {
    let two_ds = 2.0 * st.ds;
    let (e1, e2) = (st.tangent_change, st.curvature_change);
    let mut out = Vec::with_capacity(velocity.len() * 10 + 2);
    // x >= 0 at both ends
    out.push([0.0, -1.0, 0.0]);
    out.push([-two_ds, -1.0, 0.0]);
    for j in 0..velocity.len() {
        let (c, d) = (st.tangent[j], st.curvature[j]);
        // at either end of the step, x_e = x + e 2 ds u for e in {0, 1}
        for e in [0.0, 1.0] {
            // |q'_j| sd <= v_j, with |q'_j| at most |c| + e1 within the step
            let w = (c.abs() + e1).powi(2);
            out.push([w * e * two_ds, w, velocity[j] * velocity[j]]);
            // |c u + d x_e| + e1 |u| + e2 x_e <= a_j, each sign of both absolute values
            for sigma in [1.0, -1.0] {
                for tau in [1.0, -1.0] {
                    if e1 == 0.0 && tau < 0.0 {
                        continue;
                    }
                    let bx = sigma * d + e2;
                    out.push([sigma * c + tau * e1 + bx * e * two_ds, bx, acceleration[j]]);
                }
            }
        }
    }
    // on a line (no change within the step) every joint's limits are parallel
    if e1 == 0.0 { tightest(out) } else { out }
}

/// `cons` with each set of parallel constraints (the same `(a, b)` up to a positive factor)
/// reduced to the tightest: on a line six constraints remain of some thirty.
fn tightest(mut cons: Vec<Constraint>) -> Vec<Constraint> {
    for k in &mut cons {
        let n = k[0].abs().max(k[1].abs());
        if n > 0.0 {
            *k = [k[0] / n, k[1] / n, k[2] / n];
        }
    }
    cons.sort_by(|p, q| {
        (p[0].total_cmp(&q[0]))
            .then(p[1].total_cmp(&q[1]))
            .then(p[2].total_cmp(&q[2]))
    });
    // sorted by direction, then by bound: the first of each direction is the tightest
    cons.dedup_by(|later, first| {
        (later[0] - first[0]).abs() < 1e-12 && (later[1] - first[1]).abs() < 1e-12
    });
    cons
}

/// A step's constraints as bounds on `u`, each `(b, c)` for `u <= c - b x` (upper) or
/// `u >= c - b x` (lower), kept between steps.
#[derive(Default)]
struct Bounds {
    upper: Vec<(f64, f64)>,
    lower: Vec<(f64, f64)>,
}

/// Constraints with `|a|` at most this bound `x` alone.
const FLAT: f64 = 1e-14;

/// Newton steps at either end of [`x_range`] before it eliminates every pair instead.
const NEWTON_STEPS: usize = 32;

/// The interval of `x` for which some `u` meets every constraint; `None` when empty.
///
/// That is where `h(x) = min(upper) - max(lower) >= 0` within the bounds on `x` alone; `h` is
/// concave and piecewise linear, so Newton's method from an end of those bounds, stepping to
/// the root of the two bounds that are tightest there, never overshoots and stops on a vertex
/// after a few steps: the one Fourier-Motzkin elimination ([`eliminate`]) finds among every
/// pair of an upper and a lower bound, some thirty squared on an arc, computed by the same
/// formula.
fn x_range(cons: &[Constraint], bounds: &mut Bounds) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (0.0f64, f64::INFINITY);
    let Bounds { upper, lower } = bounds;
    upper.clear();
    lower.clear();
    for &[a, b, c] in cons {
        if a > FLAT {
            upper.push((b / a, c / a));
        } else if a < -FLAT {
            lower.push((b / a, c / a));
        } else {
            bound(&mut lo, &mut hi, b, c);
        }
    }
    if lo > hi {
        return None;
    }
    // u unbounded on one side: every x has a u
    if upper.is_empty() || lower.is_empty() {
        return Some((lo, hi));
    }
    if hi.is_infinite() {
        return eliminate(upper, lower, lo, hi);
    }
    let top = match newton(upper, lower, hi, lo, -1.0)? {
        Some(x) => x,
        None => return eliminate(upper, lower, lo, hi),
    };
    match newton(upper, lower, lo, top, 1.0) {
        Some(Some(bottom)) => Some((bottom, top)),
        // `top` is free, so finding nothing free up to it is round-off: every pair decides
        _ => eliminate(upper, lower, lo, hi),
    }
}

/// From `x`, moving in `direction` (+1 or -1) no farther than `limit`: the first `x` with
/// `h(x) >= 0` (see [`x_range`]). `None` when there is none; `Some(None)` when the steps ran out.
fn newton(
    upper: &[(f64, f64)],
    lower: &[(f64, f64)],
    mut x: f64,
    limit: f64,
    direction: f64,
) -> Option<Option<f64>> {
    for _ in 0..NEWTON_STEPS {
        let (bu, cu) = tightest_at(upper, x, 1.0);
        let (bl, cl) = tightest_at(lower, x, -1.0);
        // h near x: (cu - cl) - (bu - bl) x, as Fourier-Motzkin's pair bound
        let (b, c) = (bu - bl, cu - cl);
        if c - b * x >= 0.0 {
            return Some(Some(x));
        }
        // h grows in `direction` only if b has the opposite sign; else nothing beyond is free
        if b * direction >= 0.0 {
            return None;
        }
        let next = c / b;
        // round-off: the root is x itself
        if (next - x) * direction <= 0.0 {
            return Some(Some(x));
        }
        if (next - limit) * direction > 0.0 {
            return None;
        }
        x = next;
    }
    Some(None)
}

/// The bound of `bounds` tightest at `x`: the least `c - b x` (`sign` 1) or the greatest (-1).
fn tightest_at(bounds: &[(f64, f64)], x: f64, sign: f64) -> (f64, f64) {
    let mut best = bounds[0];
    let mut value = sign * (best.1 - best.0 * x);
    for &(b, c) in &bounds[1..] {
        let v = sign * (c - b * x);
        if v < value {
            (best, value) = ((b, c), v);
        }
    }
    best
}

/// [`x_range`] by Fourier-Motzkin elimination of `u`: every lower bound on `u` below every
/// upper bound, within `lo..=hi` from the bounds on `x` alone.
fn eliminate(
    upper: &[(f64, f64)],
    lower: &[(f64, f64)],
    mut lo: f64,
    mut hi: f64,
) -> Option<(f64, f64)> {
    for &(bu, cu) in upper {
        for &(bl, cl) in lower {
            // cl - bl x <= u <= cu - bu x
            bound(&mut lo, &mut hi, bu - bl, cu - cl);
        }
    }
    (lo <= hi).then_some((lo, hi))
}

/// Narrows `lo..=hi` to meet `b x <= c`.
fn bound(lo: &mut f64, hi: &mut f64, b: f64, c: f64) {
    if b > 0.0 {
        *hi = hi.min(c / b);
    } else if b < 0.0 {
        *lo = lo.max(c / b);
    } else if c < 0.0 {
        *hi = f64::NEG_INFINITY;
    }
}

impl Profile {
    /// Seconds from rest to rest.
    pub fn duration(&self) -> f64 {
        self.t[self.t.len() - 1]
    }

    /// Path position, speed and acceleration at time `t` (clamped to the profile).
    pub fn at(&self, t: f64) -> (f64, f64, f64) {
        let n = self.u.len();
        let i = (self.t.partition_point(|&ti| ti <= t).max(1) - 1).min(n - 1);
        let tau = (t - self.t[i]).clamp(0.0, self.t[i + 1] - self.t[i]);
        let s = (self.s[i] + self.sd[i] * tau + 0.5 * self.u[i] * tau * tau).min(self.s[i + 1]);
        (s, (self.sd[i] + self.u[i] * tau).max(0.0), self.u[i])
    }

    /// The first time the path reaches `s`.
    pub fn time_at(&self, s: f64) -> f64 {
        let n = self.u.len();
        let i = (self.s.partition_point(|&si| si <= s).max(1) - 1).min(n - 1);
        let d = (s - self.s[i]).clamp(0.0, self.s[i + 1] - self.s[i]);
        let (v, u) = (self.sd[i], self.u[i]);
        // d = v tau + u tau^2 / 2, the root the motion reaches first
        let tau = if u.abs() < 1e-12 {
            if v > 0.0 { d / v } else { 0.0 }
        } else {
            let disc = (v * v + 2.0 * u * d).max(0.0);
            (disc.sqrt() - v) / u
        };
        (self.t[i] + tau).min(self.t[i + 1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Joint velocities and accelerations along `path` timed by `p`, sampled every `dt`.
    fn worst_ratios(path: &BlendedPath, p: &Profile, v: &[f64], a: &[f64], dt: f64) -> (f64, f64) {
        let (mut wv, mut wa) = (0.0f64, 0.0f64);
        let n = (p.duration() / dt).ceil() as usize;
        for k in 0..=n {
            let (s, sd, sdd) = p.at((k as f64 * dt).min(p.duration()));
            let (_, d, dd) = path.eval(s);
            for j in 0..v.len() {
                wv = wv.max((d[j] * sd).abs() / v[j]);
                wa = wa.max((d[j] * sdd + dd[j] * sd * sd).abs() / a[j]);
            }
        }
        (wv, wa)
    }

    #[test]
    fn a_line_gets_the_trapezoid() {
        // 0 -> (3, 0.5): joint 0 leads; at 1 rad/s and 2 rad/s^2, 0.5 s up, 2.5 s cruise, 0.5 s
        // down along the path scaled by the lead joint's share
        let w = vec![vec![0.0, 0.0], vec![3.0, 0.5]];
        let path = BlendedPath::new(&w, &[]);
        let p = time_optimal(&path, &[1.0, 2.0], &[2.0, 2.0]);
        assert!((p.duration() - 3.5).abs() < 2e-3, "{}", p.duration());
        let (wv, wa) = worst_ratios(&path, &p, &[1.0, 2.0], &[2.0, 2.0], 1e-3);
        assert!(wv <= 1.0 + 1e-9 && wa <= 1.0 + 1e-9, "{wv} {wa}");
        assert!(wv > 0.999, "reaches full speed: {wv}");
        // and a short one is triangular: 2 sqrt(d / a)
        let short = BlendedPath::new(&[vec![0.0, 0.0], vec![0.1, 0.0]], &[]);
        let p = time_optimal(&short, &[1.0, 2.0], &[2.0, 2.0]);
        assert!((p.duration() - 2.0 * 0.05f64.sqrt()).abs() < 1e-3);
    }

    #[test]
    fn limits_hold_at_every_instant_through_blends() {
        let w = vec![
            vec![0.0, 0.0, 0.0],
            vec![1.0, 0.2, 0.0],
            vec![1.0, 1.0, 0.3],
            vec![0.2, 1.3, 0.3],
            vec![0.5, 2.0, -0.4],
        ];
        let (v, a) = ([1.5, 1.0, 2.0], [3.0, 2.0, 4.0]);
        for delta in [0.01, 0.1, 0.5] {
            let path = BlendedPath::new(&w, &[delta; 3]);
            let p = time_optimal(&path, &v, &a);
            let (wv, wa) = worst_ratios(&path, &p, &v, &a, 1e-3);
            assert!(wv <= 1.0 + 1e-9, "velocity {wv} at delta {delta}");
            assert!(wa <= 1.0 + 1e-9, "acceleration {wa} at delta {delta}");
            // and it is not timid: some limit is met
            assert!(wv.max(wa) > 0.99, "{wv} {wa}");
        }
    }

    #[test]
    fn blending_is_faster_than_stopping_at_each_corner() {
        let w = vec![
            vec![0.0, 0.0],
            vec![1.0, 0.1],
            vec![2.0, 0.0],
            vec![3.0, 0.2],
        ];
        let (v, a) = ([2.0, 2.0], [4.0, 4.0]);
        let blended = time_optimal(&BlendedPath::new(&w, &[0.05, 0.05]), &v, &a).duration();
        let stops: f64 = w
            .windows(2)
            .map(|e| time_optimal(&BlendedPath::new(e, &[]), &v, &a).duration())
            .sum();
        assert!(blended < 0.7 * stops, "{blended} vs {stops}");
    }

    #[test]
    fn newton_finds_the_interval_elimination_finds() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut bounds = Bounds::default();
        let (mut compared, mut empty) = (0, 0);
        for _ in 0..20_000 {
            // a step's constraints as the timing builds them, on arcs and lines, with the
            // reachable interval of the next point
            let dof = rng.random_range(1..8);
            let r: f64 = if rng.random_bool(0.3) {
                f64::INFINITY
            } else {
                rng.random_range(0.01..2.0)
            };
            let ds = rng.random_range(1e-4..0.01f64).min(ARC_STEP * r);
            let st = Step {
                s0: 0.0,
                ds,
                tangent: (0..dof).map(|_| rng.random_range(-1.0..1.0)).collect(),
                curvature: (0..dof).map(|_| rng.random_range(-1.0..1.0) / r).collect(),
                tangent_change: 0.5 * ds / r,
                curvature_change: 0.5 * ds / (r * r),
            };
            let v: Vec<f64> = (0..dof).map(|_| rng.random_range(0.1..3.0)).collect();
            let a: Vec<f64> = (0..dof).map(|_| rng.random_range(0.1..10.0)).collect();
            let mut cons = step_constraints(&st, &v, &a);
            let hi: f64 = rng.random_range(0.0..10.0);
            let lo = if rng.random_bool(0.2) {
                rng.random_range(0.0..hi)
            } else {
                0.0
            };
            cons.push([2.0 * ds, 1.0, hi]);
            cons.push([-2.0 * ds, -1.0, -lo]);
            let fast = x_range(&cons, &mut bounds);
            let (mut flat_lo, mut flat_hi) = (0.0, f64::INFINITY);
            for &[a, b, c] in &cons {
                if a.abs() <= FLAT {
                    bound(&mut flat_lo, &mut flat_hi, b, c);
                }
            }
            let reference = eliminate(&bounds.upper, &bounds.lower, flat_lo, flat_hi);
            match (fast, reference) {
                (Some((l, h)), Some((rl, rh))) => {
                    assert!((l - rl).abs() <= 1e-9 * rl.abs().max(1.0), "{l} {rl}");
                    assert!((h - rh).abs() <= 1e-9 * rh.abs().max(1.0), "{h} {rh}");
                    compared += 1;
                }
                (None, None) => empty += 1,
                other => panic!("{other:?} for {cons:?}"),
            }
        }
        assert!(compared > 10_000 && empty > 100, "{compared} {empty}");
    }

    #[test]
    fn time_at_inverts_at() {
        let w = vec![vec![0.0, 0.0], vec![1.0, 0.0], vec![1.0, 1.0]];
        let path = BlendedPath::new(&w, &[0.1]);
        let p = time_optimal(&path, &[1.0, 1.0], &[2.0, 2.0]);
        for k in 1..20 {
            let t = p.duration() * k as f64 / 20.0;
            let (s, _, _) = p.at(t);
            assert!((p.time_at(s) - t).abs() < 1e-9);
        }
        assert_eq!(p.at(p.duration()).0, path.length());
    }
}
