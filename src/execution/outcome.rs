//! What an execution did, and why it failed when it did.

use serde::{Deserialize, Serialize};

use super::options::Tolerance;
use crate::math::{Iso, iso_to_array};
use crate::physics::tilt_deg;

/// Why an execution failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Failure {
    /// The object left the fingers while it was held.
    Dropped,
    /// The object moved in the hand while it was held, and came to rest off its goal.
    Slipped,
    /// The object came to rest tilted off its goal placement: it toppled at the release or
    /// after.
    KnockedOver,
    /// An arm link, the palm, or a finger away from the grasp touched the object, and it came to
    /// rest off its goal.
    PushedByArm,
    /// The object was still moving when the settling time ran out.
    DidNotSettle,
    /// It came to rest off its goal with none of the above to blame (it slid when let go).
    OffGoal,
    /// The simulation blew up (non-finite velocities or quarantined bodies).
    Diverged,
    /// There was no plan to execute: the object stays where it was.
    NotPlanned,
}

/// The outcome of one execution, as `execute` prints it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Execution {
    /// The object came to rest within the tolerance of its goal and was never dropped.
    pub executed: bool,
    /// Where the object came to rest (or was when the settling time ran out), world frame,
    /// `[x, y, z, qx, qy, qz, qw]`.
    pub final_pose: [f64; 7],
    /// Distance between the object's centre of mass at rest and at its goal, metres.
    pub position_error_m: f64,
    /// Rotation between the object's orientation at rest and at its goal, degrees.
    pub angle_error_deg: f64,
    /// The largest motion of any corner of the object's bounding box relative to the gripper
    /// while it was held, metres.
    pub slip_m: f64,
    /// Why it failed, when it did.
    pub reason: Option<Failure>,
    /// The failure in words: when it happened and what was involved.
    pub detail: Option<String>,
    /// Simulated seconds, the trajectory and the settling after it.
    pub simulated_s: f64,
}

impl Failure {
    /// The failure's name as the JSON output writes it (`dropped`, `pushed_by_arm`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Self::Dropped => "dropped",
            Self::Slipped => "slipped",
            Self::KnockedOver => "knocked_over",
            Self::PushedByArm => "pushed_by_arm",
            Self::DidNotSettle => "did_not_settle",
            Self::OffGoal => "off_goal",
            Self::Diverged => "diverged",
            Self::NotPlanned => "not_planned",
        }
    }
}

/// How far `pose` is from `goal`: the distance between the centres of mass (`com` in the object
/// frame), metres, and the rotation between them, degrees.
fn errors(pose: &Iso, goal: &Iso, com: &nalgebra::Vector3<f64>) -> (f64, f64) {
    let c = nalgebra::Point3::from(*com);
    (
        ((pose * c) - (goal * c)).norm(),
        pose.rotation.angle_to(&goal.rotation).to_degrees(),
    )
}

/// A robot body touching the object where it should not.
#[derive(Debug, Clone, PartialEq)]
pub struct Touch {
    /// Seconds from the trajectory's start.
    pub t: f64,
    /// The body's name (a link, `gripper_palm`, or a finger).
    pub body: String,
}

/// What the run observed, to be judged against the goal.
#[derive(Debug, Clone, PartialEq)]
pub struct Observed {
    /// The object's pose at the end.
    pub final_pose: Iso,
    /// Its centre of mass in its own frame.
    pub com: nalgebra::Vector3<f64>,
    /// It came to rest.
    pub settled: bool,
    /// The simulation diverged.
    pub diverged: bool,
    /// When the fingers lost the object while holding it.
    pub dropped_at: Option<f64>,
    /// The first touch of the object by a robot body away from the grasp.
    pub touch: Option<Touch>,
    /// The largest slip while held (see [`Execution::slip_m`]).
    pub slip: f64,
    /// Simulated seconds.
    pub simulated_s: f64,
}

/// The verdict on `seen` for an object whose goal pose is `goal`.
pub fn judge(seen: &Observed, goal: &Iso, tol: &Tolerance) -> Execution {
    let com = nalgebra::Point3::from(seen.com);
    let position_error_m = ((seen.final_pose * com) - (goal * com)).norm();
    let angle_error_deg = seen
        .final_pose
        .rotation
        .angle_to(&goal.rotation)
        .to_degrees();
    let placed = position_error_m <= tol.position && angle_error_deg <= tol.angle_deg;
    let (reason, detail) = if seen.diverged {
        (
            Some(Failure::Diverged),
            Some("the simulation diverged".into()),
        )
    } else if let Some(t) = seen.dropped_at {
        let d = format!("the fingers lost the object at {t:.2} s");
        (Some(Failure::Dropped), Some(d))
    } else if !seen.settled {
        let d = "the object was still moving when the settling time ran out".to_string();
        (Some(Failure::DidNotSettle), Some(d))
    } else if placed {
        (None, None)
    } else {
        let off = format!(
            "came to rest {:.1} mm and {:.1} deg from the goal",
            1e3 * position_error_m,
            angle_error_deg
        );
        let tilt = tilt_deg(&seen.final_pose, goal);
        if let Some(touch) = &seen.touch {
            let d = format!(
                "{} touched the object at {:.2} s; {off}",
                touch.body, touch.t
            );
            (Some(Failure::PushedByArm), Some(d))
        } else if seen.slip > tol.position {
            let d = format!("slipped {:.1} mm in the hand; {off}", 1e3 * seen.slip);
            (Some(Failure::Slipped), Some(d))
        } else if tilt > tol.angle_deg {
            let d = format!("tilted {tilt:.1} deg off its placement; {off}");
            (Some(Failure::KnockedOver), Some(d))
        } else {
            (Some(Failure::OffGoal), Some(off))
        }
    };
    Execution {
        executed: reason.is_none(),
        final_pose: iso_to_array(&seen.final_pose),
        position_error_m,
        angle_error_deg,
        slip_m: seen.slip,
        reason,
        detail,
        simulated_s: seen.simulated_s,
    }
}

impl Execution {
    /// The line of a task that has no plan (`why` says why not): the object stays at `init`, and
    /// its errors are `init`'s from `goal` (`com`: the centre of mass in the object frame).
    pub fn not_planned(init: &Iso, goal: &Iso, com: &nalgebra::Vector3<f64>, why: &str) -> Self {
        let (position_error_m, angle_error_deg) = errors(init, goal, com);
        Self {
            executed: false,
            final_pose: iso_to_array(init),
            position_error_m,
            angle_error_deg,
            slip_m: 0.0,
            reason: Some(Failure::NotPlanned),
            detail: Some(why.to_string()),
            simulated_s: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{UnitQuaternion, Vector3};

    fn seen(pose: Iso) -> Observed {
        Observed {
            final_pose: pose,
            com: Vector3::new(0.0, 0.0, 0.05),
            settled: true,
            diverged: false,
            dropped_at: None,
            touch: None,
            slip: 0.0,
            simulated_s: 3.0,
        }
    }

    #[test]
    fn names_are_the_json_names() {
        use Failure::*;
        for f in [
            Dropped,
            Slipped,
            KnockedOver,
            PushedByArm,
            DidNotSettle,
            OffGoal,
            Diverged,
            NotPlanned,
        ] {
            assert_eq!(serde_json::to_value(f).unwrap(), f.name());
        }
    }

    #[test]
    fn verdicts_follow_the_tolerance_and_name_the_cause() {
        let goal = Iso::translation(0.1, 0.4, 0.0);
        let tol = Tolerance::default();
        let ok = judge(&seen(Iso::translation(0.105, 0.4, 0.0)), &goal, &tol);
        assert!(ok.executed && ok.reason.is_none(), "{ok:?}");
        assert!((ok.position_error_m - 0.005).abs() < 1e-12);

        let far = Iso::translation(0.13, 0.4, 0.0);
        assert_eq!(
            judge(&seen(far), &goal, &tol).reason,
            Some(Failure::OffGoal)
        );
        let slipped = Observed {
            slip: 0.02,
            ..seen(far)
        };
        assert_eq!(judge(&slipped, &goal, &tol).reason, Some(Failure::Slipped));
        let pushed = Observed {
            touch: Some(Touch {
                t: 1.0,
                body: "Link6".into(),
            }),
            ..slipped.clone()
        };
        let p = judge(&pushed, &goal, &tol);
        assert_eq!(p.reason, Some(Failure::PushedByArm));
        assert!(p.detail.unwrap().contains("Link6"));
        // a touch that did no harm is not a failure
        let harmless = Observed {
            touch: pushed.touch.clone(),
            ..seen(Iso::translation(0.1, 0.4, 0.0))
        };
        assert!(judge(&harmless, &goal, &tol).executed);

        let toppled = Iso::from_parts(
            goal.translation,
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 1.2),
        );
        assert_eq!(
            judge(&seen(toppled), &goal, &tol).reason,
            Some(Failure::KnockedOver)
        );
        // a turn about the vertical is off the goal, not knocked over
        let turned = Iso::from_parts(
            goal.translation,
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.3),
        );
        assert_eq!(
            judge(&seen(turned), &goal, &tol).reason,
            Some(Failure::OffGoal)
        );

        // a drop is a failure even where the object happens to land on its goal
        let dropped = Observed {
            dropped_at: Some(2.0),
            ..seen(goal)
        };
        assert_eq!(judge(&dropped, &goal, &tol).reason, Some(Failure::Dropped));
        let restless = Observed {
            settled: false,
            ..seen(goal)
        };
        assert_eq!(
            judge(&restless, &goal, &tol).reason,
            Some(Failure::DidNotSettle)
        );
    }
}
