//! The execution world: the table and the obstacles, the object as a dynamic body, the arm's rig;
//! and [`ExecutionScene::execute`], which plays one plan in a world of its own.

use nalgebra::{Point3, Vector3};
use rapier3d::prelude::{
    CoefficientCombineRule, ColliderBuilder, MassProperties as RapierMass, PhysicsWorld,
    RigidBodyBuilder, SharedShape,
};

use super::executor::{Executor, PlacedObject};
use super::options::ExecutionOptions;
use super::outcome::{Execution, judge};
use super::rig::{ArmRig, RigError, groups};
use crate::collision::{BodyKind, CollisionQuery, CollisionWorld};
use crate::geometry::{MassProperties, TriMesh};
use crate::math::{Iso, from_parry, to_parry};
use crate::physics::{
    RestWatch, bounds, collider_shape_resting_on, has_diverged, object_world, rapier_mass,
};
use crate::planning::Trajectory;

/// Seconds the object rests on the table alone before the arm starts, so that the contact
/// settles from its exact placement into rapier's resting penetration.
const SETTLE_BEFORE: f64 = 0.25;

/// Natural frequency of the contacts' springs, Hz (see [`physics_world`]).
const CONTACT_FREQUENCY: f32 = 240.0;

/// Why an execution could not be set up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExecutionError {
    /// The object's mesh gives no collision shape or no mass.
    #[error("the object cannot be simulated: {0}")]
    Object(String),
    /// The rig could not be built.
    #[error(transparent)]
    Rig(#[from] RigError),
    /// The trajectory has no points, or its joints do not match the robot's.
    #[error("the trajectory cannot be executed: {0}")]
    Trajectory(String),
}

/// One moment of a recorded execution (see [`ExecutionScene::execute_recorded`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ExecutionFrame {
    /// Seconds since the arm started: the trajectory's clock, then the settling after it.
    pub t: f64,
    /// The arm's joint values (radians, chain order): the trajectory's at `t`, its last one
    /// while the object settles.
    pub q: Vec<f64>,
    /// The pads' opening as simulated, metres.
    pub opening: f64,
    /// The object's pose as simulated, world frame.
    pub object: Iso,
}

/// The object as a rapier body: its collision shape, mass properties and bounding box, built
/// once and placed in as many worlds as needed.
#[derive(Clone)]
pub struct ObjectBody {
    shape: SharedShape,
    mass: MassProperties,
    corners: [Point3<f64>; 8],
    /// The bounding box's diagonal, metres: the length rapier's tolerances are scaled to.
    size: f64,
}

impl ObjectBody {
    /// The body of `mesh` (object frame, metres) with mass properties `mass` (object frame; see
    /// [`MassProperties::of`]), its collision shape as `opts.collider` says, resting on faces
    /// whose outward normals (object frame) are `support`: the placements' facet normals.
    pub fn new(
        mesh: &TriMesh,
        mass: MassProperties,
        support: &[Vector3<f64>],
        opts: &ExecutionOptions,
    ) -> Result<Self, ExecutionError> {
        if !(mass.mass.is_finite() && mass.mass > 0.0) {
            return Err(ExecutionError::Object(format!(
                "its mass is {} kg",
                mass.mass
            )));
        }
        let shape = collider_shape_resting_on(mesh, opts.collider, support)
            .ok_or_else(|| ExecutionError::Object("the mesh is degenerate".into()))?;
        let (lo, hi) = bounds(mesh, &Iso::identity());
        let size = (hi - lo).norm();
        if !(size.is_finite() && size > 0.0) {
            return Err(ExecutionError::Object("the mesh has no extent".into()));
        }
        let corners = std::array::from_fn(|k| {
            let pick = |bit: usize, axis: usize| {
                if k >> bit & 1 == 0 {
                    lo[axis]
                } else {
                    hi[axis]
                }
            };
            Point3::new(pick(0, 0), pick(1, 1), pick(2, 2))
        });
        Ok(Self {
            shape,
            mass,
            corners,
            size,
        })
    }

    /// Mass (kg), centre of mass and inertia, in the object frame.
    pub fn mass(&self) -> &MassProperties {
        &self.mass
    }

    /// Adds the object to `pw` at `pose` (world frame) as a dynamic body, with friction 1: each
    /// contact's coefficient is then the other body's (see [`ExecutionOptions`]).
    pub fn insert(&self, pw: &mut PhysicsWorld, pose: &Iso) -> PlacedObject {
        let (body, collider) = pw.insert(
            RigidBodyBuilder::dynamic()
                .pose(to_parry(pose))
                // asleep while it rests untouched, it costs the solver nothing (a touch, or a
                // finger closing on it, wakes it)
                .can_sleep(true),
            ColliderBuilder::new(self.shape.clone())
                .friction(1.0)
                .friction_combine_rule(CoefficientCombineRule::Multiply)
                .restitution(0.0)
                .collision_groups(groups::OBJECT_BODY)
                .mass_properties(rapier_mass(&self.mass)),
        );
        PlacedObject {
            body,
            collider,
            com: self.mass.com,
            corners: self.corners,
        }
    }
}

/// A rapier world with gravity along -z, stepped `rate` times a second, its tolerances scaled to
/// an object `size` metres across: the placement drops' world, with no contact recycling, no
/// CCD and stiff contacts.
pub fn physics_world(rate: f64, size: f64) -> PhysicsWorld {
    let mut pw = object_world(rate, size);
    let ip = &mut pw.integration_parameters;
    // Recycled contacts (kept from the last step while the bodies moved little) let a held
    // object creep through the grasp: on a quickstart transfer it slid 23 mm along the pads with
    // recycling and 1 mm without.
    ip.contact_recycling = false;
    // No CCD: the object's thinnest piece (a foot) makes it a "fast" body whenever it moves, and
    // each sweep recomputed every piece's mass properties (a quarter of the run); at 240 Hz
    // nothing here moves more than a few millimetres a step, against a finger 1 cm thick and a
    // table 5 cm thick.
    ip.max_ccd_substeps = 0;
    // Stiff contacts: at rapier's default 30 Hz a pad pressing with the grip force sinks into the
    // object and the held object creeps along the pads (on 88 bottle plans, 93 % executed at
    // 30 Hz, 99 % at 240 Hz)
    ip.contact_softness.natural_frequency = CONTACT_FREQUENCY;
    ip.static_contact_softness.natural_frequency = CONTACT_FREQUENCY;
    pw
}

/// Adds the collision world's table and obstacles to `pw` as fixed bodies with friction
/// `friction`.
pub fn insert_fixed_scene(pw: &mut PhysicsWorld, world: &CollisionWorld, friction: f64) {
    // with no robot configuration the query still places the fixed parts
    let q = vec![0.0; world.chain.dof()];
    for (body, pose, shape) in world.placed_elements(&CollisionQuery::robot(&q, 0.0)) {
        if matches!(
            world.bodies()[body].kind,
            BodyKind::Table | BodyKind::Obstacle(_)
        ) {
            pw.insert(
                RigidBodyBuilder::fixed().pose(pose),
                ColliderBuilder::new(shape)
                    .mass_properties(RapierMass::default())
                    .friction(friction as f32)
                    .friction_combine_rule(CoefficientCombineRule::Multiply)
                    .collision_groups(groups::SCENE_BODY),
            );
        }
    }
}

/// What executing plans needs, built once: the collision world (the robot, its gripper and the
/// fixed scene), the object's body and the options.
#[derive(Clone)]
pub struct ExecutionScene {
    world: CollisionWorld,
    object: ObjectBody,
    opts: ExecutionOptions,
}

impl ExecutionScene {
    /// The scene of `world` with `object` (see [`ObjectBody::new`]).
    pub fn new(world: CollisionWorld, object: ObjectBody, opts: ExecutionOptions) -> Self {
        Self {
            world,
            object,
            opts,
        }
    }

    /// The options it executes with.
    pub fn options(&self) -> &ExecutionOptions {
        &self.opts
    }

    /// The object's body.
    pub fn object(&self) -> &ObjectBody {
        &self.object
    }

    /// Plays `trajectory` in a fresh world in which the object rests at `init` (world frame), and
    /// judges where it comes to rest against `goal`: the object first settles alone for a
    /// quarter of a second, the arm then follows the trajectory at the physics rate, holds its
    /// last configuration while the object settles (at most `settle_time`), and the outcome is
    /// judged (see [`super::Failure`] for the reasons).
    ///
    /// Each execution is a single-threaded rapier world of its own, so the same inputs give the
    /// same outcome, to the bit, whichever thread runs it.
    pub fn execute(
        &self,
        trajectory: &Trajectory,
        init: &Iso,
        goal: &Iso,
    ) -> Result<Execution, ExecutionError> {
        self.run(trajectory, init, goal, |_, _, _| {})
    }

    /// [`Self::execute`] of each of `plans` (trajectory, initial and goal pose), in parallel,
    /// in order; `done` is called as each one finishes (a progress bar). Each run is a world
    /// of its own, so the outcomes do not depend on the thread count.
    pub fn execute_all(
        &self,
        plans: &[(Trajectory, Iso, Iso)],
        done: impl Fn() + Sync,
    ) -> Result<Vec<Execution>, ExecutionError> {
        use rayon::prelude::*;
        plans
            .par_iter()
            .map(|(t, init, goal)| {
                let e = self.execute(t, init, goal);
                done();
                e
            })
            .collect()
    }

    /// [`Self::execute`], also sampling what the simulation did about `fps` times a second
    /// (every `round(rate / fps)` steps, and the last step): the arm, the pads' opening and the
    /// object's pose, from the arm's start to the end of the settling. The outcome is the same
    /// as `execute`'s, to the bit.
    pub fn execute_recorded(
        &self,
        trajectory: &Trajectory,
        init: &Iso,
        goal: &Iso,
        fps: f64,
    ) -> Result<(Execution, Vec<ExecutionFrame>), ExecutionError> {
        let stride = (self.opts.rate / fps.max(1e-3)).round().max(1.0) as usize;
        let mut frames = Vec::new();
        let mut last = None;
        let outcome = self.run(trajectory, init, goal, |step, ex, pw| {
            let frame = ExecutionFrame {
                t: step as f64 / self.opts.rate,
                q: trajectory.state_at(ex.time()).0,
                opening: ex.rig().opening(pw),
                object: from_parry(pw.bodies[ex.object().body].position()),
            };
            if step % stride == 0 {
                frames.push(frame);
            } else {
                last = Some(frame);
            }
        })?;
        // the final state, when the run did not end on a sampled step
        if let Some(f) = last.filter(|f| frames.last().is_none_or(|l| f.t > l.t)) {
            frames.push(f);
        }
        Ok((outcome, frames))
    }

    /// The run behind [`Self::execute`]; `watch(step, executor, world)` sees the world once
    /// before the arm's first step (step 0) and after every step (steps from 1).
    fn run(
        &self,
        trajectory: &Trajectory,
        init: &Iso,
        goal: &Iso,
        mut watch: impl FnMut(usize, &Executor, &PhysicsWorld),
    ) -> Result<Execution, ExecutionError> {
        self.check(trajectory)?;
        let opts = &self.opts;
        let mut pw = physics_world(opts.rate, self.object.size);
        insert_fixed_scene(&mut pw, &self.world, opts.table_friction);
        let object = self.object.insert(&mut pw, init);
        for _ in 0..(SETTLE_BEFORE * opts.rate).round() as usize {
            pw.step();
        }
        let first = &trajectory.points[0];
        let rig = ArmRig::insert(
            &mut pw,
            &self.world,
            &first.positions,
            first.gripper,
            opts.grip_force,
            opts.finger_friction,
            opts.arm_friction,
        )?;
        let mut ex = Executor::new(rig, trajectory.clone(), object, 1.0 / opts.rate);
        watch(0, &ex, &pw);
        let settle_steps = (opts.settle_time * opts.rate).ceil() as usize;
        let mut rest: Option<(RestWatch, usize)> = None;
        let (mut settled, mut diverged) = (false, false);
        for step in 1.. {
            ex.before_step(&mut pw);
            pw.step();
            ex.after_step(&pw);
            watch(step, &ex, &pw);
            if has_diverged(&pw, object.body) {
                diverged = true;
                break;
            }
            let b = &pw.bodies[object.body];
            if !ex.finished() {
                continue;
            }
            let (resting, steps) =
                rest.get_or_insert_with(|| (RestWatch::new(b, object.com, opts.rate), 0));
            *steps += 1;
            if resting.update(b) {
                settled = true;
                break;
            }
            if *steps >= settle_steps {
                break;
            }
        }
        Ok(judge(
            &ex.observed(&pw, settled, diverged),
            goal,
            &opts.tolerance,
        ))
    }

    /// The outcome of a task with no plan (`why` says why not): the object stays at `init`.
    pub fn not_planned(&self, init: &Iso, goal: &Iso, why: &str) -> Execution {
        Execution::not_planned(init, goal, &self.object.mass.com, why)
    }

    /// Refuses a trajectory with no points or whose joints are not the robot's.
    fn check(&self, t: &Trajectory) -> Result<(), ExecutionError> {
        let names = self.world.chain.joint_names();
        if t.joint_names != names {
            return Err(ExecutionError::Trajectory(format!(
                "its joints {:?} are not the robot's {:?}",
                t.joint_names, names
            )));
        }
        let Some(first) = t.points.first() else {
            return Err(ExecutionError::Trajectory("it has no points".into()));
        };
        let ok = t.points.iter().all(|p| {
            p.positions.len() == names.len()
                && p.positions.iter().all(|v| v.is_finite())
                && p.t.is_finite()
                && p.gripper.is_finite()
        });
        if !ok || first.t != 0.0 || t.points.windows(2).any(|w| w[1].t < w[0].t) {
            return Err(ExecutionError::Trajectory(
                "its points must start at t = 0, go forward in time and hold finite values of \
                 every joint"
                    .into(),
            ));
        }
        Ok(())
    }
}
