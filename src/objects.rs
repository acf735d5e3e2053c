//! An object ready for planning: its mesh (scaled and moved into its own frame), mass properties,
//! stable placements checked by physics, and grasp candidates.

use std::path::{Path, PathBuf};

use crate::geometry::placement::{Placement, PlacementOptions, stable_placements};
use crate::geometry::{MassProperties, MeshError, MeshReport, TriMesh};
use crate::math::{Iso, iso_to_array};
use crate::physics::{DropOptions, check_placements};

/// Why an object could not be prepared.
#[derive(Debug, thiserror::Error)]
pub enum ObjectError {
    /// The mesh file could not be read or was refused.
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// Neither the mesh nor its convex hull has a volume, so it has no mass properties.
    #[error("{path}: the mesh encloses no volume, even as a convex hull")]
    NoVolume {
        /// The mesh file.
        path: PathBuf,
    },
    /// The density is zero, negative or not finite.
    #[error("{path}: density must be positive, got {density}")]
    Density {
        /// The mesh file.
        path: PathBuf,
        /// The density given, kg/m^3.
        density: f64,
    },
}

/// A loaded object.
#[derive(Debug, Clone)]
pub struct ObjectModel {
    /// The mesh file it was read from; warnings name it.
    pub path: PathBuf,
    /// The mesh in the object frame, metres.
    pub mesh: TriMesh,
    /// Its mass properties in the object frame.
    pub mass: MassProperties,
    /// What the mesh check found; `warning()` gives a line for the user.
    pub report: MeshReport,
}

impl ObjectModel {
    /// Reads a mesh file, scales it by `scale` (file units to metres), moves it by `transform`
    /// (into the object frame) and computes its mass properties at `density` (kg/m^3). An open
    /// mesh gets its convex hull's mass properties; `report` says so.
    pub fn load(
        path: &Path,
        scale: f64,
        transform: Option<&Iso>,
        density: f64,
    ) -> Result<Self, ObjectError> {
        if !(density.is_finite() && density > 0.0) {
            return Err(ObjectError::Density {
                path: path.to_path_buf(),
                density,
            });
        }
        let mut mesh = TriMesh::load(path, [scale; 3])?;
        if let Some(t) = transform {
            for v in &mut mesh.vertices {
                *v = t * *v;
            }
        }
        Self::from_mesh(mesh, path, density)
    }

    /// An object from a mesh already in its frame.
    pub fn from_mesh(mesh: TriMesh, path: &Path, density: f64) -> Result<Self, ObjectError> {
        let report = mesh.inspect();
        let mass = MassProperties::of(&mesh, density).ok_or_else(|| ObjectError::NoVolume {
            path: path.to_path_buf(),
        })?;
        Ok(Self {
            path: path.to_path_buf(),
            mesh,
            mass,
            report,
        })
    }

    /// Warnings for the user: mesh defects, and the hull standing in for an open mesh.
    pub fn warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        if let Some(m) = self.report.warning() {
            w.push(format!("{}: {m}", self.path.display()));
        }
        if self.mass.from_hull {
            w.push(format!(
                "{}: not a closed mesh; mass properties are those of its convex hull",
                self.path.display()
            ));
        }
        w
    }
}

/// One placement in a report.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PlacementEntry {
    /// Mesh frame to world, `[x, y, z, qx, qy, qz, qw]`, table top at z = 0.
    pub pose: [f64; 7],
    /// Probability of coming to rest here from a random orientation, in [0, 1].
    pub probability: f64,
    /// Tangent of the tilt that would topple it (see `Placement::margin`).
    pub margin: f64,
    /// Whether the object, dropped in rapier, settled within the tolerance of this placement.
    pub physics_ok: bool,
    /// Why the drop failed, when it did.
    pub reason: Option<String>,
    /// How many raw placements this one stands for (1 unless rolls were merged).
    pub merged: usize,
}

/// The placements of an object, each with its drop test.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PlacementReport {
    /// The centre of mass in the object frame, metres.
    pub com: [f64; 3],
    /// The placements, most probable first.
    pub placements: Vec<PlacementEntry>,
}

/// Stable placements, most probable first, each dropped in rapier.
pub fn placements(
    object: &ObjectModel,
    opts: &PlacementOptions,
    drop: &DropOptions,
) -> (Vec<Placement>, PlacementReport) {
    let list = stable_placements(&object.mesh, &object.mass.com, opts);
    let drops = check_placements(&object.mesh, &object.mass, &list, drop);
    let report = PlacementReport {
        com: object.mass.com.into(),
        placements: list
            .iter()
            .zip(&drops)
            .map(|(p, d)| PlacementEntry {
                pose: iso_to_array(&p.pose),
                probability: p.probability,
                margin: p.margin,
                physics_ok: d.ok,
                reason: d.reason.clone(),
                merged: p.merged,
            })
            .collect(),
    };
    (list, report)
}

/// The placements that passed their drop test, in order.
pub fn kept_placements(list: Vec<Placement>, report: &PlacementReport) -> Vec<Placement> {
    list.into_iter()
        .zip(&report.placements)
        .filter(|(_, e)| e.physics_ok)
        .map(|(p, _)| p)
        .collect()
}
