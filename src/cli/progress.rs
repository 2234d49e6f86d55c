//! Progress bars on stderr for long work, shared by the commands: drawn only when stderr is a terminal, so
//! that piped or redirected output is exactly what it is without them.
//!
//! Library loops report progress through a `&(dyn Fn(usize) + Sync)` callback (units done so far, called
//! from any thread); [`Progress::callback`] turns a bar into one. Nothing in the library prints.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;

/// A progress bar, or nothing when stderr is not a terminal.
pub struct Progress {
    bar: Option<ProgressBar>,
}

impl Progress {
    /// A bar over `total` units named `unit` ("frames", "rows", "measurements"), when stderr is a terminal.
    #[must_use]
    pub fn new(total: u64, unit: &str) -> Self {
        Self::with_terminal(total, unit, std::io::stderr().is_terminal())
    }

    /// A bar drawn only when `terminal`.
    #[must_use]
    pub fn with_terminal(total: u64, unit: &str, terminal: bool) -> Self {
        if !terminal {
            return Self { bar: None };
        }
        let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
        let template = format!("{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} {unit} ({{eta}} left)");
        if let Ok(style) = ProgressStyle::with_template(&template) {
            bar.set_style(style.progress_chars("=> "));
        }
        Self { bar: Some(bar) }
    }

    /// Whether a bar is drawn.
    #[must_use]
    pub fn is_drawn(&self) -> bool {
        self.bar.is_some()
    }

    /// `n` more units done.
    pub fn inc(&self, n: u64) {
        if let Some(bar) = &self.bar {
            bar.inc(n);
        }
    }

    /// Sets the units done so far.
    pub fn set(&self, done: u64) {
        if let Some(bar) = &self.bar {
            bar.set_position(done);
        }
    }

    /// A bar with no known total (a count and the time), when stderr is a terminal.
    #[must_use]
    pub fn open_ended(unit: &str) -> Self {
        if !std::io::stderr().is_terminal() {
            return Self { bar: None };
        }
        let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
        if let Ok(style) = ProgressStyle::with_template(&format!("{{elapsed_precise}} {{pos}} {unit} {{msg}}")) {
            bar.set_style(style);
        }
        Self { bar: Some(bar) }
    }

    /// Prints `line` on stderr, above the bar when one is drawn.
    pub fn println(&self, line: &str) {
        match &self.bar {
            Some(bar) => bar.println(line),
            None => eprintln!("{line}"),
        }
    }

    /// One more unit done, named `what` beside the bar.
    pub fn step(&self, what: &str) {
        if let Some(bar) = &self.bar {
            bar.set_message(what.to_owned());
            bar.inc(1);
        }
    }

    /// A callback for library loops: the units done so far.
    pub fn callback(&self) -> impl Fn(usize) + Sync + '_ {
        move |done| self.set(done as u64)
    }
}

impl Drop for Progress {
    /// Removes the bar, so that the lines printed after it stand alone.
    fn drop(&mut self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn without_a_terminal_there_is_no_bar_and_updates_do_nothing() {
        let p = Progress::with_terminal(10, "frames", false);
        assert!(!p.is_drawn());
        p.inc(3);
        (p.callback())(5);
    }

    #[test]
    fn with_a_terminal_the_bar_counts_the_units() {
        let p = Progress::with_terminal(10, "frames", true);
        assert!(p.is_drawn());
        p.inc(3);
        assert_eq!(p.bar.as_ref().map(ProgressBar::position), Some(3));
        (p.callback())(7);
        assert_eq!(p.bar.as_ref().map(ProgressBar::position), Some(7));
    }
}
