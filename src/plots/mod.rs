//! Figures of the learned model and the experiments, each drawn to `<stem>.png` and
//! `<stem>.svg` (see [`canvas`] for how, and for the font):
//!
//! - [`thresholds`]: F1, precision and recall against the thresholds h_f and h_s;
//! - [`pr`]: precision-recall curves of J, D, L and F with their operating points;
//! - [`energy`]: one grasp's energy over the table beside its true feasibility;
//! - [`timing`]: time against candidate count for A and the J methods.
//!
//! The drawing modules take plain data; [`data`] computes it from models, datasets, scenarios
//! and result files, and [`make`] ties the two together for the `plot` command.

pub mod canvas;
pub mod data;
pub mod energy;
pub mod make;
pub mod pr;
#[cfg(test)]
mod tests;
pub mod thresholds;
pub mod timing;

use std::path::PathBuf;

/// Why a figure could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// An input file could not be read, or a figure could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// plotters failed to draw the figure.
    #[error("{path}: cannot draw: {message}")]
    Draw {
        /// The figure file being drawn.
        path: PathBuf,
        /// plotters' message.
        message: String,
    },
    /// An input file that was read but cannot be used.
    #[error("{path}: {message}")]
    Input {
        /// The input file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// A model that does not fit the data or scenario (the caller names the file).
    #[error("{0}")]
    Model(String),
    /// A missing or out-of-range option.
    #[error("{0}")]
    Argument(String),
    /// The scenario's set-up could not be built.
    #[error(transparent)]
    Setup(#[from] crate::setup::SetupError),
    /// The planned data for a figure could not be read or used.
    #[error(transparent)]
    Fit(#[from] crate::learning::fit::FitError),
    /// A model file could not be read.
    #[error(transparent)]
    ModelFile(#[from] crate::learning::model::ModelError),
}
