//! Where figures are drawn: the same drawing onto a bitmap (written as PNG) and onto SVG, each
//! written atomically, and the font the text is set in.
//!
//! Text needs a font file, and a fresh machine may have none. The font is looked up once per
//! process: `SHAREDGRASP_FONT` when set (only that file; `none` for no font), else the first of
//! a few standard system paths that exists. Without one, the PNG is drawn without its text (the
//! curves and axes still are, with a one-line warning on stderr) and the SVG keeps its text,
//! laid out with estimated widths; the viewer's own fonts set it.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind,
};

use super::PlotError;

/// Environment variable naming the font file for the figures' text (`none`: no font).
pub const FONT_ENV: &str = "SHAREDGRASP_FONT";

/// Standard places of a sans-serif TrueType font (Debian/Ubuntu, Fedora, Arch, macOS, Windows).
const FONT_PATHS: [&str; 8] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/liberation-sans/LiberationSans-Regular.ttf",
    "/System/Library/Fonts/Supplemental/Arial.ttf",
    "/Library/Fonts/Arial.ttf",
    "C:\\Windows\\Fonts\\arial.ttf",
];

/// The font registered for the figures' text, if one was found: its path.
pub fn font() -> Option<&'static Path> {
    static FONT: OnceLock<Option<PathBuf>> = OnceLock::new();
    FONT.get_or_init(|| {
        let chosen = std::env::var_os(FONT_ENV);
        let candidates: Vec<PathBuf> = match &chosen {
            Some(v) if v == "none" => Vec::new(),
            Some(v) => vec![PathBuf::from(v)],
            None => FONT_PATHS.iter().map(PathBuf::from).collect(),
        };
        let found = candidates.into_iter().find_map(|p| {
            let bytes = std::fs::read(&p).ok()?;
            // plotters keeps fonts for the life of the process; this is read once
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
                .ok()
                .map(|()| p)
        });
        if found.is_none() {
            let why = match &chosen {
                Some(v) if v == "none" => format!("{FONT_ENV}=none"),
                Some(v) => format!(
                    "{FONT_ENV}={}: not a readable TrueType font",
                    v.to_string_lossy()
                ),
                None => format!("no system font found (set {FONT_ENV} to a .ttf file)"),
            };
            eprintln!("warning: {why}: PNG figures are drawn without text");
        }
        found
    })
    .as_deref()
}

/// A figure that can be drawn onto any plotters backend.
pub trait Figure {
    /// Size in pixels (the SVG's in user units).
    fn size(&self) -> (u32, u32);

    /// Draws the figure onto `area` (already filled white).
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// Draws `figure` to `dir/stem.png` and `dir/stem.svg`, each written atomically; returns the two
/// paths.
pub fn render(figure: &impl Figure, dir: &Path, stem: &str) -> Result<[PathBuf; 2], PlotError> {
    let (w, h) = figure.size();
    let has_font = font().is_some();
    let png_path = dir.join(format!("{stem}.png"));
    let svg_path = dir.join(format!("{stem}.svg"));
    let drawing = |path: &Path| {
        let p = path.to_path_buf();
        move |message: String| PlotError::Draw { path: p, message }
    };

    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        let backend = Lettering {
            inner: BitMapBackend::with_buffer(&mut rgb, (w, h)),
            draw_text: has_font,
            estimate: !has_font,
        };
        paint(figure, backend).map_err(drawing(&png_path))?;
    }
    let png = encode_png(&rgb, w, h).map_err(drawing(&png_path))?;
    write(&png_path, &png)?;

    let mut svg = String::new();
    {
        let backend = Lettering {
            inner: SVGBackend::with_string(&mut svg, (w, h)),
            draw_text: true,
            estimate: !has_font,
        };
        paint(figure, backend).map_err(drawing(&svg_path))?;
    }
    write(&svg_path, svg.as_bytes())?;
    Ok([png_path, svg_path])
}

fn paint<DB: DrawingBackend>(figure: &impl Figure, backend: DB) -> Result<(), String> {
    let area = backend.into_drawing_area();
    area.fill(&WHITE).map_err(|e| e.to_string())?;
    figure.draw(&area)?;
    area.present().map_err(|e| e.to_string())
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), PlotError> {
    crate::output::write_atomic(path, bytes).map_err(|source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// An RGB buffer as PNG bytes.
fn encode_png(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header().map_err(|e| e.to_string())?;
    writer.write_image_data(rgb).map_err(|e| e.to_string())?;
    writer.finish().map_err(|e| e.to_string())?;
    Ok(out)
}

/// A backend that sets text only when it can: `draw_text` off skips the text (a bitmap without
/// a font); `estimate` lays text out by an estimate of its size instead of asking the font.
struct Lettering<B> {
    inner: B,
    draw_text: bool,
    estimate: bool,
}

impl<B: DrawingBackend> DrawingBackend for Lettering<B> {
    type ErrorType = B::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.inner.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.inner.present()
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.inner.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.inner.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.inner.draw_path(path, style)
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.inner.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.inner.fill_polygon(vert, style)
    }

    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        if self.draw_text {
            self.inner.draw_text(text, style, pos)
        } else {
            Ok(())
        }
    }

    fn estimate_text_size<S: BackendTextStyle>(
        &self,
        text: &str,
        style: &S,
    ) -> Result<(u32, u32), DrawingErrorKind<B::ErrorType>> {
        if self.estimate {
            // an average sans-serif glyph is about 0.55 em wide
            let size = style.size();
            let w = 0.55 * size * text.chars().count() as f64;
            Ok((w.ceil() as u32, size.ceil() as u32))
        } else {
            self.inner.estimate_text_size(text, style)
        }
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.inner.blit_bitmap(pos, size, src)
    }
}

/// The series colours, one per predictor or method, in a fixed order.
pub const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// The font of tick labels.
pub const TICKS: (&str, u32) = ("sans-serif", 13);

/// A plotters error as text.
pub fn err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// Where a legend sits in its area.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Corner {
    /// Top left.
    UpperLeft,
    /// Bottom left.
    LowerLeft,
}

/// Draws a legend box of (label, line style) entries in a corner of `area` (a chart's plotting
/// area). Laid out through the backend's text sizes, so it works with or without a font
/// (plotters' own series labels ask the font directly).
pub fn legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, ShapeStyle)],
    corner: Corner,
) -> Result<(), String> {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    let style =
        TextStyle::from(("sans-serif", 14).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    let (row, pad, line) = (20i32, 8i32, 24i32);
    let mut text_w = 0i32;
    for (t, _) in entries {
        text_w = text_w.max(area.estimate_text_size(t, &style).map_err(err)?.0 as i32);
    }
    let (bw, bh) = (
        3 * pad + line + text_w,
        2 * pad + row * entries.len() as i32,
    );
    let ah = area.dim_in_pixel().1 as i32;
    let (x0, y0) = match corner {
        Corner::UpperLeft => (10, 10),
        Corner::LowerLeft => (10, ah - bh - 10),
    };
    area.draw(&Rectangle::new(
        [(x0, y0), (x0 + bw, y0 + bh)],
        WHITE.mix(0.9).filled(),
    ))
    .map_err(err)?;
    area.draw(&Rectangle::new([(x0, y0), (x0 + bw, y0 + bh)], BLACK))
        .map_err(err)?;
    for (k, (t, s)) in entries.iter().enumerate() {
        let y = y0 + pad + row * k as i32 + row / 2;
        area.draw(&PathElement::new(
            vec![(x0 + pad, y), (x0 + pad + line, y)],
            *s,
        ))
        .map_err(err)?;
        area.draw(&Text::new(
            t.as_str(),
            (x0 + 2 * pad + line, y),
            style.clone(),
        ))
        .map_err(err)?;
    }
    Ok(())
}

/// Draws (label, line style) entries side by side, centred, on a strip `area` (below a chart,
/// where no curve can run under them).
pub fn legend_row<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, ShapeStyle)],
) -> Result<(), String> {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    let style =
        TextStyle::from(("sans-serif", 14).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    let (gap, line) = (18i32, 24i32);
    let mut widths = Vec::with_capacity(entries.len());
    for (t, _) in entries {
        widths.push(area.estimate_text_size(t, &style).map_err(err)?.0 as i32);
    }
    let total: i32 =
        widths.iter().map(|w| line + 6 + w).sum::<i32>() + gap * (entries.len() as i32 - 1).max(0);
    let (aw, ah) = area.dim_in_pixel();
    let (mut x, y) = ((aw as i32 - total).max(0) / 2, ah as i32 / 2);
    for ((t, s), w) in entries.iter().zip(widths) {
        area.draw(&PathElement::new(vec![(x, y), (x + line, y)], *s))
            .map_err(err)?;
        area.draw(&Text::new(t.as_str(), (x + line + 6, y), style.clone()))
            .map_err(err)?;
        x += line + 6 + w + gap;
    }
    Ok(())
}
