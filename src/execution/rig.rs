//! The arm and its gripper as bodies of a rapier world, driven one step at a time.
//!
//! Each primitive of a link, and the palm, is a position-based kinematic body: before every step
//! it is sent to where forward kinematics puts it at the end of the step, and rapier gives it the
//! velocity that takes it there, so it pushes whatever it meets as the real arm would, with no
//! limit on force. The fingers are dynamic bodies on prismatic joints to the palm, each closed by
//! a stiff, force-limited position drive: a pad follows its commanded opening until it meets
//! the object, then presses with at most the grip force. While gripping, both drives aim just
//! inside the opening the pads have now, symmetrically about the palm, which keeps the pair
//! centred as a parallel gripper's linkage does.
//!
//! The collision groups keep the robot's own bodies from touching each other (the collision
//! world's allowed-collision matrix already vouches for the plan there) and the arm from
//! touching the fixed scene (a kinematic body cannot be pushed back); the fingers and the arm
//! meet the object, and the fingers meet the table too.

use nalgebra::{Translation3, Vector3};
use rapier3d::prelude::{
    CoefficientCombineRule, ColliderBuilder, ColliderHandle, Group, ImpulseJointHandle,
    InteractionGroups, InteractionTestMode, JointAxis, MassProperties as RapierMass, MotorModel,
    PhysicsWorld, PrismaticJointBuilder, RigidBodyBuilder, RigidBodyHandle, SharedShape,
};

use crate::collision::{BodyKind, CollisionQuery, CollisionWorld};
use crate::geometry::{Gripper, GripperPart};
use crate::math::{Iso, from_parry, to_parry};

/// Mass of one finger, kg (a Robotiq 2F-85 finger with its pad weighs about 0.05 kg).
const FINGER_MASS: f32 = 0.05;
/// How far inside the commanded opening the drives aim from the `close` command on, metres: the
/// plan closes the jaw to the grasp width, which the object's surface lies just inside, so
/// the pads close at the planned speed until they meet it (a parallel gripper's "close until it
/// stalls").
pub(super) const SQUEEZE: f64 = 0.01;

/// Collision groups of the execution world.
pub(super) mod groups {
    use super::{Group, InteractionGroups, InteractionTestMode};

    const ARM: Group = Group::GROUP_1;
    const FINGER: Group = Group::GROUP_2;
    const SCENE: Group = Group::GROUP_3;
    const OBJECT: Group = Group::GROUP_4;

    /// Links and palm: they meet the object only.
    pub const ARM_BODY: InteractionGroups =
        InteractionGroups::new(ARM, OBJECT, InteractionTestMode::And);
    /// Fingers: the object and the fixed scene.
    pub const FINGER_BODY: InteractionGroups =
        InteractionGroups::new(FINGER, OBJECT.union(SCENE), InteractionTestMode::And);
    /// Table and obstacles: the object and the fingers.
    pub const SCENE_BODY: InteractionGroups =
        InteractionGroups::new(SCENE, OBJECT.union(FINGER), InteractionTestMode::And);
    /// The object: everything.
    pub const OBJECT_BODY: InteractionGroups =
        InteractionGroups::new(OBJECT, Group::ALL, InteractionTestMode::And);
}

/// Why a rig cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RigError {
    /// The collision world has no gripper to close on the object.
    #[error("the robot has no gripper to execute a grasp with")]
    NoGripper,
    /// A configuration of the wrong length or with non-finite values.
    #[error("{0}")]
    Config(String),
}

/// The two pads, each on a prismatic joint to the palm with a stiff, force-limited position drive.
///
/// A parallel gripper's linkage keeps its pads centred on the palm. Two drives each pressing
/// with their full force would leave the pads free to drift together along the closing axis
/// (nothing holds their centre once both are at their limit): a held object wandered 4 mm as the
/// arm lifted it. So while gripping, both targets sit symmetrically just inside the opening
/// the pads have now: each presses with the grip force, and a drift of the pair of more than a
/// fifth of [`SQUEEZE_DEPTH`]'s worth of spring stretch takes one pad off its limit, which
/// pushes the pair back.
struct Jaw {
    /// Body, collider and joint of the pad on +y, then -y.
    pads: [(RigidBodyHandle, ColliderHandle, ImpulseJointHandle); 2],
    /// The drives' last target (opening between the pads' faces, metres), to touch the joints
    /// only on change.
    target: f64,
    /// The grip force, N.
    force: f64,
}

/// The drives' damper, N s/m: critical for a pad's mass on the drive's spring.
fn drive_damping() -> f64 {
    2.0 * (DRIVE_STIFFNESS * FINGER_MASS as f64).sqrt()
}

/// The drives' spring, N/m: stiff, so that the force limit, not the spring, sets the grip.
const DRIVE_STIFFNESS: f64 = 1e5;
/// How far inside the pads' current opening the drives aim while gripping, in units of the
/// stretch at which the spring gives the grip force.
const SQUEEZE_DEPTH: f64 = 1.2;

impl Jaw {
    /// The pads at opening `jaw` on the palm body `palm`, the rig at `q`.
    #[allow(clippy::too_many_arguments)]
    fn insert(
        pw: &mut PhysicsWorld,
        world: &CollisionWorld,
        gripper: &Gripper,
        palm: RigidBodyHandle,
        q: &[f64],
        jaw: f64,
        grip_force: f64,
        friction: f64,
    ) -> Self {
        let frame = gripper_frame(world, gripper, q);
        let (anchor, centre) = finger_anchor(gripper);
        let coordinate = finger_coordinate(gripper, jaw);
        let he = finger_half_extents(gripper).cast::<f32>();
        let damping = drive_damping();
        let p = &gripper.params;
        let mut pad = |side: f64| {
            let pose = frame * Translation3::new(0.0, side * coordinate, centre);
            let body = pw.insert_body(RigidBodyBuilder::dynamic().pose(to_parry(&pose)));
            let collider = pw.insert_collider(
                ColliderBuilder::cuboid(he.x, he.y, he.z)
                    .mass(FINGER_MASS)
                    .collision_groups(groups::FINGER_BODY)
                    .friction(friction as f32)
                    .friction_combine_rule(CoefficientCombineRule::Multiply),
                Some(body),
            );
            let joint = PrismaticJointBuilder::new(side as f32 * rapier3d::math::Vector::Y)
                .local_anchor1(rapier3d::math::Vector::new(0.0, 0.0, anchor as f32))
                .local_anchor2(rapier3d::math::Vector::ZERO)
                .limits([
                    finger_coordinate(gripper, p.jaw_min) as f32,
                    finger_coordinate(gripper, p.jaw_max) as f32,
                ])
                .motor_model(MotorModel::ForceBased)
                .motor_position(coordinate as f32, DRIVE_STIFFNESS as f32, damping as f32)
                .motor_max_force(grip_force as f32);
            let joint = pw.insert_impulse_joint(palm, body, joint);
            (body, collider, joint)
        };
        Self {
            pads: [pad(1.0), pad(-1.0)],
            target: jaw,
            force: grip_force,
        }
    }
}

/// The arm in a rapier world (see the module documentation).
pub struct ArmRig {
    world: CollisionWorld,
    gripper: Gripper,
    /// (index into the collision world's placed elements, kinematic body) of each link primitive
    /// and of the palm.
    driven: Vec<(usize, RigidBodyHandle)>,
    /// The links' and the palm's colliders, with their collision-world body.
    arm_colliders: Vec<(ColliderHandle, usize)>,
    palm: RigidBodyHandle,
    jaw: Jaw,
}

impl ArmRig {
    /// Adds the arm at configuration `q` with the jaw open to `jaw` (metres) to `pw`: the links
    /// and the palm as kinematic bodies with friction `arm_friction` against the object, the
    /// fingers as dynamic bodies whose drives press with at most `grip_force` newtons, their pads
    /// with friction `finger_friction`. Friction coefficients combine by product with the other
    /// body's, so an object of friction 1 sees exactly these.
    pub fn insert(
        pw: &mut PhysicsWorld,
        world: &CollisionWorld,
        q: &[f64],
        jaw: f64,
        grip_force: f64,
        finger_friction: f64,
        arm_friction: f64,
    ) -> Result<Self, RigError> {
        let gripper = world.gripper.clone().ok_or(RigError::NoGripper)?;
        world
            .chain
            .check_config(q)
            .map_err(|e| RigError::Config(e.to_string()))?;
        let mut driven = Vec::new();
        let mut arm_colliders = Vec::new();
        let mut palm = None;
        for (i, (body, pose, shape)) in placed_robot(world, q).into_iter().enumerate() {
            let kind = world.bodies()[body].kind;
            let is_palm = kind == BodyKind::Gripper(GripperPart::Palm);
            if !(matches!(kind, BodyKind::Link(_)) || is_palm) {
                continue;
            }
            let h = pw.insert_body(RigidBodyBuilder::kinematic_position_based().pose(pose));
            let c = pw.insert_collider(
                ColliderBuilder::new(shape)
                    // a kinematic body's mass does not matter: skip computing a mesh's
                    .mass_properties(RapierMass::default())
                    .collision_groups(groups::ARM_BODY)
                    .friction(arm_friction as f32)
                    .friction_combine_rule(CoefficientCombineRule::Multiply),
                Some(h),
            );
            driven.push((i, h));
            arm_colliders.push((c, body));
            if is_palm {
                palm = Some(h);
            }
        }
        let palm = palm.expect("a world with a gripper places its palm");
        let jaw = Jaw::insert(
            pw,
            world,
            &gripper,
            palm,
            q,
            jaw,
            grip_force,
            finger_friction,
        );
        Ok(Self {
            world: world.clone(),
            gripper,
            driven,
            arm_colliders,
            palm,
            jaw,
        })
    }

    /// Sends the arm to `q` by the end of the next step, and the pads towards an opening of
    /// `width` metres; `gripping`, no wider than just inside the opening they have now, so that
    /// they press on what they hold with the grip force, centred on the palm (see the module
    /// documentation).
    pub fn drive(&mut self, pw: &mut PhysicsWorld, q: &[f64], width: f64, gripping: bool) {
        let placed = placed_robot(&self.world, q);
        for &(i, h) in &self.driven {
            pw.bodies[h].set_next_kinematic_position(placed[i].1);
        }
        let jaw = &self.jaw;
        let target = if gripping {
            let inside = 2.0 * SQUEEZE_DEPTH * jaw.force / DRIVE_STIFFNESS;
            width.max(self.opening(pw) - inside)
        } else {
            width
        };
        let jaw = &mut self.jaw;
        if (jaw.target - target).abs() > 1e-7 {
            jaw.target = target;
            let coordinate = finger_coordinate(&self.gripper, target);
            for &(_, _, joint) in &jaw.pads {
                if let Some(j) = pw.impulse_joints.get_mut(joint, true) {
                    j.data.set_motor_position(
                        JointAxis::LinX,
                        coordinate as f32,
                        DRIVE_STIFFNESS as f32,
                        drive_damping() as f32,
                    );
                }
            }
        }
    }

    /// The gripper frame (where the palm's mounting face is, z towards the fingertips) in the
    /// world, as the simulation has it.
    pub fn gripper_pose(&self, pw: &PhysicsWorld) -> Iso {
        let palm = from_parry(pw.bodies[self.palm].position());
        palm * Translation3::new(0.0, 0.0, -self.gripper.params.palm[2] / 2.0)
    }

    /// The TCP in the world, as the simulation has it.
    pub fn tcp_pose(&self, pw: &PhysicsWorld) -> Iso {
        self.gripper_pose(pw) * Translation3::new(0.0, 0.0, self.gripper.params.tcp_offset)
    }

    /// The distance between the two pads' gripping faces, metres, as the simulation has it.
    pub fn opening(&self, pw: &PhysicsWorld) -> f64 {
        let g = self.gripper_pose(pw).inverse();
        let y = |b: RigidBodyHandle| (g * from_parry(pw.bodies[b].position())).translation.y;
        let [(l, ..), (r, ..)] = self.jaw.pads;
        y(l) - y(r) - 2.0 * finger_half_extents(&self.gripper).y
    }

    /// Takes the arm out of `pw`: its bodies, their colliders and the pads' joints.
    pub fn remove(self, pw: &mut PhysicsWorld) {
        let pads = self.jaw.pads.iter().map(|&(b, ..)| b);
        for body in self.driven.iter().map(|&(_, b)| b).chain(pads) {
            pw.remove_body(body);
        }
    }

    /// The two pads' colliders.
    pub fn finger_colliders(&self) -> [ColliderHandle; 2] {
        [self.jaw.pads[0].1, self.jaw.pads[1].1]
    }

    /// The links' and the palm's colliders, each with the name of its body in the collision
    /// world (the link's name, or `gripper_palm`).
    pub fn arm_colliders(&self) -> impl Iterator<Item = (ColliderHandle, &str)> {
        (self.arm_colliders.iter()).map(|&(c, b)| (c, self.world.body_name(b)))
    }
}

/// The robot's primitives at `q` (the jaw does not matter: the fingers are the rig's own).
fn placed_robot(
    world: &CollisionWorld,
    q: &[f64],
) -> Vec<(usize, rapier3d::math::Pose, SharedShape)> {
    let mut placed = world.placed_elements(&CollisionQuery::robot(q, 0.0));
    placed.retain(|(b, _, _)| {
        matches!(
            world.bodies()[*b].kind,
            BodyKind::Link(_) | BodyKind::Gripper(_)
        )
    });
    placed
}

/// The gripper frame in the world at `q`, by forward kinematics.
fn gripper_frame(world: &CollisionWorld, gripper: &Gripper, q: &[f64]) -> Iso {
    world.tcp_pose(q) * Translation3::new(0.0, 0.0, -gripper.params.tcp_offset)
}

/// The pad's half extents: the finger as built, without the collision padding the planner adds
/// outside it.
fn finger_half_extents(gripper: &Gripper) -> Vector3<f64> {
    Vector3::from(gripper.params.finger) / 2.0
}

/// A finger's joint coordinate at jaw opening `w`: how far its centre lies from the gripper's
/// mid-plane, metres.
fn finger_coordinate(gripper: &Gripper, w: f64) -> f64 {
    w / 2.0 + finger_half_extents(gripper).y
}

/// The joint's anchor on the palm (z in the palm body's frame, whose origin is the palm box's
/// centre) and the finger centre's z in the gripper frame.
fn finger_anchor(gripper: &Gripper) -> (f64, f64) {
    let p = &gripper.params;
    let centre = p.finger_tip - p.finger[2] / 2.0;
    (centre - p.palm[2] / 2.0, centre)
}
