//! The thresholds figure: F1, precision and recall of "energy < h" against h, one panel per
//! threshold (h_f, h_s), the model's chosen h marked by a vertical line and its F1.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::canvas::{Figure, PALETTE, TICKS, err, legend_row};
use super::data::sweep::SweepPoint;
use crate::learning::thresholds::Scores;

/// One threshold's sweep.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ThresholdCurve {
    /// `h_f` or `h_s`.
    pub symbol: String,
    /// What is thresholded, on which split (the panel's title).
    pub what: String,
    /// The sweep, increasing h, thinned for drawing.
    #[serde(skip)]
    pub points: Vec<SweepPoint>,
    /// The model's threshold.
    pub chosen: f64,
    /// The scores at `chosen`.
    pub at_chosen: Scores,
    /// The sweep's best F1, on the full sweep (where `best_f1` would put the threshold).
    pub best: Option<SweepPoint>,
    /// Labelled samples swept.
    pub samples: usize,
}

/// The figure: one panel per curve, side by side.
#[derive(Debug, Clone, PartialEq)]
pub struct ThresholdsFigure {
    /// The curves, one per panel, left to right.
    pub curves: Vec<ThresholdCurve>,
}

impl Figure for ThresholdsFigure {
    fn size(&self) -> (u32, u32) {
        (560 * self.curves.len().max(1) as u32, 480)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let panels = area.split_evenly((1, self.curves.len().max(1)));
        for (curve, panel) in self.curves.iter().zip(&panels) {
            draw_panel(curve, panel)?;
        }
        Ok(())
    }
}

fn draw_panel<DB: DrawingBackend>(
    c: &ThresholdCurve,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), String> {
    let hs = c.points.iter().map(|p| p.h).chain([c.chosen]);
    let (lo, hi) = hs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), h| {
        (a.min(h), b.max(h))
    });
    let pad = ((hi - lo) * 0.02).max(1e-6);
    let (_, h) = area.dim_in_pixel();
    let (top, strip) = area.split_vertically(h.saturating_sub(34));
    let mut chart = ChartBuilder::on(&top)
        .caption(&c.what, ("sans-serif", 17))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(48)
        .build_cartesian_2d(lo - pad..hi + pad, 0.0..1.05)
        .map_err(err)?;
    chart
        .configure_mesh()
        .label_style(TICKS)
        .x_desc(format!("threshold {}", c.symbol))
        .y_desc("score")
        .draw()
        .map_err(err)?;
    type Pick = fn(&Scores) -> f64;
    let series: [(&str, Pick, usize); 3] = [
        ("F1", |s| s.f1, 0),
        ("precision", |s| s.precision, 2),
        ("recall", |s| s.recall, 3),
    ];
    let mut entries = Vec::new();
    for (name, pick, colour) in series {
        let style = PALETTE[colour].stroke_width(if name == "F1" { 3 } else { 2 });
        chart
            .draw_series(LineSeries::new(
                c.points.iter().map(|p| (p.h, pick(&p.scores))),
                style,
            ))
            .map_err(err)?;
        entries.push((name.to_string(), style));
    }
    let mark = PALETTE[1];
    chart
        .draw_series(std::iter::once(PathElement::new(
            [(c.chosen, 0.0), (c.chosen, 1.05)],
            mark.stroke_width(2),
        )))
        .map_err(err)?;
    entries.push((
        format!("{} = {:.3}: F1 {:.3}", c.symbol, c.chosen, c.at_chosen.f1),
        mark.stroke_width(2),
    ));
    chart
        .draw_series(std::iter::once(Circle::new(
            (c.chosen, c.at_chosen.f1),
            5,
            mark.filled(),
        )))
        .map_err(err)?;
    legend_row(&strip, &entries)
}
