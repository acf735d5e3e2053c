//! A triangle mesh (an object that collides as its exact mesh) against a convex shape, triangle
//! by triangle, with cheap bounds first.
//!
//! parry3d answers both queries over its mesh BVH, a GJK per triangle whose box meets the
//! shape's box. A gripper finger held 2 mm from a mug's wall meets dozens of such boxes (the
//! finger's box in the mesh frame is inflated by its rotation), and the continuous check asks
//! for its clearance at every step of an approach: on `scenarios/regrasp_mug.ron` 78 % of a
//! regrasp plan went to parry's mesh distance. Here each triangle is first bounded without GJK,
//! against the box that encloses the shape in its own frame (its local AABB, exact for a
//! cuboid): the gap between that box and the triangle's bounding box in the box's frame, and the
//! gap across the triangle's plane. Both are lower bounds of the triangle's distance to the
//! shape, since the box encloses the shape and the triangle lies in its bounding box and in its
//! plane. A triangle is measured by GJK only where its bound is short of what is wanted, nearest
//! bound first; its gap is then the support-plane gap of [`super::support_gap`], also a lower
//! bound. So [`gap`] is a lower bound of the distance to the mesh's surface, as parry's is (a
//! mesh is its surface: a shape wholly inside a closed mesh is apart from it), and [`overlap`]
//! is parry's per-triangle test, with the stalled-GJK confirmation of [`super::separation`].

use nalgebra::{Matrix3, Vector3};
use parry3d::bounding_volume::Aabb;
use parry3d::math::{Pose, Vector};
use parry3d::partitioning::TraversalAction;
use parry3d::shape::{Shape, SupportMap, TriMesh, Triangle};

use super::separation::proven_gap;

/// A bound this far below zero or above still counts as touching: the bounds are computed in
/// double precision from single-precision data (metres).
const ROUNDING: f64 = 1e-6;

fn f64v(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x as f64, v.y as f64, v.z as f64)
}

/// The box enclosing a shape, in the mesh's frame: centre, axes (columns) and half-extents.
struct Enclosure {
    centre: Vector3<f64>,
    axes: Matrix3<f64>,
    half: Vector3<f64>,
    /// The shape's axis-aligned box in the mesh frame, for the tree.
    aabb: Aabb,
}

impl Enclosure {
    /// `shape` at `rel`, its pose in the mesh's frame.
    fn new(rel: &Pose, shape: &dyn Shape) -> Enclosure {
        let local = shape.compute_local_aabb();
        let r = rel.rotation;
        let axes = Matrix3::from_columns(&[
            f64v(r * Vector::X),
            f64v(r * Vector::Y),
            f64v(r * Vector::Z),
        ]);
        Enclosure {
            centre: f64v(rel.transform_point(local.center())),
            axes,
            half: f64v(local.half_extents()),
            aabb: shape.compute_aabb(rel),
        }
    }

    /// A lower bound of the distance from the enclosed shape to triangle `t` (mesh frame).
    fn triangle_gap(&self, t: &Triangle) -> f64 {
        let v = [f64v(t.a), f64v(t.b), f64v(t.c)];
        // the triangle's bounding box in the box's frame, against the box
        let u = v.map(|p| self.axes.tr_mul(&(p - self.centre)));
        let sq: f64 = (0..3)
            .map(|i| {
                let lo = u[0][i].min(u[1][i]).min(u[2][i]);
                let hi = u[0][i].max(u[1][i]).max(u[2][i]);
                (lo - self.half[i]).max(-self.half[i] - hi).max(0.0).powi(2)
            })
            .sum();
        let boxed = sq.sqrt();
        // across the triangle's plane: the box's extent along the normal against the plane's
        let n = (v[1] - v[0]).cross(&(v[2] - v[0]));
        let len = n.norm();
        if len <= 0.0 {
            return boxed;
        }
        let n = n / len;
        let reach = (0..3)
            .map(|i| self.half[i] * self.axes.column(i).dot(&n).abs())
            .sum::<f64>();
        let off = (v[0] - self.centre).dot(&n).abs();
        boxed.max(off - reach)
    }
}

/// Distance between two axis-aligned boxes (0 when they overlap).
fn aabb_gap(a: &Aabb, b: &Aabb) -> f64 {
    let (amin, amax, bmin, bmax) = (f64v(a.mins), f64v(a.maxs), f64v(b.mins), f64v(b.maxs));
    (0..3)
        .map(|i| (bmin[i] - amax[i]).max(amin[i] - bmax[i]).max(0.0).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// The mesh's triangles whose cheap bound against the enclosure is under `cap`, with it.
fn near_triangles(mesh: &TriMesh, e: &Enclosure, cap: f64) -> Vec<(f64, Triangle)> {
    let mut near = Vec::new();
    mesh.bvh().traverse(|node| {
        let d = aabb_gap(&node.aabb(), &e.aabb);
        if d >= cap {
            return TraversalAction::Prune;
        }
        if let Some(i) = node.leaf_data() {
            let t = mesh.triangle(i);
            let b = d.max(e.triangle_gap(&t));
            if b < cap {
                near.push((b, t));
            }
        }
        TraversalAction::Continue
    });
    near
}

/// A lower bound of the distance between `mesh` at `pm` and the convex `shape` (`support`, its
/// support map) at `ps` (world poses), or `cap` when it is at least `cap`: triangles whose
/// cheap bound reaches `cap` are not measured. 0 when they touch.
pub(super) fn gap(
    pm: &Pose,
    mesh: &TriMesh,
    ps: &Pose,
    shape: &dyn Shape,
    support: &dyn SupportMap,
    cap: f64,
) -> f64 {
    let rel = pm.inv_mul(ps);
    let e = Enclosure::new(&rel, shape);
    let mut near = near_triangles(mesh, &e, cap);
    near.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut best = cap;
    for (bound, t) in near {
        if bound >= best {
            break;
        }
        let mut g = bound.max(super::support_gap(
            &Pose::IDENTITY,
            &t,
            &t,
            &rel,
            shape,
            support,
        ));
        if g < best {
            // parry's single-precision GJK stalls on some triangles, short of their gap or
            // calling them touching: the double-precision one settles what would lower the bound
            g = g.max(proven_gap(&Pose::IDENTITY, &t, &rel, support, best));
        }
        best = best.min(g);
        if best <= 0.0 {
            return 0.0;
        }
    }
    best
}

/// Whether `mesh` at `pm` and the convex `shape` (`support`, its support map) at `ps` overlap:
/// some triangle whose cheap bound does not part it from the shape overlaps it by
/// [`super::separation::convex_overlap`] (a triangle against a box by parry's separating axes).
pub(super) fn overlap(
    pm: &Pose,
    mesh: &TriMesh,
    ps: &Pose,
    shape: &dyn Shape,
    support: &dyn SupportMap,
    by: f64,
) -> bool {
    let rel = pm.inv_mul(ps);
    let e = Enclosure::new(&rel, shape);
    let mut hit = false;
    mesh.bvh().traverse(|node| {
        if aabb_gap(&node.aabb(), &e.aabb) > ROUNDING {
            return TraversalAction::Prune;
        }
        if let Some(i) = node.leaf_data() {
            let t = mesh.triangle(i);
            if e.triangle_gap(&t) <= ROUNDING
                && super::separation::convex_overlap(
                    &Pose::IDENTITY,
                    &t,
                    &t,
                    &rel,
                    shape,
                    support,
                    by,
                )
            {
                hit = true;
                return TraversalAction::EarlyExit;
            }
        }
        TraversalAction::Continue
    });
    hit
}

#[cfg(test)]
mod tests {
    use super::*;
    use parry3d::shape::SharedShape;

    fn pose(xyz: [f64; 3], rpy: [f64; 3]) -> Pose {
        crate::math::to_parry(&crate::math::iso_from_xyz_rpy(xyz, rpy))
    }

    /// A closed, finely tessellated cylinder (radius 4 cm, 12 cm tall) as a triangle mesh, with
    /// a hollow: an inner wall 4 mm in, open at the top, like a cup.
    fn cup() -> SharedShape {
        let (n, r, h, wall) = (48usize, 0.04f32, 0.12f32, 0.004f32);
        let mut v = Vec::new();
        for ring in [r, r - wall] {
            for z in [0.0, h] {
                for i in 0..n {
                    let a = i as f32 / n as f32 * std::f32::consts::TAU;
                    v.push(Vector::new(ring * a.cos(), ring * a.sin(), z));
                }
            }
        }
        // the bottom's centre
        v.push(Vector::ZERO);
        let centre = (4 * n) as u32;
        let idx = |ring: usize, top: usize, i: usize| (ring * 2 * n + top * n + i % n) as u32;
        let mut t = Vec::new();
        for i in 0..n {
            for ring in 0..2 {
                t.push([idx(ring, 0, i), idx(ring, 0, i + 1), idx(ring, 1, i + 1)]);
                t.push([idx(ring, 0, i), idx(ring, 1, i + 1), idx(ring, 1, i)]);
            }
            // the rim between the walls, and the outer bottom
            t.push([idx(0, 1, i), idx(0, 1, i + 1), idx(1, 1, i + 1)]);
            t.push([idx(0, 1, i), idx(1, 1, i + 1), idx(1, 1, i)]);
            t.push([idx(0, 0, i), idx(0, 0, i + 1), centre]);
        }
        SharedShape::trimesh(v, t).unwrap()
    }

    /// Bounds of the distance from a shape to the mesh's surface by brute force over the
    /// triangles near it: above, the nearest of points sampled over each triangle (a point's
    /// distance to a box or a hull is exact in parry); below, over each triangle the best of
    /// 2,000 directions' support-plane gaps. parry's own mesh distance cannot be the reference:
    /// it answers 0 for triangles millimetres from a box.
    fn brute(pm: &Pose, m: &TriMesh, ps: &Pose, s: &SharedShape) -> (f64, f64) {
        let rel = pm.inv_mul(ps);
        let sm = s.as_support_map().unwrap();
        let e = Enclosure::new(&rel, &*s.0);
        let (mut upper, mut lower) = (f64::INFINITY, f64::INFINITY);
        for t in m.triangles().filter(|t| e.triangle_gap(t) < 0.03) {
            let k = 60;
            for i in 0..=k {
                for j in 0..=k - i {
                    let (u, v) = (i as f32 / k as f32, j as f32 / k as f32);
                    let p = t.a + (t.b - t.a) * u + (t.c - t.a) * v;
                    let d = s.distance_to_point(&rel, p, true) as f64;
                    upper = upper.min(d);
                }
            }
            let sweep = (0..2_000)
                .map(|i| {
                    let z = 1.0 - 2.0 * (i as f32 + 0.5) / 2_000.0;
                    let th = i as f32 * 2.399_963;
                    let r = (1.0 - z * z).sqrt();
                    let n = Vector::new(r * th.cos(), r * th.sin(), z);
                    let w = t.support_point(&Pose::IDENTITY, -n).dot(n)
                        - sm.support_point(&rel, n).dot(n);
                    w as f64
                })
                .fold(0.0, f64::max);
            lower = lower.min(sweep);
        }
        (lower, upper)
    }

    #[test]
    fn the_gap_bounds_the_distance_from_below_and_is_tight_where_it_matters() {
        let cup = cup();
        let mesh = cup.as_trimesh().unwrap();
        let pm = pose([0.3, -0.1, 0.02], [0.0, 0.0, 0.4]);
        let finger = SharedShape::cuboid(0.005, 0.015, 0.02);
        let link = SharedShape::convex_hull(&[
            Vector::new(-0.03, -0.02, -0.05),
            Vector::new(0.03, -0.02, -0.05),
            Vector::new(0.0, 0.03, -0.05),
            Vector::new(0.0, 0.0, 0.06),
            Vector::new(0.02, 0.02, 0.03),
        ])
        .unwrap();
        let mut x = 0.37f64;
        let mut next = || {
            x = (x * 997.0 + 0.123).fract();
            x
        };
        let (mut checked, mut touching) = (0, 0);
        for _ in 0..120 {
            // anywhere round the cup's wall and rim, inside and out, turned every way
            let a = next() * std::f64::consts::TAU;
            let rad = 0.02 + 0.04 * next();
            let xyz = [
                0.3 + rad * a.cos(),
                -0.1 + rad * a.sin(),
                0.02 + 0.15 * next(),
            ];
            let rpy = [next() * 6.0, next() * 6.0, next() * 6.0];
            let ps = pose(xyz, rpy);
            for s in [&finger, &link] {
                let (lower, upper) = brute(&pm, mesh, &ps, s);
                let sm = s.as_support_map().unwrap();
                for cap in [0.002, 0.01, 1.0] {
                    let g = gap(&pm, mesh, &ps, &*s.0, sm, cap);
                    // never above the distance
                    assert!(
                        g <= upper + 1e-6 && g <= cap,
                        "{g} above {upper} (cap {cap})"
                    );
                    // tight to within GJK's stalls on a few triangles, or the cap below it
                    let want = lower.min(cap).min(0.03);
                    assert!(g >= 0.9 * want - 1e-5, "{g} against {lower} (cap {cap})");
                }
                // within a margin of the mesh by the bounds: touching at that margin
                let near = super::super::touches(&pm, &cup, &ps, s, 0.003);
                assert!(near || upper >= 0.003, "{near} at {upper}");
                assert!(!near || lower < 0.003 / 0.9 + 1e-5, "{near} at {lower}");
                let hit = overlap(&pm, mesh, &ps, &*s.0, sm, 1e-4);
                // a point of the surface inside the shape: they overlap; "apart" is a proof
                assert!(hit || upper > 0.0, "{hit} at {upper}");
                assert!(!hit || lower < 2e-4, "{hit} at {lower}");
                checked += 1;
                touching += hit as usize;
            }
        }
        // the draw covers both cases
        assert!(
            touching > 20 && checked - touching > 20,
            "{touching} of {checked}"
        );
    }
}
