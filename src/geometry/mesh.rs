//! Triangle meshes read from STL (binary or ASCII) and OBJ files, checked before use.

use std::path::{Path, PathBuf};

use nalgebra::Point3;

/// A triangle mesh in metres.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TriMesh {
    /// Vertex positions, metres, in the mesh frame.
    pub vertices: Vec<Point3<f64>>,
    /// Triangles, each three indices into `vertices`.
    pub triangles: Vec<[u32; 3]>,
}

/// What [`TriMesh::inspect`] found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct MeshReport {
    /// Triangles of (near) zero area or with a repeated vertex.
    pub degenerate: usize,
    /// Triangles that repeat another's three vertices.
    pub duplicate: usize,
    /// Edges used by one triangle only (holes).
    pub boundary_edges: usize,
    /// Edges used by more than two triangles, or twice in one direction.
    pub non_manifold_edges: usize,
    /// Closed and consistently oriented.
    pub watertight: bool,
}

impl MeshReport {
    /// One line for a warning, or `None` when the mesh is clean.
    pub fn warning(&self) -> Option<String> {
        if self.watertight && self.degenerate == 0 && self.duplicate == 0 {
            return None;
        }
        Some(format!(
            "{} degenerate and {} duplicate triangles, {} open and {} non-manifold edges{}",
            self.degenerate,
            self.duplicate,
            self.boundary_edges,
            self.non_manifold_edges,
            if self.watertight {
                ""
            } else {
                ": not watertight"
            }
        ))
    }
}

/// The smallest extent (metres) a loaded mesh may have along its longest axis: below it, the
/// `f32` geometry that collision and mass properties are computed in has no usable hull.
pub const MIN_EXTENT: f64 = 1e-5;

/// The largest distance (metres) of a loaded vertex from the origin.
pub const MAX_COORDINATE: f64 = 1e6;

/// The thinnest a mesh may be, as a share of its extent: flatter, and it has no 3-D hull.
pub const MIN_THICKNESS: f64 = 1e-4;

/// Why a mesh file was refused.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// The mesh file could not be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The mesh file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The file's content is not a mesh of its format.
    #[error("{path}: not a valid {format} mesh: {message}")]
    Format {
        /// The mesh file.
        path: PathBuf,
        /// The format it was read as: `"STL"` or `"OBJ"`.
        format: &'static str,
        /// What the reader found wrong.
        message: String,
    },
    /// The file's extension is neither `.stl` nor `.obj`.
    #[error("{path}: unsupported mesh format '{ext}' (supported: stl, obj)")]
    Unsupported {
        /// The mesh file.
        path: PathBuf,
        /// Its extension, lowercased; empty when it has none.
        ext: String,
    },
    /// A vertex has a NaN or infinite coordinate.
    #[error("{path}: vertex {index} is not finite")]
    NonFinite {
        /// The mesh file.
        path: PathBuf,
        /// The 0-based index of the first such vertex.
        index: usize,
    },
    /// The file holds no triangle.
    #[error("{path}: the mesh has no triangles")]
    Empty {
        /// The mesh file.
        path: PathBuf,
    },
    /// A scale factor is zero, negative or not finite.
    #[error("{path}: scale {scale:?} must be finite and positive on every axis")]
    Scale {
        /// The mesh file.
        path: PathBuf,
        /// The scale factors given, x, y and z.
        scale: [f64; 3],
    },
    /// A vertex lies beyond [`MAX_COORDINATE`], or the mesh is smaller than [`MIN_EXTENT`] or
    /// flat or a line (thinner than [`MIN_THICKNESS`] of its extent), so it has no 3-D hull.
    #[error("{path}: the mesh has no 3-D extent: {message}")]
    Degenerate {
        /// The mesh file.
        path: PathBuf,
        /// What is degenerate about it.
        message: String,
    },
    /// A triangle refers to a vertex that does not exist.
    #[error("{path}: triangle {index} refers to vertex {vertex}, but there are {count}")]
    BadIndex {
        /// The mesh file.
        path: PathBuf,
        /// The 0-based index of the triangle.
        index: usize,
        /// The 0-based vertex index it holds.
        vertex: u32,
        /// How many vertices the mesh has.
        count: usize,
    },
}

impl TriMesh {
    /// Reads an STL or OBJ file (chosen by extension), multiplying coordinates by `scale` (each
    /// axis finite and > 0; a negative one would mirror the mesh inside out).
    pub fn load(path: &Path, scale: [f64; 3]) -> Result<Self, MeshError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .unwrap_or_default();
        let bytes = std::fs::read(path).map_err(|source| MeshError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_bytes(&bytes, &ext, path, scale)
    }

    /// Parses file contents of format `ext` ("stl" or "obj"); `path` names the source in errors.
    pub fn from_bytes(
        bytes: &[u8],
        ext: &str,
        path: &Path,
        scale: [f64; 3],
    ) -> Result<Self, MeshError> {
        if !scale.iter().all(|s| s.is_finite() && *s > 0.0) {
            return Err(MeshError::Scale {
                path: path.to_path_buf(),
                scale,
            });
        }
        let mut mesh = match ext {
            "stl" => read_stl(bytes, path)?,
            "obj" => read_obj(bytes, path)?,
            _ => {
                return Err(MeshError::Unsupported {
                    path: path.to_path_buf(),
                    ext: ext.to_string(),
                });
            }
        };
        mesh.weld();
        for v in &mut mesh.vertices {
            v.x *= scale[0];
            v.y *= scale[1];
            v.z *= scale[2];
        }
        mesh.validate(path)?;
        mesh.check_solid(path)?;
        Ok(mesh)
    }

    /// Refuses a mesh with no 3-D hull: vertices all (nearly) coincident, on a line or in a plane,
    /// an extent under [`MIN_EXTENT`], or a vertex farther than [`MAX_COORDINATE`] from the origin
    /// (which `f32` geometry cannot hold to a usable precision) or not finite.
    pub fn check_solid(&self, path: &Path) -> Result<(), MeshError> {
        let bad = |message: String| MeshError::Degenerate {
            path: path.to_path_buf(),
            message,
        };
        if let Some((i, v)) = self
            .vertices
            .iter()
            .enumerate()
            // written so that a NaN is refused too
            .find(|(_, v)| !v.coords.iter().all(|c| c.abs() <= MAX_COORDINATE))
        {
            return Err(bad(format!(
                "vertex {i} at {:?} is beyond {MAX_COORDINATE} m of the origin (check the scale)",
                [v.x, v.y, v.z]
            )));
        }
        let Some(&a) = self.vertices.first() else {
            return Err(bad("no vertices".into()));
        };
        // a, then the vertex farthest from it, from their line, and from their plane: the four
        // corners of a simplex as large as the mesh allows, found in three linear passes
        let farthest = |f: &dyn Fn(&Point3<f64>) -> f64| {
            self.vertices
                .iter()
                .map(|v| (f(v), *v))
                .fold((0.0, a), |best, x| if x.0 > best.0 { x } else { best })
        };
        let (extent, b) = farthest(&|v| (v - a).norm());
        if extent < MIN_EXTENT {
            return Err(bad(format!(
                "its vertices lie within {extent:e} m of each other, under the {MIN_EXTENT:e} m \
                 minimum (check the scale)"
            )));
        }
        let u = (b - a) / extent;
        let (width, c) = farthest(&|v| (v - a - u * u.dot(&(v - a))).norm());
        if width < MIN_THICKNESS * extent {
            return Err(bad(format!(
                "its vertices lie on a line (within {width:e} m over {extent:e} m)"
            )));
        }
        let normal = u.cross(&(c - a)).normalize();
        let (thickness, _) = farthest(&|v| normal.dot(&(v - a)).abs());
        if thickness < MIN_THICKNESS * extent {
            return Err(bad(format!(
                "its vertices lie in a plane (within {thickness:e} m over {extent:e} m; \
                 a solid needs {MIN_THICKNESS:e} of its extent)"
            )));
        }
        Ok(())
    }

    /// Refuses non-finite vertices, out-of-range indices and empty meshes.
    pub fn validate(&self, path: &Path) -> Result<(), MeshError> {
        if let Some(index) = self
            .vertices
            .iter()
            .position(|v| !v.coords.iter().all(|c| c.is_finite()))
        {
            return Err(MeshError::NonFinite {
                path: path.to_path_buf(),
                index,
            });
        }
        if self.triangles.is_empty() {
            return Err(MeshError::Empty {
                path: path.to_path_buf(),
            });
        }
        for (index, t) in self.triangles.iter().enumerate() {
            if let Some(&vertex) = t.iter().find(|&&v| v as usize >= self.vertices.len()) {
                return Err(MeshError::BadIndex {
                    path: path.to_path_buf(),
                    index,
                    vertex,
                    count: self.vertices.len(),
                });
            }
        }
        Ok(())
    }

    /// An axis-aligned box of full sizes `size` (metres) with one corner at the origin: 8 vertices,
    /// 12 outward-facing triangles.
    pub fn cuboid(size: [f64; 3]) -> Self {
        let vertices = (0..8)
            .map(|i| {
                Point3::new(
                    (i & 1) as f64 * size[0],
                    ((i >> 1) & 1) as f64 * size[1],
                    ((i >> 2) & 1) as f64 * size[2],
                )
            })
            .collect();
        let triangles = vec![
            [0, 2, 1],
            [1, 2, 3],
            [4, 5, 6],
            [5, 7, 6],
            [0, 1, 4],
            [1, 5, 4],
            [2, 6, 3],
            [3, 6, 7],
            [0, 4, 2],
            [2, 4, 6],
            [1, 3, 5],
            [3, 7, 5],
        ];
        Self {
            vertices,
            triangles,
        }
    }

    /// Merges vertices at bit-identical positions (OBJ files split them by normal or texture
    /// coordinate), so that shared edges are seen as shared.
    pub fn weld(&mut self) {
        let n = self.vertices.len();
        // a mesh with indices past the end is left as it is, for `validate` to report
        if self
            .triangles
            .iter()
            .any(|t| t.iter().any(|&i| i as usize >= n))
        {
            return;
        }
        let mut index = std::collections::HashMap::new();
        let mut vertices = Vec::new();
        let remap: Vec<u32> = self
            .vertices
            .iter()
            .map(|v| {
                let key = [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
                *index.entry(key).or_insert_with(|| {
                    vertices.push(*v);
                    (vertices.len() - 1) as u32
                })
            })
            .collect();
        for t in &mut self.triangles {
            for i in t.iter_mut() {
                *i = remap[*i as usize];
            }
        }
        self.vertices = vertices;
    }

    /// Counts of what makes a mesh unfit for mass properties or physics.
    pub fn inspect(&self) -> MeshReport {
        use std::collections::HashMap;
        let mut r = MeshReport::default();
        let mut faces = std::collections::HashSet::new();
        // directed edge -> count; a closed, consistently oriented mesh has each directed edge once
        // and its reverse once
        let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
        for t in &self.triangles {
            let [a, b, c] = t.map(|i| self.vertices[i as usize]);
            if (b - a).cross(&(c - a)).norm() <= 1e-14
                || t[0] == t[1]
                || t[1] == t[2]
                || t[0] == t[2]
            {
                r.degenerate += 1;
                continue;
            }
            let mut key = *t;
            key.sort_unstable();
            if !faces.insert(key) {
                r.duplicate += 1;
                continue;
            }
            for (u, v) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                *edges.entry((u, v)).or_default() += 1;
            }
        }
        for (&(u, v), &n) in &edges {
            let back = edges.get(&(v, u)).copied().unwrap_or(0);
            if n > 1 || back > 1 {
                r.non_manifold_edges += 1;
            } else if back == 0 {
                r.boundary_edges += 1;
            }
        }
        r.watertight = r.boundary_edges == 0 && r.non_manifold_edges == 0 && !edges.is_empty();
        r
    }

    /// Wavefront OBJ text: each line of `header` as a `#` comment, then `v x y z` per vertex and
    /// `f a b c` per triangle (1-based). Coordinates are written as the shortest decimal that
    /// parses back to the same `f64`.
    ///
    /// Our reader ([`TriMesh::from_bytes`], through tobj) keeps coordinates as `f32` and numbers
    /// vertices in the order the faces first use them, so a mesh comes back identical only when its
    /// coordinates are `f32` values and its vertices are in first-use order (the procedural meshes
    /// are made so); otherwise it comes back renumbered and within `f32` rounding.
    pub fn to_obj(&self, header: &str) -> String {
        use std::fmt::Write;
        let mut s = String::with_capacity(64 * self.vertices.len() + 24 * self.triangles.len());
        for line in header.lines() {
            let _ = writeln!(s, "#{}{line}", if line.is_empty() { "" } else { " " });
        }
        for v in &self.vertices {
            let _ = writeln!(s, "v {} {} {}", v.x, v.y, v.z);
        }
        for t in &self.triangles {
            let _ = writeln!(s, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
        }
        s
    }

    /// Vertices as parry's `f32` points.
    pub fn parry_vertices(&self) -> Vec<parry3d::math::Vector> {
        self.vertices
            .iter()
            .map(|p| parry3d::math::Vector::new(p.x as f32, p.y as f32, p.z as f32))
            .collect()
    }
}

fn read_stl(bytes: &[u8], path: &Path) -> Result<TriMesh, MeshError> {
    let err = |message: String| MeshError::Format {
        path: path.to_path_buf(),
        format: "STL",
        message,
    };
    // A binary STL's size is fixed by its triangle count; checking it first keeps a truncated or
    // garbage file from reaching the reader with an absurd count.
    let binary_ok = bytes.len() >= 84 && {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
        bytes.len() as u64 == 84 + 50 * n
    };
    let ascii = bytes.trim_ascii_start().starts_with(b"solid");
    if !binary_ok && !ascii {
        return Err(err(if bytes.len() >= 84 {
            let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
            format!(
                "binary header promises {n} triangles ({} bytes) but the file has {} bytes",
                84 + 50 * n,
                bytes.len()
            )
        } else {
            format!("{} bytes is too short for an STL file", bytes.len())
        }));
    }
    let mut cursor = std::io::Cursor::new(bytes);
    let m = stl_io::read_stl(&mut cursor).map_err(|e| err(e.to_string()))?;
    Ok(TriMesh {
        vertices: m
            .vertices
            .iter()
            .map(|v| Point3::new(v.0[0] as f64, v.0[1] as f64, v.0[2] as f64))
            .collect(),
        triangles: m
            .faces
            .iter()
            .map(|f| f.vertices.map(|i| i as u32))
            .collect(),
    })
}

fn read_obj(bytes: &[u8], path: &Path) -> Result<TriMesh, MeshError> {
    let opts = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        ..Default::default()
    };
    let mut reader = std::io::BufReader::new(bytes);
    // materials are irrelevant to collision; a missing .mtl must not fail the load
    let (models, _) =
        tobj::load_obj_buf(&mut reader, &opts, |_| Ok(Default::default())).map_err(|e| {
            MeshError::Format {
                path: path.to_path_buf(),
                format: "OBJ",
                message: e.to_string(),
            }
        })?;
    let mut mesh = TriMesh::default();
    for m in models {
        let base = mesh.vertices.len() as u32;
        mesh.vertices.extend(
            m.mesh
                .positions
                .chunks_exact(3)
                .map(|p| Point3::new(p[0] as f64, p[1] as f64, p[2] as f64)),
        );
        mesh.triangles.extend(
            m.mesh
                .indices
                .chunks_exact(3)
                .map(|t| [t[0] + base, t[1] + base, t[2] + base]),
        );
    }
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str, bytes: &[u8]) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("sg-mesh-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    }

    /// Two facets of a tetrahedron: open, but with a 3-D hull.
    const ASCII: &str = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nfacet normal 0 -1 0\nouter loop\nvertex 0 0 0\nvertex 0 0 1\nvertex 1 0 0\nendloop\nendfacet\nendsolid t\n";

    #[test]
    fn reads_ascii_stl_and_scales() {
        let m = TriMesh::load(&tmp("a.stl", ASCII.as_bytes()), [0.001; 3]).unwrap();
        assert_eq!(m.triangles.len(), 2);
        assert!(m.vertices.iter().any(|v| (v.x - 0.001).abs() < 1e-12));
    }

    #[test]
    fn truncated_binary_stl_is_an_error() {
        let mut b = vec![0u8; 80];
        b.extend_from_slice(&1000u32.to_le_bytes());
        b.extend_from_slice(&[0u8; 120]);
        let e = TriMesh::load(&tmp("t.stl", &b), [1.0; 3])
            .unwrap_err()
            .to_string();
        assert!(e.contains("t.stl") && e.contains("1000"), "{e}");
    }

    #[test]
    fn garbage_is_an_error_not_a_panic() {
        assert!(TriMesh::load(&tmp("g.stl", b"hello"), [1.0; 3]).is_err());
        assert!(TriMesh::load(&tmp("g.obj", b"f 1 2 3\nv x y z\n"), [1.0; 3]).is_err());
        assert!(TriMesh::load(&tmp("g.dae", b"<x/>"), [1.0; 3]).is_err());
    }

    #[test]
    fn reads_obj() {
        let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n";
        let m = TriMesh::load(&tmp("a.obj", obj.as_bytes()), [1.0; 3]).unwrap();
        assert_eq!((m.vertices.len(), m.triangles.len()), (4, 4));
    }

    #[test]
    fn obj_text_round_trips_through_our_reader() {
        // f32 coordinates (what the reader keeps), vertices in first-use order
        let c = |x: f32| x as f64;
        let m = TriMesh {
            vertices: vec![
                Point3::new(c(0.1), c(-0.0375), c(0.0)),
                Point3::new(c(1.0 / 3.0), c(1e-7), c(-0.0)),
                Point3::new(c(-0.2), c(0.3), c(123.456)),
                Point3::new(c(0.05), c(0.05), c(-7.25e-3)),
            ],
            triangles: vec![[0, 1, 2], [0, 3, 1], [1, 3, 2], [0, 2, 3]],
        };
        let obj = m.to_obj("line one\n\nline three");
        assert!(obj.starts_with("# line one\n#\n# line three\nv "), "{obj}");
        assert!(obj.ends_with("f 1 3 4\n"), "{obj}");
        let back =
            TriMesh::from_bytes(obj.as_bytes(), "obj", Path::new("rt.obj"), [1.0; 3]).unwrap();
        assert_eq!(back.triangles, m.triangles);
        assert_eq!(back.vertices.len(), m.vertices.len());
        for (a, b) in back.vertices.iter().zip(&m.vertices) {
            assert!((a - b).norm() <= 1e-12, "{a} vs {b}");
        }
    }

    #[test]
    fn obj_text_keeps_full_f64_precision() {
        let v = [1.0 / 3.0, -std::f64::consts::PI * 1e-3, 1e-300, 0.1 + 0.2];
        let m = TriMesh {
            vertices: vec![Point3::new(v[0], v[1], v[2]), Point3::new(v[3], 0.0, 1.0)],
            triangles: vec![],
        };
        let parsed: Vec<f64> = m
            .to_obj("")
            .lines()
            .filter_map(|l| l.strip_prefix("v "))
            .flat_map(|l| {
                l.split(' ')
                    .map(|x| x.parse::<f64>().unwrap())
                    .collect::<Vec<_>>()
            })
            .collect();
        assert_eq!(parsed, vec![v[0], v[1], v[2], v[3], 0.0, 1.0]);
    }

    #[test]
    fn scales_that_are_not_finite_and_positive_are_refused() {
        let p = tmp("s.stl", ASCII.as_bytes());
        for s in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = TriMesh::load(&p, [1.0, s, 1.0]).unwrap_err().to_string();
            assert!(
                e.contains("s.stl") && e.contains("finite and positive"),
                "{e}"
            );
        }
    }

    #[test]
    fn meshes_without_a_3d_hull_are_refused() {
        let tetra = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n";
        let cases = [
            // all vertices at one point
            ("v 1 1 1\nv 1 1 1\nv 1 1 1\nf 1 2 3\n", [1.0; 3], "within"),
            (
                "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n",
                [1.0; 3],
                "on a line",
            ),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n",
                [1.0; 3],
                "in a plane",
            ),
            (tetra, [1e-30; 3], "minimum"),
            (tetra, [1e300; 3], "beyond"),
        ];
        for (obj, scale, want) in cases {
            let e = TriMesh::load(&tmp("d.obj", obj.as_bytes()), scale)
                .unwrap_err()
                .to_string();
            assert!(e.contains("d.obj") && e.contains(want), "{e}");
        }
        assert!(TriMesh::load(&tmp("ok.obj", tetra.as_bytes()), [1e-3; 3]).is_ok());
    }

    #[test]
    fn non_finite_vertex_is_an_error() {
        let obj = "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n";
        let r = TriMesh::load(&tmp("n.obj", obj.as_bytes()), [1.0; 3]);
        assert!(r.is_err());
    }
}
