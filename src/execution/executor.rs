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

/// When the gripper acts along the trajectory, from its events.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Schedule {
    /// From the `close` event to the end of the release's opening: the drives are commanded
    /// [`SQUEEZE`] inside the commanded opening, and the fingers may touch the object.
    grip: (f64, f64),
    /// From `attach` to `detach`: the object must stay in the hand.
    held: (f64, f64),
}

impl Schedule {
    /// The gripper's schedule; a trajectory without a close or an attach never grips.
    fn of(t: &Trajectory) -> Self {
        let at = |a: GripperAction| t.events.iter().find(|e| e.action == a).map(|e| e.t);
        let never = (f64::INFINITY, f64::INFINITY);
        let (Some(close), Some(attach)) = (at(GripperAction::Close), at(GripperAction::Attach))
        else {
            return Self {
                grip: never,
                held: never,
            };
        };
        let detach = at(GripperAction::Detach).unwrap_or(f64::INFINITY);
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
        Self {
            grip: (close, opened),
            held: (attach, detach),
        }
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
    /// The object in the TCP frame when it was taken.
    taken: Option<Iso>,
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
        let (from, to) = self.schedule.grip;
        let gripping = (from..to).contains(&next);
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
            let gripping = (self.schedule.grip.0..self.schedule.grip.1).contains(&t);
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
        let (attach, detach) = self.schedule.held;
        if !(attach..=detach).contains(&t) {
            return;
        }
        let in_hand = self.rig.tcp_pose(pw).inverse() * object;
        let taken = *self.taken.get_or_insert(in_hand);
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
