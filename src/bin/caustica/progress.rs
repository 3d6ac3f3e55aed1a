//! Progress bars and Ctrl-C handling for the render command.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Duration;

use caustica::render::{RenderControl, Stage};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Temporary output file being written, removed if a second Ctrl-C ends the process.
pub static WRITING: OnceLock<Mutex<Option<PathBuf>>> = OnceLock::new();

/// Ctrl-C state: the first press asks the render to stop, the second exits at once.
pub struct Interrupt {
    pub requested: Arc<AtomicBool>,
}

impl Interrupt {
    /// Installs the SIGINT handler.
    pub fn install() -> Interrupt {
        let requested = Arc::new(AtomicBool::new(false));
        let presses = Arc::new(AtomicU32::new(0));
        let r = requested.clone();
        let _ = ctrlc::set_handler(move || {
            if presses.fetch_add(1, Ordering::SeqCst) == 0 {
                r.store(true, Ordering::SeqCst);
                say!("\ninterrupted: finishing the current pass and saving the image (Ctrl-C again to quit now)");
            } else {
                if let Some(m) = WRITING.get() {
                    if let Ok(g) = m.lock() {
                        if let Some(p) = g.as_ref() {
                            let _ = std::fs::remove_file(p);
                        }
                    }
                }
                say!("\ninterrupted twice: quitting without saving");
                std::process::exit(130);
            }
        });
        Interrupt { requested }
    }
}

/// Drives an indicatif bar per stage from the library's progress callbacks. Stages of unknown
/// length (a render with only a time budget) show the time budget as the bar instead.
pub struct Progress {
    bar: Mutex<Option<(Stage, bool, ProgressBar)>>,
    quiet: bool,
    cancel: Arc<AtomicBool>,
    /// The render's time budget and when it started, for stages of unknown length.
    deadline: Option<(std::time::Instant, Duration)>,
}

impl Progress {
    pub fn new(quiet: bool, cancel: Arc<AtomicBool>, time_budget: Option<Duration>) -> Progress {
        Progress { bar: Mutex::new(None), quiet, cancel, deadline: time_budget.map(|t| (std::time::Instant::now(), t)) }
    }

    /// Prints `msg` on its own line above the bar (plainly when there is none).
    pub fn note(&self, msg: &str) {
        if let Ok(g) = self.bar.lock() {
            if let Some((_, _, b)) = g.as_ref() {
                b.suspend(|| say!("{msg}"));
                return;
            }
        }
        say!("{msg}");
    }

    /// Clears the bar.
    pub fn finish(&self) {
        if let Ok(mut g) = self.bar.lock() {
            if let Some((_, _, b)) = g.take() {
                b.finish_and_clear();
            }
        }
    }
}

impl RenderControl for Progress {
    fn progress(&self, stage: Stage, done: u64, total: u64) {
        if self.quiet {
            return;
        }
        let Ok(mut g) = self.bar.lock() else { return };
        // a stage of unknown length under a time budget counts milliseconds of the budget
        let timed = total == 0 && self.deadline.is_some();
        let needs_new = !matches!(&*g, Some((s, t, _)) if *s == stage && *t == timed);
        if needs_new {
            if let Some((_, _, b)) = g.take() {
                b.finish_and_clear();
            }
            let label = format!("{:<10}", stage.label());
            let template = if timed {
                format!("{label} [{{bar:40}}] {{percent:>3}}% {{elapsed_precise}} ETA {{eta}} (time budget)")
            } else if total == 0 {
                format!("{label} {{spinner}} {{pos}} {{elapsed_precise}}")
            } else {
                format!("{label} [{{bar:40}}] {{percent:>3}}% {{elapsed_precise}} ETA {{eta}}")
            };
            let len = if total == 0 { self.deadline.map(|(_, t)| t.as_millis() as u64) } else { Some(total) };
            let b = ProgressBar::with_draw_target(len, ProgressDrawTarget::stderr_with_hz(10));
            b.set_style(
                ProgressStyle::with_template(&template)
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> "),
            );
            b.enable_steady_tick(Duration::from_millis(250));
            *g = Some((stage, timed, b));
        }
        if let Some((_, timed, b)) = g.as_ref() {
            if *timed {
                if let Some((start, t)) = self.deadline {
                    let ms = t.as_millis() as u64;
                    b.set_length(ms);
                    b.set_position((start.elapsed().as_millis() as u64).min(ms));
                }
            } else if total > 0 {
                b.set_length(total);
                b.set_position(done.min(total));
            } else {
                b.set_position(done);
            }
        }
    }

    fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}
