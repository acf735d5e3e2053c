//! Antipodal grasp sampling, as the paper's authors (after Wan et al.) sample: area-uniform surface
//! points, a ray from each point into the object to the opposite surface, contact pairs whose
//! normals lie inside the friction cone of the contact axis and whose width fits the gripper, then
//! the gripper swept about the contact axis, keeping the poses where it does not touch the object.

use nalgebra::{Point3, Unit, UnitQuaternion, Vector3};
use parry3d::query::Ray;
use parry3d::shape::{SharedShape, TriMeshFlags};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::{Grasp, GraspSet, grasp_angle};
use crate::geometry::{Gripper, GripperPart, TriMesh};
use crate::math::{Iso, rotation_from_columns, to_parry};

/// The friction cone: a coefficient, or the half-angle itself.
///
/// Ranges: a coefficient finite and >= 0, a half-angle in [0, 90) degrees.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum ConeSpec {
    /// Coulomb friction coefficient mu; the half-angle is atan(mu).
    Friction(f64),
    /// Half-angle in degrees.
    HalfAngleDeg(f64),
}

impl ConeSpec {
    /// The cone's half-angle, radians.
    pub fn half_angle(self) -> f64 {
        match self {
            Self::Friction(mu) => mu.atan(),
            Self::HalfAngleDeg(d) => d.to_radians(),
        }
    }
}

/// The most surface points one sampling pass draws, whether asked for in
/// [`AntipodalOptions::surface_samples`] or reached by densifying towards a `count`.
pub const MAX_SURFACE_SAMPLES: usize = 100_000;

/// The finest sweep step about the contact axis (degrees): 3600 poses per contact pair.
pub const MIN_ROTATION_STEP_DEG: f64 = 0.1;

/// Settings of the sampler. [`AntipodalOptions::validate`] checks the ranges stated here.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AntipodalOptions {
    /// Surface points to sample, 1 to [`MAX_SURFACE_SAMPLES`] (100,000; the authors used up to
    /// 260).
    pub surface_samples: usize,
    /// No two surface points closer than this (metres, finite, >= 0).
    pub min_spacing: f64,
    /// The friction cone both contact normals must lie in (the authors: normals at least 160
    /// degrees apart, i.e. a 20 degree cone); see [`ConeSpec`] for its ranges.
    pub cone: ConeSpec,
    /// Jaw width = contact distance + this margin (metres, finite, >= 0; the paper's files: 2 mm).
    pub width_margin: f64,
    /// Sweep step about the contact axis (degrees, in [0.1, 360]; the authors: 60).
    pub rotation_step_deg: f64,
    /// Grasps closer than this in position (metres, finite, >= 0) and `dedup_angle_deg` in
    /// rotation (degrees, in [0, 180]) merge.
    pub dedup_distance: f64,
    /// The rotation below which grasps merge, degrees, in [0, 180].
    pub dedup_angle_deg: f64,
    /// Exact size of the set, at least 1: the most spread-out subset of this many
    /// (farthest-point order), with the surface sampling made denser (doubling, up to 64 times
    /// `surface_samples` and at most [`MAX_SURFACE_SAMPLES`]) until enough candidates exist.
    /// `None`: keep them all.
    pub count: Option<usize>,
    /// Seeds the surface sampling; one seed gives one set at any thread count.
    pub seed: u64,
}

/// A sampler option out of its range: the field (as named in [`AntipodalOptions`]) and what is
/// wrong with it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("grasp sampler option '{field}' {message}")]
pub struct AntipodalOptionsError {
    /// The option's name as written in [`AntipodalOptions`], such as `"width_margin"`.
    pub field: &'static str,
    /// What is wrong with its value.
    pub message: String,
}

impl AntipodalOptions {
    /// Refuses any option outside the range its doc comment states, naming the field.
    pub fn validate(&self) -> Result<(), AntipodalOptionsError> {
        let err = |field, message: String| Err(AntipodalOptionsError { field, message });
        if !(1..=MAX_SURFACE_SAMPLES).contains(&self.surface_samples) {
            return err(
                "surface_samples",
                format!(
                    "must be in 1..={MAX_SURFACE_SAMPLES}, got {}",
                    self.surface_samples
                ),
            );
        }
        for (field, v) in [
            ("min_spacing", self.min_spacing),
            ("width_margin", self.width_margin),
            ("dedup_distance", self.dedup_distance),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return err(field, format!("must be >= 0 and finite (metres), got {v}"));
            }
        }
        match self.cone {
            ConeSpec::Friction(mu) if !(mu.is_finite() && mu >= 0.0) => {
                return err(
                    "cone",
                    format!("Friction must be >= 0 and finite, got {mu}"),
                );
            }
            ConeSpec::HalfAngleDeg(d) if !(0.0..90.0).contains(&d) => {
                return err(
                    "cone",
                    format!("HalfAngleDeg must be in [0, 90) degrees, got {d}"),
                );
            }
            _ => {}
        }
        if !(MIN_ROTATION_STEP_DEG..=360.0).contains(&self.rotation_step_deg) {
            return err(
                "rotation_step_deg",
                format!(
                    "must be in [{MIN_ROTATION_STEP_DEG}, 360] degrees, got {}",
                    self.rotation_step_deg
                ),
            );
        }
        if !(0.0..=180.0).contains(&self.dedup_angle_deg) {
            return err(
                "dedup_angle_deg",
                format!("must be in [0, 180] degrees, got {}", self.dedup_angle_deg),
            );
        }
        if self.count == Some(0) {
            return err(
                "count",
                "must be at least 1 (leave it out to keep every candidate), got 0".into(),
            );
        }
        Ok(())
    }
}

impl Default for AntipodalOptions {
    fn default() -> Self {
        Self {
            surface_samples: 260,
            min_spacing: 0.004,
            cone: ConeSpec::HalfAngleDeg(20.0),
            width_margin: 0.002,
            rotation_step_deg: 60.0,
            dedup_distance: 0.002,
            dedup_angle_deg: 5.0,
            count: None,
            seed: 0,
        }
    }
}

/// What the sampler did.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct AntipodalStats {
    /// Surface points kept after thinning to `min_spacing`.
    pub surface_points: usize,
    /// Surface points whose ray found an opposite contact that fits the jaw and the friction cone.
    pub antipodal_pairs: usize,
    /// Gripper poses tried: one per sweep step per antipodal pair.
    pub poses_tried: usize,
    /// Contact pairs that fit the jaw but that the fingers, closing from the TCP, would not meet
    /// as the pair says (another surface first, or one outside the friction cone); each would
    /// have given one sweep of poses.
    pub bad_contacts: usize,
    /// Poses where the gripper touches the object.
    pub in_collision: usize,
    /// Poses dropped as duplicates of an already kept grasp (within `dedup_distance` and
    /// `dedup_angle_deg`).
    pub merged: usize,
    /// Grasps in the returned set.
    pub kept: usize,
}

/// Why sampling failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SampleError {
    /// parry3d could not build a ray-casting mesh, or the mesh has no surface area.
    #[error("the mesh cannot be used for ray casting: {0}")]
    Mesh(String),
    /// A `count` larger than the candidates found after the densest resampling.
    #[error("only {found} candidates exist even at the densest sampling, {wanted} were asked for")]
    TooFew {
        /// Candidates found at the densest sampling.
        found: usize,
        /// The `count` asked for.
        wanted: usize,
    },
    /// An option is out of range.
    #[error(transparent)]
    Options(#[from] AntipodalOptionsError),
}

/// A contact pair: position and outward normal at both contacts.
#[derive(Debug, Clone, Copy)]
struct Pair {
    p: Point3<f64>,
    q: Point3<f64>,
}

struct Surface {
    shape: SharedShape,
    normals: Vec<Vector3<f64>>,
    cumulative: Vec<f64>,
    mesh: TriMesh,
}

impl Surface {
    fn new(mesh: &TriMesh) -> Result<Self, SampleError> {
        let shape = SharedShape::trimesh_with_flags(
            mesh.parry_vertices(),
            mesh.triangles.clone(),
            TriMeshFlags::ORIENTED,
        )
        .map_err(|e| SampleError::Mesh(format!("{e:?}")))?;
        let mut normals = Vec::with_capacity(mesh.triangles.len());
        let mut cumulative = Vec::with_capacity(mesh.triangles.len());
        let mut total = 0.0;
        for t in &mesh.triangles {
            let [a, b, c] = t.map(|i| mesh.vertices[i as usize]);
            let n = (b - a).cross(&(c - a));
            total += n.norm() / 2.0;
            cumulative.push(total);
            normals.push(n.try_normalize(1e-300).unwrap_or_else(Vector3::z));
        }
        if !(total > 0.0 && total.is_finite()) {
            return Err(SampleError::Mesh("the mesh has no surface area".into()));
        }
        Ok(Self {
            shape,
            normals,
            cumulative,
            mesh: mesh.clone(),
        })
    }

    /// An area-uniform random point and its triangle.
    fn sample(&self, rng: &mut ChaCha8Rng) -> (Point3<f64>, usize) {
        let total = *self.cumulative.last().expect("non-empty mesh");
        let r = rng.random_range(0.0..total);
        let i = self
            .cumulative
            .partition_point(|&c| c <= r)
            .min(self.cumulative.len() - 1);
        let [a, b, c] = self.mesh.triangles[i].map(|k| self.mesh.vertices[k as usize]);
        let (u, v): (f64, f64) = (rng.random(), rng.random());
        let su = u.sqrt();
        let p = a.coords * (1.0 - su) + b.coords * (su * (1.0 - v)) + c.coords * (su * v);
        (Point3::from(p), i)
    }

    /// Casts from `p` (on triangle `tri`) into the object; every opposite contact within
    /// `max_width` where the pair is antipodal within `cos_cone`. Every surface where the ray
    /// leaves the material counts, not just the first: across a hollow part (a mug's wall, then
    /// its cavity, then the far wall) the first exit is the wall's own inside, and the grasp
    /// round the whole body lies beyond it.
    fn opposites(&self, p: &Point3<f64>, tri: usize, cos_cone: f64, max_width: f64) -> Vec<Pair> {
        let n = self.normals[tri];
        let axis = -n;
        let start = p - n * 1e-6;
        let limit = max_width + 0.01;
        let mut pairs = Vec::new();
        let mut travelled = 0.0;
        while travelled < limit {
            let from = start + axis * travelled;
            let ray = Ray::new(
                parry3d::math::Vector::new(from.x as f32, from.y as f32, from.z as f32),
                parry3d::math::Vector::new(axis.x as f32, axis.y as f32, axis.z as f32),
            );
            let Some(hit) = self.shape.cast_ray_and_get_normal(
                &parry3d::math::Pose::IDENTITY,
                &ray,
                (limit - travelled) as f32,
                false,
            ) else {
                break;
            };
            let t = travelled + hit.time_of_impact as f64;
            // parry names the triangle in `subshape` (the feature is its front or back face)
            let Some(nq) = self.normals.get(hit.subshape as usize).copied() else {
                break;
            };
            // q's outward normal must point along the axis: the ray leaves the material there
            if t >= 1e-5 && nq.dot(&axis) >= cos_cone {
                pairs.push(Pair {
                    p: *p,
                    q: start + axis * t,
                });
            }
            travelled = t + 1e-5;
        }
        pairs
    }

    /// Whether both fingers, closing along the contact axis, meet the object as `pair` says: from
    /// the TCP (the pair's midpoint) along each jaw direction, the first surface within `reach`
    /// (the open finger's half-width) has its normal inside the friction cone about the axis.
    ///
    /// [`Surface::opposites`] looks along the ray from `p` only at where it leaves the material,
    /// so on an open or concave mesh (a bottle's pushed-in bottom, a groove) another surface can
    /// lie between the TCP and a contact, slanted far outside the cone: that surface, not the
    /// contact, is what the finger meets. On an open mesh "inside" means nothing, so the cast is
    /// hollow (`solid = false`) and the normal taken is the face's side towards the TCP.
    fn fingers_meet_contacts(&self, pair: &Pair, reach: f64, cos_cone: f64) -> bool {
        let axis = (pair.q - pair.p).normalize();
        let tcp = Point3::from((pair.p.coords + pair.q.coords) / 2.0);
        [axis, -axis].iter().all(|dir| {
            let ray = Ray::new(
                parry3d::math::Vector::new(tcp.x as f32, tcp.y as f32, tcp.z as f32),
                parry3d::math::Vector::new(dir.x as f32, dir.y as f32, dir.z as f32),
            );
            // the cast is in f32: a contact exactly at `reach` (no width margin) must count
            let limit = (reach + 1e-5) as f32;
            let hit = self.shape.cast_ray_and_get_normal(
                &parry3d::math::Pose::IDENTITY,
                &ray,
                limit,
                false,
            );
            hit.and_then(|h| self.normals.get(h.subshape as usize))
                .is_some_and(|n| {
                    let towards_tcp = if n.dot(dir) > 0.0 { -n } else { *n };
                    // the sampler's own cone test admits q at exactly cos_cone
                    towards_tcp.dot(&-dir) >= cos_cone - 1e-9
                })
        })
    }
}

/// The TCP pose for a contact pair, swept by `angle` about the contact axis.
fn grasp_pose(pair: &Pair, angle: f64) -> Iso {
    let y = (pair.q - pair.p).normalize();
    // a fixed perpendicular, from the world axis least aligned with y
    let e = [Vector3::x(), Vector3::y(), Vector3::z()]
        .into_iter()
        .min_by(|a, b| a.dot(&y).abs().total_cmp(&b.dot(&y).abs()))
        .expect("three axes");
    let z0 = y.cross(&e).normalize();
    let z = UnitQuaternion::from_axis_angle(&Unit::new_unchecked(y), angle) * z0;
    let x = y.cross(&z);
    let c = Point3::from((pair.p.coords + pair.q.coords) / 2.0);
    Iso::from_parts(c.coords.into(), rotation_from_columns(&x, &y, &z))
}

/// Whether the gripper at `tcp` (object frame), open to `width`, touches the object.
fn gripper_hits(surface: &Surface, gripper: &Gripper, tcp: &Iso, width: f64) -> bool {
    let frame = tcp * nalgebra::Translation3::new(0.0, 0.0, -gripper.params.tcp_offset);
    GripperPart::ALL.iter().any(|&part| {
        let pose = frame * gripper.part_pose(part, width);
        let he = gripper.half_extents(part);
        let cuboid = parry3d::shape::Cuboid::new(parry3d::math::Vector::new(
            he.x as f32,
            he.y as f32,
            he.z as f32,
        ));
        let pp = to_parry(&pose);
        // the surface test misses a box wholly inside, so the centre is tested too
        let crossing = parry3d::query::intersection_test(
            &pp,
            &cuboid,
            &parry3d::math::Pose::IDENTITY,
            &*surface.shape.0,
        )
        .map(|r| r.intersecting)
        .unwrap_or(true);
        crossing
            || surface
                .shape
                .contains_point(&parry3d::math::Pose::IDENTITY, pp.translation)
    })
}

/// Samples grasp candidates on `mesh` (object frame, metres) for `gripper`.
pub fn sample(
    mesh: &TriMesh,
    gripper: &Gripper,
    opts: &AntipodalOptions,
) -> Result<(GraspSet, AntipodalStats), SampleError> {
    opts.validate()?;
    let surface = Surface::new(mesh)?;
    let densest = (64 * opts.surface_samples).min(MAX_SURFACE_SAMPLES);
    let mut samples = opts.surface_samples;
    loop {
        let (set, stats) = sample_once(&surface, gripper, opts, samples);
        match opts.count {
            None => return Ok((set, stats)),
            Some(n) if set.len() >= n => {
                return Ok((farthest_subset(set, n), AntipodalStats { kept: n, ..stats }));
            }
            Some(n) if samples >= densest => {
                return Err(SampleError::TooFew {
                    found: set.len(),
                    wanted: n,
                });
            }
            Some(_) => samples = (2 * samples).min(densest),
        }
    }
}

/// What one surface point gave: whether it had an antipodal partner, how many fitting pairs the
/// fingers would not meet, and each swept pose with whether the gripper touches the object there.
struct PointResult {
    antipodal: bool,
    bad_contacts: usize,
    tried: Vec<(Grasp, bool)>,
}

fn sample_once(
    surface: &Surface,
    gripper: &Gripper,
    opts: &AntipodalOptions,
    samples: usize,
) -> (GraspSet, AntipodalStats) {
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    // area-uniform points thinned to the minimum spacing, in sampling order
    let cell = opts.min_spacing.max(1e-6);
    let mut grid: std::collections::HashMap<[i64; 3], Vec<Point3<f64>>> = Default::default();
    let key = |p: &Point3<f64>| {
        [
            (p.x / cell).floor() as i64,
            (p.y / cell).floor() as i64,
            (p.z / cell).floor() as i64,
        ]
    };
    let mut points = Vec::new();
    for _ in 0..samples * 20 {
        if points.len() >= samples {
            break;
        }
        let (p, tri) = surface.sample(&mut rng);
        let k = key(&p);
        let near = (-1..=1).any(|dx| {
            (-1..=1).any(|dy| {
                (-1..=1).any(|dz| {
                    grid.get(&[k[0] + dx, k[1] + dy, k[2] + dz])
                        .is_some_and(|v| v.iter().any(|o| (o - p).norm() < opts.min_spacing))
                })
            })
        });
        if !near {
            grid.entry(k).or_default().push(p);
            // the sweep's starting phase is drawn per point, so the stream does not depend on
            // which pairs survive
            points.push((
                p,
                tri,
                rng.random_range(0.0..opts.rotation_step_deg.to_radians()),
            ));
        }
    }
    let cos_cone = opts.cone.half_angle().cos();
    let (jmin, jmax) = (gripper.params.jaw_min, gripper.params.jaw_max);
    let steps = (360.0 / opts.rotation_step_deg).floor().max(1.0) as usize;
    let per_point: Vec<PointResult> = points
        .par_iter()
        .map(|&(p, tri, phase)| {
            let pairs = surface.opposites(&p, tri, cos_cone, jmax);
            let fitting: Vec<(&Pair, f64)> = pairs
                .iter()
                .filter_map(|pair| {
                    let width = (pair.q - pair.p).norm() + opts.width_margin;
                    (jmin..=jmax).contains(&width).then_some((pair, width))
                })
                .collect();
            let (good, bad): (Vec<_>, Vec<_>) = fitting.into_iter().partition(|(pair, width)| {
                let reach = gripper.clear_jaw(*width) / 2.0;
                surface.fingers_meet_contacts(pair, reach, cos_cone)
            });
            let tried = good
                .into_iter()
                .flat_map(|(pair, width)| {
                    let open = gripper.clear_jaw(width);
                    (0..steps).map(move |k| {
                        let pose = grasp_pose(
                            pair,
                            phase + k as f64 * opts.rotation_step_deg.to_radians(),
                        );
                        let hit = gripper_hits(surface, gripper, &pose, open);
                        (Grasp { pose, width }, hit)
                    })
                })
                .collect();
            PointResult {
                antipodal: !pairs.is_empty(),
                bad_contacts: bad.len(),
                tried,
            }
        })
        .collect();
    let mut stats = AntipodalStats {
        surface_points: points.len(),
        ..Default::default()
    };
    let mut set = GraspSet::default();
    let max_angle = opts.dedup_angle_deg.to_radians();
    for point in per_point {
        stats.antipodal_pairs += point.antipodal as usize;
        stats.bad_contacts += point.bad_contacts;
        for (g, hit) in point.tried {
            stats.poses_tried += 1;
            if hit {
                stats.in_collision += 1;
                continue;
            }
            let dup = set.grasps.iter().any(|k| {
                (k.pose.translation.vector - g.pose.translation.vector).norm() < opts.dedup_distance
                    && grasp_angle(&k.pose, &g.pose) < max_angle
            });
            if dup {
                stats.merged += 1;
            } else {
                set.grasps.push(g);
            }
        }
    }
    stats.kept = set.len();
    (set, stats)
}

/// The `n` most spread-out grasps, in farthest-point order from the first: distance is position
/// (metres) plus 0.05 m per radian of rotation.
fn farthest_subset(set: GraspSet, n: usize) -> GraspSet {
    let g = &set.grasps;
    if n >= g.len() {
        return set;
    }
    let d = |a: &Grasp, b: &Grasp| {
        (a.pose.translation.vector - b.pose.translation.vector).norm()
            + 0.05 * grasp_angle(&a.pose, &b.pose)
    };
    let mut chosen = vec![0usize];
    let mut best: Vec<f64> = g.iter().map(|x| d(x, &g[0])).collect();
    while chosen.len() < n {
        let (i, _) = best
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1).then(b.0.cmp(&a.0)))
            .expect("non-empty");
        chosen.push(i);
        for (k, x) in g.iter().enumerate() {
            best[k] = best[k].min(d(x, &g[i]));
        }
    }
    chosen.sort_unstable();
    GraspSet {
        grasps: chosen.into_iter().map(|i| g[i].clone()).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::GripperPreset;

    /// A closed cylinder standing on z = 0 (radius r, height h, n sides).
    fn cylinder(r: f64, h: f64, n: usize) -> TriMesh {
        let mut v = vec![Point3::new(0.0, 0.0, 0.0), Point3::new(0.0, 0.0, h)];
        for i in 0..n {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            v.push(Point3::new(r * a.cos(), r * a.sin(), 0.0));
            v.push(Point3::new(r * a.cos(), r * a.sin(), h));
        }
        let mut t = Vec::new();
        for i in 0..n {
            let (b0, t0) = (2 + 2 * i as u32, 3 + 2 * i as u32);
            let (b1, t1) = (2 + 2 * ((i + 1) % n) as u32, 3 + 2 * ((i + 1) % n) as u32);
            t.extend([[0, b1, b0], [1, t0, t1], [b0, b1, t1], [b0, t1, t0]]);
        }
        TriMesh {
            vertices: v,
            triangles: t,
        }
    }

    fn wrs() -> Gripper {
        Gripper::new(GripperPreset::Wrs.params(), Iso::identity()).unwrap()
    }

    #[test]
    fn cylinder_grasps_are_antipodal_on_the_surface_and_free() {
        let mesh = cylinder(0.0375, 0.168, 48);
        let opts = AntipodalOptions::default();
        let (set, stats) = sample(&mesh, &wrs(), &opts).unwrap();
        assert!(set.len() > 30, "{stats:?}");
        let surface = Surface::new(&mesh).unwrap();
        let cos = opts.cone.half_angle().cos();
        for g in &set.grasps {
            let y = g.pose.rotation * Vector3::y();
            let half = (g.width - opts.width_margin) / 2.0;
            for (sign, c) in [
                (-1.0, g.pose.translation.vector - y * half),
                (1.0, g.pose.translation.vector + y * half),
            ] {
                let pt = parry3d::math::Vector::new(c.x as f32, c.y as f32, c.z as f32);
                let d = surface
                    .shape
                    .distance_to_point(&parry3d::math::Pose::IDENTITY, pt, false)
                    as f64;
                assert!(d < 1e-3, "contact {d} m off the surface");
                // cast from 2 cm outside, along the jaw axis, onto the contact
                let from = c + y * (sign * 0.02);
                let dir = -y * sign;
                let ray = Ray::new(
                    parry3d::math::Vector::new(from.x as f32, from.y as f32, from.z as f32),
                    parry3d::math::Vector::new(dir.x as f32, dir.y as f32, dir.z as f32),
                );
                let hit = surface
                    .shape
                    .cast_ray_and_get_normal(&parry3d::math::Pose::IDENTITY, &ray, 0.03, false)
                    .expect("the jaw axis meets the surface");
                assert!((hit.time_of_impact as f64 - 0.02).abs() < 1e-3);
                let n = surface.normals[hit.subshape as usize];
                assert!(n.dot(&(y * sign)) >= cos - 1e-6, "normal outside the cone");
            }
            assert!(!gripper_hits(&surface, &wrs(), &g.pose, g.width));
            assert!(g.width <= 0.104);
        }
    }

    #[test]
    fn same_seed_same_set_at_any_thread_count() {
        let mesh = cylinder(0.03, 0.12, 32);
        let opts = AntipodalOptions {
            seed: 5,
            ..Default::default()
        };
        let run = |t| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .unwrap()
                .install(|| sample(&mesh, &wrs(), &opts).unwrap().0)
        };
        let (a, b) = (run(1), run(2));
        assert_eq!(a.hash(), b.hash());
        let other = sample(
            &mesh,
            &wrs(),
            &AntipodalOptions {
                seed: 6,
                ..opts.clone()
            },
        )
        .unwrap()
        .0;
        assert_ne!(a.hash(), other.hash());
    }

    #[test]
    fn count_gives_exactly_that_many() {
        let mesh = cylinder(0.0375, 0.168, 48);
        for n in [57, 109] {
            let opts = AntipodalOptions {
                count: Some(n),
                ..Default::default()
            };
            assert_eq!(sample(&mesh, &wrs(), &opts).unwrap().0.len(), n);
        }
    }

    #[test]
    fn a_mesh_without_area_is_an_error_not_a_panic() {
        let flat = TriMesh {
            vertices: vec![
                Point3::origin(),
                Point3::new(1.0, 0.0, 0.0),
                Point3::new(2.0, 0.0, 0.0),
            ],
            triangles: vec![[0, 1, 2]],
        };
        assert!(sample(&flat, &wrs(), &AntipodalOptions::default()).is_err());
    }

    #[test]
    fn too_wide_objects_have_no_grasps() {
        // 0.2 m across and 0.2 m tall: no contact pair fits the 0.104 m jaw
        let mesh = cylinder(0.1, 0.2, 32);
        let (set, stats) = sample(&mesh, &wrs(), &AntipodalOptions::default()).unwrap();
        assert!(set.is_empty() && stats.poses_tried == 0, "{stats:?}");
        let opts = AntipodalOptions {
            count: Some(10),
            ..Default::default()
        };
        assert!(matches!(
            sample(&mesh, &wrs(), &opts),
            Err(SampleError::TooFew { .. })
        ));
    }

    #[test]
    fn hollow_objects_are_grasped_round_the_body_not_only_through_the_wall() {
        // the mug's 4 mm wall: the first exit of a ray from the outside is the wall's inside,
        // yet the 80 mm grasp round the whole cup lies beyond it
        let mesh = crate::geometry::procedural::mug();
        let (set, _) = sample(&mesh, &wrs(), &AntipodalOptions::default()).unwrap();
        assert!(
            set.grasps.iter().any(|g| g.width > 0.07),
            "{} grasps, none round the body",
            set.len()
        );
    }

    #[test]
    fn clearance_admits_grasps_on_curved_shapes_and_keeps_them_free_when_open() {
        let mesh = crate::geometry::procedural::organic();
        let tight = sample(&mesh, &wrs(), &AntipodalOptions::default())
            .unwrap()
            .0;
        let mut params = GripperPreset::Wrs.params();
        params.grasp_clearance = 0.01;
        let loose = Gripper::new(params, Iso::identity()).unwrap();
        let open = sample(&mesh, &loose, &AntipodalOptions::default())
            .unwrap()
            .0;
        assert!(
            open.len() > 3 * tight.len().max(1),
            "{} vs {}",
            open.len(),
            tight.len()
        );
        let surface = Surface::new(&mesh).unwrap();
        for g in &open.grasps {
            let w = (g.width + 0.02).min(0.104);
            assert_eq!(loose.clear_jaw(g.width), w);
            assert!(!gripper_hits(&surface, &loose, &g.pose, w));
        }
    }
}
