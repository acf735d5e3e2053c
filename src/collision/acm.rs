//! The allowed-collision matrix: robot body pairs that need no checking.
//!
//! As MoveIt's setup assistant does, a pair is exempt when the bodies are adjacent (carried by the
//! same joint frame, or by frames one joint apart), or when they touch in every one of a large
//! random sample of configurations (they are built into each other). Unlike the setup assistant,
//! a pair is exempt as never touching only when it is proven so: the sample picks the candidates
//! (never closer than a clearance), and a branch-and-bound over the joints between the two bodies
//! (`CollisionWorld::proven_apart`) must show that their enclosing shapes cannot touch anywhere
//! within the joint limits, at any jaw opening. A sample alone can miss a sliver of joint space.
//!
//! A MoveIt SRDF's `disable_collisions` pairs are combined with the sampled matrix
//! ([`AllowedCollisions::apply_srdf`]): a pair the SRDF disables is exempt, whatever our sample
//! says (the user's file wins, as in MoveIt); our own exemptions stay on top of it (a pair
//! exempt both ways keeps our reason). A pair the SRDF disables that the sample saw in contact in
//! some but not all configurations gets a warning: the SRDF may hide real collisions. SRDF link
//! names that are not robot bodies of the world (links without geometry, links folded into their
//! parent by a fixed joint, links off the chain) get a warning and are left out. The sampled part
//! is what a cache holds ([`NamedMatrix`], keyed by [`geometry_key`]), so runs with and without an
//! SRDF share it and never mix. This module does no I/O: where a cache lives is the
//! application's choice.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::world::{CollisionQuery, CollisionWorld, touches};
use crate::robot::Srdf;
use crate::validate::{FieldError, count, non_negative};

/// How the matrix is sampled.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AcmOptions {
    /// Random configurations to sample, 0 to [`MAX_ACM_SAMPLES`] (0: none, so only adjacent
    /// pairs are exempt and every other pair is checked).
    pub samples: usize,
    /// A pair that never comes closer than this (metres, >= 0) over the sample is a candidate for
    /// the never-touching exemption, which it gets only when proven (0 tries every pair that
    /// never touched).
    pub clearance: f64,
    /// Boxes of joint space the proof of a never-touching pair may split before the pair is
    /// checked after all (0: no pair is exempt as never touching).
    pub proof_budget: usize,
    /// Seed of the sampler.
    pub seed: u64,
    /// Let the application keep the result in the user's cache folder, keyed by the geometry and
    /// these options (`geometry_key`), so the sampling runs once per robot set-up rather than
    /// once per process.
    pub cache: bool,
}

impl Default for AcmOptions {
    fn default() -> Self {
        Self {
            samples: 10_000,
            clearance: 0.01,
            proof_budget: 20_000,
            seed: 7,
            cache: true,
        }
    }
}

/// The most configurations the matrix may sample (a minute or so of collision checks).
pub const MAX_ACM_SAMPLES: usize = 1_000_000;

impl AcmOptions {
    /// The ranges of the fields' doc comments.
    pub fn validate(&self) -> Result<(), FieldError> {
        count("samples", self.samples, 0, MAX_ACM_SAMPLES)?;
        non_negative("clearance", self.clearance)
    }
}

/// Why a robot pair is exempt.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Reason {
    /// Carried by the same joint frame, or links one joint apart (the gripper: only with the
    /// links fixed to its flange).
    Adjacent,
    /// Touching in every sampled configuration, so a contact says nothing.
    Always,
    /// Proven never to touch (see `CollisionWorld::proven_apart`).
    Never,
    /// Disabled by the robot's SRDF (and by none of ours).
    Srdf,
}

/// Exempt pairs among the world's bodies.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AllowedCollisions {
    n: usize,
    reason: Vec<Option<Reason>>,
    /// Configurations sampled.
    samples: usize,
    /// Pairs `(a, b, count)`, `a < b`, that touched in `count` of the sampled configurations,
    /// `0 < count < samples`: what an SRDF exemption is warned against.
    contacts: Vec<(usize, usize, usize)>,
}

/// A sampled matrix by body name rather than index: what a cache stores, valid for any world
/// whose robot bodies have these names.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NamedMatrix {
    exempt: Vec<(String, String, Reason)>,
    samples: usize,
    contacts: Vec<(String, String, usize)>,
}

impl AllowedCollisions {
    /// Whether bodies `a` and `b` are exempt.
    pub fn allowed(&self, a: usize, b: usize) -> bool {
        a < self.n && b < self.n && self.reason[a * self.n + b].is_some()
    }

    /// Why a pair is exempt (`None`: it is checked).
    pub fn reason(&self, a: usize, b: usize) -> Option<Reason> {
        if a < self.n && b < self.n {
            self.reason[a * self.n + b]
        } else {
            None
        }
    }

    fn set(&mut self, a: usize, b: usize, r: Reason) {
        self.reason[a * self.n + b] = Some(r);
        self.reason[b * self.n + a] = Some(r);
    }

    fn empty(n: usize) -> Self {
        Self {
            n,
            reason: vec![None; n * n],
            ..Self::default()
        }
    }

    /// In how many sampled configurations bodies `a` and `b` touched, when some but not all.
    pub fn partial_contact(&self, a: usize, b: usize) -> Option<usize> {
        let (a, b) = (a.min(b), a.max(b));
        (self.contacts.iter())
            .find(|c| (c.0, c.1) == (a, b))
            .map(|c| c.2)
    }

    /// Exempts the pairs `srdf` disables, on top of ours (see the module doc); returns warnings,
    /// one line each: link names that are not robot bodies of `world`, and disabled pairs the
    /// sample saw in contact.
    pub fn apply_srdf(&mut self, world: &CollisionWorld, srdf: &Srdf) -> Vec<String> {
        let robot: Vec<usize> = world.robot_bodies().collect();
        let index = |name: &str| (robot.iter().copied()).find(|&b| world.body_name(b) == name);
        let mut unknown = std::collections::BTreeSet::new();
        let mut warnings = Vec::new();
        for p in &srdf.disabled {
            let (Some(a), Some(b)) = (index(&p.link1), index(&p.link2)) else {
                for l in [&p.link1, &p.link2] {
                    if index(l).is_none() {
                        unknown.insert(l.as_str());
                    }
                }
                continue;
            };
            if a == b || self.reason(a, b).is_some() {
                continue;
            }
            self.set(a, b, Reason::Srdf);
            if let Some(k) = self.partial_contact(a, b) {
                warnings.push(format!(
                    "{}: disable_collisions {}-{}: the pair touched in {k} of {} sampled \
                     configurations; the SRDF exempts it, which may hide real collisions",
                    srdf.path.display(),
                    p.link1,
                    p.link2,
                    self.samples
                ));
            }
        }
        if !unknown.is_empty() {
            warnings.insert(
                0,
                format!(
                    "{}: disable_collisions names links that are not robot bodies here (no \
                     collision geometry, folded into a parent by a fixed joint, or off the \
                     chain): {}; their pairs are left out",
                    srdf.path.display(),
                    unknown.into_iter().collect::<Vec<_>>().join(", ")
                ),
            );
        }
        warnings
    }

    /// The matrix by body name (see [`NamedMatrix`]).
    pub fn named(&self, world: &CollisionWorld) -> NamedMatrix {
        let name = |b: usize| world.body_name(b).to_string();
        let mut exempt = Vec::new();
        for a in 0..self.n {
            for b in a + 1..self.n {
                if let Some(r) = self.reason(a, b) {
                    exempt.push((name(a), name(b), r));
                }
            }
        }
        NamedMatrix {
            exempt,
            samples: self.samples,
            contacts: (self.contacts.iter())
                .map(|&(a, b, k)| (name(a), name(b), k))
                .collect(),
        }
    }

    /// The matrix `named` holds, over the bodies of `world`; `None` when it names a body the world
    /// does not have.
    pub fn from_named(named: &NamedMatrix, world: &CollisionWorld) -> Option<Self> {
        let index = |name: &str| world.bodies().iter().position(|b| b.name == name);
        let mut acm = Self::empty(world.bodies().len());
        for (a, b, r) in &named.exempt {
            acm.set(index(a)?, index(b)?, *r);
        }
        acm.samples = named.samples;
        for (a, b, k) in &named.contacts {
            let (a, b) = (index(a)?, index(b)?);
            acm.contacts.push((a.min(b), a.max(b), *k));
        }
        acm.contacts.sort_unstable();
        Some(acm)
    }

    /// Samples the matrix for the robot bodies of `world` (see the module's introduction).
    pub fn sample(world: &CollisionWorld, opts: &AcmOptions) -> Self {
        let mut acm = Self::empty(world.bodies().len());
        let robot: Vec<usize> = world.robot_bodies().collect();
        let chain = &world.chain;
        let parent_of = |j: Option<usize>| match j {
            Some(0) | None => None,
            Some(k) => Some(k - 1),
        };
        let mut candidates = Vec::new();
        for (i, &a) in robot.iter().enumerate() {
            for &b in &robot[i + 1..] {
                let (ca, cb) = (world.carrier(a), world.carrier(b));
                // links one joint apart are adjacent; the gripper is adjacent only to the links
                // fixed to the flange it is mounted on
                let links = world.is_link(a) && world.is_link(b);
                let adjacent = ca == cb
                    || (links && ca.is_some() && parent_of(ca) == cb)
                    || (links && cb.is_some() && parent_of(cb) == ca);
                if adjacent {
                    acm.set(a, b, Reason::Adjacent);
                } else {
                    candidates.push((a, b));
                }
            }
        }
        if candidates.is_empty() || opts.samples == 0 {
            return acm;
        }
        let elements =
            |body: usize, placed: &[(usize, parry3d::math::Pose, parry3d::shape::SharedShape)]| {
                placed
                    .iter()
                    .filter(|(b, _, _)| *b == body)
                    .map(|(_, p, s)| (*p, s.clone()))
                    .collect::<Vec<_>>()
            };
        let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
        let mut touching = vec![0usize; candidates.len()];
        let mut near = vec![false; candidates.len()];
        let mut q = vec![0.0; chain.dof()];
        let jaw_range = world
            .gripper
            .as_ref()
            .map(|g| (g.params.jaw_min, g.params.jaw_max))
            .unwrap_or((0.0, 0.0));
        for _ in 0..opts.samples {
            chain.random_config(&mut rng, &mut q);
            let jaw = if jaw_range.1 > jaw_range.0 {
                rng.random_range(jaw_range.0..jaw_range.1)
            } else {
                jaw_range.0
            };
            let placed = world.placed_elements(&CollisionQuery::robot(&q, jaw));
            for (k, &(a, b)) in candidates.iter().enumerate() {
                let (ea, eb) = (elements(a, &placed), elements(b, &placed));
                let hit = ea
                    .iter()
                    .any(|(pa, sa)| eb.iter().any(|(pb, sb)| touches(pa, sa, pb, sb, 0.0)));
                if hit {
                    touching[k] += 1;
                } else if !near[k] && opts.clearance > 0.0 {
                    near[k] = ea.iter().any(|(pa, sa)| {
                        eb.iter()
                            .any(|(pb, sb)| touches(pa, sa, pb, sb, opts.clearance))
                    });
                }
            }
        }
        acm.samples = opts.samples;
        for (k, &(a, b)) in candidates.iter().enumerate() {
            if touching[k] > 0 && touching[k] < opts.samples {
                acm.contacts.push((a.min(b), a.max(b), touching[k]));
            }
            if touching[k] == opts.samples {
                acm.set(a, b, Reason::Always);
            } else if touching[k] == 0 && !near[k] && world.proven_apart(a, b, opts.proof_budget) {
                acm.set(a, b, Reason::Never);
            }
        }
        acm.contacts.sort_unstable();
        acm
    }
}

/// A hash of everything the sampled matrix depends on, a cache's key: the chain, the gripper,
/// every robot shape (through its local box and mass properties, which change with any dimension)
/// and the options, and the version of the contact test (v4: parry's stalled intersections
/// confirmed, which changed the contact counts; v5: the clearance test by a rigorous lower
/// bound of the distance, not parry's, which can overstate). Not the SRDF: a cache holds the
/// sampled matrix only, and [`AllowedCollisions::apply_srdf`] adds the SRDF's pairs after it is
/// read.
pub fn geometry_key(world: &CollisionWorld, opts: &AcmOptions) -> u64 {
    let mut text = format!(
        "v5 {:?} {:?} {:?}",
        world.chain,
        world.gripper,
        (opts.samples, opts.clearance, opts.proof_budget, opts.seed)
    );
    for (body, local, shape) in world.robot_shapes() {
        let aabb = shape.compute_local_aabb();
        let mp = shape.mass_properties(1.0);
        text += &format!("|{} {local:?} {aabb:?} {mp:?}", world.body_name(body));
    }
    crate::hash::fnv1a(text.bytes())
}
