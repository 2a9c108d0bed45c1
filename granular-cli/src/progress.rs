//! Progress on stderr: an indicatif bar with the elapsed time and ETA, hidden with `--quiet` or
//! when stderr is not a terminal.

use granular_sim::protocol::runner::Progress;
use indicatif::{ProgressBar, ProgressStyle};

/// A bar of `length` units labelled `label`, or a hidden one when `quiet`.
pub fn bar(label: &str, length: u64, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(length);
    if let Ok(style) =
        ProgressStyle::with_template("{msg} [{elapsed_precise}] {wide_bar} {percent:>3}% ETA {eta}")
    {
        bar.set_style(style);
    }
    bar.set_message(label.to_string());
    bar
}

/// A run's fraction done, on a bar of 1000 units.
pub struct Bar(pub ProgressBar);

impl Progress for Bar {
    fn update(&mut self, fraction: f64) {
        self.0.set_position((1000.0 * fraction) as u64);
    }

    fn finish(&mut self) {
        self.0.finish_and_clear();
    }
}
