//! A progress bar on stderr for long renders.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How long a render runs before its progress bar appears.
pub const SHOW_AFTER: Duration = Duration::from_secs(1);

/// Rows done out of all rows, drawn on stderr once the render has taken
/// longer than [`SHOW_AFTER`], and never when stderr is not a terminal.
pub struct Progress {
    bar: ProgressBar,
    start: Instant,
    enabled: bool,
    shown: AtomicBool,
}

impl Progress {
    /// A bar for `rows` rows; `enabled: false` (or a non-terminal stderr)
    /// keeps it hidden.
    pub fn new(rows: u64, enabled: bool) -> Self {
        let bar = ProgressBar::with_draw_target(Some(rows), ProgressDrawTarget::hidden());
        if let Ok(style) =
            ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} rows, eta {eta}")
        {
            bar.set_style(style.progress_chars("=> "));
        }
        Progress {
            bar,
            start: Instant::now(),
            enabled: enabled && std::io::stderr().is_terminal(),
            shown: AtomicBool::new(false),
        }
    }

    /// One more row done (callable from any thread).
    pub fn row_done(&self) {
        self.bar.inc(1);
        if self.enabled
            && !self.shown.load(Ordering::Relaxed)
            && self.start.elapsed() >= SHOW_AFTER
            && !self.shown.swap(true, Ordering::Relaxed)
        {
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
        }
    }

    /// Remove the bar (before printing the summary).
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
