//! The gripper screen before IK, and the robot check of each IK solution after it.

use bevy_ecs::prelude::*;
use rayon::prelude::*;

use crate::collision::{Query as Check, Scratch};
use crate::components::{ClearGrasp, Feasibility, IkSolutions, ObjectAt, RobotState, WorldGrasp};
use crate::resources::Scene;

fn names(scene: &Scene, hit: crate::collision::Hit) -> (String, String) {
    (
        scene.world.body_name(hit.a).to_string(),
        scene.world.body_name(hit.b).to_string(),
    )
}

/// Marks targets where the gripper alone already touches the table, an obstacle or the object.
pub fn screen_gripper(
    scene: Res<Scene>,
    mut q: Query<(
        &WorldGrasp,
        Option<&ObjectAt>,
        Has<ClearGrasp>,
        &mut Feasibility,
    )>,
    times: Option<ResMut<crate::resources::StageTimes>>,
) {
    let started = std::time::Instant::now();
    let mut work: Vec<_> = q
        .iter_mut()
        .filter(|(_, _, _, f)| matches!(**f, Feasibility::Pending))
        .collect();
    work.par_iter_mut().for_each(|(g, obj, clear, f)| {
        let object = obj.and_then(|o| o.0);
        // a grasp known clear of the object needs only the scene
        let hit = if *clear {
            scene.world.check_gripper_scene(&g.tcp, g.jaw, scene.margin)
        } else {
            scene
                .world
                .check_gripper_at(&g.tcp, g.jaw, object.as_ref(), scene.margin)
        };
        if let Some(hit) = hit {
            **f = Feasibility::GripperBlocked {
                pair: names(&scene, hit),
            };
        }
    });
    if let Some(mut t) = times {
        t.add("screen", started.elapsed());
    }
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
    scene: Res<Scene>,
    mut q: Query<RobotCheck>,
    times: Option<ResMut<crate::resources::StageTimes>>,
) {
    let started = std::time::Instant::now();
    let mut work: Vec<_> = q
        .iter_mut()
        .filter(|(_, _, _, _, f, _)| matches!(**f, Feasibility::Pending))
        .collect();
    work.par_iter_mut().for_each_init(
        Scratch::default,
        |scratch, (g, obj, clear, sols, f, state)| {
            let object = obj.and_then(|o| o.0);
            if sols.0.is_empty() {
                **f = Feasibility::Unreachable;
                return;
            }
            let mut first_hit = None;
            for (i, q) in sols.0.iter().enumerate() {
                let check = Check {
                    q,
                    jaw: g.jaw,
                    object,
                    held: None,
                    margin: scene.margin,
                    grasp_clear: *clear,
                };
                match scene.world.check_with(&check, scratch) {
                    None => {
                        state.q = q.to_vec();
                        **f = Feasibility::Feasible {
                            solutions: sols.0.len(),
                            index: i,
                        };
                        return;
                    }
                    Some(hit) => {
                        first_hit.get_or_insert(hit);
                    }
                }
            }
            **f = Feasibility::InCollision {
                solutions: sols.0.len(),
                pair: names(
                    &scene,
                    first_hit.expect("at least one solution was checked"),
                ),
            };
        },
    );
    if let Some(mut t) = times {
        t.add("collision", started.elapsed());
    }
}
