//! IK for every query whose gripper screen passed.

use bevy_ecs::prelude::*;
use rayon::prelude::*;

use super::StageClock;
use crate::components::{Feasibility, IkSolutions, WorldGrasp};
use crate::resources::{CollisionScene, Kinematics, StageTimes};

/// Solves IK for the flange pose that puts the TCP at each pending `WorldGrasp`.
pub fn solve_ik(
    kin: Res<Kinematics>,
    scene: Res<CollisionScene>,
    mut q: Query<(&WorldGrasp, &Feasibility, &mut IkSolutions)>,
    times: Option<ResMut<StageTimes>>,
) {
    let _clock = StageClock::start("ik", times);
    let checker = scene.checker(&kin);
    let mut work: Vec<_> = q
        .iter_mut()
        .filter(|(_, f, _)| matches!(f, Feasibility::Pending))
        .map(|(g, _, s)| (g, s))
        .collect();
    work.par_iter_mut()
        .for_each(|(g, sols)| checker.solve(&g.tcp, &mut sols.0));
}
