//! Progress of long jobs: an indicatif bar on a terminal; in a log file (a cluster job's stderr),
//! one plain line about every [`LOG_EVERY`]; nothing when disabled (tests, pipes into scripts).

use std::borrow::Cow;
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};

/// How often a log gets a line.
pub const LOG_EVERY: Duration = Duration::from_secs(10);

/// A long job's progress (see the module's introduction).
pub struct Progress {
    bar: ProgressBar,
    /// In a log: the job's name, and when its last line was written.
    log: Option<(String, Mutex<Instant>)>,
}

/// The progress of `len` steps. `template` is indicatif's; its words before the first `{` name
/// the job in a log's lines. Shown only when `enabled`.
pub fn bar(len: u64, template: &str, enabled: bool) -> Progress {
    let terminal = std::io::stderr().is_terminal();
    let bar = if enabled && terminal {
        ProgressBar::new(len)
    } else {
        // hidden, it still counts: a log's lines read its position and rate
        ProgressBar::hidden()
    };
    bar.set_length(len);
    if let Ok(style) = ProgressStyle::with_template(template) {
        bar.set_style(style);
    }
    let name = template.split('{').next().unwrap_or_default().trim();
    let log = (enabled && !terminal).then(|| (name.to_string(), Mutex::new(Instant::now())));
    Progress { bar, log }
}

impl Progress {
    /// Advances by `n` steps.
    pub fn inc(&self, n: u64) {
        self.bar.inc(n);
        self.log_line(false);
    }

    /// Sets the message shown after the counts.
    pub fn set_message(&self, message: impl Into<Cow<'static, str>>) {
        self.bar.set_message(message);
    }

    /// Ends the job: the bar is cleared, a log gets its last line.
    pub fn finish_and_clear(&self) {
        self.log_line(true);
        self.bar.finish_and_clear();
    }

    /// Writes a log line when one is due (or `now`).
    fn log_line(&self, now: bool) {
        let Some((name, last)) = &self.log else {
            return;
        };
        let mut last = last.lock().unwrap_or_else(|e| e.into_inner());
        if !now && last.elapsed() < LOG_EVERY {
            return;
        }
        *last = Instant::now();
        let (pos, len) = (self.bar.position(), self.bar.length().unwrap_or(0));
        let message = self.bar.message();
        eprintln!(
            "{name}: {pos}/{len} ({:.0} %), {:.2}/s, eta {} s{}{message}",
            100.0 * pos as f64 / len.max(1) as f64,
            self.bar.per_sec(),
            self.bar.eta().as_secs(),
            if message.is_empty() { "" } else { ", " },
        );
    }
}
