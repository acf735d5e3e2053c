//! IK for every query whose gripper screen passed.

use bevy_ecs::prelude::*;
use rayon::prelude::*;

use crate::components::{Feasibility, IkSolutions, WorldGrasp};
use crate::resources::{Kinematics, Scene};

/// Solves IK for the flange pose that puts the TCP at each pending `WorldGrasp`.
pub fn solve_ik(
    kin: Res<Kinematics>,
    scene: Res<Scene>,
    mut q: Query<(&WorldGrasp, &Feasibility, &mut IkSolutions)>,
    times: Option<ResMut<crate::resources::StageTimes>>,
) {
    let started = std::time::Instant::now();
    let chain = &scene.world.chain;
    let flange_from_tcp = scene.world.tcp_in_flange().inverse();
    let mut work: Vec<_> = q
        .iter_mut()
        .filter(|(_, f, _)| matches!(f, Feasibility::Pending))
        .map(|(g, _, s)| (g, s))
        .collect();
    work.par_iter_mut().for_each(|(g, sols)| {
        let flange = g.tcp * flange_from_tcp;
        kin.solver
            .solve_into(chain, &flange, &kin.seed_config, &mut sols.0);
    });
    if let Some(mut t) = times {
        t.add("ik", started.elapsed());
    }
}
