//! A still of a [`Scene`]: an orthographic, z-buffered rasteriser with Lambert shading, seen
//! from a fixed oblique direction (in front of and above the table, to the robot's right) and
//! fitted to the scene's bounds (or its `focus`), on white; written as an 8-bit RGB PNG.
//!
//! Animated nodes are drawn at their first keyframe, and again, paler, at each of the scene's
//! ghost times.

use nalgebra::{Point3, Vector3};

use super::{Color, Mesh, Scene, paler};
use crate::math::Iso;

/// Viewing direction: azimuth about world z from +x, and elevation, radians.
const AZIMUTH: f64 = 0.95;
const ELEVATION: f64 = 0.55;
/// Share of the picture the fitted scene spans, so that nothing touches the edges.
const FILL: f64 = 0.92;
/// How much paler ghosts are than the solid scene.
const GHOST: f32 = 0.6;

/// An RGB picture with a depth buffer; depth grows toward the viewer.
#[derive(Debug, Clone, PartialEq)]
pub struct Canvas {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Row-major, top row first, three bytes a pixel.
    pub rgb: Vec<u8>,
    depth: Vec<f64>,
}

impl Canvas {
    /// A white canvas.
    pub fn new(width: u32, height: u32) -> Self {
        let n = width as usize * height as usize;
        Self {
            width,
            height,
            rgb: vec![255; 3 * n],
            depth: vec![f64::NEG_INFINITY; n],
        }
    }

    /// The pixel at column `x`, row `y` (from the top).
    #[cfg(test)]
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        let i = 3 * (y as usize * self.width as usize + x as usize);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// Sets a pixel if `depth` is nearer than what is there (a tie keeps the earlier).
    fn plot(&mut self, x: i64, y: i64, depth: f64, c: [u8; 3]) {
        if x < 0 || y < 0 || x >= self.width as i64 || y >= self.height as i64 {
            return;
        }
        let k = y as usize * self.width as usize + x as usize;
        if depth > self.depth[k] {
            self.depth[k] = depth;
            self.rgb[3 * k..3 * k + 3].copy_from_slice(&c);
        }
    }

    /// Fills a triangle given in pixel coordinates (x right, y down) with a depth at each
    /// corner: every pixel whose centre lies inside, either winding.
    pub fn triangle(&mut self, v: [[f64; 3]; 3], c: [u8; 3]) {
        let edge = |a: [f64; 3], b: [f64; 3], x: f64, y: f64| {
            (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0])
        };
        let area = edge(v[0], v[1], v[2][0], v[2][1]);
        if area.abs() < 1e-12 || !area.is_finite() {
            return;
        }
        let lo = |i: usize| v.iter().map(|p| p[i]).fold(f64::INFINITY, f64::min);
        let hi = |i: usize| v.iter().map(|p| p[i]).fold(f64::NEG_INFINITY, f64::max);
        let x0 = lo(0).floor().max(0.0) as i64;
        let x1 = hi(0).ceil().min(self.width as f64) as i64;
        let y0 = lo(1).floor().max(0.0) as i64;
        let y1 = hi(1).ceil().min(self.height as f64) as i64;
        for y in y0..y1 {
            for x in x0..x1 {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let w0 = edge(v[1], v[2], px, py) / area;
                let w1 = edge(v[2], v[0], px, py) / area;
                let w2 = edge(v[0], v[1], px, py) / area;
                if w0 >= 0.0 && w1 >= 0.0 && w2 >= 0.0 {
                    self.plot(x, y, w0 * v[0][2] + w1 * v[1][2] + w2 * v[2][2], c);
                }
            }
        }
    }

    /// A line two pixels wide between two points in pixel coordinates with depths.
    pub fn line(&mut self, a: [f64; 3], b: [f64; 3], c: [u8; 3]) {
        let steps = (b[0] - a[0]).abs().max((b[1] - a[1]).abs()).ceil().max(1.0) as usize;
        for k in 0..=steps {
            let t = k as f64 / steps as f64;
            let p: Vec<f64> = (0..3).map(|i| a[i] + (b[i] - a[i]) * t).collect();
            let (x, y) = (p[0].floor() as i64, p[1].floor() as i64);
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                self.plot(x + dx, y + dy, p[2], c);
            }
        }
    }
}

/// The fixed oblique orthographic view, scaled and centred on a box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    right: Vector3<f64>,
    up: Vector3<f64>,
    /// From the scene toward the viewer.
    toward: Vector3<f64>,
    scale: f64,
    center: (f64, f64),
    size: (f64, f64),
}

impl View {
    /// The view that fits the world points `points` into a `width` x `height` picture.
    pub fn fit(points: impl IntoIterator<Item = [f64; 3]>, width: u32, height: u32) -> Self {
        let toward = Vector3::new(
            ELEVATION.cos() * AZIMUTH.cos(),
            ELEVATION.cos() * AZIMUTH.sin(),
            ELEVATION.sin(),
        );
        let right = Vector3::z().cross(&toward).normalize();
        let up = toward.cross(&right);
        let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, 0.0, 0.0);
        for p in points {
            let p = Vector3::from(p);
            let (x, y) = (p.dot(&right), p.dot(&up));
            if x0 > x1 {
                (y0, y1) = (y, y);
            }
            (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
        }
        if x0 > x1 {
            (x0, x1) = (-1.0, 1.0);
            (y0, y1) = (-1.0, 1.0);
        }
        let (w, h) = (width as f64, height as f64);
        let span = |d: f64| if d > 1e-9 { d } else { 1e-9 };
        let scale = (FILL * w / span(x1 - x0)).min(FILL * h / span(y1 - y0));
        Self {
            right,
            up,
            toward,
            scale,
            center: ((x0 + x1) / 2.0, (y0 + y1) / 2.0),
            size: (w, h),
        }
    }

    /// Pixel x (right), y (down) and depth (toward the viewer, metres) of a world point.
    pub fn project(&self, p: &Vector3<f64>) -> [f64; 3] {
        [
            self.size.0 / 2.0 + self.scale * (p.dot(&self.right) - self.center.0),
            self.size.1 / 2.0 - self.scale * (p.dot(&self.up) - self.center.1),
            p.dot(&self.toward),
        ]
    }

    /// Lambert shade of a face with world normal `n`, lit from above the viewer's left: a
    /// face seen from behind is shaded as its front.
    fn shade(&self, n: &Vector3<f64>, c: Color) -> [u8; 3] {
        let n = if n.dot(&self.toward) < 0.0 { -n } else { *n };
        let light = (self.toward * 0.7 + self.up * 0.6 - self.right * 0.3).normalize();
        let k = 0.35 + 0.65 * n.dot(&light).max(0.0);
        let ch = |v: f32| ((v as f64 * k).clamp(0.0, 1.0) * 255.0).round() as u8;
        [ch(c[0]), ch(c[1]), ch(c[2])]
    }

    /// Draws a mesh at `pose`.
    pub fn draw(&self, canvas: &mut Canvas, mesh: &Mesh, pose: &Iso, c: Color) {
        for t in mesh.indices.chunks_exact(3) {
            let w: Vec<Vector3<f64>> = t
                .iter()
                .map(|&i| {
                    let p = mesh.positions[i as usize];
                    (pose * Point3::new(p[0] as f64, p[1] as f64, p[2] as f64)).coords
                })
                .collect();
            let n = (w[1] - w[0]).cross(&(w[2] - w[0]));
            let len = n.norm();
            if len.is_nan() || len <= 1e-14 {
                continue;
            }
            let v = [
                self.project(&w[0]),
                self.project(&w[1]),
                self.project(&w[2]),
            ];
            canvas.triangle(v, self.shade(&(n / len), c));
        }
    }
}

/// Every world point the still shows: the nodes at their poses and the ghost times, the lines.
fn scene_points(scene: &Scene) -> Vec<[f64; 3]> {
    let mut out: Vec<[f64; 3]> = Vec::new();
    for n in &scene.nodes {
        out.extend(n.mesh.points_at(&n.pose));
    }
    for (i, pose) in ghosts(scene) {
        out.extend(scene.nodes[i].mesh.points_at(&pose));
    }
    for l in &scene.lines {
        out.extend(&l.points);
    }
    out
}

/// (node, pose) of each animated node at each ghost time.
fn ghosts(scene: &Scene) -> impl Iterator<Item = (usize, Iso)> + '_ {
    scene.animation.iter().flat_map(move |a| {
        scene.ghosts.iter().flat_map(move |&t| {
            let k = a.frame_at(t);
            a.tracks
                .iter()
                .filter_map(move |tr| tr.poses.get(k).map(|p| (tr.node, *p)))
        })
    })
}

/// Draws `scene` on a `width` x `height` canvas.
pub fn render(scene: &Scene, width: u32, height: u32) -> Canvas {
    let view = match scene.focus {
        Some((lo, hi)) => View::fit(
            (0..8).map(|k| {
                [
                    if k & 1 == 0 { lo[0] } else { hi[0] },
                    if k & 2 == 0 { lo[1] } else { hi[1] },
                    if k & 4 == 0 { lo[2] } else { hi[2] },
                ]
            }),
            width,
            height,
        ),
        None => View::fit(scene_points(scene), width, height),
    };
    let mut canvas = Canvas::new(width, height);
    // solid first: a ghost that coincides with it (a link that has not moved) loses the tie
    for n in &scene.nodes {
        view.draw(&mut canvas, &n.mesh, &n.pose, n.color);
    }
    for (i, pose) in ghosts(scene) {
        let n = &scene.nodes[i];
        view.draw(&mut canvas, &n.mesh, &pose, paler(n.color, GHOST));
    }
    for l in &scene.lines {
        let c = view.shade(&view.toward, l.color);
        // lift the line toward the viewer a little, so that it shows on the surface it follows
        let lift = 2e-3;
        for w in l.points.windows(2) {
            let a = view.project(&Vector3::from(w[0]));
            let b = view.project(&Vector3::from(w[1]));
            canvas.line([a[0], a[1], a[2] + lift], [b[0], b[1], b[2] + lift], c);
        }
    }
    canvas
}

/// The canvas as PNG bytes (8-bit RGB).
pub fn encode_png(canvas: &Canvas) -> Result<Vec<u8>, png::EncodingError> {
    let mut out = Vec::new();
    {
        let mut e = png::Encoder::new(&mut out, canvas.width, canvas.height);
        e.set_color(png::ColorType::Rgb);
        e.set_depth(png::BitDepth::Eight);
        let mut w = e.write_header()?;
        w.write_image_data(&canvas.rgb)?;
        w.finish()?;
    }
    Ok(out)
}

/// `scene` drawn at `width` x `height`, as PNG bytes.
pub fn render_png(scene: &Scene, width: u32, height: u32) -> Result<Vec<u8>, png::EncodingError> {
    encode_png(&render(scene, width, height))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::Node;

    #[test]
    fn a_triangle_covers_its_inside_only() {
        let mut c = Canvas::new(20, 10);
        // right triangle with the corner at the top left, legs of 10 and 8 pixels
        c.triangle(
            [[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [0.0, 8.0, 0.0]],
            [255, 0, 0],
        );
        assert_eq!(c.pixel(1, 1), [255, 0, 0]);
        assert_eq!(c.pixel(4, 3), [255, 0, 0]);
        // beyond the hypotenuse, and right of the triangle
        assert_eq!(c.pixel(8, 6), [255, 255, 255]);
        assert_eq!(c.pixel(15, 1), [255, 255, 255]);
        // a nearer triangle over part of it wins; a farther one does not
        c.triangle(
            [[0.0, 0.0, 1.0], [3.0, 0.0, 1.0], [0.0, 3.0, 1.0]],
            [0, 0, 255],
        );
        c.triangle(
            [[0.0, 0.0, -1.0], [10.0, 0.0, -1.0], [0.0, 10.0, -1.0]],
            [0, 255, 0],
        );
        assert_eq!(c.pixel(0, 0), [0, 0, 255]);
        assert_eq!(c.pixel(4, 3), [255, 0, 0]);
        // the far one shows only where nothing else is
        assert_eq!(c.pixel(0, 8), [0, 255, 0]);
    }

    #[test]
    fn a_fitted_quad_fills_the_middle_and_leaves_the_corners_white() {
        // a horizontal square seen obliquely: a diamond across the middle of the picture
        let mesh = Mesh::from_indexed(
            &[
                Point3::new(-1.0, -1.0, 0.0),
                Point3::new(1.0, -1.0, 0.0),
                Point3::new(1.0, 1.0, 0.0),
                Point3::new(-1.0, 1.0, 0.0),
            ],
            &[[0, 1, 2], [0, 2, 3]],
            false,
        );
        let scene = Scene {
            nodes: vec![Node {
                name: "quad".into(),
                mesh,
                color: [0.0, 0.5, 1.0, 1.0],
                pose: Iso::identity(),
            }],
            ..Scene::default()
        };
        let c = render(&scene, 64, 48);
        let mid = c.pixel(32, 24);
        assert!(mid[2] > mid[0] && mid[0] < 50, "{mid:?}");
        for (x, y) in [(0, 0), (63, 0), (0, 47), (63, 47)] {
            assert_eq!(c.pixel(x, y), [255, 255, 255]);
        }
        let png = encode_png(&c).unwrap();
        assert_eq!(&png[1..4], b"PNG");
    }
}
