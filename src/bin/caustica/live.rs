//! What the render command does between passes: `--checkpoint` rewrites the output file and
//! the render's state beside it (from [`RenderControl::checkpoint`]), `--display-server`
//! streams the image to tev (from [`RenderControl::pass_finished`]). Both run on the rendering
//! thread while the workers wait, so a checkpoint's cost (copying and developing the film,
//! writing two files) is paid at most once a period.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use caustica::film::Film;
use caustica::image_io::{Image, PixelFormat, write_atomic, write_image_as};
use caustica::render::{PassStatus, RenderControl, Stage};
use caustica::resume::{CheckpointSchedule, RenderState};
use caustica::tev::TevClient;

use crate::progress::{Progress, WRITING};

/// How often the image goes to tev at most (pbrt-v4 sends about once a second; a few seconds
/// keep a large image's traffic small next to the render).
pub const DISPLAY_PERIOD: Duration = Duration::from_secs(2);

/// The render command's control: progress bars and Ctrl-C from [`Progress`], plus checkpoints
/// and the display server.
pub struct Live<'a> {
    progress: &'a Progress,
    layer_names: Vec<&'static str>,
    checkpoint: Option<(CheckpointSchedule, PathBuf)>,
    /// How a checkpoint writes the image (the film's pixel format).
    pixel_format: PixelFormat,
    display: Mutex<Option<(TevClient, Option<Instant>)>>,
    quiet: bool,
}

impl<'a> Live<'a> {
    /// A control over `progress`; `checkpoint` is the period and file of `--checkpoint`,
    /// written in `pixel_format`.
    pub fn new(
        progress: &'a Progress,
        layer_names: Vec<&'static str>,
        checkpoint: Option<(Duration, &Path)>,
        pixel_format: PixelFormat,
        quiet: bool,
    ) -> Live<'a> {
        Live {
            progress,
            layer_names,
            checkpoint: checkpoint.map(|(d, p)| (CheckpointSchedule::new(d), p.to_path_buf())),
            pixel_format,
            display: Mutex::new(None),
            quiet,
        }
    }

    /// Connects to tev at `addr` and opens an image `name` there. A viewer that is not running
    /// is worth a warning, not a failed render.
    pub fn connect_display(&self, addr: &str, name: &str, size: (u32, u32)) {
        match TevClient::connect(addr, Duration::from_secs(3), name, size, &self.layer_names) {
            Ok(c) => {
                if let Ok(mut g) = self.display.lock() {
                    *g = Some((c, None));
                }
            }
            Err(e) => say!("warning: --display-server {addr}: {e}; rendering without it"),
        }
    }

    /// Sends `layers` to tev now (the final image, after the render).
    pub fn display_now(&self, layers: &[&Image]) {
        let Ok(mut g) = self.display.lock() else { return };
        if let Some((c, last)) = g.as_mut() {
            if let Err(e) = c.update(layers) {
                say!("warning: --display-server: {e}; no more updates");
                *g = None;
            } else {
                *last = Some(Instant::now());
            }
        }
    }

    fn develop(&self, film: &Film) -> Vec<Image> {
        (0..self.layer_names.len())
            .map(|i| Image { width: film.width, height: film.height, pixels: film.develop(i) })
            .collect()
    }
}

/// Writes `image` (in `pixel_format`) and its AOV `layers` to `output` through a temporary
/// file, recorded in [`WRITING`] so that a second Ctrl-C during the write removes it.
pub fn save(output: &Path, image: &Image, pixel_format: PixelFormat, layers: &[(String, Image)]) -> Result<(), String> {
    if let Some(m) = WRITING.get() {
        if let Ok(mut g) = m.lock() {
            *g = Some(output.with_file_name(format!(
                ".{}.tmp-{}",
                output.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(),
                std::process::id()
            )));
        }
    }
    let r = write_image_as(output, image, pixel_format, layers).map_err(|e| e.to_string());
    if let Some(m) = WRITING.get() {
        if let Ok(mut g) = m.lock() {
            *g = None;
        }
    }
    r
}

impl RenderControl for Live<'_> {
    fn progress(&self, stage: Stage, done: u64, total: u64) {
        self.progress.progress(stage, done, total)
    }

    fn cancelled(&self) -> bool {
        self.progress.cancelled()
    }

    fn pass_finished(&self, film: &Film, _status: &PassStatus) {
        let due = self
            .display
            .lock()
            .map(|g| matches!(&*g, Some((_, last)) if last.is_none_or(|t| t.elapsed() >= DISPLAY_PERIOD)))
            .unwrap_or(false);
        if due {
            let layers = self.develop(film);
            let refs: Vec<&Image> = layers.iter().collect();
            self.display_now(&refs);
        }
    }

    fn checkpoint_due(&self) -> bool {
        self.checkpoint.as_ref().is_some_and(|(s, _)| s.due())
    }

    fn checkpoint_when_stopped(&self) -> bool {
        self.checkpoint.is_some()
    }

    fn checkpoint(&self, state: RenderState) {
        let Some((schedule, path)) = &self.checkpoint else { return };
        let layers = self.develop(&state.film);
        let aovs: Vec<(String, Image)> =
            self.layer_names.iter().zip(layers.iter()).skip(1).map(|(n, l)| (n.to_string(), l.clone())).collect();
        // the image first, then the state: a state on disk never holds more than the image
        let saved = save(path, &layers[0], self.pixel_format, &aovs)
            .and_then(|()| write_atomic(&state_path(path), &state.to_bytes()).map_err(|e| e.to_string()));
        match saved {
            Ok(()) if !self.quiet => self.progress.note(&format!(
                "checkpoint: {} passes, {:.1} s → {} and {}",
                state.planner.passes,
                state.planner.elapsed.as_secs_f64(),
                path.display(),
                state_path(path).display()
            )),
            Ok(()) => {}
            Err(e) => say!("warning: checkpoint failed: {e}"),
        }
        schedule.written();
    }
}

/// Where `--checkpoint` keeps the render state of the image `output`: `OUT.state`.
pub fn state_path(output: &Path) -> PathBuf {
    let mut name = output.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    name.push(".state");
    output.with_file_name(name)
}
