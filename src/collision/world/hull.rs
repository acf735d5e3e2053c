//! The object's convex hull for the exact tests, with parry's own support point found eight
//! vertices at a time.
//!
//! GJK asks a convex shape for its farthest point along a direction a few times per test, and
//! parry answers for a hull by a scalar scan of every vertex. The bundled bottle's hull has 432:
//! in a method-A query the links' tests against it spent 6 % of the time in that scan. Here the
//! vertices lie in struct-of-arrays lanes and the scan runs on `f32x8`, each dot product the
//! same three products and two sums in the same order as parry's, and the winner the first
//! vertex of greatest dot as parry's, so the support point, and with it every GJK answer, is
//! the same to the bit. Every other query goes to the hull itself.

use parry3d::bounding_volume::{Aabb, BoundingSphere};
use parry3d::mass_properties::MassProperties;
use parry3d::math::{Pose, Real, Vector};
use parry3d::query::{PointProjection, PointQuery, Ray, RayCast, RayIntersection};
use parry3d::shape::{
    ConvexPolyhedron, FeatureId, Shape, ShapeType, SharedShape, SupportMap, TypedShape,
};
use wide::f32x8;

/// Vertices below which the plain scan is kept: the lanes pay off on large hulls only.
const MIN_VERTICES: usize = 32;

/// A convex hull whose support point is found eight vertices at a time.
#[derive(Clone)]
pub(super) struct LaneHull {
    hull: ConvexPolyhedron,
    /// The vertices' coordinates, eight to a lane, the last lane padded with NaN (whose dot
    /// never wins).
    x: Vec<f32x8>,
    y: Vec<f32x8>,
    z: Vec<f32x8>,
}

/// `shape` for the exact tests: a hull of many vertices as a [`LaneHull`], any other shape as
/// it is.
pub(super) fn for_tests(shape: &SharedShape) -> SharedShape {
    match shape.as_convex_polyhedron() {
        Some(h) if h.points().len() >= MIN_VERTICES => SharedShape::new(LaneHull::new(h.clone())),
        _ => shape.clone(),
    }
}

impl LaneHull {
    fn new(hull: ConvexPolyhedron) -> Self {
        let lanes = |f: fn(&Vector) -> f32| -> Vec<f32x8> {
            (hull.points().chunks(8))
                .map(|c| f32x8::from(std::array::from_fn(|i| c.get(i).map_or(f32::NAN, f))))
                .collect()
        };
        let (x, y, z) = (lanes(|p| p.x), lanes(|p| p.y), lanes(|p| p.z));
        Self { hull, x, y, z }
    }

    /// The index parry's `point_cloud_support_point_id` gives: the first vertex whose dot with
    /// `dir` is greatest (vertex 0 when its dot is NaN, where parry's scan never moves on).
    fn support_id(&self, dir: Vector) -> usize {
        let points = self.hull.points();
        if points[0].dot(dir).is_nan() {
            return 0;
        }
        let (dx, dy, dz) = (
            f32x8::splat(dir.x),
            f32x8::splat(dir.y),
            f32x8::splat(dir.z),
        );
        let mut best = f32x8::splat(f32::NEG_INFINITY);
        let mut at = f32x8::from([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
        let mut ids = at;
        let eight = f32x8::splat(8.0);
        for ((x, y), z) in self.x.iter().zip(&self.y).zip(&self.z) {
            // glam's `Vec3::dot`: (x dx + y dy) + z dz, no fused steps
            let d = *x * dx + *y * dy + *z * dz;
            let wins = d.simd_gt(best);
            best = wins.bitselect(d, best);
            ids = wins.bitselect(at, ids);
            at += eight;
        }
        let (best, ids) = (best.to_array(), ids.to_array());
        let mut k = 0;
        for l in 1..8 {
            if best[l] > best[k] || (best[l] == best[k] && ids[l] < ids[k]) {
                k = l;
            }
        }
        // a lane no vertex beat -infinity in keeps its first index, which may be padding;
        // only when every dot is -infinity, where parry's answer is vertex 0
        let id = ids[k] as usize;
        if id < points.len() { id } else { 0 }
    }
}

impl SupportMap for LaneHull {
    #[inline]
    fn local_support_point(&self, dir: Vector) -> Vector {
        self.hull.points()[self.support_id(dir)]
    }
}

impl RayCast for LaneHull {
    fn cast_local_ray_and_get_normal(
        &self,
        ray: &Ray,
        max_time_of_impact: Real,
        solid: bool,
    ) -> Option<RayIntersection> {
        self.hull
            .cast_local_ray_and_get_normal(ray, max_time_of_impact, solid)
    }
}

impl PointQuery for LaneHull {
    fn project_local_point(&self, pt: Vector, solid: bool) -> PointProjection {
        self.hull.project_local_point(pt, solid)
    }

    fn project_local_point_and_get_feature(&self, pt: Vector) -> (PointProjection, FeatureId) {
        self.hull.project_local_point_and_get_feature(pt)
    }
}

impl Shape for LaneHull {
    fn compute_local_aabb(&self) -> Aabb {
        self.hull.compute_local_aabb()
    }

    fn compute_local_bounding_sphere(&self) -> BoundingSphere {
        self.hull.compute_local_bounding_sphere()
    }

    // the hull's own, tight box of its placed vertices (the default would box the local box)
    fn compute_aabb(&self, position: &Pose) -> Aabb {
        self.hull.compute_aabb(position)
    }

    fn compute_bounding_sphere(&self, position: &Pose) -> BoundingSphere {
        self.hull.compute_bounding_sphere(position)
    }

    fn clone_dyn(&self) -> Box<dyn Shape> {
        Box::new(self.clone())
    }

    fn scale_dyn(&self, scale: Vector, _num_subdivisions: u32) -> Option<Box<dyn Shape>> {
        Some(Box::new(Self::new(self.hull.clone().scaled(scale)?)))
    }

    fn mass_properties(&self, density: Real) -> MassProperties {
        self.hull.mass_properties(density)
    }

    fn is_convex(&self) -> bool {
        true
    }

    fn shape_type(&self) -> ShapeType {
        ShapeType::Custom
    }

    fn as_typed_shape(&self) -> TypedShape<'_> {
        TypedShape::Custom(self)
    }

    fn ccd_thickness(&self) -> Real {
        self.hull.ccd_thickness()
    }

    fn ccd_angular_thickness(&self) -> Real {
        self.hull.ccd_angular_thickness()
    }

    fn as_support_map(&self) -> Option<&dyn SupportMap> {
        Some(self as &dyn SupportMap)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn its_support_points_are_parrys_to_the_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        // a bottle-like hull of 40 rings of 12 points, a cube (few vertices, flat faces, ties)
        let mut ring = Vec::new();
        for k in 0..40 {
            for j in 0..12 {
                let a = j as f32 * std::f32::consts::TAU / 12.0 + 0.01 * k as f32;
                let r = 0.03 + 0.01 * ((k as f32) * 0.3).sin();
                ring.push(Vector::new(r * a.cos(), r * a.sin(), 0.004 * k as f32));
            }
        }
        let cube: Vec<Vector> = (0..8)
            .map(|i| Vector::new((i & 1) as f32, (i >> 1 & 1) as f32, (i >> 2 & 1) as f32))
            .collect();
        for points in [ring, cube] {
            let hull = ConvexPolyhedron::from_convex_hull(&points).unwrap();
            let lanes = LaneHull::new(hull.clone());
            let mut dirs: Vec<Vector> = (0..20_000)
                .map(|_| {
                    let mut c = || rng.random_range(-1.0f32..1.0);
                    Vector::new(c(), c(), c())
                })
                .collect();
            // the axes and the diagonals, where a cube's vertices tie
            dirs.extend([Vector::X, Vector::Y, -Vector::Z, Vector::new(1.0, 1.0, 0.0)]);
            dirs.extend([Vector::ZERO, Vector::new(f32::INFINITY, 0.0, 0.0)]);
            for d in dirs {
                let want = hull.local_support_point(d);
                let got = lanes.local_support_point(d);
                assert_eq!(
                    want.to_array().map(f32::to_bits),
                    got.to_array().map(f32::to_bits)
                );
            }
            // and the boxes the mesh test culls triangles by are the hull's own
            let turned = crate::math::to_parry(&crate::math::iso_from_xyz_rpy(
                [0.1, -0.2, 0.3],
                [0.4, 0.5, 0.6],
            ));
            assert_eq!(lanes.compute_aabb(&turned), hull.compute_aabb(&turned));
        }
    }

    #[test]
    fn small_shapes_and_others_are_left_as_they_are() {
        let cube = SharedShape::cuboid(0.1, 0.1, 0.1);
        assert!(for_tests(&cube).as_cuboid().is_some());
        let few =
            SharedShape::convex_hull(&[Vector::ZERO, Vector::X, Vector::Y, Vector::Z]).unwrap();
        assert!(for_tests(&few).as_convex_polyhedron().is_some());
    }
}
