//! A box or a cylinder against an axis-aligned box (the table, an unrotated box obstacle),
//! settled on the box's own three axes where they settle it.
//!
//! At a grasp the arm's links and the gripper's fingers often reach into the table: in the
//! labelling of `scenarios/bottle_352.ron` six in ten of the gripper screen's exact tests, and
//! nine in ten of the arm's tests against the scene, were contacts with the table. Parry finds a
//! contact of a box with a box by all fifteen separating axes and of a cylinder with a box by
//! GJK; here it takes the shape's extent along the box's axes and one support point:
//! - **apart** when, along one of the box's axes, the shape's extent stays clear of the box's by
//!   the margin (and [`PAD`]): that axis is a separating one, so no point of the shape comes
//!   closer;
//! - **touching** when the segment from the shape's centre to its deepest point along the axis
//!   it enters the box least by (its support point) runs through the box: the segment is part
//!   of the shape, and where a link or finger goes through the table, top and bottom, the
//!   deepest point alone lies beyond it;
//! - otherwise undecided, and parry decides as before.
//!
//! Both answers are exact for the shapes as parry places them (single-precision poses and
//! sizes, read here in double precision), and each is given only with [`PAD`] to spare, so the
//! verdicts are the ones parry and the stalled-GJK proof ([`super::separation`]) give.

use nalgebra::{Matrix3, Vector3};
use parry3d::math::Pose;
use parry3d::shape::SharedShape;

use super::GAP_SLACK;
use crate::math::from_parry;

/// What "apart" must clear beyond the margin, and how deep inside the box a point must lie for
/// "touching": the slack of every other proof of a gap here ([`GAP_SLACK`], 0.1 mm), so that
/// this test decides a pair only where parry's own answer, or the proof behind it, would be the
/// same, and far above the single precision of the poses (about 1e-7 m a metre out).
const PAD: f64 = GAP_SLACK;

/// The pose's rotation and translation in double precision.
fn rotation_translation(p: &Pose) -> (Matrix3<f64>, Vector3<f64>) {
    let iso = from_parry(p);
    (
        iso.rotation.to_rotation_matrix().into_inner(),
        iso.translation.vector,
    )
}

/// The world box of `s` at `p` if it is a cuboid whose pose does not rotate it.
fn axis_aligned(p: &Pose, s: &SharedShape) -> Option<(Vector3<f64>, Vector3<f64>)> {
    let c = s.as_cuboid()?;
    let q = p.rotation;
    if q.x != 0.0 || q.y != 0.0 || q.z != 0.0 {
        return None;
    }
    let h = c.half_extents;
    let h = Vector3::new(h.x as f64, h.y as f64, h.z as f64);
    let t = from_parry(p).translation.vector;
    Some((t - h, t + h))
}

/// A convex shape placed in the world, as this test reads it.
enum Solid {
    /// Centre, rotation (columns: the box's axes) and half extents.
    Cuboid(Vector3<f64>, Matrix3<f64>, Vector3<f64>),
    /// Centre, unit axis, half height and radius.
    Cylinder(Vector3<f64>, Vector3<f64>, f64, f64),
}

impl Solid {
    fn new(p: &Pose, s: &SharedShape) -> Option<Self> {
        if let Some(c) = s.as_cuboid() {
            let (r, t) = rotation_translation(p);
            let h = c.half_extents;
            return Some(Self::Cuboid(
                t,
                r,
                Vector3::new(h.x as f64, h.y as f64, h.z as f64),
            ));
        }
        let c = s.as_cylinder()?;
        let (r, t) = rotation_translation(p);
        Some(Self::Cylinder(
            t,
            r.column(1).into_owned(),
            c.half_height as f64,
            c.radius as f64,
        ))
    }

    fn centre(&self) -> Vector3<f64> {
        match self {
            Self::Cuboid(c, ..) | Self::Cylinder(c, ..) => *c,
        }
    }

    /// Half its extent along world axis `k`.
    fn half_extent(&self, k: usize) -> f64 {
        match self {
            Self::Cuboid(_, r, h) => (0..3).map(|i| r[(k, i)].abs() * h[i]).sum(),
            Self::Cylinder(_, a, hh, radius) => {
                hh * a[k].abs() + radius * (1.0 - a[k] * a[k]).max(0.0).sqrt()
            }
        }
    }

    /// Its farthest point along `d` (a unit world axis, signed).
    fn support(&self, d: &Vector3<f64>) -> Vector3<f64> {
        match self {
            Self::Cuboid(c, r, h) => {
                let mut p = *c;
                for i in 0..3 {
                    let axis = r.column(i);
                    p += axis * h[i] * axis.dot(d).signum();
                }
                p
            }
            Self::Cylinder(c, a, hh, radius) => {
                let along = a.dot(d);
                let across = d - a * along;
                let n = across.norm();
                let rim = if n > 1e-12 {
                    across * (radius / n)
                } else {
                    Vector3::zeros()
                };
                c + a * (hh * along.signum()) + rim
            }
        }
    }
}

/// Whether the shapes `s1` at `p1` and `s2` at `p2` are closer than `margin` (touching when
/// `margin` is 0), when one is an axis-aligned box and the other a box or a cylinder and the
/// box's axes settle it; `None` otherwise.
pub(super) fn touches(
    p1: &Pose,
    s1: &SharedShape,
    p2: &Pose,
    s2: &SharedShape,
    margin: f64,
) -> Option<bool> {
    let (b, (p, s)) = match (axis_aligned(p1, s1), axis_aligned(p2, s2)) {
        (Some(b), _) => (b, (p2, s2)),
        (None, Some(b)) => (b, (p1, s1)),
        (None, None) => return None,
    };
    let solid = Solid::new(p, s)?;
    let (lo, hi) = b;
    let c = solid.centre();
    // along each axis, how far the shape reaches into the box from the nearer side (negative:
    // the gap between them); the axis it reaches in least by is the one to look deeper along
    let mut least: Option<(f64, usize, f64)> = None;
    let mut settled = true;
    for k in 0..3 {
        let e = solid.half_extent(k);
        let (below, above) = (c[k] + e - lo[k], hi[k] - (c[k] - e));
        let reach = below.min(above);
        if reach < -(margin + PAD) {
            return Some(false);
        }
        if reach < margin + PAD {
            // grazing along this axis: its deepest point cannot be shown inside
            settled = false;
            continue;
        }
        let entry = if above <= below {
            (above, k, -1.0)
        } else {
            (below, k, 1.0)
        };
        if least.is_none_or(|l| entry.0 < l.0) {
            least = Some(entry);
        }
    }
    let (_, k, sign) = least.filter(|_| settled)?;
    // the segment from the centre to that point lies in the shape (it is convex); where it
    // runs through the box, they touch. The point alone would miss a link or finger that goes
    // through the table, top and bottom
    let deepest = solid.support(&Vector3::ith(k, sign));
    crosses(&c, &deepest, &(lo.add_scalar(PAD)), &(hi.add_scalar(-PAD))).then_some(true)
}

/// Whether the segment `a`..`b` has a point strictly inside the box `lo`..`hi` (slab by slab,
/// as Liang and Barsky clip a line).
fn crosses(a: &Vector3<f64>, b: &Vector3<f64>, lo: &Vector3<f64>, hi: &Vector3<f64>) -> bool {
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for i in 0..3 {
        let d = b[i] - a[i];
        if d == 0.0 {
            if a[i] <= lo[i] || a[i] >= hi[i] {
                return false;
            }
            continue;
        }
        let (u, v) = ((lo[i] - a[i]) / d, (hi[i] - a[i]) / d);
        t0 = t0.max(u.min(v));
        t1 = t1.min(u.max(v));
    }
    t0 < t1
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Distance from `p` to the box `lo`..`hi` (0 inside).
    fn to_box(p: &Vector3<f64>, lo: &Vector3<f64>, hi: &Vector3<f64>) -> f64 {
        (0..3)
            .map(|i| (lo[i] - p[i]).max(p[i] - hi[i]).max(0.0).powi(2))
            .sum::<f64>()
            .sqrt()
    }

    /// Points all over the surface of `s` at `p` (world frame), every 1 mm or so.
    fn surface(p: &Pose, s: &SharedShape) -> Vec<Vector3<f64>> {
        let (r, t) = rotation_translation(p);
        let local: Vec<Vector3<f64>> = if let Some(c) = s.as_cuboid() {
            let h = c.half_extents;
            let h = [h.x as f64, h.y as f64, h.z as f64];
            let n = |e: f64| ((2.0 * e / 1e-3).ceil() as usize).max(1);
            let mut v = Vec::new();
            for face in 0..6 {
                let (k, sign) = (face / 2, if face % 2 == 0 { -1.0 } else { 1.0 });
                let (i, j) = ((k + 1) % 3, (k + 2) % 3);
                for a in 0..=n(h[i]) {
                    for b in 0..=n(h[j]) {
                        let mut x = [0.0; 3];
                        x[k] = sign * h[k];
                        x[i] = -h[i] + 2.0 * h[i] * a as f64 / n(h[i]) as f64;
                        x[j] = -h[j] + 2.0 * h[j] * b as f64 / n(h[j]) as f64;
                        v.push(Vector3::from(x));
                    }
                }
            }
            v
        } else {
            let c = s.as_cylinder().unwrap();
            let (hh, rad) = (c.half_height as f64, c.radius as f64);
            let mut v = Vec::new();
            let around = ((std::f64::consts::TAU * rad / 1e-3).ceil() as usize).max(8);
            for a in 0..around {
                let (sn, cs) = (std::f64::consts::TAU * a as f64 / around as f64).sin_cos();
                for y in 0..=((2.0 * hh / 1e-3).ceil() as usize) {
                    let y = (-hh + 1e-3 * y as f64).min(hh);
                    v.push(Vector3::new(rad * cs, y, rad * sn));
                }
                for k in 0..=((rad / 1e-3).ceil() as usize) {
                    let rr = (1e-3 * k as f64).min(rad);
                    v.push(Vector3::new(rr * cs, hh, rr * sn));
                    v.push(Vector3::new(rr * cs, -hh, rr * sn));
                }
            }
            v
        };
        local.into_iter().map(|x| r * x + t).collect()
    }

    /// Random boxes and cylinders about the edge and the top of a table-like box, at random
    /// turns: every "apart" is apart by the margin at every surface point, every "touching" is
    /// parry's verdict too (its distance within its single precision of the margin), and the
    /// test settles most of them.
    #[test]
    fn its_answers_are_the_geometrys() {
        let table = SharedShape::cuboid(0.8, 0.6, 0.025);
        let table_pose = Pose::from_translation(parry3d::math::Vector::new(0.0, 0.3, -0.025));
        let (lo, hi) = axis_aligned(&table_pose, &table).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (mut settled, mut n) = (0, 0);
        for k in 0..600 {
            let shape = if k % 2 == 0 {
                SharedShape::cuboid(
                    rng.random_range(0.003..0.05),
                    rng.random_range(0.003..0.05),
                    rng.random_range(0.003..0.08),
                )
            } else {
                SharedShape::cylinder(rng.random_range(0.01..0.15), rng.random_range(0.02..0.06))
            };
            let xyz = [
                if k % 3 == 0 {
                    0.8 + rng.random_range(-0.1..0.1)
                } else {
                    rng.random_range(-0.7..0.7)
                },
                rng.random_range(-0.2..0.8),
                rng.random_range(-0.12..0.15),
            ];
            let rpy = [
                rng.random_range(-3.2..3.2),
                rng.random_range(-1.6..1.6),
                rng.random_range(-3.2..3.2),
            ];
            let p = crate::math::to_parry(&crate::math::iso_from_xyz_rpy(xyz, rpy));
            let margin = [0.0, 0.002, 0.01][k % 3];
            let parry_gap = parry3d::query::distance(&p, &*shape.0, &table_pose, &*table.0)
                .map_or(0.0, |d| d.distance as f64);
            n += 1;
            for (a, b) in [
                ((&p, &shape), (&table_pose, &table)),
                ((&table_pose, &table), (&p, &shape)),
            ] {
                match touches(a.0, a.1, b.0, b.1, margin) {
                    Some(false) => {
                        let nearest = surface(&p, &shape)
                            .iter()
                            .map(|x| to_box(x, &lo, &hi))
                            .fold(f64::INFINITY, f64::min);
                        assert!(nearest >= margin, "{k}: apart, yet a point {nearest} away");
                        assert!(parry_gap >= margin - 1e-5, "{k}: parry {parry_gap}");
                        settled += 1;
                    }
                    Some(true) => {
                        assert!(
                            parry_gap <= margin + 1e-5,
                            "{k}: touching, parry {parry_gap}"
                        );
                        settled += 1;
                    }
                    None => {}
                }
            }
        }
        // 1,082 of the 1,200 this seed asks
        assert!(
            6 * settled >= 5 * 2 * n,
            "settled {settled} of {} asked",
            2 * n
        );
    }

    #[test]
    fn other_shapes_are_left_to_parry() {
        let table = SharedShape::cuboid(0.8, 0.6, 0.025);
        let p = Pose::IDENTITY;
        let turned = crate::math::to_parry(&crate::math::iso_from_xyz_rpy(
            [0.0, 0.0, 0.5],
            [0.0, 0.0, 0.3],
        ));
        let ball = SharedShape::ball(0.1);
        // a rotated box is no axis-aligned one; a ball is neither a box nor a cylinder
        assert_eq!(touches(&turned, &table, &turned, &table, 0.0), None);
        assert_eq!(touches(&p, &table, &turned, &ball, 0.0), None);
        // a box on the table, apart by 1 cm, and sunk into it by 1 cm
        let cube = SharedShape::cuboid(0.02, 0.02, 0.02);
        let at = |z: f64| Pose::from_translation(parry3d::math::Vector::new(0.0, 0.0, z as f32));
        assert_eq!(touches(&p, &table, &at(0.055), &cube, 0.0), Some(false));
        assert_eq!(touches(&p, &table, &at(0.055), &cube, 0.02), None);
        assert_eq!(touches(&p, &table, &at(0.035), &cube, 0.0), Some(true));
    }

    #[test]
    fn a_link_through_the_table_touches_it() {
        // a 5 cm slab, and a 30 cm cylinder tilted through it: its centre is above the slab, its
        // lowest point below it, so neither is inside; the segment between them crosses it
        let table = SharedShape::cuboid(0.8, 0.6, 0.025);
        let table_pose = Pose::from_translation(parry3d::math::Vector::new(0.0, 0.3, -0.025));
        let link = SharedShape::cylinder(0.15, 0.03);
        let p = crate::math::to_parry(&crate::math::iso_from_xyz_rpy(
            [0.0, 0.3, 0.06],
            [1.2, 0.0, 0.0],
        ));
        assert_eq!(touches(&p, &link, &table_pose, &table, 0.0), Some(true));
        // and the same cylinder 30 cm up is apart
        let up = crate::math::to_parry(&crate::math::iso_from_xyz_rpy(
            [0.0, 0.3, 0.36],
            [1.2, 0.0, 0.0],
        ));
        assert_eq!(touches(&up, &link, &table_pose, &table, 0.0), Some(false));
    }
}
