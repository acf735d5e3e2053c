//! Progress bars for long jobs: drawn on a terminal, hidden otherwise (pipes, CI, tests).

use std::io::IsTerminal;

use indicatif::{ProgressBar, ProgressStyle};

/// A bar of `len` steps with an indicatif `template`, drawn only when `enabled` and stderr is a
/// terminal.
pub fn bar(len: u64, template: &str, enabled: bool) -> ProgressBar {
    let bar = if enabled && std::io::stderr().is_terminal() {
        ProgressBar::new(len)
    } else {
        ProgressBar::hidden()
    };
    if let Ok(style) = ProgressStyle::with_template(template) {
        bar.set_style(style);
    }
    bar
}
