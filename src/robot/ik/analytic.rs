//! Closed-form IK for UR-family arms: six revolute joints, axis 1 perpendicular to and meeting
//! axis 2, axes 2-4 parallel, axis 5 perpendicular to 4 and 6 (the UR3/5/10, Nova2, ...).
//!
//! The chain's joint axes at zero configuration are turned into Denavit-Hartenberg parameters
//! with twists near alpha = [+90, 0, 0, +90, -90, 0] degrees, choosing frame directions so that any
//! URDF whose geometry has this shape fits, whatever its joint zeros and axis signs. The closed form
//! then gives up to 8 solutions (shoulder, wrist and elbow branches).
//!
//! The twists of the three perpendicular pairs (axes 1-2, 4-5, 5-6) are taken as the file has
//! them, not rounded to right angles: files that round angles (Dobot writes 1.5708 for pi/2)
//! tilt those axes by a few micro-radians, and the closed form below holds for any twist there
//! (only the parallel axes 2-4 and the three meeting pairs shape it). So the Nova2 is solved
//! exactly, to rounding. A chain that departs from the shape itself (axes 2-4 not quite
//! parallel, pairs that nearly meet) leaves the model and the chain apart; then each solution is
//! polished by Newton steps on the real chain.

use std::f64::consts::{PI, TAU};

use nalgebra::{Translation3, UnitQuaternion, Vector3};

use super::Solutions;
use super::numeric::{dls_step, pose_residual, tip_with_frames};
use crate::math::Iso;
use crate::robot::{Chain, JointKind};

/// Angle tolerance (radians) for "parallel" and "perpendicular".
const ANGLE_TOL: f64 = 1e-4;
/// Distance tolerance (metres) for "the axes meet".
const DIST_TOL: f64 = 1e-4;
/// The default accuracy of returned solutions (metres, radians).
const EXACT: f64 = 1e-10;

/// Why a chain is not UR-family.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UrMismatch {
    /// The chain does not have 6 movable joints; holds its count.
    #[error("the chain has {0} movable joints, not 6")]
    Dof(usize),
    /// This joint (1-based) is prismatic, not revolute.
    #[error("joint {0} is not revolute")]
    NotRevolute(usize),
    /// These two joint axes (1-based) should be perpendicular and are not.
    #[error("axes {0} and {1} are not perpendicular")]
    NotPerpendicular(usize, usize),
    /// These two joint axes (1-based) should be parallel and are not.
    #[error("axes {0} and {1} are not parallel")]
    NotParallel(usize, usize),
    /// These two joint axes (1-based) should meet but pass this far apart, in metres.
    #[error("axes {0} and {1} do not meet (offset {2:.4} m)")]
    Offset(usize, usize, f64),
    /// These two parallel axes (1-based) coincide, leaving no elbow link between them.
    #[error("axes {0} and {1} coincide, so the arm has no elbow")]
    NoElbow(usize, usize),
    /// The closed form's FK differs from the chain's: worst position error plus 0.1 m/rad times the
    /// worst rotation error, metres.
    #[error("the closed form disagrees with the chain by {0:.3e} m")]
    Disagrees(f64),
}

/// DH parameters of a UR-family chain, derived from its URDF geometry.
#[derive(Debug, Clone, PartialEq)]
pub struct UrGeometry {
    /// DH frame 0 in the chain's base frame.
    base: Iso,
    /// Tip link in DH frame 6.
    tool: Iso,
    d1: f64,
    a2: f64,
    a3: f64,
    d4: f64,
    d5: f64,
    d6: f64,
    /// DH twists, radians: near +90 (axes 1-2), 0, 0, +90 (4-5), -90 (5-6), 0 degrees.
    alpha: [f64; 6],
    /// (sin, cos) of the three twists near right angles: alpha 1, 4 and 5.
    twist: [(f64, f64); 3],
    /// Inverses of `base` and `tool`.
    base_inv: Iso,
    tool_inv: Iso,
    /// theta_i = sign_i * q_i + offset_i.
    sign: [f64; 6],
    offset: [f64; 6],
    /// Largest position (m) and orientation (rad) difference between the model and the chain
    /// over a spread of configurations: the error of an unpolished solution (rounding alone for a
    /// chain of this shape).
    mismatch: (f64, f64),
    /// The mismatch exceeds the tolerance: polish every solution.
    polish: bool,
}

/// Rz(theta) Tz(d) Tx(a) Rx(alpha).
#[inline]
fn dh(theta: f64, d: f64, a: f64, alpha: f64) -> Iso {
    // one sine and cosine of the half angle serve both the rotation and the translation; the
    // product Rz(theta) Rx(alpha) is written out
    let (sz, cz) = (theta / 2.0).sin_cos();
    let (sx, cx) = (alpha / 2.0).sin_cos();
    let (c, s) = (cz * cz - sz * sz, 2.0 * sz * cz);
    Iso::from_parts(
        Translation3::new(a * c, a * s, d),
        UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(
            cz * cx,
            cz * sx,
            sz * sx,
            sz * cx,
        )),
    )
}

/// Closest points of lines `a + t u` and `b + s v` (unit directions, not parallel): (t, s).
fn closest(a: &Vector3<f64>, u: &Vector3<f64>, b: &Vector3<f64>, v: &Vector3<f64>) -> (f64, f64) {
    let w = a - b;
    let (k, d, e) = (u.dot(v), u.dot(&w), v.dot(&w));
    let den = 1.0 - k * k;
    ((k * e - d) / den, (e - k * d) / den)
}

/// Signed angle from `a` to `b` about `axis`.
fn angle_about(a: &Vector3<f64>, b: &Vector3<f64>, axis: &Vector3<f64>) -> f64 {
    a.cross(b).dot(axis).atan2(a.dot(b))
}

/// A DH frame under construction: origin and axes in the chain's base frame.
#[derive(Clone, Copy)]
struct Frame {
    o: Vector3<f64>,
    x: Vector3<f64>,
    z: Vector3<f64>,
}

impl Frame {
    fn iso(&self) -> Iso {
        let y = self.z.cross(&self.x);
        Iso::from_parts(
            self.o.into(),
            crate::math::rotation_from_columns(&self.x, &y, &self.z),
        )
    }
}

impl UrGeometry {
    /// Derives the DH parameters from the chain, or says why the chain is not UR-family.
    pub fn from_chain(chain: &Chain) -> Result<Self, UrMismatch> {
        if chain.dof() != 6 {
            return Err(UrMismatch::Dof(chain.dof()));
        }
        if let Some(i) = chain
            .joints
            .iter()
            .position(|j| j.kind == JointKind::Prismatic)
        {
            return Err(UrMismatch::NotRevolute(i + 1));
        }
        let mut frames = [Iso::identity(); 6];
        chain.joint_frames_into(&[0.0; 6], &mut frames);
        let o: Vec<Vector3<f64>> = frames.iter().map(|f| f.translation.vector).collect();
        let w: Vec<Vector3<f64>> = frames
            .iter()
            .zip(&chain.joints)
            .map(|(f, j)| f.rotation * j.axis.into_inner())
            .collect();
        let tip0 = chain.tip_pose(&[0.0; 6]);

        let perpendicular = |i: usize, j: usize| {
            if w[i].dot(&w[j]).abs() > ANGLE_TOL {
                Err(UrMismatch::NotPerpendicular(i + 1, j + 1))
            } else {
                Ok(())
            }
        };
        let parallel = |i: usize, j: usize| {
            if w[i].cross(&w[j]).norm() > ANGLE_TOL {
                Err(UrMismatch::NotParallel(i + 1, j + 1))
            } else {
                Ok(())
            }
        };
        perpendicular(0, 1)?;
        parallel(1, 2)?;
        parallel(2, 3)?;
        perpendicular(3, 4)?;
        perpendicular(4, 5)?;

        let mut sign = [1.0; 6];
        let mut offset = [0.0; 6];
        // frame 0 on axis 1, level with the base origin
        let z0 = w[0];
        let o0 = o[0] - o[0].dot(&z0) * z0;
        // frame 1: common normal of axes 1 and 2, alpha +90
        let x1 = z0.cross(&w[1]).normalize();
        let (t, s) = closest(&o0, &z0, &o[1], &w[1]);
        let foot0 = o0 + t * z0;
        let f1 = Frame {
            o: o[1] + s * w[1],
            x: x1,
            z: w[1],
        };
        let mut alpha = [0.0; 6];
        alpha[0] = angle_about(&z0, &w[1], &x1);
        let a1 = (f1.o - foot0).dot(&x1);
        if a1.abs() > DIST_TOL {
            return Err(UrMismatch::Offset(1, 2, a1));
        }
        let d1 = t;
        let f0 = Frame {
            o: o0,
            x: x1,
            z: z0,
        };
        // frames 2 and 3: parallel axes, common normals through the previous origin (d = 0)
        let mut prev = f1;
        let mut a = [0.0; 2];
        for (k, axis) in [2usize, 3].into_iter().enumerate() {
            let sgn = w[axis].dot(&prev.z).signum();
            sign[axis] = sgn;
            let z = w[axis] * sgn;
            let foot = o[axis] + (prev.o - o[axis]).dot(&z) * z;
            let n = foot - prev.o;
            let len = n.norm();
            if len < DIST_TOL {
                return Err(UrMismatch::NoElbow(axis, axis + 1));
            }
            let x = n / len;
            offset[axis - 1] = angle_about(&prev.x, &x, &prev.z);
            a[k] = len;
            prev = Frame { o: foot, x, z };
        }
        let f3 = prev;
        // frame 4: axes 4 and 5 meet, alpha +90
        let x4 = f3.z.cross(&w[4]).normalize();
        let (t4, s4) = closest(&f3.o, &f3.z, &o[4], &w[4]);
        let f4 = Frame {
            o: o[4] + s4 * w[4],
            x: x4,
            z: w[4],
        };
        let a4 = (f4.o - (f3.o + t4 * f3.z)).dot(&x4);
        if a4.abs() > DIST_TOL {
            return Err(UrMismatch::Offset(4, 5, a4));
        }
        offset[3] = angle_about(&f3.x, &x4, &f3.z);
        alpha[3] = angle_about(&f3.z, &w[4], &x4);
        // frame 5: axes 5 and 6 meet, alpha -90
        let x5 = -f4.z.cross(&w[5]).normalize();
        let (t5, s5) = closest(&f4.o, &f4.z, &o[5], &w[5]);
        let f5 = Frame {
            o: o[5] + s5 * w[5],
            x: x5,
            z: w[5],
        };
        let a5 = (f5.o - (f4.o + t5 * f4.z)).dot(&x5);
        if a5.abs() > DIST_TOL {
            return Err(UrMismatch::Offset(5, 6, a5));
        }
        offset[4] = angle_about(&f4.x, &x5, &f4.z);
        alpha[4] = angle_about(&f4.z, &w[5], &x5);
        // frame 6: on axis 6 level with the tip origin
        let d6 = (tip0.translation.vector - f5.o).dot(&f5.z);
        let f6 = Frame {
            o: f5.o + d6 * f5.z,
            x: x5,
            z: f5.z,
        };
        let (base, tool) = (f0.iso(), f6.iso().inverse() * tip0);
        let mut g = UrGeometry {
            base,
            tool,
            base_inv: base.inverse(),
            tool_inv: tool.inverse(),
            d1,
            a2: a[0],
            a3: a[1],
            d4: t4,
            d5: t5,
            d6,
            alpha,
            twist: [alpha[0].sin_cos(), alpha[3].sin_cos(), alpha[4].sin_cos()],
            sign,
            offset,
            mismatch: (0.0, 0.0),
            polish: false,
        };
        // how far the model is from the chain, over a fixed spread of configurations; the
        // difference is smooth in q (it comes from a geometry slightly off the shape), so twice
        // the worst sample bounds it
        let (mut wp, mut wr): (f64, f64) = (0.0, 0.0);
        for k in 0..64 {
            let q: Vec<f64> = (0..6)
                .map(|i| ((k * 7 + i * 13) % 23) as f64 * 0.27 - 3.0)
                .collect();
            let (dp, dr) = crate::math::pose_error(&g.fk(&q), &chain.tip_pose(&q));
            wp = wp.max(dp);
            wr = wr.max(dr);
        }
        if wp + 0.1 * wr > 1e-3 {
            return Err(UrMismatch::Disagrees(wp + 0.1 * wr));
        }
        g.mismatch = (2.0 * wp, 2.0 * wr);
        g.set_tolerance(EXACT, EXACT);
        Ok(g)
    }

    /// Tip pose of the DH model at joint values `q`.
    pub fn fk(&self, q: &[f64]) -> Iso {
        let th: Vec<f64> = (0..6)
            .map(|i| self.sign[i] * q[i] + self.offset[i])
            .collect();
        let d = [self.d1, 0.0, 0.0, self.d4, self.d5, self.d6];
        let a = [0.0, self.a2, self.a3, 0.0, 0.0, 0.0];
        let mut t = self.base;
        for i in 0..6 {
            t *= dh(th[i], d[i], a[i], self.alpha[i]);
        }
        t * self.tool
    }

    /// Accept closed-form solutions whose pose error is within these (metres, radians) without a
    /// polish. With the default (1e-10), every solution of a URDF with rounded angles is polished
    /// to the real chain; a looser tolerance (say the numeric solver's 1e-5 m, 1e-4 rad, far below
    /// any arm's repeatability) skips the polish when the rounding error is below it.
    pub fn set_tolerance(&mut self, position: f64, orientation: f64) {
        self.polish = self.mismatch.0 > position || self.mismatch.1 > orientation;
    }

    /// The bound on an unpolished solution's error: (metres, radians).
    pub fn mismatch(&self) -> (f64, f64) {
        self.mismatch
    }

    /// Whether solutions get a Newton polish on the real chain.
    pub fn polishes(&self) -> bool {
        self.polish
    }

    /// DH lengths (d1, a2, a3, d4, d5, d6), metres.
    pub fn lengths(&self) -> [f64; 6] {
        [self.d1, self.a2, self.a3, self.d4, self.d5, self.d6]
    }

    pub(super) fn solve_into(
        &self,
        chain: &Chain,
        target: &Iso,
        seed: &[f64],
        out: &mut Solutions,
    ) {
        let t06 = self.base_inv * target * self.tool_inv;
        let p6 = t06.translation.vector;
        let z6 = t06.rotation * Vector3::z();
        let p5 = p6 - self.d6 * z6;
        let r = (p5.x * p5.x + p5.y * p5.y).sqrt();
        // Near the singular surfaces a model off the chain may say "just out of reach" where the
        // chain still reaches. With a polish to follow, such near misses become a pair of branches
        // straddling the singularity, and the polish on the real chain decides.
        let slack = if self.mismatch.0 + self.mismatch.1 > 1e-12 {
            1e-3
        } else {
            1e-9
        };
        if r < 1e-12 {
            return;
        }
        let [(sa1, ca1), (sa4, ca4), (sa5, ca5)] = self.twist;
        // the wrist centre p5 lies d4 + d5 cos(alpha4) along axis 2 from frame 1's origin
        // (axes 2-4 are parallel, and axis 5 leans cos(alpha4) along them); with axis 2 at
        // z1 = (sin a1 sin th1, -sin a1 cos th1, cos a1), that is r sin(th1 - phi) = k
        let k = (self.d4 + self.d5 * ca4 - ca1 * (p5.z - self.d1)) / sa1;
        let Some((asn, near1)) = inverse_near(k / r, slack, f64::asin) else {
            return;
        };
        let phi = p5.y.atan2(p5.x);
        // sines and cosines from the values they come from where the angle is exact, rather
        // than from the angle: most of this solve's time was in those calls
        let (sp, cp) = (p5.y / r, p5.x / r);
        let (sa, ca) = sin_cos_of(asn, near1, || (k / r, (1.0 - (k / r).powi(2)).sqrt()));
        let seed_theta6 = self.sign[5] * seed[5] + self.offset[5];
        let r06 = t06.rotation.to_rotation_matrix();
        let mut q = [0.0; 6];
        // built on the first polish: most targets of a chain of this shape need none
        let mut scratch: Option<Polish> = None;
        // th1 = phi + asn and phi + pi - asn
        let shoulders = [
            (phi + asn, sp * ca + cp * sa, cp * ca - sp * sa),
            (phi + PI - asn, -(sp * ca - cp * sa), -(cp * ca + sp * sa)),
        ];
        for (th1, s1, c1) in shoulders {
            // frame 1's axes in frame 0
            let x1 = Vector3::new(c1, s1, 0.0);
            let y1 = Vector3::new(-s1 * ca1, c1 * ca1, sa1);
            let z1 = Vector3::new(s1 * sa1, -c1 * sa1, ca1);
            // axis 6 against axis 2: z6 . z1 = cos a4 cos a5 - sin a4 sin a5 cos th5
            let c5 = (ca4 * ca5 - z6.dot(&z1)) / (sa4 * sa5);
            let Some((acos5, near5)) = inverse_near(c5, slack, f64::acos) else {
                continue;
            };
            let (sin5, cos5) = sin_cos_of(acos5, near5, || (c5.mul_add(-c5, 1.0).sqrt(), c5));
            // axis 2 seen from frame 6 (u) and from frame 5 (m): th6 turns one into the other
            let u = r06.transpose() * z1;
            let (u_angle, u_len) = (u.y.atan2(u.x), (u.x * u.x + u.y * u.y).sqrt());
            for (th5, s5, c5) in [(acos5, sin5, cos5), (-acos5, -sin5, cos5)] {
                let (mx, my) = (sa4 * s5, sa4 * c5 * ca5 + ca4 * sa5);
                let m_len = (mx * mx + my * my).sqrt();
                let th6 = if m_len < 1e-9 {
                    seed_theta6
                } else {
                    my.atan2(mx) - u_angle
                };
                // th6 is the angle from u to m: its cosine and sine from the two directions
                let (s6, c6) = if m_len < 1e-9 || u_len < 1e-9 {
                    th6.sin_cos()
                } else {
                    let l = m_len * u_len;
                    ((my * u.x - mx * u.y) / l, (mx * u.x + my * u.y) / l)
                };
                // frame 4's origin and x axis, from frame 6 back through joints 6 and 5, then
                // seen in frame 1: the planar 2-3-4 arm's end and its summed angle
                let z4 = r06 * Vector3::new(sa5 * s6, sa5 * c6, ca5);
                let o4 = p5 - self.d5 * z4 - Vector3::new(0.0, 0.0, self.d1);
                let (px, py) = (x1.dot(&o4), y1.dot(&o4));
                let (vx, vy) = (c5, -s5 * ca5);
                let x4 = r06 * Vector3::new(vx * c6 + vy * s6, vy * c6 - vx * s6, s5 * sa5);
                let th234 = y1.dot(&x4).atan2(x1.dot(&x4));
                let c3 = (px * px + py * py - self.a2 * self.a2 - self.a3 * self.a3)
                    / (2.0 * self.a2 * self.a3);
                let Some((acos3, near3)) = inverse_near(c3, slack, f64::acos) else {
                    continue;
                };
                // the elbow-up and elbow-down branches mirror each other: th3 = +-acos3 and the
                // shoulder correction beta changes sign with it
                let phi2 = py.atan2(px);
                let (s3, c3) = sin_cos_of(acos3, near3, || (c3.mul_add(-c3, 1.0).sqrt(), c3));
                let beta = (self.a3 * s3).atan2(self.a2 + self.a3 * c3);
                for (th3, th2) in [(acos3, phi2 - beta), (-acos3, phi2 + beta)] {
                    let th4 = th234 - th2 - th3;
                    let theta = [th1, th2, th3, th4, th5, th6];
                    for i in 0..6 {
                        q[i] = self.sign[i] * (theta[i] - self.offset[i]);
                    }
                    if !wrap_into_limits(chain, &mut q, seed) {
                        continue;
                    }
                    // a guess from a clamped branch is only a guess: polish and verify it too
                    let polish = self.polish || near1 || near5 || near3;
                    if polish && !scratch.get_or_insert_default().run(chain, target, &mut q) {
                        continue;
                    }
                    out.push_unique(&q, 1e-9);
                }
            }
        }
    }
}

/// The sine and cosine of `angle`: `exact()` where the angle is the inverse function's own value
/// (its argument and the root that goes with it), by the functions where it was moved off a
/// singularity (`near`).
#[inline]
fn sin_cos_of(angle: f64, near: bool, exact: impl FnOnce() -> (f64, f64)) -> (f64, f64) {
    if near { angle.sin_cos() } else { exact() }
}

/// `f(c)` for `f` = asin or acos. Past the end of the range by up to `slack`, the boundary angle
/// moved inwards by as much as the overshoot suggests, so that the two branches built from it
/// straddle the singularity and the polish can settle each.
fn inverse_near(c: f64, slack: f64, f: fn(f64) -> f64) -> Option<(f64, bool)> {
    if c.abs() <= 1.0 {
        return Some((f(c), false));
    }
    if c.abs() > 1.0 + slack {
        return None;
    }
    let edge = f(c.signum());
    let eps = (2.0 * (c.abs() - 1.0)).sqrt();
    let inward = if f(c.signum() * (1.0 - 1e-9)) > edge {
        eps
    } else {
        -eps
    };
    Some((edge + inward, true))
}

/// Moves each joint value by whole turns into its limits, nearest to the seed; false when a
/// value fits no turn.
fn wrap_into_limits(chain: &Chain, q: &mut [f64], seed: &[f64]) -> bool {
    for ((j, v), &s) in chain.joints.iter().zip(q.iter_mut()).zip(seed) {
        let want = floor((s - *v) / TAU + 0.5);
        let k = if j.kind == JointKind::Continuous {
            want
        } else {
            let kmin = -floor((*v - j.lower + 1e-9) / TAU);
            let kmax = floor((j.upper + 1e-9 - *v) / TAU);
            if kmin > kmax {
                return false;
            }
            want.clamp(kmin, kmax)
        };
        *v += k * TAU;
    }
    true
}

/// The largest whole number not above `x`, for |x| < 2^52 (turns of a joint): by integer
/// truncation, one instruction, where `f64::floor` without SSE4.1 in the target's baseline is a
/// call into libm, and this runs three times per joint of every solution.
#[inline]
fn floor(x: f64) -> f64 {
    let t = x as i64 as f64;
    if t > x { t - 1.0 } else { t }
}

/// Newton polish of a closed-form solution on the real chain.
struct Polish {
    frames: [Iso; 6],
    cols: Vec<nalgebra::Vector6<f64>>,
    dq: [f64; 6],
    lm: super::numeric::Scratch,
}

impl Default for Polish {
    fn default() -> Self {
        Self {
            frames: [Iso::identity(); 6],
            cols: Vec::with_capacity(6),
            dq: [0.0; 6],
            lm: Default::default(),
        }
    }
}

impl Polish {
    /// Newton steps from a closed-form guess; near a singularity, where Newton stalls, damped
    /// least squares takes over. True when `q` then reaches `target` to 1e-9 inside the limits.
    fn run(&mut self, chain: &Chain, target: &Iso, q: &mut [f64; 6]) -> bool {
        const TOL: f64 = 1e-9;
        let ok = |e: &nalgebra::Vector6<f64>| {
            e.fixed_rows::<3>(0).norm() < TOL && e.fixed_rows::<3>(3).norm() < TOL
        };
        for _ in 0..3 {
            let tip = tip_with_frames(chain, q, &mut self.frames);
            let e = pose_residual(&tip, target);
            if ok(&e) {
                return chain.within_limits(q);
            }
            if !dls_step(
                chain,
                &self.frames,
                &tip,
                &e,
                1.0,
                1e-12,
                &mut self.cols,
                &mut self.dq,
            ) {
                break;
            }
            for (v, d) in q.iter_mut().zip(self.dq) {
                *v += d;
            }
        }
        let opts = super::NumericOptions {
            position_tolerance: TOL,
            orientation_tolerance: TOL,
            max_iterations: 50,
            ..Default::default()
        };
        super::numeric::descend(chain, target, q, &opts, &mut self.lm) && chain.within_limits(q)
    }
}
