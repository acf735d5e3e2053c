//! Playing a trajectory back in a rapier world one physics step at a time, and watching the
//! object while it does.
//!
//! A host that owns the world calls [`Executor::before_step`], steps its world, then calls
//! [`Executor::after_step`]; once the trajectory is over the arm holds its last configuration,
//! so the host can keep stepping while the object settles.

use nalgebra::{Point3, Vector3};
use rapier3d::prelude::{ColliderHandle, PhysicsWorld, RigidBodyHandle};

use super::outcome::{Observed, Touch};
use super::rig::{ArmRig, SQUEEZE};
use crate::geometry::GripperPart;
use crate::math::{Iso, from_parry};
use crate::planning::{GripperAction, Trajectory};

/// Seconds the fingers may lose contact with a held object before it counts as dropped (a pad
/// can chatter for a step or two as the arm turns).
const DROP_TIME: f64 = 0.05;

/// The object in the world: its body, its collider, and the corners of its bounding box in its
/// own frame (what slip is measured on).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlacedObject {
    /// Its rigid body.
    pub body: RigidBodyHandle,
    /// Its collider.
    pub collider: ColliderHandle,
    /// Its centre of mass, in its own frame.
    pub com: Vector3<f64>,
    /// The corners of its bounding box, in its own frame.
    pub corners: [Point3<f64>; 8],
}

/// When the gripper acts along the trajectory, from its events: one window of each kind per
/// grasp (a regrasp plan grasps once per stage).
#[derive(Debug, Clone, PartialEq)]
struct Schedule {
    /// From each `close` event to the end of the release's opening after it: the drives are
    /// commanded [`SQUEEZE`] inside the commanded opening, and the fingers may touch the object.
    grip: Vec<(f64, f64)>,
    /// From each `attach` to the `detach` after it: the object must stay in the hand.
    held: Vec<(f64, f64)>,
}

impl Schedule {
    /// The gripper's schedule; a trajectory without a close or an attach never grips.
    fn of(t: &Trajectory) -> Self {
        let after = |a: GripperAction, from: f64| {
            t.events
                .iter()
                .find(|e| e.action == a && e.t >= from)
                .map(|e| e.t)
        };
        let (mut grip, mut held) = (Vec::new(), Vec::new());
        let mut from = f64::NEG_INFINITY;
        while let (Some(close), Some(attach)) = (
            after(GripperAction::Close, from),
            after(GripperAction::Attach, from),
        ) {
            let detach = after(GripperAction::Detach, attach).unwrap_or(f64::INFINITY);
            // the release opens after the detach; its opening ends where the commanded opening
            // reaches the event's width
            let open = t
                .events
                .iter()
                .find(|e| e.action == GripperAction::Open && e.t >= detach);
            let opened = open.map_or(f64::INFINITY, |e| {
                t.points
                    .iter()
                    .find(|p| p.t >= e.t && (p.gripper - e.width).abs() < 1e-9)
                    .map_or(e.t, |p| p.t)
            });
            grip.push((close, opened));
            held.push((attach, detach));
            // the next grasp closes after this one's release has opened
            if !opened.is_finite() || opened <= from {
                break;
            }
            from = opened.max(attach.max(close) + f64::EPSILON);
        }
        Self { grip, held }
    }

    /// Whether the drives grip at `t`.
    fn gripping(&self, t: f64) -> bool {
        self.grip.iter().any(|&(from, to)| (from..to).contains(&t))
    }

    /// The hold window `t` lies in, if any (its index).
    fn holding(&self, t: f64) -> Option<usize> {
        self.held
            .iter()
            .position(|&(attach, detach)| (attach..=detach).contains(&t))
    }
}

/// A trajectory played back on an [`ArmRig`], with the object watched (see the module
/// documentation).
pub struct Executor {
    rig: ArmRig,
    trajectory: Trajectory,
    object: PlacedObject,
    schedule: Schedule,
    /// Seconds per physics step.
    dt: f64,
    /// Seconds of trajectory played.
    t: f64,
    /// Seconds simulated since the start (the trajectory, then the settling).
    elapsed: f64,
    /// The object in the TCP frame when it was taken, with the hold window it was taken in.
    taken: Option<(usize, Iso)>,
    slip: f64,
    /// Since when the fingers have not touched the held object.
    lost_since: Option<f64>,
    dropped_at: Option<f64>,
    touch: Option<Touch>,
}

impl Executor {
    /// Plays `trajectory` on `rig` in steps of `dt` seconds, watching `object`.
    pub fn new(rig: ArmRig, trajectory: Trajectory, object: PlacedObject, dt: f64) -> Self {
        Self {
            rig,
            schedule: Schedule::of(&trajectory),
            trajectory,
            object,
            dt,
            t: 0.0,
            elapsed: 0.0,
            taken: None,
            slip: 0.0,
            lost_since: None,
            dropped_at: None,
            touch: None,
        }
    }

    /// The rig it drives.
    pub fn rig(&self) -> &ArmRig {
        &self.rig
    }

    /// The object it watches.
    pub fn object(&self) -> &PlacedObject {
        &self.object
    }

    /// Gives the rig back (to take it out of the world, say).
    pub fn into_rig(self) -> ArmRig {
        self.rig
    }

    /// Seconds of trajectory played so far.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The trajectory has been played to its end.
    pub fn finished(&self) -> bool {
        self.t >= self.trajectory.duration()
    }

    /// Drives the arm and the fingers to where the trajectory has them at the end of the next
    /// step (its last point once it is over).
    pub fn before_step(&mut self, pw: &mut PhysicsWorld) {
        let next = (self.t + self.dt).min(self.trajectory.duration());
        let (q, jaw) = self.trajectory.state_at(next);
        let gripping = self.schedule.gripping(next);
        let width = if gripping { jaw - SQUEEZE } else { jaw };
        self.rig.drive(pw, &q, width, gripping);
    }

    /// Advances the clock by one step and watches the object: slip and contact while it is
    /// held, and robot bodies touching it away from the grasp.
    pub fn after_step(&mut self, pw: &PhysicsWorld) {
        self.t = (self.t + self.dt).min(self.trajectory.duration());
        self.elapsed += self.dt;
        let t = self.t;
        let object = from_parry(pw.bodies[self.object.body].position());
        let touching = |c: ColliderHandle| {
            pw.narrow_phase
                .contact_pair(c, self.object.collider)
                .is_some_and(|p| p.has_any_active_contact())
        };
        // a push is a contact that pressed: speculative contacts within rapier's prediction
        // distance (millimetres) are active without any force
        let pushing = |c: ColliderHandle| {
            pw.narrow_phase
                .contact_pair(c, self.object.collider)
                .is_some_and(|p| p.total_impulse_magnitude() > 0.0)
        };
        if self.touch.is_none() {
            let gripping = self.schedule.gripping(t);
            let fingers = self.rig.finger_colliders();
            let finger = (!gripping)
                .then(|| {
                    [GripperPart::FingerLeft, GripperPart::FingerRight]
                        .map(GripperPart::name)
                        .into_iter()
                        .zip(fingers)
                        .find(|&(_, c)| pushing(c))
                        .map(|(name, _)| name)
                })
                .flatten();
            let arm = self
                .rig
                .arm_colliders()
                .find(|&(c, _)| pushing(c))
                .map(|(_, name)| name);
            if let Some(body) = arm.or(finger) {
                self.touch = Some(Touch {
                    t,
                    body: body.to_string(),
                });
            }
        }
        let Some(window) = self.schedule.holding(t) else {
            return;
        };
        let in_hand = self.rig.tcp_pose(pw).inverse() * object;
        if self.taken.is_none_or(|(w, _)| w != window) {
            // taken again (a regrasp's next stage): slip is measured from the new grasp
            self.taken = Some((window, in_hand));
            self.lost_since = None;
        }
        let taken = self.taken.expect("just taken").1;
        let moved = (self.object.corners.iter())
            .map(|c| ((in_hand * c) - (taken * c)).norm())
            .fold(0.0, f64::max);
        self.slip = self.slip.max(moved);
        if self.rig.finger_colliders().into_iter().any(touching) {
            self.lost_since = None;
        } else {
            let since = *self.lost_since.get_or_insert(t);
            if t - since >= DROP_TIME && self.dropped_at.is_none() {
                self.dropped_at = Some(since);
            }
        }
    }

    /// What was seen, with the object where `pw` has it now; `settled` and `diverged` are the
    /// caller's judgement of the run.
    pub fn observed(&self, pw: &PhysicsWorld, settled: bool, diverged: bool) -> Observed {
        Observed {
            final_pose: from_parry(pw.bodies[self.object.body].position()),
            com: self.object.com,
            settled,
            diverged,
            dropped_at: self.dropped_at,
            touch: self.touch.clone(),
            slip: self.slip,
            simulated_s: self.elapsed,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A standing trajectory with one grasp per `(close, open)` pair of times: close, attach,
    /// detach, open, each jaw move taking 0.1 s.
    fn grasps(times: &[(f64, f64)]) -> Trajectory {
        let mut t = Trajectory::new(vec!["j".into()], &[0.0], 0.08);
        t.event(GripperAction::Open, 0.08);
        let wait = |t: &mut Trajectory, until: f64| {
            let w = t.last_gripper();
            t.move_jaw(w, until - t.duration(), 0.01);
        };
        for &(close, open) in times {
            wait(&mut t, close);
            t.event(GripperAction::Close, 0.05);
            t.move_jaw(0.05, 0.1, 0.01);
            t.event(GripperAction::Attach, 0.05);
            wait(&mut t, open);
            t.event(GripperAction::Detach, 0.05);
            t.event(GripperAction::Open, 0.08);
            t.move_jaw(0.08, 0.1, 0.01);
        }
        t
    }

    #[test]
    fn one_grasp_grips_from_the_close_to_the_end_of_the_opening() {
        let s = Schedule::of(&grasps(&[(1.0, 2.0)]));
        assert_eq!(s.held.len(), 1);
        assert!((s.held[0].0 - 1.1).abs() < 1e-9 && (s.held[0].1 - 2.0).abs() < 1e-9);
        assert!((s.grip[0].0 - 1.0).abs() < 1e-9 && (s.grip[0].1 - 2.1).abs() < 1e-9);
        assert!(s.gripping(1.5) && !s.gripping(0.5) && !s.gripping(2.5));
        assert_eq!((s.holding(1.5), s.holding(2.5)), (Some(0), None));
    }

    #[test]
    fn a_regrasp_plan_has_a_window_per_grasp_and_none_between() {
        let s = Schedule::of(&grasps(&[(1.0, 2.0), (3.0, 4.0)]));
        assert_eq!((s.grip.len(), s.held.len()), (2, 2));
        assert!(s.gripping(1.5) && !s.gripping(2.5) && s.gripping(3.5));
        assert_eq!(
            (s.holding(1.5), s.holding(2.5), s.holding(3.5)),
            (Some(0), None, Some(1))
        );
        assert!(Schedule::of(&grasps(&[])).grip.is_empty());
    }
}
