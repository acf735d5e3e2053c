//! Straight-line TCP motions (approach, lift, lower, retreat): IK at every Cartesian step along
//! the line, each solution the one nearest the previous configuration, with continuity checks
//! between steps so that the arm neither jumps nor flips to another IK branch.

use nalgebra::{Translation3, Vector3};

use super::rrt::JointPath;
use super::validity::{Validity, lerp_into};
use super::{PlanError, PlanningOptions};
use crate::robot::{IkSolver, Solutions};

/// Halvings of a Cartesian step where its joint motion is too large to accept at once: a
/// motion that is fast but continuous (near a wrist singularity) shrinks with the step and is
/// accepted in pieces; a jump to another IK branch does not shrink, and is refused.
const MAX_HALVINGS: u32 = 3;

/// The configurations that move the TCP from where it is at `q0` by `displacement` (world
/// frame, metres) with its orientation held, `q0` first.
///
/// IK is solved every `opts.cartesian_step` metres. Between two solves no joint may move more
/// than `opts.max_joint_jump`, the TCP at the joint-space midpoint may not stray more than
/// `opts.max_deviation` from the line (a branch flip does), and the joint-space edge must be free
/// at `opts.resolution` for the scene setting `validity` checks. A step that breaks the first two
/// is halved (up to three times) before it is refused.
pub fn cartesian_line(
    validity: &mut Validity,
    ik: &IkSolver,
    opts: &PlanningOptions,
    q0: &[f64],
    displacement: &Vector3<f64>,
) -> Result<JointPath, PlanError> {
    let world = validity.world();
    let chain = &world.chain;
    chain.check_config(q0)?;
    let steps = ((displacement.norm() / opts.cartesian_step).ceil() as usize).max(1);
    if let Some(blocked) = validity.blocked(q0) {
        return Err(PlanError::CartesianBlocked {
            step: 0,
            steps,
            blocked,
        });
    }
    let mut line = Line {
        ik,
        opts,
        displacement,
        tcp0: world.tcp_pose(q0),
        steps,
        sols: Solutions::new(chain.dof()),
        path: vec![q0.to_vec()],
    };
    for step in 1..=steps {
        let s = |k: usize| k as f64 / steps as f64;
        line.advance(validity, step, s(step - 1), s(step), 0)?;
    }
    Ok(line.path)
}

/// A Cartesian line being followed.
struct Line<'a> {
    ik: &'a IkSolver,
    opts: &'a PlanningOptions,
    displacement: &'a Vector3<f64>,
    tcp0: crate::math::Iso,
    steps: usize,
    sols: Solutions,
    path: JointPath,
}

impl Line<'_> {
    /// The TCP at fraction `s` of the line.
    fn along(&self, s: f64) -> crate::math::Iso {
        Translation3::from(self.displacement * s) * self.tcp0
    }

    /// Extends the path from fraction `s0` (its last configuration) to `s1`, within nominal
    /// step `step`, halving the interval `depth` times so far.
    fn advance(
        &mut self,
        validity: &mut Validity,
        step: usize,
        s0: f64,
        s1: f64,
        depth: u32,
    ) -> Result<(), PlanError> {
        let world = validity.world();
        let (chain, opts, steps) = (&world.chain, self.opts, self.steps);
        let prev = self.path.last().expect("the path starts at q0").clone();
        let target = self.along(s1) * world.tcp_in_flange().inverse();
        self.ik.solve_into(chain, &target, &prev, &mut self.sols);
        if self.sols.is_empty() {
            return Err(PlanError::CartesianUnreachable { step, steps });
        }
        // solutions come nearest the seed first
        let q = self.sols.get(0).to_vec();
        let jump = chain
            .joints
            .iter()
            .zip(q.iter().zip(&prev))
            .map(|(j, (a, b))| (j, (a - b).abs()))
            .find(|(_, d)| *d > opts.max_joint_jump);
        let mut mid = Vec::with_capacity(chain.dof());
        lerp_into(&prev, &q, 0.5, &mut mid);
        let expected = self.along((s0 + s1) / 2.0).translation.vector;
        let deviation = (world.tcp_pose(&mid).translation.vector - expected).norm();
        if (jump.is_some() || deviation > opts.max_deviation) && depth < MAX_HALVINGS {
            let half = (s0 + s1) / 2.0;
            self.advance(validity, step, s0, half, depth + 1)?;
            return self.advance(validity, step, half, s1, depth + 1);
        }
        if let Some((j, jump)) = jump {
            return Err(PlanError::JointJump {
                step,
                steps,
                joint: j.name.clone(),
                jump,
                bound: opts.max_joint_jump,
            });
        }
        if deviation > opts.max_deviation {
            return Err(PlanError::Deviation {
                step,
                steps,
                deviation,
            });
        }
        let blocked = validity
            .blocked(&q)
            .or_else(|| validity.edge_blocked(&prev, &q, opts.resolution));
        if let Some(blocked) = blocked {
            return Err(PlanError::CartesianBlocked {
                step,
                steps,
                blocked,
            });
        }
        self.path.push(q);
        Ok(())
    }
}
