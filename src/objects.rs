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
    #[error(transparent)]
    Mesh(#[from] MeshError),
    #[error("{path}: the mesh encloses no volume, even as a convex hull")]
    NoVolume { path: PathBuf },
    #[error("{path}: density must be positive, got {density}")]
    Density { path: PathBuf, density: f64 },
}

/// A loaded object.
#[derive(Debug, Clone)]
pub struct ObjectModel {
    pub path: PathBuf,
    pub mesh: TriMesh,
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
    pub probability: f64,
    pub margin: f64,
    pub physics_ok: bool,
    /// Why the drop failed, when it did.
    pub reason: Option<String>,
    pub merged: usize,
}

/// The placements of an object, each with its drop test.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PlacementReport {
    pub com: [f64; 3],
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
