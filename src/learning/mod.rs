//! Learning from planned data: input encodings, the paper's energy-model loss, and thresholds
//! picked by best F1.

pub mod encoding;
pub mod evaluate;
pub mod fit;
pub mod geometry;
#[cfg(test)]
mod loss;
pub mod mlp;
pub mod model;
pub mod pairs;
pub mod predict;
pub mod thresholds;
pub mod train;
