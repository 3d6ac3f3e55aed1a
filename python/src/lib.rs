//! `caustica._caustica`: the native half of the `caustica` Python package, a thin layer over
//! [`caustica::session::Session`]. The Python half (`python/caustica/__init__.py`) gives it its
//! documented shape; this module converts arguments, releases the GIL while rendering, polls
//! for Ctrl-C, calls the progress callback and turns errors into exceptions.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, RwLock};
use std::time::{Duration, Instant};

use caustica::film::{Film, Filter};
use caustica::image_io::{Image, write_atomic};
use caustica::passes::{Merger, PassBatch};
use caustica::render::{PassStatus, RenderControl, RenderOutput, Stage};
use caustica::resume::{CheckpointSchedule, RenderState};
use caustica::scene::SceneError;
use caustica::scene::build::LoadOptions;
use caustica::session::{RenderSettings, Session};
use numpy::ndarray::Array3;
use numpy::{IntoPyArray, PyArray3};
use pyo3::exceptions::{PyException, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};

pyo3::create_exception!(
    _caustica,
    CausticaSceneError,
    PyException,
    "An error in a scene or an integrator parameter. `str(e)` is `file:line:col: message` (and a \
     hint); the attributes `file`, `line`, `column`, `hint` and `kind` hold its parts (None \
     where the error has no position)."
);

/// A scene error as a Python exception with its parts as attributes.
fn scene_error(py: Python<'_>, e: &SceneError) -> PyErr {
    let err = CausticaSceneError::new_err(e.to_string());
    let v = err.value(py);
    let loc = e.location.as_ref();
    let _ = v.setattr("file", loc.map(|l| l.file.path.display().to_string()));
    let _ = v.setattr("line", loc.map(|l| l.line));
    let _ = v.setattr("column", loc.map(|l| l.col));
    let _ = v.setattr("hint", e.hint.clone());
    let _ = v.setattr("kind", format!("{:?}", e.kind));
    let _ = v.setattr("message", e.message.clone());
    err
}

/// An image as a float32 numpy array of shape (H, W, 3).
fn to_array<'py>(py: Python<'py>, img: &Image) -> Bound<'py, PyArray3<f32>> {
    let mut v = Vec::with_capacity(img.pixels.len() * 3);
    for p in &img.pixels {
        v.extend_from_slice(&[p.r, p.g, p.b]);
    }
    match Array3::from_shape_vec((img.height as usize, img.width as usize, 3), v) {
        Ok(a) => a.into_pyarray(py),
        // the image always holds width × height pixels; an empty array rather than a panic
        Err(_) => Array3::<f32>::zeros((0, 0, 3)).into_pyarray(py),
    }
}

fn film_image(film: &Film, layer: usize) -> Image {
    Image { width: film.width, height: film.height, pixels: film.develop(layer) }
}

/// What the polling thread reports between passes: the latest stage progress.
#[derive(Clone, Copy)]
struct StageProgress {
    stage: Stage,
    done: u64,
    total: u64,
    /// When this stage was first reported.
    since: Instant,
}

/// The render's control: cancellation (Ctrl-C, the callback's False, an exception in the
/// callback), stage progress for the callback, and the callback on every finished pass.
struct Control {
    cancel: AtomicBool,
    callback: Option<Py<PyAny>>,
    error: Mutex<Option<PyErr>>,
    stage: Mutex<Option<StageProgress>>,
    /// Stages that ended since the last report, with their last progress (so that a stage
    /// shorter than the report interval is still reported once).
    ended: Mutex<Vec<StageProgress>>,
    start: Instant,
    /// How often and where the render's state is written (`checkpoint=`, `state=`).
    checkpoint: Option<(CheckpointSchedule, PathBuf)>,
}

impl Control {
    fn new(callback: Option<Py<PyAny>>) -> Control {
        Control {
            cancel: AtomicBool::new(false),
            callback,
            error: Mutex::new(None),
            stage: Mutex::new(None),
            ended: Mutex::new(Vec::new()),
            start: Instant::now(),
            checkpoint: None,
        }
    }

    fn fail(&self, e: PyErr) {
        if let Ok(mut g) = self.error.lock() {
            g.get_or_insert(e);
        }
        self.cancel.store(true, Ordering::SeqCst);
    }

    /// Calls the callback with `event`; False or an exception stops the render.
    fn call(&self, py: Python<'_>, event: Bound<'_, PyDict>) {
        let Some(cb) = &self.callback else { return };
        match cb.call1(py, (event,)) {
            Ok(r) => {
                if r.bind(py).is(pyo3::types::PyBool::new(py, false).as_any()) {
                    self.cancel.store(true, Ordering::SeqCst);
                }
            }
            Err(e) => self.fail(e),
        }
    }

    /// The stages that ended since the last report and the latest stage progress as "progress"
    /// events (with an ETA when the stage's length is known).
    fn report_stages(&self, py: Python<'_>) {
        if self.callback.is_none() {
            return;
        }
        let ended = self.ended.lock().map(|mut g| std::mem::take(&mut *g)).unwrap_or_default();
        for p in ended {
            self.report_stage(py, p);
        }
        if let Some(p) = self.stage.lock().ok().and_then(|g| *g) {
            self.report_stage(py, p);
        }
    }

    fn report_stage(&self, py: Python<'_>, p: StageProgress) {
        let d = PyDict::new(py);
        let elapsed = p.since.elapsed().as_secs_f64();
        let eta = (p.total > 0 && p.done > 0 && p.done < p.total)
            .then(|| elapsed * (p.total - p.done) as f64 / p.done as f64);
        let _ = d.set_item("kind", "progress");
        let _ = d.set_item("stage", p.stage.label());
        let _ = d.set_item("done", p.done);
        let _ = d.set_item("total", p.total);
        let _ = d.set_item("eta", eta);
        let _ = d.set_item("elapsed", self.start.elapsed().as_secs_f64());
        self.call(py, d);
    }
}

impl RenderControl for Control {
    fn progress(&self, stage: Stage, done: u64, total: u64) {
        if let Ok(mut g) = self.stage.lock() {
            let since = match *g {
                Some(p) if p.stage == stage => p.since,
                Some(p) => {
                    if let Ok(mut e) = self.ended.lock() {
                        // bounded: a render alternating stages (a pass's photons, then its
                        // samples) keeps only the latest ends until the next report
                        if e.len() >= 16 {
                            e.remove(0);
                        }
                        e.push(p);
                    }
                    Instant::now()
                }
                None => Instant::now(),
            };
            *g = Some(StageProgress { stage, done, total, since });
        }
    }

    fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    fn checkpoint_due(&self) -> bool {
        self.checkpoint.as_ref().is_some_and(|(s, _)| s.due())
    }

    fn checkpoint_when_stopped(&self) -> bool {
        self.checkpoint.is_some()
    }

    fn checkpoint(&self, state: RenderState) {
        let Some((schedule, path)) = &self.checkpoint else { return };
        if let Err(e) = write_atomic(path, &state.to_bytes()) {
            // a failed checkpoint stops the render: the caller asked for states to be kept
            Python::attach(|_| self.fail(PyOSError::new_err(format!("checkpoint: {e}"))));
        }
        schedule.written();
    }

    fn pass_finished(&self, film: &Film, status: &PassStatus) {
        if self.callback.is_none() {
            return;
        }
        Python::attach(|py| {
            let d = PyDict::new(py);
            let _ = d.set_item("kind", "pass");
            let _ = d.set_item("passes", status.passes);
            let _ = d.set_item("samples", status.samples);
            let _ = d.set_item("unit", status.unit);
            let _ = d.set_item("photons", status.photons);
            let _ = d.set_item("elapsed", status.elapsed.as_secs_f64());
            let _ = d.set_item("image", to_array(py, &film_image(film, 0)));
            self.call(py, d);
        });
    }
}

/// Runs `work` with the GIL released, on a thread of its own, while this thread checks for
/// Ctrl-C (Python's signal handlers only run on the main thread, between bytecodes: a render
/// holding this thread in Rust would never see them) and hands stage progress to the callback
/// every `interval`. Ctrl-C cancels the render, waits for it to stop and raises
/// KeyboardInterrupt; an exception in the callback is raised likewise.
fn run_released<T: Send>(
    py: Python<'_>,
    control: &Control,
    interval: f64,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    match run_released_keeping(py, control, interval, work) {
        (_, Some(e)) => Err(e),
        (r, None) => r,
    }
}

/// [`run_released`], giving the work's result even when an error (Ctrl-C, an exception in the
/// callback) stopped it, beside that error.
fn run_released_keeping<T: Send>(
    py: Python<'_>,
    control: &Control,
    interval: f64,
    work: impl FnOnce() -> T + Send,
) -> (PyResult<T>, Option<PyErr>) {
    let interval = Duration::from_secs_f64(interval.clamp(0.01, 3600.0));
    let result = py.detach(|| {
        std::thread::scope(|s| {
            let handle = s.spawn(work);
            let mut last_report = Instant::now();
            while !handle.is_finished() {
                std::thread::sleep(Duration::from_millis(20));
                Python::attach(|py| {
                    if let Err(e) = py.check_signals() {
                        control.fail(e);
                    }
                    if last_report.elapsed() >= interval {
                        last_report = Instant::now();
                        control.report_stages(py);
                    }
                });
            }
            handle.join()
        })
    });
    let error = control.error.lock().ok().and_then(|mut g| g.take());
    let result =
        result.map_err(|_| PyRuntimeError::new_err("the render panicked (a bug in Caustica: please report it)"));
    (result, error)
}

/// A render's output as a dict: image, aovs, and the figures of `render --json`.
fn output_dict<'py>(py: Python<'py>, out: &RenderOutput) -> PyResult<Bound<'py, PyDict>> {
    let names: Vec<String> = out.layer_names.iter().map(|s| s.to_string()).collect();
    output_dict_named(py, out, &names)
}

/// [`output_dict`] with the layers named `names` (the image first).
fn output_dict_named<'py>(py: Python<'py>, out: &RenderOutput, names: &[String]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("image", to_array(py, &out.image()))?;
    let aovs = PyDict::new(py);
    for (i, name) in names.iter().enumerate().skip(1).take(out.film.layers().saturating_sub(1)) {
        aovs.set_item(name, to_array(py, &out.layer(i)))?;
    }
    d.set_item("aovs", aovs)?;
    d.set_item("samples", out.samples)?;
    d.set_item("unit", out.unit)?;
    d.set_item("passes", out.passes)?;
    d.set_item("photons", out.photons)?;
    d.set_item("rays", out.rays)?;
    d.set_item("seconds", out.elapsed.as_secs_f64())?;
    d.set_item("interrupted", out.interrupted)?;
    d.set_item("nonfinite", out.film.nonfinite_samples())?;
    d.set_item("cut_paths", out.cut_paths)?;
    d.set_item("notes", PyList::new(py, &out.notes)?)?;
    Ok(d)
}

fn filter_by_name(name: &str) -> PyResult<Filter> {
    match name {
        "box" => Ok(Filter::Box),
        "tent" => Ok(Filter::Tent { radius: 1.0 }),
        "gaussian" => Ok(Filter::Gaussian { stddev: 0.5 }),
        _ => Err(PyValueError::new_err(format!("unknown rfilter '{name}' (use box, tent or gaussian)"))),
    }
}

/// A loaded scene with its sensor and integrator: the native side of `caustica.Scene`.
#[pyclass(frozen, module = "caustica._caustica", name = "NativeScene")]
struct NativeScene {
    session: RwLock<Session>,
}

impl NativeScene {
    fn read(&self) -> PyResult<std::sync::RwLockReadGuard<'_, Session>> {
        self.session.read().map_err(|_| PyRuntimeError::new_err("the scene is unusable after a failed render"))
    }

    /// Changes the session; refused while a render of this scene runs (waiting would hold the
    /// GIL that the render's callback may need).
    fn write(&self) -> PyResult<std::sync::RwLockWriteGuard<'_, Session>> {
        self.session
            .try_write()
            .map_err(|_| PyRuntimeError::new_err("the scene is rendering: change it when the render has finished"))
    }
}

fn settings(
    spp: Option<u32>,
    time: Option<f64>,
    seed: Option<u64>,
    threads: Option<usize>,
) -> PyResult<RenderSettings> {
    RenderSettings::checked(spp, time, seed, threads).map_err(PyValueError::new_err)
}

#[pymethods]
impl NativeScene {
    /// Loads a scene from `path`, or from `xml` text as if it were the file `path`, with
    /// `integrator` replacing the scene's plugin and `params` set on it before the integrator
    /// is built (as the command line's `--integrator` and `--param` do, so that a scene whose
    /// own integrator Caustica lacks still loads with one it has); `spectral` loads it for
    /// spectral transport (`--spectral`).
    #[new]
    #[pyo3(signature = (path, xml=None, defines=Vec::new(), resolution=None, rfilter=None, lenient=false, integrator=None, params=Vec::new(), file_root=None, spectral=false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        path: PathBuf,
        xml: Option<String>,
        defines: Vec<(String, String)>,
        resolution: Option<(u32, Option<u32>)>,
        rfilter: Option<String>,
        lenient: bool,
        integrator: Option<String>,
        params: Vec<(String, String)>,
        file_root: Option<PathBuf>,
        spectral: bool,
    ) -> PyResult<NativeScene> {
        if let Some((w, h)) = resolution {
            if w == 0 || h == Some(0) {
                return Err(PyValueError::new_err("the resolution must be at least 1 pixel"));
            }
        }
        let filter = rfilter.as_deref().map(filter_by_name).transpose()?;
        let opts = LoadOptions {
            params: defines,
            lenient,
            resolution,
            filter,
            integrator,
            integrator_params: params,
            file_root,
            spectral,
            ..Default::default()
        };
        let loaded = py.detach(|| match &xml {
            Some(text) => Session::load_str(text, &path, &opts),
            None => Session::load_file(&path, &opts),
        });
        match loaded {
            Ok(session) => Ok(NativeScene { session: RwLock::new(session) }),
            Err(e) => Err(scene_error(py, &e)),
        }
    }

    /// (width, height) in pixels.
    fn resolution(&self) -> PyResult<(u32, u32)> {
        Ok(self.read()?.sensor().resolution())
    }

    /// The scene's sample count and sampler seed.
    fn sampling(&self) -> PyResult<(u32, u64)> {
        let s = self.read()?;
        Ok((s.sensor().spp, s.sensor().seed))
    }

    /// The integrator's plugin name.
    fn integrator(&self) -> PyResult<String> {
        Ok(self.read()?.integrator().name().to_string())
    }

    /// The integrator's layers: "rgb" and then the AOVs.
    fn layer_names(&self) -> PyResult<Vec<String>> {
        Ok(self.read()?.integrator().layer_names().iter().map(|s| s.to_string()).collect())
    }

    /// Warnings from loading and building the integrator.
    fn warnings(&self) -> PyResult<Vec<String>> {
        Ok(self.read()?.warnings().map(|w| w.to_string()).collect())
    }

    /// Replaces the integrator's plugin, keeping the parameters it takes.
    fn set_integrator(&self, py: Python<'_>, name: &str) -> PyResult<()> {
        self.write()?.set_integrator(name).map_err(|e| scene_error(py, &e))
    }

    /// Sets an integrator parameter from its text.
    fn set_param(&self, py: Python<'_>, name: &str, value: &str) -> PyResult<()> {
        self.write()?.set_param(name, value).map_err(|e| scene_error(py, &e))
    }

    /// Asks for AOV layers by name.
    fn set_aovs(&self, names: Vec<String>) -> PyResult<()> {
        let names: Vec<&str> = names.iter().map(String::as_str).collect();
        self.write()?.set_aovs(&names).map_err(PyValueError::new_err)
    }

    /// Renders; returns the output dict. The GIL is released while rendering.
    /// With `checkpoint` (seconds) and `state` (a path), the render's state is written there
    /// atomically at most that often; `resume` (a state's bytes) continues that render. An
    /// error that stops the render (Ctrl-C, an exception in the callback) is raised with the
    /// output so far as its `partial` attribute (a dict like the return value).
    #[pyo3(signature = (spp=None, time=None, seed=None, threads=None, progress=None, progress_interval=0.5, checkpoint=None, state=None, resume=None))]
    #[allow(clippy::too_many_arguments)]
    fn render<'py>(
        &self,
        py: Python<'py>,
        spp: Option<u32>,
        time: Option<f64>,
        seed: Option<u64>,
        threads: Option<usize>,
        progress: Option<Py<PyAny>>,
        progress_interval: f64,
        checkpoint: Option<f64>,
        state: Option<PathBuf>,
        resume: Option<Vec<u8>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let settings = settings(spp, time, seed, threads)?;
        let mut control = Control::new(progress);
        match (checkpoint, state) {
            (Some(secs), Some(path)) => {
                let period = Duration::try_from_secs_f64(secs).ok().filter(|_| secs > 0.0).ok_or_else(|| {
                    PyValueError::new_err(format!("checkpoint must be a positive number of seconds, not {secs}"))
                })?;
                control.checkpoint = Some((CheckpointSchedule::new(period), path));
            }
            (None, None) => {}
            _ => return Err(PyValueError::new_err("checkpoint (seconds) and state (a path) go together")),
        }
        let session = self.read()?;
        let s: &Session = &session;
        let resumed = match resume {
            Some(bytes) => Some(s.state_from_bytes(&bytes).map_err(PyValueError::new_err)?),
            None => None,
        };
        let (out, error) = run_released_keeping(py, &control, progress_interval, || match resumed {
            Some(state) => s.resume(&settings, state, &control),
            None => Ok(s.render(&settings, &control)),
        });
        let out = out?.map_err(PyValueError::new_err)?;
        match error {
            Some(e) => {
                let _ = e.value(py).setattr("partial", output_dict(py, &out)?);
                Err(e)
            }
            None => output_dict(py, &out),
        }
    }

    /// Samples per pixel of each pass of a render of `spp` (default: the scene's).
    #[pyo3(signature = (spp=None))]
    fn pass_plan(&self, spp: Option<u32>) -> PyResult<Vec<u32>> {
        settings(spp, None, None, None)?;
        self.read()?.pass_plan(spp).map_err(PyValueError::new_err)
    }

    /// Renders passes start..stop of a render of `spp`; returns the batch as bytes.
    #[pyo3(signature = (start, stop, spp=None, seed=None, threads=None, progress=None, progress_interval=0.5, prepared=None))]
    #[allow(clippy::too_many_arguments)]
    fn render_passes<'py>(
        &self,
        py: Python<'py>,
        start: u32,
        stop: u32,
        spp: Option<u32>,
        seed: Option<u64>,
        threads: Option<usize>,
        progress: Option<Py<PyAny>>,
        progress_interval: f64,
        prepared: Option<Vec<u8>>,
    ) -> PyResult<Bound<'py, PyBytes>> {
        let settings = settings(spp, None, seed, threads)?;
        let control = Control::new(progress);
        let session = self.read()?;
        let s: &Session = &session;
        let batch = run_released(py, &control, progress_interval, || {
            s.render_prepared_passes(spp, start..stop, &settings, prepared.as_deref(), &control)
                .map(|b| b.map(|b| b.to_bytes()))
        })?;
        match batch {
            Ok(Some(bytes)) => Ok(PyBytes::new(py, &bytes)),
            Ok(None) => Err(PyRuntimeError::new_err("the render was cancelled")),
            Err(e) => Err(PyValueError::new_err(e)),
        }
    }

    /// What every task of a split render of `spp` with `seed` shares (bytes; empty when
    /// nothing).
    #[pyo3(signature = (spp=None, seed=None, threads=None))]
    fn prepare_passes<'py>(
        &self,
        py: Python<'py>,
        spp: Option<u32>,
        seed: Option<u64>,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyBytes>> {
        let settings = settings(spp, None, seed, threads)?;
        let control = Control::new(None);
        let session = self.read()?;
        let s: &Session = &session;
        match run_released(py, &control, 0.5, || s.prepare_passes(spp, &settings, &control))? {
            Ok(Some(bytes)) => Ok(PyBytes::new(py, &bytes)),
            Ok(None) => Err(PyRuntimeError::new_err("the preparation was cancelled")),
            Err(e) => Err(PyValueError::new_err(e)),
        }
    }

    /// Merges pass batches (bytes) holding every pass of one render, in pass order.
    fn merge_passes<'py>(&self, py: Python<'py>, batches: Vec<Vec<u8>>) -> PyResult<Bound<'py, PyDict>> {
        let session = self.read()?;
        let s: &Session = &session;
        let out = py.detach(|| {
            let batches = batches.iter().map(|b| s.pass_batch_from_bytes(b)).collect::<Result<Vec<_>, String>>()?;
            s.merge_passes(&batches)
        });
        match out {
            Ok(out) => output_dict(py, &out),
            Err(e) => Err(PyValueError::new_err(e)),
        }
    }
}

/// Merges a split render's batches as they arrive (see `caustica::passes::Merger`): the
/// driver of a distributed render needs only this, not the scene.
#[pyclass(module = "caustica._caustica", name = "NativeMerger")]
struct NativeMerger {
    merger: Option<Merger>,
    names: Vec<String>,
}

#[pymethods]
impl NativeMerger {
    /// A merger for a `width` × `height` render whose layers are `names` (the image first).
    #[new]
    fn new(width: u32, height: u32, names: Vec<String>) -> PyResult<NativeMerger> {
        if width == 0 || height == 0 || names.is_empty() || names.len() > caustica::integrator::driver::MAX_LAYERS {
            return Err(PyValueError::new_err("a merger needs a size of at least 1×1 and 1 to 5 layers"));
        }
        // tiles carry their own filter weights: the film's filter does not enter a merge
        let film = Film::new(width, height, names.len(), Filter::Box);
        Ok(NativeMerger { merger: Some(Merger::new(film, Vec::new(), "spp")), names })
    }

    /// Takes a batch (bytes from `render_passes`); passes that follow the merged ones go into
    /// the film at once, the others are held until they do.
    fn add(&mut self, py: Python<'_>, batch: &[u8]) -> PyResult<()> {
        let m = self.merger.as_mut().ok_or_else(|| PyRuntimeError::new_err("the merger has finished"))?;
        let batch = PassBatch::from_bytes(batch, m.film()).map_err(PyValueError::new_err)?;
        py.detach(|| m.add(batch)).map_err(PyValueError::new_err)
    }

    /// Passes merged so far.
    fn merged(&self) -> u32 {
        self.merger.as_ref().map(|m| m.merged()).unwrap_or(0)
    }

    /// Bytes held now for passes that arrived early.
    fn held_bytes(&self) -> usize {
        self.merger.as_ref().map(|m| m.held_bytes()).unwrap_or(0)
    }

    /// The most bytes held at once for passes that arrived early.
    fn peak_held_bytes(&self) -> usize {
        self.merger.as_ref().map(|m| m.peak_held_bytes()).unwrap_or(0)
    }

    /// Bytes of the film itself.
    fn film_bytes(&self) -> u64 {
        self.merger
            .as_ref()
            .map(|m| Film::memory_estimate(m.film().width, m.film().height, m.film().layers()))
            .unwrap_or(0)
    }

    /// The output dict, once every pass is in.
    fn finish<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let m = self.merger.take().ok_or_else(|| PyRuntimeError::new_err("the merger has finished"))?;
        let out = m.finish().map_err(PyValueError::new_err)?;
        output_dict_named(py, &out, &self.names)
    }
}

/// Every file loading the scene reads (see `caustica::scene::build::scene_files`).
#[pyfunction]
#[pyo3(signature = (path, xml=None, defines=Vec::new(), file_root=None))]
fn scene_files(
    py: Python<'_>,
    path: PathBuf,
    xml: Option<String>,
    defines: Vec<(String, String)>,
    file_root: Option<PathBuf>,
) -> PyResult<Vec<PathBuf>> {
    let opts = LoadOptions { params: defines, file_root, ..Default::default() };
    caustica::scene::build::scene_files(&path, xml.as_deref(), &opts).map_err(|e| scene_error(py, &e))
}

/// `image` (float32 (H, W, 3), linear RGB) as PNG bytes: clamped, sRGB-encoded.
#[pyfunction]
fn encode_png<'py>(py: Python<'py>, image: numpy::PyReadonlyArray3<'py, f32>) -> PyResult<Bound<'py, PyBytes>> {
    let a = image.as_array();
    let (h, w, c) = a.dim();
    if c != 3 {
        return Err(PyValueError::new_err(format!("an image has 3 channels, not {c}")));
    }
    let pixels = a
        .outer_iter()
        .flat_map(|row| row.outer_iter().map(|p| caustica::math::Rgb::new(p[0], p[1], p[2])).collect::<Vec<_>>())
        .collect();
    let img = Image { width: w as u32, height: h as u32, pixels };
    let bytes = caustica::image_io::encode_png(&img).map_err(PyValueError::new_err)?;
    Ok(PyBytes::new(py, &bytes))
}

/// The built-in scene's XML text.
#[pyfunction]
fn builtin_scene() -> &'static str {
    caustica::BUILTIN_SCENE
}

/// Whether `path` names an existing file (for telling paths from XML text).
#[pyfunction]
fn is_file(path: PathBuf) -> bool {
    Path::new(&path).is_file()
}

/// The native module.
#[pymodule]
fn _caustica(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<NativeScene>()?;
    m.add_class::<NativeMerger>()?;
    m.add_function(wrap_pyfunction!(scene_files, m)?)?;
    m.add_function(wrap_pyfunction!(encode_png, m)?)?;
    m.add("SceneError", m.py().get_type::<CausticaSceneError>())?;
    m.add_function(wrap_pyfunction!(builtin_scene, m)?)?;
    m.add_function(wrap_pyfunction!(is_file, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
