//! The library's front door, which the command line and the Python package are thin layers
//! over: load a scene (a file, or XML text with `$name` defaults), choose the integrator and
//! set any of its parameters by name, render within a budget under a progress/cancel control
//! that can see the image between passes, and take the image and its AOVs as float buffers.
//!
//! ```no_run
//! use caustica::render::{Budget, Silent};
//! use caustica::session::{RenderSettings, Session};
//! use caustica::scene::build::LoadOptions;
//!
//! let mut session = Session::load_file("scene.xml".as_ref(), &LoadOptions::default())?;
//! session.set_integrator("photonmapper")?;
//! session.set_param("photons_per_pass", "200000")?;
//! let settings = RenderSettings { budget: Budget::seconds(10.0), ..Default::default() };
//! let out = session.render(&settings, &Silent);
//! let rgb = out.image(); // linear RGB, row-major, top row first
//! # Ok::<(), caustica::scene::SceneError>(())
//! ```

use std::ops::Range;
use std::path::Path;

use crate::film::Film;
use crate::image_io::Image;
use crate::integrator::guides::Guides;
use crate::integrator::{Aov, Integrator};
use crate::passes::{self, PassBatch};
use crate::render::{Budget, RenderControl, RenderJob, RenderOutput, with_threads};
use crate::resume::{Fingerprint, RenderState, StateKey};
use crate::scene::build::{LoadOptions, LoadedScene, load_file, load_str};
use crate::scene::error::{ErrorKind, SceneError, SceneResult, SceneWarning};
use crate::scene::{IntegratorDesc, Scene};
use crate::sensor::Sensor;

/// A loaded scene ready to render, with its sensor and the integrator to use.
pub struct Session {
    scene: Scene,
    sensor: Sensor,
    desc: IntegratorDesc,
    integrator: Integrator,
    lenient: bool,
    aovs: Vec<Aov>,
    guides: Guides,
    load_warnings: Vec<SceneWarning>,
    integrator_warnings: Vec<SceneWarning>,
    /// Fingerprint of the scene's text and load options (see [`StateKey::scene`]).
    source: Fingerprint,
}

/// How one render runs: its budget (by default the scene's sample count), its seed (by default
/// the scene's sampler seed) and its worker threads (by default every core).
#[derive(Clone, Debug, Default)]
pub struct RenderSettings {
    pub budget: Budget,
    pub seed: Option<u64>,
    pub threads: Option<usize>,
}

impl RenderSettings {
    /// Settings from a front end's values (the command line's `--spp`, `--time`, `--seed`,
    /// `--threads`; the Python package's keywords of the same names), checked in one place so
    /// that both refuse the same values with the same words: a sample count or thread count
    /// of 0, and a time that is not a positive number of seconds, are errors (never quietly
    /// raised to a minimum). With neither `spp` nor `time` the scene's sample count applies.
    pub fn checked(
        spp: Option<u32>,
        time: Option<f64>,
        seed: Option<u64>,
        threads: Option<usize>,
    ) -> Result<RenderSettings, String> {
        if spp == Some(0) {
            return Err("spp must be at least 1, not 0".into());
        }
        let time = match time {
            None => None,
            Some(t) => match std::time::Duration::try_from_secs_f64(t) {
                Ok(d) if t > 0.0 => Some(d),
                // negative, zero, NaN, infinite, or beyond what a duration holds
                _ => return Err(format!("time must be a positive number of seconds, not {t}")),
            },
        };
        if threads == Some(0) {
            return Err("threads must be at least 1, not 0".into());
        }
        let budget = Budget { samples: spp, time };
        Ok(RenderSettings { budget, seed, threads })
    }
}

/// What a render will need beyond the scene, in bytes ([`Session::memory_estimate`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MemoryEstimate {
    /// The film, with its tiles in flight.
    pub film: u64,
    /// The integrator's photon maps (photon mappers), 0 for others.
    pub photon_maps: u64,
    /// An iteration's light vertices and merge maps and a pass's lens splats (`vcm`, `bdpt`), 0
    /// for others.
    pub light_paths: u64,
}

impl MemoryEstimate {
    /// All of it.
    pub fn total(&self) -> u64 {
        self.film + self.photon_maps + self.light_paths
    }
}

impl Session {
    /// Loads a Mitsuba scene file and builds its integrator. Errors carry `file:line:col`.
    pub fn load_file(path: &Path, opts: &LoadOptions) -> SceneResult<Session> {
        Session::from_loaded(load_file(path, opts)?, opts)
    }

    /// Loads scene XML text as if it were the file `path` (relative file names resolve against
    /// its folder).
    pub fn load_str(xml: &str, path: &Path, opts: &LoadOptions) -> SceneResult<Session> {
        Session::from_loaded(load_str(xml, path, opts)?, opts)
    }

    /// A session over a scene loaded with `opts`.
    pub fn from_loaded(loaded: LoadedScene, opts: &LoadOptions) -> SceneResult<Session> {
        let LoadedScene { scene, sensor, integrator: desc, warnings, source, files } = loaded;
        let lenient = opts.lenient;
        let (integrator, integrator_warnings) = build_for(&desc, lenient, &scene, &sensor)?;
        Ok(Session {
            scene,
            sensor,
            desc,
            integrator,
            lenient,
            aovs: Vec::new(),
            guides: Guides::default(),
            load_warnings: warnings,
            integrator_warnings,
            source: source_fingerprint(&source.text, &files, opts),
        })
    }

    /// The scene: geometry, materials, emitters.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The sensor: camera, film size and filter, sampler.
    pub fn sensor(&self) -> &Sensor {
        &self.sensor
    }

    /// The integrator as configured now.
    pub fn integrator(&self) -> &Integrator {
        &self.integrator
    }

    /// The integrator's description (plugin and parameters as given).
    pub fn integrator_desc(&self) -> &IntegratorDesc {
        &self.desc
    }

    /// What loading and building the integrator had to say (unsupported parameters under
    /// `lenient`, parameters dropped when the integrator was replaced, clamped colours).
    pub fn warnings(&self) -> impl Iterator<Item = &SceneWarning> {
        self.load_warnings.iter().chain(&self.integrator_warnings)
    }

    fn rebuild(&mut self, desc: IntegratorDesc) -> SceneResult<()> {
        let (mut integrator, warnings) = build_for(&desc, self.lenient, &self.scene, &self.sensor)?;
        // AOVs were checked when they were set; a new integrator without them drops them
        if integrator.set_aovs(&self.aovs, self.guides).is_err() {
            self.aovs.clear();
            self.guides = Guides::default();
        }
        self.integrator = integrator;
        self.integrator_warnings = warnings;
        self.desc = desc;
        Ok(())
    }

    /// Replaces the integrator's plugin (`path`, `ptracer`, `photonmapper`, `sppm`, …), keeping
    /// the parameters the new one takes; the others are dropped with a warning. A wrapper such
    /// as `moment` keeps wrapping the new plugin.
    pub fn set_integrator(&mut self, plugin: &str) -> SceneResult<()> {
        let mut desc = self.desc.clone();
        desc.set_plugin(plugin);
        self.rebuild(desc)
    }

    /// Sets an integrator parameter from text (`"2000000"`, `"0.5"`, `"true"`, `"cone"`),
    /// checked as in a scene file; errors point at `--param name=value`.
    pub fn set_param(&mut self, name: &str, value: &str) -> SceneResult<()> {
        let mut desc = self.desc.clone();
        desc.set_param(name, value)?;
        self.rebuild(desc)
    }

    /// Asks for extra output layers by name: the denoising guides `albedo` and `normal`
    /// (every integrator but `moment`; [`crate::integrator::guides`]) and the photon mapper's
    /// `direct`, `caustic`, `indirect` and `photons`. The photon mapper's come first, then the
    /// guides, whatever the order asked.
    pub fn set_aovs(&mut self, names: &[&str]) -> Result<(), String> {
        let mut aovs = Vec::new();
        let mut guides = Guides::default();
        for n in names {
            match n.trim() {
                "albedo" => guides.albedo = true,
                "normal" => guides.normal = true,
                _ => {
                    let a = Aov::from_name(n).ok_or_else(|| {
                        format!("unknown AOV '{n}' (use albedo, normal, direct, caustic, indirect, photons)")
                    })?;
                    if !aovs.contains(&a) {
                        aovs.push(a);
                    }
                }
            }
        }
        self.integrator.set_aovs(&aovs, guides)?;
        self.aovs = aovs;
        self.guides = guides;
        Ok(())
    }

    /// Memory the render will need beyond the scene, by part. Cost: O(1), or in media for
    /// `vcm` and `bdpt` a pilot of light paths ([`crate::integrator::vcm::memory_estimate`]).
    pub fn memory_estimate(&self) -> MemoryEstimate {
        let (w, h) = self.sensor.resolution();
        let film = Film::memory_estimate(w, h, self.integrator.layer_names().len());
        let light_paths = match &self.integrator {
            Integrator::Vcm(c) => crate::integrator::vcm::memory_estimate(c, &self.scene, &self.sensor),
            _ => 0,
        };
        MemoryEstimate { film: film + film / 2, photon_maps: self.integrator.memory_estimate(), light_paths }
    }

    /// Renders. Blocks until the budget is spent or `control` cancels; the output says which.
    /// The states `control` asks for ([`RenderControl::checkpoint_due`]) carry this session's
    /// [`StateKey`].
    pub fn render(&self, settings: &RenderSettings, control: &dyn RenderControl) -> RenderOutput {
        self.render_job(settings, None, control)
    }

    /// Continues the render `state` was taken from (see [`crate::resume`]): with the same
    /// budget and seed, the image is the one an uninterrupted render gives, bit for bit. The
    /// budget is the whole render's (a state that already holds it renders nothing more); the
    /// seed is the state's. A state of another scene, integrator or seed is refused.
    pub fn resume(
        &self,
        settings: &RenderSettings,
        state: RenderState,
        control: &dyn RenderControl,
    ) -> Result<RenderOutput, String> {
        let seed = settings.seed.unwrap_or(state.key.seed);
        let mine = self.state_key(seed);
        let theirs = &state.key;
        if theirs.scene != mine.scene {
            return Err("the state belongs to another scene (its file, the files it names, -D values, resolution \
                        or filter differ)"
                .into());
        }
        if theirs.integrator != mine.integrator {
            return Err(format!(
                "the state belongs to a render with '{}', this one uses '{}'",
                theirs.integrator, mine.integrator
            ));
        }
        if theirs.config != mine.config {
            return Err(format!("the state belongs to a render with other '{}' parameters or AOVs", mine.integrator));
        }
        if theirs.seed != mine.seed {
            return Err(format!("the state belongs to a render with seed {}, not {}", theirs.seed, mine.seed));
        }
        self.integrator.check_state(&state, &self.sensor)?;
        let settings = RenderSettings { seed: Some(seed), ..settings.clone() };
        Ok(self.render_job(&settings, Some(state), control))
    }

    fn render_job(
        &self,
        settings: &RenderSettings,
        state: Option<RenderState>,
        control: &dyn RenderControl,
    ) -> RenderOutput {
        let seed = settings.seed.unwrap_or(self.sensor.seed);
        let job = RenderJob {
            budget: settings.budget.or_samples(self.sensor.spp),
            seed,
            threads: settings.threads,
            resume: state.map(std::sync::Arc::new),
        };
        let stamped = Stamped { inner: control, session: self, seed };
        self.integrator.render(&self.scene, &self.sensor, &job, &stamped)
    }

    /// The key of this session's render with `seed`: what its states carry.
    pub fn state_key(&self, seed: u64) -> StateKey {
        let mut config = Fingerprint::default();
        config.add(format!("{:?}", self.integrator).as_bytes());
        StateKey {
            scene: {
                let mut f = self.source;
                f.add(format!("{:?}", self.sensor).as_bytes()).value()
            },
            integrator: self.integrator.name().to_string(),
            config: config.value(),
            seed,
        }
    }

    /// Reads a state [`RenderState::to_bytes`] wrote, for this session's film (its key is
    /// checked when the render resumes).
    pub fn state_from_bytes(&self, bytes: &[u8]) -> Result<RenderState, String> {
        RenderState::from_bytes(bytes, &self.sensor.film(self.integrator.layer_names().len()))
    }
}

/// The caller's control, with each state it asks for stamped with the session's key (made
/// only when a state is).
struct Stamped<'a> {
    inner: &'a dyn RenderControl,
    session: &'a Session,
    seed: u64,
}

impl RenderControl for Stamped<'_> {
    fn progress(&self, stage: crate::render::Stage, done: u64, total: u64) {
        self.inner.progress(stage, done, total)
    }
    fn cancelled(&self) -> bool {
        self.inner.cancelled()
    }
    fn pass_finished(&self, film: &Film, status: &crate::render::PassStatus) {
        self.inner.pass_finished(film, status)
    }
    fn checkpoint_due(&self) -> bool {
        self.inner.checkpoint_due()
    }
    fn checkpoint(&self, state: RenderState) {
        self.inner.checkpoint(RenderState { key: self.session.state_key(self.seed), ..state })
    }
    fn checkpoint_when_stopped(&self) -> bool {
        self.inner.checkpoint_when_stopped()
    }
}

/// The fingerprint of a scene's `text` loaded with `opts`: the text, the `-D` values, and each
/// of the `files` the load read by path, size and modification time (the sensor is added by
/// [`Session::state_key`]). Cost: a metadata query per file.
fn source_fingerprint(text: &str, files: &[std::path::PathBuf], opts: &LoadOptions) -> Fingerprint {
    let mut f = Fingerprint::default();
    f.add(text.as_bytes());
    for (k, v) in &opts.params {
        f.add(k.as_bytes()).add(v.as_bytes());
    }
    for file in files {
        f.add(file.as_os_str().as_encoded_bytes());
        if let Ok(m) = std::fs::metadata(file) {
            let modified = m.modified().ok().and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok());
            f.add(&m.len().to_le_bytes()).add(&modified.map(|d| d.as_nanos()).unwrap_or(0).to_le_bytes());
        }
    }
    f
}

/// Builds the integrator `desc` describes for `scene` as `sensor` sees it: an integrator that
/// cannot render the scene (the photon mapper and participating media) is an error at the
/// integrator's place in the file (or its command-line flag).
fn build_for(
    desc: &IntegratorDesc,
    lenient: bool,
    scene: &Scene,
    sensor: &Sensor,
) -> SceneResult<(Integrator, Vec<SceneWarning>)> {
    let (integrator, warnings) = Integrator::from_desc(desc, lenient)?;
    if let Some(why) = integrator.unsupported(scene, sensor) {
        return Err(SceneError::at(ErrorKind::Unsupported, &desc.node().plugin_loc, why));
    }
    Ok((integrator, warnings))
}

/// Rendering a split render's passes on many machines ([`crate::passes`]).
impl Session {
    /// The samples per pixel of each pass of a render of `samples` (by default the scene's
    /// count), or why this integrator's passes cannot be rendered apart.
    pub fn pass_plan(&self, samples: Option<u32>) -> Result<Vec<u32>, String> {
        Ok(passes::plan(
            samples.unwrap_or(self.sensor.spp).max(1),
            passes::max_pass(&self.integrator, &self.scene, &self.sensor)?,
        ))
    }

    /// Renders passes `range` (indices into [`Session::pass_plan`]) of a render of `samples`
    /// per pixel (by default the scene's count) with `settings`' seed and threads (its budget is
    /// not used). `Ok(None)` when `control` cancels.
    pub fn render_passes(
        &self,
        samples: Option<u32>,
        range: Range<u32>,
        settings: &RenderSettings,
        control: &dyn RenderControl,
    ) -> Result<Option<PassBatch>, String> {
        self.render_prepared_passes(samples, range, settings, None, control)
    }

    /// [`Session::render_passes`] with the preparation [`Session::prepare_passes`] made (on
    /// this or any machine) instead of its own: the same passes, bit for bit.
    pub fn render_prepared_passes(
        &self,
        samples: Option<u32>,
        range: Range<u32>,
        settings: &RenderSettings,
        prepared: Option<&[u8]>,
        control: &dyn RenderControl,
    ) -> Result<Option<PassBatch>, String> {
        let samples = samples.unwrap_or(self.sensor.spp).max(1);
        let seed = settings.seed.unwrap_or(self.sensor.seed);
        with_threads(settings.threads, || {
            let (i, s, sensor) = (&self.integrator, &self.scene, &self.sensor);
            passes::render_passes(i, s, sensor, seed, samples, range, prepared, control)
        })
    }

    /// What every machine's passes of a split render of `samples` per pixel (by default the
    /// scene's count) with `settings`' seed share, made once ([`passes::prepare`]): empty
    /// bytes for integrators that need none. `Ok(None)` when cancelled.
    pub fn prepare_passes(
        &self,
        samples: Option<u32>,
        settings: &RenderSettings,
        control: &dyn RenderControl,
    ) -> Result<Option<Vec<u8>>, String> {
        let samples = samples.unwrap_or(self.sensor.spp).max(1);
        let seed = settings.seed.unwrap_or(self.sensor.seed);
        with_threads(settings.threads, || {
            passes::prepare(&self.integrator, &self.scene, &self.sensor, seed, samples, control)
        })
    }

    /// Merges batches holding every pass of one render (in any order) into the image one
    /// machine would have rendered, bit for bit.
    pub fn merge_passes(&self, batches: &[PassBatch]) -> Result<RenderOutput, String> {
        let names = self.integrator.layer_names();
        let film = self.sensor.film(names.len());
        let unit = "spp";
        if let Some(b) = batches.first() {
            if b.key.integrator != self.integrator.name() {
                return Err(format!(
                    "the batches were rendered with '{}', this session's integrator is '{}'",
                    b.key.integrator,
                    self.integrator.name()
                ));
            }
        }
        passes::merge(film, names, unit, batches)
    }

    /// Reads a batch that [`PassBatch::to_bytes`] wrote, for this session's film.
    pub fn pass_batch_from_bytes(&self, bytes: &[u8]) -> Result<PassBatch, String> {
        let film = self.sensor.film(self.integrator.layer_names().len());
        PassBatch::from_bytes(bytes, &film)
    }
}

impl RenderOutput {
    /// Image size in pixels.
    pub fn resolution(&self) -> (u32, u32) {
        (self.film.width, self.film.height)
    }

    /// The developed image (linear RGB, row-major from the top-left corner).
    pub fn image(&self) -> Image {
        self.layer(0)
    }

    /// Developed layer `i` (0 is the image; then the AOVs in [`RenderOutput::layer_names`]'s
    /// order).
    pub fn layer(&self, i: usize) -> Image {
        Image { width: self.film.width, height: self.film.height, pixels: self.film.develop(i) }
    }

    /// The AOV layers with their names.
    pub fn aovs(&self) -> Vec<(String, Image)> {
        (1..self.layer_names.len()).map(|i| (self.layer_names[i].to_string(), self.layer(i))).collect()
    }
}
