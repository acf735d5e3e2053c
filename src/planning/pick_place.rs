//! A whole pick and place: start -> pre-grasp (RRT) -> approach (Cartesian, along the gripper's
//! approach axis) -> grasp (the jaw closes to the grasp width) -> lift (Cartesian, world +z) ->
//! transfer (RRT, carrying the object) -> pre-place -> lower (Cartesian, world -z) -> release
//! (the jaw opens) -> retreat (Cartesian, back along the approach axis).
//!
//! Every segment is re-checked densely before the plan is returned, and the whole motion is time
//! parameterised into one trajectory.

use nalgebra::Vector3;

use super::cartesian::cartesian_line;
use super::rrt::{JointPath, rrt_connect};
use super::timeline::{Stretch, Timing, append_motion, deviation_for_distance};
use super::timing::{GripperAction, JointLimits, Trajectory};
use super::validity::Validity;
use super::{Blocked, PlanError, PlanningOptions};
use crate::collision::{CollisionQuery, CollisionWorld};
use crate::grasps::Grasp;
use crate::math::Iso;
use crate::robot::{IkSolver, Solutions};

/// The stages of a pick and place, in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SegmentKind {
    /// From the start configuration to the pre-grasp, jaw open (RRT-Connect).
    ToPreGrasp,
    /// From the pre-grasp to the grasp, a straight TCP line along the gripper's approach axis.
    Approach,
    /// The jaw closes to the grasp width (one configuration).
    Grasp,
    /// A straight TCP line up (world +z) with the object held.
    Lift,
    /// To the pre-place above the goal pose, carrying the object (RRT-Connect).
    Transfer,
    /// A straight TCP line down (world -z) to the grasp at the goal pose, object held.
    Lower,
    /// The jaw opens; the object rests at its goal pose (one configuration).
    Release,
    /// A straight TCP line back along the approach axis, jaw open.
    Retreat,
}

impl std::fmt::Display for SegmentKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::ToPreGrasp => "move to pre-grasp",
            Self::Approach => "approach",
            Self::Grasp => "grasp",
            Self::Lift => "lift",
            Self::Transfer => "transfer",
            Self::Lower => "lower",
            Self::Release => "release",
            Self::Retreat => "retreat",
        })
    }
}

/// Where the object is during a segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Load {
    /// Resting on the table at this world pose.
    Resting(Iso),
    /// In the gripper at this pose in the TCP frame, while it leaves or reaches the table: see
    /// [`Validity::lifting`].
    Lifting(Iso),
    /// In the gripper at this pose in the TCP frame, clear of the table.
    Held(Iso),
}

/// The scene a segment's motion is checked in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setting {
    /// Jaw opening, metres.
    pub jaw: f64,
    /// Where the object is: resting on the table or in the gripper.
    pub load: Load,
    /// The gripper is at the grasp, known clear of the object: the gripper-object pairs are
    /// skipped.
    pub grasp_clear: bool,
}

impl Setting {
    /// A checker for this setting, for planning: with the sphere pre-pass where the world has it
    /// on (see [`Validity::new`]).
    pub fn validity<'w>(&self, world: &'w CollisionWorld, margin: f64) -> Validity<'w> {
        self.checker(world, margin, Validity::new)
    }

    /// A checker for this setting that takes every configuration to the exact check (see
    /// [`Validity::exact`]): the final dense checks of a finished plan.
    pub fn exact_validity<'w>(&self, world: &'w CollisionWorld, margin: f64) -> Validity<'w> {
        self.checker(world, margin, Validity::exact)
    }

    /// A checker for this setting made by `make` (held clear of the table: [`Validity::lifting`],
    /// which has no pre-pass).
    fn checker<'w>(
        &self,
        world: &'w CollisionWorld,
        margin: f64,
        make: fn(&'w CollisionWorld, &CollisionQuery) -> Validity<'w>,
    ) -> Validity<'w> {
        let query = |object, held| CollisionQuery {
            q: &[],
            jaw: self.jaw,
            object,
            held,
            margin,
            grasp_clear: self.grasp_clear,
        };
        match self.load {
            Load::Resting(pose) => make(world, &query(Some(pose), None)),
            Load::Held(held) => make(world, &query(None, Some(held))),
            Load::Lifting(held) => Validity::lifting(world, self.jaw, held, margin),
        }
    }
}

/// One stage of the plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// Which stage this is.
    pub kind: SegmentKind,
    /// Waypoints joined by straight joint-space edges; the first is the previous segment's last.
    /// A grasp or a release is one configuration.
    pub path: JointPath,
    /// The motion is free in every one of these (a jaw change: at both openings).
    pub settings: Vec<Setting>,
    /// When the segment starts and ends in the trajectory, seconds.
    pub t_start: f64,
    /// When the segment ends in the trajectory, seconds.
    pub t_end: f64,
}

impl Segment {
    /// The first reason the segment is not free, if any: each waypoint and, continuously, each
    /// edge between them in each of its settings (see [`Validity::edge_blocked_continuous`],
    /// which names the first blocked configuration at `resolution`, rad, where there is one), by
    /// the exact check ([`Setting::exact_validity`]) whatever the world's pre-pass: this is a
    /// finished plan's final check.
    pub fn blocked(&self, world: &CollisionWorld, margin: f64, resolution: f64) -> Option<Blocked> {
        self.settings.iter().find_map(|s| {
            let mut v = s.exact_validity(world, margin);
            self.path.iter().find_map(|q| v.blocked(q)).or_else(|| {
                self.path
                    .windows(2)
                    .find_map(|w| v.edge_blocked_continuous(&w[0], &w[1], resolution))
            })
        })
    }
}

/// A planned pick and place.
#[derive(Debug, Clone, PartialEq)]
pub struct PickPlacePlan {
    /// The stages, in the order of [`SegmentKind`].
    pub segments: Vec<Segment>,
    /// The whole motion, timed, from the start configuration to the end of the retreat.
    pub trajectory: Trajectory,
    /// The configurations at the grasp, at the initial and at the goal pose.
    pub grasp_q_init: Vec<f64>,
    /// The configuration at the grasp at the goal pose (radians, chain order).
    pub grasp_q_goal: Vec<f64>,
}

/// What a plan is made in: the world, the solver, the options and the collision margin (metres).
#[derive(Clone, Copy)]
pub struct Planner<'a> {
    /// The collision world the plan is checked in.
    pub world: &'a CollisionWorld,
    /// The IK solver for the grasp, pre-grasp and Cartesian configurations.
    pub ik: &'a IkSolver,
    /// The planner, Cartesian and timing options.
    pub opts: &'a PlanningOptions,
    /// The collision margin, metres: bodies closer than this count as touching.
    pub margin: f64,
}

/// One task: move the object from `object_init` to `object_goal` (world poses) with `grasp`.
#[derive(Debug, Clone, Copy)]
pub struct PickPlaceRequest<'a> {
    /// The arm's configuration at the start.
    pub start: &'a [f64],
    /// The object's initial pose, in the world frame.
    pub object_init: Iso,
    /// The object's goal pose, in the world frame.
    pub object_goal: Iso,
    /// TCP pose in the object frame, and the jaw width it closes to.
    pub grasp: &'a Grasp,
    /// The configuration at the grasp at each pose, when known (from the shared-grasp search);
    /// otherwise IK solutions are tried nearest the start first (nearest the lift at the goal).
    pub grasp_q_init: Option<&'a [f64]>,
    /// The configuration at the grasp at the goal pose, when known.
    pub grasp_q_goal: Option<&'a [f64]>,
    /// Seeds the sampling planner, so one request plans the same path each time.
    pub seed: u64,
}

/// Plans `req` (see the module documentation for the stages).
///
/// Fails with the reason: bad options or configurations, the gripper touching the object at the
/// grasp, the goal pose inside an obstacle, the grasp out of reach or blocked at either pose, a
/// Cartesian segment blocked or discontinuous, the start unusable, or an RRT query out of time or
/// iterations (each wrapped in the segment it failed in).
pub fn plan_pick_place(p: &Planner, req: &PickPlaceRequest) -> Result<PickPlacePlan, PlanError> {
    let (world, opts) = (p.world, p.opts);
    opts.validate()?;
    let chain = &world.chain;
    chain.check_config(req.start)?;
    for q in [req.grasp_q_init, req.grasp_q_goal].into_iter().flatten() {
        chain.check_config(q)?;
    }
    let limits = opts.joint_limits(chain.dof())?;
    let width = req.grasp.width;
    if world.gripper_touches_object(&req.grasp.pose, width) {
        return Err(PlanError::GraspTouchesObject);
    }
    if let Some(o) = world.object_blocked(&req.object_goal) {
        return Err(PlanError::GoalOccupied {
            obstacle: world.body_name(o).to_string(),
        });
    }

    let pick = pick_end(p, req, End::Pick)?;
    let lift_end = pick.depart[pick.depart.len() - 1].clone();
    let place = pick_end(
        p,
        &PickPlaceRequest {
            start: &lift_end,
            ..*req
        },
        End::Place { hold: pick.hold },
    )?;

    let resting_init = Setting {
        jaw: pick.open,
        load: Load::Resting(req.object_init),
        grasp_clear: false,
    };
    let mut approach = pick.approach;
    approach.reverse();
    let to_pre = rrt_verified(
        &mut resting_init.validity(world, p.margin),
        &mut resting_init.exact_validity(world, p.margin),
        opts,
        req.start,
        &approach[0],
        req.seed,
        SegmentKind::ToPreGrasp,
    )?;
    let carried = Setting {
        jaw: width,
        load: Load::Held(pick.hold),
        grasp_clear: true,
    };
    let mut lower = place.depart;
    lower.reverse();
    let transfer = rrt_verified(
        &mut carried.validity(world, p.margin),
        &mut carried.exact_validity(world, p.margin),
        opts,
        &lift_end,
        &lower[0],
        req.seed ^ 0x9e37_79b9_7f4a_7c15,
        SegmentKind::Transfer,
    )?;

    let lifting = Setting {
        load: Load::Lifting(pick.hold),
        ..carried
    };
    let resting_goal = Setting {
        jaw: place.open,
        load: Load::Resting(req.object_goal),
        grasp_clear: false,
    };
    // (kind, path, settings, whether its final check ran already): the RRT paths passed it in
    // `rrt_verified` and the approach and retreat lines in `grasp_end`, each in this setting
    let parts = [
        (SegmentKind::ToPreGrasp, to_pre, vec![resting_init], true),
        (SegmentKind::Approach, approach, vec![resting_init], true),
        (
            SegmentKind::Grasp,
            vec![pick.q.clone()],
            jaw_sweep(resting_init, width),
            false,
        ),
        (SegmentKind::Lift, pick.depart, vec![lifting], false),
        (SegmentKind::Transfer, transfer, vec![carried], true),
        (SegmentKind::Lower, lower, vec![lifting], false),
        (
            SegmentKind::Release,
            vec![place.q.clone()],
            jaw_sweep(resting_goal, width).into_iter().rev().collect(),
            false,
        ),
        (
            SegmentKind::Retreat,
            place.approach,
            vec![resting_goal],
            true,
        ),
    ];
    let mut segments = Vec::with_capacity(parts.len());
    for (kind, path, settings, verified) in parts {
        let segment = Segment {
            kind,
            path,
            settings,
            t_start: 0.0,
            t_end: 0.0,
        };
        let blocked = (!verified)
            .then(|| segment.blocked(world, p.margin, opts.verify_resolution))
            .flatten();
        if let Some(blocked) = blocked {
            return Err(PlanError::Verification {
                segment: kind,
                blocked,
            });
        }
        segments.push(segment);
    }
    let trajectory = time_plan(p, &limits, &mut segments, req.start);
    Ok(PickPlacePlan {
        segments,
        trajectory,
        grasp_q_init: pick.q,
        grasp_q_goal: place.q,
    })
}

/// How far (m) each finger stands off the grasp's width at the narrowest opening wider than
/// the grasp's own clear one that an approach or retreat is tried at.
const NEAR_GAP: f64 = 2e-3;

/// Jaw openings between two checks of a jaw that opens or closes (m).
const JAW_STEP: f64 = 1e-3;

/// The settings a jaw closing from `open` (the jaw of `open`, away from the grasp) to `width`
/// passes through, in order: `open` itself, then every `JAW_STEP` to `width`, with the gripper
/// at the grasp (its pairs with the object skipped: it closes on it).
fn jaw_sweep(open: Setting, width: f64) -> Vec<Setting> {
    let n = ((open.jaw - width).abs() / JAW_STEP).ceil().max(1.0) as usize;
    std::iter::once(open)
        .chain((1..=n).map(|k| Setting {
            jaw: open.jaw + (width - open.jaw) * k as f64 / n as f64,
            grasp_clear: true,
            ..open
        }))
        .collect()
}

/// Times the verified `segments` as one trajectory from `start`, and sets their start and end
/// times: three motions, each blended and timed time-optimally (see [`super::timeline`]),
/// stopping only at the grasp and the release, where the jaw closes and opens; with the
/// gripper's commands as events.
fn time_plan(
    p: &Planner,
    limits: &JointLimits,
    segments: &mut [Segment],
    start: &[f64],
) -> Trajectory {
    let opts = p.opts;
    let timing = Timing {
        world: p.world,
        margin: p.margin,
        limits,
        resolution: opts.verify_resolution,
        period: opts.sample_period,
    };
    let jaw = |s: &Segment, i: usize| s.settings[i].jaw;
    let first_open = jaw(&segments[0], 0);
    let mut trajectory = Trajectory::new(p.world.chain.joint_names(), start, first_open);
    trajectory.event(GripperAction::Open, first_open);
    let mut k = 0;
    while k < segments.len() {
        let t_start = trajectory.duration();
        if segments[k].path.len() == 1 {
            // the jaw closes (at the grasp) or opens (at the release) with the arm at rest
            let s = &segments[k];
            let (from, to) = (jaw(s, 0), jaw(s, s.settings.len() - 1));
            // the grasp closes and attaches; the release detaches and opens
            let closing = s.kind == SegmentKind::Grasp;
            if closing {
                trajectory.event(GripperAction::Close, to);
            } else {
                trajectory.event(GripperAction::Detach, from);
                trajectory.event(GripperAction::Open, to);
            }
            trajectory.move_jaw(to, opts.jaw_time, opts.sample_period);
            if closing {
                trajectory.event(GripperAction::Attach, to);
            }
            segments[k].t_start = t_start;
            segments[k].t_end = trajectory.duration();
            k += 1;
            continue;
        }
        // the moving segments up to the next jaw change are one motion
        let end = (k..segments.len())
            .find(|&i| segments[i].path.len() == 1)
            .unwrap_or(segments.len());
        let stretches: Vec<Stretch> = segments[k..end]
            .iter()
            .map(|s| Stretch {
                path: &s.path,
                settings: &s.settings,
                deviation: segment_deviation(p, s),
            })
            .collect();
        let ends = append_motion(&timing, &mut trajectory, &stretches);
        let mut t = t_start;
        for (s, t_end) in segments[k..end].iter_mut().zip(ends) {
            s.t_start = t;
            s.t_end = t_end;
            t = t_end;
        }
        k = end;
    }
    trajectory
}

/// The corner deviation bound of a segment: `blend_deviation` for the RRT's, and for the
/// Cartesian lines the bound that keeps every point of the arm within `max_deviation` of the
/// line as planned.
fn segment_deviation(p: &Planner, s: &Segment) -> f64 {
    let opts = p.opts;
    match s.kind {
        SegmentKind::ToPreGrasp | SegmentKind::Transfer => opts.blend_deviation,
        _ => s
            .settings
            .iter()
            .map(|set| {
                let v = set.exact_validity(p.world, p.margin);
                deviation_for_distance(opts.max_deviation, v.reach())
            })
            .fold(opts.blend_deviation, f64::min),
    }
}

/// RRT queries per segment before a path the dense re-check refuses counts as a failure.
const RRT_TRIES: u64 = 3;

/// An RRT path from `from` to `to`, planned with `v`, that also passes the final continuous
/// check (see [`Validity::edge_blocked_continuous`]) by `exact` (the same setting's exact
/// checker, [`Setting::exact_validity`]): a path that only it finds blocked (a thin part skimmed
/// between two configurations checked at the planning resolution, or passed too close to
/// certify, as shortcuts pulled tight against an obstacle do) is planned again with the next
/// seed.
fn rrt_verified(
    v: &mut Validity,
    exact: &mut Validity,
    opts: &PlanningOptions,
    from: &[f64],
    to: &[f64],
    seed: u64,
    segment: SegmentKind,
) -> Result<JointPath, PlanError> {
    let mut k = 0;
    loop {
        let (path, _) = rrt_connect(v, opts, from, to, seed.wrapping_add(k))
            .map_err(|e| e.in_segment(segment))?;
        let blocked = path
            .windows(2)
            .find_map(|w| exact.edge_blocked_continuous(&w[0], &w[1], opts.verify_resolution));
        match blocked {
            None => return Ok(path),
            Some(blocked) => {
                k += 1;
                if k == RRT_TRIES {
                    return Err(PlanError::Verification { segment, blocked });
                }
            }
        }
    }
}

/// Which end of the task a grasp configuration is for.
#[derive(Clone, Copy)]
enum End {
    Pick,
    /// The object is held at `hold` (its pose in the TCP frame) since the pick.
    Place {
        hold: Iso,
    },
}

/// The grasp at one end of the task and the Cartesian segments that meet it there.
struct GraspEnd {
    q: Vec<f64>,
    /// The jaw opening away from the grasp: the widest of fully open, half way and the grasp's
    /// clear opening ([`crate::geometry::Gripper::clear_jaw`]) whose approach line plans.
    open: f64,
    /// From the grasp back along the approach axis (approach reversed at the pick, retreat at the
    /// place).
    approach: JointPath,
    /// From the grasp up along world z (lift at the pick, lower reversed at the place).
    depart: JointPath,
    /// The object's pose in the TCP frame while held.
    hold: Iso,
}

/// The first grasp configuration at one end whose Cartesian segments all plan: the given one,
/// or IK solutions nearest `req.start`.
fn pick_end(p: &Planner, req: &PickPlaceRequest, end: End) -> Result<GraspEnd, PlanError> {
    let world = p.world;
    let (name, object, given) = match end {
        End::Pick => ("initial", req.object_init, req.grasp_q_init),
        End::Place { .. } => ("goal", req.object_goal, req.grasp_q_goal),
    };
    let tcp = object * req.grasp.pose;
    // the given configuration first, then every other IK branch: a branch whose approach or
    // lift is blocked does not doom the grasp
    let flange_from_tcp = world.tcp_in_flange().inverse();
    let mut sols = Solutions::new(world.chain.dof());
    let seed = given.unwrap_or(req.start);
    p.ik.solve_into(&world.chain, &(tcp * flange_from_tcp), seed, &mut sols);
    let mut candidates: Vec<Vec<f64>> = given.map(<[f64]>::to_vec).into_iter().collect();
    for q in sols.iter() {
        let same = |c: &Vec<f64>| c.iter().zip(q).all(|(a, b)| (a - b).abs() < 1e-6);
        if !candidates.iter().any(same) {
            candidates.push(q.to_vec());
        }
    }
    // no IK solution at all: unreachable
    first_that_plans(candidates, |q| grasp_end(p, req, end, object, q))
        .unwrap_or(Err(PlanError::GraspUnreachable { pose: name }))
}

/// The first of `tries` that `plan` plans; else the error of the first try. `None` when there
/// is nothing to try.
fn first_that_plans<I, T>(
    tries: impl IntoIterator<Item = I>,
    mut plan: impl FnMut(I) -> Result<T, PlanError>,
) -> Option<Result<T, PlanError>> {
    let mut first = None;
    for t in tries {
        match plan(t) {
            Ok(t) => return Some(Ok(t)),
            Err(e) => {
                first.get_or_insert(e);
            }
        }
    }
    first.map(Err)
}

/// The Cartesian segments at the grasp configuration `q`.
fn grasp_end(
    p: &Planner,
    req: &PickPlaceRequest,
    end: End,
    object: Iso,
    q: Vec<f64>,
) -> Result<GraspEnd, PlanError> {
    let (world, opts) = (p.world, p.opts);
    let width = req.grasp.width;
    let (name, approach_kind, depart_kind) = match end {
        End::Pick => ("initial", SegmentKind::Approach, SegmentKind::Lift),
        End::Place { .. } => ("goal", SegmentKind::Retreat, SegmentKind::Lower),
    };
    let at = |jaw, grasp_clear| Setting {
        jaw,
        load: Load::Resting(object),
        grasp_clear,
    };
    // the grasp and the Cartesian lines keep the gripper at the object, where the spheres (the
    // palm's and the fingers' 15 mm over) can clear next to nothing: the exact check alone
    if let Some(blocked) = at(width, true).exact_validity(world, p.margin).blocked(&q) {
        return Err(PlanError::GraspInvalid {
            pose: name,
            blocked,
        });
    }
    // openings to back out with, widest first: fully open, half way, NEAR_GAP clear of the
    // grasp's width on each side, and the narrowest the grasp is known clear of the object at.
    // Fully open fingers can meet the table (a low side grasp) and the narrowest can scrape a
    // curved surface backing out (at the presets' zero clearance the pads slide along it,
    // which the final continuous check cannot certify); the first opening free at the grasp
    // whose line plans is taken
    let full = world.gripper.as_ref().map_or(width, |g| g.params.jaw_max);
    let preset = world.gripper.as_ref().map_or(width, |g| g.clear_jaw(width));
    let near = (preset + 2.0 * NEAR_GAP).min(full);
    let mut wider = vec![full, (full + preset) / 2.0, near];
    wider.sort_by(|a, b| b.total_cmp(a));
    wider.dedup_by(|a, b| (*a - *b).abs() <= 1e-4);
    let tcp = world.tcp_pose(&q);
    let hold = match end {
        End::Pick => tcp.inverse() * object,
        End::Place { hold } => hold,
    };
    let line = |jaw, d: f64| {
        let back = tcp.rotation * Vector3::new(0.0, 0.0, -d);
        let mut v = at(jaw, false).exact_validity(world, p.margin);
        let path = cartesian_line(&mut v, p.ik, opts, &q, &back)?;
        // the plan's final check of the line, here: an opening whose fingers pass too close to
        // the object to certify gives way to the next
        let verified = path
            .windows(2)
            .find_map(|w| v.edge_blocked_continuous(&w[0], &w[1], opts.verify_resolution));
        match verified {
            Some(blocked) => Err(PlanError::Verification {
                segment: approach_kind,
                blocked,
            }),
            None => Ok(path),
        }
    };
    let openings: Vec<f64> = wider
        .into_iter()
        .filter(|&open| open > preset + 1e-4)
        .filter(|&open| at(open, false).exact_validity(world, p.margin).is_free(&q))
        .chain([preset])
        .collect();
    // every opening at full length first, then shorter lines; the error told is the full
    // line's at the narrowest opening
    let (open, approach) = first_that_plans(opts.line_lengths(opts.approach_distance), |d| {
        let mut last = None;
        for &open in &openings {
            match line(open, d) {
                Ok(path) => return Ok((open, path)),
                Err(e) => last = Some(e),
            }
        }
        Err(last.expect("the clear opening is always tried"))
    })
    .expect("a line is tried at its full length at least")
    .map_err(|e| e.in_segment(approach_kind))?;
    let lifting = Setting {
        jaw: width,
        load: Load::Lifting(hold),
        grasp_clear: true,
    };
    let depart = first_that_plans(opts.line_lengths(opts.depart_distance), |d| {
        let up = Vector3::new(0.0, 0.0, d);
        cartesian_line(
            &mut lifting.exact_validity(world, p.margin),
            p.ik,
            opts,
            &q,
            &up,
        )
    })
    .expect("a line is tried at its full length at least")
    .map_err(|e| e.in_segment(depart_kind))?;
    Ok(GraspEnd {
        q,
        open,
        approach,
        depart,
        hold,
    })
}
