//! Collision checking with parry3d: robot links, gripper, table, obstacles and the object.

pub mod acm;
pub mod enclose;
pub mod shapes;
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
    #[error(transparent)]
    Mesh(#[from] crate::geometry::MeshError),
    #[error("{path}: {what}")]
    Degenerate { path: PathBuf, what: String },
    #[error("link '{link}': {source}")]
    InLink {
        link: String,
        source: Box<CollisionError>,
    },
    #[error("obstacle: {0}")]
    BadObstacle(String),
}
