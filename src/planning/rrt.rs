//! RRT-Connect in joint space (Kuffner and LaValle, 2000): two trees, one grown from the start and
//! one from the goal, each extension followed by a greedy connect of the other tree; then random
//! shortcutting and a pass that drops redundant waypoints.
//!
//! Distances are Euclidean over the joint values (radians); edges are checked at the options'
//! joint resolution (by default scaled per joint by its reach,
//! [`Validity::reach_scaled_segments`]), or, when the options give a Cartesian resolution, so
//! that no point of the robot moves farther than it between checks; with `certified_edges` a
//! stretch that the clearance of its ends covers is certified free as a whole instead of
//! sampled ([`Validity::edge_free_certified`]). A seed fixes every random draw, so one seed gives one
//! path (unless the time limit cuts a query short).
//!
//! The trees grow lazily: a new node is checked, the short edge to it is not. Most tree edges
//! never reach the answer (smoothing replaces them by a few long ones), so their checks would be
//! wasted; every edge of the returned path is checked at the resolution when smoothing makes
//! it. Should a tree edge on the found path turn out blocked, the query starts again with every
//! edge checked as it grows.

use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::validity::{Validity, lerp_into, segments};
use super::{PlanError, PlanningOptions};

/// A joint-space path: waypoints joined by straight edges, start first.
pub type JointPath = Vec<Vec<f64>>;

/// What one query cost.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RrtStats {
    /// Samples drawn (0 when the straight edge was free).
    pub iterations: usize,
    /// Tree nodes, both trees together.
    pub nodes: usize,
}

/// A collision-free path from `start` to `goal` for the scene setting `validity` checks.
///
/// With `opts.spheres_decide` the search takes the sphere pre-pass's word and, should it fail,
/// runs again with the exact check deciding. Fails when either end is unusable (the reason
/// names the joint or the touching bodies), or when no path is found within
/// `opts.max_iterations` samples (a search) or `opts.time_limit` seconds (the query).
pub fn rrt_connect(
    validity: &mut Validity,
    opts: &PlanningOptions,
    start: &[f64],
    goal: &[f64],
    seed: u64,
) -> Result<(JointPath, RrtStats), PlanError> {
    opts.validate()?;
    let chain = &validity.world().chain;
    chain.check_config(start)?;
    chain.check_config(goal)?;
    if let Some(b) = validity.blocked(start) {
        return Err(PlanError::StartInvalid(b));
    }
    if let Some(b) = validity.blocked(goal) {
        return Err(PlanError::GoalInvalid(b));
    }
    let edges = Edges {
        spacing: match opts.cartesian_resolution {
            Some(d) => Spacing::Swept(d),
            None if opts.reach_scaled_resolution => Spacing::Scaled(opts.resolution),
            None => Spacing::Joint(opts.resolution),
        },
        certified: opts.certified_edges,
    };
    // the straight edge by the exact check (where the spheres do not clear it): the spheres
    // alone sent 10 of the 171 pairs of the `planning` bench that a straight edge joins into
    // a search
    if edges.free(validity, start, goal) {
        return Ok((vec![start.to_vec(), goal.to_vec()], RrtStats::default()));
    }
    // the spheres decide where they clear both ends (else every edge from an end would fail);
    // a search they fail is run again with the exact check deciding, on the same clock
    let started = Instant::now();
    if opts.spheres_decide
        && validity.spheres_clear(start)
        && validity.spheres_clear(goal)
        && validity.set_spheres_decide(true)
    {
        let found = search(validity, opts, edges, (start, goal), seed, started);
        validity.set_spheres_decide(false);
        if found.is_ok() {
            return found;
        }
    }
    search(validity, opts, edges, (start, goal), seed, started)
}

/// The search of [`rrt_connect`] once its ends are known usable and the straight edge between
/// them blocked: the trees, then the reduction, shortcuts and the redundant-waypoint pass;
/// `opts.time_limit` counts from `started`.
fn search(
    validity: &mut Validity,
    opts: &PlanningOptions,
    edges: Edges,
    (start, goal): (&[f64], &[f64]),
    seed: u64,
    started: Instant,
) -> Result<(JointPath, RrtStats), PlanError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let g = Grow {
        opts,
        edges,
        started,
    };
    let (mut path, mut stats) = g.grow(validity, start, goal, &mut rng, true)?;
    if !reduce(validity, edges, &mut path) {
        let (full, more) = g.grow(validity, start, goal, &mut rng, false)?;
        path = full;
        stats.iterations += more.iterations;
        stats.nodes += more.nodes;
        // every edge of this path is checked already, so the reduction cannot fail
        reduce(validity, edges, &mut path);
    }
    shortcut(validity, opts, edges, &mut path, &mut rng);
    drop_redundant_with(validity, edges, &mut path);
    Ok((path, stats))
}

/// How edges are checked: how finely, and whether by clearance.
#[derive(Debug, Clone, Copy)]
struct Edges {
    spacing: Spacing,
    /// See [`Validity::edge_free_certified`].
    certified: bool,
}

/// How finely edges are checked.
#[derive(Debug, Clone, Copy)]
enum Spacing {
    /// No joint moves more than this (rad) between checks.
    Joint(f64),
    /// No point of the robot moves more than this (m) between checks.
    Swept(f64),
    /// The farthest-reaching joint moves no more than this (rad) between checks, the others
    /// correspondingly more ([`Validity::reach_scaled_segments`]).
    Scaled(f64),
}

impl Edges {
    #[inline]
    fn free(self, v: &mut Validity, a: &[f64], b: &[f64]) -> bool {
        let pieces = match self.spacing {
            Spacing::Joint(r) => segments(a, b, r),
            Spacing::Swept(d) => v.swept_segments(a, b, d),
            Spacing::Scaled(r) => v.reach_scaled_segments(a, b, r),
        };
        if self.certified {
            v.edge_free_certified(a, b, pieces)
        } else {
            v.scan(a, b, pieces)
        }
    }
}

/// Nodes per block of the nearest-neighbour layout.
const LANES: usize = 8;

/// Nodes stored back to back, each with its parent's index; and again in blocks of [`LANES`]
/// nodes, joint by joint, for the nearest search.
struct Tree {
    dof: usize,
    nodes: Vec<f64>,
    parent: Vec<u32>,
    /// Block `k`, joint `j` at `blocks[k * dof + j]`: that joint of nodes `k * LANES ..`; the
    /// lanes past the last node hold infinity, so that they are never nearest.
    blocks: Vec<[f64; LANES]>,
}

impl Tree {
    fn new(root: &[f64]) -> Self {
        let mut t = Self {
            dof: root.len(),
            nodes: Vec::new(),
            parent: Vec::new(),
            blocks: Vec::new(),
        };
        t.push(root, 0);
        t
    }

    fn len(&self) -> usize {
        self.parent.len()
    }

    fn node(&self, i: usize) -> &[f64] {
        &self.nodes[i * self.dof..(i + 1) * self.dof]
    }

    fn push(&mut self, q: &[f64], parent: usize) -> usize {
        let i = self.len();
        self.nodes.extend_from_slice(q);
        self.parent.push(parent as u32);
        if i.is_multiple_of(LANES) {
            self.blocks
                .extend(std::iter::repeat_n([f64::INFINITY; LANES], self.dof));
        }
        let block = (i / LANES) * self.dof;
        for (j, &v) in q.iter().enumerate() {
            self.blocks[block + j][i % LANES] = v;
        }
        i
    }

    /// Linear search, [`LANES`] nodes at a time so that the distances vectorise; the first of
    /// equally near nodes wins, as in a plain scan. Most tabletop queries grow a few hundred
    /// nodes; a k-d tree built as nodes arrive was slower even on the hard queries (thousands of
    /// nodes), since the straight chains that connect adds make it degenerate. On a CPU with AVX
    /// the same scan runs four lanes to an instruction instead of two (the same sums in the same
    /// order, so the same answer).
    fn nearest(&self, q: &[f64]) -> usize {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: this CPU has AVX
            return unsafe { self.nearest_avx(q) };
        }
        self.nearest_scan(q)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn nearest_avx(&self, q: &[f64]) -> usize {
        self.nearest_scan(q)
    }

    /// The scan of [`Tree::nearest`]. A block is left after half the joints when each of its
    /// partial sums is already no nearer than the best (the rest only adds to them).
    #[inline(always)]
    fn nearest_scan(&self, q: &[f64]) -> usize {
        let half = self.dof / 2;
        let mut best = (0, f64::INFINITY);
        'blocks: for (k, block) in self.blocks.chunks_exact(self.dof).enumerate() {
            let mut d = [0.0; LANES];
            for (j, (lanes, &x)) in block.iter().zip(q).enumerate() {
                if j == half && d.iter().all(|&d| d >= best.1) {
                    continue 'blocks;
                }
                for (d, &v) in d.iter_mut().zip(lanes) {
                    let e = v - x;
                    *d += e * e;
                }
            }
            if d.iter().any(|&d| d < best.1) {
                for (l, &d) in d.iter().enumerate() {
                    if d < best.1 {
                        best = (k * LANES + l, d);
                    }
                }
            }
        }
        best.0
    }

    /// Configurations from node `i` back to the root.
    fn branch(&self, mut i: usize) -> JointPath {
        let mut out = vec![self.node(i).to_vec()];
        while i != 0 {
            i = self.parent[i] as usize;
            out.push(self.node(i).to_vec());
        }
        out
    }
}

/// How an extension ended.
enum Step {
    Trapped,
    Advanced(usize),
    Reached(usize),
}

/// What growing the trees reads.
struct Grow<'o> {
    opts: &'o PlanningOptions,
    edges: Edges,
    started: Instant,
}

impl Grow<'_> {
    /// Grows the trees until they meet; the path runs through their meeting node. `lazy`: tree
    /// edges are not checked, only the nodes.
    fn grow(
        &self,
        v: &mut Validity,
        start: &[f64],
        goal: &[f64],
        rng: &mut ChaCha8Rng,
        lazy: bool,
    ) -> Result<(JointPath, RrtStats), PlanError> {
        let (opts, started) = (self.opts, self.started);
        let chain = &v.world().chain;
        let (mut a, mut b) = (Tree::new(start), Tree::new(goal));
        // whether `a` is the start tree (the trees swap roles every iteration)
        let mut a_is_start = true;
        let mut sample = vec![0.0; start.len()];
        let mut target = vec![0.0; start.len()];
        let mut new = Vec::with_capacity(start.len());
        for it in 0..opts.max_iterations {
            if it % 16 == 0 && started.elapsed().as_secs_f64() > opts.time_limit {
                return Err(PlanError::TimeLimit {
                    seconds: opts.time_limit,
                    iterations: it,
                });
            }
            if rng.random::<f64>() < opts.goal_bias {
                sample.copy_from_slice(b.node(0));
            } else {
                chain.random_config(rng, &mut sample);
            }
            let near = a.nearest(&sample);
            let i = match self.extend(v, &mut a, near, &sample, &mut new, lazy) {
                Step::Trapped => None,
                Step::Advanced(i) | Step::Reached(i) => Some(i),
            };
            if let Some(i) = i {
                target.copy_from_slice(a.node(i));
                let mut from = b.nearest(&target);
                loop {
                    match self.extend(v, &mut b, from, &target, &mut new, lazy) {
                        Step::Advanced(j) => from = j,
                        Step::Trapped => break,
                        Step::Reached(j) => {
                            let stats = RrtStats {
                                iterations: it + 1,
                                nodes: a.len() + b.len(),
                            };
                            // node j of b repeats node i of a
                            let mut path = a.branch(i);
                            path.reverse();
                            path.extend(b.branch(b.parent[j] as usize));
                            if !a_is_start {
                                path.reverse();
                            }
                            return Ok((path, stats));
                        }
                    }
                }
            }
            std::mem::swap(&mut a, &mut b);
            a_is_start = !a_is_start;
        }
        Err(PlanError::IterationLimit {
            iterations: opts.max_iterations,
        })
    }

    /// One step of at most `opts.step` from node `from` towards `target`; the edge to it is checked
    /// unless `lazy`.
    fn extend(
        &self,
        v: &mut Validity,
        tree: &mut Tree,
        from: usize,
        target: &[f64],
        new: &mut Vec<f64>,
        lazy: bool,
    ) -> Step {
        let opts = self.opts;
        let near = tree.node(from);
        let d = dist2(near, target).sqrt();
        let reached = d <= opts.step;
        if reached {
            new.clear();
            new.extend_from_slice(target);
        } else {
            lerp_into(near, target, opts.step / d, new);
        }
        if !v.is_free(new) || !(lazy || self.edges.free(v, near, new)) {
            return Step::Trapped;
        }
        let i = tree.push(new, from);
        if reached {
            Step::Reached(i)
        } else {
            Step::Advanced(i)
        }
    }
}

/// Replaces a tree path by a few long checked edges: from each anchor, the farthest of the
/// waypoints tried (the last, then halfway there, halving again) that a free edge reaches. False
/// when even the edge to the next waypoint is blocked (a lazy tree edge that is not free). The
/// path's own ends are not tried together: the query grew trees because that edge is blocked.
fn reduce(v: &mut Validity, edges: Edges, path: &mut JointPath) -> bool {
    let mut out = vec![path[0].clone()];
    let mut a = 0;
    while a + 1 < path.len() {
        let last = path.len() - 1;
        let mut j = if a == 0 && last > 1 { last / 2 } else { last };
        while !edges.free(v, &path[a], &path[j]) {
            if j == a + 1 {
                return false;
            }
            j = a + (j - a) / 2;
        }
        out.push(path[j].clone());
        a = j;
    }
    *path = out;
    true
}

/// Random shortcuts: two points drawn uniformly along the path's length, joined by a straight
/// edge when it is free and would shorten the path by at least `opts.shortcut_min_gain` of its
/// length.
fn shortcut(
    v: &mut Validity,
    opts: &PlanningOptions,
    edges: Edges,
    path: &mut JointPath,
    rng: &mut ChaCha8Rng,
) {
    let mut lengths = Vec::new();
    let (mut p1, mut p2) = (Vec::new(), Vec::new());
    for _ in 0..opts.shortcut_iterations {
        if path.len() < 3 {
            return;
        }
        lengths.clear();
        lengths.push(0.0);
        for w in path.windows(2) {
            lengths.push(lengths[lengths.len() - 1] + dist2(&w[0], &w[1]).sqrt());
        }
        let total = lengths[lengths.len() - 1];
        let (mut t1, mut t2) = (rng.random::<f64>() * total, rng.random::<f64>() * total);
        if t1 > t2 {
            std::mem::swap(&mut t1, &mut t2);
        }
        let i = point_at(path, &lengths, t1, &mut p1);
        let j = point_at(path, &lengths, t2, &mut p2);
        // within one edge there is nothing to gain; across two that meet at a shallow angle,
        // too little to pay for checking the edge
        let gain = (t2 - t1) - dist2(&p1, &p2).sqrt();
        if j <= i
            || gain < opts.shortcut_min_gain * total
            || !v.is_free(&p1)
            || !v.is_free(&p2)
            || !edges.free(v, &p1, &p2)
        {
            continue;
        }
        let tail = path.split_off(j + 1);
        path.truncate(i + 1);
        path.push(p1.clone());
        path.push(p2.clone());
        path.extend(tail);
    }
}

/// The point at arc length `t` into `out`; returns the index of the edge it lies on.
fn point_at(path: &JointPath, lengths: &[f64], t: f64, out: &mut Vec<f64>) -> usize {
    let i = lengths
        .partition_point(|&l| l <= t)
        .saturating_sub(1)
        .min(path.len() - 2);
    let span = lengths[i + 1] - lengths[i];
    let s = if span > 0.0 {
        ((t - lengths[i]) / span).clamp(0.0, 1.0)
    } else {
        0.0
    };
    lerp_into(&path[i], &path[i + 1], s, out);
    i
}

fn drop_redundant_with(v: &mut Validity, edges: Edges, path: &mut JointPath) {
    let mut i = 1;
    while i + 1 < path.len() {
        if edges.free(v, &path[i - 1], &path[i + 1]) {
            path.remove(i);
        } else {
            i += 1;
        }
    }
}

#[inline]
fn dist2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first node of least distance, by a plain scan.
    fn plain_nearest(t: &Tree, q: &[f64]) -> usize {
        let mut best = (0, f64::INFINITY);
        for i in 0..t.len() {
            let d = dist2(t.node(i), q);
            if d < best.1 {
                best = (i, d);
            }
        }
        best.0
    }

    #[test]
    fn the_nearest_node_is_the_plain_scans_ties_included() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for dof in [1, 2, 6, 7] {
            let mut point = || -> Vec<f64> {
                // a coarse grid, so that equal distances and repeated nodes occur
                (0..dof)
                    .map(|_| rng.random_range(-4..=4) as f64 * 0.25)
                    .collect()
            };
            let mut t = Tree::new(&point());
            for n in 1..300 {
                let q = point();
                t.push(&q, n / 2);
                for _ in 0..4 {
                    let q = point();
                    assert_eq!(t.nearest(&q), plain_nearest(&t, &q), "dof {dof}, {n} nodes");
                    assert_eq!(t.nearest_scan(&q), plain_nearest(&t, &q));
                }
            }
        }
    }
}
