//! One motion between two stops (the start, the grasp, the release, the end), made of several
//! planned stretches, blended and timed.
//!
//! The stretches' waypoints become one polyline. Each corner is blended within a deviation bound
//! ([`super::blend`]): `blend_deviation` between RRT waypoints and where an RRT path meets a
//! Cartesian line, and inside a Cartesian line the bound that keeps every point of the arm
//! within `max_deviation` of the unblended path. Each blend is then checked densely in the settings of the stretches it
//! joins; a blend that is not free is tried at a quarter of its deviation, down to
//! [`MIN_DEVIATION`], below which the corner is not blended and the arm stops there, on the path
//! that was planned and verified. A corner turning almost straight back is always a stop. The
//! blended path is timed time-optimally ([`super::toppra`]) from rest to rest at each stop.

use super::blend::{self, BlendedPath, MAX_TURN, Origin};
use super::timing::{JointLimits, Trajectory};
use super::{Blocked, Setting, Validity};
use crate::collision::CollisionWorld;
use crate::planning::toppra::time_optimal;

/// Blends smaller than this (radians) are not worth their check: the corner becomes a stop.
pub const MIN_DEVIATION: f64 = 1e-4;

/// One planned stretch of a motion.
pub struct Stretch<'a> {
    /// Waypoints; the first is the previous stretch's last (or where the motion starts).
    pub path: &'a [Vec<f64>],
    /// Settings the stretch is free in.
    pub settings: &'a [Setting],
    /// Its corners' deviation bound (radians).
    pub deviation: f64,
}

/// What a timed motion needs from the plan.
pub struct Timing<'a> {
    /// The collision world the timed path is re-checked in.
    pub world: &'a CollisionWorld,
    /// The collision margin, metres.
    pub margin: f64,
    /// Per-joint velocity and acceleration limits for the time parameterisation.
    pub limits: &'a JointLimits,
    /// The dense check's resolution (radians of path between checked configurations).
    pub resolution: f64,
    /// Seconds between output points.
    pub period: f64,
}

/// The deviation bound that keeps every point of the arm within `distance` (m) of the unblended
/// path, for joint reaches `reach` (m per radian; see [`crate::planning::Validity::reach`]): a
/// joint-space step `dq` moves no point farther than `sum reach_j |dq_j| <= |reach| |dq|`.
pub fn deviation_for_distance(distance: f64, reach: &[f64]) -> f64 {
    distance / reach.iter().map(|r| r * r).sum::<f64>().sqrt()
}

/// Appends the motion through `stretches` to `traj` (which stands at the first stretch's first
/// waypoint), and returns when each stretch ends along it.
pub fn append_motion(timing: &Timing, traj: &mut Trajectory, stretches: &[Stretch]) -> Vec<f64> {
    let (waypoints, owner, ends) = polyline(stretches);
    let turns = blend::turns(&waypoints);
    let mut deviation: Vec<f64> = turns
        .iter()
        .enumerate()
        .map(|(k, &turn)| {
            // inside a stretch its own bound; where two meet, the looser: a Cartesian line's
            // bound holds its middle to the line, and a junction blend cuts at most half of the
            // line's edge next to it, at its far end from the grasp
            let (a, b) = (owner[k], owner[k + 1]);
            let d = if a == b {
                stretches[a].deviation
            } else {
                stretches[a].deviation.max(stretches[b].deviation)
            };
            if turn > MAX_TURN || d < MIN_DEVIATION {
                0.0
            } else {
                d
            }
        })
        .collect();
    // shrink the blends that are not free until every one is; an arc depends only on its own
    // corner's deviation and edges, so one found free stays free. The arcs are the finished
    // plan's motion: the exact check, never the pre-pass, clears them
    let mut pending = vec![true; deviation.len()];
    let mut checkers: Vec<Vec<Validity>> = stretches
        .iter()
        .map(|st| {
            (st.settings.iter())
                .map(|s| s.exact_validity(timing.world, timing.margin))
                .collect()
        })
        .collect();
    let parts = loop {
        let parts = split_at_stops(&waypoints, &deviation);
        let blocked: Vec<usize> = parts
            .iter()
            .flat_map(|(first, path)| {
                blocked_corners(timing, *first, path, &mut checkers, &owner, &pending)
            })
            .collect();
        pending.iter_mut().for_each(|p| *p = false);
        if blocked.is_empty() {
            break parts;
        }
        for k in blocked {
            deviation[k] /= 4.0;
            if deviation[k] < MIN_DEVIATION {
                deviation[k] = 0.0;
            }
            pending[k] = true;
        }
    };
    let mut waypoint_time = vec![traj.duration(); waypoints.len()];
    for (first, path) in &parts {
        let t0 = traj.duration();
        let profile = time_optimal(path, &timing.limits.velocity, &timing.limits.acceleration);
        let at = waypoint_positions(path);
        for (local, s) in at.iter().enumerate() {
            // the end exactly where the motion comes to rest
            waypoint_time[first + local] = t0
                + if local + 1 == at.len() {
                    profile.duration()
                } else {
                    profile.time_at(*s)
                };
        }
        traj.follow(path, &profile, timing.period);
    }
    ends.iter().map(|&i| waypoint_time[i]).collect()
}

/// A joint path free in `settings`, timed as the pick and place times its motions: blended within
/// `deviation` (radians) where the blends are free, time-optimal under `timing.limits`, from
/// rest at its first waypoint to rest at its last, with the jaw at `jaw` throughout.
pub fn time_path(
    timing: &Timing,
    path: &[Vec<f64>],
    settings: &[Setting],
    deviation: f64,
    jaw: f64,
) -> Trajectory {
    let names = timing.world.chain.joint_names();
    let mut traj = Trajectory::new(names, &path[0], jaw);
    let stretch = Stretch {
        path,
        settings,
        deviation,
    };
    append_motion(timing, &mut traj, &[stretch]);
    traj
}

/// The stretches' waypoints with repeats dropped, the stretch each edge belongs to, and the
/// index of each stretch's last waypoint.
fn polyline(stretches: &[Stretch]) -> (Vec<Vec<f64>>, Vec<usize>, Vec<usize>) {
    let mut waypoints: Vec<Vec<f64>> = Vec::new();
    let mut owner = Vec::new();
    let mut ends = Vec::with_capacity(stretches.len());
    for (i, st) in stretches.iter().enumerate() {
        for q in st.path {
            if waypoints.last().is_none_or(|l| !blend::repeats(l, q)) {
                if !waypoints.is_empty() {
                    owner.push(i);
                }
                waypoints.push(q.clone());
            }
        }
        ends.push(waypoints.len().saturating_sub(1));
    }
    (waypoints, owner, ends)
}

/// The parts of the polyline between stops (corners of deviation 0), each as the index of its
/// first waypoint and its blended path.
fn split_at_stops(waypoints: &[Vec<f64>], deviation: &[f64]) -> Vec<(usize, BlendedPath)> {
    let mut parts = Vec::new();
    let mut first = 0;
    for k in 0..=deviation.len() {
        // corner k is at waypoint k + 1; the last part ends at the last waypoint
        let stop = k == deviation.len() || deviation[k] == 0.0;
        if stop && waypoints.len() > 1 {
            let last = k + 1;
            let path = BlendedPath::new(&waypoints[first..=last], &deviation[first..last - 1]);
            parts.push((first, path));
            first = last;
        }
    }
    parts
}

/// The `pending` corners of the part starting at waypoint `first` whose blends are not free in
/// the settings of the stretches they join (`checkers`, one per setting of each stretch),
/// numbered over the whole polyline.
fn blocked_corners(
    timing: &Timing,
    first: usize,
    path: &BlendedPath,
    checkers: &mut [Vec<Validity>],
    owner: &[usize],
    pending: &[bool],
) -> Vec<usize> {
    let mut out = Vec::new();
    for (_, range, origin) in path.pieces() {
        let Origin::Corner(c) = origin else { continue };
        let k = first + c;
        if !pending[k] {
            continue;
        }
        // the stretches the corner joins, and any empty one between them that ends there
        let blocked = checkers[owner[k]..=owner[k + 1]]
            .iter_mut()
            .flatten()
            .any(|v| stretch_blocked(v, path, range.clone(), timing.resolution).is_some());
        if blocked {
            out.push(k);
        }
    }
    out
}

/// The first reason the stretch of `path` over `range` is not free for `v`, if any, checked
/// every `resolution` of path length (no joint moves farther between two checks).
fn stretch_blocked(
    v: &mut Validity,
    path: &BlendedPath,
    range: std::ops::Range<f64>,
    resolution: f64,
) -> Option<Blocked> {
    let n = ((range.end - range.start) / resolution).ceil().max(1.0) as usize;
    (0..=n).find_map(|k| {
        let s = range.start + (range.end - range.start) * k as f64 / n as f64;
        v.blocked(&path.at(s))
    })
}

/// Where along `path` each of its waypoints is passed: the start, each corner (the middle of
/// its arc, or where its two lines meet), the end.
fn waypoint_positions(path: &BlendedPath) -> Vec<f64> {
    let mut out = vec![0.0];
    let pieces: Vec<_> = path.pieces().collect();
    for (i, (_, range, origin)) in pieces.iter().enumerate() {
        match origin {
            Origin::Corner(_) => out.push(0.5 * (range.start + range.end)),
            Origin::Edge(e) => {
                // an unblended corner: where this edge's line ends and the next edge's begins
                let next = pieces.get(i + 1).map(|p| p.2);
                if matches!(next, Some(Origin::Edge(f)) if f == e + 1) {
                    out.push(range.end);
                }
            }
        }
    }
    out.push(path.length());
    out
}
