//! ECS resources: the robot, its solver and the collision scene.

use bevy_ecs::resource::Resource;

use crate::collision::CollisionWorld;
use crate::robot::IkSolver;

/// The arm's kinematics: its solver and the configuration solutions are sorted against.
#[derive(Resource)]
pub struct Kinematics {
    pub solver: IkSolver,
    pub seed_config: Vec<f64>,
}

/// Robot, gripper and scene as collision shapes, with the safety margin in use.
#[derive(Resource)]
pub struct Scene {
    pub world: CollisionWorld,
    pub margin: f64,
}
