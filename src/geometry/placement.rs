//! Stable resting placements of a rigid object on a flat, horizontal table (`z = 0`), with the
//! probability that a random drop ends in each: the quasi-static topple graph of trimesh's
//! `compute_stable_poses`.
//!
//! 1. The convex hull of the mesh (parry's, in `f32`; its vertices are mapped back to the mesh's
//!    `f64` vertices, so every later step runs in `f64`).
//! 2. Hull triangles are merged into facets: starting from the largest unassigned triangle, its
//!    neighbours join while their normal is within `merge_angle` of the seed's and their vertices
//!    lie on the seed's plane within `1e-6` of the hull's size; then facets that are not adjacent
//!    but pass the same test are merged too. (The plane test is the strong one: a finely
//!    tessellated sphere keeps one facet per hull triangle whatever `merge_angle` is.)
//! 3. Each facet's initial probability mass is the solid angle it subtends seen from the centre of
//!    mass (van Oosterom-Strackee, summed over its triangles) over the total (`4 pi` for a centre of
//!    mass inside the hull), so the masses sum to 1.
//! 4. A facet is stable when the COM, projected along its normal, lies strictly inside its polygon.
//!    An unstable facet topples about the point of its polygon nearest to the projection: over the
//!    boundary edge nearest to it (at a polygon corner, of the two edges meeting there, the one
//!    whose outward half-plane holds the projection farthest), onto the facet across that edge.
//!    Such a topple always lowers the COM (the projection is beyond the pivot edge), so with exact
//!    arithmetic the graph has no cycles; should rounding make one, the cycle's facet with the
//!    lowest COM height takes the cycle's mass and is reported as a placement (with its honest,
//!    non-positive margin, which `min_margin` filters out).
//! 5. Mass flows along the topple edges to the stable facets it reaches.
//!
//! Pose convention (see [`Placement::pose`]): the facet's outward normal is turned to world `-z`,
//! the yaw about `z` is fixed by turning the mesh's `x` axis (its `y` axis when `x` is within ~26
//! degrees of the facet normal) into the world `x-z` half-plane with positive `x`; the table plane
//! is the support plane of *all* mesh vertices in the normal's direction, so no vertex goes below
//! `z = 0`; the COM is put above the world origin.

use std::collections::HashMap;
use std::f64::consts::PI;

use nalgebra::{Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::mesh::TriMesh;
use crate::math::Iso;
use crate::validate::{FieldError, non_negative, within};

/// Options of [`stable_placements`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlacementOptions {
    /// Hull triangles whose normals are within this angle (radians, 0 to pi/2) and that lie on
    /// one plane are one facet (default `pi / 64`).
    pub merge_angle: f64,
    /// Placements whose margin (see [`Placement::margin`]) is below this are dropped (>= 0,
    /// default [`DEFAULT_MIN_MARGIN`], the tangent of 2 degrees).
    pub min_margin: f64,
    /// Placements less likely than this are dropped (0 to 1, default 0).
    pub min_probability: f64,
    /// Merge placements that are rolls of one another about a horizontal axis (the sides of a
    /// faceted cylinder lying down), see [`stable_placements`] (default false).
    pub merge_rolls: bool,
}

/// The default `min_margin`: `tan(2 degrees)`. A placement that a tilt of less than 2 degrees
/// topples is stable on paper only. Executed in physics, a mug put down on such a placement
/// (margins 0.017, 0.002 and 0.002 among its 24) tipped against a pad on release: 12 of 13
/// failed plans of a 200-task run began or ended on one. Without them, 97.8 % of 136 mug plans
/// put the mug down on its goal, against 84.3 % of 115 (`bench plan`, 1,000 and 400 tasks). The
/// bottle's placements all have margins of 0.065 or more.
pub const DEFAULT_MIN_MARGIN: f64 = 0.034_920_769_491_747_73;

impl Default for PlacementOptions {
    fn default() -> Self {
        Self {
            merge_angle: PI / 64.0,
            min_margin: DEFAULT_MIN_MARGIN,
            min_probability: 0.0,
            merge_rolls: false,
        }
    }
}

impl PlacementOptions {
    /// The ranges of the fields' doc comments.
    pub fn validate(&self) -> Result<(), FieldError> {
        within("merge_angle", self.merge_angle, 0.0, PI / 2.0)?;
        non_negative("min_margin", self.min_margin)?;
        within("min_probability", self.min_probability, 0.0, 1.0)
    }
}

/// One stable way for the object to rest on the table.
#[derive(Debug, Clone, Serialize)]
pub struct Placement {
    /// Maps the mesh frame into the world: the resting facet on the table plane `z = 0` (every
    /// vertex at `z >= 0`), the centre of mass directly above the world origin. Yaw: the mesh's `x`
    /// axis (its `y` axis when `x` is within ~26 degrees of the facet normal) projects onto world
    /// `+x`.
    pub pose: Iso,
    /// Probability of coming to rest here from a random orientation (quasi-static model).
    pub probability: f64,
    /// Distance from the COM's projection to the facet polygon's boundary (positive inside) divided
    /// by the COM height: the tangent of the tilt that would topple it.
    pub margin: f64,
    /// Outward normal of the resting facet, in the mesh frame.
    pub normal: Vector3<f64>,
    /// Height of the centre of mass above the table.
    pub com_height: f64,
    /// How many raw placements this one stands for (1 unless `merge_rolls` merged some).
    pub merged: usize,
}

/// A facet that a tilt tips onto a neighbour at most this far from it (radians) rolls rather
/// than topples, when that neighbour holds it or rests just like it (see [`stable_placements`]).
const ROLL_ON: f64 = 5.0 * PI / 180.0;
/// A roll family's member rests in its place when its margin beats the leader's by this share.
const CLEARLY_MORE_STABLE: f64 = 0.05;
/// Largest angle between the up vectors of two neighbours in one roll family.
const ROLL_STEP: f64 = 25.0 * PI / 180.0;
/// How far an up vector may be from the roll plane (the plane normal to the roll axis).
const ROLL_AXIS_TOL: f64 = 1.0 * PI / 180.0;
/// Members of a roll family have COM heights within this (metres).
const ROLL_HEIGHT_TOL: f64 = 1e-3;

/// The stable placements of `mesh` with its centre of mass at `com` (mesh frame), most probable
/// first. Empty when the hull is degenerate (flat mesh) or `com` is not strictly inside it.
///
/// Probabilities are computed over all facets before any filtering, so the unfiltered, unmerged
/// list sums to 1. With `merge_rolls`, placements are merged into roll families first, then
/// filtered by `min_margin` and `min_probability`.
///
/// Roll families (`merge_rolls`): taking placements in order of probability, each unmerged one
/// leads a family of unmerged placements whose COM heights are within 1 mm of its own and whose
/// up vectors (world `z` in the mesh frame, `-normal`) all lie within 1 degree of one plane through
/// the origin, i.e. are all perpendicular to one mesh axis, the roll axis, which is horizontal in
/// every member's pose. The family is the set of such placements reachable from the leader in
/// steps of at most 25 degrees between up vectors, so a faceted cylinder's sides (11.25 degrees
/// apart for 32 sides) form one family but a cube's four side faces (90 degrees apart, each resting
/// differently) do not. The axis is the one, among those through the leader's 8 nearest neighbours,
/// that gathers the largest family. The family keeps the pose, margin and normal of its most stable
/// member (largest margin; the leader unless another's is 5 % larger), sums the probabilities and counts its members in
/// `merged`.
///
/// `min_margin` spares a placement that a tilt only rolls onto a neighbouring facet within 5
/// degrees of its own which holds it (its margin is at least `min_margin`) or rests just like it
/// (margins within 5 %: the sides of a finely faceted cylinder): it rolls a little, it does not
/// topple.
pub fn stable_placements(
    mesh: &TriMesh,
    com: &Vector3<f64>,
    opts: &PlacementOptions,
) -> Vec<Placement> {
    let Some(hull) = Hull::of(mesh) else {
        return Vec::new();
    };
    let com = *com;
    if !hull.contains_strictly(&com) {
        return Vec::new();
    }
    let facets = hull.facets(opts.merge_angle);
    let nf = facets.len();

    // probability mass: the solid angle each facet subtends from the COM
    let mut mass: Vec<f64> = facets
        .iter()
        .map(|f| {
            f.tris
                .iter()
                .map(|&t| {
                    let [a, b, c] = hull.tris[t].map(|i| hull.pts[i] - com);
                    solid_angle(&a, &b, &c)
                })
                .sum()
        })
        .collect();
    let total: f64 = mass.iter().sum();
    if !(total.is_finite() && total > 0.0) {
        return Vec::new();
    }
    for m in &mut mass {
        *m /= total;
    }

    // stability and topple targets
    let support: Vec<Support> = facets.iter().map(|f| Support::of(f, &hull, &com)).collect();
    let height: Vec<f64> = facets
        .iter()
        .map(|f| f.offset - f.normal.dot(&com))
        .collect();
    let next: Vec<Option<usize>> = support.iter().map(|s| s.topple_to).collect();
    let sink = resolve_sinks(&next, &height);
    let mut prob = vec![0.0; nf];
    for f in 0..nf {
        prob[sink[f]] += mass[f];
    }

    let mut out: Vec<Placement> = (0..nf)
        .filter(|&f| sink[f] == f && !facets[f].degenerate)
        .map(|f| {
            let n = facets[f].normal;
            let (pose, com_height) = rest_pose(mesh, &n, &com);
            Placement {
                pose,
                probability: prob[f],
                margin: support[f].margin / com_height,
                normal: n,
                com_height,
                merged: 1,
            }
        })
        .collect();
    // a small margin is harmless where a tip only rolls the object onto a facet within ROLL_ON
    // of its own that either holds it (its margin is enough) or is just like it (the sides of a
    // finely faceted round body, where nothing drives the roll on)
    let tilt = |f: usize| support[f].margin / height[f];
    let rolls_on: Vec<Vector3<f64>> = (0..nf)
        .filter(|&f| {
            support[f].tips_to.is_some_and(|g| {
                let near = facets[f].normal.dot(&facets[g].normal) >= ROLL_ON.cos();
                let alike = (tilt(g) - tilt(f)).abs() <= CLEARLY_MORE_STABLE * tilt(f).abs();
                near && (tilt(g) >= opts.min_margin || alike)
            })
        })
        .map(|f| facets[f].normal)
        .collect();
    sort_by_probability(&mut out);
    if opts.merge_rolls {
        out = merge_rolls(out);
    }
    out.retain(|p| {
        (p.margin >= opts.min_margin || rolls_on.contains(&p.normal))
            && p.probability >= opts.min_probability
    });
    out
}

fn sort_by_probability(v: &mut [Placement]) {
    // stable sort: equal probabilities keep facet order (deterministic)
    v.sort_by(|a, b| b.probability.total_cmp(&a.probability));
}

/// Solid angle of triangle `(a, b, c)` seen from the origin (van Oosterom and Strackee), positive
/// when `a . (b x c) > 0` (an outward-wound face of a hull around the origin).
fn solid_angle(a: &Vector3<f64>, b: &Vector3<f64>, c: &Vector3<f64>) -> f64 {
    let (la, lb, lc) = (a.norm(), b.norm(), c.norm());
    let num = a.dot(&b.cross(c));
    let den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
    2.0 * num.atan2(den)
}

/// The convex hull in `f64`, with outward-oriented triangles.
struct Hull {
    pts: Vec<Vector3<f64>>,
    tris: Vec<[usize; 3]>,
    /// Unit outward normals (zero for degenerate triangles).
    normals: Vec<Vector3<f64>>,
    areas: Vec<f64>,
    /// Triangles sharing each undirected edge.
    edges: HashMap<(usize, usize), Vec<usize>>,
    /// Bounding-box diagonal.
    size: f64,
}

impl Hull {
    fn of(mesh: &TriMesh) -> Option<Self> {
        let pv = mesh.parry_vertices();
        let (hv, ht) = parry3d::transformation::try_convex_hull(&pv).ok()?;
        if ht.len() < 4 {
            return None;
        }
        // parry returns copies of its input points: map them back to the f64 vertices
        let key = |v: &parry3d::math::Vector| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
        let mut exact: HashMap<[u32; 3], usize> = HashMap::with_capacity(pv.len());
        for (i, v) in pv.iter().enumerate() {
            exact.entry(key(v)).or_insert(i);
        }
        let pts: Vec<Vector3<f64>> = hv
            .iter()
            .map(|v| match exact.get(&key(v)) {
                Some(&i) => mesh.vertices[i].coords,
                None => Vector3::new(v.x as f64, v.y as f64, v.z as f64),
            })
            .collect();
        let (lo, hi) = pts.iter().fold(
            (
                Vector3::repeat(f64::INFINITY),
                Vector3::repeat(f64::NEG_INFINITY),
            ),
            |(lo, hi), p| (lo.inf(p), hi.sup(p)),
        );
        let size = (hi - lo).norm();
        if !(size.is_finite() && size > 0.0) {
            return None;
        }
        let inside = pts.iter().sum::<Vector3<f64>>() / pts.len() as f64;
        let degenerate_area = 1e-14 * size * size;
        let mut tris = Vec::with_capacity(ht.len());
        let mut normals = Vec::with_capacity(ht.len());
        let mut areas = Vec::with_capacity(ht.len());
        let mut volume = 0.0;
        for t in &ht {
            let mut t = t.map(|i| i as usize);
            let [a, b, c] = t.map(|i| pts[i]);
            let mut cr = (b - a).cross(&(c - a));
            if cr.dot(&(a - inside)) < 0.0 {
                t.swap(1, 2);
                cr = -cr;
            }
            let area = 0.5 * cr.norm();
            volume += cr.dot(&(a - inside)) / 6.0;
            tris.push(t);
            areas.push(area);
            normals.push(if area > degenerate_area {
                cr / (2.0 * area)
            } else {
                Vector3::zeros()
            });
        }
        if volume.is_nan() || volume <= 1e-12 * size * size * size {
            return None;
        }
        let mut edges: HashMap<(usize, usize), Vec<usize>> = HashMap::with_capacity(3 * tris.len());
        for (k, t) in tris.iter().enumerate() {
            for j in 0..3 {
                let (u, v) = (t[j], t[(j + 1) % 3]);
                edges.entry((u.min(v), u.max(v))).or_default().push(k);
            }
        }
        Some(Self {
            pts,
            tris,
            normals,
            areas,
            edges,
            size,
        })
    }

    /// True when `p` is inside every (non-degenerate) face plane, by more than rounding.
    fn contains_strictly(&self, p: &Vector3<f64>) -> bool {
        let eps = 1e-12 * self.size;
        self.tris
            .iter()
            .zip(&self.normals)
            .all(|(t, n)| *n == Vector3::zeros() || n.dot(&(p - self.pts[t[0]])) < -eps)
    }

    fn neighbours(&self, t: usize) -> impl Iterator<Item = usize> + '_ {
        let tri = self.tris[t];
        (0..3).flat_map(move |j| {
            let (u, v) = (tri[j], tri[(j + 1) % 3]);
            self.edges[&(u.min(v), u.max(v))]
                .iter()
                .copied()
                .filter(move |&o| o != t)
        })
    }

    /// Groups the hull triangles into planar facets.
    fn facets(&self, merge_angle: f64) -> Vec<Facet> {
        let n = self.tris.len();
        let tol = 1e-6 * self.size;
        let cos_merge = merge_angle.cos();
        let on_plane = |t: usize, nrm: &Vector3<f64>, d: f64| {
            self.tris[t]
                .iter()
                .all(|&i| (nrm.dot(&self.pts[i]) - d).abs() <= tol)
        };
        let joins = |t: usize, nrm: &Vector3<f64>, d: f64| {
            let nt = &self.normals[t];
            (*nt == Vector3::zeros() || nt.dot(nrm) >= cos_merge) && on_plane(t, nrm, d)
        };

        // flood fill from the largest triangles
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| self.areas[b].total_cmp(&self.areas[a]));
        let mut label = vec![usize::MAX; n];
        let mut groups: Vec<Vec<usize>> = Vec::new();
        let mut stack = Vec::new();
        for &seed in &order {
            if label[seed] != usize::MAX || self.normals[seed] == Vector3::zeros() {
                continue;
            }
            let g = groups.len();
            let nrm = self.normals[seed];
            let d = nrm.dot(&self.pts[self.tris[seed][0]]);
            label[seed] = g;
            let mut members = vec![seed];
            stack.push(seed);
            while let Some(t) = stack.pop() {
                for o in self.neighbours(t) {
                    if label[o] == usize::MAX && joins(o, &nrm, d) {
                        label[o] = g;
                        members.push(o);
                        stack.push(o);
                    }
                }
            }
            groups.push(members);
        }
        // degenerate triangles no facet took: each its own (degenerate) group
        for (t, l) in label.iter_mut().enumerate() {
            if *l == usize::MAX {
                *l = groups.len();
                groups.push(vec![t]);
            }
        }

        // merge non-adjacent groups that pass the same test (sweep over sorted normal z)
        let group_normal = |g: &[usize]| -> Vector3<f64> {
            let s: Vector3<f64> = g.iter().map(|&t| self.normals[t] * self.areas[t]).sum();
            s.try_normalize(0.0).unwrap_or_else(Vector3::zeros)
        };
        let gn: Vec<Vector3<f64>> = groups.iter().map(|g| group_normal(g)).collect();
        let mut parent: Vec<usize> = (0..groups.len()).collect();
        fn find(p: &mut [usize], mut i: usize) -> usize {
            while p[i] != i {
                p[i] = p[p[i]];
                i = p[i];
            }
            i
        }
        let mut by_z: Vec<usize> = (0..groups.len())
            .filter(|&g| gn[g] != Vector3::zeros())
            .collect();
        by_z.sort_by(|&a, &b| gn[a].z.total_cmp(&gn[b].z).then(a.cmp(&b)));
        let window = 2.0 * (merge_angle / 2.0).sin() + 1e-12;
        for (k, &a) in by_z.iter().enumerate() {
            let d = gn[a].dot(&self.pts[self.tris[groups[a][0]][0]]);
            for &b in &by_z[k + 1..] {
                if gn[b].z - gn[a].z > window {
                    break;
                }
                if find(&mut parent, a) != find(&mut parent, b)
                    && gn[a].dot(&gn[b]) >= cos_merge
                    && groups[b].iter().all(|&t| on_plane(t, &gn[a], d))
                {
                    let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
                    parent[ra.max(rb)] = ra.min(rb);
                }
            }
        }
        let mut facet_of_root: HashMap<usize, usize> = HashMap::new();
        let mut tris_of: Vec<Vec<usize>> = Vec::new();
        for (g, members) in groups.iter().enumerate() {
            let r = find(&mut parent, g);
            let f = *facet_of_root.entry(r).or_insert_with(|| {
                tris_of.push(Vec::new());
                tris_of.len() - 1
            });
            tris_of[f].extend_from_slice(members);
        }
        let mut facet_of_tri = vec![0; n];
        for (f, ts) in tris_of.iter().enumerate() {
            for &t in ts {
                facet_of_tri[t] = f;
            }
        }

        tris_of
            .into_iter()
            .map(|ts| {
                let normal = group_normal(&ts);
                let degenerate = normal == Vector3::zeros();
                let mut verts: Vec<usize> = ts.iter().flat_map(|&t| self.tris[t]).collect();
                verts.sort_unstable();
                verts.dedup();
                let offset = verts
                    .iter()
                    .map(|&i| normal.dot(&self.pts[i]))
                    .fold(f64::NEG_INFINITY, f64::max);
                let centroid =
                    verts.iter().map(|&i| self.pts[i]).sum::<Vector3<f64>>() / verts.len() as f64;
                let me = facet_of_tri[ts[0]];
                let mut boundary = Vec::new();
                for &t in &ts {
                    let tri = self.tris[t];
                    for j in 0..3 {
                        let (u, v) = (tri[j], tri[(j + 1) % 3]);
                        let others = &self.edges[&(u.min(v), u.max(v))];
                        let across = others.iter().map(|&o| facet_of_tri[o]).find(|&f| f != me);
                        let inner = others.len() > 1 && across.is_none();
                        if !inner {
                            boundary.push(BoundaryEdge { a: u, b: v, across });
                        }
                    }
                }
                Facet {
                    tris: ts,
                    normal,
                    offset,
                    centroid,
                    boundary,
                    degenerate,
                }
            })
            .collect()
    }
}

struct BoundaryEdge {
    a: usize,
    b: usize,
    /// The facet on the other side (none only for an open hull).
    across: Option<usize>,
}

struct Facet {
    tris: Vec<usize>,
    /// Unit outward normal (zero when degenerate).
    normal: Vector3<f64>,
    /// Plane `normal . x = offset` (the largest over the facet's vertices).
    offset: f64,
    /// Mean of the facet's vertices: inside its (convex) polygon.
    centroid: Vector3<f64>,
    boundary: Vec<BoundaryEdge>,
    /// Zero-area facet (slivers no real facet took): it passes its mass on, never rests.
    degenerate: bool,
}

/// How a facet supports the COM.
struct Support {
    /// Signed distance from the projected COM to the polygon boundary, positive inside.
    margin: f64,
    /// For an unstable facet, where it topples (none when stable).
    topple_to: Option<usize>,
    /// The facet across the edge a tilt would tip it over first: for a stable facet the edge
    /// whose line is nearest the projected COM, for an unstable one `topple_to`.
    tips_to: Option<usize>,
}

impl Support {
    fn of(f: &Facet, hull: &Hull, com: &Vector3<f64>) -> Self {
        if f.degenerate {
            let across = f.boundary.iter().find_map(|e| e.across);
            return Self {
                margin: f64::NEG_INFINITY,
                topple_to: across,
                tips_to: across,
            };
        }
        let n = f.normal;
        let proj = |x: &Vector3<f64>| x - (n.dot(x) - f.offset) * n;
        let p = proj(com);
        let c = proj(&f.centroid);
        let len_tol = 1e-12 * hull.size;
        let mut max_s = f64::NEG_INFINITY;
        let mut binding = None;
        // (segment distance, line distance, across) of the edge nearest to p
        let mut nearest: Option<(f64, f64, Option<usize>)> = None;
        for e in &f.boundary {
            let (a, b) = (proj(&hull.pts[e.a]), proj(&hull.pts[e.b]));
            let d = b - a;
            let len = d.norm();
            if len <= len_tol {
                continue;
            }
            let mut out = d.cross(&n) / len;
            if out.dot(&(c - a)) > 0.0 {
                out = -out;
            }
            let s = out.dot(&(p - a));
            if s > max_s {
                max_s = s;
                binding = e.across;
            }
            let t = ((p - a).dot(&d) / (len * len)).clamp(0.0, 1.0);
            let dist = (p - (a + t * d)).norm();
            let better = match nearest {
                None => true,
                Some((bd, bs, _)) => dist < bd - len_tol || (dist <= bd + len_tol && s > bs),
            };
            if better {
                nearest = Some((dist, s, e.across));
            }
        }
        match nearest {
            None => {
                let across = f.boundary.iter().find_map(|e| e.across);
                Self {
                    margin: f64::NEG_INFINITY,
                    topple_to: across,
                    tips_to: across,
                }
            }
            Some(_) if max_s < 0.0 => Self {
                margin: -max_s,
                topple_to: None,
                tips_to: binding,
            },
            Some((dist, _, across)) => Self {
                margin: -dist,
                topple_to: across,
                tips_to: across,
            },
        }
    }
}

/// Follows topple edges to the facet each facet's mass ends on. A cycle (rounding only) ends on
/// its facet with the lowest COM height.
fn resolve_sinks(next: &[Option<usize>], height: &[f64]) -> Vec<usize> {
    let n = next.len();
    let mut sink = vec![usize::MAX; n];
    let mut on_path = vec![false; n];
    let mut path = Vec::new();
    for f in 0..n {
        let mut cur = f;
        let end = loop {
            if sink[cur] != usize::MAX {
                break sink[cur];
            }
            if on_path[cur] {
                let start = path.iter().position(|&x| x == cur).unwrap_or(0);
                let low = path[start..]
                    .iter()
                    .copied()
                    .min_by(|&a: &usize, &b: &usize| height[a].total_cmp(&height[b]))
                    .unwrap_or(cur);
                sink[low] = low;
                break low;
            }
            match next[cur] {
                None => {
                    sink[cur] = cur;
                    break cur;
                }
                Some(m) => {
                    on_path[cur] = true;
                    path.push(cur);
                    cur = m;
                }
            }
        };
        for &p in &path {
            sink[p] = end;
            on_path[p] = false;
        }
        path.clear();
    }
    sink
}

/// The pose resting the mesh on its face with outward normal `n` (see the module docs), and the
/// COM height it gives.
fn rest_pose(mesh: &TriMesh, n: &Vector3<f64>, com: &Vector3<f64>) -> (Iso, f64) {
    // world axes in the mesh frame
    let ez = -n;
    let u = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let ex = (u - u.dot(&ez) * ez).normalize();
    let ey = ez.cross(&ex);
    let m = Matrix3::from_rows(&[ex.transpose(), ey.transpose(), ez.transpose()]);
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m));
    // support plane of all vertices along n: world z = -n . v + d
    let d = mesh
        .vertices
        .iter()
        .map(|v| n.dot(&v.coords))
        .fold(f64::NEG_INFINITY, f64::max);
    let rc = rot * com;
    let pose = Iso::from_parts(Translation3::new(-rc.x, -rc.y, d), rot);
    (pose, d - n.dot(com))
}

/// Merges roll families (see [`stable_placements`]); `v` is sorted by probability.
fn merge_rolls(v: Vec<Placement>) -> Vec<Placement> {
    let n = v.len();
    let up: Vec<Vector3<f64>> = v.iter().map(|p| -p.normal).collect();
    let cos_step = ROLL_STEP.cos();
    let sin_axis = ROLL_AXIS_TOL.sin();
    let mut taken = vec![false; n];
    let mut out = Vec::new();
    for i in 0..n {
        if taken[i] {
            continue;
        }
        taken[i] = true;
        let same_height: Vec<usize> = (0..n)
            .filter(|&j| !taken[j] && (v[j].com_height - v[i].com_height).abs() <= ROLL_HEIGHT_TOL)
            .collect();
        // candidate axes through the nearest neighbours
        let mut near: Vec<(f64, usize)> = same_height
            .iter()
            .map(|&j| (up[i].dot(&up[j]), j))
            .filter(|&(c, _)| c >= cos_step && c < 1.0 - 1e-12)
            .collect();
        near.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        let mut best: Vec<usize> = Vec::new();
        let mut tried: Vec<Vector3<f64>> = Vec::new();
        for &(_, j) in near.iter().take(8) {
            let Some(k) = up[i].cross(&up[j]).try_normalize(1e-12) else {
                continue;
            };
            if tried.iter().any(|t| t.dot(&k).abs() >= ROLL_AXIS_TOL.cos()) {
                continue;
            }
            tried.push(k);
            let band: Vec<usize> = same_height
                .iter()
                .copied()
                .filter(|&m| up[m].dot(&k).abs() <= sin_axis)
                .collect();
            // reachable from the leader in steps of at most ROLL_STEP
            let mut inside = vec![false; band.len()];
            let mut family = Vec::new();
            let mut frontier = vec![i];
            while let Some(a) = frontier.pop() {
                for (bi, &b) in band.iter().enumerate() {
                    if !inside[bi] && up[a].dot(&up[b]) >= cos_step {
                        inside[bi] = true;
                        family.push(b);
                        frontier.push(b);
                    }
                }
            }
            if family.len() > best.len() {
                best = family;
            }
        }
        // the family rests as its most stable member; the leader unless one is clearly more
        // stable (a mesh's rounded vertices make a regular prism's sides differ by 1e-7)
        let rep = best.iter().copied().fold(i, |r, j| {
            if v[j].margin > v[r].margin + CLEARLY_MORE_STABLE * v[r].margin.abs().max(1e-3) {
                j
            } else {
                r
            }
        });
        let mut p = v[rep].clone();
        p.probability = v[i].probability;
        p.merged = v[i].merged;
        for &j in &best {
            taken[j] = true;
            p.probability += v[j].probability;
            p.merged += v[j].merged;
        }
        out.push(p);
    }
    sort_by_probability(&mut out);
    out
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use nalgebra::Point3;

    /// An axis-aligned box with one corner at the origin.
    pub(crate) fn cuboid(sx: f64, sy: f64, sz: f64) -> TriMesh {
        TriMesh::cuboid([sx, sy, sz])
    }

    /// A closed solid of revolution about `z`: `profile` is `(radius, z)` from the bottom centre
    /// to the top centre (first and last radius 0), revolved in `segments` steps.
    pub(crate) fn revolve(profile: &[(f64, f64)], segments: usize) -> TriMesh {
        let mut vertices = vec![Point3::new(0.0, 0.0, profile[0].1)];
        let rings = &profile[1..profile.len() - 1];
        for &(r, z) in rings {
            for s in 0..segments {
                let a = std::f64::consts::TAU * s as f64 / segments as f64;
                vertices.push(Point3::new(r * a.cos(), r * a.sin(), z));
            }
        }
        let top = vertices.len() as u32;
        vertices.push(Point3::new(0.0, 0.0, profile[profile.len() - 1].1));
        let ring = |k: usize, s: usize| (1 + k * segments + s % segments) as u32;
        let mut triangles = Vec::new();
        for s in 0..segments {
            triangles.push([0, ring(0, s + 1), ring(0, s)]);
            for k in 0..rings.len() - 1 {
                let (a, b, c, d) = (
                    ring(k, s),
                    ring(k, s + 1),
                    ring(k + 1, s),
                    ring(k + 1, s + 1),
                );
                triangles.push([a, b, d]);
                triangles.push([a, d, c]);
            }
            let k = rings.len() - 1;
            triangles.push([ring(k, s), ring(k, s + 1), top]);
        }
        TriMesh {
            vertices,
            triangles,
        }
    }

    /// A `sides`-gon prism along `x` (a cylinder lying on its side in the mesh frame).
    pub(crate) fn cylinder_x(radius: f64, length: f64, sides: usize) -> TriMesh {
        let mut m = revolve(
            &[(0.0, 0.0), (radius, 0.0), (radius, length), (0.0, length)],
            sides,
        );
        // turn the z axis into x: (x, y, z) -> (z, x, y) keeps the orientation
        for v in &mut m.vertices {
            *v = Point3::new(v.z, v.x, v.y);
        }
        m
    }

    fn com_of(m: &TriMesh) -> Vector3<f64> {
        crate::geometry::MassProperties::of(m, 1000.0).unwrap().com
    }

    fn all(m: &TriMesh) -> Vec<Placement> {
        stable_placements(m, &com_of(m), &PlacementOptions::default())
    }

    fn check_poses(m: &TriMesh, ps: &[Placement]) {
        let com = com_of(m);
        for p in ps {
            let zs: Vec<f64> = m.vertices.iter().map(|v| (p.pose * v).z).collect();
            let lo = zs.iter().copied().fold(f64::INFINITY, f64::min);
            assert!(lo.abs() <= 1e-9, "lowest vertex at {lo}");
            let c = p.pose * Point3::from(com);
            assert!(c.x.abs() <= 1e-9 && c.y.abs() <= 1e-9, "com at {c}");
            assert!((c.z - p.com_height).abs() <= 1e-9);
            let down = p.pose.rotation * p.normal;
            assert!((down + Vector3::z()).norm() <= 1e-9, "{down}");
            assert!(p.margin > 0.0);
        }
    }

    #[test]
    fn unit_cube_has_six_equal_placements() {
        let m = cuboid(1.0, 1.0, 1.0);
        let ps = all(&m);
        assert_eq!(ps.len(), 6);
        for p in &ps {
            assert!(
                (p.probability - 1.0 / 6.0).abs() < 1e-6,
                "{}",
                p.probability
            );
            assert!((p.margin - 1.0).abs() < 1e-9, "{}", p.margin);
            assert!((p.com_height - 0.5).abs() < 1e-12);
            assert_eq!(p.merged, 1);
        }
        check_poses(&m, &ps);
        // merge_rolls leaves a cube alone: its faces are 90 degrees apart
        let opts = PlacementOptions {
            merge_rolls: true,
            ..Default::default()
        };
        assert_eq!(stable_placements(&m, &com_of(&m), &opts).len(), 6);
    }

    #[test]
    fn box_rests_most_likely_on_its_largest_faces() {
        let m = cuboid(1.0, 2.0, 3.0);
        let ps = all(&m);
        assert_eq!(ps.len(), 6);
        let sum: f64 = ps.iter().map(|p| p.probability).sum();
        assert!((sum - 1.0).abs() < 1e-9, "{sum}");
        // the 2 x 3 faces have normals along x
        for p in &ps[..2] {
            assert!(p.normal.x.abs() > 1.0 - 1e-12, "{:?}", p.normal);
            assert!((p.com_height - 0.5).abs() < 1e-12);
        }
        assert!(ps[1].probability > ps[2].probability + 0.01);
        // then the 1 x 3 faces, then the 1 x 2 ones
        assert!(ps[2].normal.y.abs() > 1.0 - 1e-12 && ps[4].normal.z.abs() > 1.0 - 1e-12);
        check_poses(&m, &ps);
    }

    #[test]
    fn lying_cylinder_rolls_merge_into_one() {
        let m = cylinder_x(0.04, 0.2, 32);
        let com = com_of(&m);
        let ps = all(&m);
        assert_eq!(ps.len(), 34);
        let sum: f64 = ps.iter().map(|p| p.probability).sum();
        assert!((sum - 1.0).abs() < 1e-9, "{sum}");
        check_poses(&m, &ps);
        let caps: Vec<&Placement> = ps.iter().filter(|p| p.normal.x.abs() > 0.999).collect();
        assert_eq!(caps.len(), 2);
        let side_sum: f64 = ps
            .iter()
            .filter(|p| p.normal.x.abs() < 1e-9)
            .map(|p| p.probability)
            .sum();
        // each cap subtends 2 pi (1 - cos theta), tan theta = r / (h / 2) (slightly less for the 32-gon)
        let cap = 0.5 * (1.0 - 0.1 / (0.1f64.powi(2) + 0.04f64.powi(2)).sqrt());
        assert!(
            (caps[0].probability - cap).abs() < 0.003,
            "{} vs {cap}",
            caps[0].probability
        );

        let opts = PlacementOptions {
            merge_rolls: true,
            ..Default::default()
        };
        let merged = stable_placements(&m, &com, &opts);
        assert_eq!(merged.len(), 3, "{merged:#?}");
        assert_eq!(merged[0].merged, 32);
        assert!((merged[0].probability - side_sum).abs() < 1e-12);
        assert!(merged[0].normal.x.abs() < 1e-9);
        assert!(
            merged[1..]
                .iter()
                .all(|p| p.merged == 1 && p.normal.x.abs() > 0.999)
        );
        let sum: f64 = merged.iter().map(|p| p.probability).sum();
        assert!((sum - 1.0).abs() < 1e-9);
        check_poses(&m, &merged);

        // filtering comes after merging: the sides survive a threshold no single side passes
        let opts = PlacementOptions {
            merge_rolls: true,
            min_probability: 0.05,
            ..Default::default()
        };
        assert_eq!(stable_placements(&m, &com, &opts).len(), 1);
    }

    #[test]
    fn unstable_facets_topple_onto_stable_ones() {
        // a bottle: the shoulder facets are unstable and topple onto the sides
        let m = bottle(48);
        let com = com_of(&m);
        let ps = stable_placements(&m, &com, &PlacementOptions::default());
        let sum: f64 = ps.iter().map(|p| p.probability).sum();
        assert!((sum - 1.0).abs() < 1e-9, "{sum}");
        check_poses(&m, &ps);
        // the base, the 48 body sides and the small top (the COM is on the axis, so the bottle can
        // stand on its cap, with a small margin); the shoulder is unstable
        assert_eq!(ps.len(), 50);
        let base = ps.iter().find(|p| p.normal.z < -0.999).unwrap();
        let top = ps.iter().find(|p| p.normal.z > 0.999).unwrap();
        let sides: Vec<&Placement> = ps.iter().filter(|p| p.normal.z.abs() < 1e-9).collect();
        assert_eq!(sides.len(), 48);
        // the base and the top receive nothing: each keeps its own solid angle, 2 pi (1 - cos t)
        let own = |r: f64, h: f64| 0.5 * (1.0 - h / (r * r + h * h).sqrt());
        assert!((base.probability - own(0.035, base.com_height)).abs() < 2e-3);
        assert!((top.probability - own(0.012, top.com_height)).abs() < 2e-4);
        // the body band alone subtends about 0.87 of the sphere; the shoulder's mass adds to it
        let side_sum: f64 = sides.iter().map(|p| p.probability).sum();
        assert!(side_sum > 0.95, "{side_sum}");
        assert!(base.margin > 0.3 && top.margin < 0.1 && sides[0].margin < 0.1);
        // filters
        let opts = PlacementOptions {
            min_margin: 0.2,
            ..Default::default()
        };
        let strict = stable_placements(&m, &com, &opts);
        assert_eq!(strict.len(), 1);
        assert!(strict[0].normal.z < -0.999);
    }

    /// A bottle-like solid of revolution, ~`segments * 2 * 27` triangles.
    pub(crate) fn bottle(segments: usize) -> TriMesh {
        let mut profile = vec![(0.0, 0.0)];
        // body
        for k in 0..=10 {
            profile.push((0.035, 0.14 * k as f64 / 10.0));
        }
        // shoulder: a quarter ellipse from r 0.035 to 0.012
        for k in 1..=10 {
            let a = std::f64::consts::FRAC_PI_2 * k as f64 / 10.0;
            profile.push((0.012 + 0.023 * a.cos(), 0.14 + 0.05 * a.sin()));
        }
        // neck
        for k in 1..=5 {
            profile.push((0.012, 0.19 + 0.05 * k as f64 / 5.0));
        }
        profile.push((0.0, 0.24));
        revolve(&profile, segments)
    }

    #[test]
    fn fine_sphere_is_consistent() {
        // a UV sphere of ~9,000 triangles: most facets are stable, all with the same COM height
        // to within 1 mm, which is the worst case for merge_rolls
        let profile: Vec<(f64, f64)> = (0..=48)
            .map(|k| {
                let a = PI * k as f64 / 48.0;
                (0.05 * a.sin(), -0.05 * a.cos())
            })
            .collect();
        let m = revolve(&profile, 96);
        let com = com_of(&m);
        let t = std::time::Instant::now();
        let ps = all(&m);
        let t_plain = t.elapsed();
        let sum: f64 = ps.iter().map(|p| p.probability).sum();
        assert!((sum - 1.0).abs() < 1e-9, "{sum}");
        assert!(ps.len() > 2000, "{}", ps.len());
        check_poses(&m, &ps);
        let opts = PlacementOptions {
            merge_rolls: true,
            ..Default::default()
        };
        let t = std::time::Instant::now();
        let merged = stable_placements(&m, &com, &opts);
        let t_merged = t.elapsed();
        let sum: f64 = merged.iter().map(|p| p.probability).sum();
        assert!((sum - 1.0).abs() < 1e-9, "{sum}");
        assert_eq!(merged.iter().map(|p| p.merged).sum::<usize>(), ps.len());
        eprintln!(
            "sphere: {} triangles, {} placements in {t_plain:?}; merge_rolls: {} in {t_merged:?}",
            m.triangles.len(),
            ps.len(),
            merged.len()
        );
    }

    #[test]
    fn degenerate_inputs_give_nothing() {
        let flat = TriMesh {
            vertices: vec![
                Point3::new(0.0, 0.0, 0.0),
                Point3::new(1.0, 0.0, 0.0),
                Point3::new(0.0, 1.0, 0.0),
                Point3::new(1.0, 1.0, 0.0),
            ],
            triangles: vec![[0, 1, 2], [1, 3, 2]],
        };
        let c = Vector3::new(0.5, 0.5, 0.0);
        assert!(stable_placements(&flat, &c, &PlacementOptions::default()).is_empty());
        let m = cuboid(1.0, 1.0, 1.0);
        let outside = Vector3::new(2.0, 0.5, 0.5);
        assert!(stable_placements(&m, &outside, &PlacementOptions::default()).is_empty());
    }

    #[test]
    fn options_defaults_and_unknown_fields() {
        let o: PlacementOptions = serde_json::from_str("{\"merge_rolls\": true}").unwrap();
        assert_eq!(
            o,
            PlacementOptions {
                merge_rolls: true,
                ..Default::default()
            }
        );
        assert!(serde_json::from_str::<PlacementOptions>("{\"merge_angel\": 0.1}").is_err());
    }

    #[test]
    fn cycles_end_on_their_lowest_facet() {
        let next = [Some(1), Some(2), Some(0), Some(0), None];
        let height = [3.0, 1.0, 2.0, 5.0, 1.0];
        assert_eq!(resolve_sinks(&next, &height), vec![1, 1, 1, 1, 4]);
    }
}
