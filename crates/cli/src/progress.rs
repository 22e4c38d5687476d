//! Progress bars on stderr that appear only once a task has run for a second, so quick commands print nothing.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How long a task runs before its bar is drawn.
const SHOW_AFTER: Duration = Duration::from_secs(1);

/// A progress bar that stays hidden for the first second (indicatif also hides it when stderr is no terminal).
#[derive(Debug)]
pub(crate) struct Progress {
    bar: ProgressBar,
    start: Instant,
    shown: AtomicBool,
}

impl Progress {
    /// A bar for `len` steps, labelled `message`.
    pub(crate) fn new(len: u64, message: impl Into<String>) -> Self {
        let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::hidden());
        if let Ok(style) =
            ProgressStyle::with_template("{msg:30!} [{elapsed_precise}] {wide_bar} {pos}/{len} (eta {eta})")
        {
            bar.set_style(style);
        }
        bar.set_message(message.into());
        Self { bar, start: Instant::now(), shown: AtomicBool::new(false) }
    }

    /// Advances by `n` steps (from any thread).
    pub(crate) fn inc(&self, n: u64) {
        self.bar.inc(n);
        self.reveal();
    }

    /// Changes the label.
    pub(crate) fn set_message(&self, message: impl Into<String>) {
        self.bar.set_message(message.into());
        self.reveal();
    }

    /// Prints a line above the bar (or plainly, when the bar is hidden).
    pub(crate) fn println(&self, line: impl AsRef<str>) {
        // A bar drawn to a terminal prints above itself; a hidden one (stderr is no terminal) would drop the line.
        if self.shown.load(Ordering::Relaxed) && !self.bar.is_hidden() {
            self.bar.println(line);
        } else {
            println!("{}", line.as_ref());
        }
    }

    fn reveal(&self) {
        if !self.shown.load(Ordering::Relaxed) && self.start.elapsed() >= SHOW_AFTER {
            self.shown.store(true, Ordering::Relaxed);
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}
