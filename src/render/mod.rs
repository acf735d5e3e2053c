//! 3-D pictures of a scenario: a [`Scene`] (coloured triangle meshes at poses, polylines, and an
//! optional keyframed animation) that two writers consume, so that they show the same thing: a
//! glTF 2.0 binary (`.glb`, [`glb::write`]) and a still PNG ([`raster::render_png`]).
//!
//! `content` builds the three scenes a scenario can show (the scene, the grasp candidates
//! coloured by feasibility, a planned pick and place); `mesh` turns collision shapes into
//! triangles. All frames are the world's: metres, z up (the GLB writer turns them y-up).

pub mod content;
pub mod glb;
pub mod mesh;
pub mod raster;

use crate::math::Iso;

pub use content::{Content, RenderRequest, render};
pub use mesh::Mesh;

/// An RGBA colour, each channel 0 to 1.
pub type Color = [f32; 4];

/// One rigid thing drawn: a mesh in its own frame placed at `pose` (world frame).
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// The node's name in the GLB, such as a collision body's name.
    pub name: String,
    /// The triangles, in the node's own frame.
    pub mesh: Mesh,
    /// The node's colour.
    pub color: Color,
    /// The node's pose in the world frame (at the animation's start when animated).
    pub pose: Iso,
}

/// A line through world points (metres), such as the path of the TCP.
#[derive(Debug, Clone, PartialEq)]
pub struct Polyline {
    /// The line's name in the GLB, such as `path`.
    pub name: String,
    /// The points in order, world frame, metres.
    pub points: Vec<[f64; 3]>,
    /// The line's colour.
    pub color: Color,
}

/// The poses of some nodes over time: `poses[k]` at `Animation::times[k]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    /// Index into `Scene::nodes`.
    pub node: usize,
    /// The node's world pose at each keyframe, one per `Animation::times` entry.
    pub poses: Vec<Iso>,
}

/// Keyframes (seconds from the start, increasing), shared by every track; between two
/// keyframes a pose is interpolated linearly (the rotation by slerp).
#[derive(Debug, Clone, PartialEq)]
pub struct Animation {
    /// The animation's name in the GLB, such as `motion`.
    pub name: String,
    /// The keyframe times, seconds, increasing.
    pub times: Vec<f64>,
    /// The animated nodes, one track each.
    pub tracks: Vec<Track>,
}

impl Animation {
    /// Seconds from the first keyframe to the last.
    pub fn duration(&self) -> f64 {
        match (self.times.first(), self.times.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }

    /// The keyframe at or just before `t` (the first for any earlier time).
    pub fn frame_at(&self, t: f64) -> usize {
        self.times.partition_point(|&k| k <= t).saturating_sub(1)
    }
}

/// What is drawn.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scene {
    /// The meshes drawn.
    pub nodes: Vec<Node>,
    /// The lines drawn.
    pub lines: Vec<Polyline>,
    /// The motion of some nodes over time; `None` for a still scene.
    pub animation: Option<Animation>,
    /// Times (seconds) at which the still also shows the animated nodes, paler: the moments of
    /// a motion a single picture should show besides its start.
    pub ghosts: Vec<f64>,
    /// World box (min, max corners) the still's view is fitted to; the whole scene when `None`.
    pub focus: Option<([f64; 3], [f64; 3])>,
}

impl Scene {
    /// Triangles over all nodes.
    pub fn triangles(&self) -> usize {
        self.nodes.iter().map(|n| n.mesh.indices.len() / 3).sum()
    }

    /// Adds a node and returns its index.
    pub fn push(&mut self, node: Node) -> usize {
        self.nodes.push(node);
        self.nodes.len() - 1
    }
}

/// The world box holding `points` (min, max corners); `None` when there are none.
pub fn bounds(points: impl IntoIterator<Item = [f64; 3]>) -> Option<([f64; 3], [f64; 3])> {
    points.into_iter().fold(None, |acc, p| {
        let (mut lo, mut hi) = acc.unwrap_or((p, p));
        for i in 0..3 {
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
        Some((lo, hi))
    })
}

/// A colour moved a share `t` (0 to 1) of the way to white.
pub fn paler(c: Color, t: f32) -> Color {
    [
        c[0] + (1.0 - c[0]) * t,
        c[1] + (1.0 - c[1]) * t,
        c[2] + (1.0 - c[2]) * t,
        c[3],
    ]
}
