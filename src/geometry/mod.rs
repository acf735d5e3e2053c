//! Geometry: meshes and the gripper model.

pub mod gripper;
pub mod mesh;

pub use gripper::{Gripper, GripperError, GripperParams, GripperPart, GripperPreset};
pub use mesh::{MeshError, TriMesh};
