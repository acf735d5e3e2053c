//! Whether two shapes overlap: parry's intersection test, confirmed where it can be wrong.
//!
//! parry3d 0.31's GJK (`query::gjk::closest_points`, behind `intersection_test` and `distance`
//! for two support maps) drops a new support point as degenerate when it lies close to the
//! simplex it has (`VoronoiSimplex::add_point`): the tests compare squared lengths, `|ab x ac|^2`
//! for a segment, with `eps_tol` = 10 `f32::EPSILON` (1.2e-6) whatever the units. At a robot's
//! scale (its Minkowski difference tens of centimetres across) that drops support points up to a
//! few millimetres off the line through a segment; GJK stalls on its segment, tries six nudged
//! directions that stall the same way, and the intersection test answers "intersecting". The
//! distance query stalls the same way and reports the distance to the stalled segment, more than
//! the true one. On the quickstart, of 100,000 random configurations 23 collided only through
//! such pairs (a cylinder against a cylinder, the palm, a finger or the bottle's hull; their
//! true gaps 0.5-3.9 mm by brute force, parry's distances more): a cylinder's rim, whose support
//! points change little over a wide cone of directions.
//!
//! [`overlap`] tells the two ends apart. GJK proves an intersection when its simplex ends as a
//! tetrahedron round the origin; where parry's answer "intersecting" comes with a smaller
//! simplex (it stalled), [`separated`] looks again in double precision: GJK over the two shapes'
//! support maps (Gilbert, Johnson and Keerthi 1988), its simplex reduced by trying every face of
//! it, with no tolerance that depends on units. That answers "apart" only with a proof: a
//! direction `n` along which the lowest point of one shape lies at least the asked gap above the
//! highest point of the other (two parallel support planes that far apart, which no pair of
//! points of the two shapes can cross). GJK only proposes the directions; the proof is the two
//! support points.

use nalgebra::Vector3;
use parry3d::math::{Pose, Vector};
use parry3d::query::gjk::VoronoiSimplex;
use parry3d::shape::{Shape, SharedShape, SupportMap};

/// Whether `s1` at `p1` and `s2` at `p2` (world poses) overlap, by parry's intersection test;
/// where that rests on a stalled GJK (convex shapes, its simplex short of a tetrahedron round
/// the origin), they overlap unless [`separated`] by `by` metres. So "no" is parry's "no" or a
/// proof of a gap of `by`; a pair closer than `by`, or that the proof does not settle, overlaps.
/// A mesh against a convex shape goes triangle by triangle ([`super::mesh::overlap`]); parry's
/// own tests (boxes against boxes, balls, half-spaces, other composites) are taken as they are.
pub(super) fn overlap(p1: &Pose, s1: &SharedShape, p2: &Pose, s2: &SharedShape, by: f64) -> bool {
    let (a, b) = (s1.as_support_map(), s2.as_support_map());
    match (a, b, s1.as_trimesh(), s2.as_trimesh()) {
        (Some(a), Some(b), _, _) => convex_overlap(p1, &*s1.0, a, p2, &*s2.0, b, by),
        (None, Some(b), Some(m), _) => super::mesh::overlap(p1, m, p2, &*s2.0, b, by),
        (Some(a), None, _, Some(m)) => super::mesh::overlap(p2, m, p1, &*s1.0, a, by),
        _ => parry3d::query::intersection_test(p1, &*s1.0, p2, &*s2.0)
            .map(|r| r.intersecting)
            .unwrap_or(true),
    }
}

/// [`overlap`] for two convex shapes, each given as a shape and its support map.
pub(super) fn convex_overlap(
    p1: &Pose,
    s1: &dyn Shape,
    a: &dyn SupportMap,
    p2: &Pose,
    s2: &dyn Shape,
    b: &dyn SupportMap,
    by: f64,
) -> bool {
    // the pairs parry's dispatcher sends to GJK: neither a ball (a point query), not a box
    // against a box or a triangle (separating axes)
    let sat = |x: &dyn Shape, y: &dyn Shape| {
        x.as_cuboid().is_some() && (y.as_cuboid().is_some() || y.as_triangle().is_some())
    };
    if s1.as_ball().is_some() || s2.as_ball().is_some() || sat(s1, s2) || sat(s2, s1) {
        return parry3d::query::intersection_test(p1, s1, p2, s2)
            .map(|r| r.intersecting)
            .unwrap_or(true);
    }
    let mut simplex = VoronoiSimplex::new();
    let (hit, _) = parry3d::query::details::intersection_test_support_map_support_map_with_params(
        &p1.inv_mul(p2),
        a,
        b,
        &mut simplex,
        None,
    );
    hit && (simplex.dimension() == 3 || !separated(p1, a, p2, b, by))
}

/// Whether convex `s1` at `p1` and `s2` at `p2` (world poses) are shown [`separated`] by `by`;
/// `false` for other shapes.
pub(super) fn apart(p1: &Pose, s1: &SharedShape, p2: &Pose, s2: &SharedShape, by: f64) -> bool {
    match (s1.as_support_map(), s2.as_support_map()) {
        (Some(a), Some(b)) => separated(p1, a, p2, b, by),
        _ => false,
    }
}

/// GJK steps spent on a proof at most (a pair apart by a millimetre takes 3-6).
const MAX_STEPS: usize = 32;

/// Whether a plane separates the convex shapes `a` at `p1` and `b` at `p2` (world poses, their
/// support maps) with at least `by` metres on either side of it: [`proven_gap`] reaches `by`.
/// `false` for shapes that overlap, that are closer than `by`, or whose proof GJK did not find
/// in [`MAX_STEPS`]. The support points are single precision: their rounding (about 1e-7 m a
/// metre from the origin, and as much again from the direction's) can only understate a gap by
/// about 1e-6 m, so `by` should be well above that.
fn separated(p1: &Pose, a: &dyn SupportMap, p2: &Pose, b: &dyn SupportMap, by: f64) -> bool {
    proven_gap(p1, a, p2, b, by) >= by
}

/// The widest gap between two parallel support planes of the convex shapes `a` at `p1` and `b`
/// at `p2` (world poses, their support maps) across the directions of a double-precision GJK:
/// a lower bound of their distance, 0 where they overlap or nothing is shown. GJK stops once
/// the gap reaches `enough`, when it converges, or after [`MAX_STEPS`].
pub(super) fn proven_gap(
    p1: &Pose,
    a: &dyn SupportMap,
    p2: &Pose,
    b: &dyn SupportMap,
    enough: f64,
) -> f64 {
    let f64v = |p: Vector| Vector3::new(p.x as f64, p.y as f64, p.z as f64);
    // along the direction d (normalised in single precision, as the shapes take it): the point of
    // the difference s1 - s2 lowest along it (s1's lowest point minus s2's highest) and how far
    // above the origin it lies along d, the gap between the shapes' support planes across d
    let lowest = |d: &Vector3<f64>| {
        let n = Vector::new(d.x as f32, d.y as f32, d.z as f32).normalize();
        let w = f64v(a.support_point(p1, -n)) - f64v(b.support_point(p2, n));
        let n = f64v(n);
        (w, w.dot(&n) / n.norm())
    };
    let d0 = f64v(p1.translation) - f64v(p2.translation);
    let d0 = if d0.norm() > 0.0 { d0 } else { Vector3::x() };
    let (w, mut best) = lowest(&d0);
    if best >= enough {
        return best;
    }
    let mut simplex = Simplex {
        points: [w; 4],
        len: 1,
    };
    let mut v = w;
    for _ in 0..MAX_STEPS {
        // the origin is no farther than |v| from the difference, so the gap lies below |v|
        let len = v.norm();
        if len <= 0.0 {
            break;
        }
        let (w, gap) = lowest(&v);
        best = best.max(gap);
        if best >= enough {
            break;
        }
        // no progress left: the gap lies between `gap` and `len`
        if len - gap <= 1e-9 * len || simplex.points().iter().any(|s| (s - w).norm() <= 1e-12) {
            break;
        }
        simplex.points[simplex.len] = w;
        simplex.len += 1;
        v = simplex.reduce();
        if simplex.len == 4 {
            // the origin lies inside the tetrahedron: the shapes overlap
            return 0.0;
        }
    }
    best.max(0.0)
}

/// GJK's simplex: up to four points of the shapes' difference.
struct Simplex {
    points: [Vector3<f64>; 4],
    len: usize,
}

impl Simplex {
    fn points(&self) -> &[Vector3<f64>] {
        &self.points[..self.len]
    }

    /// The point of the simplex's hull nearest the origin; the simplex keeps only the points of
    /// the face it lies in. Each face (every subset of the points) is tried: the origin's
    /// projection onto its affine hull, where it lies inside the face.
    fn reduce(&mut self) -> Vector3<f64> {
        let k = self.len;
        let mut best: Option<(f64, u32, Vector3<f64>)> = None;
        for mask in 1u32..(1 << k) {
            let mut face = [Vector3::zeros(); 4];
            let mut m = 0;
            for i in (0..k).filter(|i| mask >> i & 1 != 0) {
                face[m] = self.points[i];
                m += 1;
            }
            let Some(p) = projection_inside(&face[..m]) else {
                continue;
            };
            let d = p.norm_squared();
            if best.is_none_or(|(b, _, _)| d < b) {
                best = Some((d, mask, p));
            }
        }
        // a single point always projects onto itself
        let (_, mask, p) = best.expect("every vertex is a face");
        let mut m = 0;
        for i in (0..k).filter(|i| mask >> i & 1 != 0) {
            self.points[m] = self.points[i];
            m += 1;
        }
        self.len = m;
        p
    }
}

/// The origin's projection onto the affine hull of `face` (one to four points), when it lies
/// inside the face (every barycentric coordinate non-negative) and the face is not degenerate.
fn projection_inside(face: &[Vector3<f64>]) -> Option<Vector3<f64>> {
    let p0 = face[0];
    let m = face.len() - 1;
    if m == 0 {
        return Some(p0);
    }
    let mut e = [Vector3::zeros(); 3];
    for i in 0..m {
        e[i] = face[i + 1] - p0;
    }
    // the normal equations of min |p0 + sum_i l_i e_i|^2: G l = r
    let mut g = [[0.0f64; 4]; 3];
    for i in 0..m {
        for j in 0..m {
            g[i][j] = e[i].dot(&e[j]);
        }
        g[i][m] = -e[i].dot(&p0);
    }
    let scale = (0..m).map(|i| g[i][i]).fold(0.0, f64::max);
    // Gaussian elimination with partial pivoting
    for c in 0..m {
        let r = (c..m).max_by(|&x, &y| g[x][c].abs().total_cmp(&g[y][c].abs()))?;
        if g[r][c].abs() <= 1e-12 * scale {
            return None;
        }
        g.swap(c, r);
        let pivot = g[c];
        for row in &mut g[c + 1..m] {
            let f = row[c] / pivot[c];
            for (x, p) in row[c..=m].iter_mut().zip(&pivot[c..=m]) {
                *x -= f * p;
            }
        }
    }
    let mut l = [0.0f64; 3];
    for c in (0..m).rev() {
        let s: f64 = (c + 1..m).map(|j| g[c][j] * l[j]).sum();
        l[c] = (g[c][m] - s) / g[c][c];
    }
    let first = 1.0 - l[..m].iter().sum::<f64>();
    if first < 0.0 || l[..m].iter().any(|&x| x < 0.0) {
        return None;
    }
    Some(p0 + (0..m).map(|i| e[i] * l[i]).sum::<Vector3<f64>>())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(xyz: [f64; 3], rpy: [f64; 3]) -> Pose {
        crate::math::to_parry(&crate::math::iso_from_xyz_rpy(xyz, rpy))
    }

    fn nearest(points: &mut Vec<Vector3<f64>>) -> Vector3<f64> {
        let mut s = Simplex {
            points: [Vector3::zeros(); 4],
            len: points.len(),
        };
        s.points[..points.len()].copy_from_slice(points);
        let p = s.reduce();
        *points = s.points().to_vec();
        p
    }

    #[test]
    fn nearest_point_of_a_simplex() {
        // a segment whose nearest point is inside it
        let mut s = vec![Vector3::new(-1.0, 1.0, 0.0), Vector3::new(1.0, 1.0, 0.0)];
        let p = nearest(&mut s);
        assert!((p - Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-12);
        assert_eq!(s.len(), 2);
        // a triangle whose nearest point is a vertex
        let mut s = vec![
            Vector3::new(1.0, 1.0, 0.0),
            Vector3::new(3.0, 1.0, 0.0),
            Vector3::new(1.0, 3.0, 0.0),
        ];
        let p = nearest(&mut s);
        assert!((p - Vector3::new(1.0, 1.0, 0.0)).norm() < 1e-12);
        assert_eq!(s, vec![Vector3::new(1.0, 1.0, 0.0)]);
        // a tetrahedron round the origin keeps all four points
        let mut s = vec![
            Vector3::new(1.0, 1.0, 1.0),
            Vector3::new(-1.0, -1.0, 1.0),
            Vector3::new(-1.0, 1.0, -1.0),
            Vector3::new(1.0, -1.0, -1.0),
        ];
        assert!(nearest(&mut s).norm() < 1e-12);
        assert_eq!(s.len(), 4);
    }

    fn sm(s: &SharedShape) -> &dyn SupportMap {
        s.as_support_map().unwrap()
    }

    fn p0() -> Pose {
        Pose::IDENTITY
    }

    #[test]
    fn separated_only_with_the_gap_it_asks_for() {
        let cyl = SharedShape::cylinder(0.05, 0.04);
        let cube = SharedShape::cuboid(0.03, 0.02, 0.05);
        // a cylinder standing along y, and a box beside it at x = 0.04 + 0.03 + gap
        for gap in [-0.01, 0.0, 5e-5, 2e-4, 0.003, 0.2] {
            let p1 = p0();
            let p2 = pose([0.07 + gap, 0.01, 0.0], [0.0, 0.0, 0.0]);
            assert_eq!(
                separated(&p1, sm(&cyl), &p2, sm(&cube), 1e-4),
                gap >= 2e-4,
                "{gap}"
            );
            assert_eq!(
                separated(&p2, sm(&cube), &p1, sm(&cyl), 1e-4),
                gap >= 2e-4,
                "{gap}"
            );
        }
        // caps facing each other, overlapping by 1 mm at the rims, `gap` apart
        for gap in [0.0, 5e-5, 2e-4, 0.003] {
            let b = pose([0.079, 0.1 + gap, 0.0], [0.0, 0.0, 0.0]);
            assert_eq!(
                separated(&p0(), sm(&cyl), &b, sm(&cyl), 1e-4),
                gap >= 2e-4,
                "{gap}"
            );
        }
        // one tilted over the other, its lowest rim point `gap` above the other's cap
        for tilt in [0.05, 0.3, 1.2] {
            for gap in [0.0, 5e-5, 2e-4, 0.003] {
                let turned = pose([0.0, 0.0, 0.0], [0.0, 0.0, tilt]);
                let shape = cyl.as_support_map().unwrap();
                let low = shape.support_point(&turned, -Vector::Y);
                let b = pose(
                    [0.03 - low.x as f64, 0.05 + gap - low.y as f64, 0.0],
                    [0.0, 0.0, tilt],
                );
                let apart = separated(&p0(), sm(&cyl), &b, sm(&cyl), 1e-4);
                assert_eq!(apart, gap >= 2e-4, "tilt {tilt}, gap {gap}");
            }
        }
    }

    #[test]
    fn a_pair_parry_calls_intersecting_is_apart() {
        use parry3d::math::Rotation;
        // Link1 and Link5 of our Nova2 on the quickstart, at q = [4.5763, -2.1229, 2.3361,
        // 1.9244, 3.3297, 5.2356]: parry's GJK stalls on them
        let a = SharedShape::cylinder(6.2e-2, 4.581e-2);
        let pa = Pose::from_parts(
            Vector::new(-0.01585216, 0.002170025, 0.2234),
            Rotation::from_xyzw(-0.6574091, 0.75353384, 1.6731812e-16, -1.4597414e-16),
        );
        let b = SharedShape::cylinder(4.58e-2, 4.391e-2);
        let pb = Pose::from_parts(
            Vector::new(-0.12976255, -0.08157058, 0.23767088),
            Rotation::from_xyzw(0.25649324, 0.59608406, -0.12755315, -0.75008345),
        );
        assert!(
            parry3d::query::intersection_test(&pa, &*a.0, &pb, &*b.0)
                .unwrap()
                .intersecting
        );
        // the gap, by the best of many directions: over 1 mm (any direction bounds it below)
        let (sa, sb) = (a.as_support_map().unwrap(), b.as_support_map().unwrap());
        let gap = (0..20_000)
            .map(|i| {
                let z = 1.0 - 2.0 * (i as f32 + 0.5) / 20_000.0;
                let t = i as f32 * 2.399_963;
                let r = (1.0 - z * z).sqrt();
                let n = Vector::new(r * t.cos(), r * t.sin(), z);
                sa.support_point(&pa, -n).dot(n) - sb.support_point(&pb, n).dot(n)
            })
            .fold(f32::MIN, f32::max);
        assert!(gap > 1e-3, "{gap}");
        assert!(!overlap(&pa, &a, &pb, &b, 1e-4));
        assert!(!overlap(&pb, &b, &pa, &a, 1e-4));
        assert!(separated(&pa, sm(&a), &pb, sm(&b), 1e-3));
    }
}
