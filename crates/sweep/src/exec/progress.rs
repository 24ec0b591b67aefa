//! Progress of `sweep run` and `sweep simulate` (nothing with `-q`).
//!
//! On a terminal an indicatif bar; otherwise (a batch log, a pipe) one
//! plain line every `--progress-interval` seconds (default
//! [`DEFAULT_INTERVAL`]), so that a log shows how far a long run is:
//!
//! ```text
//! sweep run: 120 cases to do on 2 threads
//! progress: 37/120 cases (30.8 %), 22.2 cases/min, ETA 3m44s, 1 unstable, 0 not converged, 0 failed, elapsed 1m40s
//! progress: 120/120 cases (100.0 %), all done, 23.0 cases/min, 2 unstable, 0 not converged, 0 failed, elapsed 5m13s
//! ```
//!
//! and for `sweep simulate`:
//!
//! ```text
//! simulate: 1000000 steps of 1e-6 s to t = 1 s
//! progress: t = 0.25 / 1 s (25.0 %), 24815 steps/s, ETA 30s, elapsed 10s
//! ```

use crate::runner::Status;
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// Seconds between two progress lines when stderr is not a terminal,
/// unless `--progress-interval` says otherwise.
pub const DEFAULT_INTERVAL: f64 = 10.0;
/// Largest `--progress-interval` (s): one day.
pub const MAX_INTERVAL: f64 = 86_400.0;

/// Parses a `--progress-interval` value: seconds, a number > 0 and at most
/// [`MAX_INTERVAL`] (NaN and infinities refused). The message is clap's
/// (`invalid value '…' for '--progress-interval <SECONDS>': …`).
pub fn parse_interval(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("must be a number of seconds, > 0 and at most {MAX_INTERVAL}"))?;
    if !(v > 0.0) || v > MAX_INTERVAL || !v.is_finite() {
        return Err(format!(
            "must be a number of seconds, > 0 and at most {MAX_INTERVAL} (got {s})"
        ));
    }
    Ok(v)
}

/// A duration in seconds as `1h02m`, `3m05s`, `14s` or `0.4s`.
pub fn human(secs: f64) -> String {
    if !secs.is_finite() || secs < 0.0 {
        return "unknown".into();
    }
    if secs < 10.0 {
        return format!("{secs:.1}s");
    }
    let s = secs.round() as u64;
    match (s / 3600, s % 3600 / 60, s % 60) {
        (0, 0, s) => format!("{s}s"),
        (0, m, s) => format!("{m}m{s:02}s"),
        (h, m, _) => format!("{h}h{m:02}m"),
    }
}

/// Whether progress is shown, and how.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Nothing (`-q`).
    Quiet,
    /// An indicatif bar (stderr is a terminal).
    Bar,
    /// A line every interval (stderr is not a terminal).
    Lines,
}

impl Mode {
    /// The mode for stderr as it is now.
    pub fn detect(quiet: bool) -> Mode {
        if quiet {
            Mode::Quiet
        } else if std::io::stderr().is_terminal() {
            Mode::Bar
        } else {
            Mode::Lines
        }
    }
}

/// When the next line is due.
struct Ticker {
    interval: Duration,
    next: Instant,
}

impl Ticker {
    fn new(interval: Duration, now: Instant) -> Ticker {
        Ticker {
            interval,
            next: now + interval,
        }
    }

    /// Whether a line is due at `now` (and schedules the next one).
    fn due(&mut self, now: Instant) -> bool {
        if now < self.next {
            return false;
        }
        // after a long stall, the next line comes one interval later
        self.next += self.interval;
        if self.next <= now {
            self.next = now + self.interval;
        }
        true
    }
}

/// Progress of `sweep run`: counts by status beside the bar, or in lines.
pub struct Progress {
    mode: Mode,
    bar: indicatif::ProgressBar,
    ticker: Ticker,
    start: Instant,
    total: usize,
    done: usize,
    unstable: usize,
    not_converged: usize,
    failed: usize,
}

impl Progress {
    /// Progress over `cases` cases on `threads` threads; a bar on a
    /// terminal, a line every `interval` otherwise (the first now), nothing
    /// when `quiet`.
    pub fn new(cases: usize, threads: usize, quiet: bool, interval: Duration) -> Progress {
        Progress::with_mode(cases, threads, Mode::detect(quiet), interval)
    }

    /// [`Progress::new`] with the mode given.
    pub fn with_mode(cases: usize, threads: usize, mode: Mode, interval: Duration) -> Progress {
        let bar = if mode == Mode::Bar {
            let b = indicatif::ProgressBar::new(cases as u64);
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} cases  {msg}  ETA {eta}",
            ) {
                b.set_style(style);
            }
            b
        } else {
            indicatif::ProgressBar::hidden()
        };
        let start = Instant::now();
        if mode == Mode::Lines {
            eprintln!(
                "sweep run: {cases} case{} to do on {threads} thread{}",
                plural(cases),
                plural(threads)
            );
        }
        Progress {
            mode,
            bar,
            ticker: Ticker::new(interval, start),
            start,
            total: cases,
            done: 0,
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
        self.done += 1;
        self.bar.inc(1);
        self.bar.set_message(self.counts());
        self.tick();
    }

    /// Prints a line if one is due (in line mode); call it often.
    pub fn tick(&mut self) {
        if self.mode == Mode::Lines && self.ticker.due(Instant::now()) {
            eprintln!("{}", self.line());
        }
    }

    fn counts(&self) -> String {
        format!(
            "{} unstable, {} not converged, {} failed",
            self.unstable, self.not_converged, self.failed
        )
    }

    /// The progress line as it is now.
    pub fn line(&self) -> String {
        let elapsed = self.start.elapsed().as_secs_f64();
        let per_min = if elapsed > 0.0 {
            self.done as f64 / elapsed * 60.0
        } else {
            0.0
        };
        let pct = if self.total > 0 {
            100.0 * self.done as f64 / self.total as f64
        } else {
            100.0
        };
        let rate = format!("{per_min:.1} cases/min");
        let state = if self.done >= self.total {
            format!("all done, {rate}")
        } else if self.done == 0 {
            format!("{rate}, ETA unknown")
        } else {
            let left = (self.total - self.done) as f64 / self.done as f64 * elapsed;
            format!("{rate}, ETA {}", human(left))
        };
        format!(
            "progress: {}/{} cases ({pct:.1} %), {state}, {}, elapsed {}",
            self.done,
            self.total,
            self.counts(),
            human(elapsed)
        )
    }

    /// Removes the bar; in line mode prints the last line (`all done`, or
    /// how far a cancelled run got).
    pub fn finish(&self) {
        self.bar.finish_and_clear();
        if self.mode == Mode::Lines {
            eprintln!("{}", self.line());
        }
    }
}

fn plural(n: usize) -> &'static str {
    if n == 1 {
        ""
    } else {
        "s"
    }
}

/// Progress of `sweep simulate` over simulated time, fed at each sample.
pub struct SimProgress {
    mode: Mode,
    bar: indicatif::ProgressBar,
    ticker: Ticker,
    start: Instant,
    end_time: f64,
    dt: f64,
}

impl SimProgress {
    /// Progress of a run of `n_steps` steps of `dt` to `end_time`.
    pub fn new(end_time: f64, dt: f64, n_steps: u64, quiet: bool, interval: Duration) -> Self {
        SimProgress::with_mode(end_time, dt, n_steps, Mode::detect(quiet), interval)
    }

    /// [`SimProgress::new`] with the mode given.
    pub fn with_mode(end_time: f64, dt: f64, n_steps: u64, mode: Mode, interval: Duration) -> Self {
        let bar = if mode == Mode::Bar {
            let b = indicatif::ProgressBar::new(n_steps);
            if let Ok(style) =
                indicatif::ProgressStyle::with_template("{bar:40} t = {msg}  ETA {eta}")
            {
                b.set_style(style);
            }
            b
        } else {
            indicatif::ProgressBar::hidden()
        };
        if mode == Mode::Lines {
            eprintln!("simulate: {n_steps} steps of {dt:e} s to t = {end_time} s");
        }
        let start = Instant::now();
        SimProgress {
            mode,
            bar,
            ticker: Ticker::new(interval, start),
            start,
            end_time,
            dt,
        }
    }

    /// The run is at simulated time `t`.
    pub fn at(&mut self, t: f64) {
        match self.mode {
            Mode::Quiet => {}
            Mode::Bar => {
                self.bar.set_position((t / self.dt).round() as u64);
                self.bar
                    .set_message(format!("{t:.4e} / {} s", self.end_time));
            }
            Mode::Lines => {
                if self.ticker.due(Instant::now()) {
                    eprintln!("{}", self.line(t));
                }
            }
        }
    }

    /// The progress line at simulated time `t`.
    pub fn line(&self, t: f64) -> String {
        let elapsed = self.start.elapsed().as_secs_f64();
        let steps = (t / self.dt).round();
        let total = (self.end_time / self.dt).round();
        let rate = if elapsed > 0.0 { steps / elapsed } else { 0.0 };
        let eta = if rate > 0.0 {
            human((total - steps).max(0.0) / rate)
        } else {
            "unknown".into()
        };
        format!(
            "progress: t = {t:.6} / {} s ({:.1} %), {rate:.0} steps/s, ETA {eta}, elapsed {}",
            self.end_time,
            100.0 * t / self.end_time,
            human(elapsed)
        )
    }

    /// Removes the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intervals_are_refused_outside_their_range() {
        assert_eq!(parse_interval("0.2"), Ok(0.2));
        assert_eq!(parse_interval("86400"), Ok(86_400.0));
        for bad in ["0", "-1", "NaN", "nan", "inf", "86400.5", "ten", ""] {
            let e = parse_interval(bad).unwrap_err();
            assert!(e.contains("> 0 and at most 86400"), "{bad}: {e}");
        }
    }

    #[test]
    fn durations_read_as_hours_minutes_seconds() {
        assert_eq!(human(0.42), "0.4s");
        assert_eq!(human(14.4), "14s");
        assert_eq!(human(185.0), "3m05s");
        assert_eq!(human(3720.0), "1h02m");
        assert_eq!(human(f64::NAN), "unknown");
    }

    #[test]
    fn a_line_counts_cases_by_status_and_says_when_all_are_done() {
        let mut p = Progress::with_mode(3, 2, Mode::Quiet, Duration::from_secs(10));
        assert!(p
            .line()
            .contains("0/3 cases (0.0 %), 0.0 cases/min, ETA unknown"));
        p.finished(Status::Completed);
        p.finished(Status::Unstable);
        let l = p.line();
        assert!(
            l.contains("2/3 cases (66.7 %), ") && l.contains(" cases/min, ETA "),
            "{l}"
        );
        assert!(l.contains("1 unstable, 0 not converged, 0 failed"), "{l}");
        p.finished(Status::Failed);
        let l = p.line();
        assert!(l.contains("3/3 cases (100.0 %), all done, "), "{l}");
        assert!(l.contains("1 unstable, 0 not converged, 1 failed"), "{l}");
    }

    #[test]
    fn a_ticker_is_due_once_per_interval() {
        let t0 = Instant::now();
        let mut t = Ticker::new(Duration::from_secs(10), t0);
        assert!(!t.due(t0 + Duration::from_secs(9)));
        assert!(t.due(t0 + Duration::from_secs(10)));
        assert!(!t.due(t0 + Duration::from_secs(15)));
        assert!(t.due(t0 + Duration::from_secs(20)));
        // a stall: one line, then one interval later
        assert!(t.due(t0 + Duration::from_secs(100)));
        assert!(!t.due(t0 + Duration::from_secs(105)));
        assert!(t.due(t0 + Duration::from_secs(110)));
    }
}
