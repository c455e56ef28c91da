//! A one-line progress bar on stderr, drawn only when stderr is a terminal (so logs and
//! pipes get the `-t` report lines alone). Lines printed through [`ProgressBar::println`]
//! clear the bar first, so reports and warnings never run into it.
//!
//! Written here rather than taken from a crate: a bar that redraws one line with `\r` is a
//! few dozen lines, and mkpmap already samples its progress on its own reporter thread.

use std::io::{IsTerminal, Write};
use std::sync::Mutex;

/// Width of the bar itself, in characters.
const WIDTH: usize = 30;

pub struct ProgressBar {
    enabled: bool,
    /// Whether a bar is on the screen now (and must be cleared before other output).
    shown: Mutex<bool>,
}

impl ProgressBar {
    /// A bar on stderr, enabled when stderr is a terminal.
    pub fn stderr() -> ProgressBar {
        ProgressBar::new(std::io::stderr().is_terminal())
    }

    pub fn new(enabled: bool) -> ProgressBar {
        ProgressBar {
            enabled,
            shown: Mutex::new(false),
        }
    }

    pub fn enabled(&self) -> bool {
        self.enabled
    }

    /// Draws the bar at `fraction` (0..1) followed by `text`.
    pub fn draw(&self, fraction: f64, text: &str) {
        if !self.enabled {
            return;
        }
        let mut shown = self.shown.lock().unwrap_or_else(|e| e.into_inner());
        let line = render(fraction, text);
        let mut err = std::io::stderr().lock();
        let _ = write!(err, "\r{line}\x1b[K");
        let _ = err.flush();
        *shown = true;
    }

    /// Prints a whole line on stderr, clearing the bar first (it comes back on the next
    /// [`draw`](Self::draw)).
    pub fn println(&self, line: &str) {
        let mut shown = self.shown.lock().unwrap_or_else(|e| e.into_inner());
        let mut err = std::io::stderr().lock();
        if *shown {
            let _ = write!(err, "\r\x1b[K");
            *shown = false;
        }
        let _ = writeln!(err, "{line}");
    }

    /// Removes the bar from the screen.
    pub fn clear(&self) {
        let mut shown = self.shown.lock().unwrap_or_else(|e| e.into_inner());
        if *shown {
            let mut err = std::io::stderr().lock();
            let _ = write!(err, "\r\x1b[K");
            let _ = err.flush();
            *shown = false;
        }
    }
}

impl Drop for ProgressBar {
    fn drop(&mut self) {
        self.clear();
    }
}

/// The bar's text: `[=====>    ]  45.3% text`.
pub fn render(fraction: f64, text: &str) -> String {
    let f = if fraction.is_finite() {
        fraction.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let full = (f * WIDTH as f64).floor() as usize;
    let mut bar = "=".repeat(full);
    if full < WIDTH {
        bar.push('>');
        bar.push_str(&" ".repeat(WIDTH - full - 1));
    }
    format!("[{bar}] {:5.1}% {text}", 100.0 * f)
}

/// A count in RADIANCE's k/m style: 1234567 -> "1.23m".
pub fn short_count(n: u64) -> String {
    match n {
        0..=9_999 => n.to_string(),
        10_000..=999_999 => format!("{:.1}k", n as f64 / 1e3),
        _ => format!("{:.2}m", n as f64 / 1e6),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_fraction_and_text() {
        assert_eq!(
            render(0.5, "x"),
            format!("[{}>{}]  50.0% x", "=".repeat(15), " ".repeat(14))
        );
        assert_eq!(render(1.0, ""), format!("[{}] 100.0% ", "=".repeat(30)));
        assert!(render(f64::NAN, "").starts_with("[>"));
        assert_eq!(short_count(12_345), "12.3k");
        assert_eq!(short_count(2_500_000), "2.50m");
    }

    #[test]
    fn a_disabled_bar_draws_nothing() {
        let b = ProgressBar::new(false);
        b.draw(0.3, "quiet");
        assert!(!*b.shown.lock().unwrap());
    }
}
