//! Timed trajectories shaped like ROS `trajectory_msgs/JointTrajectory`, with the gripper's
//! commanded opening in every point and its commands as timed events.
//!
//! Each point has `positions` (rad), `velocities` (rad/s), `accelerations` (rad/s^2) in the order
//! of `joint_names`, `time_from_start` as a `builtin_interfaces/Duration` (`sec`, `nanosec`), a
//! plain `t` in seconds for scripts, and `gripper`: the commanded jaw opening (m). `events` lists
//! the gripper commands (`open`, `close`) and the moments the object is taken (`attach`) and let
//! go (`detach`), each with its time and width.

use std::io::Write;

use serde::{Deserialize, Serialize};

use super::blend::BlendedPath;
use super::toppra::Profile;

/// `builtin_interfaces/Duration`: whole seconds and nanoseconds (`nanosec` < 1e9).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct RosDuration {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds past `sec`, below 1e9.
    pub nanosec: u32,
}

impl RosDuration {
    /// `t` seconds (>= 0), to the nearest nanosecond.
    pub fn from_secs(t: f64) -> Self {
        let ns = (t * 1e9).round() as i64;
        Self {
            sec: (ns / 1_000_000_000) as i32,
            nanosec: (ns % 1_000_000_000) as u32,
        }
    }
}

/// One timed point of a `JointTrajectory`, plus the gripper.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrajPoint {
    /// Joint values, `joint_names` order (rad).
    pub positions: Vec<f64>,
    /// Joint velocities (rad/s).
    pub velocities: Vec<f64>,
    /// Joint accelerations (rad/s^2).
    pub accelerations: Vec<f64>,
    /// `t` as a ROS duration.
    pub time_from_start: RosDuration,
    /// `time_from_start` in seconds.
    pub t: f64,
    /// Commanded jaw opening (m).
    pub gripper: f64,
}

/// What a gripper event does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GripperAction {
    /// Command the jaw to open to `width`.
    Open,
    /// Command the jaw to close to `width` (the grasp).
    Close,
    /// The object is held from here on.
    Attach,
    /// The object rests on the table from here on.
    Detach,
}

/// A gripper command or an attachment change at time `t` (s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GripperEvent {
    /// Time of the event from the trajectory's start, seconds.
    pub t: f64,
    /// What happens.
    pub action: GripperAction,
    /// Jaw opening (m) commanded (`open`, `close`) or held at (`attach`, `detach`).
    pub width: f64,
}

/// Joint names, timed points and gripper events.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// The chain's joint names, base to tip; the order of every point's values.
    pub joint_names: Vec<String>,
    /// The timed points, `t` increasing, from the start configuration to the end of the retreat.
    pub points: Vec<TrajPoint>,
    /// Gripper commands and attachment changes, in time order.
    pub events: Vec<GripperEvent>,
}

/// Per-joint velocity (rad/s) and acceleration (rad/s^2) limits.
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimits {
    /// Maximum joint speed, rad/s, chain order.
    pub velocity: Vec<f64>,
    /// Maximum joint acceleration, rad/s^2, chain order.
    pub acceleration: Vec<f64>,
}

impl Trajectory {
    /// A trajectory standing at `q` with the jaw at `gripper`, at time 0.
    pub fn new(joint_names: Vec<String>, q: &[f64], gripper: f64) -> Self {
        Self {
            points: vec![still(0.0, q.to_vec(), gripper)],
            joint_names,
            events: Vec::new(),
        }
    }

    /// Seconds from the first point to the last.
    pub fn duration(&self) -> f64 {
        self.points.last().map_or(0.0, |p| p.t)
    }

    /// The last point's configuration.
    pub fn last_q(&self) -> &[f64] {
        &self.points[self.points.len() - 1].positions
    }

    /// The last point's commanded jaw opening.
    pub fn last_gripper(&self) -> f64 {
        self.points[self.points.len() - 1].gripper
    }

    /// Follows `path` as `profile` times it, from the last point (at rest, at the path's start),
    /// sampled every `period` seconds and at the end, at the last point's jaw opening.
    pub fn follow(&mut self, path: &BlendedPath, profile: &Profile, period: f64) {
        let (t0, jaw) = (self.duration(), self.last_gripper());
        let end = profile.duration();
        let n = (end / period).ceil() as usize;
        for k in 1..=n {
            let tau = (k as f64 * period).min(end);
            let (s, sd, sdd) = profile.at(tau);
            let (q, d, dd) = path.eval(s);
            let qd = d.iter().map(|x| x * sd).collect();
            let qdd = d
                .iter()
                .zip(&dd)
                .map(|(x, y)| x * sdd + y * sd * sd)
                .collect();
            self.push(t0 + tau, q, qd, qdd, jaw);
        }
        // at rest at the end
        let last = self.points.len() - 1;
        let p = &mut self.points[last];
        p.positions = path.end().to_vec();
        p.velocities.iter_mut().for_each(|v| *v = 0.0);
        p.accelerations.iter_mut().for_each(|v| *v = 0.0);
    }

    /// Stands still for `seconds` while the jaw moves at constant speed to `width`, sampled
    /// every `period`.
    pub fn move_jaw(&mut self, width: f64, seconds: f64, period: f64) {
        let (t0, from, q) = (self.duration(), self.last_gripper(), self.last_q().to_vec());
        if seconds <= 0.0 {
            let last = self.points.len() - 1;
            self.points[last].gripper = width;
            return;
        }
        let n = (seconds / period).ceil() as usize;
        for k in 1..=n {
            let f = (k as f64 / n as f64).min(1.0);
            let p = still(t0 + f * seconds, q.clone(), from + f * (width - from));
            self.points.push(p);
        }
    }

    /// Adds a gripper event at the current end of the trajectory.
    pub fn event(&mut self, action: GripperAction, width: f64) {
        self.events.push(GripperEvent {
            t: self.duration(),
            action,
            width,
        });
    }

    fn push(&mut self, t: f64, q: Vec<f64>, qd: Vec<f64>, qdd: Vec<f64>, gripper: f64) {
        self.points.push(TrajPoint {
            positions: q,
            velocities: qd,
            accelerations: qdd,
            time_from_start: RosDuration::from_secs(t),
            t,
            gripper,
        });
    }

    /// Joint values and jaw opening at `t`, interpolated between points by cubic Hermite on
    /// positions and velocities (the points are dense enough that this stays on the path to
    /// well under a millimetre); clamped to the trajectory's span.
    pub fn state_at(&self, t: f64) -> (Vec<f64>, f64) {
        let pts = &self.points;
        let k = pts.partition_point(|p| p.t <= t).clamp(1, pts.len()) - 1;
        let Some(b) = pts.get(k + 1) else {
            return (pts[k].positions.clone(), pts[k].gripper);
        };
        let a = &pts[k];
        let h = b.t - a.t;
        let f = ((t - a.t) / h).clamp(0.0, 1.0);
        let (f2, f3) = (f * f, f * f * f);
        let (h00, h10, h01, h11) = (
            2.0 * f3 - 3.0 * f2 + 1.0,
            f3 - 2.0 * f2 + f,
            -2.0 * f3 + 3.0 * f2,
            f3 - f2,
        );
        let q = (0..a.positions.len())
            .map(|j| {
                h00 * a.positions[j]
                    + h10 * h * a.velocities[j]
                    + h01 * b.positions[j]
                    + h11 * h * b.velocities[j]
            })
            .collect();
        (q, a.gripper + f * (b.gripper - a.gripper))
    }

    /// The CSV header: the JSON point's fields, one column per joint for each vector.
    pub fn csv_header(&self) -> String {
        let mut cols = vec![
            "t".to_string(),
            "time_from_start.sec".into(),
            "time_from_start.nanosec".into(),
        ];
        for field in ["positions", "velocities", "accelerations"] {
            cols.extend(self.joint_names.iter().map(|j| format!("{field}.{j}")));
        }
        cols.push("gripper".into());
        cols.join(",")
    }

    /// Writes [`Trajectory::csv_header`] and one row per point.
    pub fn write_csv<W: Write>(&self, mut w: W) -> std::io::Result<()> {
        writeln!(w, "{}", self.csv_header())?;
        for p in &self.points {
            write!(
                w,
                "{},{},{}",
                p.t, p.time_from_start.sec, p.time_from_start.nanosec
            )?;
            for v in p
                .positions
                .iter()
                .chain(&p.velocities)
                .chain(&p.accelerations)
            {
                write!(w, ",{v}")?;
            }
            writeln!(w, ",{}", p.gripper)?;
        }
        Ok(())
    }
}

/// A point at rest.
fn still(t: f64, q: Vec<f64>, gripper: f64) -> TrajPoint {
    let n = q.len();
    TrajPoint {
        positions: q,
        velocities: vec![0.0; n],
        accelerations: vec![0.0; n],
        time_from_start: RosDuration::from_secs(t),
        t,
        gripper,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::toppra::time_optimal;

    fn sample() -> Trajectory {
        let w = vec![vec![0.0, 0.0], vec![1.0, 0.5], vec![1.0, 1.0]];
        let path = BlendedPath::new(&w, &[0.05]);
        let profile = time_optimal(&path, &[1.0, 1.0], &[2.0, 2.0]);
        let mut t = Trajectory::new(vec!["a".into(), "b".into()], &w[0], 0.08);
        t.event(GripperAction::Open, 0.08);
        t.follow(&path, &profile, 0.01);
        t.event(GripperAction::Close, 0.03);
        t.move_jaw(0.03, 0.5, 0.01);
        t.event(GripperAction::Attach, 0.03);
        t
    }

    #[test]
    fn points_are_timed_in_order_and_end_at_rest() {
        let t = sample();
        for w in t.points.windows(2) {
            assert!(w[1].t > w[0].t);
            assert!(w[1].t - w[0].t <= 0.01 + 1e-12);
        }
        let end = t.points.last().unwrap();
        assert_eq!(end.positions, vec![1.0, 1.0]);
        assert!(end.velocities.iter().all(|v| *v == 0.0));
        assert_eq!(end.gripper, 0.03);
        for p in &t.points {
            let d = p.time_from_start;
            assert!(d.nanosec < 1_000_000_000);
            assert!((d.sec as f64 + d.nanosec as f64 * 1e-9 - p.t).abs() < 1e-9);
        }
    }

    #[test]
    fn state_at_passes_through_the_points() {
        let t = sample();
        for p in &t.points {
            let (q, g) = t.state_at(p.t);
            assert!(
                q.iter()
                    .zip(&p.positions)
                    .all(|(a, b)| (a - b).abs() < 1e-12)
            );
            assert!((g - p.gripper).abs() < 1e-12);
        }
    }

    #[test]
    fn json_and_csv_shapes() {
        let t = sample();
        let j: serde_json::Value = serde_json::to_value(&t).unwrap();
        assert_eq!(j["joint_names"][1], "b");
        let p = &j["points"][3];
        for field in ["positions", "velocities", "accelerations"] {
            assert_eq!(p[field].as_array().unwrap().len(), 2, "{field}");
        }
        assert!(p["time_from_start"]["sec"].is_u64());
        assert!(p["time_from_start"]["nanosec"].is_u64());
        assert!(p["t"].is_f64() && p["gripper"].is_f64());
        assert_eq!(j["events"][1]["action"], "close");
        let back: Trajectory = serde_json::from_value(j).unwrap();
        assert_eq!(back, t);
        let mut csv = Vec::new();
        t.write_csv(&mut csv).unwrap();
        let csv = String::from_utf8(csv).unwrap();
        assert!(
            csv.starts_with(
                "t,time_from_start.sec,time_from_start.nanosec,positions.a,positions.b,\
                 velocities.a,velocities.b,accelerations.a,accelerations.b,gripper\n0,0,0,0,0,"
            ),
            "{csv}"
        );
        assert_eq!(csv.lines().count(), 1 + t.points.len());
    }
}
