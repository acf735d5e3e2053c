//! The collision world: robot links, the gripper at a jaw width, the table, obstacles, the object
//! at a pose and an object held in the gripper; one query answers "is this configuration free?".

use std::cell::OnceCell;

use nalgebra::Vector3;
use parry3d::shape::SharedShape;

use super::CollisionError;
use super::acm::AllowedCollisions;
use super::shapes::{self, MeshMode, PlacedShape};
use super::spheres::{PREPASS_EXCESS, RobotSpheres, SphereLanes};
use crate::geometry::{Gripper, GripperPart};
use crate::math::{Iso, to_parry};
use crate::robot::{Chain, UrdfRobot};

mod aabox;
mod apart;
mod hull;
mod mesh;
mod motion;
mod separation;
use motion::GAP_SLACK;
pub use motion::{EdgeRates, ElementReach};

/// What a collision body is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BodyKind {
    /// A chain link (index into `Chain::links`).
    Link(usize),
    /// A part of the gripper (palm or a finger).
    Gripper(GripperPart),
    /// The table top, its surface at z = 0.
    Table,
    /// An obstacle (index in the scene's obstacle list).
    Obstacle(usize),
    /// The object at its pose in the world.
    Object,
    /// The object held in the gripper.
    HeldObject,
}

/// A named collision body.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// The link's, gripper part's or obstacle's name (`table`, `object`, `held_object` for the
    /// others): what hits and the allowed-collision matrix name.
    pub name: String,
    /// What it is.
    pub kind: BodyKind,
}

/// One primitive of a body.
#[derive(Clone)]
pub struct Element {
    /// Index into `CollisionWorld::bodies`.
    pub body: usize,
    /// Transform from the body frame to the shape.
    pub local: Iso,
    /// The parry3d shape, in its own frame.
    pub shape: SharedShape,
    /// The same shape as the exact tests read it ([`hull::for_tests`]: a large hull finds its
    /// support points in lanes, the same points).
    tested: SharedShape,
    /// Bounding sphere in the body frame (centre, radius), for the early out.
    center: Vector3<f64>,
    radius: f64,
    /// Bounding capsule in the body frame (segment end points, radius): the second early out of
    /// the self-collision pairs, much tighter than the sphere for a long link.
    segment: (Vector3<f64>, Vector3<f64>),
    capsule_radius: f64,
}

impl Element {
    fn new(body: usize, placed: PlacedShape, outer: Iso) -> Self {
        let local = outer * placed.local;
        let bs = placed.shape.compute_local_bounding_sphere();
        let c = Vector3::new(bs.center.x as f64, bs.center.y as f64, bs.center.z as f64);
        let (segment, capsule_radius) = bounding_capsule(&placed.shape, &local);
        Self {
            body,
            center: (local * nalgebra::Point3::from(c)).coords,
            local,
            tested: hull::for_tests(&placed.shape),
            shape: placed.shape,
            radius: bs.radius as f64,
            segment,
            capsule_radius,
        }
    }
}

/// A capsule holding the shape placed at `local` (in the body frame): its segment along the
/// longest side of the shape's box, between the extreme projections of its points (the hull's
/// vertices, or the box's corners for other shapes), and the largest distance of a point from
/// that line, padded for the single precision of the shapes.
fn bounding_capsule(shape: &SharedShape, local: &Iso) -> ((Vector3<f64>, Vector3<f64>), f64) {
    let v = |p: &parry3d::math::Vector| Vector3::new(p.x as f64, p.y as f64, p.z as f64);
    if let Some(c) = shape.as_cylinder() {
        // along its local y, exactly
        let h = c.half_height as f64;
        let end = |y: f64| (local * nalgebra::Point3::new(0.0, y, 0.0)).coords;
        let pad = 1e-4 * (h + c.radius as f64) + 1e-4;
        return ((end(-h), end(h)), c.radius as f64 + pad);
    }
    let aabb = shape.compute_local_aabb();
    let (lo, hi) = (v(&aabb.mins), v(&aabb.maxs));
    let points: Vec<Vector3<f64>> = match shape.as_convex_polyhedron() {
        Some(c) => c.points().iter().map(v).collect(),
        None => (0..8)
            .map(|k| {
                Vector3::new(
                    if k & 1 == 0 { lo.x } else { hi.x },
                    if k & 2 == 0 { lo.y } else { hi.y },
                    if k & 4 == 0 { lo.z } else { hi.z },
                )
            })
            .collect(),
    };
    let size = hi - lo;
    let axis = Vector3::ith(size.imax(), 1.0);
    let mid = (lo + hi) / 2.0;
    let (mut t0, mut t1, mut r2) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
    for p in &points {
        let d = p - mid;
        let t = d.dot(&axis);
        t0 = t0.min(t);
        t1 = t1.max(t);
        r2 = r2.max((d - axis * t).norm_squared());
    }
    if points.is_empty() {
        (t0, t1) = (0.0, 0.0);
    }
    let end = |t: f64| (local * nalgebra::Point3::from(mid + axis * t)).coords;
    let pad = 1e-4 * (size.norm() + mid.norm()) + 1e-4;
    ((end(t0), end(t1)), r2.sqrt() + pad)
}

/// Squared distance between the segments `p0 p1` and `q0 q1` (Ericson, Real-Time Collision
/// Detection, 5.1.9).
#[inline]
fn segment_distance2(
    p0: &Vector3<f64>,
    p1: &Vector3<f64>,
    q0: &Vector3<f64>,
    q1: &Vector3<f64>,
) -> f64 {
    let (d1, d2, r) = (p1 - p0, q1 - q0, p0 - q0);
    let (a, e, f) = (d1.norm_squared(), d2.norm_squared(), d2.dot(&r));
    const EPS: f64 = 1e-18;
    let (s, t) = if a <= EPS && e <= EPS {
        (0.0, 0.0)
    } else if a <= EPS {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= EPS {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s = if denom > EPS {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    (p0 + d1 * s - (q0 + d2 * t)).norm_squared()
}

/// Lower bound of the distance between two elements from their bounding capsules: each
/// capsule's world segment and its element.
#[inline]
fn capsule_gap(
    (a, ea): (&(Vector3<f64>, Vector3<f64>), &Element),
    (b, eb): (&(Vector3<f64>, Vector3<f64>), &Element),
) -> f64 {
    segment_distance2(&a.0, &a.1, &b.0, &b.1).sqrt() - ea.capsule_radius - eb.capsule_radius
}

/// An element placed in the world for one query: what the pair bounds read.
struct Placed {
    pose: parry3d::math::Pose,
    /// Bounding-sphere centre.
    centre: Vector3<f64>,
    /// Bounding-capsule segment.
    segment: (Vector3<f64>, Vector3<f64>),
}

impl Placed {
    fn new(e: &Element, body_pose: &Iso) -> Self {
        let at = |p: &Vector3<f64>| (body_pose * nalgebra::Point3::from(*p)).coords;
        Self {
            pose: to_parry(&(body_pose * e.local)),
            centre: at(&e.center),
            segment: (at(&e.segment.0), at(&e.segment.1)),
        }
    }
}

/// What moves a checked pair apart or together along a joint-space motion: one moving element
/// against the still scene, or two moving ones (indices into the moving elements; one past the
/// last for the held object).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Movers {
    One(usize),
    Two(usize, usize),
}

/// What [`CollisionWorld::walk`] asks of each pair it checks.
pub(super) trait PairVisitor {
    /// Pairs whose bounding spheres are farther apart than this are of no interest: the walk
    /// passes them by unmeasured (by a squared distance, no root). Infinite, the default, for a
    /// visitor that reads every pair's bound.
    fn ignores_beyond(&self) -> f64 {
        f64::INFINITY
    }

    /// Whether a pair whose bounding spheres are `bound` apart needs the tighter bound of its
    /// bounding capsules (a segment distance) before [`PairVisitor::pair`].
    fn refine(&self, bound: f64, movers: Movers) -> bool;

    /// A pair of shapes at least `bound` apart (negative when their bounding volumes overlap),
    /// their world poses made by `poses` if the visitor needs them; true stops the walk at this
    /// pair.
    fn pair(
        &mut self,
        bound: f64,
        movers: Movers,
        shapes: (&SharedShape, &SharedShape),
        poses: impl FnOnce() -> (parry3d::math::Pose, parry3d::math::Pose),
    ) -> bool;
}

/// The plain check: stop at the first pair that touches.
struct Touch {
    margin: f64,
}

impl PairVisitor for Touch {
    #[inline]
    fn ignores_beyond(&self) -> f64 {
        self.margin
    }

    #[inline]
    fn refine(&self, bound: f64, _: Movers) -> bool {
        bound <= self.margin
    }

    #[inline]
    fn pair(
        &mut self,
        bound: f64,
        _: Movers,
        (a, b): (&SharedShape, &SharedShape),
        poses: impl FnOnce() -> (parry3d::math::Pose, parry3d::math::Pose),
    ) -> bool {
        bound <= self.margin && {
            let (pa, pb) = poses();
            touches(&pa, a, &pb, b, self.margin)
        }
    }
}

/// A fixed part of the scene with its world box, for the early out.
#[derive(Clone)]
struct Fixed {
    body: usize,
    pose: Iso,
    parry_pose: parry3d::math::Pose,
    shape: SharedShape,
    mins: Vector3<f64>,
    maxs: Vector3<f64>,
}

impl Fixed {
    fn new(body: usize, placed: PlacedShape, pose: Iso) -> Self {
        let pose = pose * placed.local;
        let pp = to_parry(&pose);
        let aabb = placed.shape.compute_aabb(&pp);
        let v = |p: parry3d::math::Vector| Vector3::new(p.x as f64, p.y as f64, p.z as f64);
        Self {
            body,
            pose,
            parry_pose: pp,
            shape: placed.shape,
            mins: v(aabb.mins),
            maxs: v(aabb.maxs),
        }
    }

    /// Squared distance from the box `lo`..`hi` to the part's world box (0 when they overlap).
    #[inline]
    fn gap2(&self, lo: &Vector3<f64>, hi: &Vector3<f64>) -> f64 {
        let mut d2 = 0.0;
        for i in 0..3 {
            let e = (self.mins[i] - hi[i]).max(0.0).max(lo[i] - self.maxs[i]);
            d2 += e * e;
        }
        d2
    }

    /// Lower bound of the distance from the capsule round `segment` of radius `r` to the part:
    /// the segment's box against the part's.
    #[inline]
    fn capsule_gap(&self, segment: &(Vector3<f64>, Vector3<f64>), r: f64) -> f64 {
        let (a, b) = segment;
        self.gap2(&a.inf(b), &a.sup(b)).sqrt() - r
    }

    #[inline]
    fn sphere_may_touch(&self, c: &Vector3<f64>, r: f64) -> bool {
        self.gap2(c, c) <= r * r
    }
}

/// The table: a box whose top face is the plane z = 0.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table {
    /// Full size (x, y, thickness), metres.
    pub size: [f64; 3],
    /// Centre of the top face in the world (x, y).
    pub center: [f64; 2],
}

impl Default for Table {
    fn default() -> Self {
        Self {
            size: [1.6, 1.2, 0.05],
            center: [0.0, 0.3],
        }
    }
}

/// A named obstacle at a fixed world pose.
#[derive(Clone)]
pub struct Obstacle {
    /// Its name, as hits report it.
    pub name: String,
    /// Its frame in the world.
    pub pose: Iso,
    /// Its shape in its frame.
    pub shape: PlacedShape,
}

/// A configuration to check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CollisionQuery<'a> {
    /// Joint values, chain order.
    pub q: &'a [f64],
    /// Jaw opening, metres.
    pub jaw: f64,
    /// Pose of the object on the table, if it is in the scene.
    pub object: Option<Iso>,
    /// Pose of the held object in the TCP frame, if the gripper holds it.
    pub held: Option<Iso>,
    /// Shapes closer than this (metres) count as touching; 0 for plain intersection.
    pub margin: f64,
    /// The gripper is at a grasp of the object already known to be clear of it (a pose-invariant
    /// fact, checked once per grasp with [`CollisionWorld::gripper_touches_object`]): the
    /// gripper-object pairs are skipped.
    pub grasp_clear: bool,
}

impl<'a> CollisionQuery<'a> {
    /// The robot alone at `q` with the jaw at `jaw`.
    pub fn robot(q: &'a [f64], jaw: f64) -> Self {
        Self {
            q,
            jaw,
            object: None,
            held: None,
            margin: 0.0,
            grasp_clear: false,
        }
    }
}

/// Two bodies in contact (indices into `CollisionWorld::bodies`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Hit {
    /// The first body (the moving one, for a robot-scene contact).
    pub a: usize,
    /// The second body.
    pub b: usize,
}

/// Buffers reused between queries.
#[derive(Default)]
pub struct Scratch {
    frames: Vec<Iso>,
    links: Vec<Iso>,
    /// Each moving element's body pose in the world.
    bodies: Vec<Iso>,
    /// Each moving element's bounding-sphere centre in the world.
    centres: Vec<Vector3<f64>>,
    /// Each moving element's world pose as parry reads it, and the world end points of its
    /// bounding-capsule segment, made when a pair first needs them: the spheres alone settle
    /// most pairs (a robot check of a grasp's IK solution measures about one pair in three
    /// hundred exactly).
    poses: Vec<OnceCell<parry3d::math::Pose>>,
    segments: Vec<OnceCell<(Vector3<f64>, Vector3<f64>)>>,
}

impl Scratch {
    /// Moving element `i`'s world pose as parry reads it (`e` is the element), after
    /// [`CollisionWorld::place`].
    #[inline]
    fn pose(&self, i: usize, e: &Element) -> parry3d::math::Pose {
        *self.poses[i].get_or_init(|| to_parry(&(self.bodies[i] * e.local)))
    }

    /// The world end points of moving element `i`'s bounding-capsule segment.
    #[inline]
    fn segment(&self, i: usize, e: &Element) -> &(Vector3<f64>, Vector3<f64>) {
        self.segments[i].get_or_init(|| {
            let at = |p: &Vector3<f64>| (self.bodies[i] * nalgebra::Point3::from(*p)).coords;
            (at(&e.segment.0), at(&e.segment.1))
        })
    }
}

/// Robot, gripper and scene as parry3d shapes. Cloning shares the shapes.
#[derive(Clone)]
pub struct CollisionWorld {
    /// The robot's chain, whose configurations the queries give.
    pub chain: Chain,
    /// The gripper on the flange, when the world has one.
    pub gripper: Option<Gripper>,
    bodies: Vec<Body>,
    /// Link and gripper primitives, gripper last.
    moving: Vec<Element>,
    /// Index of the first gripper element in `moving`.
    first_gripper: usize,
    fixed: Vec<Fixed>,
    object: Option<Element>,
    held: Option<Element>,
    acm: AllowedCollisions,
    /// Pairs of `moving` elements checked for self-collision.
    self_pairs: Vec<(u16, u16)>,
    /// Whether each `moving` element is exempt against each `fixed` part, row by row.
    fixed_allowed: Vec<bool>,
    /// The robot as spheres, for the conservative pre-pass: built on first use, anew when the
    /// pairs change.
    lanes: std::sync::Arc<std::sync::OnceLock<SphereLanes>>,
    /// Whether the planner's checks use the pre-pass (on unless turned off, see
    /// [`CollisionWorld::set_sphere_prepass`]).
    prepass: bool,
}

impl CollisionWorld {
    /// Builds the world. Links' URDF meshes become shapes by `mesh_mode`; `object` is the object's
    /// shape in its own frame; `acm` gives the allowed-collision matrix of the built world (say,
    /// `|w| AllowedCollisions::sample(w, &options)`, or an application's cache in front of it).
    pub fn new(
        robot: &UrdfRobot,
        mesh_mode: MeshMode,
        gripper: Option<Gripper>,
        table: Option<&Table>,
        obstacles: Vec<Obstacle>,
        object: Option<PlacedShape>,
        acm: impl FnOnce(&CollisionWorld) -> AllowedCollisions,
    ) -> Result<Self, CollisionError> {
        let chain = robot.chain.clone();
        let mut bodies = Vec::new();
        let mut moving = Vec::new();
        for lc in &robot.collision {
            let body = bodies.len();
            bodies.push(Body {
                name: chain.links[lc.link].name.clone(),
                kind: BodyKind::Link(lc.link),
            });
            let in_link = |e| CollisionError::InLink {
                link: chain.links[lc.link].name.clone(),
                source: Box::new(e),
            };
            let elements = match mesh_mode {
                MeshMode::Primitives => super::enclose::fitted(&lc.elements).map_err(in_link)?,
                _ => lc.elements.clone(),
            };
            for (origin, spec) in &elements {
                let placed = shapes::from_spec(spec, mesh_mode).map_err(in_link)?;
                moving.push(Element::new(body, placed, *origin));
            }
        }
        let first_gripper = moving.len();
        if let Some(g) = &gripper {
            for part in GripperPart::ALL {
                let body = bodies.len();
                bodies.push(Body {
                    name: part.name().into(),
                    kind: BodyKind::Gripper(part),
                });
                let he = g.half_extents(part);
                // jaw-dependent offsets are applied per query; the element holds the box only
                moving.push(Element::new(
                    body,
                    shapes::cuboid([2.0 * he.x, 2.0 * he.y, 2.0 * he.z]),
                    Iso::identity(),
                ));
            }
        }
        let mut fixed = Vec::new();
        if let Some(t) = table {
            let body = bodies.len();
            bodies.push(Body {
                name: "table".into(),
                kind: BodyKind::Table,
            });
            let pose = Iso::translation(t.center[0], t.center[1], -t.size[2] / 2.0);
            fixed.push(Fixed::new(body, shapes::cuboid(t.size), pose));
        }
        for (i, o) in obstacles.into_iter().enumerate() {
            let body = bodies.len();
            bodies.push(Body {
                name: o.name,
                kind: BodyKind::Obstacle(i),
            });
            fixed.push(Fixed::new(body, o.shape, o.pose));
        }
        let (object, held) = match object {
            Some(placed) => {
                let ob = bodies.len();
                bodies.push(Body {
                    name: "object".into(),
                    kind: BodyKind::Object,
                });
                let hb = bodies.len();
                bodies.push(Body {
                    name: "held_object".into(),
                    kind: BodyKind::HeldObject,
                });
                let shape = placed.shape.clone();
                let local = placed.local;
                (
                    Some(Element::new(ob, placed, Iso::identity())),
                    Some(Element::new(
                        hb,
                        PlacedShape { local, shape },
                        Iso::identity(),
                    )),
                )
            }
            None => (None, None),
        };
        let mut world = Self {
            chain,
            gripper,
            bodies,
            moving,
            first_gripper,
            fixed,
            object,
            held,
            acm: AllowedCollisions::default(),
            self_pairs: Vec::new(),
            fixed_allowed: Vec::new(),
            lanes: Default::default(),
            prepass: true,
        };
        world.acm = acm(&world);
        world.rebuild_pairs();
        Ok(world)
    }

    fn rebuild_pairs(&mut self) {
        self.self_pairs.clear();
        for i in 0..self.moving.len() {
            for j in i + 1..self.moving.len() {
                let (a, b) = (self.moving[i].body, self.moving[j].body);
                if a != b && !self.acm.allowed(a, b) {
                    self.self_pairs.push((i as u16, j as u16));
                }
            }
        }
        self.fixed_allowed = (self.moving.iter())
            .flat_map(|e| self.fixed.iter().map(|f| self.allowed(e.body, f.body)))
            .collect();
        self.lanes = Default::default();
    }

    /// The robot as spheres at [`PREPASS_EXCESS`], laid out for the eight-lane check: the
    /// conservative pre-pass of the planner's checks ([`crate::planning::Validity`]).
    pub fn sphere_lanes(&self) -> &SphereLanes {
        self.lanes
            .get_or_init(|| SphereLanes::new(self, &RobotSpheres::new(self, PREPASS_EXCESS)))
    }

    /// Turns the sphere pre-pass of the planner's checks on or off (on by default). With it,
    /// [`crate::planning::Validity`] skips the exact check of every configuration the spheres
    /// prove free, and checks an edge's samples eight at a time; off, every configuration goes
    /// to the exact check (the reference the tests compare against).
    ///
    /// The spheres enclose the shapes, so their "free" is free on the exact shapes; they leave to
    /// the exact check every configuration they cannot clear. The two answer alike wherever the
    /// exact check agrees with the geometry, and it does where parry's GJK stalls on a pair
    /// millimetres apart and calls it intersecting: such a pair is confirmed, and freed only
    /// with a proof of a 0.1 mm gap (see `touches`). They could still differ on a pair closer
    /// than 0.1 mm that the spheres clear (none in `tests/prepass.rs`: its 144 RRT-Connect paths,
    /// edges and verdicts are the same either way).
    ///
    /// Whatever this says, a plan's final dense checks never use the pre-pass: the RRT paths'
    /// re-check and [`crate::planning::Segment::blocked`] at `verify_resolution`, the blends of
    /// the timed motion and a regrasp's seams go through [`crate::planning::Validity::exact`], so
    /// a finished plan is always verified by the exact check. A pick and place asks the pre-pass
    /// in its RRT searches only: its grasp configurations and Cartesian lines keep the gripper at
    /// the object, where the spheres clear next to nothing (BENCHMARKS.md, session 14).
    pub fn set_sphere_prepass(&mut self, on: bool) {
        self.prepass = on;
    }

    /// Whether the planner's checks use the sphere pre-pass.
    pub fn sphere_prepass(&self) -> bool {
        self.prepass
    }

    /// All bodies, indexed by `Hit` and the allowed-collision matrix.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }

    /// The body's name.
    pub fn body_name(&self, body: usize) -> &str {
        &self.bodies[body].name
    }

    /// The allowed-collision matrix in use.
    pub fn acm(&self) -> &AllowedCollisions {
        &self.acm
    }

    /// Replaces the allowed-collision matrix: for comparing two worlds of the same robot bodies
    /// (say, exact meshes against their enclosing primitives) on the same pairs.
    pub fn set_acm(&mut self, acm: AllowedCollisions) {
        self.acm = acm;
        self.rebuild_pairs();
    }

    /// Robot bodies (links with geometry, then the gripper parts): the ones the matrix covers.
    pub fn robot_bodies(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.bodies.len()).filter(|&b| {
            matches!(
                self.bodies[b].kind,
                BodyKind::Link(_) | BodyKind::Gripper(_)
            )
        })
    }

    /// The robot's primitives: (body, transform in the body frame, shape).
    pub fn robot_shapes(&self) -> impl Iterator<Item = (usize, &Iso, &SharedShape)> {
        self.moving.iter().map(|e| (e.body, &e.local, &e.shape))
    }

    /// The fixed scene's shapes (table, obstacles): (body, world pose of the shape, shape).
    pub(crate) fn fixed_shapes(&self) -> impl Iterator<Item = (usize, &Iso, &SharedShape)> {
        self.fixed.iter().map(|f| (f.body, &f.pose, &f.shape))
    }

    /// The object's shape, when the world has one: (body, transform in the object frame, shape).
    pub(crate) fn object_shape(&self) -> Option<(usize, &Iso, &SharedShape)> {
        self.object.as_ref().map(|e| (e.body, &e.local, &e.shape))
    }

    /// Whether a body is a chain link.
    pub fn is_link(&self, body: usize) -> bool {
        matches!(self.bodies[body].kind, BodyKind::Link(_))
    }

    /// Which joint frame carries a robot body (`None`: the base).
    pub(super) fn carrier(&self, body: usize) -> Option<usize> {
        match self.bodies[body].kind {
            BodyKind::Link(l) => self.chain.links[l].parent_joint,
            _ => self.chain.dof().checked_sub(1),
        }
    }

    /// Whether a pair of bodies is exempt from checking.
    pub fn allowed(&self, a: usize, b: usize) -> bool {
        let (ka, kb) = (self.bodies[a].kind, self.bodies[b].kind);
        let robot = |k: BodyKind| matches!(k, BodyKind::Link(_) | BodyKind::Gripper(_));
        let base_link =
            |k: BodyKind, b: usize| matches!(k, BodyKind::Link(_)) && self.carrier(b).is_none();
        match (ka, kb) {
            _ if a == b => true,
            _ if robot(ka) && robot(kb) => self.acm.allowed(a, b),
            // the base stands on the table
            (BodyKind::Table, _) if robot(kb) => base_link(kb, b),
            (_, BodyKind::Table) if robot(ka) => base_link(ka, a),
            // the fingers touch what they hold
            (BodyKind::HeldObject, BodyKind::Gripper(p))
            | (BodyKind::Gripper(p), BodyKind::HeldObject) => p != GripperPart::Palm,
            // one object is never both held and on the table
            (BodyKind::Object, BodyKind::HeldObject) | (BodyKind::HeldObject, BodyKind::Object) => {
                true
            }
            // whatever involves the robot or the held object is checked; the fixed scene and the
            // object resting in it may touch each other
            _ => {
                !(robot(ka)
                    || robot(kb)
                    || ka == BodyKind::HeldObject
                    || kb == BodyKind::HeldObject)
            }
        }
    }

    /// World pose of every moving element (and its bounding-sphere centre) at a configuration.
    fn place(&self, q: &[f64], jaw: f64, s: &mut Scratch) {
        self.chain.link_poses_into(q, &mut s.frames, &mut s.links);
        let flange = s.frames.last().copied().unwrap_or_else(Iso::identity) * self.chain.tip_offset;
        s.bodies.clear();
        s.centres.clear();
        s.poses.clear();
        s.segments.clear();
        for (i, e) in self.moving.iter().enumerate() {
            let body_pose = if i >= self.first_gripper {
                let g = self
                    .gripper
                    .as_ref()
                    .expect("gripper elements imply a gripper");
                let part = match self.bodies[e.body].kind {
                    BodyKind::Gripper(p) => p,
                    _ => unreachable!("elements after first_gripper are gripper parts"),
                };
                flange * g.mount * g.part_pose(part, jaw)
            } else {
                match self.bodies[e.body].kind {
                    BodyKind::Link(l) => s.links[l],
                    _ => unreachable!("elements before first_gripper are links"),
                }
            };
            s.centres
                .push((body_pose * nalgebra::Point3::from(e.center)).coords);
            s.bodies.push(body_pose);
        }
        s.poses.resize_with(self.moving.len(), OnceCell::new);
        s.segments.resize_with(self.moving.len(), OnceCell::new);
    }

    /// TCP pose at `q` (the flange when there is no gripper).
    pub fn tcp_pose(&self, q: &[f64]) -> Iso {
        self.chain.tip_pose(q) * self.tcp_in_flange()
    }

    /// The TCP in the flange frame (the identity when there is no gripper): IK for a TCP target
    /// solves for `target * tcp_in_flange().inverse()`.
    pub fn tcp_in_flange(&self) -> Iso {
        self.gripper
            .as_ref()
            .map_or_else(Iso::identity, |g| g.tcp_in_flange())
    }

    /// Is the configuration free of collision? Returns the first pair found in contact, checking
    /// the gripper against the scene first, then the links, the held object, and self-collision.
    pub fn check(&self, query: &CollisionQuery) -> Option<Hit> {
        let mut s = Scratch::default();
        self.check_with(query, &mut s)
    }

    /// As [`CollisionWorld::check`], reusing buffers.
    pub fn check_with(&self, query: &CollisionQuery, s: &mut Scratch) -> Option<Hit> {
        let mut touch = Touch {
            margin: query.margin,
        };
        self.walk(query, s, &mut touch, true)
    }

    /// As [`CollisionWorld::check_with`] without the gripper's pairs with the fixed scene and
    /// the object: for a configuration whose gripper sits where [`CollisionWorld::check_gripper_at`]
    /// (or, for a grasp known clear, [`CollisionWorld::check_gripper_scene`]) has already found
    /// it free with the same jaw and margin. Those pairs are the same at every IK solution of one
    /// target, since the gripper is where the target puts it whatever the arm's joints; the
    /// solutions' TCP matches the target to the IK's 1e-9 m, far inside the shapes' single
    /// precision. Its pairs with the links and the held object are checked as ever.
    pub fn check_arm_with(&self, query: &CollisionQuery, s: &mut Scratch) -> Option<Hit> {
        let mut touch = Touch {
            margin: query.margin,
        };
        self.walk(query, s, &mut touch, false)
    }

    /// Every pair of bodies `query` checks, in the order [`CollisionWorld::check`] checks them
    /// (the gripper against the scene first, then the links, the held object, and
    /// self-collision), each with a lower bound of its distance from bounding volumes; the first
    /// pair `visitor` stops at is returned. Unless `gripper_scene`, the gripper's pairs with the
    /// fixed scene and the object are left out (see [`CollisionWorld::check_arm_with`]).
    pub(super) fn walk<V: PairVisitor>(
        &self,
        query: &CollisionQuery,
        s: &mut Scratch,
        visitor: &mut V,
        gripper_scene: bool,
    ) -> Option<Hit> {
        self.place(query.q, query.jaw, s);
        let s = &*s;
        let object = match (&self.object, query.object) {
            (Some(e), Some(p)) => Some((e, Placed::new(e, &p))),
            _ => None,
        };
        let held = match (&self.held, query.held) {
            (Some(e), Some(h)) => Some((e, Placed::new(e, &(self.tcp_pose(query.q) * h)))),
            _ => None,
        };
        let held_mover = self.moving.len();
        // pairs whose spheres are farther apart than this go by without a root
        let beyond = visitor.ignores_beyond();
        let far = |d2: f64, radii: f64| d2 > (radii + beyond) * (radii + beyond);
        // the capsule bound costs a segment distance: only when the sphere's does not settle it
        let tighten = |v: &V, bound: f64, movers: Movers, capsule: &dyn Fn() -> f64| {
            if v.refine(bound, movers) {
                bound.max(capsule())
            } else {
                bound
            }
        };
        // gripper first: it is the part most likely to touch the scene
        let order = (self.first_gripper..self.moving.len()).chain(0..self.first_gripper);
        for i in order {
            let e = &self.moving[i];
            let gripper = i >= self.first_gripper;
            let skip_scene = gripper && !gripper_scene;
            let skip_object = gripper && (query.grasp_clear || !gripper_scene);
            let c = &s.centres[i];
            let exempt = &self.fixed_allowed[i * self.fixed.len()..(i + 1) * self.fixed.len()];
            for (f, &exempt) in self.fixed.iter().zip(exempt) {
                if exempt || skip_scene {
                    continue;
                }
                let d2 = f.gap2(c, c);
                if far(d2, e.radius) {
                    continue;
                }
                let bound = tighten(visitor, d2.sqrt() - e.radius, Movers::One(i), &|| {
                    f.capsule_gap(s.segment(i, e), e.capsule_radius)
                });
                let poses = || (s.pose(i, e), f.parry_pose);
                if visitor.pair(bound, Movers::One(i), (&e.tested, &f.shape), poses) {
                    return Some(Hit {
                        a: e.body,
                        b: f.body,
                    });
                }
            }
            // the object resting, and the object held unless the pair is exempt
            let others = [
                object
                    .as_ref()
                    .filter(|_| !skip_object)
                    .map(|o| (o, Movers::One(i))),
                (held.as_ref())
                    .filter(|(h, _)| !self.allowed(e.body, h.body))
                    .map(|h| (h, Movers::Two(i, held_mover))),
            ];
            for ((o, op), movers) in others.into_iter().flatten() {
                let d2 = (c - op.centre).norm_squared();
                if far(d2, e.radius + o.radius) {
                    continue;
                }
                let bound = tighten(visitor, d2.sqrt() - e.radius - o.radius, movers, &|| {
                    capsule_gap((s.segment(i, e), e), (&op.segment, o))
                });
                let poses = || (s.pose(i, e), op.pose);
                if visitor.pair(bound, movers, (&e.tested, &o.tested), poses) {
                    return Some(Hit {
                        a: e.body,
                        b: o.body,
                    });
                }
            }
        }
        if let Some((h, hp)) = &held {
            for f in &self.fixed {
                let movers = Movers::One(held_mover);
                let d2 = f.gap2(&hp.centre, &hp.centre);
                if far(d2, h.radius) {
                    continue;
                }
                let bound = tighten(visitor, d2.sqrt() - h.radius, movers, &|| {
                    f.capsule_gap(&hp.segment, h.capsule_radius)
                });
                let poses = || (hp.pose, f.parry_pose);
                if visitor.pair(bound, movers, (&h.tested, &f.shape), poses) {
                    return Some(Hit {
                        a: h.body,
                        b: f.body,
                    });
                }
            }
        }
        for &(i, j) in &self.self_pairs {
            let (i, j) = (i as usize, j as usize);
            let (ea, eb) = (&self.moving[i], &self.moving[j]);
            let d2 = (s.centres[i] - s.centres[j]).norm_squared();
            if far(d2, ea.radius + eb.radius) {
                continue;
            }
            let sphere = d2.sqrt() - ea.radius - eb.radius;
            let bound = tighten(visitor, sphere, Movers::Two(i, j), &|| {
                capsule_gap((s.segment(i, ea), ea), (s.segment(j, eb), eb))
            });
            let poses = || (s.pose(i, ea), s.pose(j, eb));
            if visitor.pair(bound, Movers::Two(i, j), (&ea.tested, &eb.tested), poses) {
                return Some(Hit {
                    a: ea.body,
                    b: eb.body,
                });
            }
        }
        None
    }

    /// The first obstacle the object overlaps at `pose` (world frame), if any. The table is not
    /// counted: the object rests on it.
    pub fn object_blocked(&self, pose: &Iso) -> Option<usize> {
        let o = self.object.as_ref()?;
        let op = to_parry(&(pose * o.local));
        let c = (pose * nalgebra::Point3::from(o.center)).coords;
        self.fixed
            .iter()
            .filter(|f| matches!(self.bodies[f.body].kind, BodyKind::Obstacle(_)))
            .find(|f| {
                f.sphere_may_touch(&c, o.radius)
                    && touches(&op, &o.tested, &f.parry_pose, &f.shape, 0.0)
            })
            .map(|f| f.body)
    }

    /// Whether the table's top face lies under the point (x, y) (world frame); true without a table.
    pub fn on_table(&self, x: f64, y: f64) -> bool {
        self.fixed
            .iter()
            .find(|f| self.bodies[f.body].kind == BodyKind::Table)
            .is_none_or(|t| x >= t.mins.x && x <= t.maxs.x && y >= t.mins.y && y <= t.maxs.y)
    }

    /// The gripper alone, with its TCP at `tcp` (world frame), against the scene and the object:
    /// the cheap screen before any IK.
    pub fn check_gripper_at(
        &self,
        tcp: &Iso,
        jaw: f64,
        object: Option<&Iso>,
        margin: f64,
    ) -> Option<Hit> {
        self.check_gripper_parts(tcp, jaw, object, margin, true)
    }

    /// Whether a grasp of width `width`, its TCP at `tcp_in_object` in the object's frame,
    /// touches the object: the gripper is checked open to [`Gripper::clear_jaw`]. True for every
    /// pose of the object once true for one.
    pub fn gripper_touches_object(&self, tcp_in_object: &Iso, width: f64) -> bool {
        self.gripper_object_contact(tcp_in_object, width).is_some()
    }

    /// As [`CollisionWorld::gripper_touches_object`], naming the contact: the gripper part and
    /// the object.
    pub fn gripper_object_contact(&self, tcp_in_object: &Iso, width: f64) -> Option<Hit> {
        let jaw = self.gripper.as_ref()?.clear_jaw(width);
        self.check_gripper_parts(tcp_in_object, jaw, Some(&Iso::identity()), 0.0, false)
    }

    /// As [`CollisionWorld::check_gripper_at`], against the fixed scene only: for a grasp known
    /// to be clear of the object.
    pub fn check_gripper_scene(&self, tcp: &Iso, jaw: f64, margin: f64) -> Option<Hit> {
        self.check_gripper_parts(tcp, jaw, None, margin, true)
    }

    /// The gripper's parts against the fixed scene (when `scene`) and the object at `object`.
    fn check_gripper_parts(
        &self,
        tcp: &Iso,
        jaw: f64,
        object: Option<&Iso>,
        margin: f64,
        scene: bool,
    ) -> Option<Hit> {
        let g = self.gripper.as_ref()?;
        let frame = tcp * nalgebra::Translation3::new(0.0, 0.0, -g.params.tcp_offset);
        for e in &self.moving[self.first_gripper..] {
            let BodyKind::Gripper(part) = self.bodies[e.body].kind else {
                continue;
            };
            let body_pose = frame * g.part_pose(part, jaw);
            let pose = to_parry(&(body_pose * e.local));
            let c = (body_pose * nalgebra::Point3::from(e.center)).coords;
            for f in self.fixed.iter().filter(|_| scene) {
                if f.sphere_may_touch(&c, e.radius + margin)
                    && touches(&pose, &e.tested, &f.parry_pose, &f.shape, margin)
                {
                    return Some(Hit {
                        a: e.body,
                        b: f.body,
                    });
                }
            }
            if let (Some(o), Some(op)) = (&self.object, object)
                && let Some(hit) = self.element_vs(e, &pose, &c, o, op, margin)
            {
                return Some(hit);
            }
        }
        None
    }

    /// A moving element against the object element at world pose `body_pose`.
    fn element_vs(
        &self,
        e: &Element,
        pose: &parry3d::math::Pose,
        c: &Vector3<f64>,
        o: &Element,
        body_pose: &Iso,
        m: f64,
    ) -> Option<Hit> {
        let oc = body_pose * nalgebra::Point3::from(o.center);
        let r = e.radius + o.radius + m;
        if (c - oc.coords).norm_squared() > r * r {
            return None;
        }
        let op = to_parry(&(body_pose * o.local));
        touches(pose, &e.tested, &op, &o.tested, m).then_some(Hit {
            a: e.body,
            b: o.body,
        })
    }

    /// Every element's world pose for a query, with no early outs: what a brute-force check or a
    /// renderer needs. Each entry: (body, pose, shape).
    pub fn placed_elements(
        &self,
        query: &CollisionQuery,
    ) -> Vec<(usize, parry3d::math::Pose, SharedShape)> {
        let mut s = Scratch::default();
        self.place(query.q, query.jaw, &mut s);
        let mut out: Vec<_> = (self.moving.iter().enumerate())
            .map(|(i, e)| (e.body, s.pose(i, e), e.shape.clone()))
            .collect();
        out.extend(
            self.fixed
                .iter()
                .map(|f| (f.body, to_parry(&f.pose), f.shape.clone())),
        );
        if let (Some(o), Some(p)) = (&self.object, query.object) {
            out.push((o.body, to_parry(&(p * o.local)), o.shape.clone()));
        }
        if let (Some(h), Some(hp)) = (&self.held, query.held) {
            let p = self.tcp_pose(query.q) * hp * h.local;
            out.push((h.body, to_parry(&p), h.shape.clone()));
        }
        out
    }
}

/// A lower bound of the distance between two shapes (0 when they touch), measured no tighter
/// than `cap` where that saves work: a mesh's bound of at least `cap` comes back as `cap`. For
/// convex shapes (support maps), the gap between their support planes across the direction
/// joining the closest points GJK found ([`support_gap`]): GJK stops within a tolerance, so the
/// distance it reports can exceed the true one (a cylinder 5.5 mm from a box by parry's distance
/// was at most 4.7 mm from it by brute force), while two parallel support planes cannot lie
/// farther apart than the shapes. A mesh against a convex shape, triangle by triangle with cheap
/// bounds first ([`mesh::gap`]); other pairs (two meshes, compounds), parry's distance.
pub(super) fn gap_lower_bound(
    p1: &parry3d::math::Pose,
    s1: &SharedShape,
    p2: &parry3d::math::Pose,
    s2: &SharedShape,
    cap: f64,
) -> f64 {
    let (a, b) = (s1.as_support_map(), s2.as_support_map());
    match (a, b, s1.as_trimesh(), s2.as_trimesh()) {
        (Some(a), Some(b), _, _) => support_gap(p1, &*s1.0, a, p2, &*s2.0, b),
        (None, Some(b), Some(m), _) => mesh::gap(p1, m, p2, &*s2.0, b, cap),
        (Some(a), None, _, Some(m)) => mesh::gap(p2, m, p1, &*s1.0, a, cap),
        _ => parry3d::query::distance(p1, &*s1.0, p2, &*s2.0)
            .map_or(0.0, |d| (d.distance as f64).max(0.0)),
    }
}

/// The gap between the support planes of two convex shapes (each a shape and its support map)
/// across the direction joining the closest points GJK finds: a lower bound of their distance,
/// 0 where GJK finds them touching.
fn support_gap(
    p1: &parry3d::math::Pose,
    s1: &dyn parry3d::shape::Shape,
    a: &dyn parry3d::shape::SupportMap,
    p2: &parry3d::math::Pose,
    s2: &dyn parry3d::shape::Shape,
    b: &dyn parry3d::shape::SupportMap,
) -> f64 {
    use parry3d::query::ClosestPoints;
    match parry3d::query::closest_points(p1, s1, p2, s2, f32::MAX) {
        Ok(ClosestPoints::WithinMargin(x, y)) => {
            let d = x - y;
            let len = d.length();
            if len <= 0.0 {
                return 0.0;
            }
            let n = d / len;
            let low_a = a.support_point(p1, -n).dot(n) as f64;
            let high_b = b.support_point(p2, n).dot(n) as f64;
            (low_a - high_b).max(0.0)
        }
        _ => 0.0,
    }
}

/// Whether two shapes touch: overlap when `margin` is 0, closer than `margin` otherwise. A pair
/// parry cannot test counts as touching, which errs on the safe side.
///
/// Overlap is parry's intersection test, confirmed where it rests on a stalled GJK
/// ([`separation::overlap`]): parry's GJK stalls on some pairs of convex shapes millimetres
/// apart and calls them intersecting, where the pre-pass's spheres, which enclose the shapes,
/// call them free, so the two checks would disagree on the shapes' own geometry. Such a pair is
/// free when a plane separates the two with at least [`GAP_SLACK`] (0.1 mm) on either side, a
/// proof by two support points (a thousand times their single-precision rounding apart), so no
/// pair freed this way touches; one closer than that, or that the proof does not settle, stays
/// touching, on the safe side. The proof runs only where GJK stalled; an intersection GJK
/// proves (its simplex a tetrahedron round the origin) costs nothing more. Closer than a margin
/// is by [`gap_lower_bound`], a rigorous lower bound of the distance, so a pair it calls apart
/// is at least `margin` apart.
#[inline]
pub(super) fn touches(
    p1: &parry3d::math::Pose,
    s1: &SharedShape,
    p2: &parry3d::math::Pose,
    s2: &SharedShape,
    margin: f64,
) -> bool {
    if let Some(t) = aabox::touches(p1, s1, p2, s2, margin) {
        return t;
    }
    if margin > 0.0 {
        // a lower bound: parry's distance can overstate where its GJK stalls (and against a
        // mesh answer 0 for a triangle millimetres away); a convex pair the bound leaves short
        // is looked at again in double precision
        gap_lower_bound(p1, s1, p2, s2, margin) < margin
            && !separation::apart(p1, s1, p2, s2, margin)
    } else {
        separation::overlap(p1, s1, p2, s2, GAP_SLACK)
    }
}

#[cfg(test)]
mod capsule_tests {
    use super::*;

    #[test]
    fn segment_distance_matches_sampling() {
        let mut x = 0.37f64;
        let mut next = || {
            x = (x * 997.0 + 0.123).fract();
            x * 2.0 - 1.0
        };
        for _ in 0..200 {
            let mut p = || Vector3::new(next(), next(), next());
            let (p0, p1, q0, q1) = (p(), p(), p(), p());
            let exact = segment_distance2(&p0, &p1, &q0, &q1).sqrt();
            let mut sampled = f64::INFINITY;
            for i in 0..=200 {
                for j in 0..=200 {
                    let a = p0 + (p1 - p0) * (i as f64 / 200.0);
                    let b = q0 + (q1 - q0) * (j as f64 / 200.0);
                    sampled = sampled.min((a - b).norm());
                }
            }
            assert!(exact <= sampled + 1e-12, "{exact} > {sampled}");
            assert!(sampled - exact < 0.02, "{exact} vs {sampled}");
        }
        // parallel and degenerate segments
        let o = Vector3::zeros();
        let (x1, y1) = (Vector3::x(), Vector3::y());
        assert!((segment_distance2(&o, &x1, &y1, &(y1 + x1)) - 1.0).abs() < 1e-12);
        assert!((segment_distance2(&o, &o, &y1, &y1) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn capsules_hold_their_shapes() {
        let hull = SharedShape::convex_hull(&[
            parry3d::math::Vector::new(0.0, 0.0, 0.0),
            parry3d::math::Vector::new(0.3, 0.02, 0.01),
            parry3d::math::Vector::new(0.1, 0.05, -0.04),
            parry3d::math::Vector::new(0.2, -0.03, 0.03),
            parry3d::math::Vector::new(0.05, 0.01, 0.06),
        ])
        .unwrap();
        let local = crate::math::iso_from_xyz_rpy([0.1, -0.2, 0.3], [0.4, 0.5, -0.6]);
        let cases = [
            (hull, local),
            (SharedShape::cuboid(0.2, 0.03, 0.05), local),
            (shapes::cylinder_z(0.04, 0.4).shape, local),
        ];
        for (shape, local) in cases {
            let ((a, b), r) = bounding_capsule(&shape, &local);
            let aabb = shape.compute_local_aabb();
            // every support point of the shape lies inside the capsule
            let support = shape.as_support_map().unwrap();
            for k in 0..500 {
                let t = k as f32 * 0.7;
                let d =
                    parry3d::math::Vector::new(t.sin() * (3.0 * t).cos(), t.cos(), (2.0 * t).sin());
                let p = support.local_support_point(d.normalize());
                let p = (local * nalgebra::Point3::new(p.x as f64, p.y as f64, p.z as f64)).coords;
                assert!(segment_distance2(&a, &b, &p, &p).sqrt() <= r, "{p:?}");
            }
            // and it is tighter than the bounding sphere for a long shape
            let size = aabb.maxs - aabb.mins;
            assert!(r <= size.length() as f64);
        }
    }
}
