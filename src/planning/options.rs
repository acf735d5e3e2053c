//! Planner settings: RRT-Connect, edge checking, the Cartesian segments and the time limits of
//! the trajectory. Angles are radians, lengths metres, times seconds.

use serde::{Deserialize, Serialize};

use super::limits::{DEFAULT_ACCELERATION, DEFAULT_VELOCITY};
use super::timing::JointLimits;

/// A limit for every joint: one value for all, or one per joint in chain order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum JointLimit {
    /// The same limit for every joint.
    All(f64),
    /// One limit per joint, in chain order; its length must be the chain's joint count.
    Each(Vec<f64>),
}

impl JointLimit {
    /// The limit of each of `dof` joints; an error naming `field` when the list has another length.
    pub fn per_joint(&self, dof: usize, field: &'static str) -> Result<Vec<f64>, OptionsError> {
        match self {
            Self::All(v) => Ok(vec![*v; dof]),
            Self::Each(v) if v.len() == dof => Ok(v.clone()),
            Self::Each(v) => Err(OptionsError {
                field,
                message: format!("has {} values, the chain has {dof} joints", v.len()),
            }),
        }
    }

    fn values(&self) -> &[f64] {
        match self {
            Self::All(v) => std::slice::from_ref(v),
            Self::Each(v) => v,
        }
    }
}

/// Everything the planners read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlanningOptions {
    /// RRT extension step: the longest tree edge, Euclidean joint-space distance (rad); each
    /// edge is checked at the resolutions below, whatever its length. The authors used 0.1-0.2.
    /// On 500 free pairs of the quickstart scene 1.0 (the default) plans in half the median
    /// time of 0.2 and an eighth of its 95th percentile (the connect steps reach across a free
    /// region in one check of an edge rather than by a string of short nodes, and the trees
    /// stay small for the nearest-node search), paths as long after shortcutting, and no pair
    /// failed at either (BENCHMARKS.md).
    pub step: f64,
    /// Edge-check resolution: the largest change of any joint between two checked configurations
    /// (rad), so that no thin part is tunnelled through.
    pub resolution: f64,
    /// Edge-check resolution of the RRT's own edges (tree edges, the reduction, shortcutting,
    /// the redundant-waypoint pass) as a distance, when given: no point of the robot, the gripper
    /// or the held object moves more than this (m) between two checked configurations, by a
    /// configuration-independent bound on each joint's reach (the farthest any point it moves
    /// lies from its axis; [`crate::collision::CollisionWorld::joint_reach`]). Wrist motions are
    /// then checked in longer steps than shoulder motions, with no thin part tunnelled through.
    /// `resolution` times the largest reach (the shoulder's) checks a pure shoulder motion as
    /// `resolution` does; since the bound adds every joint's share, a motion of all joints is
    /// checked more finely than at `resolution`. `None` (the default): `resolution`. The
    /// Cartesian segments and the dense re-check keep joint resolutions.
    pub cartesian_resolution: Option<f64>,
    /// Without `cartesian_resolution`, check the RRT's own edges with each joint's step scaled
    /// by its reach: `resolution` for the joint that reaches farthest (the shoulder), and for
    /// each other joint `resolution` times the ratio of that reach to its own (at the Nova2's
    /// open jaw the wrist joints step 0.046, 0.065 and 0.093 rad). So no single joint moves any
    /// point farther between two checks than the shoulder moves its points at `resolution`
    /// (1.9 cm), the guarantee the plain rule gives the shoulder, which checks the wrist up to
    /// 4.7x more finely than that. On by default; off: every joint at `resolution`. The
    /// Cartesian segments and the dense re-check keep joint resolutions.
    pub reach_scaled_resolution: bool,
    /// Whether the RRT's own edges may be certified free by clearance (see
    /// [`crate::planning::Validity::edge_free_certified`]): a stretch of an edge whose end
    /// configurations are far enough from everything is free as a whole, continuously, and is not
    /// sampled; near an obstacle the edge is still checked at `resolution` (or
    /// `cartesian_resolution`); no certified stretch can hide a collision between samples. Off
    /// by default: with every joint at `resolution` it took a median quickstart query from
    /// 1,792 checks to about 1,000 and 0.87-0.91 of the time, but the reach-scaled resolution
    /// samples the wrist so much more sparsely that a clearance (about twice the cost of a
    /// check) rarely pays for itself: 5-15 % slower there with a quarter fewer checks (see
    /// BENCHMARKS.md). Off: every edge at samples only.
    pub certified_edges: bool,
    /// The final check of a finished plan is continuous (see
    /// [`crate::planning::Validity::edge_blocked_continuous`]): every straight edge certified
    /// free between its ends, so no collision hides between samples. This finer resolution
    /// (rad; by default 5x finer, since 0.02 rad at the shoulder moves the fingertips by over
    /// 1 cm) spaces the samples that name the first blocked configuration where an edge is not
    /// free, the samples of the lifting setting (the object touching the table, which no
    /// clearance certifies), and the checks of blends and reduced lines.
    pub verify_resolution: f64,
    /// RRT-Connect's search takes the sphere pre-pass's word, VAMP's way (see
    /// [`crate::planning::Validity::set_spheres_decide`]): a configuration the spheres do not
    /// prove free counts as blocked, without the exact check. Sound (the spheres enclose the
    /// robot), and a query the spheres cannot solve so (an end they do not clear, a passage
    /// they close) is searched again with the exact check deciding. On (the default), it takes
    /// a further tenth off the median query and a third off the 95th percentile on the
    /// quickstart's free pairs; off, the exact check decides what the spheres do not clear.
    /// Only where the pre-pass runs; a finished plan's final checks are exact either way.
    pub spheres_decide: bool,
    /// RRT iterations (samples) per query before giving up.
    pub max_iterations: usize,
    /// Wall time per RRT query before giving up (s).
    pub time_limit: f64,
    /// Random shortcut attempts on each RRT path.
    pub shortcut_iterations: usize,
    /// A random shortcut is checked only when it would shorten the path by at least this share
    /// of its length. Most draws fall on two edges that meet at a shallow angle, where checking
    /// a long edge saves a sliver; on the quickstart scene 0.02 takes a median RRT query's
    /// checks from 1,082 to 763 and leaves its path 0.6 % longer (see BENCHMARKS.md). 0: every
    /// draw is checked.
    pub shortcut_min_gain: f64,
    /// Probability of sampling the other tree's root instead of a random configuration, in [0, 1).
    pub goal_bias: f64,
    /// Pre-grasp and retreat distance back along the gripper's approach axis (m).
    pub approach_distance: f64,
    /// Lift and lower distance along world z (m).
    pub depart_distance: f64,
    /// A Cartesian segment at a grasp (approach or retreat, lift or lower) that does not plan at
    /// its full distance is tried again at half of it, and so on down to this fraction of it:
    /// near the edge of the workspace the pre-grasp 7 cm back can lie beyond reach, or the line
    /// to it cross a singularity, where a shorter line does not. 1: the paper's fixed lines only.
    pub min_line_fraction: f64,
    /// Distance between IK solves along a Cartesian segment (m).
    pub cartesian_step: f64,
    /// Drop the IK solves of a Cartesian segment that a longer straight joint-space edge makes
    /// unnecessary (it keeps the TCP within `max_deviation` of the line, no joint jumping more
    /// than `max_joint_jump`, free at `verify_resolution`): fewer, longer edges that the timing
    /// blends into and out of at speed. On by default; off: every IK solve is a waypoint.
    pub reduce_lines: bool,
    /// The largest change of any joint between two IK solves of a Cartesian segment (rad).
    pub max_joint_jump: f64,
    /// How far the TCP may stray from a Cartesian line between IK solves (m).
    pub max_deviation: f64,
    /// Joint velocity limits (rad/s), each positive and finite: one value for all joints or one
    /// per joint, overriding the robot's. `None` (the default): from the robot
    /// ([`crate::planning::limits::resolve`]: the `joint_limits.yaml`, the URDF, a default).
    pub velocity: Option<JointLimit>,
    /// Joint acceleration limits (rad/s^2), each positive and finite, as `velocity`.
    pub acceleration: Option<JointLimit>,
    /// The share of the velocity limits a trajectory may use, in (0, 1], like MoveIt's
    /// `max_velocity_scaling_factor`. `None` (the default): the `joint_limits.yaml`'s
    /// `default_velocity_scaling_factor`, else 1.
    pub velocity_scaling: Option<f64>,
    /// The share of the acceleration limits a trajectory may use, in (0, 1]. `None` (the
    /// default): the `joint_limits.yaml`'s `default_acceleration_scaling_factor`, else 1.
    pub acceleration_scaling: Option<f64>,
    /// Time the trajectory waits at the grasp and at the release while the jaw moves (s).
    pub jaw_time: f64,
    /// How far (joint-space radians, >= 0) the timed path may cut a corner between two RRT
    /// waypoints, so that the arm sweeps through it without stopping (Kunz and Stilman's
    /// circular blends, as MoveIt's TOTG, whose default `path_tolerance` this is). Each blend is
    /// checked densely and shrunk where it is not free. Cartesian segments blend within the
    /// bound that keeps every point of the arm within `max_deviation` of the line. 0: no blends,
    /// the arm stops at every waypoint.
    pub blend_deviation: f64,
    /// Seconds between two points of the output trajectory, in (0, 1].
    pub sample_period: f64,
    /// Grasp candidates a task may try before it counts as failed.
    pub max_attempts: usize,
    /// For J^R and J^O: once the predicted shared grasps are used up, go on through the other
    /// candidates by joint energy, lowest first (still within `max_attempts`). On by default: a
    /// task whose predicted grasps all fail still has the rest of the candidates, best first,
    /// which over 1,000 bottle tasks takes J^O's S_M from 90.7 to 97.0 % of the tasks that can
    /// succeed (EXPERIMENTS.md). Off: the paper's J, which tries only the predicted set (the
    /// Table I scenarios, to compare with the paper).
    pub energy_fallback: bool,
    /// Seed of the random sampling.
    pub seed: u64,
}

impl Default for PlanningOptions {
    fn default() -> Self {
        Self {
            step: 1.0,
            resolution: 0.02,
            cartesian_resolution: None,
            reach_scaled_resolution: true,
            certified_edges: false,
            verify_resolution: 0.004,
            spheres_decide: true,
            max_iterations: 20_000,
            time_limit: 1.0,
            shortcut_iterations: 15,
            shortcut_min_gain: 0.02,
            goal_bias: 0.1,
            approach_distance: 0.07,
            depart_distance: 0.07,
            min_line_fraction: 0.5,
            cartesian_step: 0.02,
            reduce_lines: true,
            max_joint_jump: 0.35,
            max_deviation: 0.005,
            velocity: None,
            acceleration: None,
            velocity_scaling: None,
            acceleration_scaling: None,
            jaw_time: 0.5,
            blend_deviation: 0.1,
            sample_period: 0.01,
            max_attempts: 50,
            energy_fallback: true,
            seed: 0,
        }
    }
}

/// A planning option out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("planning option '{field}' {message}")]
pub struct OptionsError {
    /// The option's name as written in the scenario's `planning` section, such as
    /// `"cartesian_resolution"`.
    pub field: &'static str,
    /// What is wrong with its value, such as "must be > 0, got -1".
    pub message: String,
}

impl PlanningOptions {
    /// The limits a trajectory keeps, for a chain of `dof` joints: `velocity` and
    /// `acceleration` (a scenario fills them with the robot's, from
    /// [`crate::planning::limits::resolve`]), else the stated defaults
    /// ([`DEFAULT_VELOCITY`], [`DEFAULT_ACCELERATION`]); times the scaling factors (1 when not
    /// given).
    pub fn joint_limits(&self, dof: usize) -> Result<JointLimits, OptionsError> {
        let scaled = |limit: &Option<JointLimit>, default, scaling: Option<f64>, field| {
            let l = limit.clone().unwrap_or(JointLimit::All(default));
            let s = scaling.unwrap_or(1.0);
            l.per_joint(dof, field)
                .map(|v| v.into_iter().map(|x| x * s).collect())
        };
        Ok(JointLimits {
            velocity: scaled(
                &self.velocity,
                DEFAULT_VELOCITY,
                self.velocity_scaling,
                "velocity",
            )?,
            acceleration: scaled(
                &self.acceleration,
                DEFAULT_ACCELERATION,
                self.acceleration_scaling,
                "acceleration",
            )?,
        })
    }

    /// The lengths a Cartesian segment of full length `d` is tried at: `d`, then halves down to
    /// `min_line_fraction * d`.
    pub fn line_lengths(&self, d: f64) -> impl Iterator<Item = f64> + use<> {
        let min = self.min_line_fraction * d * (1.0 - 1e-9);
        std::iter::successors(Some(d), |l| Some(l / 2.0)).take_while(move |&l| l >= min)
    }

    /// Refuses values that are not finite, not positive where a positive value is needed, a
    /// scaling factor outside (0, 1], or a goal bias outside [0, 1).
    pub fn validate(&self) -> Result<(), OptionsError> {
        let positive = [
            ("step", self.step),
            ("resolution", self.resolution),
            ("verify_resolution", self.verify_resolution),
            ("time_limit", self.time_limit),
            ("approach_distance", self.approach_distance),
            ("depart_distance", self.depart_distance),
            ("cartesian_step", self.cartesian_step),
            ("max_joint_jump", self.max_joint_jump),
            ("max_deviation", self.max_deviation),
        ];
        for (field, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(OptionsError {
                    field,
                    message: format!("must be positive and finite, got {v}"),
                });
            }
        }
        if let Some(v) = self.cartesian_resolution
            && !(v.is_finite() && v > 0.0)
        {
            return Err(OptionsError {
                field: "cartesian_resolution",
                message: format!("must be positive and finite, got {v}"),
            });
        }
        for (field, limit) in [
            ("velocity", &self.velocity),
            ("acceleration", &self.acceleration),
        ] {
            if let Some(v) = limit
                .iter()
                .flat_map(|l| l.values())
                .find(|v| !(v.is_finite() && **v > 0.0))
            {
                return Err(OptionsError {
                    field,
                    message: format!("must be positive and finite, got {v}"),
                });
            }
        }
        for (field, v) in [
            ("velocity_scaling", self.velocity_scaling),
            ("acceleration_scaling", self.acceleration_scaling),
        ] {
            if let Some(v) = v
                && !(v > 0.0 && v <= 1.0)
            {
                return Err(OptionsError {
                    field,
                    message: format!("must lie in (0, 1], got {v}"),
                });
            }
        }
        if !(self.jaw_time.is_finite() && self.jaw_time >= 0.0) {
            return Err(OptionsError {
                field: "jaw_time",
                message: format!("must be >= 0 and finite, got {}", self.jaw_time),
            });
        }
        if !(self.blend_deviation.is_finite() && self.blend_deviation >= 0.0) {
            return Err(OptionsError {
                field: "blend_deviation",
                message: format!("must be >= 0 and finite, got {}", self.blend_deviation),
            });
        }
        if !(self.sample_period > 0.0 && self.sample_period <= 1.0) {
            return Err(OptionsError {
                field: "sample_period",
                message: format!("must lie in (0, 1], got {}", self.sample_period),
            });
        }
        if !(self.min_line_fraction > 0.0 && self.min_line_fraction <= 1.0) {
            return Err(OptionsError {
                field: "min_line_fraction",
                message: format!("must lie in (0, 1], got {}", self.min_line_fraction),
            });
        }
        if !(0.0..1.0).contains(&self.shortcut_min_gain) {
            return Err(OptionsError {
                field: "shortcut_min_gain",
                message: format!("must lie in [0, 1), got {}", self.shortcut_min_gain),
            });
        }
        if !(0.0..1.0).contains(&self.goal_bias) {
            return Err(OptionsError {
                field: "goal_bias",
                message: format!("must lie in [0, 1), got {}", self.goal_bias),
            });
        }
        for (field, v) in [
            ("max_iterations", self.max_iterations),
            ("max_attempts", self.max_attempts),
        ] {
            if v == 0 {
                return Err(OptionsError {
                    field,
                    message: "must be at least 1".into(),
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_round_trip() {
        let o = PlanningOptions::default();
        o.validate().unwrap();
        let back: PlanningOptions =
            serde_json::from_str(&serde_json::to_string(&o).unwrap()).unwrap();
        assert_eq!(back, o);
    }

    #[test]
    fn shares_outside_their_range_are_refused() {
        for bad in [-0.1, 1.0, f64::NAN] {
            let o = PlanningOptions {
                shortcut_min_gain: bad,
                ..Default::default()
            };
            assert_eq!(o.validate().unwrap_err().field, "shortcut_min_gain");
        }
    }

    #[test]
    fn limits_read_as_a_scalar_or_a_list() {
        let o: PlanningOptions =
            serde_json::from_str(r#"{"velocity": 2.0, "acceleration": [1, 2, 3]}"#).unwrap();
        let v = o.velocity.unwrap().per_joint(2, "velocity").unwrap();
        assert_eq!(v, vec![2.0, 2.0]);
        let e = o.acceleration.unwrap().per_joint(6, "acceleration");
        assert_eq!(e.unwrap_err().field, "acceleration");
        let o: PlanningOptions = serde_json::from_str("{}").unwrap();
        assert_eq!((o.velocity, o.acceleration), (None, None));
    }

    #[test]
    fn scaling_factors_lie_in_zero_to_one() {
        for (good, bad) in [(1.0, 0.0), (0.1, 1.5), (1e-6, f64::NAN), (0.5, -0.5)] {
            let o = PlanningOptions {
                velocity_scaling: Some(good),
                acceleration_scaling: Some(bad),
                ..Default::default()
            };
            assert_eq!(o.validate().unwrap_err().field, "acceleration_scaling");
            let o = PlanningOptions {
                velocity_scaling: Some(bad),
                ..Default::default()
            };
            assert_eq!(o.validate().unwrap_err().field, "velocity_scaling");
        }
    }

    #[test]
    fn lines_halve_down_to_their_fraction() {
        let lengths = |f: f64| -> Vec<f64> {
            let o = PlanningOptions {
                min_line_fraction: f,
                ..Default::default()
            };
            o.line_lengths(0.08).collect()
        };
        assert_eq!(lengths(1.0), vec![0.08]);
        assert_eq!(lengths(0.5), vec![0.08, 0.04]);
        assert_eq!(lengths(0.3), vec![0.08, 0.04]);
        assert_eq!(lengths(0.25), vec![0.08, 0.04, 0.02]);
        for bad in [0.0, 1.5, f64::NAN] {
            let o = PlanningOptions {
                min_line_fraction: bad,
                ..Default::default()
            };
            assert_eq!(o.validate().unwrap_err().field, "min_line_fraction");
        }
    }

    #[test]
    fn bad_values_name_the_field() {
        let o = PlanningOptions {
            resolution: -0.1,
            ..Default::default()
        };
        assert_eq!(o.validate().unwrap_err().field, "resolution");
        let o = PlanningOptions {
            acceleration: Some(JointLimit::Each(vec![1.0, f64::NAN])),
            ..Default::default()
        };
        assert_eq!(o.validate().unwrap_err().field, "acceleration");
        let e = serde_json::from_str::<PlanningOptions>(r#"{"stepp": 1}"#).unwrap_err();
        assert!(e.to_string().contains("stepp"), "{e}");
    }
}
