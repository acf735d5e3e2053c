//! The sphere check of eight configurations at once (VAMP's layout): joint frames, body poses
//! and sphere centres in struct-of-arrays form, one `f32x8` lane per configuration, and one
//! scalar path that runs the very same arithmetic on `f32` (the reference the others are tested
//! against).
//!
//! What is tested, per lane: each robot body's spheres against the scene's shapes (boxes,
//! cylinders, balls and capsules analytically; any other shape, a mesh or a hull such as the
//! object, by its box in its own frame and then, sphere by sphere, parry's scalar point query),
//! each body's bounding sphere first; and for each pair of robot bodies the allowed-collision
//! matrix leaves to check, the two bounding spheres, then each body's spheres against the other
//! body's exact primitives, both ways: the pair is clear when either way is. A robot made of
//! anything but boxes, cylinders, balls and capsules is not modelled. A lane's answer is
//! conservative: "free" is free on the exact shapes. Each sphere of a self pair is tested first
//! against the other body's bounding sphere, and the second way only in the lanes where the
//! first touches.
//!
//! Single precision: the kinematics and the tests run in `f32`, every radius grown by
//! [`LANE_EPS`] (0.1 mm), which bounds the rounding of a six-joint chain of metre-sized links
//! (about 1e-6 m) a hundred times over. The scalar path does the same operations in the same
//! order (no fused multiply-adds, the joints' sines and cosines by one polynomial on `f32` in
//! both), so its verdicts are the lanes' bit for bit; so are those of one configuration with its
//! spheres in the lanes ([`SphereScene::may_touch`]), the path a planner's single checks take.

use std::ops::{Add, BitAnd, BitOr, Mul, Sub};

use nalgebra::Matrix3;
use parry3d::shape::SharedShape;
use wide::f32x8;

use super::RobotSpheres;
use crate::collision::world::{BodyKind, CollisionQuery, CollisionWorld};
use crate::geometry::GripperPart;
use crate::math::Iso;
use crate::robot::JointKind;

/// How much every sphere's radius grows for the single precision of the lanes (metres).
pub const LANE_EPS: f32 = 1e-4;

/// Configurations checked at once.
pub const LANES: usize = 8;

/// What the check needs of a number type: `f32` for one configuration, `f32x8` for eight.
trait Lane: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Send + Sync {
    /// A set of lanes.
    type Mask: Copy + BitAnd<Output = Self::Mask> + BitOr<Output = Self::Mask>;
    const WIDTH: usize;
    fn splat(v: f32) -> Self;
    /// From `WIDTH` values.
    fn load(v: &[f32]) -> Self;
    /// Into `WIDTH` values.
    fn store(self, out: &mut [f32]);
    fn sqrt(self) -> Self;
    fn max(self, o: Self) -> Self;
    fn min(self, o: Self) -> Self;
    fn abs(self) -> Self;
    fn le(self, o: Self) -> Self::Mask;
    /// Lane `i` of the mask as bit `i`.
    fn bits(m: Self::Mask) -> u8;
    /// The mask of the lanes whose bit is set.
    fn mask(bits: u8) -> Self::Mask;
    /// Lane `i`.
    fn lane(self, i: usize) -> f32;
}

impl Lane for f32 {
    type Mask = bool;
    const WIDTH: usize = 1;
    #[inline(always)]
    fn splat(v: f32) -> Self {
        v
    }
    #[inline(always)]
    fn load(v: &[f32]) -> Self {
        v[0]
    }
    #[inline(always)]
    fn store(self, out: &mut [f32]) {
        out[0] = self;
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f32::sqrt(self)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        f32::max(self, o)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        f32::min(self, o)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f32::abs(self)
    }
    #[inline(always)]
    fn le(self, o: Self) -> bool {
        self <= o
    }
    #[inline(always)]
    fn bits(m: bool) -> u8 {
        m as u8
    }
    #[inline(always)]
    fn mask(bits: u8) -> bool {
        bits & 1 != 0
    }
    #[inline(always)]
    fn lane(self, _: usize) -> f32 {
        self
    }
}

impl Lane for f32x8 {
    type Mask = f32x8;
    const WIDTH: usize = LANES;
    #[inline(always)]
    fn splat(v: f32) -> Self {
        f32x8::splat(v)
    }
    #[inline(always)]
    fn load(v: &[f32]) -> Self {
        let mut a = [0.0; LANES];
        a.copy_from_slice(&v[..LANES]);
        f32x8::from(a)
    }
    #[inline(always)]
    fn store(self, out: &mut [f32]) {
        out[..LANES].copy_from_slice(&self.to_array());
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f32x8::sqrt(self)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        f32x8::max(self, o)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        f32x8::min(self, o)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f32x8::abs(self)
    }
    #[inline(always)]
    fn le(self, o: Self) -> f32x8 {
        self.simd_le(o)
    }
    #[inline(always)]
    fn bits(m: f32x8) -> u8 {
        m.to_bitmask() as u8
    }
    #[inline(always)]
    fn mask(bits: u8) -> f32x8 {
        let all = f32::from_bits(u32::MAX);
        f32x8::from(std::array::from_fn::<f32, LANES, _>(|i| {
            if bits >> i & 1 != 0 { all } else { 0.0 }
        }))
    }
    #[inline(always)]
    fn lane(self, i: usize) -> f32 {
        self.to_array()[i]
    }
}

/// A point or vector, one per lane.
#[derive(Debug, Clone, Copy)]
struct V3<L> {
    x: L,
    y: L,
    z: L,
}

impl<L: Lane> V3<L> {
    #[inline(always)]
    fn splat(v: &[f32; 3]) -> Self {
        Self {
            x: L::splat(v[0]),
            y: L::splat(v[1]),
            z: L::splat(v[2]),
        }
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
    #[inline(always)]
    fn norm2(self) -> L {
        self.x * self.x + self.y * self.y + self.z * self.z
    }
}

/// A rigid transform, one per lane: rotation rows `r` (row major) and translation `t`.
#[derive(Clone, Copy)]
struct Pose<L> {
    r: [L; 9],
    t: V3<L>,
}

impl<L: Lane> Pose<L> {
    #[inline(always)]
    fn splat(p: &Pose32) -> Self {
        Self {
            r: p.r.map(L::splat),
            t: V3::splat(&p.t),
        }
    }

    /// `self * o`.
    #[inline(always)]
    fn mul(&self, o: &Self) -> Self {
        let a = &self.r;
        let b = &o.r;
        let r = std::array::from_fn(|k| {
            let (i, j) = (k / 3, k % 3);
            a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j]
        });
        let t = self.apply(o.t);
        Self { r, t }
    }

    /// `self * p`.
    #[inline(always)]
    fn apply(&self, p: V3<L>) -> V3<L> {
        let r = &self.r;
        V3 {
            x: r[0] * p.x + r[1] * p.y + r[2] * p.z + self.t.x,
            y: r[3] * p.x + r[4] * p.y + r[5] * p.z + self.t.y,
            z: r[6] * p.x + r[7] * p.y + r[8] * p.z + self.t.z,
        }
    }

    /// `self^-1 * p`.
    #[inline(always)]
    fn apply_inverse(&self, p: V3<L>) -> V3<L> {
        let r = &self.r;
        let d = p.sub(self.t);
        V3 {
            x: r[0] * d.x + r[3] * d.y + r[6] * d.z,
            y: r[1] * d.x + r[4] * d.y + r[7] * d.z,
            z: r[2] * d.x + r[5] * d.y + r[8] * d.z,
        }
    }
}

impl V3<f32x8> {
    /// One point in every lane.
    #[inline(always)]
    fn widen(p: V3<f32>) -> Self {
        Self {
            x: f32x8::splat(p.x),
            y: f32x8::splat(p.y),
            z: f32x8::splat(p.z),
        }
    }
}

impl Pose<f32x8> {
    /// One configuration's pose in every lane.
    #[inline(always)]
    fn widen(p: &Pose<f32>) -> Self {
        Self {
            r: p.r.map(f32x8::splat),
            t: V3::widen(p.t),
        }
    }
}

/// A transform in single precision, the same for every lane.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Pose32 {
    r: [f32; 9],
    t: [f32; 3],
}

impl Pose32 {
    fn from_iso(p: &Iso) -> Self {
        let m: Matrix3<f64> = p.rotation.to_rotation_matrix().into_inner();
        let v = p.translation.vector;
        Self {
            r: std::array::from_fn(|k| m[(k / 3, k % 3)] as f32),
            t: [v.x as f32, v.y as f32, v.z as f32],
        }
    }
}

/// A shape the spheres are tested against, in its own frame.
#[derive(Debug, Clone)]
enum Solid {
    /// Half extents.
    Cuboid([f32; 3]),
    /// Along the local y: half height, radius.
    Cylinder(f32, f32),
    Ball(f32),
    /// Segment end points and radius.
    Capsule([f32; 3], [f32; 3], f32),
    /// Anything else: its box in its frame (centre, half extents), then parry's point query.
    Other([f32; 3], [f32; 3], SharedShape),
}

impl Solid {
    fn new(shape: &SharedShape) -> Self {
        let v = |p: parry3d::math::Vector| [p.x, p.y, p.z];
        if let Some(c) = shape.as_cuboid() {
            return Self::Cuboid(v(c.half_extents));
        }
        if let Some(c) = shape.as_cylinder() {
            return Self::Cylinder(c.half_height, c.radius);
        }
        if let Some(b) = shape.as_ball() {
            return Self::Ball(b.radius);
        }
        if let Some(c) = shape.as_capsule() {
            return Self::Capsule(v(c.segment.a), v(c.segment.b), c.radius);
        }
        let bb = shape.compute_local_aabb();
        Self::Other(v(bb.center()), v(bb.half_extents()), shape.clone())
    }

    /// The lanes where a sphere of radius `r` at `p` (this shape's frame) touches it, or, for
    /// [`Solid::Other`], where it touches its box (the caller asks parry about those).
    #[inline(always)]
    fn touches<L: Lane>(&self, p: V3<L>, r: L) -> L::Mask {
        let zero = L::splat(0.0);
        let d2 = match self {
            Self::Cuboid(h) => {
                let dx = (p.x.abs() - L::splat(h[0])).max(zero);
                let dy = (p.y.abs() - L::splat(h[1])).max(zero);
                let dz = (p.z.abs() - L::splat(h[2])).max(zero);
                dx * dx + dy * dy + dz * dz
            }
            Self::Other(c, h, _) => {
                let dx = ((p.x - L::splat(c[0])).abs() - L::splat(h[0])).max(zero);
                let dy = ((p.y - L::splat(c[1])).abs() - L::splat(h[1])).max(zero);
                let dz = ((p.z - L::splat(c[2])).abs() - L::splat(h[2])).max(zero);
                dx * dx + dy * dy + dz * dz
            }
            Self::Cylinder(h, radius) => {
                let rho = (p.x * p.x + p.z * p.z).sqrt();
                let dr = (rho - L::splat(*radius)).max(zero);
                let dy = (p.y.abs() - L::splat(*h)).max(zero);
                dr * dr + dy * dy
            }
            Self::Ball(radius) => {
                let d = (p.norm2().sqrt() - L::splat(*radius)).max(zero);
                d * d
            }
            Self::Capsule(a, b, radius) => {
                let (a, b) = (*a, *b);
                let a3 = V3::<L>::splat(&a);
                let ab = V3::<L>::splat(&b).sub(a3);
                let ap = p.sub(a3);
                let len2 = (0..3).map(|i| (b[i] - a[i]) * (b[i] - a[i])).sum::<f32>();
                let dot = ap.x * ab.x + ap.y * ab.y + ap.z * ab.z;
                // the closest point's parameter, clamped to the segment
                let t = (dot * L::splat(1.0 / len2.max(1e-12)))
                    .max(zero)
                    .min(L::splat(1.0));
                let off = V3 {
                    x: ap.x - ab.x * t,
                    y: ap.y - ab.y * t,
                    z: ap.z - ab.z * t,
                };
                let d = (off.norm2().sqrt() - L::splat(*radius)).max(zero);
                d * d
            }
        };
        d2.le(r * r)
    }
}

/// Up to [`LANES`] spheres of one body, one a lane: centres and radii.
#[derive(Debug, Clone, Copy)]
struct SphereBlock {
    c: V3<f32x8>,
    r: f32x8,
}

impl SphereBlock {
    /// `spheres` in blocks, the last filled up with its last sphere.
    fn blocks(spheres: &[[f32; 4]]) -> Vec<Self> {
        (spheres.chunks(LANES))
            .map(|chunk| {
                let at = |k: usize| chunk[k.min(chunk.len() - 1)];
                let lane =
                    |i: usize| f32x8::from(std::array::from_fn::<f32, LANES, _>(|k| at(k)[i]));
                Self {
                    c: V3 {
                        x: lane(0),
                        y: lane(1),
                        z: lane(2),
                    },
                    r: lane(3),
                }
            })
            .collect()
    }
}

/// A shape of the scene, placed: its pose in the world and what it is.
#[derive(Debug, Clone)]
struct Placed {
    body: usize,
    pose: Pose32,
    solid: Solid,
}

/// What carries a robot body.
#[derive(Debug, Clone, Copy)]
enum Carrier {
    /// The base: a fixed pose.
    Base(Pose32),
    /// A joint frame and the body's pose in it.
    Joint(usize, Pose32),
    /// A gripper part, on the last joint frame at a pose that depends on the jaw.
    Gripper(GripperPart),
}

/// One robot body: its spheres in its frame (`[x, y, z, radius]`, radius grown by
/// [`LANE_EPS`]), the same [`LANES`] at a time, its bounding sphere and its exact shapes in its
/// frame.
#[derive(Debug, Clone)]
struct Body {
    body: usize,
    carrier: Carrier,
    spheres: Vec<[f32; 4]>,
    /// `spheres` in blocks of [`LANES`], one sphere a lane, the last block filled up by
    /// repeating its last sphere (which answers as that sphere does).
    blocks: Vec<SphereBlock>,
    bound: [f32; 4],
    /// Its shapes as the other bodies' spheres meet them.
    solids: Vec<(Pose32, Solid)>,
}

/// The robot's spheres and the world's shapes as the lanes read them; built once per world.
#[derive(Debug, Clone)]
pub struct SphereLanes {
    joints: Vec<(Pose32, JointKind, [f32; 3])>,
    bodies: Vec<Body>,
    /// Whether every robot shape is a box, a cylinder, a ball or a capsule.
    primitives: bool,
    /// Pairs of `bodies` (indices) the allowed-collision matrix leaves to check.
    self_pairs: Vec<(u16, u16)>,
    fixed: Vec<Placed>,
    /// The object's shape: its body, its transform in the object frame, the shape.
    object: Option<(usize, Iso, Solid)>,
    /// Per body and scene body (the world's numbering), whether the pair is exempt.
    allowed: Vec<Vec<bool>>,
    gripper: Option<crate::geometry::Gripper>,
    tip_offset: Iso,
}

/// The lanes for one scene setting (jaw, object pose, margin): what a planner's checker holds.
#[derive(Debug, Clone)]
pub struct SphereScene<'a> {
    lanes: &'a SphereLanes,
    /// Per body: its pose on the last joint frame for a gripper part.
    grip: Vec<Pose32>,
    /// The scene's shapes with, per body, whether the pair is checked.
    targets: Vec<(Placed, Vec<bool>)>,
    margin: f32,
}

impl SphereLanes {
    /// The lanes of `world`'s robot, covered by `spheres`.
    pub fn new(world: &CollisionWorld, spheres: &RobotSpheres) -> Self {
        let chain = &world.chain;
        let joints = (chain.joints.iter())
            .map(|j| {
                let a = j.axis.into_inner();
                (
                    Pose32::from_iso(&j.origin),
                    j.kind,
                    [a.x as f32, a.y as f32, a.z as f32],
                )
            })
            .collect();
        let mut shapes: Vec<Vec<(Pose32, Solid)>> = vec![Vec::new(); spheres.bodies().len()];
        for ((i, local), (_, _, shape)) in spheres.shapes.iter().zip(world.robot_shapes()) {
            shapes[*i].push((Pose32::from_iso(local), Solid::new(shape)));
        }
        let bodies = (spheres.bodies().iter().zip(shapes))
            .map(|(b, solids)| {
                let carrier = match world.bodies()[b.body].kind {
                    BodyKind::Link(l) => {
                        let link = &chain.links[l];
                        match link.parent_joint {
                            Some(j) => Carrier::Joint(j, Pose32::from_iso(&link.offset)),
                            None => Carrier::Base(Pose32::from_iso(&link.offset)),
                        }
                    }
                    BodyKind::Gripper(part) => Carrier::Gripper(part),
                    _ => unreachable!("robot spheres cover links and gripper parts"),
                };
                let grown = |s: &super::Sphere| {
                    let c = s.center;
                    [
                        c.x as f32,
                        c.y as f32,
                        c.z as f32,
                        s.radius as f32 + LANE_EPS,
                    ]
                };
                let spheres: Vec<[f32; 4]> = b.spheres.iter().map(grown).collect();
                Body {
                    body: b.body,
                    carrier,
                    blocks: SphereBlock::blocks(&spheres),
                    spheres,
                    bound: grown(&b.bound),
                    solids,
                }
            })
            .collect::<Vec<Body>>();
        let primitives = (bodies.iter())
            .flat_map(|b| &b.solids)
            .all(|(_, s)| !matches!(s, Solid::Other(..)));
        let mut self_pairs = Vec::new();
        for i in 0..bodies.len() {
            for j in i + 1..bodies.len() {
                if !world.allowed(bodies[i].body, bodies[j].body) {
                    self_pairs.push((i as u16, j as u16));
                }
            }
        }
        let fixed = (world.fixed_shapes())
            .map(|(body, pose, shape)| Placed {
                body,
                pose: Pose32::from_iso(pose),
                solid: Solid::new(shape),
            })
            .collect();
        let object =
            (world.object_shape()).map(|(body, local, shape)| (body, *local, Solid::new(shape)));
        let allowed = (bodies.iter())
            .map(|b| {
                (0..world.bodies().len())
                    .map(|o| world.allowed(b.body, o))
                    .collect()
            })
            .collect();
        Self {
            joints,
            bodies,
            primitives,
            self_pairs,
            fixed,
            object,
            allowed,
            gripper: world.gripper.clone(),
            tip_offset: chain.tip_offset,
        }
    }

    /// The lanes for the setting of `query` (its `q` is ignored), or `None` when the spheres do
    /// not model it: an object held in the gripper, or a robot shape that is no primitive (a
    /// mesh: its cover is cells kept by parry's point query, which for a mesh measures to its
    /// surface).
    pub fn scene(&self, world: &CollisionWorld, query: &CollisionQuery) -> Option<SphereScene<'_>> {
        if query.held.is_some() || !self.primitives {
            return None;
        }
        let grip = (self.bodies.iter())
            .map(|b| match (b.carrier, &self.gripper) {
                (Carrier::Gripper(part), Some(g)) => {
                    Pose32::from_iso(&(self.tip_offset * g.mount * g.part_pose(part, query.jaw)))
                }
                _ => Pose32::from_iso(&Iso::identity()),
            })
            .collect();
        let object = match (&self.object, query.object) {
            (Some((body, local, solid)), Some(pose)) => Some(Placed {
                body: *body,
                pose: Pose32::from_iso(&(pose * local)),
                solid: solid.clone(),
            }),
            _ => None,
        };
        let targets = (self.fixed.iter().cloned().chain(object))
            .map(|t| {
                let checked = (self.bodies.iter().zip(&self.allowed))
                    .map(|(b, allowed)| {
                        let grasp_clear = query.grasp_clear
                            && matches!(world.bodies()[b.body].kind, BodyKind::Gripper(_))
                            && world.bodies()[t.body].kind == BodyKind::Object;
                        !allowed[t.body] && !grasp_clear
                    })
                    .collect();
                (t, checked)
            })
            .collect();
        Some(SphereScene {
            lanes: self,
            grip,
            targets,
            margin: query.margin as f32,
        })
    }
}

impl SphereScene<'_> {
    /// For up to [`LANES`] configurations: bit `i` set where configuration `i` may touch
    /// something (the exact check decides), clear where it is certainly free.
    pub fn may_touch8(&self, qs: &[&[f64]]) -> u8 {
        assert!(!qs.is_empty() && qs.len() <= LANES);
        let active = (1u16 << qs.len()) as u8 - 1;
        let active = if qs.len() == LANES { u8::MAX } else { active };
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: this CPU has AVX
            return unsafe { self.run_avx(qs, active) };
        }
        self.run::<f32x8>(qs, active)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn run_avx(&self, qs: &[&[f64]], active: u8) -> u8 {
        self.run::<f32x8>(qs, active)
    }

    /// As [`SphereScene::may_touch8`] for one configuration: its kinematics on the scalar path,
    /// then each body's spheres [`LANES`] at a time. The same answer as its lane in
    /// [`SphereScene::may_touch8`] would give, and as [`SphereScene::may_touch_scalar`].
    pub fn may_touch(&self, q: &[f64]) -> bool {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: this CPU has AVX
            return unsafe { self.one_avx(q) };
        }
        self.one(q)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn one_avx(&self, q: &[f64]) -> bool {
        self.one(q)
    }

    /// [`SphereScene::may_touch`].
    #[inline(always)]
    fn one(&self, q: &[f64]) -> bool {
        let m = self.lanes;
        let poses = self.poses::<f32>(&[q]);
        let margin = self.margin;
        let bounds = self.bounds(&poses);
        let margin8 = f32x8::splat(margin);
        let placed = |pose: &Pose<f32x8>, b: &SphereBlock| (pose.apply(b.c), b.r + margin8);
        for (t, checked) in &self.targets {
            let tp = Pose::<f32>::splat(&t.pose);
            let tp8 = Pose::<f32x8>::splat(&t.pose);
            let bodies = m.bodies.iter().zip(&poses).zip(&bounds).zip(checked);
            for (((b, pose), &(bc, br)), _) in bodies.filter(|(_, c)| **c) {
                if !t.solid.touches(tp.apply_inverse(bc), br) {
                    continue;
                }
                let pose = Pose::<f32x8>::widen(pose);
                for block in &b.blocks {
                    let (c, r) = placed(&pose, block);
                    let local = tp8.apply_inverse(c);
                    let mut touch = f32x8::bits(t.solid.touches(local, r));
                    if let Solid::Other(.., shape) = &t.solid {
                        touch = parry_touch(shape, local, r, touch);
                    }
                    if touch != 0 {
                        return true;
                    }
                }
            }
        }
        // whether a sphere of `a` that meets `b`'s bound touches one of its shapes (as the
        // lanes' `one_way`)
        let one_way =
            |a: &Body, pa: &Pose<f32>, b: &Body, pb: &Pose<f32>, (cb, rb): (V3<f32>, f32)| {
                let (pa, pb) = (Pose::<f32x8>::widen(pa), Pose::<f32x8>::widen(pb));
                let (cb, rb) = (V3::<f32x8>::widen(cb), f32x8::splat(rb));
                a.blocks.iter().any(|block| {
                    let (c, r) = placed(&pa, block);
                    let near = c.sub(cb).norm2().le((r + rb) * (r + rb));
                    if f32x8::bits(near) == 0 {
                        return false;
                    }
                    let in_b = pb.apply_inverse(c);
                    b.solids.iter().any(|(local, solid)| {
                        let p = Pose::<f32x8>::splat(local).apply_inverse(in_b);
                        f32x8::bits(solid.touches(p, r) & near) != 0
                    })
                })
            };
        m.self_pairs.iter().any(|&(i, j)| {
            let (a, b) = (&m.bodies[i as usize], &m.bodies[j as usize]);
            let (pa, pb) = (&poses[i as usize], &poses[j as usize]);
            let ((ca, ra), (cb, rb)) = (bounds[i as usize], bounds[j as usize]);
            ca.sub(cb).norm2() <= (ra + rb) * (ra + rb)
                && one_way(a, pa, b, pb, (cb, rb))
                && one_way(b, pb, a, pa, (ca, ra))
        })
    }

    /// As [`SphereScene::may_touch`], one sphere at a time: the same arithmetic as one lane of
    /// [`SphereScene::may_touch8`], on `f32`. The reference the faster paths are tested against.
    pub fn may_touch_scalar(&self, q: &[f64]) -> bool {
        self.run::<f32>(&[q], 1) != 0
    }

    /// Each body's pose per lane; lanes past the given configurations repeat the first.
    fn poses<L: Lane>(&self, qs: &[&[f64]]) -> Vec<Pose<L>> {
        let m = self.lanes;
        // joint frames: sines and cosines by `sin_cos` (the same in every path)
        let mut frames: Vec<Pose<L>> = Vec::with_capacity(m.joints.len());
        let mut frame = Pose::<L>::splat(&Pose32::from_iso(&Iso::identity()));
        let mut values = [0.0f64; LANES];
        for (j, (origin, kind, axis)) in m.joints.iter().enumerate() {
            for (i, v) in values[..L::WIDTH].iter_mut().enumerate() {
                *v = qs.get(i).unwrap_or(&qs[0])[j];
            }
            let (s, c) = match kind {
                JointKind::Prismatic => (
                    L::load(&values.map(|v| v as f32)[..L::WIDTH]),
                    L::splat(0.0),
                ),
                _ => sin_cos::<L>(&values[..L::WIDTH]),
            };
            let motion = joint_motion(*kind, axis, s, c);
            frame = frame.mul(&Pose::splat(origin)).mul(&motion);
            frames.push(frame);
        }
        let last = frames.last().copied().unwrap_or(frame);
        (m.bodies.iter().zip(&self.grip))
            .map(|(b, grip)| match b.carrier {
                Carrier::Base(p) => Pose::splat(&p),
                Carrier::Joint(j, p) => frames[j].mul(&Pose::splat(&p)),
                Carrier::Gripper(_) => last.mul(&Pose::splat(grip)),
            })
            .collect()
    }

    /// Each body's bounding sphere at its pose, grown by the margin.
    fn bounds<L: Lane>(&self, poses: &[Pose<L>]) -> Vec<(V3<L>, L)> {
        (self.lanes.bodies.iter().zip(poses))
            .map(|(b, pose)| centre(pose, &b.bound, self.margin))
            .collect()
    }

    #[inline(always)]
    fn run<L: Lane>(&self, qs: &[&[f64]], active: u8) -> u8 {
        let m = self.lanes;
        let poses = self.poses::<L>(qs);
        let margin = self.margin;
        let bounds = self.bounds(&poses);
        let mut hit = L::mask(!active);
        let done = |hit: L::Mask| L::bits(hit) == u8::MAX;
        // the scene: each body's bound, then its spheres
        for (t, checked) in &self.targets {
            let tp = Pose::<L>::splat(&t.pose);
            let bodies = m.bodies.iter().zip(&poses).zip(&bounds).zip(checked);
            for (((b, pose), &(bc, br)), _) in bodies.filter(|(_, c)| **c) {
                let near = t.solid.touches(tp.apply_inverse(bc), br) & L::mask(!L::bits(hit));
                if L::bits(near) == 0 {
                    continue;
                }
                for s in &b.spheres {
                    let (c, r) = centre(pose, s, margin);
                    let local = tp.apply_inverse(c);
                    let mut touch = t.solid.touches(local, r) & near;
                    if let Solid::Other(.., shape) = &t.solid {
                        touch = L::mask(parry_touch(shape, local, r, L::bits(touch)));
                    }
                    hit = hit | touch;
                }
                if done(hit) {
                    return active;
                }
            }
        }
        // the robot against itself: the bounds, then each way
        let margin = L::splat(margin);
        for &(i, j) in &m.self_pairs {
            let (a, b) = (&m.bodies[i as usize], &m.bodies[j as usize]);
            let (pa, pb) = (&poses[i as usize], &poses[j as usize]);
            let ((ca, ra), (cb, rb)) = (bounds[i as usize], bounds[j as usize]);
            let near = ca.sub(cb).norm2().le((ra + rb) * (ra + rb)) & L::mask(!L::bits(hit));
            if L::bits(near) == 0 {
                continue;
            }
            // the lanes where a's spheres touch b, then of those, where b's touch a
            let ab = one_way(a, pa, b, pb, (cb, rb), margin, near);
            if L::bits(ab) == 0 {
                continue;
            }
            hit = hit | one_way(b, pb, a, pa, (ca, ra), margin, ab);
            if done(hit) {
                return active;
            }
        }
        L::bits(hit) & active
    }
}

/// The centre of sphere `s` (`[x, y, z, radius]`, body frame) of a body at `pose`, and its
/// radius grown by `margin`.
#[inline(always)]
fn centre<L: Lane>(pose: &Pose<L>, s: &[f32; 4], margin: f32) -> (V3<L>, L) {
    (
        pose.apply(V3::splat(&[s[0], s[1], s[2]])),
        L::splat(s[3]) + L::splat(margin),
    )
}

/// Of the lanes in `lanes`, those where a sphere of `a` (at `pa`) touches a shape of `b` (at
/// `pb`). `bound` is `b`'s bounding sphere there, grown by the margin: a sphere that misses it
/// misses `b`'s shapes, which it holds, so only the spheres that meet it are tested further.
#[inline(always)]
fn one_way<L: Lane>(
    a: &Body,
    pa: &Pose<L>,
    b: &Body,
    pb: &Pose<L>,
    (cb, rb): (V3<L>, L),
    margin: L,
    lanes: L::Mask,
) -> L::Mask {
    let mut hit = L::mask(0);
    let want = L::bits(lanes);
    for s in &a.spheres {
        let c = pa.apply(V3::splat(&[s[0], s[1], s[2]]));
        let r = L::splat(s[3]) + margin;
        let near = c.sub(cb).norm2().le((r + rb) * (r + rb)) & lanes;
        if L::bits(near) == 0 {
            continue;
        }
        let in_b = pb.apply_inverse(c);
        for (local, solid) in &b.solids {
            let p = Pose::<L>::splat(local).apply_inverse(in_b);
            hit = hit | (solid.touches(p, r) & near);
        }
        if L::bits(hit) == want {
            break;
        }
    }
    hit
}

/// Of the lanes in `lanes`, those where the sphere of radius `r` at `p` (the shape's frame)
/// touches `shape`, by parry's point query.
fn parry_touch<L: Lane>(shape: &SharedShape, p: V3<L>, r: L, lanes: u8) -> u8 {
    let mut out = 0;
    for i in (0..L::WIDTH).filter(|i| lanes >> i & 1 != 0) {
        let at = parry3d::math::Vector::new(p.x.lane(i), p.y.lane(i), p.z.lane(i));
        let d = shape.distance_to_point(&parry3d::math::Pose::IDENTITY, at, true);
        if d <= r.lane(i) {
            out |= 1 << i;
        }
    }
    out
}

/// The sines and cosines of `L::WIDTH` angles (radians): each reduced in `f64` to its
/// remainder `x` within pi/4 of a multiple `k` pi/2, the sine and cosine of `x` by their Taylor
/// polynomials on `L` (degrees 9 and 10, at most 2e-9 off on [-pi/4, pi/4], below the `f32`
/// rounding), then turned by the `k` quarter turns. About 1e-7 off in all: a point a metre from
/// the axis moves 0.1 um, far inside [`LANE_EPS`]. The same operations in every lane and on
/// the scalar path.
#[inline(always)]
fn sin_cos<L: Lane>(angles: &[f64]) -> (L, L) {
    use std::f64::consts::{FRAC_2_PI, FRAC_PI_2};
    let mut x = [0.0f32; LANES];
    let mut quarter = [0u8; LANES];
    for ((x, quarter), &a) in x.iter_mut().zip(&mut quarter).zip(angles) {
        let t = a * FRAC_2_PI;
        // nearest integer, half away from zero (`as` truncates)
        let k = (t + 0.5f64.copysign(t)) as i64;
        *x = (a - k as f64 * FRAC_PI_2) as f32;
        *quarter = (k & 3) as u8;
    }
    let x = L::load(&x[..L::WIDTH]);
    let x2 = x * x;
    let k = |c: f64| L::splat(c as f32);
    let sin = x + x
        * x2
        * (k(-1.0 / 6.0)
            + x2 * (k(1.0 / 120.0) + x2 * (k(-1.0 / 5040.0) + x2 * k(1.0 / 362_880.0))));
    let cos = k(1.0)
        + x2 * (k(-0.5)
            + x2 * (k(1.0 / 24.0)
                + x2 * (k(-1.0 / 720.0) + x2 * (k(1.0 / 40_320.0) + x2 * k(-1.0 / 3_628_800.0)))));
    let (mut s, mut c) = ([0.0f32; LANES], [0.0f32; LANES]);
    sin.store(&mut s[..L::WIDTH]);
    cos.store(&mut c[..L::WIDTH]);
    for ((s, c), q) in s.iter_mut().zip(&mut c).zip(quarter) {
        (*s, *c) = match q {
            0 => (*s, *c),
            1 => (*c, -*s),
            2 => (-*s, -*c),
            _ => (-*c, *s),
        };
    }
    (L::load(&s[..L::WIDTH]), L::load(&c[..L::WIDTH]))
}

/// A joint's motion from the sine and cosine of its value (for a prismatic joint, `s` is the
/// value itself): Rodrigues' rotation `c I + s [k]x + (1 - c) k k^T` about the axis `k`.
#[inline(always)]
fn joint_motion<L: Lane>(kind: JointKind, k: &[f32; 3], s: L, c: L) -> Pose<L> {
    let zero = L::splat(0.0);
    if kind == JointKind::Prismatic {
        let one = L::splat(1.0);
        return Pose {
            r: [one, zero, zero, zero, one, zero, zero, zero, one],
            t: V3 {
                x: L::splat(k[0]) * s,
                y: L::splat(k[1]) * s,
                z: L::splat(k[2]) * s,
            },
        };
    }
    let v = L::splat(1.0) - c;
    let (x, y, z) = (L::splat(k[0]), L::splat(k[1]), L::splat(k[2]));
    Pose {
        r: [
            c + v * x * x,
            v * x * y - s * z,
            v * x * z + s * y,
            v * x * y + s * z,
            c + v * y * y,
            v * y * z - s * x,
            v * x * z - s * y,
            v * y * z + s * x,
            c + v * z * z,
        ],
        t: V3 {
            x: zero,
            y: zero,
            z: zero,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn sines_and_cosines_are_within_2e7_on_every_path() {
        let angles: Vec<f64> = (-2000..=2000).map(|i| i as f64 * 0.00371).collect();
        let mut worst = 0.0f64;
        for chunk in angles.chunks_exact(LANES) {
            let (s8, c8) = sin_cos::<f32x8>(chunk);
            for (i, &a) in chunk.iter().enumerate() {
                let (s, c) = sin_cos::<f32>(&[a]);
                assert_eq!((s8.lane(i), c8.lane(i)), (s, c), "lane {i} at {a}");
                worst = worst.max((s as f64 - a.sin()).abs().max((c as f64 - a.cos()).abs()));
            }
        }
        assert!(worst < 2e-7, "{worst}");
    }

    #[test]
    fn a_rotation_from_sines_matches_nalgebra() {
        let axis = Vector3::new(0.3, -0.5, 0.8).normalize();
        let k = [axis.x as f32, axis.y as f32, axis.z as f32];
        let q: f64 = 0.7;
        let m = joint_motion::<f32>(JointKind::Revolute, &k, q.sin() as f32, q.cos() as f32);
        let want = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), q);
        for i in 0..9 {
            assert!((m.r[i] as f64 - want[(i / 3, i % 3)]).abs() < 1e-6, "{i}");
        }
    }
}
