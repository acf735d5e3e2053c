//! Time parameterisation of a joint path: along each straight edge a trapezoidal velocity profile
//! (triangular when the edge is too short to reach full speed), one profile for all joints so that
//! they start and stop together and the motion stays on the edge; the arm stops at every waypoint.
//!
//! The result is shaped like ROS `trajectory_msgs/JointTrajectory`: joint names and timed points
//! (`t` seconds from the start, `q` radians, `qd` radians per second).

use std::io::Write;

use serde::{Deserialize, Serialize};

/// One timed point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrajPoint {
    /// Seconds since the start of the trajectory.
    pub t: f64,
    /// Joint values, chain order (rad).
    pub q: Vec<f64>,
    /// Joint velocities (rad/s), when known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub qd: Option<Vec<f64>>,
}

/// Joint names and timed points; between two points each joint moves at constant acceleration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    pub joint_names: Vec<String>,
    pub points: Vec<TrajPoint>,
}

/// Per-joint velocity (rad/s) and acceleration (rad/s^2) limits.
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimits {
    pub velocity: Vec<f64>,
    pub acceleration: Vec<f64>,
}

impl Trajectory {
    /// A trajectory standing at `q` at time 0.
    pub fn new(joint_names: Vec<String>, q: &[f64]) -> Self {
        Self {
            points: vec![TrajPoint {
                t: 0.0,
                q: q.to_vec(),
                qd: Some(vec![0.0; q.len()]),
            }],
            joint_names,
        }
    }

    /// A trajectory along `path` (at least one waypoint), stopping at each waypoint.
    pub fn from_path(joint_names: Vec<String>, path: &[Vec<f64>], limits: &JointLimits) -> Self {
        let mut t = Self::new(joint_names, &path[0]);
        t.extend_path(&path[1..], limits);
        t
    }

    /// Seconds from the first point to the last.
    pub fn duration(&self) -> f64 {
        self.points.last().map_or(0.0, |p| p.t)
    }

    /// The last point's configuration.
    pub fn last_q(&self) -> &[f64] {
        &self.points[self.points.len() - 1].q
    }

    /// Moves from the last point through each waypoint in turn, stopping at each.
    pub fn extend_path(&mut self, waypoints: &[Vec<f64>], limits: &JointLimits) {
        for w in waypoints {
            self.move_to(w, limits);
        }
    }

    /// Stands still for `seconds` (while the jaw moves, say).
    pub fn wait(&mut self, seconds: f64) {
        if seconds > 0.0 {
            let q = self.last_q().to_vec();
            self.push(seconds, q, vec![0.0; self.joint_names.len()]);
        }
    }

    fn push(&mut self, dt: f64, q: Vec<f64>, qd: Vec<f64>) {
        let t = self.duration() + dt;
        self.points.push(TrajPoint { t, q, qd: Some(qd) });
    }

    /// One straight edge from the last point to `b`, from rest to rest.
    fn move_to(&mut self, b: &[f64], limits: &JointLimits) {
        let a = self.last_q().to_vec();
        let d: Vec<f64> = b.iter().zip(&a).map(|(y, x)| y - x).collect();
        // the path parameter s runs 0 to 1; joint j moves d_j s, so its speed is |d_j| s'
        let (mut vmax, mut amax) = (f64::INFINITY, f64::INFINITY);
        for ((dj, v), acc) in d.iter().zip(&limits.velocity).zip(&limits.acceleration) {
            if dj.abs() > 0.0 {
                vmax = vmax.min(v / dj.abs());
                amax = amax.min(acc / dj.abs());
            }
        }
        if !vmax.is_finite() {
            return; // no motion
        }
        let at = |s: f64| {
            a.iter()
                .zip(&d)
                .map(|(x, dj)| x + s * dj)
                .collect::<Vec<_>>()
        };
        let speed = |sd: f64| d.iter().map(|dj| dj * sd).collect::<Vec<_>>();
        let zero = vec![0.0; a.len()];
        // braking mirrors the acceleration
        if vmax * vmax / amax >= 1.0 {
            // triangular: accelerate to the midpoint, then brake
            let ta = (1.0 / amax).sqrt();
            self.push(ta, at(0.5), speed(amax * ta));
            self.push(ta, b.to_vec(), zero);
        } else {
            let ta = vmax / amax;
            let sa = 0.5 * vmax * ta;
            let cruise = (1.0 - 2.0 * sa) / vmax;
            self.push(ta, at(sa), speed(vmax));
            self.push(cruise, at(1.0 - sa), speed(vmax));
            self.push(ta, b.to_vec(), zero);
        }
    }

    /// Writes `t,<joint names>` and one row per point.
    pub fn write_csv<W: Write>(&self, mut w: W) -> std::io::Result<()> {
        writeln!(w, "t,{}", self.joint_names.join(","))?;
        for p in &self.points {
            write!(w, "{}", p.t)?;
            for v in &p.q {
                write!(w, ",{v}")?;
            }
            writeln!(w)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> JointLimits {
        JointLimits {
            velocity: vec![1.0, 2.0],
            acceleration: vec![2.0, 2.0],
        }
    }

    /// Every interval's mean velocity and velocity change within the limits.
    fn within_limits(t: &Trajectory, l: &JointLimits) {
        for w in t.points.windows(2) {
            let dt = w[1].t - w[0].t;
            assert!(dt > 0.0);
            for j in 0..2 {
                let v = (w[1].q[j] - w[0].q[j]) / dt;
                assert!(v.abs() <= l.velocity[j] + 1e-9, "{v}");
                let qd = (w[0].qd.as_ref().unwrap()[j], w[1].qd.as_ref().unwrap()[j]);
                assert!(qd.1.abs() <= l.velocity[j] + 1e-9);
                assert!(((qd.1 - qd.0) / dt).abs() <= l.acceleration[j] + 1e-9);
                // constant acceleration: the mean velocity is the mean of the end velocities
                assert!((v - 0.5 * (qd.0 + qd.1)).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn long_edge_is_trapezoidal_and_short_one_triangular() {
        let l = limits();
        let t = Trajectory::from_path(
            vec!["a".into(), "b".into()],
            &[vec![0.0, 0.0], vec![3.0, 0.5], vec![3.1, 0.5]],
            &l,
        );
        // 0 -> 3 at 1 rad/s, 2 rad/s^2: 0.5 s up, 2.5 s cruise, 0.5 s down
        assert_eq!(t.points.len(), 1 + 3 + 2);
        assert!((t.points[3].t - 3.5).abs() < 1e-12);
        // 0.1 rad: triangular, 2 sqrt(0.1 / 2) s
        assert!((t.duration() - 3.5 - 2.0 * 0.05f64.sqrt()).abs() < 1e-12);
        within_limits(&t, &l);
        assert_eq!(t.last_q(), &[3.1, 0.5]);
    }

    #[test]
    fn json_and_csv_shapes() {
        let mut t = Trajectory::from_path(
            vec!["a".into(), "b".into()],
            &[vec![0.0, 0.0], vec![1.0, 1.0]],
            &limits(),
        );
        t.wait(0.5);
        let j: serde_json::Value = serde_json::to_value(&t).unwrap();
        assert_eq!(j["joint_names"][1], "b");
        assert_eq!(j["points"][0]["t"], 0.0);
        assert_eq!(j["points"][0]["q"].as_array().unwrap().len(), 2);
        let mut csv = Vec::new();
        t.write_csv(&mut csv).unwrap();
        let csv = String::from_utf8(csv).unwrap();
        assert!(csv.starts_with("t,a,b\n0,0,0\n"), "{csv}");
        assert_eq!(csv.lines().count(), 1 + t.points.len());
    }
}
