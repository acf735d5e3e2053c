//! Shared grasps of each task, and the grasp its method picks.

use bevy_ecs::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::components::{
    GraspCandidate, Labels, Method, PickPlaceTask, SelectedGrasp, SharedGrasps,
};

/// For every task whose two poses are labelled: the grasps feasible at both, and the method's pick.
pub fn select_grasps(
    grasps: Query<&GraspCandidate>,
    labels: Query<&Labels>,
    mut tasks: Query<(&PickPlaceTask, &mut SharedGrasps, &mut SelectedGrasp)>,
    times: Option<ResMut<crate::resources::StageTimes>>,
) {
    let started = std::time::Instant::now();
    let n = grasps.iter().count();
    for (task, mut shared, mut selected) in &mut tasks {
        let (Ok(a), Ok(b)) = (labels.get(task.init), labels.get(task.goal)) else {
            continue;
        };
        let ids: Vec<u32> = (0..a.feasible.len().min(b.feasible.len()))
            .filter(|&i| a.feasible[i] && b.feasible[i])
            .map(|i| i as u32)
            .collect();
        let mut rng = ChaCha8Rng::seed_from_u64(task.seed);
        let pick = match task.method {
            Method::A if ids.is_empty() => None,
            Method::A => Some(ids[rng.random_range(0..ids.len())]),
            Method::R if n == 0 => None,
            Method::R => Some(rng.random_range(0..n as u32)),
        };
        let truly = pick.is_some_and(|g| ids.contains(&g));
        let new = SelectedGrasp {
            id: pick,
            shared: truly,
            init_q: pick.filter(|_| truly).and_then(|g| a.q[g as usize].clone()),
            goal_q: pick.filter(|_| truly).and_then(|g| b.q[g as usize].clone()),
        };
        if *selected != new {
            *selected = new;
        }
        if shared.0 != ids {
            shared.0 = ids;
        }
    }
    if let Some(mut t) = times {
        t.add("select", started.elapsed());
    }
}
