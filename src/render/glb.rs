//! A [`Scene`] as a glTF 2.0 binary (`.glb`): a JSON chunk and one binary buffer, each padded to
//! four bytes. One node per scene node (with its own mesh and a material by colour) under a root
//! node that turns our z-up world into glTF's y-up; polylines as line primitives; the animation
//! as translation and rotation channels (linear) on the nodes it moves.

use serde_json::{Value, json};

use super::{Color, Scene};
use crate::math::Iso;

const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;
const FLOAT: u32 = 5126;
const UNSIGNED_INT: u32 = 5125;
const TRIANGLES: u32 = 4;
const LINES: u32 = 1;

/// The binary buffer and the JSON arrays that index into it, filled together.
#[derive(Default)]
struct Builder {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Builder {
    /// Adds a buffer view over `bytes` (aligned to 4) and returns its index.
    fn view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let mut v = json!({
            "buffer": 0,
            "byteOffset": self.bin.len(),
            "byteLength": bytes.len(),
        });
        if let Some(t) = target {
            v["target"] = json!(t);
        }
        self.bin.extend_from_slice(bytes);
        self.views.push(v);
        self.views.len() - 1
    }

    /// An accessor of float vectors (`width` 1, 3 or 4), with min and max when `bounds` (glTF
    /// asks for them on positions and animation inputs; we give them for normals too).
    fn floats(&mut self, data: &[f32], width: usize, target: Option<u32>, bounds: bool) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|v| v.to_le_bytes()).collect();
        let view = self.view(&bytes, target);
        let kind = match width {
            1 => "SCALAR",
            3 => "VEC3",
            _ => "VEC4",
        };
        let mut a = json!({
            "bufferView": view,
            "componentType": FLOAT,
            "count": data.len() / width,
            "type": kind,
        });
        if bounds {
            let (mut lo, mut hi) = (vec![f32::INFINITY; width], vec![f32::NEG_INFINITY; width]);
            for c in data.chunks(width) {
                for i in 0..width {
                    lo[i] = lo[i].min(c[i]);
                    hi[i] = hi[i].max(c[i]);
                }
            }
            a["min"] = json!(lo);
            a["max"] = json!(hi);
        }
        self.accessors.push(a);
        self.accessors.len() - 1
    }

    fn indices(&mut self, data: &[u32]) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|v| v.to_le_bytes()).collect();
        let view = self.view(&bytes, Some(ELEMENT_ARRAY_BUFFER));
        self.accessors.push(json!({
            "bufferView": view,
            "componentType": UNSIGNED_INT,
            "count": data.len(),
            "type": "SCALAR",
        }));
        self.accessors.len() - 1
    }
}

/// Materials by colour, in order of first use.
#[derive(Default)]
struct Materials(Vec<Color>);

impl Materials {
    fn index(&mut self, c: Color) -> usize {
        match self.0.iter().position(|m| *m == c) {
            Some(i) => i,
            None => {
                self.0.push(c);
                self.0.len() - 1
            }
        }
    }

    fn json(&self) -> Vec<Value> {
        self.0
            .iter()
            .enumerate()
            .map(|(i, c)| {
                json!({
                    "name": format!("colour{i}"),
                    "pbrMetallicRoughness": {
                        "baseColorFactor": c,
                        "metallicFactor": 0.0,
                        "roughnessFactor": 0.8,
                    },
                })
            })
            .collect()
    }
}

/// glTF's translation and rotation (x, y, z, w) of a pose.
fn trs(p: &Iso) -> ([f32; 3], [f32; 4]) {
    let t = p.translation.vector.cast::<f32>();
    let q = p.rotation.quaternion().cast::<f32>();
    ([t.x, t.y, t.z], [q.i, q.j, q.k, q.w])
}

/// Nodes in the GLB of `scene`: the root, one per scene node and one per polyline of two
/// points or more.
pub fn node_count(scene: &Scene) -> usize {
    1 + scene.nodes.len() + scene.lines.iter().filter(|l| l.points.len() >= 2).count()
}

/// The GLB bytes of `scene`. Same scene, same bytes.
pub fn write(scene: &Scene) -> Vec<u8> {
    let mut b = Builder::default();
    let mut materials = Materials::default();
    let (mut nodes, mut meshes) = (Vec::new(), Vec::new());
    for n in &scene.nodes {
        let (t, r) = trs(&n.pose);
        let mut node = json!({ "name": n.name, "translation": t, "rotation": r });
        // glTF has no empty accessors: a node with nothing to draw keeps its place, meshless
        if n.mesh.indices.is_empty() {
            nodes.push(node);
            continue;
        }
        let pos: Vec<f32> = n.mesh.positions.iter().flatten().copied().collect();
        let nor: Vec<f32> = n.mesh.normals.iter().flatten().copied().collect();
        let p = b.floats(&pos, 3, Some(ARRAY_BUFFER), true);
        let q = b.floats(&nor, 3, Some(ARRAY_BUFFER), true);
        let i = b.indices(&n.mesh.indices);
        meshes.push(json!({
            "name": n.name,
            "primitives": [{
                "attributes": { "POSITION": p, "NORMAL": q },
                "indices": i,
                "material": materials.index(n.color),
                "mode": TRIANGLES,
            }],
        }));
        node["mesh"] = json!(meshes.len() - 1);
        nodes.push(node);
    }
    for l in &scene.lines {
        // a polyline as line segments between consecutive points
        let pos: Vec<f32> = l.points.iter().flatten().map(|&v| v as f32).collect();
        let idx: Vec<u32> = (1..l.points.len() as u32)
            .flat_map(|k| [k - 1, k])
            .collect();
        if l.points.len() < 2 {
            continue;
        }
        let p = b.floats(&pos, 3, Some(ARRAY_BUFFER), true);
        let i = b.indices(&idx);
        meshes.push(json!({
            "name": l.name,
            "primitives": [{
                "attributes": { "POSITION": p },
                "indices": i,
                "material": materials.index(l.color),
                "mode": LINES,
            }],
        }));
        nodes.push(json!({ "name": l.name, "mesh": meshes.len() - 1 }));
    }
    // children of the root are 1..; the root turns z up into y up (-90 degrees about x)
    let children: Vec<usize> = (1..=nodes.len()).collect();
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let mut all = vec![json!({
        "name": "world (z up)",
        "rotation": [-h, 0.0, 0.0, h],
        "children": children,
    })];
    all.extend(nodes);
    let mut doc = json!({
        "asset": { "version": "2.0", "generator": "sharedgrasp render" },
        "scene": 0,
        "scenes": [{ "name": "sharedgrasp", "nodes": [0] }],
        "nodes": all,
        "meshes": meshes,
        "materials": materials.json(),
    });
    if let Some(a) = scene.animation.as_ref().filter(|a| !a.times.is_empty()) {
        let times: Vec<f32> = a.times.iter().map(|&t| t as f32).collect();
        let input = b.floats(&times, 1, None, true);
        let (mut samplers, mut channels) = (Vec::new(), Vec::new());
        for track in &a.tracks {
            let (mut ts, mut rs) = (Vec::new(), Vec::new());
            let mut last: Option<[f32; 4]> = None;
            for p in &track.poses {
                let (t, mut r) = trs(p);
                // the same rotation, on the same side of the sphere as the last keyframe's,
                // so that interpolation takes the short way
                if let Some(l) = last
                    && l.iter().zip(&r).map(|(a, b)| a * b).sum::<f32>() < 0.0
                {
                    r = r.map(|v| -v);
                }
                last = Some(r);
                ts.extend(t);
                rs.extend(r);
            }
            for (path, data, width) in [("translation", ts, 3), ("rotation", rs, 4)] {
                let output = b.floats(&data, width, None, false);
                samplers.push(json!({
                    "input": input,
                    "output": output,
                    "interpolation": "LINEAR",
                }));
                channels.push(json!({
                    "sampler": samplers.len() - 1,
                    "target": { "node": track.node + 1, "path": path },
                }));
            }
        }
        doc["animations"] = json!([{
            "name": a.name,
            "samplers": samplers,
            "channels": channels,
        }]);
    }
    while !b.bin.len().is_multiple_of(4) {
        b.bin.push(0);
    }
    doc["buffers"] = json!([{ "byteLength": b.bin.len() }]);
    doc["bufferViews"] = json!(b.views);
    doc["accessors"] = json!(b.accessors);
    let mut text = serde_json::to_vec(&doc).expect("a JSON value serialises");
    while !text.len().is_multiple_of(4) {
        text.push(b' ');
    }
    let total = 12 + 8 + text.len() + 8 + b.bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend((total as u32).to_le_bytes());
    out.extend((text.len() as u32).to_le_bytes());
    out.extend(b"JSON");
    out.extend(text);
    out.extend((b.bin.len() as u32).to_le_bytes());
    out.extend(b"BIN\0");
    out.extend(b.bin);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::{Animation, Mesh, Node, Polyline, Track};
    use nalgebra::Vector3;

    fn scene() -> Scene {
        let cube = Mesh::cuboid(Vector3::new(0.1, 0.1, 0.1));
        let node = |name: &str, color| Node {
            name: name.into(),
            mesh: cube.clone(),
            color,
            pose: Iso::translation(0.0, 0.0, 0.1),
        };
        Scene {
            nodes: vec![
                node("a", [1.0, 0.0, 0.0, 1.0]),
                node("b", [1.0, 0.0, 0.0, 1.0]),
                node("c", [0.0, 1.0, 0.0, 1.0]),
                Node {
                    mesh: Mesh::default(),
                    ..node("empty", [0.0, 0.0, 1.0, 1.0])
                },
            ],
            lines: vec![Polyline {
                name: "path".into(),
                points: vec![[0.0; 3], [0.1, 0.0, 0.0], [0.1, 0.1, 0.0]],
                color: [0.0, 0.0, 0.0, 1.0],
            }],
            animation: Some(Animation {
                name: "motion".into(),
                times: vec![0.0, 0.5, 1.0],
                tracks: vec![Track {
                    node: 2,
                    poses: (0..3)
                        .map(|k| Iso::rotation(Vector3::z() * (2.0 * k as f64)))
                        .collect(),
                }],
            }),
            ..Scene::default()
        }
    }

    #[test]
    fn chunks_are_padded_and_sized() {
        let bytes = write(&scene());
        assert_eq!(&bytes[0..4], b"glTF");
        let total = u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize;
        assert_eq!(total, bytes.len());
        let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
        assert_eq!(json_len % 4, 0);
        assert_eq!(&bytes[16..20], b"JSON");
        let doc: Value = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
        let bin = 20 + json_len;
        let bin_len = u32::from_le_bytes(bytes[bin..bin + 4].try_into().unwrap()) as usize;
        assert_eq!(bin_len % 4, 0);
        assert_eq!(&bytes[bin + 4..bin + 8], b"BIN\0");
        assert_eq!(doc["buffers"][0]["byteLength"], bin_len);
        // root + three meshes + an empty node + the polyline; two colours of mesh and one of
        // line (the empty node's is never used)
        assert_eq!(doc["nodes"].as_array().unwrap().len(), 6);
        assert_eq!(node_count(&scene()), 6);
        assert!(doc["nodes"][4].get("mesh").is_none());
        assert_eq!(doc["materials"].as_array().unwrap().len(), 3);
        assert_eq!(doc["meshes"][3]["primitives"][0]["mode"], LINES);
        // the animated node is "c", behind the root
        assert_eq!(doc["animations"][0]["channels"][0]["target"]["node"], 3);
    }

    #[test]
    fn rotations_keep_to_one_hemisphere() {
        let bytes = write(&scene());
        let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
        let doc: Value = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
        let bin = &bytes[20 + json_len + 8..];
        let out = doc["animations"][0]["samplers"][1]["output"]
            .as_u64()
            .unwrap() as usize;
        let view = doc["accessors"][out]["bufferView"].as_u64().unwrap() as usize;
        let off = doc["bufferViews"][view]["byteOffset"].as_u64().unwrap() as usize;
        let q: Vec<f32> = bin[off..off + 48]
            .chunks(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect();
        for k in 0..2 {
            let dot: f32 = (0..4).map(|i| q[4 * k + i] * q[4 * k + 4 + i]).sum();
            assert!(dot >= 0.0, "{q:?}");
        }
        assert_eq!(
            write(&scene()),
            bytes,
            "the same scene gives the same bytes"
        );
    }
}
