//! Physics check of predicted placements: drop the object a few millimetres onto a table in
//! rapier3d and see whether it comes to rest the way [`stable_placements`] said it would.
//!
//! Each drop is its own single-threaded rapier world (rapier's `parallel` feature is off), so a
//! drop is deterministic and [`check_placements`] can run drops in parallel with rayon without
//! changing any result.
//!
//! Three departures from rapier's defaults, each needed for flat resting contact to be right
//! (see the comments where they are made): the collider gets "feet" under hull faces of more than
//! four corners (parry uses only four corners of a face for contacts), contact clustering is off
//! (it made compound colliders roll off narrow facets), and the solver runs 8 iterations, not 4
//! (tall objects on small faces jittered or toppled).
//!
//! [`stable_placements`]: crate::geometry::placement::stable_placements

use nalgebra::{Isometry3, Vector3};
use rapier3d::math::Pose;
use rapier3d::parry::shape::ConvexPolyhedron;
use rapier3d::prelude::{
    ColliderBuilder, MassProperties as RapierMass, PhysicsWorld, RigidBody, RigidBodyBuilder,
    RigidBodyHandle, SharedShape,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::geometry::placement::Placement;
use crate::geometry::{MassProperties, TriMesh};
use crate::math::{Iso, to_parry};
use crate::validate::{FieldError, non_negative, positive_at_most, within};

/// Corners kept of a face for its feet (see [`feet`]): a 96-gon's support becomes the inscribed
/// 24-gon, 0.9% narrower.
const MAX_FOOT_CORNERS: usize = 24;
/// Simulation rate (Hz).
pub const RATE: f64 = 240.0;
/// A body is at rest once its speeds stay below these for [`REST_TIME`] (or its pose stays within
/// these speeds times [`REST_TIME`] of where it was): linear (m/s)...
const REST_LINEAR: f64 = 2e-3;
/// ... and angular (rad/s).
const REST_ANGULAR: f64 = 2e-2;
/// Seconds the speeds must stay below the thresholds.
const REST_TIME: f64 = 0.2;

/// The object's collision shape in the simulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ColliderKind {
    /// The convex hull of the mesh (what the quasi-static placement model assumes).
    #[default]
    Hull,
    /// Parry's VHACD convex decomposition (rapier's `ColliderBuilder::convex_decomposition`):
    /// closer to a concave object, much slower to build.
    Decomposition,
    /// The triangle mesh itself: exact, for a body that touches only convex shapes (fingers, a
    /// table).
    Mesh,
}

/// Options of [`drop_test`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DropOptions {
    /// Coulomb friction coefficient of the object and of the table, >= 0 (default 0.5).
    pub friction: f64,
    /// How far above its placement pose the object starts, metres, 0 to 1 (default 0.003).
    pub drop_height: f64,
    /// Largest tilt from the predicted orientation that still counts as the same placement,
    /// degrees, 0 to 180 (default 2).
    pub tolerance_deg: f64,
    /// Simulated seconds before giving up on the object coming to rest, in (0, 60] (default 2).
    pub max_time: f64,
    /// Collision shape of the object (default the convex hull).
    pub collider: ColliderKind,
}

impl Default for DropOptions {
    fn default() -> Self {
        Self {
            friction: 0.5,
            drop_height: 0.003,
            tolerance_deg: 2.0,
            max_time: 2.0,
            collider: ColliderKind::Hull,
        }
    }
}

impl DropOptions {
    /// The ranges of the fields' doc comments.
    pub fn validate(&self) -> Result<(), FieldError> {
        non_negative("friction", self.friction)?;
        within("drop_height", self.drop_height, 0.0, 1.0)?;
        within("tolerance_deg", self.tolerance_deg, 0.0, 180.0)?;
        positive_at_most("max_time", self.max_time, 60.0)
    }
}

/// What one drop did.
#[derive(Debug, Clone, Serialize)]
pub struct DropResult {
    /// Where the object came to rest (or was when the time ran out).
    pub final_pose: Iso,
    /// Angle between the world-up vector seen from the object at the end and in the predicted
    /// pose, degrees (yaw about the vertical does not count).
    pub tilt_deg: f64,
    /// It came to rest within `max_time`.
    pub settled: bool,
    /// Settled within `tolerance_deg` of the predicted orientation.
    pub ok: bool,
    /// Why not, when not ok.
    pub reason: Option<String>,
}

/// Drops `mesh` (with mass properties `mass`, mesh frame) from `drop_height` above
/// `placement_pose` onto a table whose top is `z = 0`, and simulates at 240 Hz until it rests
/// (linear speed below 2 mm/s and angular speed below 0.02 rad/s for 0.2 s, or its pose staying
/// within 0.4 mm and 0.23 degrees of one pose for 0.2 s) or `max_time` passes.
/// The body's mass, centre of mass and inertia are set from `mass`, not recomputed from the
/// collider. Ok when it settled with its up vector within `tolerance_deg` of the predicted one.
pub fn drop_test(
    mesh: &TriMesh,
    mass: &MassProperties,
    placement_pose: &Iso,
    opts: &DropOptions,
) -> DropResult {
    match collider_shape(mesh, opts.collider) {
        Some(shape) => simulate(&shape, mesh, mass, placement_pose, opts),
        None => failed(placement_pose, "no collision shape: the mesh is degenerate"),
    }
}

/// [`drop_test`] for each placement's pose, in parallel (each drop is independent, so the results
/// do not depend on the thread count). The collision shape is built once.
pub fn check_placements(
    mesh: &TriMesh,
    mass: &MassProperties,
    placements: &[Placement],
    opts: &DropOptions,
) -> Vec<DropResult> {
    let Some(shape) = collider_shape(mesh, opts.collider) else {
        return placements
            .iter()
            .map(|p| failed(&p.pose, "no collision shape: the mesh is degenerate"))
            .collect();
    };
    placements
        .par_iter()
        .map(|p| simulate(&shape, mesh, mass, &p.pose, opts))
        .collect()
}

fn failed(pose: &Iso, why: &str) -> DropResult {
    DropResult {
        final_pose: *pose,
        tilt_deg: f64::NAN,
        settled: false,
        ok: false,
        reason: Some(why.to_string()),
    }
}

/// The object's collision shape: the base shape plus "feet" (see [`feet`]) under every hull face
/// of more than four corners.
fn collider_shape(mesh: &TriMesh, kind: ColliderKind) -> Option<SharedShape> {
    collider_shape_on(mesh, kind, &|_| true)
}

/// [`collider_shape`] with feet only under the faces whose outward normal (object frame) is
/// within a degree of one of `support` (the faces the object is put down on): each foot is a
/// shape of its own in contact, and feet on faces the table never meets only cost contact points
/// wherever a finger touches the face.
pub(crate) fn collider_shape_resting_on(
    mesh: &TriMesh,
    kind: ColliderKind,
    support: &[Vector3<f64>],
) -> Option<SharedShape> {
    let cos = 1f64.to_radians().cos();
    let keep = |n: Vector3<f64>| support.iter().any(|s| s.normalize().dot(&n) >= cos);
    collider_shape_on(mesh, kind, &keep)
}

/// The collision shape with feet under the hull faces whose outward normal `keep` accepts.
fn collider_shape_on(
    mesh: &TriMesh,
    kind: ColliderKind,
    keep: &dyn Fn(Vector3<f64>) -> bool,
) -> Option<SharedShape> {
    let v = mesh.parry_vertices();
    let hull = SharedShape::convex_hull(&v)?;
    if kind == ColliderKind::Mesh {
        // contacts come triangle by triangle, so a face of many corners needs no feet
        let flags = rapier3d::parry::shape::TriMeshFlags::FIX_INTERNAL_EDGES;
        return SharedShape::trimesh_with_flags(v, mesh.triangles.clone(), flags).ok();
    }
    let feet = feet(hull.as_convex_polyhedron()?, keep);
    let mut parts: Vec<(Pose, SharedShape)> = if kind == ColliderKind::Hull {
        if feet.is_empty() {
            return Some(hull);
        }
        vec![(Pose::IDENTITY, hull)]
    } else {
        if mesh.triangles.is_empty() {
            return None;
        }
        let d = SharedShape::convex_decomposition(&v, &mesh.triangles);
        match d.as_compound() {
            Some(c) => c.shapes().to_vec(),
            None => vec![(Pose::IDENTITY, d)],
        }
    };
    parts.extend(feet.into_iter().map(|f| (Pose::IDENTITY, f)));
    Some(SharedShape::compound(parts))
}

/// Thin convex pieces just inside each hull face of more than four vertices, whose own faces have
/// at most four, and whose top faces together hold every corner of the hull face.
///
/// Why: parry hands contact generation at most four vertices of a convex polyhedron's face (its
/// `PolygonalFeature` holds four, and `ConvexPolyhedron::local_support_feature` takes the face's
/// first four), so a body resting on a face with more corners, such as a faceted cylinder's cap, is
/// supported on a sliver at one side of it and rocks without end. With the feet, the contact
/// points span the whole face. They lie inside the hull, so the shape the table can touch is
/// unchanged (the mass properties are set explicitly, so they do not count either).
fn feet(hull: &ConvexPolyhedron, keep: &dyn Fn(Vector3<f64>) -> bool) -> Vec<SharedShape> {
    let pts = hull.points();
    let interior = pts.iter().copied().sum::<rapier3d::math::Vector>() / pts.len() as f32;
    let adj = hull.vertices_adj_to_face();
    let mut out = Vec::new();
    for face in hull.faces() {
        let (first, n) = (
            face.first_vertex_or_edge as usize,
            face.num_vertices_or_edges as usize,
        );
        let normal = face.normal;
        if n <= 4 || !keep(Vector3::new(normal.x, normal.y, normal.z).cast::<f64>()) {
            continue;
        }
        // the face's corners, without vertices in the middle of a side
        let ring: Vec<rapier3d::math::Vector> = adj[first..first + n]
            .iter()
            .map(|&i| pts[i as usize])
            .collect();
        let corners: Vec<rapier3d::math::Vector> = (0..n)
            .filter(|&i| {
                let (a, b, c) = (ring[(i + n - 1) % n], ring[i], ring[(i + 1) % n]);
                let (u, w) = (b - a, c - b);
                u.cross(w).length() > 1e-6 * u.length() * w.length()
            })
            .map(|i| ring[i])
            .collect();
        if corners.len() < 3 {
            continue;
        }
        // at most MAX_FOOT_CORNERS corners (Visvalingam: drop the corner whose triangle with its
        // neighbours is smallest), then a strip of quads across the polygon, each corner in at
        // most two pieces (a fan would pile every piece's contact onto the first corner)
        let mut c = corners;
        while c.len() > MAX_FOOT_CORNERS {
            let k = c.len();
            let drop = (0..k)
                .map(|i| {
                    let (a, b, d) = (c[(i + k - 1) % k], c[i], c[(i + 1) % k]);
                    (i, (b - a).cross(d - b).length())
                })
                .min_by(|x, y| x.1.total_cmp(&y.1))
                .map_or(0, |x| x.0);
            c.remove(drop);
        }
        let mut pieces: Vec<Vec<rapier3d::math::Vector>> = Vec::new();
        let (mut i, mut j) = (0, c.len() - 1);
        while j > i + 2 {
            pieces.push(vec![c[i], c[i + 1], c[j - 1], c[j]]);
            i += 1;
            j -= 1;
        }
        if j == i + 2 {
            pieces.push(vec![c[i], c[i + 1], c[j]]);
        }
        for top in pieces {
            // the piece: the top polygon and a copy of it pulled 10% of the way to the interior
            let mut p = top.clone();
            p.extend(top.iter().map(|&v| v + 0.1 * (interior - v)));
            if let Some(s) = SharedShape::convex_hull(&p) {
                out.push(s);
            }
        }
    }
    out
}

/// Angle in degrees between the world-up vector seen from the object in pose `a` and in pose `b`
/// (`R_a^T z` and `R_b^T z`): how far `a` is tilted from `b`, ignoring yaw about the vertical.
pub fn tilt_deg(a: &Iso, b: &Iso) -> f64 {
    let ua = a.rotation.inverse() * Vector3::z();
    let ub = b.rotation.inverse() * Vector3::z();
    ua.angle(&ub).to_degrees()
}

/// Axis-aligned bounds of the mesh's vertices after `pose`.
pub(crate) fn bounds(mesh: &TriMesh, pose: &Iso) -> (Vector3<f64>, Vector3<f64>) {
    mesh.vertices.iter().fold(
        (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        ),
        |(lo, hi), v| {
            let p = (pose * v).coords;
            (lo.inf(&p), hi.sup(&p))
        },
    )
}

/// A rapier world with gravity along -z, stepped `rate` times a second, for one object `size`
/// metres across on a table.
pub(crate) fn object_world(rate: f64, size: f64) -> PhysicsWorld {
    let mut world = PhysicsWorld::new();
    world.gravity = rapier3d::math::Vector::new(0.0, 0.0, -9.81);
    let ip = &mut world.integration_parameters;
    ip.dt = (1.0 / rate) as f32;
    // rapier's tolerances (slop, prediction distance) are tuned for metre-sized bodies: scale
    // them to the object
    ip.length_unit = size.clamp(0.02, 1.0) as f32;
    // Contact clustering (merging a pair's manifolds that share a normal into one of at most four
    // points) makes a compound collider lying on a narrow facet roll away, even a compound of
    // the hull alone; a single object on a table gains nothing from it.
    ip.contact_clustering = false;
    // the default 4 iterations leave tall objects on small faces jittering, or even toppling
    ip.num_solver_iterations = 8;
    world
}

/// Our mass properties (mass, centre of mass and inertia in the body frame) as rapier's.
pub(crate) fn rapier_mass(mass: &MassProperties) -> RapierMass {
    let c = mass.com.cast::<f32>();
    let inertia: [f32; 9] = std::array::from_fn(|i| mass.inertia.as_slice()[i] as f32);
    RapierMass::with_inertia_matrix(
        rapier3d::math::Vector::new(c.x, c.y, c.z),
        mass.mass as f32,
        rapier3d::math::Matrix::from_cols_array(&inertia),
    )
}

/// The simulation blew up around `body`: a body was quarantined, or its speeds are not finite.
pub(crate) fn has_diverged(world: &PhysicsWorld, body: RigidBodyHandle) -> bool {
    let b = &world.bodies[body];
    !(world.quarantine().is_empty() && b.linvel().is_finite() && b.angvel().is_finite())
}

/// Watches a body come to rest: its speeds below [`REST_LINEAR`] and [`REST_ANGULAR`] for
/// [`REST_TIME`], or its pose within those speeds times [`REST_TIME`] of where it was
/// [`REST_TIME`] ago, throughout (contact jitter of a tall object on a small face can keep the
/// speeds just above the thresholds while it goes nowhere).
pub(crate) struct RestWatch {
    /// Steps the speeds have stayed below the thresholds.
    calm: usize,
    /// Steps the pose has stayed within the ball around `anchor`.
    still: usize,
    anchor: Pose,
    /// Steps in [`REST_TIME`].
    need: usize,
    /// The body's centre of mass in its frame.
    com: rapier3d::math::Vector,
}

impl RestWatch {
    /// Starts watching `body`, whose centre of mass in its own frame is `com`, stepped `rate`
    /// times a second.
    pub(crate) fn new(body: &RigidBody, com: Vector3<f64>, rate: f64) -> Self {
        let c = com.cast::<f32>();
        Self {
            calm: 0,
            still: 0,
            anchor: *body.position(),
            need: (REST_TIME * rate).ceil() as usize,
            com: rapier3d::math::Vector::new(c.x, c.y, c.z),
        }
    }

    /// Takes the body after one more step; true once it has come to rest.
    pub(crate) fn update(&mut self, b: &RigidBody) -> bool {
        let (v, w) = (b.linvel().length() as f64, b.angvel().length() as f64);
        self.calm = if v < REST_LINEAR && w < REST_ANGULAR {
            self.calm + 1
        } else {
            0
        };
        let (ball_lin, ball_ang) = (REST_LINEAR * REST_TIME, REST_ANGULAR * REST_TIME);
        let pos = *b.position();
        let moved = ((pos * self.com) - (self.anchor * self.com)).length() as f64;
        let turned = pos.rotation.angle_between(self.anchor.rotation) as f64;
        if moved < ball_lin && turned < ball_ang {
            self.still += 1;
        } else {
            self.anchor = pos;
            self.still = 0;
        }
        self.calm >= self.need || self.still >= self.need
    }
}

fn simulate(
    shape: &SharedShape,
    mesh: &TriMesh,
    mass: &MassProperties,
    placement_pose: &Iso,
    opts: &DropOptions,
) -> DropResult {
    if !(mass.mass.is_finite() && mass.mass > 0.0) {
        return failed(placement_pose, "the object has no mass");
    }
    let (lo, hi) = bounds(mesh, placement_pose);
    let size = (hi - lo).norm();
    if !size.is_finite() {
        return failed(placement_pose, "the mesh has no vertices");
    }

    let mut world = object_world(RATE, size);

    // the table: a slab whose top is z = 0, wide enough for any topple
    let centre = 0.5 * (lo + hi);
    let half = (10.0 * size).max(1.0);
    let thick = size.max(0.1);
    world.insert(
        RigidBodyBuilder::fixed(),
        ColliderBuilder::cuboid(half as f32, half as f32, thick as f32)
            .translation(rapier3d::math::Vector::new(
                centre.x as f32,
                centre.y as f32,
                -thick as f32,
            ))
            .friction(opts.friction as f32),
    );

    let mut start = *placement_pose;
    start.translation.vector.z += opts.drop_height;
    let (body, _) = world.insert(
        RigidBodyBuilder::dynamic()
            .pose(to_parry(&start))
            .can_sleep(false),
        ColliderBuilder::new(shape.clone())
            .friction(opts.friction as f32)
            .restitution(0.0)
            .mass_properties(rapier_mass(mass)),
    );

    let steps = (opts.max_time * RATE).ceil().max(0.0) as usize;
    let mut rest = RestWatch::new(&world.bodies[body], mass.com, RATE);
    let mut settled = false;
    let mut diverged = false;
    for _ in 0..steps {
        world.step();
        if has_diverged(&world, body) {
            diverged = true;
            break;
        }
        if rest.update(&world.bodies[body]) {
            settled = true;
            break;
        }
    }

    let final_pose: Isometry3<f32> = (*world.bodies[body].position()).into();
    let final_pose: Iso = final_pose.cast::<f64>();
    let tilt_deg = tilt_deg(&final_pose, placement_pose);
    let ok = settled && tilt_deg <= opts.tolerance_deg;
    let reason = if diverged {
        Some("the simulation diverged".to_string())
    } else if !settled {
        Some(format!(
            "did not settle within {:.1} s (tilt {tilt_deg:.1} deg)",
            opts.max_time
        ))
    } else if !ok {
        Some(format!("toppled: {tilt_deg:.1} deg"))
    } else {
        None
    };
    DropResult {
        final_pose,
        tilt_deg,
        settled,
        ok,
        reason,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::placement::tests::{bottle, cuboid, revolve};
    use crate::geometry::placement::{PlacementOptions, stable_placements};
    use nalgebra::{Translation3, UnitQuaternion};

    fn placements(m: &TriMesh) -> (MassProperties, Vec<Placement>) {
        let mass = MassProperties::of(m, 500.0).unwrap();
        let ps = stable_placements(m, &mass.com, &PlacementOptions::default());
        (mass, ps)
    }

    #[test]
    fn cube_placements_all_pass() {
        let m = cuboid(0.05, 0.05, 0.05);
        let (mass, ps) = placements(&m);
        assert_eq!(ps.len(), 6);
        let t = std::time::Instant::now();
        let rs = check_placements(&m, &mass, &ps, &DropOptions::default());
        eprintln!("6 cube drops: {:?}", t.elapsed());
        for r in &rs {
            assert!(r.ok, "{r:?}");
            assert!(r.settled && r.reason.is_none() && r.tilt_deg < 0.5, "{r:?}");
            // it lands where it was put, give or take the contact's softness
            let c = r.final_pose * nalgebra::Point3::from(mass.com);
            assert!(c.coords.xy().norm() < 1e-3, "{r:?}");
        }
        // one at a time gives the same, to the bit
        for (p, r) in ps.iter().zip(&rs) {
            let single = drop_test(&m, &mass, &p.pose, &DropOptions::default());
            assert_eq!(single.final_pose, r.final_pose);
            assert_eq!(single.tilt_deg.to_bits(), r.tilt_deg.to_bits());
        }
    }

    #[test]
    fn box_placements_all_pass() {
        let m = cuboid(0.04, 0.08, 0.12);
        let (mass, ps) = placements(&m);
        assert_eq!(ps.len(), 6);
        for r in check_placements(&m, &mass, &ps, &DropOptions::default()) {
            assert!(r.ok, "{r:?}");
        }
    }

    /// `pose`'s orientation turned `deg` degrees about world x, lowered onto the table.
    fn tipped_onto_table(m: &TriMesh, pose: &Iso, deg: f64) -> Iso {
        let q = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), deg.to_radians());
        let mut tipped = Iso::from_parts(Translation3::identity(), q * pose.rotation);
        let lowest = m
            .vertices
            .iter()
            .map(|v| (tipped * v).z)
            .fold(f64::INFINITY, f64::min);
        tipped.translation.vector.z -= lowest;
        tipped
    }

    #[test]
    fn tilted_onto_an_edge_topples() {
        let m = cuboid(0.05, 0.05, 0.05);
        let (mass, ps) = placements(&m);
        // rest the cube on one bottom edge, 30 degrees up from its face: not a resting pose
        let p = &ps[0];
        let pose = tipped_onto_table(&m, &p.pose, 30.0);
        let r = drop_test(&m, &mass, &pose, &DropOptions::default());
        assert!(!r.ok, "{r:?}");
        assert!(r.settled, "{r:?}");
        // it falls back onto its face (30 degrees) or over onto the next one (60)
        assert!(r.tilt_deg > 25.0, "{r:?}");
        let why = r.reason.unwrap();
        assert!(why.starts_with("toppled: "), "{why}");
    }

    #[test]
    fn thin_box_standing_on_end() {
        // 0.02 x 0.02 x 0.3 standing on its end: quasi-statically stable with a margin of only
        // 0.01 / 0.15 = 0.067. The drop is straight down onto a flat face, so nothing tips it and
        // the drop test passes: it checks dynamics near the predicted pose, not robustness to
        // disturbances, which is what `min_margin` is for.
        let m = cuboid(0.02, 0.02, 0.3);
        let (mass, ps) = placements(&m);
        let end = ps.iter().find(|p| p.normal.z.abs() > 0.999).unwrap();
        // (the COM comes from f32 vertices, hence the tolerance)
        assert!((end.margin - 0.01 / 0.15).abs() < 1e-6);
        let r = drop_test(&m, &mass, &end.pose, &DropOptions::default());
        assert!(r.ok, "{r:?}");
        // tipped about an edge of its end by less than the 3.8 degrees (atan 0.067) its margin
        // allows, it rocks back onto its end; by more, it falls
        let tip = |deg: f64| {
            drop_test(
                &m,
                &mass,
                &tipped_onto_table(&m, &end.pose, deg),
                &DropOptions::default(),
            )
        };
        let inside = tip(3.0);
        assert!(inside.settled, "{inside:?}");
        assert!(tilt_deg(&inside.final_pose, &end.pose) < 0.5, "{inside:?}");
        let beyond = tip(5.0);
        assert!(!beyond.ok && beyond.settled, "{beyond:?}");
        assert!(tilt_deg(&beyond.final_pose, &end.pose) > 85.0, "{beyond:?}");
    }

    #[test]
    fn wrong_placement_pose_is_caught_and_options_parse() {
        let o: DropOptions =
            serde_json::from_str("{\"friction\": 0.8, \"collider\": \"decomposition\"}").unwrap();
        assert_eq!(o.collider, ColliderKind::Decomposition);
        assert_eq!(o.drop_height, 0.003);
        assert!(serde_json::from_str::<DropOptions>("{\"frcition\": 0.8}").is_err());
        // a huge drop with too little time: not settled
        let m = cuboid(0.05, 0.05, 0.05);
        let (mass, ps) = placements(&m);
        let opts = DropOptions {
            drop_height: 1.0,
            max_time: 0.2,
            ..Default::default()
        };
        let r = drop_test(&m, &mass, &ps[0].pose, &opts);
        assert!(!r.settled && !r.ok);
        assert!(
            r.reason
                .as_deref()
                .unwrap()
                .starts_with("did not settle within 0.2 s"),
            "{r:?}"
        );
    }

    #[test]
    fn many_sided_caps_rest_flat() {
        // regression: without the feet (see `feet`), a 96-sided cylinder standing on its cap is
        // supported on four adjacent corners of the cap only, and rocks for ever; tall, thin ones
        // (margin 0.08) also need the 8 solver iterations to come to rest
        for (radius, height) in [(0.035, 0.2), (0.012, 0.3)] {
            for sides in [4, 6, 12, 24, 32, 48, 96] {
                let m = revolve(
                    &[(0.0, 0.0), (radius, 0.0), (radius, height), (0.0, height)],
                    sides,
                );
                let (mass, ps) = placements(&m);
                let caps: Vec<Placement> = ps
                    .into_iter()
                    .filter(|p| p.normal.z.abs() > 0.999)
                    .collect();
                assert_eq!(caps.len(), 2);
                for r in check_placements(&m, &mass, &caps, &DropOptions::default()) {
                    assert!(r.ok && r.tilt_deg < 0.2, "r {radius}, {sides} sides: {r:?}");
                }
            }
        }
    }

    #[test]
    fn decomposition_collider_works() {
        let m = cuboid(0.04, 0.08, 0.12);
        let (mass, ps) = placements(&m);
        let opts = DropOptions {
            collider: ColliderKind::Decomposition,
            ..Default::default()
        };
        for r in check_placements(&m, &mass, &ps, &opts) {
            assert!(r.ok, "{r:?}");
        }
    }

    /// Times `stable_placements` and `check_placements` on a ~5,000-triangle bottle
    /// (`cargo test --release --lib physics::tests::timing -- --nocapture`).
    #[test]
    fn timing_on_a_5000_triangle_bottle() {
        let m = bottle(96);
        assert!(m.inspect().watertight);
        let mass = MassProperties::of(&m, 500.0).unwrap();
        assert!(!mass.from_hull);
        let t = std::time::Instant::now();
        let ps = stable_placements(&m, &mass.com, &PlacementOptions::default());
        let t_place = t.elapsed();
        let t = std::time::Instant::now();
        let rs = check_placements(&m, &mass, &ps, &DropOptions::default());
        let t_check = t.elapsed();
        let passed = rs.iter().filter(|r| r.ok).count();
        eprintln!(
            "bottle: {} triangles, {} placements: stable_placements {:?}, check_placements {:?} \
             ({} threads), {passed} passed",
            m.triangles.len(),
            ps.len(),
            t_place,
            t_check,
            rayon::current_num_threads()
        );
        for (p, r) in ps.iter().zip(&rs).filter(|(_, r)| !r.ok) {
            eprintln!(
                "  failed: p = {:.4}, margin {:.3}, normal {:?}: {r:?}",
                p.probability,
                p.margin,
                p.normal.as_slice()
            );
        }
        assert_eq!(rs.len(), ps.len());
        // all rest as predicted: the base, the 96 sides (margin 0.033) and the cap (0.082)
        assert!(rs.iter().all(|r| r.ok));

        // the 96 sides are one roll family
        let opts = PlacementOptions {
            merge_rolls: true,
            ..Default::default()
        };
        let t = std::time::Instant::now();
        let merged = stable_placements(&m, &mass.com, &opts);
        eprintln!("  with merge_rolls: {:?}", t.elapsed());
        assert_eq!(merged.len(), 3);
        assert_eq!(merged[0].merged, 96);
    }
}
