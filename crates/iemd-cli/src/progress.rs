//! Feedback on standard error: warnings and an indicatif progress bar.
//!
//! The bar appears only for work that lasts: it stays hidden for its first
//! second (`IEMD_PROGRESS_DELAY_MS` changes that delay), and never shows when
//! standard error is not a terminal or with `--quiet`. `--quiet` also silences
//! warnings; errors are always printed. Progress is counted per axis (the
//! library reports each axis as it finishes) and the current stage is named
//! ("reading", "decomposing", "writing"), so a one-axis job shows a spinner
//! with the stage and the elapsed time.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

static QUIET: AtomicBool = AtomicBool::new(false);

/// Set once by `main` from `--quiet`.
pub fn set_quiet(quiet: bool) {
    QUIET.store(quiet, Ordering::Relaxed);
}

pub fn quiet() -> bool {
    QUIET.load(Ordering::Relaxed)
}

/// Prints `warning: ...` on standard error unless `--quiet`.
pub fn warn(msg: &str) {
    if !quiet() {
        eprintln!("warning: {msg}");
    }
}

fn delay() -> Duration {
    let ms = std::env::var("IEMD_PROGRESS_DELAY_MS")
        .ok()
        .and_then(|v| v.trim().parse::<u64>().ok())
        .unwrap_or(1000);
    Duration::from_millis(ms)
}

/// A progress bar over `total` items (axes), shown on standard error once the
/// work has lasted the delay.
pub struct Progress {
    bar: Option<ProgressBar>,
    /// Set when the work ends, so a late timer never draws a finished bar.
    done: Arc<Mutex<bool>>,
}

impl Progress {
    /// A bar for `total` items called `unit` (0: a spinner) whose first stage is `stage`.
    pub fn new(total: usize, unit: &str, stage: &str) -> Progress {
        let done = Arc::new(Mutex::new(false));
        if quiet() || !std::io::stderr().is_terminal() {
            return Progress { bar: None, done };
        }
        let bar = ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::hidden());
        let style = if total > 0 {
            format!(
                "{{spinner}} {{msg:12}} [{{elapsed_precise}}] {{bar:30}} {{pos}}/{{len}} {unit}"
            )
        } else {
            "{spinner} {msg:12} [{elapsed_precise}]".to_string()
        };
        if let Ok(s) = ProgressStyle::with_template(&style) {
            bar.set_style(s.progress_chars("=> "));
        }
        bar.set_message(stage.to_string());
        let late = bar.downgrade();
        let flag = Arc::clone(&done);
        let wait = delay();
        std::thread::spawn(move || {
            std::thread::sleep(wait);
            let finished = flag.lock().map(|d| *d).unwrap_or(true);
            if let (false, Some(bar)) = (finished, late.upgrade()) {
                bar.set_draw_target(ProgressDrawTarget::stderr());
                bar.enable_steady_tick(Duration::from_millis(120));
            }
        });
        Progress {
            bar: Some(bar),
            done,
        }
    }

    /// Names the stage now running.
    pub fn stage(&self, stage: &str) {
        if let Some(b) = &self.bar {
            b.set_message(stage.to_string());
        }
    }

    /// Records `done` of the items as finished.
    pub fn set(&self, done: usize) {
        if let Some(b) = &self.bar {
            b.set_position(done as u64);
        }
    }

    /// A callback for the library's `*_with_progress` functions.
    pub fn callback(&self) -> impl Fn(usize, usize) + Sync + '_ {
        move |done, _total| self.set(done)
    }

    /// Ends the work: the bar is cleared from the terminal.
    pub fn finish(&self) {
        if let Ok(mut d) = self.done.lock() {
            *d = true;
        }
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        // Also on an error path: the bar never outlives the work.
        self.finish();
    }
}
