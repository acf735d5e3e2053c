//! Whether configurations, and straight joint-space edges between them, are usable: inside the
//! joint limits and free of collision for one setting of the scene (jaw opening, the object on
//! the table or in the gripper). Every planner here checks through it.

use super::Blocked;
use crate::collision::spheres::{LANES, SphereScene};
use crate::collision::{
    BodyKind, CollisionQuery, CollisionWorld, EdgeRates, ElementReach, Hit, Scratch,
};
use crate::math::Iso;

/// A configuration checker for one scene setting, with its buffers.
pub struct Validity<'w> {
    world: &'w CollisionWorld,
    /// The query every configuration is checked with; its `q` is replaced per check.
    template: CollisionQuery<'static>,
    /// The held object is near the table it was lifted from (see [`Validity::lifting`]).
    lifting: bool,
    scratch: Scratch,
    /// Interpolated configuration.
    buf: Vec<f64>,
    /// Configurations checked so far.
    checks: usize,
    /// Of those, the ones the exact collision check ran on.
    exact_checks: usize,
    /// Per joint, the farthest any moving point lies from its axis in this setting (see
    /// [`CollisionWorld::joint_reach`]).
    reach: Vec<f64>,
    /// The same per moving element, for certified edges.
    element_reach: ElementReach,
    /// The rates of the edge being certified.
    rates: EdgeRates,
    /// Intervals of the edge being certified, this level's and the next's.
    level: Vec<Interval>,
    next: Vec<Interval>,
    /// Stretches of an edge the continuous check has still to certify: their ends (shares of
    /// the edge) and the clearance of each end.
    spans: Vec<(f64, f64, f64, f64)>,
    /// The robot as spheres in this setting: the conservative pre-pass (`None` where the spheres
    /// do not model the setting, where the world has it off,
    /// [`CollisionWorld::set_sphere_prepass`], and in an exact checker, [`Validity::exact`]).
    spheres: Option<SphereScene<'w>>,
    /// The spheres' word is final ([`Validity::set_spheres_decide`]).
    spheres_decide: bool,
    /// The configurations of one batch of an edge's samples, and their step indices.
    batch: Vec<Vec<f64>>,
    steps: Vec<usize>,
}

/// How close (m) the final continuous check ([`Validity::edge_blocked_continuous`]) lets the
/// robot come to a body between certified configurations before it calls the edge touching: a
/// stretch in which nothing moves farther than this and that its ends' clearances do not cover.
pub const CONTINUOUS_FLOOR: f64 = 1e-5;

/// A stretch of an edge between two checked configurations: its ends (in steps of the finest
/// level) and the clearance of each end.
type Interval = (u32, u32, f64, f64);

impl<'w> Validity<'w> {
    /// Checks configurations with `template` (its `q` is ignored): the jaw, the object resting at
    /// a world pose or held at a pose in the TCP frame, and the margin. With the sphere pre-pass
    /// where the world has it on ([`CollisionWorld::set_sphere_prepass`], the default) and the
    /// spheres model the setting.
    pub fn new(world: &'w CollisionWorld, template: &CollisionQuery) -> Self {
        Self::checking(world, template, world.sphere_prepass())
    }

    /// As [`Validity::new`], every configuration by the exact check whatever the world's
    /// setting: the final dense checks of a finished plan, which the pre-pass never answers, and
    /// checks at the object, where the spheres would clear next to nothing.
    pub fn exact(world: &'w CollisionWorld, template: &CollisionQuery) -> Self {
        Self::checking(world, template, false)
    }

    /// As [`Validity::new`], with the pre-pass when `prepass` and the spheres model the setting.
    fn checking(world: &'w CollisionWorld, template: &CollisionQuery, prepass: bool) -> Self {
        let element_reach = world.element_reach(template.jaw, template.held.as_ref());
        Self {
            world,
            template: CollisionQuery {
                q: &[],
                ..*template
            },
            lifting: false,
            scratch: Scratch::default(),
            buf: Vec::with_capacity(world.chain.dof()),
            checks: 0,
            exact_checks: 0,
            reach: element_reach.joint_reach(),
            element_reach,
            rates: EdgeRates::default(),
            level: Vec::new(),
            next: Vec::new(),
            spans: Vec::new(),
            spheres: prepass
                .then(|| world.sphere_lanes().scene(world, template))
                .flatten(),
            spheres_decide: false,
            batch: Vec::new(),
            steps: Vec::new(),
        }
    }

    /// Whether the sphere pre-pass is on for this setting (never for [`Validity::exact`]).
    pub fn has_spheres(&self) -> bool {
        self.spheres.is_some()
    }

    /// Whether the spheres' word is final, VAMP's way (Thomason et al. 2024): a configuration
    /// they do not prove free counts as blocked in [`Validity::is_free`] and the edge checks,
    /// without the exact check. Conservative, never wrong the other way: the spheres enclose
    /// the robot, so what they clear is free. For searches that can afford to lose the few free
    /// configurations the spheres cannot clear (RRT-Connect's, which retries with the exact
    /// check when it fails so); [`Validity::blocked`] and [`Validity::edge_blocked`], which
    /// name a reason, stay exact. Returns whether the setting took: only where the pre-pass is
    /// on ([`Validity::has_spheres`]).
    pub fn set_spheres_decide(&mut self, on: bool) -> bool {
        self.spheres_decide = on && self.spheres.is_some();
        self.spheres_decide == on
    }

    /// Whether the spheres prove `q` free (a configuration inside the joint limits); `false`
    /// without them.
    pub fn spheres_clear(&self, q: &[f64]) -> bool {
        self.spheres.as_ref().is_some_and(|s| !s.may_touch(q))
    }

    /// For lifting an object off the table and lowering it onto it: the object held at `held`
    /// (its pose in the TCP frame) starts or ends resting on the table, a contact the held-object
    /// check would report. Each configuration checks the object where the gripper carries it as
    /// if it rested there (the robot's links against it, and it against the obstacles), and the
    /// gripper, which holds it, not against it at all.
    pub fn lifting(world: &'w CollisionWorld, jaw: f64, held: Iso, margin: f64) -> Self {
        let template = CollisionQuery {
            q: &[],
            jaw,
            object: None,
            held: Some(held),
            margin,
            grasp_clear: true,
        };
        // the spheres do not model the held object: this setting goes to the exact check
        Self {
            lifting: true,
            spheres: None,
            ..Self::new(world, &template)
        }
    }

    /// The collision world this checker queries.
    pub fn world(&self) -> &'w CollisionWorld {
        self.world
    }

    /// Per joint, a bound on the distance from its axis of every point it moves in this setting:
    /// the links after it, the gripper at this jaw opening and the held object (metres; 1 for a
    /// prismatic joint). A straight edge by `dq` moves no point farther than
    /// `sum_i reach[i] |dq[i]|`.
    pub fn reach(&self) -> &[f64] {
        &self.reach
    }

    /// The largest of [`Validity::reach`]: the shoulder's, for an arm.
    pub fn max_reach(&self) -> f64 {
        self.reach.iter().copied().fold(0.0, f64::max)
    }

    /// A bound on how far any point of the robot (and the held object) moves along the straight
    /// edge from `a` to `b` (metres).
    #[inline]
    pub fn sweep(&self, a: &[f64], b: &[f64]) -> f64 {
        self.joint_moves(a, b).sum()
    }

    /// Per joint, a bound on how far its share of the edge from `a` to `b` moves any point
    /// (its reach times its change).
    #[inline]
    fn joint_moves<'a>(&'a self, a: &'a [f64], b: &'a [f64]) -> impl Iterator<Item = f64> + 'a {
        a.iter()
            .zip(b)
            .zip(&self.reach)
            .map(|((x, y), r)| r * (x - y).abs())
    }

    /// Configurations checked since this checker was made.
    pub fn checks(&self) -> usize {
        self.checks
    }

    /// Of [`Validity::checks`], the configurations the exact collision check ran on: all those
    /// inside the joint limits without the sphere pre-pass; with it, those the spheres did not
    /// prove free. Clearances measured for certified edges are not counted here.
    pub fn exact_checks(&self) -> usize {
        self.exact_checks
    }

    /// The first reason `q` is unusable, if any: a joint out of its limits or a colliding pair.
    pub fn blocked(&mut self, q: &[f64]) -> Option<Blocked> {
        let chain = &self.world.chain;
        if let Some((j, &value)) = chain
            .joints
            .iter()
            .zip(q)
            .find(|(j, v)| !j.within_limits(**v))
        {
            return Some(Blocked::OutOfLimits {
                joint: j.name.clone(),
                value,
            });
        }
        self.hit(q).map(|h| Blocked::Collision {
            a: self.world.body_name(h.a).to_string(),
            b: self.world.body_name(h.b).to_string(),
        })
    }

    /// Whether `q` is inside the joint limits and free of collision.
    #[inline]
    pub fn is_free(&mut self, q: &[f64]) -> bool {
        if !self.world.chain.within_limits(q) {
            return false;
        }
        if self.spheres_decide {
            self.checks += 1;
            return self.spheres_clear(q);
        }
        self.hit(q).is_none()
    }

    fn hit(&mut self, q: &[f64]) -> Option<Hit> {
        self.checks += 1;
        if self.spheres.as_ref().is_some_and(|s| !s.may_touch(q)) {
            return None;
        }
        self.exact_hit(q)
    }

    /// The exact check of `q` (no pre-pass).
    fn exact_hit(&mut self, q: &[f64]) -> Option<Hit> {
        self.exact_checks += 1;
        let t = &self.template;
        match (self.lifting, t.held) {
            (true, Some(held)) => {
                let object = self.world.tcp_pose(q) * held;
                let query = CollisionQuery {
                    q,
                    object: Some(object),
                    held: None,
                    ..*t
                };
                self.world
                    .check_with(&query, &mut self.scratch)
                    .or_else(|| {
                        let o = self.world.object_blocked(&object)?;
                        let a = self
                            .world
                            .bodies()
                            .iter()
                            .position(|b| b.kind == BodyKind::HeldObject)?;
                        Some(Hit { a, b: o })
                    })
            }
            _ => self
                .world
                .check_with(&CollisionQuery { q, ..*t }, &mut self.scratch),
        }
    }

    /// Whether the straight edge from `a` to `b` is free at `resolution` (the largest change of
    /// any joint between checked configurations). The end points are not checked: the caller
    /// knows them. Interior points are checked coarse to fine (midpoint first), so that an edge
    /// through an obstacle fails after few checks.
    pub fn edge_free(&mut self, a: &[f64], b: &[f64], resolution: f64) -> bool {
        self.scan(a, b, segments(a, b, resolution))
    }

    /// Whether the straight edge from `a` to `b` is free when checked so that no point of the
    /// robot or of the held object moves more than `distance` (metres) between checked
    /// configurations, by the bound of [`Validity::sweep`]: a joint near the tip, which moves
    /// little, is checked in longer steps than the shoulder. As [`Validity::edge_free`]
    /// otherwise (end points not checked, coarse to fine). Should the reach be unbounded (a
    /// prismatic joint without limits), no joint moves more than `distance` between checks.
    pub fn edge_free_swept(&mut self, a: &[f64], b: &[f64], distance: f64) -> bool {
        self.scan(a, b, self.swept_segments(a, b, distance))
    }

    /// How many pieces the edge from `a` to `b` splits into for [`Validity::edge_free_swept`].
    #[inline]
    pub fn swept_segments(&self, a: &[f64], b: &[f64], distance: f64) -> usize {
        pieces_or_joint_rule(self.sweep(a, b) / distance, a, b, distance)
    }

    /// How many pieces the edge from `a` to `b` splits into so that no joint moves any point
    /// farther within one piece than the farthest-reaching joint (the shoulder, for an arm)
    /// moves its points in `resolution` (rad): each joint steps by `resolution` times the
    /// largest reach over its own (see [`Validity::reach`]). A joint that moves nothing does
    /// not count; without any reach the plain joint rule applies.
    #[inline]
    pub fn reach_scaled_segments(&self, a: &[f64], b: &[f64], resolution: f64) -> usize {
        let largest = self.joint_moves(a, b).fold(0.0, f64::max);
        let d = largest / (resolution * self.max_reach());
        pieces_or_joint_rule(d, a, b, resolution)
    }

    /// As [`Validity::edge_free`], with the reason the first blocked configuration found is
    /// unusable.
    pub fn edge_blocked(&mut self, a: &[f64], b: &[f64], resolution: f64) -> Option<Blocked> {
        // a reason is named by the exact check, so the samples are judged by it too
        let decide = std::mem::replace(&mut self.spheres_decide, false);
        let free = self.scan(a, b, segments(a, b, resolution));
        self.spheres_decide = decide;
        if free {
            return None;
        }
        let q = self.buf.clone();
        self.blocked(&q)
    }

    /// The final check of a finished plan's edge, continuous: the whole straight edge from `a`
    /// to `b`, its ends included, is certified free by clearances (see
    /// [`CollisionWorld::clearance_with`]), a stretch whose ends' clearances add up to it being
    /// free as a whole, and one they do not cover split in halves, down to stretches in which
    /// nothing moves farther than `CONTINUOUS_FLOOR` (10 um). So no collision hides between
    /// samples, as it can between [`Validity::edge_blocked`]'s (a fingertip skimming the object
    /// between two configurations `resolution` apart). Where the edge is not free, the reason
    /// is that of the first blocked configuration at `resolution` (as
    /// [`Validity::edge_blocked`] says), else of the configuration the clearances found blocked,
    /// else
    /// [`Blocked::Uncertified`] (it passes within the floor of a body). Far from everything a
    /// few clearances certify the edge, where samples at `resolution` would check hundreds of
    /// configurations. In the lifting setting (the object touching the table at one end by
    /// design, which no clearance can certify) the edge is checked at samples, as
    /// [`Validity::edge_blocked`] does. The bounds are rigorous for convex shapes (the robot's,
    /// the obstacles', an object's hull) and for an object kept as its exact triangle mesh
    /// (`mesh_mode: exact`), whose triangles are bounded one by one (see `mesh.rs`).
    pub fn edge_blocked_continuous(
        &mut self,
        a: &[f64],
        b: &[f64],
        resolution: f64,
    ) -> Option<Blocked> {
        let sweep = self.sweep(a, b);
        if self.lifting || !sweep.is_finite() {
            return self.edge_blocked(a, b, resolution);
        }
        if sweep == 0.0 {
            // nothing moves: the edge is free where its ends are
            return self.blocked(a).or_else(|| self.blocked(b));
        }
        let floor = CONTINUOUS_FLOOR / sweep;
        // joint limits are a box: a straight edge between two configurations inside them stays
        // inside, so past its ends only collisions are certified
        for end in [a, b] {
            if !self.world.chain.within_limits(end) {
                return self.blocked(end);
            }
        }
        self.rates.set(&self.element_reach, a, b);
        let mut q = std::mem::take(&mut self.buf);
        let mut stack = std::mem::take(&mut self.spans);
        stack.clear();
        // where certification stopped: a blocked configuration, or a stretch at the floor
        let mut refused: Option<Option<Vec<f64>>> = None;
        // clearances are measured tightly only as far as certifies WANTED samples' worth at
        // `resolution`: more is rarely clear, and every pair measured exactly costs a distance
        const WANTED: f64 = 8.0;
        let most = WANTED / segments(a, b, resolution) as f64;
        let wanted = |span: f64| (0.5 * span).min(most);
        match (
            self.clearance(a, wanted(1.0)),
            self.clearance(b, wanted(1.0)),
        ) {
            (Some(ca), Some(cb)) => stack.push((0.0, 1.0, ca, cb)),
            (None, _) => refused = Some(Some(a.to_vec())),
            (_, None) => refused = Some(Some(b.to_vec())),
        }
        while let Some((lo, hi, cl, ch)) = stack.pop() {
            let span = hi - lo;
            if cl + ch >= span {
                continue;
            }
            if span <= floor {
                refused = Some(None);
                break;
            }
            // halving a dyadic interval is exact in f64 to far below any floor
            let mid = 0.5 * (lo + hi);
            lerp_into(a, b, mid, &mut q);
            match self.clearance(&q, wanted(span)) {
                // the nearer half first: a collision is found sooner
                Some(cm) => {
                    stack.push((mid, hi, cm, ch));
                    stack.push((lo, mid, cl, cm));
                }
                None => {
                    refused = Some(Some(q.clone()));
                    break;
                }
            }
        }
        (self.buf, self.spans) = (q, stack);
        let at = refused?;
        self.edge_blocked(a, b, resolution)
            .or_else(|| at.and_then(|q| self.blocked(&q)))
            .or(Some(Blocked::Uncertified {
                floor: CONTINUOUS_FLOOR,
            }))
    }

    /// Whether the straight edge from `a` to `b` is free, checked so that no stretch of it
    /// longer than a `1 / pieces` share goes unchecked, unless the clearance of its ends
    /// certifies the whole stretch free (see [`CollisionWorld::clearance_with`]): a pair of
    /// configurations whose clearances add up to the stretch between them leave no room for a
    /// collision on it. So where the robot is far from everything an edge is certified in a few
    /// checks, continuously, not just at samples; near an obstacle it is checked as densely as
    /// [`Validity::edge_free`] at `pieces`. Interior points are checked coarse to fine, as there;
    /// the end points are measured, not trusted (either blocked: checked at samples only). A
    /// short edge (a few pieces) is checked at samples, since measuring its ends would cost more
    /// than it saves.
    pub fn edge_free_certified(&mut self, a: &[f64], b: &[f64], pieces: usize) -> bool {
        const SHORT: usize = 16;
        if pieces <= SHORT || self.lifting {
            return self.scan(a, b, pieces);
        }
        self.rates.set(&self.element_reach, a, b);
        let n = pieces.next_power_of_two();
        // a clearance is measured tightly only up to what certifies a stretch of WANTED pieces:
        // longer ones are rarely clear, and the tight bounds of every pair cost more than a check
        const WANTED: f64 = 4.0;
        let wanted = |span: f64| span.min(WANTED / n as f64);
        let (Some(ca), Some(cb)) = (
            self.clearance(a, wanted(0.5)),
            self.clearance(b, wanted(0.5)),
        ) else {
            return self.scan(a, b, pieces);
        };
        let (mut level, mut next) = (
            std::mem::take(&mut self.level),
            std::mem::take(&mut self.next),
        );
        let mut q = std::mem::take(&mut self.buf);
        level.clear();
        level.push((0, n as u32, ca, cb));
        let mut free = true;
        'levels: while !level.is_empty() {
            next.clear();
            for &(lo, hi, cl, ch) in &level {
                if hi - lo == 1 || cl + ch >= (hi - lo) as f64 / n as f64 {
                    continue;
                }
                let mid = lo + (hi - lo) / 2;
                lerp_into(a, b, mid as f64 / n as f64, &mut q);
                let Some(cm) = self.clearance(&q, wanted((hi - lo) as f64 / (2 * n) as f64)) else {
                    free = false;
                    break 'levels;
                };
                next.push((lo, mid, cl, cm));
                next.push((mid, hi, cm, ch));
            }
            std::mem::swap(&mut level, &mut next);
        }
        (self.level, self.next, self.buf) = (level, next, q);
        free
    }

    /// The clearance of `q` along the edge whose rates are set, measured up to `wanted` (see
    /// [`CollisionWorld::clearance_with`]); `None` when it is not free.
    fn clearance(&mut self, q: &[f64], wanted: f64) -> Option<f64> {
        self.checks += 1;
        let query = CollisionQuery { q, ..self.template };
        self.world
            .clearance_with(&query, &mut self.scratch, &self.rates, wanted)
    }

    /// The edge check at `pieces` samples (see [`Validity::edge_free`]); on failure `buf` holds the
    /// blocked configuration. With the sphere pre-pass, the samples go through the lanes
    /// [`LANES`] at a time in the same coarse-to-fine order (so a batch spreads over the edge),
    /// and the exact check takes, in that order, those the spheres do not prove free: the first
    /// blocked sample, and the count of checks, are the same as without. Where the spheres
    /// decide ([`Validity::set_spheres_decide`]), the first sample they do not clear is the
    /// blocked one.
    pub(super) fn scan(&mut self, a: &[f64], b: &[f64], n: usize) -> bool {
        if self.spheres.is_none() {
            return self.scan_exact(a, b, n);
        }
        let mut steps = std::mem::take(&mut self.steps);
        steps.clear();
        let mut s = n.next_power_of_two();
        while s >= 1 {
            // odd multiples of s: the points the coarser levels have not checked
            steps.extend((s..n).step_by(2 * s));
            s /= 2;
        }
        let mut batch = std::mem::take(&mut self.batch);
        batch.resize_with(LANES, Vec::new);
        let mut free = true;
        'batches: for chunk in steps.chunks(LANES) {
            for (q, &i) in batch.iter_mut().zip(chunk) {
                lerp_into(a, b, i as f64 / n as f64, q);
            }
            let maybe = {
                let qs: [&[f64]; LANES] =
                    std::array::from_fn(|k| batch[k.min(chunk.len() - 1)].as_slice());
                let spheres = self.spheres.as_ref().expect("checked above");
                spheres.may_touch8(&qs[..chunk.len()])
            };
            for (k, q) in batch[..chunk.len()].iter().enumerate() {
                if !self.world.chain.within_limits(q) {
                    free = false;
                } else {
                    self.checks += 1;
                    free = maybe >> k & 1 == 0
                        || (!self.spheres_decide && self.exact_hit(q).is_none());
                }
                if !free {
                    self.buf.clone_from(q);
                    break 'batches;
                }
            }
        }
        (self.steps, self.batch) = (steps, batch);
        free
    }

    /// [`Validity::scan`] one exact check at a time.
    fn scan_exact(&mut self, a: &[f64], b: &[f64], n: usize) -> bool {
        let mut q = std::mem::take(&mut self.buf);
        let mut s = n.next_power_of_two();
        let mut free = true;
        'levels: while s >= 1 {
            // odd multiples of s: the points the coarser levels have not checked
            let mut i = s;
            while i < n {
                lerp_into(a, b, i as f64 / n as f64, &mut q);
                if !self.is_free(&q) {
                    free = false;
                    break 'levels;
                }
                i += 2 * s;
            }
            s /= 2;
        }
        self.buf = q;
        free
    }
}

/// `d` pieces rounded up (at least one), or, when `d` is not finite (an unbounded or zero
/// reach), the plain joint rule at `resolution`.
#[inline]
fn pieces_or_joint_rule(d: f64, a: &[f64], b: &[f64], resolution: f64) -> usize {
    if d.is_finite() {
        (d.ceil() as usize).max(1)
    } else {
        segments(a, b, resolution)
    }
}

/// How many pieces an edge splits into so that no joint moves more than `resolution` in one.
#[inline]
pub fn segments(a: &[f64], b: &[f64], resolution: f64) -> usize {
    let d = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    ((d / resolution).ceil() as usize).max(1)
}

/// `a + t (b - a)` into `out`.
#[inline]
pub fn lerp_into(a: &[f64], b: &[f64], t: f64, out: &mut Vec<f64>) {
    out.clear();
    out.extend(a.iter().zip(b).map(|(x, y)| x + t * (y - x)));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_bound_every_joint_step() {
        let a = [0.0, 0.0];
        let b = [0.1, -0.45];
        let n = segments(&a, &b, 0.02);
        assert_eq!(n, 23);
        assert!(0.45 / n as f64 <= 0.02);
        assert_eq!(segments(&a, &a, 0.02), 1);
    }
}
