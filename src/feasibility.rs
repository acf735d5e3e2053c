//! Whether the robot can hold a grasp target: the gripper screen, IK into a solution list, and the
//! robot check of that list, nearest to the seed configuration first.
//!
//! [`Checker::reach`] runs the three for one candidate (the J methods' verification, the energy
//! plots). The batch systems (`systems/collision.rs`, `systems/ik.rs`) run each step over many
//! (pose, grasp) queries with the same calls, one stage at a time.

use crate::collision::{CollisionQuery, CollisionWorld, Hit, Scratch};
use crate::math::Iso;
use crate::robot::{IkSolver, Solutions};

/// What the checks of a target need: the arm's IK solver with the configuration its solutions are
/// sorted against, and the robot, gripper and scene as collision shapes with the safety margin.
#[derive(Clone, Copy)]
pub struct Checker<'a> {
    /// The arm's IK solver.
    pub solver: &'a IkSolver,
    /// Joint values (chain order) the solutions are sorted against, nearest first.
    pub seed_config: &'a [f64],
    /// Robot, gripper, table, obstacles and the object's shape.
    pub world: &'a CollisionWorld,
    /// Shapes closer than this (metres) count as touching.
    pub margin: f64,
}

/// The robot check's verdict on one IK solution list.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RobotVerdict {
    /// The list is empty: no IK solution inside the joint limits.
    Unreachable,
    /// Solution `index` (the first free one, in the list's order) is collision-free.
    Free {
        /// Its place in the list.
        index: usize,
    },
    /// Every solution collides; the hit is the first solution's first contact.
    Blocked(Hit),
}

impl Checker<'_> {
    /// The first contact of the gripper alone, its TCP at `tcp` (world frame) and the jaw open
    /// `jaw` metres, with the table, the obstacles and the object at `object` (world frame).
    /// `clear`: the grasp is known clear of the object, which is then left out.
    pub fn screen(&self, tcp: &Iso, jaw: f64, object: Option<&Iso>, clear: bool) -> Option<Hit> {
        // a grasp known clear of the object needs only the scene
        if clear {
            self.world.check_gripper_scene(tcp, jaw, self.margin)
        } else {
            self.world.check_gripper_at(tcp, jaw, object, self.margin)
        }
    }

    /// IK for the flange pose that puts the TCP at `tcp` (world frame): `out` gets every solution
    /// inside the joint limits, nearest to the seed configuration first.
    pub fn solve(&self, tcp: &Iso, out: &mut Solutions) {
        let flange = tcp * self.world.tcp_in_flange().inverse();
        self.solver
            .solve_into(&self.world.chain, &flange, self.seed_config, out);
    }

    /// Checks the robot at each of `solutions` in order, the jaw open `jaw` metres and the object
    /// at `object` (world frame), until one is free. `clear`: the grasp is known clear of the
    /// object (its gripper-object pairs are skipped). The solutions are of one target whose
    /// [`Checker::screen`] passed: the gripper is where the target puts it at every solution,
    /// so its contacts with the scene and the object, the screen's, are not checked again
    /// ([`CollisionWorld::check_arm_with`]).
    pub fn check_robot(
        &self,
        solutions: &Solutions,
        jaw: f64,
        object: Option<Iso>,
        clear: bool,
        scratch: &mut Scratch,
    ) -> RobotVerdict {
        let mut first_hit = None;
        for (index, q) in solutions.iter().enumerate() {
            let query = CollisionQuery {
                q,
                jaw,
                object,
                held: None,
                margin: self.margin,
                grasp_clear: clear,
            };
            match self.world.check_arm_with(&query, scratch) {
                None => return RobotVerdict::Free { index },
                Some(hit) => {
                    first_hit.get_or_insert(hit);
                }
            }
        }
        first_hit.map_or(RobotVerdict::Unreachable, RobotVerdict::Blocked)
    }

    /// The collision-free configuration that holds the TCP at `object * grasp` (the object's
    /// pose in the world, the grasp in the object frame) with the jaw open `jaw` metres, if there
    /// is one: the screen, IK and the robot check in turn. `clear`: the grasp is known clear of
    /// the object.
    pub fn reach(
        &self,
        object: &Iso,
        grasp: &Iso,
        jaw: f64,
        clear: bool,
        scratch: &mut Scratch,
    ) -> Option<Vec<f64>> {
        let tcp = object * grasp;
        if self.screen(&tcp, jaw, Some(object), clear).is_some() {
            return None;
        }
        let mut solutions = Solutions::new(self.world.chain.dof());
        self.solve(&tcp, &mut solutions);
        match self.check_robot(&solutions, jaw, Some(*object), clear, scratch) {
            RobotVerdict::Free { index } => solutions.iter().nth(index).map(<[f64]>::to_vec),
            RobotVerdict::Unreachable | RobotVerdict::Blocked(_) => None,
        }
    }
}
