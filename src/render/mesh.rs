//! Triangle meshes to draw: collision shapes and object meshes turned into flat-shaded
//! triangles (each triangle its own three vertices and its face normal), in the shape's frame.

use nalgebra::{Point3, Vector3};
use parry3d::shape::SharedShape;

use crate::math::Iso;

/// Segments around a cylinder, ball or capsule: smooth enough at picture size.
const ROUND: u32 = 24;

/// Flat-shaded triangles: `indices` run in threes, one normal per vertex (the face's).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Mesh {
    /// Vertex positions, metres, in the node's frame.
    pub positions: Vec<[f32; 3]>,
    /// One unit normal per vertex, pointing out of the shape.
    pub normals: Vec<[f32; 3]>,
    /// Indices into `positions`, three per triangle.
    pub indices: Vec<u32>,
}

impl Mesh {
    /// Flat-shaded triangles of an indexed mesh; zero-area triangles and bad indices are left
    /// out. With `convex`, each triangle is turned to face away from the vertices' centroid
    /// (right for a convex shape, whatever order its generator wound the triangles in);
    /// otherwise all are turned over when they enclose a negative volume (a mesh wound
    /// clockwise), so that the normals point out either way.
    pub fn from_indexed(vertices: &[Point3<f64>], triangles: &[[u32; 3]], convex: bool) -> Self {
        let centroid = vertices.iter().fold(Vector3::zeros(), |s, p| s + p.coords)
            / vertices.len().max(1) as f64;
        let at = |i: u32| vertices.get(i as usize).map(|p| p.coords - centroid);
        let volume: f64 = triangles
            .iter()
            .filter_map(|t| Some(at(t[0])?.dot(&at(t[1])?.cross(&at(t[2])?))))
            .sum();
        let flip_all = !convex && volume < 0.0;
        let mut m = Mesh::default();
        for t in triangles {
            let Some([a, b, c]) = t
                .iter()
                .map(|&i| vertices.get(i as usize).copied())
                .collect::<Option<Vec<_>>>()
                .and_then(|v| <[Point3<f64>; 3]>::try_from(v).ok())
            else {
                continue;
            };
            let mut n = (b - a).cross(&(c - a));
            let len = n.norm();
            if len.is_nan() || len <= 1e-14 {
                continue;
            }
            n /= len;
            let inward = if convex {
                n.dot(&((a.coords + b.coords + c.coords) / 3.0 - centroid)) < 0.0
            } else {
                flip_all
            };
            let (b, c) = if inward {
                n = -n;
                (c, b)
            } else {
                (b, c)
            };
            m.push_triangle([a, b, c], n);
        }
        m
    }

    fn push_triangle(&mut self, v: [Point3<f64>; 3], n: Vector3<f64>) {
        let base = self.positions.len() as u32;
        for p in v {
            self.positions.push([p.x as f32, p.y as f32, p.z as f32]);
            self.normals.push([n.x as f32, n.y as f32, n.z as f32]);
        }
        self.indices.extend([base, base + 1, base + 2]);
    }

    /// A box of half extents `he` centred on the origin.
    pub fn cuboid(he: Vector3<f64>) -> Self {
        let (v, t) = parry3d::shape::Cuboid::new(parry3d::math::Vector::new(
            he.x as f32,
            he.y as f32,
            he.z as f32,
        ))
        .to_trimesh();
        Self::from_indexed(&points(&v), &t, true)
    }

    /// A collision shape's surface in the shape's frame. Shapes with no triangulation of their
    /// own (none that our worlds build) are drawn as their bounding box.
    pub fn of_shape(shape: &SharedShape) -> Self {
        let (v, t, convex) = if let Some(s) = shape.as_cuboid() {
            let (v, t) = s.to_trimesh();
            (v, t, true)
        } else if let Some(s) = shape.as_cylinder() {
            let (v, t) = s.to_trimesh(ROUND);
            (v, t, true)
        } else if let Some(s) = shape.as_ball() {
            let (v, t) = s.to_trimesh(ROUND, ROUND / 2);
            (v, t, true)
        } else if let Some(s) = shape.as_capsule() {
            let (v, t) = s.to_trimesh(ROUND, ROUND / 2);
            (v, t, true)
        } else if let Some(s) = shape.as_convex_polyhedron() {
            let (v, t) = s.to_trimesh();
            (v, t, true)
        } else if let Some(s) = shape.as_trimesh() {
            (s.vertices().to_vec(), s.indices().to_vec(), false)
        } else {
            let aabb = shape.compute_local_aabb();
            let (v, t) = aabb.to_trimesh();
            (v, t, true)
        };
        Self::from_indexed(&points(&v), &t, convex)
    }

    /// Appends `other`, moved by `at`.
    pub fn append(&mut self, other: &Mesh, at: &Iso) {
        let base = self.positions.len() as u32;
        for p in &other.positions {
            let q = at * Point3::new(p[0] as f64, p[1] as f64, p[2] as f64);
            self.positions.push([q.x as f32, q.y as f32, q.z as f32]);
        }
        for n in &other.normals {
            let m = at.rotation * Vector3::new(n[0] as f64, n[1] as f64, n[2] as f64);
            self.normals.push([m.x as f32, m.y as f32, m.z as f32]);
        }
        self.indices.extend(other.indices.iter().map(|i| i + base));
    }

    /// The vertices moved by `at`, as world points.
    pub fn points_at<'a>(&'a self, at: &'a Iso) -> impl Iterator<Item = [f64; 3]> + 'a {
        self.positions.iter().map(move |p| {
            let q = at * Point3::new(p[0] as f64, p[1] as f64, p[2] as f64);
            [q.x, q.y, q.z]
        })
    }
}

fn points(v: &[parry3d::math::Vector]) -> Vec<Point3<f64>> {
    v.iter()
        .map(|p| Point3::new(p.x as f64, p.y as f64, p.z as f64))
        .collect()
}

/// A parry pose as a kinematic one.
pub fn from_parry(p: &parry3d::math::Pose) -> Iso {
    nalgebra::Isometry3::<f32>::from(*p).cast::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every normal points away from the origin, for a convex shape centred on it.
    fn outward(m: &Mesh) -> bool {
        m.indices.chunks(3).all(|t| {
            let c = t.iter().fold(Vector3::zeros(), |s, &i| {
                let p = m.positions[i as usize];
                s + Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64)
            });
            let n = m.normals[t[0] as usize];
            c.dot(&Vector3::new(n[0] as f64, n[1] as f64, n[2] as f64)) > 0.0
        })
    }

    #[test]
    fn shapes_become_closed_outward_meshes() {
        for shape in [
            SharedShape::cuboid(0.1, 0.2, 0.3),
            SharedShape::cylinder(0.2, 0.05),
            SharedShape::ball(0.1),
            SharedShape::capsule_z(0.1, 0.05),
        ] {
            let m = Mesh::of_shape(&shape);
            assert!(m.indices.len() >= 36, "{:?}", shape.shape_type());
            assert_eq!(m.positions.len(), m.indices.len());
            assert!(outward(&m), "{:?}", shape.shape_type());
        }
        // a box has 12 triangles
        assert_eq!(Mesh::cuboid(Vector3::new(1.0, 1.0, 1.0)).indices.len(), 36);
    }

    #[test]
    fn a_clockwise_mesh_is_turned_outward() {
        let v = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
            Point3::new(0.0, 0.0, 1.0),
        ];
        let ccw = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        let cw = ccw.map(|[a, b, c]| [a, c, b]);
        let (a, b) = (
            Mesh::from_indexed(&v, &ccw, false),
            Mesh::from_indexed(&v, &cw, false),
        );
        // the bottom face (z = 0) looks down either way
        assert_eq!(a.normals[0], [0.0, 0.0, -1.0]);
        assert_eq!(b.normals[0], [0.0, 0.0, -1.0]);
    }

    #[test]
    fn appending_moves_points_and_turns_normals() {
        let mut m = Mesh::default();
        let b = Mesh::cuboid(Vector3::new(0.5, 0.5, 0.5));
        let at = Iso::new(
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::z() * std::f64::consts::FRAC_PI_2,
        );
        m.append(&b, &at);
        let xs: Vec<f64> = m.points_at(&Iso::identity()).map(|p| p[0]).collect();
        assert!(xs.iter().all(|x| (0.5 - 1e-6..=1.5 + 1e-6).contains(x)));
        assert!(outward(&{
            let mut c = Mesh::default();
            c.append(&b, &Iso::rotation(Vector3::x() * 0.7));
            c
        }));
    }
}
