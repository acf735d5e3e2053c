//! parry3d shapes for URDF collision elements and scene obstacles.

use std::path::{Path, PathBuf};

use nalgebra::{UnitQuaternion, Vector3};
use parry3d::shape::SharedShape;

use super::CollisionError;
use crate::geometry::TriMesh;
use crate::math::Iso;
use crate::robot::GeometrySpec;

/// How mesh geometry becomes a collision shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MeshMode {
    /// The convex hull of the vertices (fast, conservative).
    #[default]
    ConvexHull,
    /// The exact triangle mesh (slower; surface only, so a shape wholly inside is not a hit).
    Exact,
    /// Boxes and cylinders fitted to each mesh so that they hold its every triangle
    /// (`enclose::fit`): as fast as hand-written primitives and as safe as the hull.
    /// For a robot's links only; other meshes take the convex hull.
    Primitives,
}

#[derive(Clone)]
/// A collision shape with the extra local transform some shapes need (parry's cylinders run along
/// y; URDF's along z).
pub struct PlacedShape {
    /// The shape's pose in the frame of the element it stands for.
    pub local: Iso,
    /// The parry3d shape, in `f32`, metres.
    pub shape: SharedShape,
}

fn z_to_y() -> Iso {
    Iso::from_parts(
        nalgebra::Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
    )
}

/// A cylinder along z.
pub fn cylinder_z(radius: f64, length: f64) -> PlacedShape {
    PlacedShape {
        local: z_to_y(),
        shape: SharedShape::cylinder((length / 2.0) as f32, radius as f32),
    }
}

/// A box from full side lengths.
pub fn cuboid(size: [f64; 3]) -> PlacedShape {
    PlacedShape {
        local: Iso::identity(),
        shape: SharedShape::cuboid(
            (size[0] / 2.0) as f32,
            (size[1] / 2.0) as f32,
            (size[2] / 2.0) as f32,
        ),
    }
}

/// A mesh file as a collision shape.
pub fn mesh_shape(
    path: &Path,
    scale: [f64; 3],
    mode: MeshMode,
) -> Result<PlacedShape, CollisionError> {
    let mesh = TriMesh::load(path, scale)?;
    mesh_to_shape(&mesh, path, mode)
}

/// A loaded mesh as a collision shape.
pub fn mesh_to_shape(
    mesh: &TriMesh,
    path: &Path,
    mode: MeshMode,
) -> Result<PlacedShape, CollisionError> {
    let vertices = mesh.parry_vertices();
    let shape = match mode {
        MeshMode::ConvexHull | MeshMode::Primitives => SharedShape::convex_hull(&vertices)
            .ok_or_else(|| CollisionError::Degenerate {
                path: path.to_path_buf(),
                what: "its convex hull is flat or empty".into(),
            })?,
        MeshMode::Exact => SharedShape::trimesh(vertices, mesh.triangles.clone()).map_err(|e| {
            CollisionError::Degenerate {
                path: path.to_path_buf(),
                what: format!("cannot build a triangle mesh: {e:?}"),
            }
        })?,
    };
    Ok(PlacedShape {
        local: Iso::identity(),
        shape,
    })
}

/// The shape of one URDF collision element.
pub fn from_spec(spec: &GeometrySpec, mode: MeshMode) -> Result<PlacedShape, CollisionError> {
    Ok(match spec {
        GeometrySpec::Box { size } => cuboid(*size),
        GeometrySpec::Cylinder { radius, length } => cylinder_z(*radius, *length),
        GeometrySpec::Capsule { radius, length } => PlacedShape {
            local: Iso::identity(),
            shape: SharedShape::capsule_z((length / 2.0) as f32, *radius as f32),
        },
        GeometrySpec::Sphere { radius } => PlacedShape {
            local: Iso::identity(),
            shape: SharedShape::ball(*radius as f32),
        },
        GeometrySpec::Mesh { path, scale } => mesh_shape(path, *scale, mode)?,
    })
}

/// An obstacle's shape, as a scenario describes it (metres; cylinders along their local z).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ObstacleShape {
    /// A box centred on the obstacle's origin.
    Box {
        /// Full side lengths along x, y and z, each > 0.
        size: [f64; 3],
    },
    /// A cylinder centred on the obstacle's origin, along its z axis.
    Cylinder {
        /// Radius, > 0.
        radius: f64,
        /// Full length along z, > 0.
        length: f64,
    },
    /// A ball centred on the obstacle's origin.
    Sphere {
        /// Radius, > 0.
        radius: f64,
    },
    /// A mesh file (STL or OBJ) in the obstacle's frame.
    Mesh {
        /// The mesh file, relative to the scenario's folder.
        path: PathBuf,
        /// One scale factor for all axes, > 0; default 1.
        #[serde(default = "unit_scale")]
        scale: f64,
        /// How the mesh is turned into a shape; default the convex hull.
        #[serde(default)]
        mode: MeshMode,
    },
}

fn unit_scale() -> f64 {
    1.0
}

impl ObstacleShape {
    /// Builds the shape; mesh paths are taken relative to `dir`.
    pub fn build(&self, dir: &Path) -> Result<PlacedShape, CollisionError> {
        let positive = |what: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(CollisionError::BadObstacle(format!(
                    "{what} must be positive, got {v}"
                )))
            }
        };
        Ok(match self {
            Self::Box { size } => {
                for v in size {
                    positive("box size", *v)?;
                }
                cuboid(*size)
            }
            Self::Cylinder { radius, length } => {
                positive("cylinder radius", *radius)?;
                positive("cylinder length", *length)?;
                cylinder_z(*radius, *length)
            }
            Self::Sphere { radius } => {
                positive("sphere radius", *radius)?;
                PlacedShape {
                    local: Iso::identity(),
                    shape: SharedShape::ball(*radius as f32),
                }
            }
            Self::Mesh { path, scale, mode } => {
                positive("mesh scale", *scale)?;
                mesh_shape(&dir.join(path), [*scale; 3], *mode)?
            }
        })
    }
}
