//! The search for sequences of pick-and-place moves through intermediate poses, fewest
//! regrasps first: breadth by the number of intermediate poses (1, then 2), each sequence's
//! moves with a grasp verified at both of their poses.
//!
//! Poses are numbered: 0 the initial pose, 1 the goal, `2 + i` intermediate candidate `i`.
//! [`Guided`] ranks the sequences of each length by the energy model, the sum along the
//! sequence of each move's lowest joint energy E(T_a, g) + E(T_b, g) (as J ranks one pose pair),
//! and verifies only the best few; [`Analytic`] labels every grasp at every pose it reaches
//! (method A at each), candidates in the order drawn.

use super::verify::Verifier;
use crate::math::Iso;

/// The initial pose's number.
pub const INIT: usize = 0;
/// The goal pose's number.
pub const GOAL: usize = 1;

/// A move's grasps verified at both of its poses, in the order to plan them, with their
/// configurations at the two poses.
pub type Move = Vec<(u32, Vec<f64>, Vec<f64>)>;

/// A verified sequence: poses from the initial to the goal, and one move between each two.
#[derive(Debug, Clone, PartialEq)]
pub struct Sequence {
    /// Pose numbers, [`INIT`] first and [`GOAL`] last.
    pub nodes: Vec<usize>,
    /// The grasps of move `k`, from `nodes[k]` to `nodes[k + 1]`.
    pub moves: Vec<Move>,
}

impl Sequence {
    /// Intermediate placements: the times the object is put down and grasped again.
    pub fn regrasps(&self) -> usize {
        self.nodes.len() - 2
    }
}

/// The energies of grasps at poses, one list per pose: every grasp's (in id order) when the ids
/// are `None`, else those grasps' in that order; or why the poses cannot be scored.
pub type Scorer<'e> = dyn FnMut(&[Iso], Option<&[u32]>) -> Result<Vec<Vec<f32>>, String> + 'e;

/// A search that hands out verified sequences one at a time, fewest regrasps first.
pub trait Search {
    /// The next verified sequence over `poses` (numbered as the module says) with at most
    /// `max_steps` intermediate poses, checked with `v`; `None` when there is none left to
    /// try.
    fn next(
        &mut self,
        v: &mut Verifier,
        poses: &[Iso],
        max_steps: usize,
    ) -> Result<Option<Sequence>, String>;
}

/// The energy-guided search: per number of regrasps, the sequences by summed energy, the best
/// `verify` of them verified analytically; each move's grasps by joint energy, at most
/// `grasps_per_edge` of them.
pub struct Guided<F> {
    score: F,
    verify: usize,
    per_edge: usize,
    top: usize,
    /// Energies per pose, every grasp (infinite where not scored).
    energies: Vec<Vec<f32>>,
    /// Whether each pose has been scored at every grasp.
    whole: Vec<bool>,
    level: usize,
    ranked: Vec<Vec<usize>>,
    cursor: usize,
}

impl<F> Guided<F>
where
    F: FnMut(&[Iso], Option<&[u32]>) -> Result<Vec<Vec<f32>>, String>,
{
    /// A search scoring with `score` (see [`Scorer`]); see [`super::RegraspOptions`] for the
    /// counts.
    pub fn new(score: F, opts: &super::RegraspOptions) -> Self {
        Self {
            score,
            verify: opts.verify,
            per_edge: opts.grasps_per_edge,
            top: opts.top_grasps,
            energies: Vec::new(),
            whole: Vec::new(),
            level: 0,
            ranked: Vec::new(),
            cursor: 0,
        }
    }

    /// Scores the poses of the next level (every candidate at the grasps lowest at the initial
    /// or the goal pose for one regrasp, every candidate at every grasp for two) and ranks its
    /// sequences.
    fn enter(&mut self, level: usize, poses: &[Iso], grasps: usize) -> Result<(), String> {
        let n = poses.len();
        if self.energies.is_empty() {
            let ends = (self.score)(&poses[..2], None)?;
            self.energies = vec![vec![f32::INFINITY; grasps]; n];
            self.whole = vec![false; n];
            for (k, e) in ends.into_iter().enumerate() {
                self.energies[k] = e;
                self.whole[k] = true;
            }
        }
        let others = &poses[2..];
        if level == 1 {
            let mut rows: Vec<u32> = lowest(&self.energies[INIT], self.top)
                .into_iter()
                .chain(lowest(&self.energies[GOAL], self.top))
                .collect();
            rows.sort_unstable();
            rows.dedup();
            let scored = (self.score)(others, Some(&rows))?;
            for (k, e) in scored.into_iter().enumerate() {
                for (&g, v) in rows.iter().zip(e) {
                    self.energies[2 + k][g as usize] = v;
                }
            }
        } else {
            let todo: Vec<usize> = (2..n).filter(|&k| !self.whole[k]).collect();
            let ps: Vec<Iso> = todo.iter().map(|&k| poses[k]).collect();
            let scored = if ps.is_empty() {
                Vec::new()
            } else {
                (self.score)(&ps, None)?
            };
            for (k, e) in todo.into_iter().zip(scored) {
                self.energies[k] = e;
                self.whole[k] = true;
            }
        }
        let e = &self.energies;
        let edge = |a: usize, b: usize| joint_min(&e[a], &e[b]);
        let mut scored: Vec<(f32, Vec<usize>)> = if level == 1 {
            (2..n)
                .map(|p| (edge(INIT, p) + edge(p, GOAL), vec![INIT, p, GOAL]))
                .collect()
        } else {
            let from: Vec<f32> = (0..n).map(|p| edge(INIT, p)).collect();
            let to: Vec<f32> = (0..n).map(|p| edge(p, GOAL)).collect();
            let mut v = Vec::new();
            for (p, f) in from.iter().enumerate().skip(2) {
                for (q, t) in to.iter().enumerate().skip(2).filter(|&(q, _)| q != p) {
                    v.push((f + edge(p, q) + t, vec![INIT, p, q, GOAL]));
                }
            }
            v
        };
        scored.retain(|(s, _)| s.is_finite());
        scored.sort_by(|a, b| a.0.total_cmp(&b.0).then_with(|| a.1.cmp(&b.1)));
        self.ranked = scored
            .into_iter()
            .take(self.verify)
            .map(|(_, s)| s)
            .collect();
        self.level = level;
        self.cursor = 0;
        Ok(())
    }

    /// Move `a` -> `b`: its first grasp by joint energy (of the `per_edge` lowest) that
    /// verifies at both poses.
    fn verify_move(&self, v: &mut Verifier, poses: &[Iso], a: usize, b: usize) -> Option<Move> {
        let (ea, eb) = (&self.energies[a], &self.energies[b]);
        let mut order: Vec<u32> = (0..ea.len() as u32)
            .filter(|&g| (ea[g as usize] + eb[g as usize]).is_finite())
            .collect();
        let joint = |g: u32| ea[g as usize] + eb[g as usize];
        order.sort_by(|&x, &y| joint(x).total_cmp(&joint(y)).then(x.cmp(&y)));
        order.into_iter().take(self.per_edge).find_map(|g| {
            v.both((a, &poses[a]), (b, &poses[b]), g)
                .map(|(qa, qb)| vec![(g, qa, qb)])
        })
    }
}

impl<F> Search for Guided<F>
where
    F: FnMut(&[Iso], Option<&[u32]>) -> Result<Vec<Vec<f32>>, String>,
{
    fn next(
        &mut self,
        v: &mut Verifier,
        poses: &[Iso],
        max_steps: usize,
    ) -> Result<Option<Sequence>, String> {
        loop {
            if self.cursor >= self.ranked.len() {
                let level = self.level + 1;
                if level > max_steps || poses.len() < level + 2 {
                    return Ok(None);
                }
                self.enter(level, poses, v.grasps())?;
                continue;
            }
            let nodes = self.ranked[self.cursor].clone();
            self.cursor += 1;
            let moves: Option<Vec<Move>> = nodes
                .windows(2)
                .map(|w| self.verify_move(v, poses, w[0], w[1]))
                .collect();
            if let Some(moves) = moves {
                return Ok(Some(Sequence { nodes, moves }));
            }
        }
    }
}

/// The analytic-only search: method A at every pose it reaches, candidates in the order
/// drawn; one regrasp through each candidate in turn, then two through each ordered pair.
#[derive(Default)]
pub struct Analytic {
    labels: Vec<Option<Vec<bool>>>,
    level: usize,
    cursor: usize,
}

impl Analytic {
    fn label(&mut self, v: &mut Verifier, poses: &[Iso], k: usize) -> &[bool] {
        if self.labels.len() < poses.len() {
            self.labels.resize(poses.len(), None);
        }
        if self.labels[k].is_none() {
            self.labels[k] = Some(v.label(k, &poses[k]));
        }
        self.labels[k].as_deref().expect("just labelled")
    }

    /// The grasps feasible at both `a` and `b` (both labelled), id order.
    fn shared(&self, v: &Verifier, a: usize, b: usize) -> Move {
        let (la, lb) = (
            self.labels[a].as_ref().expect("labelled"),
            self.labels[b].as_ref().expect("labelled"),
        );
        (0..la.len())
            .filter(|&g| la[g] && lb[g])
            .map(|g| {
                let g = g as u32;
                let q = |k| {
                    v.known(k, g)
                        .expect("feasible grasps have configurations")
                        .to_vec()
                };
                (g, q(a), q(b))
            })
            .collect()
    }
}

impl Search for Analytic {
    fn next(
        &mut self,
        v: &mut Verifier,
        poses: &[Iso],
        max_steps: usize,
    ) -> Result<Option<Sequence>, String> {
        let n = poses.len();
        if self.level == 0 {
            self.label(v, poses, INIT);
            self.label(v, poses, GOAL);
            self.level = 1;
        }
        if self.level == 1 && max_steps >= 1 {
            while self.cursor < n.saturating_sub(2) {
                let p = 2 + self.cursor;
                self.cursor += 1;
                self.label(v, poses, p);
                let (a, b) = (self.shared(v, INIT, p), self.shared(v, p, GOAL));
                if !a.is_empty() && !b.is_empty() {
                    return Ok(Some(Sequence {
                        nodes: vec![INIT, p, GOAL],
                        moves: vec![a, b],
                    }));
                }
            }
            self.level = 2;
            self.cursor = 0;
        }
        if max_steps < 2 {
            return Ok(None);
        }
        // every candidate is labelled by now: the ordered pairs in turn
        let m = n.saturating_sub(2);
        while self.cursor < m * m {
            let (p, q) = (2 + self.cursor / m, 2 + self.cursor % m);
            self.cursor += 1;
            if p == q {
                continue;
            }
            let moves = [(INIT, p), (p, q), (q, GOAL)].map(|(a, b)| self.shared(v, a, b));
            if moves.iter().all(|m| !m.is_empty()) {
                return Ok(Some(Sequence {
                    nodes: vec![INIT, p, q, GOAL],
                    moves: moves.into(),
                }));
            }
        }
        Ok(None)
    }
}

/// Two searches level by level: at each number of regrasps the first one's sequences, then the
/// second one's, before either goes on to more regrasps (the energy-guided search, then the
/// analytic one over what is left: a guided search's misses cost time, never a regrasp more).
pub struct Then<A, B> {
    first: A,
    second: B,
    /// The number of regrasps searched now, and whether the second search has taken over.
    level: usize,
    second_turn: bool,
}

impl<A, B> Then<A, B> {
    /// `first`, then `second`, at each number of regrasps.
    pub fn new(first: A, second: B) -> Self {
        Self {
            first,
            second,
            level: 1,
            second_turn: false,
        }
    }
}

impl<A: Search, B: Search> Search for Then<A, B> {
    fn next(
        &mut self,
        v: &mut Verifier,
        poses: &[Iso],
        max_steps: usize,
    ) -> Result<Option<Sequence>, String> {
        while self.level <= max_steps {
            let found = if self.second_turn {
                self.second.next(v, poses, self.level)?
            } else {
                self.first.next(v, poses, self.level)?
            };
            match found {
                Some(s) => return Ok(Some(s)),
                None if !self.second_turn => self.second_turn = true,
                None => {
                    self.level += 1;
                    self.second_turn = false;
                }
            }
        }
        Ok(None)
    }
}

/// The fewest intermediate poses any sequence over `poses` (numbered as the module says)
/// needs, every grasp checked at every pose (exhaustive, breadth first over the whole
/// graph): 0 when the initial and goal poses share a grasp; `None` when no sequence connects
/// them.
pub fn fewest_regrasps(v: &mut Verifier, poses: &[Iso]) -> Option<usize> {
    let labels: Vec<Vec<bool>> = (0..poses.len()).map(|k| v.label(k, &poses[k])).collect();
    let linked = |a: usize, b: usize| labels[a].iter().zip(&labels[b]).any(|(x, y)| *x && *y);
    let mut depth = vec![usize::MAX; poses.len()];
    depth[INIT] = 0;
    let mut frontier = vec![INIT];
    while !frontier.is_empty() {
        let mut next = Vec::new();
        for &a in &frontier {
            for b in 0..poses.len() {
                if depth[b] == usize::MAX && linked(a, b) {
                    depth[b] = depth[a] + 1;
                    next.push(b);
                }
            }
        }
        frontier = next;
    }
    (depth[GOAL] != usize::MAX).then(|| depth[GOAL] - 1)
}

/// The `k` grasps of lowest energy (ties by id), finite ones only.
fn lowest(e: &[f32], k: usize) -> Vec<u32> {
    let mut ids: Vec<u32> = (0..e.len() as u32)
        .filter(|&g| e[g as usize].is_finite())
        .collect();
    ids.sort_by(|&a, &b| e[a as usize].total_cmp(&e[b as usize]).then(a.cmp(&b)));
    ids.truncate(k);
    ids
}

/// The lowest joint energy E_a(g) + E_b(g) over the grasps (infinite when none is scored at
/// both).
fn joint_min(a: &[f32], b: &[f32]) -> f32 {
    a.iter()
        .zip(b)
        .map(|(x, y)| x + y)
        .fold(f32::INFINITY, f32::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lowest_keeps_the_k_smallest_finite_by_id_on_ties() {
        let e = [0.5, f32::INFINITY, -1.0, 0.5, 2.0];
        assert_eq!(lowest(&e, 3), vec![2, 0, 3]);
        assert_eq!(lowest(&e, 9), vec![2, 0, 3, 4]);
    }

    #[test]
    fn the_joint_minimum_skips_grasps_scored_at_one_pose_only() {
        let inf = f32::INFINITY;
        assert_eq!(joint_min(&[1.0, -3.0, inf], &[inf, 1.0, -9.0]), -2.0);
        assert_eq!(joint_min(&[inf], &[0.0]), inf);
    }
}
