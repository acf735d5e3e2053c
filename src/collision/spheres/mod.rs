//! Spheres that enclose the robot's collision shapes: the model a vectorised check (VAMP's,
//! Thomason, Kingston and Kavraki 2024) places and tests eight configurations at a time.
//!
//! Each shape is covered by a union of spheres that holds all of it, so a sphere check that
//! answers "free" is free on the shapes, and through them on the real meshes (which the shapes
//! enclose, see [`super::enclose`]). How tight the cover is, is set by `excess`: no sphere reaches
//! more than about `excess` metres past the shape it covers. The covers:
//!
//! - a ball is itself;
//! - a capsule is spheres centred along its segment, at most `s` apart, each of radius
//!   `sqrt(r^2 + (s/2)^2)`: a point within `r` of the segment is within `s/2` (along it) of a
//!   centre;
//! - a cylinder is spheres centred along its axis, one per slab of height `s`, of radius
//!   `sqrt(R^2 + (s/2)^2)` (a flat one, shorter than its radius, as any other shape);
//! - a box is a grid of cells, in layers through its thinnest side, each cell's circumscribed
//!   sphere; any other shape by the cells of its local bounding box that can meet it.
//!
//! Spheres fit flat faces badly: at a cylinder's flat ends the spheres on its axis reach up to
//! about its radius past it, and at a box's edges about twice `excess`.
//!
//! The check here ([`RobotSpheres::check`]) is the scalar reference: each robot body's spheres
//! against the exact shapes of the scene (parry's point query), and for a pair of robot bodies
//! the allowed-collision matrix does not exempt, each body's spheres against the other's exact
//! shapes: the pair is clear when either way is. Both ways are conservative, and taking the
//! clearer one halves how far the covers' excess counts: a sphere pair would add both bodies'
//! excess, a sphere against a shape only one (on the quickstart draw, 5 mm covers were 9.2 %
//! conservative with sphere pairs and 1.9 % this way).

use nalgebra::{Point3, Vector3};
use parry3d::shape::SharedShape;

use super::world::{BodyKind, CollisionQuery, CollisionWorld, Hit};
use crate::math::Iso;

mod lanes;
pub use lanes::{LANE_EPS, LANES, SphereLanes, SphereScene};

/// How far past the exact cover every radius reaches (metres): the shapes are single precision.
const PAD: f64 = 1e-5;

/// The robot's boxes (the base plate, the palm, the fingers) are covered at this many times the
/// cylinders' excess. A box's cells grow as the inverse square of the excess and its cover
/// reaches up to twice the excess past its edges, while the pairs the spheres are cautious
/// about are mostly between cylinders: on the quickstart draw (`tests/spheres.rs`) 5 mm on the
/// cylinders and 15 mm on the boxes gave 86 spheres and 2.2 % conservative, 5 mm on both 439
/// spheres and 1.9 %.
pub const BOX_EXCESS: f64 = 3.0;

/// The excess of the covers the collision world's pre-pass uses ([`CollisionWorld::sphere_lanes`]),
/// metres: 86 spheres for our Nova2 and its gripper, 2.2 % conservative on the quickstart draw.
pub const PREPASS_EXCESS: f64 = 0.005;

/// A sphere, centre and radius in metres, in the frame of the shape or body it covers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Its centre.
    pub center: Vector3<f64>,
    /// Its radius.
    pub radius: f64,
}

impl Sphere {
    /// Whether `p` (same frame) lies inside or on it.
    pub fn holds(&self, p: &Vector3<f64>) -> bool {
        (p - self.center).norm() <= self.radius
    }
}

/// Spheres whose union holds `shape`, in the shape's own frame, reaching at most `excess` metres
/// (> 0) past a capsule, a cylinder's side or a box's broad faces (see the module for the rest).
pub fn cover(shape: &SharedShape, excess: f64) -> Vec<Sphere> {
    let e = excess.max(1e-4);
    if let Some(b) = shape.as_ball() {
        return vec![sphere(Vector3::zeros(), b.radius as f64)];
    }
    if let Some(c) = shape.as_capsule() {
        let v = |p: parry3d::math::Vector| Vector3::new(p.x as f64, p.y as f64, p.z as f64);
        let (a, b, r) = (v(c.segment.a), v(c.segment.b), c.radius as f64);
        let n = slabs((b - a).norm(), r, e);
        let s = (b - a).norm() / n as f64;
        return (0..=n)
            .map(|k| sphere(a + (b - a) * (k as f64 / n as f64), r.hypot(s / 2.0)))
            .collect();
    }
    if let Some(c) = shape.as_cylinder() {
        // parry's cylinders stand along their local y
        let (h, r) = (c.half_height as f64, c.radius as f64);
        // a flat one is covered as any other shape: the cells of its box that can meet it
        if h >= r / 2.0 {
            let n = slabs(2.0 * h, r, e);
            let s = 2.0 * h / n as f64;
            return (0..n)
                .map(|k| {
                    let at = Vector3::new(0.0, -h + s * (k as f64 + 0.5), 0.0);
                    sphere(at, r.hypot(s / 2.0))
                })
                .collect();
        }
    }
    if let Some(c) = shape.as_cuboid() {
        let h = c.half_extents;
        let half = Vector3::new(h.x as f64, h.y as f64, h.z as f64);
        return cover_box(&Vector3::zeros(), &half, e);
    }
    // any other shape: the cells of its bounding box that can meet it (a cell farther from the
    // shape than its circumscribed radius does not)
    let bb = shape.compute_local_aabb();
    let lo = Vector3::new(bb.mins.x as f64, bb.mins.y as f64, bb.mins.z as f64);
    let hi = Vector3::new(bb.maxs.x as f64, bb.maxs.y as f64, bb.maxs.z as f64);
    let mut cells = cover_box(&((lo + hi) / 2.0), &((hi - lo) / 2.0), e);
    cells.retain(|s| {
        let c = s.center;
        let p = parry3d::math::Vector::new(c.x as f32, c.y as f32, c.z as f32);
        let d = shape.distance_to_point(&parry3d::math::Pose::IDENTITY, p, true) as f64;
        d <= s.radius
    });
    cells
}

/// A ball padded for single precision.
fn sphere(center: Vector3<f64>, radius: f64) -> Sphere {
    Sphere {
        center,
        radius: radius + PAD + 1e-6 * radius,
    }
}

/// How many equal pieces a length `len` along an axis splits into so that spheres of a tube of
/// radius `r` reach at most `e` past it: each piece at most `2 sqrt(2 r e + e^2)` long.
fn slabs(len: f64, r: f64, e: f64) -> usize {
    let s = 2.0 * (2.0 * r * e + e * e).sqrt();
    ((len / s).ceil() as usize).max(1)
}

/// A box of half extents `half` about `center`: layers of cells through its thinnest side, each
/// of half thickness `c <= 2 e`, square-ish cells across the others of half size `u` with
/// `2 u^2 + c^2 <= (c + e)^2` (so a sphere reaches at most `e` past the broad faces), each cell
/// covered by its circumscribed sphere.
fn cover_box(center: &Vector3<f64>, half: &Vector3<f64>, e: f64) -> Vec<Sphere> {
    let thin = half.imin();
    let layers = ((half[thin] / (2.0 * e)).ceil() as usize).max(1);
    let c = half[thin] / layers as f64;
    let u = ((2.0 * c * e + e * e) / 2.0).sqrt();
    let n: [usize; 3] = std::array::from_fn(|i| {
        if i == thin {
            layers
        } else {
            ((half[i] / u).ceil() as usize).max(1)
        }
    });
    let cell = Vector3::from_fn(|i, _| half[i] / n[i] as f64);
    let radius = cell.norm();
    let mut out = Vec::with_capacity(n[0] * n[1] * n[2]);
    for i in 0..n[0] {
        for j in 0..n[1] {
            for k in 0..n[2] {
                let at = Vector3::new(
                    -half.x + cell.x * (2 * i + 1) as f64,
                    -half.y + cell.y * (2 * j + 1) as f64,
                    -half.z + cell.z * (2 * k + 1) as f64,
                );
                out.push(sphere(center + at, radius));
            }
        }
    }
    out
}

/// One robot body's spheres, in the body frame, with one sphere that holds them all.
#[derive(Debug, Clone, PartialEq)]
pub struct BodySpheres {
    /// Index into [`CollisionWorld::bodies`].
    pub body: usize,
    /// The cover of every shape of the body.
    pub spheres: Vec<Sphere>,
    /// A sphere that holds all of `spheres`: the coarse test before the fine ones.
    pub bound: Sphere,
}

/// The robot's bodies (links and gripper parts) as spheres, built once from a collision world.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotSpheres {
    bodies: Vec<BodySpheres>,
    /// Per robot shape, in the world's order: the index into `bodies` and the shape's transform
    /// in the body frame.
    shapes: Vec<(usize, Iso)>,
    excess: f64,
}

impl RobotSpheres {
    /// The spheres of `world`'s robot shapes: cylinders' and capsules' reaching at most about
    /// `excess` metres past their sides, boxes' covered at [`BOX_EXCESS`] times `excess` (see
    /// there).
    pub fn new(world: &CollisionWorld, excess: f64) -> Self {
        let mut bodies: Vec<BodySpheres> = Vec::new();
        let mut shapes = Vec::new();
        for (body, local, shape) in world.robot_shapes() {
            let i = bodies
                .iter()
                .position(|b| b.body == body)
                .unwrap_or_else(|| {
                    bodies.push(BodySpheres {
                        body,
                        spheres: Vec::new(),
                        bound: Sphere {
                            center: Vector3::zeros(),
                            radius: 0.0,
                        },
                    });
                    bodies.len() - 1
                });
            shapes.push((i, *local));
            let e = match shape.as_cuboid() {
                Some(_) => BOX_EXCESS * excess,
                None => excess,
            };
            bodies[i]
                .spheres
                .extend(cover(shape, e).iter().map(|s| Sphere {
                    center: (local * Point3::from(s.center)).coords,
                    radius: s.radius,
                }));
        }
        for b in &mut bodies {
            b.bound = bounding(&b.spheres);
        }
        Self {
            bodies,
            shapes,
            excess,
        }
    }

    /// The bodies' spheres (body frame), in the order the world lists its robot shapes.
    pub fn bodies(&self) -> &[BodySpheres] {
        &self.bodies
    }

    /// The `excess` the covers were made with, metres.
    pub fn excess(&self) -> f64 {
        self.excess
    }

    /// The robot at `query` (its configuration and jaw; the object at its pose when given)
    /// against the table, the obstacles and the object, and against itself, on the spheres: the
    /// first contact, or `None` when clear. Each body's spheres are tested against the exact
    /// shapes of the scene; a pair of robot bodies the allowed-collision matrix leaves to check
    /// is clear when either body's spheres clear the other's exact shapes (both tests are
    /// conservative). Conservative: "free" here is free on the exact shapes. The held object is
    /// not modelled yet: such a query is answered by the exact check.
    pub fn check(&self, world: &CollisionWorld, query: &CollisionQuery) -> Option<Hit> {
        if query.held.is_some() {
            return world.check(query);
        }
        let m = query.margin;
        let placed = world.placed_elements(query);
        let (robot, scene) = placed.split_at(self.shapes.len());
        // the robot's shapes come first, in the world's order
        let mut placed_spheres: Vec<Vec<Sphere>> = vec![Vec::new(); self.bodies.len()];
        let mut done = vec![false; self.bodies.len()];
        for ((i, local), (_, pose, _)) in self.shapes.iter().zip(robot) {
            if std::mem::replace(&mut done[*i], true) {
                continue;
            }
            let body_pose = crate::math::from_parry(pose) * local.inverse();
            placed_spheres[*i] = (self.bodies[*i].spheres.iter())
                .map(|s| Sphere {
                    center: (body_pose * Point3::from(s.center)).coords,
                    radius: s.radius,
                })
                .collect();
        }
        for (body, pose, shape) in scene {
            for (b, spheres) in self.bodies.iter().zip(&placed_spheres) {
                if world.allowed(b.body, *body) || grasp_clear_pair(world, query, b.body, *body) {
                    continue;
                }
                if !clear(spheres, [(pose, shape)], m) {
                    return Some(Hit {
                        a: b.body,
                        b: *body,
                    });
                }
            }
        }
        for i in 0..self.bodies.len() {
            for j in i + 1..self.bodies.len() {
                let (a, b) = (self.bodies[i].body, self.bodies[j].body);
                if world.allowed(a, b) {
                    continue;
                }
                let of = |k: usize| {
                    (robot.iter())
                        .filter(move |(body, _, _)| *body == k)
                        .map(|(_, pose, shape)| (pose, shape))
                };
                if !clear(&placed_spheres[i], of(b), m) && !clear(&placed_spheres[j], of(a), m) {
                    return Some(Hit { a, b });
                }
            }
        }
        None
    }
}

/// Whether every one of `spheres` lies farther than `margin` from every one of `shapes` (placed
/// in the world), by parry's point query.
fn clear<'a>(
    spheres: &[Sphere],
    shapes: impl IntoIterator<Item = (&'a parry3d::math::Pose, &'a SharedShape)>,
    margin: f64,
) -> bool {
    shapes.into_iter().all(|(pose, shape)| {
        spheres.iter().all(|s| {
            let c = s.center;
            let p = parry3d::math::Vector::new(c.x as f32, c.y as f32, c.z as f32);
            (shape.distance_to_point(pose, p, true) as f64) > s.radius + margin
        })
    })
}

/// The gripper-object pairs a query known clear of its grasp skips.
fn grasp_clear_pair(world: &CollisionWorld, q: &CollisionQuery, a: usize, b: usize) -> bool {
    q.grasp_clear
        && matches!(world.bodies()[a].kind, BodyKind::Gripper(_))
        && world.bodies()[b].kind == BodyKind::Object
}

/// A sphere holding every one of `spheres` (centred on their centres' box).
fn bounding(spheres: &[Sphere]) -> Sphere {
    let Some(first) = spheres.first() else {
        return Sphere {
            center: Vector3::zeros(),
            radius: 0.0,
        };
    };
    let (mut lo, mut hi) = (first.center, first.center);
    for s in spheres {
        lo = lo.inf(&s.center);
        hi = hi.sup(&s.center);
    }
    let center = (lo + hi) / 2.0;
    let radius = spheres
        .iter()
        .map(|s| (s.center - center).norm() + s.radius)
        .fold(0.0, f64::max);
    Sphere { center, radius }
}

#[cfg(test)]
mod tests {
    use super::*;
    use parry3d::math::{Pose, Vector as V};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn shapes() -> Vec<(&'static str, SharedShape)> {
        vec![
            ("ball", SharedShape::ball(0.04)),
            (
                "capsule",
                SharedShape::capsule(V::new(0.0, -0.1, 0.02), V::new(0.05, 0.12, 0.0), 0.03),
            ),
            ("long cylinder", SharedShape::cylinder(0.15, 0.05)),
            ("flat cylinder", SharedShape::cylinder(0.01, 0.08)),
            ("finger box", SharedShape::cuboid(0.02, 0.01, 0.065)),
            ("cube", SharedShape::cuboid(0.05, 0.05, 0.05)),
            (
                "hull",
                SharedShape::convex_hull(&[
                    V::new(0.0, 0.0, 0.0),
                    V::new(0.1, 0.0, 0.0),
                    V::new(0.0, 0.08, 0.0),
                    V::new(0.0, 0.0, 0.06),
                    V::new(0.07, 0.07, 0.05),
                ])
                .unwrap(),
            ),
        ]
    }

    /// Points inside `shape` (its own frame), drawn uniformly in its bounding box.
    fn inside(shape: &SharedShape, n: usize, rng: &mut ChaCha8Rng) -> Vec<Vector3<f64>> {
        let bb = shape.compute_local_aabb();
        let mut out = Vec::new();
        while out.len() < n {
            let p = V::new(
                rng.random_range(bb.mins.x..=bb.maxs.x),
                rng.random_range(bb.mins.y..=bb.maxs.y),
                rng.random_range(bb.mins.z..=bb.maxs.z),
            );
            if shape.contains_point(&Pose::IDENTITY, p) {
                out.push(Vector3::new(p.x as f64, p.y as f64, p.z as f64));
            }
        }
        out
    }

    #[test]
    fn every_point_of_a_shape_lies_in_its_cover() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for excess in [0.002, 0.01, 0.03] {
            for (name, shape) in shapes() {
                let cover = cover(&shape, excess);
                // the box's corners and the interior, and the points on the surface too: the
                // farthest point of the shape along many directions
                let mut points = inside(&shape, 4000, &mut rng);
                for _ in 0..2000 {
                    let d = V::new(
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                    )
                    .normalize();
                    let s = shape.as_support_map().unwrap().local_support_point(d);
                    points.push(Vector3::new(s.x as f64, s.y as f64, s.z as f64));
                }
                for p in &points {
                    assert!(
                        cover.iter().any(|s| s.holds(p)),
                        "{name}, excess {excess}: {p:?} is in no sphere of {}",
                        cover.len()
                    );
                }
            }
        }
    }

    #[test]
    fn a_cover_reaches_little_past_its_shape() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let excess = 0.005;
        for (name, shape) in shapes() {
            let cover = cover(&shape, excess);
            // the farthest any sphere reaches outside the shape, sampled on the spheres
            let mut worst: f64 = 0.0;
            for s in &cover {
                for _ in 0..200 {
                    let d = Vector3::new(
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                    )
                    .normalize();
                    let p = s.center + s.radius * d;
                    let v = V::new(p.x as f32, p.y as f32, p.z as f32);
                    worst = worst.max(shape.distance_to_point(&Pose::IDENTITY, v, true) as f64);
                }
            }
            eprintln!(
                "{name}: {} spheres, reach {:.1} mm past it",
                cover.len(),
                1e3 * worst
            );
            // a ball exactly, a capsule within `excess`; a box (and any shape covered as its
            // bounding box) within twice it at its edges; a cylinder's flat ends are where
            // spheres on its axis reach farthest
            match name {
                "ball" => assert!(worst < 1e-4),
                "capsule" => assert!(worst <= excess + 1e-4, "{worst}"),
                "finger box" | "cube" => assert!(worst <= 2.0 * excess + 1e-4, "{name}: {worst}"),
                _ => assert!(worst < 0.04, "{name}: {worst}"),
            }
        }
    }
}
