//! The progress bar of `sweep run` (on a terminal only; hidden with `-q`).

use crate::runner::Status;
use std::io::IsTerminal;

/// Counts by status, shown beside the bar.
pub struct Progress {
    bar: indicatif::ProgressBar,
    unstable: usize,
    not_converged: usize,
    failed: usize,
}

impl Progress {
    /// A bar over `cases` cases, hidden when `quiet` or stderr is no terminal.
    pub fn new(cases: usize, quiet: bool) -> Progress {
        let bar = if quiet || !std::io::stderr().is_terminal() {
            indicatif::ProgressBar::hidden()
        } else {
            let b = indicatif::ProgressBar::new(cases as u64);
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} cases  {msg}  ETA {eta}",
            ) {
                b.set_style(style);
            }
            b
        };
        Progress {
            bar,
            unstable: 0,
            not_converged: 0,
            failed: 0,
        }
    }

    /// One more case finished with `status`.
    pub fn finished(&mut self, status: Status) {
        match status {
            Status::Unstable => self.unstable += 1,
            Status::NotConverged => self.not_converged += 1,
            Status::Failed => self.failed += 1,
            Status::Completed => {}
        }
        self.bar.inc(1);
        self.bar.set_message(format!(
            "{} unstable, {} not converged, {} failed",
            self.unstable, self.not_converged, self.failed
        ));
    }

    /// Removes the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
