//! Straight-line TCP motions (approach, lift, lower, retreat): IK at every Cartesian step along
//! the line, each solution the one nearest the previous configuration, with continuity checks
//! between steps so that the arm neither jumps nor flips to another IK branch.

use nalgebra::{Translation3, Vector3};

use super::rrt::JointPath;
use super::validity::{Validity, lerp_into};
use super::{PlanError, PlanningOptions};
use crate::robot::{IkSolver, Solutions};

/// The configurations that move the TCP from where it is at `q0` by `displacement` (world
/// frame, metres) with its orientation held, `q0` first.
///
/// IK is solved every `opts.cartesian_step` metres. Between two solves no joint may move more
/// than `opts.max_joint_jump`, the TCP at the joint-space midpoint may not stray more than
/// `opts.max_deviation` from the line (a branch flip does), and the joint-space edge must be free
/// at `opts.resolution` for the scene setting `validity` checks.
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
    let flange_from_tcp = world.tcp_in_flange().inverse();
    let tcp0 = world.tcp_pose(q0);
    let along = |s: f64| Translation3::from(displacement * s) * tcp0;
    let mut path = vec![q0.to_vec()];
    let mut sols = Solutions::new(chain.dof());
    let mut mid = Vec::with_capacity(chain.dof());
    for step in 1..=steps {
        let prev = &path[step - 1];
        let target = along(step as f64 / steps as f64);
        ik.solve_into(chain, &(target * flange_from_tcp), prev, &mut sols);
        if sols.is_empty() {
            return Err(PlanError::CartesianUnreachable { step, steps });
        }
        // solutions come nearest the seed first
        let q = sols.get(0);
        if let Some((j, jump)) = chain
            .joints
            .iter()
            .zip(q.iter().zip(prev))
            .map(|(j, (a, b))| (j, (a - b).abs()))
            .find(|(_, d)| *d > opts.max_joint_jump)
        {
            return Err(PlanError::JointJump {
                step,
                steps,
                joint: j.name.clone(),
                jump,
                bound: opts.max_joint_jump,
            });
        }
        lerp_into(prev, q, 0.5, &mut mid);
        let expected = along((step as f64 - 0.5) / steps as f64).translation.vector;
        let deviation = (world.tcp_pose(&mid).translation.vector - expected).norm();
        if deviation > opts.max_deviation {
            return Err(PlanError::Deviation {
                step,
                steps,
                deviation,
            });
        }
        let blocked = validity
            .blocked(q)
            .or_else(|| validity.edge_blocked(prev, q, opts.resolution));
        if let Some(blocked) = blocked {
            return Err(PlanError::CartesianBlocked {
                step,
                steps,
                blocked,
            });
        }
        path.push(q.to_vec());
    }
    Ok(path)
}
