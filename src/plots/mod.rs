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
pub mod thresholds;
pub mod timing;

use std::path::PathBuf;

/// Why a figure could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: cannot draw: {message}")]
    Draw { path: PathBuf, message: String },
    /// An input file that was read but cannot be used.
    #[error("{path}: {message}")]
    Input { path: PathBuf, message: String },
    /// A model that does not fit the data or scenario (the caller names the file).
    #[error("{0}")]
    Model(String),
    /// A missing or out-of-range option.
    #[error("{0}")]
    Argument(String),
    #[error(transparent)]
    Setup(#[from] crate::setup::SetupError),
    #[error(transparent)]
    Fit(#[from] crate::learning::fit::FitError),
    #[error(transparent)]
    ModelFile(#[from] crate::learning::model::ModelError),
}
