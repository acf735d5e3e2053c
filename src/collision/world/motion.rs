//! How far the robot's points can move along a straight joint-space motion, and so how far along
//! one a configuration is certain to stay free: the bounds behind the planner's certified edges.
//!
//! Each moving element (a link's primitive, a gripper part, the held object) lies within a fixed
//! distance of each joint axis that carries it ([`ElementReach`]), whatever the configuration. A
//! motion by `dq` then moves its points by at most `sum_i reach_i |dq_i|`, and moves it relative
//! to another element by at most the share of the joints between the two ([`EdgeRates`]). A pair
//! `d` apart stays apart for a `d / rate` share of the edge; the smallest such share over the
//! pairs a query checks is the configuration's clearance along the edge
//! ([`CollisionWorld::clearance_with`]).

use super::{
    BodyKind, CollisionQuery, CollisionWorld, Element, Movers, PairVisitor, Scratch,
    gap_lower_bound,
};
use crate::geometry::Gripper;
use crate::math::Iso;
use crate::robot::JointKind;
use parry3d::shape::SharedShape;

/// Distance bounds are single precision (parry3d's shapes, GJK's tolerance): a pair's gap is
/// trusted only up to this much less (metres).
pub(super) const GAP_SLACK: f64 = 1e-4;

/// Per moving element and joint, a bound on the distance of the element's points from the
/// joint's axis, valid at every configuration (metres; 1 for a prismatic joint, whose points move
/// as far as it does; 0 for a joint that does not carry the element).
#[derive(Debug, Clone, PartialEq)]
pub struct ElementReach {
    dof: usize,
    /// Row `e` (the moving elements, then the held object): `rows[e * dof + i]` for joint `i`.
    rows: Vec<f64>,
    /// The last joint that carries each row's element (`None`: the base, which never moves).
    carrier: Vec<Option<usize>>,
    /// Which joints are prismatic.
    prismatic: Vec<bool>,
}

impl ElementReach {
    /// Row `e`: the reach of moving element `e` from each joint's axis.
    pub(super) fn row(&self, e: usize) -> &[f64] {
        &self.rows[e * self.dof..(e + 1) * self.dof]
    }

    /// For each joint, the largest reach of any element it carries (1 for a prismatic joint):
    /// a straight joint-space motion by `dq` moves no point farther than
    /// `sum_i joint_reach[i] * |dq[i]|`.
    pub fn joint_reach(&self) -> Vec<f64> {
        (0..self.dof)
            .map(|i| match self.prismatic[i] {
                true => 1.0,
                false => (self.rows.chunks_exact(self.dof))
                    .map(|r| r[i])
                    .fold(1e-6, f64::max),
            })
            .collect()
    }
}

/// The rates at which the pairs' distances can change along one straight joint-space edge, per
/// unit of the edge's parameter (metres per whole edge).
#[derive(Debug, Clone, Default)]
pub struct EdgeRates {
    rows: usize,
    /// `rates[x * rows + y]`: how fast elements `x` and `y` can close on each other; on the
    /// diagonal, how fast `x` can close on the still scene.
    rates: Vec<f64>,
    /// Scratch: `cum[e * dof + k]` bounds the motion of element `e`'s points due to joints `0..=k`.
    cum: Vec<f64>,
}

impl EdgeRates {
    /// The rates of the straight edge from `a` to `b`. An element against the still scene moves
    /// by all its joints; of two elements, the one carried farther moves relative to the other by
    /// the joints between their carriers only.
    pub fn set(&mut self, reach: &ElementReach, a: &[f64], b: &[f64]) {
        let dof = reach.dof;
        let rows = reach.carrier.len();
        self.rows = rows;
        self.cum.clear();
        for row in reach.rows.chunks_exact(dof) {
            let mut sum = 0.0;
            for ((r, x), y) in row.iter().zip(a).zip(b) {
                sum += r * (x - y).abs();
                self.cum.push(sum);
            }
        }
        self.rates.clear();
        self.rates.resize(rows * rows, 0.0);
        let cum = &self.cum;
        let total = |e: usize| cum[e * dof + dof - 1];
        for x in 0..rows {
            for y in 0..rows {
                self.rates[x * rows + y] = if x == y {
                    total(x)
                } else {
                    let (near, far) = if reach.carrier[x] <= reach.carrier[y] {
                        (x, y)
                    } else {
                        (y, x)
                    };
                    let below = reach.carrier[near].map_or(0.0, |k| cum[far * dof + k]);
                    (total(far) - below).max(0.0)
                };
            }
        }
    }

    /// How fast the pair's distance can change.
    #[inline]
    fn rate(&self, movers: Movers) -> f64 {
        let (x, y) = match movers {
            Movers::One(e) => (e, e),
            Movers::Two(x, y) => (x, y),
        };
        self.rates[x * self.rows + y]
    }
}

/// The clearance walk: every pair's gap over its rate, the exact distance where the bounding
/// volumes touch; stops at a pair in contact.
struct Clearance<'r> {
    rates: &'r EdgeRates,
    margin: f64,
    /// Smallest share of the edge over which no pair so far can close its gap.
    share: f64,
    /// The share the caller would use: a pair known to stay apart for longer is not measured
    /// more tightly.
    wanted: f64,
}

impl PairVisitor for Clearance<'_> {
    /// Capsules where the spheres could shorten the clearance below what is asked.
    #[inline]
    fn refine(&self, bound: f64, movers: Movers) -> bool {
        // the slack comes off every gap (see `pair`): a bound within it of the margin measures
        // nothing, however little is wanted
        bound <= self.margin + GAP_SLACK
            || bound - self.margin - GAP_SLACK < self.wanted * self.rates.rate(movers)
    }

    #[inline]
    fn pair(
        &mut self,
        bound: f64,
        movers: Movers,
        (a, b): (&SharedShape, &SharedShape),
        poses: impl FnOnce() -> (parry3d::math::Pose, parry3d::math::Pose),
    ) -> bool {
        let rate = self.rates.rate(movers);
        // the bounding volumes' gap stands when it is more than is wanted (the slack comes off
        // every gap); closer, the shapes are measured, which can only lengthen it. A pair parry
        // cannot measure gets 0, and counts as touching, as in the plain check.
        let enough = self.margin + GAP_SLACK + self.wanted * rate;
        let gap = if bound >= enough {
            bound
        } else {
            // a gap of `enough` certifies what is wanted: a mesh is measured only that far
            let (pa, pb) = poses();
            gap_lower_bound(&pa, a, &pb, b, enough).max(bound)
        };
        if gap <= self.margin {
            return true;
        }
        if rate > 0.0 {
            self.share = self
                .share
                .min(((gap - self.margin - GAP_SLACK) / rate).max(0.0));
        }
        false
    }
}

impl CollisionWorld {
    /// For each joint, a bound on how far any point of what it moves lies from its axis (metres;
    /// 1 for a prismatic joint): see [`ElementReach::joint_reach`].
    pub fn joint_reach(&self, jaw: f64, held: Option<&Iso>) -> Vec<f64> {
        self.element_reach(jaw, held).joint_reach()
    }

    /// Per moving element, with the gripper at jaw opening `jaw` and the object held at `held`
    /// (its pose in the TCP frame; the held object's row is zero without it), how far its points
    /// lie from each joint's axis. The bound holds at every configuration: the distance from the
    /// joint's origin along the chain (each later joint's offset, plus the travel of a later
    /// prismatic joint), plus the offset and radius of the element's bounding sphere in the frame
    /// that carries it.
    pub fn element_reach(&self, jaw: f64, held: Option<&Iso>) -> ElementReach {
        let chain = &self.chain;
        let n = chain.dof();
        let rows = self.moving.len() + 1;
        let mut out = ElementReach {
            dof: n,
            rows: vec![0.0; rows * n],
            carrier: vec![None; rows],
            prismatic: (chain.joints.iter())
                .map(|j| j.kind == JointKind::Prismatic)
                .collect(),
        };
        let Some(last) = n.checked_sub(1) else {
            return out;
        };
        let extent = |frame: &Iso, e: &Element| {
            (frame * nalgebra::Point3::from(e.center)).coords.norm() + e.radius
        };
        // (row, joint whose frame carries the element, farthest point from that frame's origin)
        let mut carried: Vec<(usize, usize, f64)> = Vec::with_capacity(rows);
        for (i, e) in self.moving.iter().enumerate() {
            match self.bodies[e.body].kind {
                BodyKind::Link(l) => {
                    if let Some(k) = chain.links[l].parent_joint {
                        carried.push((i, k, extent(&chain.links[l].offset, e)));
                    }
                }
                BodyKind::Gripper(part) => {
                    let g = self
                        .gripper
                        .as_ref()
                        .expect("gripper elements imply a gripper");
                    let body = chain.tip_offset * g.mount * g.part_pose(part, jaw);
                    carried.push((i, last, extent(&body, e)));
                }
                _ => {}
            }
        }
        if let (Some(h), Some(held)) = (&self.held, held) {
            let tcp = self
                .gripper
                .as_ref()
                .map_or_else(Iso::identity, Gripper::tcp_in_flange);
            carried.push((rows - 1, last, extent(&(chain.tip_offset * tcp * held), h)));
        }
        // the farthest joint m's origin can lie from joint m - 1's: its offset and travel
        let link = |m: usize| {
            let j = &chain.joints[m];
            let travel = match j.kind {
                JointKind::Prismatic => j.lower.abs().max(j.upper.abs()),
                _ => 0.0,
            };
            j.origin.translation.vector.norm() + travel
        };
        for (row, k, d) in carried {
            out.carrier[row] = Some(k);
            for i in 0..=k {
                out.rows[row * n + i] = if chain.joints[i].kind == JointKind::Prismatic {
                    1.0
                } else {
                    let r = d + (i + 1..=k).map(link).sum::<f64>();
                    // the shapes' radii are single precision
                    r * (1.0 + 1e-5) + 1e-6
                };
            }
        }
        out
    }

    /// The configuration's clearance along an edge: the share of the edge (of its parameter,
    /// 0 to 1) that the robot can move from it, either way, with every pair `query` checks still
    /// apart, by the edge's `rates` (see [`EdgeRates::set`]). `None` when the configuration is
    /// not free. Pairs whose bounding volumes overlap are measured exactly; the others by their
    /// bounding volumes, which can only shorten the clearance.
    ///
    /// Pairs known to stay apart for `wanted` are not measured more tightly, so a clearance
    /// beyond `wanted` may be reported short (never long).
    pub fn clearance_with(
        &self,
        query: &CollisionQuery,
        s: &mut Scratch,
        rates: &EdgeRates,
        wanted: f64,
    ) -> Option<f64> {
        let mut c = Clearance {
            rates,
            margin: query.margin,
            share: f64::INFINITY,
            wanted,
        };
        match self.walk(query, s, &mut c, true) {
            Some(_) => None,
            None => Some(c.share),
        }
    }
}
