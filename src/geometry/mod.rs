//! Geometry: meshes and the gripper model.

pub mod gripper;
pub mod mass;
pub mod mesh;
pub mod placement;
pub mod poses;
pub mod procedural;

pub use gripper::{Gripper, GripperError, GripperParams, GripperPart, GripperPreset};
pub use mass::MassProperties;
pub use mesh::{MeshError, MeshReport, TriMesh};
