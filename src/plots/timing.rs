//! The timing figure: time to a verified answer against the number of grasp candidates, for A
//! (every candidate checked) and the J methods (scored, then verified one at a time).

use plotters::coord::Shift;
use plotters::prelude::*;

use super::canvas::{Corner, Figure, PALETTE, TICKS, err, legend};

/// One method's times.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TimingSeries {
    /// `A`, `J^R` or `J^O`.
    pub method: String,
    /// (candidates, mean milliseconds), increasing candidates.
    pub points: Vec<(usize, f64)>,
}

/// The figure: every series on one pair of axes.
#[derive(Debug, Clone, PartialEq)]
pub struct TimingFigure {
    /// The series, one per method.
    pub series: Vec<TimingSeries>,
}

impl Figure for TimingFigure {
    fn size(&self) -> (u32, u32) {
        (760, 540)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let all = || self.series.iter().flat_map(|s| s.points.iter());
        let n_max = all().map(|p| p.0).max().unwrap_or(1).max(1) as f64;
        let t_max = all().map(|p| p.1).fold(0.0, f64::max).max(1e-3);
        let mut chart = ChartBuilder::on(area)
            .caption(
                "Time to a verified answer against candidate count",
                ("sans-serif", 20),
            )
            .margin(14)
            .x_label_area_size(40)
            .y_label_area_size(56)
            .build_cartesian_2d(0.0..n_max * 1.05, 0.0..t_max * 1.1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .label_style(TICKS)
            .x_desc("grasp candidates")
            .y_desc("time (ms)")
            .x_label_formatter(&|v| format!("{v:.0}"))
            .draw()
            .map_err(err)?;
        let mut entries = Vec::new();
        for (k, s) in self.series.iter().enumerate() {
            let col = PALETTE[k % PALETTE.len()];
            let style = col.stroke_width(2);
            let pts: Vec<(f64, f64)> = s.points.iter().map(|&(n, t)| (n as f64, t)).collect();
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), style))
                .map_err(err)?;
            entries.push((s.method.clone(), style));
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 5, col.filled())))
                .map_err(err)?;
        }
        legend(
            &chart.plotting_area().strip_coord_spec(),
            &entries,
            Corner::UpperLeft,
        )
    }
}
