//! The gripper screen before IK, and the robot check of each IK solution after it.

use bevy_ecs::prelude::*;
use rayon::prelude::*;

use super::StageClock;
use crate::collision::Scratch;
use crate::components::{ClearGrasp, Feasibility, IkSolutions, ObjectAt, RobotState, WorldGrasp};
use crate::feasibility::RobotVerdict;
use crate::resources::{CollisionScene, Kinematics, StageTimes};

/// Marks targets where the gripper alone already touches the table, an obstacle or the object.
pub fn screen_gripper(
    kin: Res<Kinematics>,
    scene: Res<CollisionScene>,
    mut q: Query<(
        &WorldGrasp,
        Option<&ObjectAt>,
        Has<ClearGrasp>,
        &mut Feasibility,
    )>,
    times: Option<ResMut<StageTimes>>,
) {
    let _clock = StageClock::start("screen", times);
    let checker = scene.checker(&kin);
    let mut work: Vec<_> = q
        .iter_mut()
        .filter(|(_, _, _, f)| matches!(**f, Feasibility::Pending))
        .collect();
    work.par_iter_mut().for_each(|(g, obj, clear, f)| {
        let object = obj.and_then(|o| o.0);
        if let Some(hit) = checker.screen(&g.tcp, g.jaw, object.as_ref(), *clear) {
            **f = Feasibility::GripperBlocked { pair: hit };
        }
    });
}

/// What the robot check reads and writes of a query.
type RobotCheck = (
    &'static WorldGrasp,
    Option<&'static ObjectAt>,
    Has<ClearGrasp>,
    &'static IkSolutions,
    &'static mut Feasibility,
    &'static mut RobotState,
);

/// Checks IK solutions nearest-first; the first free one becomes the entity's `RobotState`.
pub fn check_robot(
    kin: Res<Kinematics>,
    scene: Res<CollisionScene>,
    mut q: Query<RobotCheck>,
    times: Option<ResMut<StageTimes>>,
) {
    let _clock = StageClock::start("collision", times);
    let checker = scene.checker(&kin);
    let mut work: Vec<_> = q
        .iter_mut()
        .filter(|(_, _, _, _, f, _)| matches!(**f, Feasibility::Pending))
        .collect();
    work.par_iter_mut().for_each_init(
        Scratch::default,
        |scratch, (g, obj, clear, sols, f, state)| {
            let object = obj.and_then(|o| o.0);
            let solutions = sols.0.len();
            **f = match checker.check_robot(&sols.0, g.jaw, object, *clear, scratch) {
                RobotVerdict::Unreachable => Feasibility::Unreachable,
                RobotVerdict::Free { index } => {
                    state.q = sols
                        .0
                        .iter()
                        .nth(index)
                        .map(<[f64]>::to_vec)
                        .unwrap_or_default();
                    Feasibility::Feasible { solutions, index }
                }
                RobotVerdict::Blocked(hit) => Feasibility::InCollision {
                    solutions,
                    pair: hit,
                },
            };
        },
    );
}
