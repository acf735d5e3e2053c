//! The analytic check of a grasp at an object pose (the gripper screen, IK, the robot's
//! collision check, as method A makes it), kept per (pose, grasp) and counted.

use std::collections::HashMap;

use rayon::prelude::*;

use crate::collision::Scratch;
use crate::feasibility::{Checker, RobotVerdict};
use crate::math::Iso;
use crate::robot::Solutions;
use crate::selection::Candidate;

/// Checks spent: IK solves and collision checks (a gripper screen or one robot configuration
/// each).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Checks {
    /// IK solves.
    pub ik: u64,
    /// Collision checks: gripper screens and robot configurations.
    pub collision: u64,
}

impl Checks {
    /// IK solves and collision checks together.
    pub fn total(&self) -> u64 {
        self.ik + self.collision
    }

    fn add(&mut self, o: Checks) {
        self.ik += o.ik;
        self.collision += o.collision;
    }
}

/// One grasp at one pose, checked: its collision-free configuration, if it has one, and what the
/// check spent.
fn reach(
    checker: &Checker,
    object: &Iso,
    c: &Candidate,
    scratch: &mut Scratch,
) -> (Option<Vec<f64>>, Checks) {
    let tcp = object * c.pose;
    let mut spent = Checks {
        ik: 0,
        collision: 1,
    };
    if checker.screen(&tcp, c.jaw, Some(object), c.clear).is_some() {
        return (None, spent);
    }
    let mut solutions = Solutions::new(checker.world.chain.dof());
    checker.solve(&tcp, &mut solutions);
    spent.ik += 1;
    let verdict = checker.check_robot(&solutions, c.jaw, Some(*object), c.clear, scratch);
    match verdict {
        RobotVerdict::Free { index } => {
            spent.collision += index as u64 + 1;
            (solutions.iter().nth(index).map(<[f64]>::to_vec), spent)
        }
        RobotVerdict::Blocked(_) => {
            spent.collision += solutions.len() as u64;
            (None, spent)
        }
        RobotVerdict::Unreachable => (None, spent),
    }
}

/// The checks of one task's poses (numbered by the caller), each (pose, grasp) checked once.
pub struct Verifier<'a> {
    checker: Checker<'a>,
    grasps: &'a [Candidate],
    known: HashMap<(usize, u32), Option<Vec<f64>>>,
    scratch: Scratch,
    /// What the checks have spent so far.
    pub spent: Checks,
}

impl<'a> Verifier<'a> {
    /// A verifier of `grasps` (by id) with `checker`.
    pub fn new(checker: Checker<'a>, grasps: &'a [Candidate]) -> Self {
        Self {
            checker,
            grasps,
            known: HashMap::new(),
            scratch: Scratch::default(),
            spent: Checks::default(),
        }
    }

    /// Grasp candidates, the ids `0..len`.
    pub fn grasps(&self) -> usize {
        self.grasps.len()
    }

    /// The configuration that holds grasp `g` with the object at pose `node`, `pose` (world
    /// frame), if one is collision-free.
    pub fn reach(&mut self, node: usize, pose: &Iso, g: u32) -> Option<&[f64]> {
        if !self.known.contains_key(&(node, g)) {
            let (q, spent) = reach(
                &self.checker,
                pose,
                &self.grasps[g as usize],
                &mut self.scratch,
            );
            self.spent.add(spent);
            self.known.insert((node, g), q);
        }
        self.known[&(node, g)].as_deref()
    }

    /// Grasp `g` at both poses `(a, pa)` and `(b, pb)`: its configurations, checked at `a`
    /// first (at `b` only when `a` passes).
    pub fn both(
        &mut self,
        (a, pa): (usize, &Iso),
        (b, pb): (usize, &Iso),
        g: u32,
    ) -> Option<(Vec<f64>, Vec<f64>)> {
        let qa = self.reach(a, pa, g)?.to_vec();
        let qb = self.reach(b, pb, g)?.to_vec();
        Some((qa, qb))
    }

    /// Every grasp at pose `node` (method A), checked in parallel: which are feasible.
    pub fn label(&mut self, node: usize, pose: &Iso) -> Vec<bool> {
        let todo: Vec<u32> = (0..self.grasps.len() as u32)
            .filter(|g| !self.known.contains_key(&(node, *g)))
            .collect();
        let (checker, grasps) = (&self.checker, self.grasps);
        let done: Vec<(u32, Option<Vec<f64>>, Checks)> = todo
            .par_iter()
            .map_init(Scratch::default, |scratch, &g| {
                let (q, spent) = reach(checker, pose, &grasps[g as usize], scratch);
                (g, q, spent)
            })
            .collect();
        for (g, q, spent) in done {
            self.spent.add(spent);
            self.known.insert((node, g), q);
        }
        (0..self.grasps.len() as u32)
            .map(|g| self.known[&(node, g)].is_some())
            .collect()
    }

    /// The configuration already found for grasp `g` at pose `node`.
    pub fn known(&self, node: usize, g: u32) -> Option<&[f64]> {
        self.known.get(&(node, g))?.as_deref()
    }
}
