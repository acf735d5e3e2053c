//! Mass properties of a closed mesh at uniform density (parry3d's), with the convex hull as the
//! fallback for meshes that are not closed.

use nalgebra::{Matrix3, Vector3};
use parry3d::mass_properties::MassProperties as ParryMass;

use super::mesh::TriMesh;

/// Volume (m^3), mass (kg), centre of mass and inertia about it (kg m^2), in the mesh frame.
#[derive(Debug, Clone, PartialEq)]
pub struct MassProperties {
    /// Volume, m^3.
    pub volume: f64,
    /// Mass, kg: the volume times the density.
    pub mass: f64,
    /// Centre of mass, metres, in the mesh frame.
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, kg m^2, axes of the mesh frame.
    pub inertia: Matrix3<f64>,
    /// True when the mesh was not closed and its convex hull stood in for it.
    pub from_hull: bool,
}

impl MassProperties {
    /// Mass properties of `mesh` at `density` (kg/m^3). A mesh that is not watertight, or whose
    /// signed volume is not positive (inverted or open), is replaced by its convex hull.
    pub fn of(mesh: &TriMesh, density: f64) -> Option<Self> {
        let closed = mesh.inspect().watertight;
        if closed
            && let Some(m) = from_parts(&mesh.parry_vertices(), &mesh.triangles, density, false)
        {
            return Some(m);
        }
        // the checked hull: the panicking one aborts on flat or coincident points
        let (v, t) = parry3d::transformation::try_convex_hull(&mesh.parry_vertices()).ok()?;
        from_parts(&v, &t, density, true)
    }
}

fn from_parts(
    vertices: &[parry3d::math::Vector],
    triangles: &[[u32; 3]],
    density: f64,
    from_hull: bool,
) -> Option<MassProperties> {
    // volume and centre of mass in f64 (parry accumulates in f32)
    let mut vol = 0.0;
    let mut c = Vector3::zeros();
    let p = |i: u32| {
        let v = vertices[i as usize];
        Vector3::new(v.x as f64, v.y as f64, v.z as f64)
    };
    for t in triangles {
        let (a, b, d) = (p(t[0]), p(t[1]), p(t[2]));
        let v6 = a.dot(&b.cross(&d));
        vol += v6;
        c += v6 * (a + b + d);
    }
    vol /= 6.0;
    if !(vol.is_finite() && vol > 0.0) {
        return None;
    }
    let com = c / (24.0 * vol);
    let m = ParryMass::from_trimesh(density as f32, vertices, triangles);
    let inertia = m.reconstruct_inertia_matrix();
    let inertia = Matrix3::from_fn(|r, k| inertia.col(k)[r] as f64);
    Some(MassProperties {
        volume: vol,
        mass: vol * density,
        com,
        inertia,
        from_hull,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_cube() -> TriMesh {
        TriMesh::cuboid([1.0; 3])
    }

    #[test]
    fn unit_cube_properties() {
        let m = MassProperties::of(&unit_cube(), 1000.0).unwrap();
        assert!((m.volume - 1.0).abs() < 1e-9);
        assert!((m.com - Vector3::new(0.5, 0.5, 0.5)).norm() < 1e-9);
        // a cube of mass M and side a: I = M a^2 / 6 about its centre
        assert!(
            (m.inertia[(0, 0)] - 1000.0 / 6.0).abs() < 1e-2,
            "{}",
            m.inertia
        );
        assert!(!m.from_hull);
    }

    #[test]
    fn open_mesh_falls_back_to_its_hull() {
        let mut c = unit_cube();
        c.triangles.pop();
        let m = MassProperties::of(&c, 1.0).unwrap();
        assert!(m.from_hull);
        assert!((m.volume - 1.0).abs() < 1e-6);
    }
}
