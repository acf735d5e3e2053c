//! What the figures show, computed apart from the drawing: threshold sweeps (pure), the
//! predictors' curves from models and a dataset, the energy map from a scenario and a model, and
//! the timing series from result files.

pub mod grid;
pub mod predictors;
pub mod sweep;
pub mod timing;
