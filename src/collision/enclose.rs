//! Primitives that enclose a link's mesh: the rule that makes a check on primitives safe.
//!
//! A check that answers "free" on primitives must be free on the real link, so the primitives
//! must hold the mesh's whole surface. Holding every vertex is not enough for a union of shapes
//! (an edge between vertices held by two shapes can leave both), so the rule is per triangle:
//! each triangle lies wholly inside one primitive, which, the primitives being convex, holds when
//! it holds the triangle's three corners. [`grow_to_cover`] grows given primitives until that is
//! true (each piece of a triangle that no primitive holds widens the nearest one, so growth only
//! ever adds); [`fit`] makes primitives for a bare mesh (boxes or cylinders along its principal axes,
//! one to three pieces, whichever has the least volume) and covers it the same way.

use nalgebra::{Matrix3, Point3, SymmetricEigen, Translation3, UnitQuaternion, Vector3};

use super::CollisionError;
use crate::geometry::TriMesh;
use crate::math::Iso;
use crate::robot::{GeometrySpec, UrdfRobot};

/// How far past the farthest point a grown primitive reaches (metres): the shapes are single
/// precision in parry3d, so a point exactly on the surface could round to just outside.
pub const PAD: f64 = 1e-5;

/// A primitive placed in the link frame, as a URDF collision element writes it.
pub type Primitive = (Iso, GeometrySpec);

/// How far `p` (link frame) lies outside a primitive (0 inside or on it). Meshes count as
/// holding nothing.
pub fn outside(prim: &Primitive, p: &Point3<f64>) -> f64 {
    let q = prim.0.inverse_transform_point(p);
    match &prim.1 {
        GeometrySpec::Box { size } => Vector3::new(
            (q.x.abs() - size[0] / 2.0).max(0.0),
            (q.y.abs() - size[1] / 2.0).max(0.0),
            (q.z.abs() - size[2] / 2.0).max(0.0),
        )
        .norm(),
        GeometrySpec::Cylinder { radius, length } => {
            let radial = (q.x.hypot(q.y) - radius).max(0.0);
            let axial = (q.z.abs() - length / 2.0).max(0.0);
            radial.hypot(axial)
        }
        GeometrySpec::Capsule { radius, length } => {
            let z = q.z.clamp(-length / 2.0, length / 2.0);
            ((q.coords - Vector3::new(0.0, 0.0, z)).norm() - radius).max(0.0)
        }
        GeometrySpec::Sphere { radius } => (q.coords.norm() - radius).max(0.0),
        GeometrySpec::Mesh { .. } => f64::INFINITY,
    }
}

/// The worst distance of a mesh vertex outside every primitive: the excursion a report gives.
pub fn excursion(prims: &[Primitive], mesh: &TriMesh) -> f64 {
    mesh.vertices
        .iter()
        .map(|v| {
            prims
                .iter()
                .map(|p| outside(p, v))
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

/// Whether every triangle lies inside the union of the primitives (each piece of it, split as
/// `grow_to_cover` splits, inside one primitive with its corners at most `tol` outside).
pub fn covers(prims: &[Primitive], mesh: &TriMesh, tol: f64) -> bool {
    let mut stack = Vec::new();
    for t in &mesh.triangles {
        stack.push(t.map(|i| mesh.vertices[i as usize]));
        while let Some(c) = stack.pop() {
            if prims.iter().any(|p| c.iter().all(|v| outside(p, v) <= tol)) {
                continue;
            }
            match split(&c) {
                Some(pieces) => stack.extend(pieces),
                None => return false,
            }
        }
    }
    true
}

fn volume(spec: &GeometrySpec) -> f64 {
    use std::f64::consts::PI;
    match spec {
        GeometrySpec::Box { size } => size[0] * size[1] * size[2],
        GeometrySpec::Cylinder { radius, length } => PI * radius * radius * length,
        GeometrySpec::Capsule { radius, length } => {
            PI * radius * radius * (length + 4.0 / 3.0 * radius)
        }
        GeometrySpec::Sphere { radius } => 4.0 / 3.0 * PI * radius.powi(3),
        GeometrySpec::Mesh { .. } => f64::INFINITY,
    }
}

/// The smallest widening of `prim` (keeping its frame's orientation) that holds `points`, or
/// `None` for a mesh, which is never widened.
fn widened(prim: &Primitive, points: &[Point3<f64>]) -> Option<Primitive> {
    let local: Vec<Point3<f64>> = points
        .iter()
        .map(|p| prim.0.inverse_transform_point(p))
        .collect();
    // one axis's interval [-h, h] stretched over the points' coordinates along it, shifting the
    // centre by the mid-point of the new interval
    let stretch = |h: f64, k: usize| {
        let (mut lo, mut hi) = (-h, h);
        for p in &local {
            if p[k] < lo {
                lo = p[k] - PAD;
            }
            if p[k] > hi {
                hi = p[k] + PAD;
            }
        }
        ((lo + hi) / 2.0, (hi - lo) / 2.0)
    };
    let (shift, spec) = match &prim.1 {
        GeometrySpec::Box { size } => {
            let (cx, hx) = stretch(size[0] / 2.0, 0);
            let (cy, hy) = stretch(size[1] / 2.0, 1);
            let (cz, hz) = stretch(size[2] / 2.0, 2);
            (
                Vector3::new(cx, cy, cz),
                GeometrySpec::Box {
                    size: [2.0 * hx, 2.0 * hy, 2.0 * hz],
                },
            )
        }
        GeometrySpec::Cylinder { radius, length } => {
            let (cz, hz) = stretch(length / 2.0, 2);
            let r = (local.iter())
                .map(|p| p.x.hypot(p.y))
                .fold(*radius, |r, d| if d > r { d + PAD } else { r });
            (
                Vector3::new(0.0, 0.0, cz),
                GeometrySpec::Cylinder {
                    radius: r,
                    length: 2.0 * hz,
                },
            )
        }
        GeometrySpec::Capsule { radius, length } => {
            let r = local.iter().fold(*radius, |r, p| {
                let z = p.z.clamp(-length / 2.0, length / 2.0);
                let d = (p.coords - Vector3::new(0.0, 0.0, z)).norm();
                if d > r { d + PAD } else { r }
            });
            (
                Vector3::zeros(),
                GeometrySpec::Capsule {
                    radius: r,
                    length: *length,
                },
            )
        }
        GeometrySpec::Sphere { radius } => {
            let r = (local.iter())
                .map(|p| p.coords.norm())
                .fold(*radius, |r, d| if d > r { d + PAD } else { r });
            (Vector3::zeros(), GeometrySpec::Sphere { radius: r })
        }
        GeometrySpec::Mesh { .. } => return None,
    };
    let pose = prim.0 * Translation3::from(shift);
    Some((pose, spec))
}

/// Pieces of a triangle smaller than this (longest edge, metres) are not split further: one
/// primitive grows to hold such a piece whole.
const SMALLEST_PIECE: f64 = 5e-4;

/// A triangle's four halves (split at its edges' mid-points; together they tile it), or `None`
/// when its longest edge is within [`SMALLEST_PIECE`].
fn split(c: &[Point3<f64>; 3]) -> Option<[[Point3<f64>; 3]; 4]> {
    let longest = (0..3)
        .map(|k| (c[k] - c[(k + 1) % 3]).norm())
        .fold(0.0, f64::max);
    if longest <= SMALLEST_PIECE {
        return None;
    }
    let m = [0, 1, 2].map(|k| nalgebra::center(&c[k], &c[(k + 1) % 3]));
    Some([
        [c[0], m[0], m[2]],
        [m[0], c[1], m[1]],
        [m[2], m[1], c[2]],
        [m[0], m[1], m[2]],
    ])
}

/// Grows `prims` until every triangle of `mesh` (in the same frame) lies inside their union.
/// A triangle held by no single primitive is split at its edges' mid-points, down to pieces of
/// `SMALLEST_PIECE` (0.5 mm), so that the pieces can be held by different primitives; a piece no
/// primitive holds widens the nearest one. Pieces tile their triangle, so a
/// triangle whose every piece is held lies in the union. Returns whether anything grew; fails
/// only when no primitive can grow (an empty list, or meshes only).
pub fn grow_to_cover(prims: &mut [Primitive], mesh: &TriMesh) -> Result<bool, String> {
    let mut grew = false;
    let mut stack = Vec::new();
    for t in &mesh.triangles {
        stack.push(t.map(|i| mesh.vertices[i as usize]));
        while let Some(c) = stack.pop() {
            if prims.iter().any(|p| c.iter().all(|v| outside(p, v) == 0.0)) {
                continue;
            }
            if let Some(pieces) = split(&c) {
                stack.extend(pieces);
                continue;
            }
            // the nearest primitive grows: it need widen only by how far the piece lies out
            let far = |p: &Primitive| c.iter().map(|v| outside(p, v)).fold(0.0, f64::max);
            let best = (prims.iter().enumerate())
                .filter_map(|(k, p)| widened(p, &c).map(|w| (k, far(p), w)))
                .min_by(|a, b| a.1.total_cmp(&b.1));
            let Some((k, _, w)) = best else {
                return Err("no primitive to grow".into());
            };
            prims[k] = w;
            grew = true;
        }
    }
    Ok(grew)
}

/// The mesh's principal axes (columns, largest spread first) and its vertices' centroid.
fn principal_axes(points: &[Point3<f64>]) -> (Matrix3<f64>, Vector3<f64>) {
    let n = points.len().max(1) as f64;
    let mean = points.iter().map(|p| p.coords).sum::<Vector3<f64>>() / n;
    let cov = points
        .iter()
        .map(|p| (p.coords - mean) * (p.coords - mean).transpose())
        .sum::<Matrix3<f64>>()
        / n;
    let eig = SymmetricEigen::new(cov);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let mut axes = Matrix3::from_columns(&order.map(|k| eig.eigenvectors.column(k).into_owned()));
    // a right-handed frame
    if axes.determinant() < 0.0 {
        axes.column_mut(2).neg_mut();
    }
    (axes, mean)
}

/// The smallest circle around 2-D points (Welzl's algorithm, iterative; points visited in a
/// fixed scrambled order so the expected time is linear and the answer deterministic).
fn enclosing_circle(points: &[[f64; 2]]) -> ([f64; 2], f64) {
    let mut p: Vec<[f64; 2]> = points.to_vec();
    // a fixed permutation (multiplicative hashing), not a random one: same input, same circle
    let n = p.len();
    for i in (1..n).rev() {
        let j = (i.wrapping_mul(2_654_435_761) >> 7) % (i + 1);
        p.swap(i, j);
    }
    let d = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
    let inside = |c: ([f64; 2], f64), x: [f64; 2]| d(c.0, x) <= c.1 * (1.0 + 1e-12) + 1e-12;
    let two =
        |a: [f64; 2], b: [f64; 2]| ([(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0], d(a, b) / 2.0);
    let three = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        let (bx, by, cx, cy) = (b[0] - a[0], b[1] - a[1], c[0] - a[0], c[1] - a[1]);
        let den = 2.0 * (bx * cy - by * cx);
        if den.abs() < 1e-18 {
            // collinear: the widest pair's circle
            let cands = [two(a, b), two(a, c), two(b, c)];
            return cands
                .into_iter()
                .max_by(|x, y| x.1.total_cmp(&y.1))
                .expect("three candidates");
        }
        let ux = (cy * (bx * bx + by * by) - by * (cx * cx + cy * cy)) / den;
        let uy = (bx * (cx * cx + cy * cy) - cx * (bx * bx + by * by)) / den;
        let centre = [a[0] + ux, a[1] + uy];
        (centre, d(centre, a).max(d(centre, b)).max(d(centre, c)))
    };
    let Some(&first) = p.first() else {
        return ([0.0, 0.0], 0.0);
    };
    let mut c = (first, 0.0);
    for i in 1..n {
        if inside(c, p[i]) {
            continue;
        }
        c = (p[i], 0.0);
        for j in 0..i {
            if inside(c, p[j]) {
                continue;
            }
            c = two(p[i], p[j]);
            for k in 0..j {
                if !inside(c, p[k]) {
                    c = three(p[i], p[j], p[k]);
                }
            }
        }
    }
    c
}

/// The cheaper of a box in the principal frame and a cylinder along one of its axes, around
/// `points` (link frame).
fn fit_piece(points: &[Point3<f64>], axes: &Matrix3<f64>) -> Primitive {
    let rot = UnitQuaternion::from_matrix(axes);
    let local: Vec<Vector3<f64>> = points.iter().map(|p| axes.transpose() * p.coords).collect();
    let (mut lo, mut hi) = (
        Vector3::repeat(f64::INFINITY),
        Vector3::repeat(f64::NEG_INFINITY),
    );
    for v in &local {
        lo = lo.inf(v);
        hi = hi.sup(v);
    }
    // padded from the start, so that the shifts of later growth cannot round a point out
    let size = hi - lo + Vector3::repeat(2.0 * PAD);
    let centre = axes * ((lo + hi) / 2.0);
    let mut best: Primitive = (
        Iso::from_parts(Translation3::from(centre), rot),
        GeometrySpec::Box {
            size: [size.x, size.y, size.z],
        },
    );
    // a cylinder along axis k: the other two coordinates' smallest circle
    for k in 0..3 {
        let (u, w) = ((k + 1) % 3, (k + 2) % 3);
        let flat: Vec<[f64; 2]> = local.iter().map(|v| [v[u], v[w]]).collect();
        let (c, r) = enclosing_circle(&flat);
        let mut mid = Vector3::zeros();
        mid[k] = (lo[k] + hi[k]) / 2.0;
        mid[u] = c[0];
        mid[w] = c[1];
        // the cylinder's z along principal axis k (a right-handed frame: u, w, k)
        let frame = Matrix3::from_columns(&[axes.column(u), axes.column(w), axes.column(k)]);
        let spec = GeometrySpec::Cylinder {
            radius: r + PAD,
            length: size[k],
        };
        if volume(&spec) < volume(&best.1) {
            best = (
                Iso::from_parts(
                    Translation3::from(axes * mid),
                    UnitQuaternion::from_matrix(&frame),
                ),
                spec,
            );
        }
    }
    best
}

/// Primitives for a bare mesh (link frame): one to three pieces along its longest principal
/// axis, each the cheaper of a box or a cylinder around its triangles, grown to cover every
/// triangle. A further piece is kept only when it saves a tenth of the volume.
pub fn fit(mesh: &TriMesh) -> Vec<Primitive> {
    let (axes, _) = principal_axes(&mesh.vertices);
    let along = |p: &Point3<f64>| axes.column(0).dot(&p.coords);
    let (lo, hi) = mesh
        .vertices
        .iter()
        .map(along)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| {
            (a.min(t), b.max(t))
        });
    let mut best: Option<(f64, Vec<Primitive>)> = None;
    for pieces in 1..=3usize {
        let mut points: Vec<Vec<Point3<f64>>> = vec![Vec::new(); pieces];
        for t in &mesh.triangles {
            let c = t.map(|i| mesh.vertices[i as usize]);
            let mid = (along(&c[0]) + along(&c[1]) + along(&c[2])) / 3.0;
            let k = (((mid - lo) / (hi - lo).max(1e-12)) * pieces as f64) as usize;
            points[k.min(pieces - 1)].extend(c);
        }
        let mut prims: Vec<Primitive> = (points.iter())
            .filter(|p| !p.is_empty())
            .map(|p| fit_piece(p, &axes))
            .collect();
        if prims.is_empty() || grow_to_cover(&mut prims, mesh).is_err() {
            continue;
        }
        let v: f64 = prims.iter().map(|p| volume(&p.1)).sum();
        if best.as_ref().is_none_or(|(bv, _)| v < 0.9 * bv) {
            best = Some((v, prims));
        }
    }
    best.map(|(_, p)| p).unwrap_or_default()
}

/// What measuring a link's primitives against its meshes found.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LinkEnclosure {
    /// The link's URDF name.
    pub link: String,
    /// The worst distance of a mesh vertex outside the primitives as given (metres).
    pub excursion_m: f64,
    /// Whether the primitives were grown to cover the mesh.
    pub grown: bool,
}

/// The link's mesh elements, loaded and placed in the link frame as one mesh (`None`: the link
/// has no mesh).
pub fn link_mesh(elements: &[Primitive]) -> Result<Option<TriMesh>, CollisionError> {
    let mut out: Option<TriMesh> = None;
    for (origin, spec) in elements {
        let GeometrySpec::Mesh { path, scale } = spec else {
            continue;
        };
        let mut m = TriMesh::load(path, *scale)?;
        for v in &mut m.vertices {
            *v = origin * *v;
        }
        let all = out.get_or_insert_with(|| TriMesh {
            vertices: Vec::new(),
            triangles: Vec::new(),
        });
        let base = all.vertices.len() as u32;
        all.vertices.extend(m.vertices);
        all.triangles
            .extend(m.triangles.iter().map(|t| t.map(|i| i + base)));
    }
    Ok(out)
}

/// A link's elements with each mesh replaced by the primitives `fit` makes for it.
pub fn fitted(elements: &[Primitive]) -> Result<Vec<Primitive>, CollisionError> {
    let mut out = Vec::new();
    for e in elements {
        match link_mesh(std::slice::from_ref(e))? {
            Some(mesh) => out.extend(fit(&mesh)),
            None => out.push(e.clone()),
        }
    }
    Ok(out)
}

/// Replaces the mesh collision of `robot`'s links by the primitives `given` has for the same
/// link names (a URDF of primitives written for the same arm), measuring how far each link's
/// mesh lies outside them and, when `grow`, growing them to cover it. Links without meshes keep
/// their own elements.
pub fn substitute(
    robot: &mut UrdfRobot,
    given: &UrdfRobot,
    grow: bool,
) -> Result<Vec<LinkEnclosure>, CollisionError> {
    let mut report = Vec::new();
    for lc in &mut robot.collision {
        let name = robot.chain.links[lc.link].name.clone();
        let Some(mesh) = link_mesh(&lc.elements)? else {
            continue;
        };
        let mut prims = given
            .collision
            .iter()
            .find(|g| given.chain.links[g.link].name == name)
            .map(|g| g.elements.clone())
            .unwrap_or_default();
        if prims.is_empty()
            || prims
                .iter()
                .any(|(_, s)| matches!(s, GeometrySpec::Mesh { .. }))
        {
            return Err(CollisionError::Degenerate {
                path: given.path.clone(),
                what: format!(
                    "link '{name}' needs primitive collision elements (boxes, cylinders, capsules, spheres)"
                ),
            });
        }
        let excursion_m = excursion(&prims, &mesh);
        let grown = grow
            && grow_to_cover(&mut prims, &mesh).map_err(|what| CollisionError::Degenerate {
                path: given.path.clone(),
                what,
            })?;
        lc.elements = prims;
        report.push(LinkEnclosure {
            link: name,
            excursion_m,
            grown,
        });
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn enclosing_circle_holds_every_point_and_touches_the_widest() {
        let mut s = 3;
        let pts: Vec<[f64; 2]> = (0..500)
            .map(|_| [lcg(&mut s) * 2.0 - 1.0, lcg(&mut s)])
            .collect();
        let (c, r) = enclosing_circle(&pts);
        let far = pts
            .iter()
            .map(|p| (p[0] - c[0]).hypot(p[1] - c[1]))
            .fold(0.0, f64::max);
        assert!(far <= r * (1.0 + 1e-9));
        assert!(
            far >= r * (1.0 - 1e-9),
            "the circle is no larger than it must be"
        );
        // the points fill [-1, 1] x [0, 1]: the circle's radius is about half the diagonal
        assert!((r - 5f64.sqrt() / 2.0).abs() < 0.05, "{r}");
    }

    #[test]
    fn growth_covers_every_triangle_and_only_adds() {
        // a bumpy tube along x, and a cylinder too thin and too short for it
        let mut s = 9;
        let mut mesh = TriMesh::cuboid([0.3, 0.08, 0.08]);
        for v in &mut mesh.vertices {
            v.y *= 1.0 + 0.2 * lcg(&mut s);
        }
        let start: Primitive = (
            Iso::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2),
            ),
            GeometrySpec::Cylinder {
                radius: 0.03,
                length: 0.2,
            },
        );
        let mut prims = vec![start.clone()];
        assert!(excursion(&prims, &mesh) > 0.01);
        assert!(grow_to_cover(&mut prims, &mesh).unwrap());
        assert!(covers(&prims, &mesh, 0.0));
        assert_eq!(excursion(&prims, &mesh), 0.0);
        // what the start held, the grown one holds
        for _ in 0..1000 {
            let p = Point3::new(
                lcg(&mut s) * 0.2 - 0.1,
                lcg(&mut s) * 0.06 - 0.03,
                lcg(&mut s) * 0.06 - 0.03,
            );
            if outside(&start, &p) == 0.0 {
                assert_eq!(outside(&prims[0], &p), 0.0);
            }
        }
        // nothing more to grow
        assert!(!grow_to_cover(&mut prims, &mesh).unwrap());
    }

    #[test]
    fn fit_covers_an_l_shaped_mesh_more_tightly_than_one_box() {
        let mut arm = TriMesh::cuboid([0.4, 0.05, 0.05]);
        let mut post = TriMesh::cuboid([0.05, 0.05, 0.3]);
        for v in &mut post.vertices {
            v.x += 0.175;
            v.z += 0.175;
        }
        let base = arm.vertices.len() as u32;
        arm.vertices.extend(post.vertices);
        arm.triangles
            .extend(post.triangles.iter().map(|t| t.map(|i| i + base)));
        let prims = fit(&arm);
        assert!(covers(&prims, &arm, 0.0));
        let v: f64 = prims.iter().map(|p| volume(&p.1)).sum();
        let one_box = 0.4 * 0.05 * 0.35;
        assert!(
            prims.len() > 1 && v < 0.9 * one_box,
            "{} pieces, {v}",
            prims.len()
        );
    }
}
