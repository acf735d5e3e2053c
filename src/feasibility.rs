//! One grasp at one object pose, start to finish: the gripper screen, IK, then each solution's
//! robot check, nearest to the seed configuration first. The batched stages (`systems/`) do the
//! same over many (pose, grasp) queries; this is the path for a single candidate, which the J
//! methods take to verify their picks.

use crate::collision::{Query, Scratch};
use crate::math::Iso;
use crate::resources::{Kinematics, Scene};

/// The collision-free configuration that holds the TCP at `object * grasp` with the jaw at
/// `jaw`, if there is one. `clear`: the grasp is known clear of the object (its gripper-object
/// pairs are skipped).
pub fn reach(
    kin: &Kinematics,
    scene: &Scene,
    object: &Iso,
    grasp: &Iso,
    jaw: f64,
    clear: bool,
    scratch: &mut Scratch,
) -> Option<Vec<f64>> {
    let w = &scene.world;
    let tcp = object * grasp;
    let screened = if clear {
        w.check_gripper_scene(&tcp, jaw, scene.margin)
    } else {
        w.check_gripper_at(&tcp, jaw, Some(object), scene.margin)
    };
    if screened.is_some() {
        return None;
    }
    let flange = tcp * w.tcp_in_flange().inverse();
    let mut solutions = crate::robot::Solutions::new(w.chain.dof());
    kin.solver
        .solve_into(&w.chain, &flange, &kin.seed_config, &mut solutions);
    solutions
        .iter()
        .find(|q| {
            let check = Query {
                q,
                jaw,
                object: Some(*object),
                held: None,
                margin: scene.margin,
                grasp_clear: clear,
            };
            w.check_with(&check, scratch).is_none()
        })
        .map(<[f64]>::to_vec)
}
