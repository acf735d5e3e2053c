//! Geometry: meshes and the gripper model.

pub mod gripper;
pub mod mass;
pub mod mesh;
pub mod placement;
pub mod poses;
// our own objects' generator: the committed `assets/objects/` files are its output, and unit
// tests (here and in `grasps`) keep the two in sync
#[cfg(test)]
pub(crate) mod procedural;

pub use gripper::{Gripper, GripperError, GripperParams, GripperPart, GripperPreset};
pub use mass::MassProperties;
pub use mesh::{MeshError, MeshReport, TriMesh};
