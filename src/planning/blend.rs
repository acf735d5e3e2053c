//! A joint path through waypoints, blended at each corner by a circular arc in joint space, as in
//! Kunz and Stilman, "Time-Optimal Trajectory Generation for Path Following with Bounded
//! Acceleration and Velocity" (RSS 2012), the path MoveIt's TOTG times.
//!
//! The corner at waypoint `q_i`, between the unit directions `y1` in and `y2` out at angle
//! `alpha`, is cut by the arc tangent to both edges at distance `l` from the corner, where `l` is
//! the least of half of each edge and `delta sin(alpha/2) / (1 - cos(alpha/2))`. The arc then
//! passes within `delta` of the corner and no point of it lies farther than `delta` from the
//! polyline; halving each edge keeps neighbouring arcs apart. The path is continuous in its
//! tangent (so the joint velocities are continuous under any timing along it), with curvature
//! `1 / r` on the arcs and 0 on the lines. The path parameter `s` is the joint-space arc length.

use std::ops::Range;

/// One piece of the path.
#[derive(Debug, Clone, PartialEq)]
pub enum Piece {
    /// From `from` along the unit direction `dir`.
    Line { from: Vec<f64>, dir: Vec<f64> },
    /// `center + r (x cos(s / r) + y sin(s / r))` for `s` in `[0, r angle]`; `x` and `y` are
    /// orthonormal.
    Arc {
        center: Vec<f64>,
        x: Vec<f64>,
        y: Vec<f64>,
        r: f64,
    },
}

/// Where a piece came from: a stretch of the polyline's edge `k`, or the blend of the corner
/// between edges `k` and `k + 1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Origin {
    Edge(usize),
    Corner(usize),
}

/// A blended path: its pieces in order, with their lengths and origins.
#[derive(Debug, Clone, PartialEq)]
pub struct BlendedPath {
    pieces: Vec<Piece>,
    /// `s` at the start of each piece, and the total length last.
    starts: Vec<f64>,
    origins: Vec<Origin>,
    /// The last waypoint, exactly.
    end: Vec<f64>,
}

/// Corners sharper than this (radians from straight back) are not blended: the arc would have
/// no room. A caller stops the motion there instead.
pub const MAX_TURN: f64 = std::f64::consts::PI - 1e-3;

/// Corners straighter than this (radians) need no arc.
const MIN_TURN: f64 = 1e-9;

/// Edges shorter than this (radians) are dropped as repeated waypoints.
const MIN_EDGE: f64 = 1e-12;

/// The turning angle at each interior waypoint of `waypoints` (radians; 0 straight on, pi
/// straight back), after dropping repeated waypoints.
pub fn turns(waypoints: &[Vec<f64>]) -> Vec<f64> {
    let w = distinct(waypoints);
    w.windows(3)
        .map(|t| {
            let (a, _) = unit(&t[0], &t[1]);
            let (b, _) = unit(&t[1], &t[2]);
            dot(&a, &b).clamp(-1.0, 1.0).acos()
        })
        .collect()
}

/// Whether `b` repeats waypoint `a` (closer than an edge can be).
pub fn repeats(a: &[f64], b: &[f64]) -> bool {
    dist(a, b) <= MIN_EDGE
}

/// `waypoints` without consecutive repeats.
pub fn distinct(waypoints: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let mut out: Vec<Vec<f64>> = Vec::with_capacity(waypoints.len());
    for w in waypoints {
        if out.last().is_none_or(|l| !repeats(l, w)) {
            out.push(w.clone());
        }
    }
    out
}

impl BlendedPath {
    /// The path through `waypoints` (distinct consecutive points, at least two), each interior
    /// corner `k` (at `waypoints[k + 1]`) blended to within `deviation[k]` (radians, > 0) of it.
    /// A corner turning more than `MAX_TURN` (pi - 1e-3 rad) must not be asked for: it cannot be
    /// blended.
    pub fn new(waypoints: &[Vec<f64>], deviation: &[f64]) -> Self {
        assert!(waypoints.len() >= 2 && deviation.len() == waypoints.len() - 2);
        let edges: Vec<(Vec<f64>, f64)> =
            waypoints.windows(2).map(|w| unit(&w[0], &w[1])).collect();
        // the cut of each corner: distance from the corner to where its arc meets each edge
        let cut: Vec<f64> = (0..deviation.len())
            .map(|k| {
                let ((y1, l1), (y2, l2)) = (&edges[k], &edges[k + 1]);
                let alpha = dot(y1, y2).clamp(-1.0, 1.0).acos();
                if alpha < MIN_TURN {
                    return 0.0;
                }
                let half = alpha / 2.0;
                let by_deviation = deviation[k] * half.sin() / (1.0 - half.cos());
                (l1 / 2.0).min(l2 / 2.0).min(by_deviation)
            })
            .collect();
        let mut path = Self {
            pieces: Vec::new(),
            starts: vec![0.0],
            origins: Vec::new(),
            end: waypoints[waypoints.len() - 1].clone(),
        };
        for (k, (dir, len)) in edges.iter().enumerate() {
            let before = if k == 0 { 0.0 } else { cut[k - 1] };
            let after = cut.get(k).copied().unwrap_or(0.0);
            let from = axpy(&waypoints[k], before, dir);
            path.push(
                Piece::Line {
                    from,
                    dir: dir.clone(),
                },
                len - before - after,
                Origin::Edge(k),
            );
            if after > 0.0 {
                let (arc, length) = arc(&waypoints[k + 1], dir, &edges[k + 1].0, after);
                path.push(arc, length, Origin::Corner(k));
            }
        }
        path
    }

    fn push(&mut self, piece: Piece, length: f64, origin: Origin) {
        if length > MIN_EDGE {
            let s = self.length() + length;
            self.pieces.push(piece);
            self.origins.push(origin);
            self.starts.push(s);
        }
    }

    /// Total length (joint-space radians).
    pub fn length(&self) -> f64 {
        self.starts[self.starts.len() - 1]
    }

    /// The pieces, each with its range of `s` and its origin.
    pub(crate) fn pieces(&self) -> impl Iterator<Item = (&Piece, Range<f64>, Origin)> {
        self.pieces
            .iter()
            .zip(self.starts.windows(2))
            .zip(&self.origins)
            .map(|((p, s), o)| (p, s[0]..s[1], *o))
    }

    /// Index of the piece holding `s` (the later one at a boundary).
    fn piece_at(&self, s: f64) -> usize {
        (self.starts.partition_point(|&b| b <= s).max(1) - 1).min(self.pieces.len() - 1)
    }

    /// The configuration, the tangent `dq/ds` and the curvature vector `d2q/ds2` at `s`.
    pub fn eval(&self, s: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let i = self.piece_at(s);
        let local = (s - self.starts[i]).clamp(0.0, self.starts[i + 1] - self.starts[i]);
        eval_piece(&self.pieces[i], local)
    }

    /// The last waypoint, exactly (evaluating at the length may round).
    pub fn end(&self) -> &[f64] {
        &self.end
    }

    /// The configuration at `s`.
    pub fn at(&self, s: f64) -> Vec<f64> {
        self.eval(s).0
    }
}

/// Position, tangent and curvature vector of `piece` at `s` from its start.
pub fn eval_piece(piece: &Piece, s: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    match piece {
        Piece::Line { from, dir } => (axpy(from, s, dir), dir.clone(), vec![0.0; dir.len()]),
        Piece::Arc { center, x, y, r } => {
            let (sn, cs) = (s / r).sin_cos();
            let q = (0..center.len())
                .map(|j| center[j] + r * (x[j] * cs + y[j] * sn))
                .collect();
            let d = (0..center.len()).map(|j| -x[j] * sn + y[j] * cs).collect();
            let dd = (0..center.len())
                .map(|j| -(x[j] * cs + y[j] * sn) / r)
                .collect();
            (q, d, dd)
        }
    }
}

/// The arc blending the corner at `q` between unit directions `y1` (in) and `y2` (out), meeting
/// each edge at distance `cut` from the corner; with its length.
fn arc(q: &[f64], y1: &[f64], y2: &[f64], cut: f64) -> (Piece, f64) {
    let alpha = dot(y1, y2).clamp(-1.0, 1.0).acos();
    let half = alpha / 2.0;
    let r = cut / half.tan();
    // the centre lies along the bisector of the inner angle
    let (bisector, _) = unit(y1, y2);
    let center = axpy(q, r / half.cos(), &bisector);
    let meet = axpy(q, -cut, y1);
    let (x, _) = unit(&center, &meet);
    let piece = Piece::Arc {
        center,
        x,
        y: y1.to_vec(),
        r,
    };
    (piece, r * alpha)
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// The unit vector from `a` to `b`, and the distance.
fn unit(a: &[f64], b: &[f64]) -> (Vec<f64>, f64) {
    let d = dist(a, b);
    (a.iter().zip(b).map(|(x, y)| (y - x) / d).collect(), d)
}

/// `a + t d`.
fn axpy(a: &[f64], t: f64, d: &[f64]) -> Vec<f64> {
    a.iter().zip(d).map(|(x, y)| x + t * y).collect()
}

/// The distance from `p` to the polyline through `waypoints`.
pub fn distance_to_polyline(p: &[f64], waypoints: &[Vec<f64>]) -> f64 {
    waypoints
        .windows(2)
        .map(|w| {
            let (d, len) = unit(&w[0], &w[1]);
            let rel: Vec<f64> = p.iter().zip(&w[0]).map(|(x, y)| x - y).collect();
            let t = dot(&rel, &d).clamp(0.0, len);
            dist(p, &axpy(&w[0], t, &d))
        })
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn zigzag() -> Vec<Vec<f64>> {
        vec![
            vec![0.0, 0.0, 0.0],
            vec![1.0, 0.0, 0.2],
            vec![1.0, 1.0, 0.0],
            vec![1.1, 1.05, 0.0],
            vec![0.0, 2.0, 0.5],
        ]
    }

    #[test]
    fn tangent_is_continuous_and_unit_and_the_ends_are_kept() {
        let w = zigzag();
        let p = BlendedPath::new(&w, &[0.1, 0.05, 0.2]);
        assert!(p.pieces().count() > 4, "every corner got an arc");
        let n = 20_000;
        let mut last: Option<(Vec<f64>, Vec<f64>)> = None;
        for k in 0..=n {
            let s = p.length() * k as f64 / n as f64;
            let (q, d, _) = p.eval(s);
            assert!((dot(&d, &d) - 1.0).abs() < 1e-12);
            if let Some((lq, ld)) = last {
                let step = p.length() / n as f64;
                assert!(
                    dist(&lq, &q) <= step * (1.0 + 1e-9),
                    "position jumps at {s}"
                );
                assert!(dist(&ld, &d) < 0.05, "tangent jumps at {s}");
            }
            last = Some((q, d));
        }
        assert!(dist(&p.at(0.0), &w[0]) < 1e-12);
        assert!(dist(&p.at(p.length()), &w[4]) < 1e-12);
    }

    #[test]
    fn deviation_from_the_polyline_stays_within_the_bound() {
        let w = zigzag();
        for delta in [0.01, 0.1, 1.0] {
            let p = BlendedPath::new(&w, &[delta; 3]);
            let worst = (0..=5000)
                .map(|k| distance_to_polyline(&p.at(p.length() * k as f64 / 5000.0), &w))
                .fold(0.0, f64::max);
            assert!(worst <= delta + 1e-12, "{worst} > {delta}");
            assert!(worst > 0.0);
        }
    }

    #[test]
    fn curvature_matches_the_second_difference() {
        let p = BlendedPath::new(&zigzag(), &[0.1, 0.05, 0.2]);
        let h = 1e-4;
        for (piece, range, _) in p.pieces() {
            let s = 0.5 * (range.start + range.end);
            let (a, b, c) = (p.at(s - h), p.at(s), p.at(s + h));
            let (_, _, dd) = p.eval(s);
            for j in 0..3 {
                let fd = (a[j] - 2.0 * b[j] + c[j]) / (h * h);
                assert!((fd - dd[j]).abs() < 1e-4, "{piece:?}: {fd} vs {}", dd[j]);
            }
        }
    }

    #[test]
    fn straight_corners_get_no_arc_and_turns_are_measured() {
        let w = vec![
            vec![0.0, 0.0],
            vec![1.0, 0.0],
            vec![2.0, 0.0],
            vec![2.0, 1.0],
        ];
        let p = BlendedPath::new(&w, &[0.1, 0.1]);
        let origins: Vec<Origin> = p.pieces().map(|(_, _, o)| o).collect();
        assert_eq!(
            origins,
            [
                Origin::Edge(0),
                Origin::Edge(1),
                Origin::Corner(1),
                Origin::Edge(2)
            ]
        );
        let t = turns(&[w[0].clone(), w[1].clone(), w[1].clone(), w[3].clone()]);
        assert_eq!(t.len(), 1);
        assert!((t[0] - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
    }
}
