//! The precision-recall figure: one curve per predictor (J, D, L, F) on the test splits, each
//! predictor's operating point (at its model's threshold) marked.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::canvas::{Corner, Figure, PALETTE, TICKS, err, legend};
use crate::learning::evaluate::Predictor;
use crate::learning::thresholds::Scores;

/// One predictor's curve.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PrCurve {
    /// Which predictor the curve is of.
    pub predictor: Predictor,
    /// (recall, precision), recall non-decreasing, thinned for drawing.
    #[serde(skip)]
    pub points: Vec<(f64, f64)>,
    /// Area under the curve (average precision).
    pub auc: f64,
    /// The threshold the predictor runs at (its model's).
    pub threshold: f64,
    /// The predictor's scores at `threshold`: its operating point.
    pub operating: Scores,
    /// Labelled samples swept.
    pub samples: usize,
}

/// The figure: every curve on one pair of axes.
#[derive(Debug, Clone, PartialEq)]
pub struct PrFigure {
    /// The curves, one per predictor.
    pub curves: Vec<PrCurve>,
}

/// A predictor's colour, the same in every figure.
fn colour(p: Predictor) -> RGBColor {
    PALETTE[match p {
        Predictor::J => 0,
        Predictor::D => 1,
        Predictor::L => 2,
        Predictor::F => 3,
    }]
}

impl Figure for PrFigure {
    fn size(&self) -> (u32, u32) {
        (720, 620)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let mut chart = ChartBuilder::on(area)
            .caption("Precision-recall on the test splits", ("sans-serif", 20))
            .margin(14)
            .x_label_area_size(40)
            .y_label_area_size(48)
            .build_cartesian_2d(0.0..1.0, 0.0..1.02)
            .map_err(err)?;
        chart
            .configure_mesh()
            .label_style(TICKS)
            .x_desc("recall")
            .y_desc("precision")
            .draw()
            .map_err(err)?;
        let mut entries = Vec::new();
        for c in &self.curves {
            let col = colour(c.predictor);
            let style = col.stroke_width(2);
            chart
                .draw_series(LineSeries::new(c.points.iter().copied(), style))
                .map_err(err)?;
            entries.push((
                format!(
                    "{:?}: AUC {:.3}; at h = {:.3}: P {:.3}, R {:.3}",
                    c.predictor, c.auc, c.threshold, c.operating.precision, c.operating.recall
                ),
                style,
            ));
            chart
                .draw_series(std::iter::once(Circle::new(
                    (c.operating.recall, c.operating.precision),
                    6,
                    col.filled(),
                )))
                .map_err(err)?;
            chart
                .draw_series(std::iter::once(Circle::new(
                    (c.operating.recall, c.operating.precision),
                    6,
                    BLACK.stroke_width(1),
                )))
                .map_err(err)?;
        }
        legend(
            &chart.plotting_area().strip_coord_spec(),
            &entries,
            Corner::LowerLeft,
        )
    }
}
