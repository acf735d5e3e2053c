//! The energy map: one grasp's energy over object positions (x, y) on the table at a fixed
//! placement and yaw, as a heat map with its colour bar, beside the grasp's true feasibility on
//! the same grid. Both panels outline the table and the sampling workspace and trace the model's
//! prediction boundary, E = h_f, along the cell edges.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::canvas::{Figure, TICKS, err};

/// One grasp's energies and feasibility over a grid of object positions.
#[derive(Debug, Clone, PartialEq)]
pub struct EnergyGrid {
    /// The grasp's id (index in the grasp set).
    pub grasp: usize,
    /// The stable placement the object stands in.
    pub placement: usize,
    /// Radians.
    pub yaw: f64,
    /// Cell centres along x, metres, world frame.
    pub xs: Vec<f64>,
    /// Cell centres along y, metres, world frame.
    pub ys: Vec<f64>,
    /// Cell side, metres.
    pub cell: f64,
    /// The model's energy in each cell, row-major by y: cell (ix, iy) at `iy * xs.len() + ix`.
    pub energy: Vec<f32>,
    /// Whether the grasp is truly feasible in each cell (IK and collision), same layout.
    pub feasible: Vec<bool>,
    /// The model's feasibility threshold.
    pub h_f: f64,
    /// The sampling workspace's outline as [x_min, x_max, y_min, y_max], metres.
    pub workspace: [f64; 4],
    /// The table top's outline, same layout as `workspace`, when the scenario has a table.
    pub table: Option<[f64; 4]>,
}

impl EnergyGrid {
    /// Whether the model predicts cell `i` feasible (E < h_f).
    pub fn predicted(&self, i: usize) -> bool {
        (self.energy[i] as f64) < self.h_f
    }

    /// Share of cells where the prediction agrees with the truth.
    pub fn agreement(&self) -> f64 {
        self.agreement_of(0..self.energy.len())
    }

    /// The same, over the cells whose centres lie in the sampling workspace (where the model
    /// was trained); 0 without such cells.
    pub fn workspace_agreement(&self) -> f64 {
        let [x0, x1, y0, y1] = self.workspace;
        let nx = self.xs.len().max(1);
        self.agreement_of((0..self.energy.len()).filter(|&i| {
            let (x, y) = (self.xs[i % nx], self.ys[i / nx]);
            x >= x0 && x <= x1 && y >= y0 && y <= y1
        }))
    }

    fn agreement_of(&self, cells: impl Iterator<Item = usize>) -> f64 {
        let (mut same, mut all) = (0usize, 0usize);
        for i in cells {
            same += (self.predicted(i) == self.feasible[i]) as usize;
            all += 1;
        }
        same as f64 / all.max(1) as f64
    }

    /// The energy range drawn: the finite minimum and maximum, widened when they meet.
    pub fn range(&self) -> (f64, f64) {
        let (lo, hi) = self
            .energy
            .iter()
            .filter(|e| e.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &e| {
                (a.min(e as f64), b.max(e as f64))
            });
        if lo > hi {
            return (self.h_f - 1.0, self.h_f + 1.0);
        }
        let pad = if hi - lo < 1e-6 { 0.5 } else { 0.0 };
        (lo - pad, hi + pad)
    }

    /// The drawn region: every cell.
    fn bounds(&self) -> ([f64; 2], [f64; 2]) {
        let h = self.cell / 2.0;
        let ends = |v: &[f64]| {
            [
                v.first().copied().unwrap_or(0.0) - h,
                v.last().copied().unwrap_or(0.0) + h,
            ]
        };
        (ends(&self.xs), ends(&self.ys))
    }

    /// Cell edges where the prediction changes: segments ((x0, y0), (x1, y1)).
    fn boundary(&self) -> Vec<[(f64, f64); 2]> {
        let (nx, ny, h) = (self.xs.len(), self.ys.len(), self.cell / 2.0);
        let mut out = Vec::new();
        for iy in 0..ny {
            for ix in 0..nx {
                let i = iy * nx + ix;
                let (x, y) = (self.xs[ix], self.ys[iy]);
                if ix + 1 < nx && self.predicted(i) != self.predicted(i + 1) {
                    out.push([(x + h, y - h), (x + h, y + h)]);
                }
                if iy + 1 < ny && self.predicted(i) != self.predicted(i + nx) {
                    out.push([(x - h, y + h), (x + h, y + h)]);
                }
            }
        }
        out
    }
}

/// Viridis, sampled at five stops.
const VIRIDIS: [(u8, u8, u8); 5] = [
    (68, 1, 84),
    (59, 82, 139),
    (33, 145, 140),
    (94, 201, 98),
    (253, 231, 37),
];

/// The colour of `t` in [0, 1] (clamped) on the colour map.
pub fn colour_of(t: f64) -> RGBColor {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let s = t * (VIRIDIS.len() - 1) as f64;
    let k = (s.floor() as usize).min(VIRIDIS.len() - 2);
    let f = s - k as f64;
    let mix = |a: u8, b: u8| (a as f64 + f * (b as f64 - a as f64)).round() as u8;
    let (a, b) = (VIRIDIS[k], VIRIDIS[k + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

const FEASIBLE: RGBColor = RGBColor(46, 139, 87);
const INFEASIBLE: RGBColor = RGBColor(225, 225, 225);
const BOUNDARY: RGBColor = RGBColor(230, 30, 30);
const WORKSPACE: RGBColor = RGBColor(30, 30, 160);

impl Figure for EnergyGrid {
    fn size(&self) -> (u32, u32) {
        (1320, 560)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let title = format!(
            "grasp {}, placement {}, yaw {:.1} deg: energy (E < h_f inside the red line) and true feasibility; {:.1} % of cells agree ({:.1} % in the workspace, the inner rectangle)",
            self.grasp,
            self.placement,
            self.yaw.to_degrees(),
            100.0 * self.agreement(),
            100.0 * self.workspace_agreement()
        );
        let area = area.titled(&title, ("sans-serif", 16)).map_err(err)?;
        let (w, _) = area.dim_in_pixel();
        let (left, rest) = area.split_horizontally(w * 46 / 100);
        let (bar, right) = rest.split_horizontally(w * 8 / 100);
        let (lo, hi) = self.range();
        let span = hi - lo;
        self.draw_map(&left, "energy E(T, g)", WHITE, |i| {
            colour_of((self.energy[i] as f64 - lo) / span)
        })?;
        self.draw_bar(&bar, lo, hi)?;
        self.draw_map(
            &right,
            "feasible (green): IK and collision",
            WORKSPACE,
            |i| {
                if self.feasible[i] {
                    FEASIBLE
                } else {
                    INFEASIBLE
                }
            },
        )
    }
}

impl EnergyGrid {
    fn draw_map<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        caption: &str,
        workspace: RGBColor,
        fill: impl Fn(usize) -> RGBColor,
    ) -> Result<(), String> {
        let ([x0, x1], [y0, y1]) = self.bounds();
        let mut chart = ChartBuilder::on(area)
            .caption(caption, ("sans-serif", 15))
            .margin(10)
            .x_label_area_size(36)
            .y_label_area_size(48)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .label_style(TICKS)
            .disable_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .draw()
            .map_err(err)?;
        let (nx, h) = (self.xs.len(), self.cell / 2.0);
        chart
            .draw_series((0..self.energy.len()).map(|i| {
                let (x, y) = (self.xs[i % nx], self.ys[i / nx]);
                Rectangle::new([(x - h, y - h), (x + h, y + h)], fill(i).filled())
            }))
            .map_err(err)?;
        chart
            .draw_series(
                self.boundary()
                    .into_iter()
                    .map(|s| PathElement::new(s.to_vec(), BOUNDARY.stroke_width(2))),
            )
            .map_err(err)?;
        let outline = |r: [f64; 4]| {
            vec![
                (r[0], r[2]),
                (r[1], r[2]),
                (r[1], r[3]),
                (r[0], r[3]),
                (r[0], r[2]),
            ]
        };
        if let Some(t) = self.table {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    outline(t),
                    BLACK.stroke_width(2),
                )))
                .map_err(err)?;
        }
        chart
            .draw_series(std::iter::once(PathElement::new(
                outline(self.workspace),
                workspace.stroke_width(1),
            )))
            .map_err(err)?;
        Ok(())
    }

    fn draw_bar<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        lo: f64,
        hi: f64,
    ) -> Result<(), String> {
        let mut chart = ChartBuilder::on(area)
            .margin_top(40)
            .margin_bottom(46)
            .margin_left(4)
            .margin_right(4)
            .y_label_area_size(52)
            .build_cartesian_2d(0.0..1.0, lo..hi)
            .map_err(err)?;
        chart
            .configure_mesh()
            .label_style(TICKS)
            .disable_mesh()
            .disable_x_axis()
            .y_labels(6)
            .draw()
            .map_err(err)?;
        let steps = 64;
        let d = (hi - lo) / steps as f64;
        chart
            .draw_series((0..steps).map(|k| {
                let a = lo + k as f64 * d;
                Rectangle::new(
                    [(0.0, a), (1.0, a + d)],
                    colour_of((k as f64 + 0.5) / steps as f64).filled(),
                )
            }))
            .map_err(err)?;
        if self.h_f >= lo && self.h_f <= hi {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    [(0.0, self.h_f), (1.0, self.h_f)],
                    BOUNDARY.stroke_width(3),
                )))
                .map_err(err)?;
            chart
                .draw_series(std::iter::once(Text::new(
                    "h_f",
                    (0.05, self.h_f),
                    ("sans-serif", 14).into_font().color(&WHITE),
                )))
                .map_err(err)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> EnergyGrid {
        EnergyGrid {
            grasp: 0,
            placement: 0,
            yaw: 0.0,
            xs: vec![0.0, 0.1, 0.2],
            ys: vec![0.0, 0.1],
            cell: 0.1,
            energy: vec![-1.0, 0.5, 2.0, -2.0, -0.5, 3.0],
            feasible: vec![true, false, false, true, true, true],
            h_f: 0.0,
            workspace: [0.0, 0.2, 0.0, 0.1],
            table: None,
        }
    }

    #[test]
    fn the_boundary_runs_between_cells_of_different_prediction() {
        let g = grid();
        // predicted: row 0 [T F F], row 1 [T T F]
        let b = g.boundary();
        assert_eq!(b.len(), 3, "{b:?}");
        assert!((g.agreement() - 5.0 / 6.0).abs() < 1e-12);
        // the workspace holds columns 0 and 1 of row 0
        let g = EnergyGrid {
            workspace: [0.0, 0.1, 0.0, 0.05],
            ..g
        };
        assert_eq!(g.workspace_agreement(), 1.0);
        assert_eq!(g.range(), (-2.0, 3.0));
    }

    #[test]
    fn the_colour_map_runs_from_its_first_stop_to_its_last() {
        assert_eq!(colour_of(0.0), RGBColor(68, 1, 84));
        assert_eq!(colour_of(1.0), RGBColor(253, 231, 37));
        assert_eq!(colour_of(7.0), colour_of(1.0));
        assert_eq!(colour_of(f64::NAN), colour_of(0.0));
    }
}
