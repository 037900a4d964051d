//! A small progress bar on stderr (redrawn in place; plain lines when stderr is not a terminal).

use std::io::{IsTerminal, Write};
use std::time::Instant;

pub struct Progress {
    label: String,
    start: Instant,
    tty: bool,
    last_pct: std::sync::atomic::AtomicUsize,
}

impl Progress {
    pub fn new(label: &str) -> Self {
        Progress {
            label: label.to_string(),
            start: Instant::now(),
            tty: std::io::stderr().is_terminal(),
            last_pct: std::sync::atomic::AtomicUsize::new(usize::MAX),
        }
    }

    /// Shows `done` of `total`, the elapsed time, an ETA and an optional message.
    pub fn update(&self, done: usize, total: usize, message: &str) {
        let total = total.max(1);
        let frac = done as f64 / total as f64;
        let pct = (frac * 100.0) as usize;
        // Without a terminal, print each 10% step once.
        if !self.tty {
            let step = pct / 10;
            if self
                .last_pct
                .swap(step, std::sync::atomic::Ordering::Relaxed)
                == step
                && done < total
            {
                return;
            }
        }
        let elapsed = self.start.elapsed().as_secs_f64();
        let eta = if done > 0 {
            elapsed * (1.0 - frac) / frac
        } else {
            f64::NAN
        };
        let width = 30;
        let filled = (frac * width as f64) as usize;
        let bar: String = "#".repeat(filled) + &"-".repeat(width - filled);
        let eta = if eta.is_finite() {
            format!("{eta:.0}s")
        } else {
            "-".to_string()
        };
        let line = format!(
            "{} [{bar}] {done}/{total} {elapsed:.0}s elapsed, ETA {eta} {message}",
            self.label
        );
        let mut err = std::io::stderr().lock();
        if self.tty {
            let _ = write!(err, "\r{line}\x1b[K");
            if done >= total {
                let _ = writeln!(err);
            }
        } else {
            let _ = writeln!(err, "{line}");
        }
    }
}
