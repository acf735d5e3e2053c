//! Collision checking with parry3d: robot links, gripper, table, obstacles and the object.

pub mod acm;
pub mod enclose;
pub mod shapes;
pub mod spheres;
pub mod world;

pub use acm::{AcmOptions, AllowedCollisions, NamedMatrix, geometry_key};
pub use shapes::{MeshMode, ObstacleShape, PlacedShape};
pub use world::{
    Body, BodyKind, CollisionQuery, CollisionWorld, EdgeRates, ElementReach, Hit, Obstacle,
    Scratch, Table,
};

use std::path::PathBuf;

/// Why a collision world could not be built.
#[derive(Debug, thiserror::Error)]
pub enum CollisionError {
    /// A mesh file that cannot be read or is malformed.
    #[error(transparent)]
    Mesh(#[from] crate::geometry::MeshError),
    /// A mesh that reads but gives no usable shape (flat, or too few distinct vertices).
    #[error("{path}: {what}")]
    Degenerate {
        /// The mesh file.
        path: PathBuf,
        /// What is wrong with it.
        what: String,
    },
    /// A shape of one link of the robot.
    #[error("link '{link}': {source}")]
    InLink {
        /// The link's name in the URDF.
        link: String,
        /// What failed.
        source: Box<CollisionError>,
    },
    /// An obstacle's shape: a size that is not positive and finite, say.
    #[error("obstacle: {0}")]
    BadObstacle(String),
}
