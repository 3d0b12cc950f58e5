//! The progress bar on stderr: items done, rate and ETA when the total is known (stills only),
//! items done, rate and elapsed time for streams. Shown only when stderr is a terminal and
//! `--quiet` is not given; otherwise every call is a no-op. Messages printed while the bar is
//! visible go through [`Progress::suspend`] so they do not tear the bar.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressState, ProgressStyle};
use std::fmt;
#[cfg(test)]
use std::io::IsTerminal;
use std::time::Duration;

/// Whether a bar is drawn: stderr is a terminal and not `--quiet`.
pub fn should_show(quiet: bool, stderr_is_terminal: bool) -> bool {
    !quiet && stderr_is_terminal
}

/// A progress bar, or nothing.
#[derive(Debug)]
pub struct Progress {
    bar: Option<ProgressBar>,
}

impl Progress {
    /// A bar for `total` items (`None`: unknown, e.g. a stream), on stderr if it is a terminal
    /// and `quiet` is false.
    #[cfg(test)]
    pub fn new(total: Option<u64>, quiet: bool) -> Self {
        if !should_show(quiet, std::io::stderr().is_terminal()) {
            return Self::hidden();
        }
        Self::with_target(total, ProgressDrawTarget::stderr())
    }

    /// No bar.
    pub fn hidden() -> Self {
        Progress { bar: None }
    }

    /// A bar drawn to `target` (tests use a hidden target).
    pub fn with_target(total: Option<u64>, target: ProgressDrawTarget) -> Self {
        let (bar, template) = match total {
            Some(n) => (
                ProgressBar::with_draw_target(Some(n), target),
                "{bar:40.cyan/blue} {pos}/{len}  {rate}  ETA {eta}",
            ),
            None => (
                ProgressBar::with_draw_target(None, target),
                "{spinner} {pos} items  {rate}  {elapsed}",
            ),
        };
        // The templates are constants; should one be rejected, the default style is kept.
        if let Ok(style) = ProgressStyle::with_template(template) {
            bar.set_style(
                style.with_key("rate", |s: &ProgressState, w: &mut dyn fmt::Write| {
                    let _ = write!(w, "{:.1} items/s", s.per_sec());
                }),
            );
        }
        bar.enable_steady_tick(Duration::from_millis(200));
        Progress { bar: Some(bar) }
    }

    /// Whether a bar is shown.
    #[cfg(test)]
    pub fn is_visible(&self) -> bool {
        self.bar.is_some()
    }

    /// One more item done.
    pub fn inc(&self) {
        if let Some(b) = &self.bar {
            b.inc(1);
        }
    }

    #[cfg(test)]
    /// Items counted so far (0 without a bar).
    pub fn position(&self) -> u64 {
        self.bar.as_ref().map_or(0, ProgressBar::position)
    }

    /// Runs `f` with the bar hidden (for printing to stderr).
    pub fn suspend<R>(&self, f: impl FnOnce() -> R) -> R {
        match &self.bar {
            Some(b) => b.suspend(f),
            None => f(),
        }
    }

    /// Removes the bar.
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shown_only_on_a_terminal_without_quiet() {
        assert!(should_show(false, true));
        assert!(!should_show(true, true));
        assert!(!should_show(false, false));
        assert!(!should_show(true, false));
        // Test runs capture stderr, so `new` draws nothing here.
        if !std::io::stderr().is_terminal() {
            assert!(!Progress::new(Some(3), false).is_visible());
        }
        assert!(!Progress::new(Some(3), true).is_visible());
    }

    #[test]
    fn counts_with_known_and_unknown_totals() {
        for total in [Some(5), None] {
            let p = Progress::with_target(total, ProgressDrawTarget::hidden());
            assert!(p.is_visible());
            for _ in 0..3 {
                p.inc();
            }
            assert_eq!(p.position(), 3);
            assert_eq!(p.suspend(|| 42), 42);
            p.finish();
        }
        let h = Progress::hidden();
        h.inc();
        assert_eq!(h.position(), 0);
        assert_eq!(h.suspend(|| 1), 1);
        h.finish();
    }
}
