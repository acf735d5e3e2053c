//! The commands of the `sharedgrasp` binary, one module each with its clap arguments and the
//! function that runs it, and what several of them share: [`args`] (flattened argument groups
//! and value parsers) and [`lines`] (stdin lines in, text or JSON lines out).
//!
//! A command reads its inputs, calls the library and prints what it returns; errors go back to
//! `main`, which alone decides the exit code.

pub mod args;
pub mod bench;
pub mod check_collision;
pub mod dataset;
pub mod execute;
pub mod experiment;
pub mod fk;
pub mod grasps;
pub mod ik;
pub mod lines;
pub mod placements;
pub mod plan;
pub mod plot;
pub mod render;
pub mod report;
pub mod run;
pub mod shared;
pub mod train;

/// How a task picks its grasp, imported here alone so that the commands do not depend on which
/// library module holds it.
pub use sharedgrasp::selection::Method;

/// A search error as the command line says it: a J method without a model is told the flag that
/// loads one.
pub fn search_error(e: &sharedgrasp::SearchError) -> String {
    match e {
        sharedgrasp::SearchError::NoModel(m) => {
            format!("method {m:?} needs an energy model: give --model")
        }
        e => e.to_string(),
    }
}
