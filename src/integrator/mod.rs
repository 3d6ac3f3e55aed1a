//! Integrators: each owns its render loop and fills a film within a budget.
//!
//! | plugin | entry point | what it is |
//! |---|---|---|
//! | `path` | [`driver::render`] with [`PathTracer`] | unidirectional path tracing with next-event estimation and MIS: the reference every other estimator is checked against |
//! | `direct` | [`driver::render`] with [`DirectIntegrator`] | direct illumination: light and BSDF samples at the first hit, by MIS |
//! | `volpath`, `volpathmis` | [`driver::render`] with [`VolPathTracer`] | path tracing through participating media (delta and ratio tracking, spectral MIS): the reference for media |
//! | `ptracer` | [`ptracer::render`] | light tracing: light paths connected to the lens, splatted onto the film |
//! | `photonmapper` | [`photonmapper::render`] | Jensen's two-pass photon mapping with final gathering |
//! | `sppm` | [`sppm::render`] | stochastic progressive photon mapping, which converges without tuning |
//! | `bdpt`, `vcm` | [`vcm::render`] | bidirectional path tracing, and vertex connection and merging with its subsets (`mode`) |
//!
//! [`Integrator::render`] dispatches to them. Integrators that estimate one pixel sample at a
//! time implement [`driver::PixelEstimator`] and share [`driver::render`]; the others run their
//! own passes. Every camera and light path is continued by [`crate::transport::continuation::PathState`].
//! [`Integrator::from_desc`] builds one from the scene's (or the caller's)
//! [`IntegratorDesc`](crate::scene::IntegratorDesc).

pub mod direct;
pub mod driver;
pub mod guides;
pub(crate) mod moment;
mod params;
pub mod path;
pub mod photonmapper;
pub mod ptracer;
pub mod sppm;
pub mod vcm;
pub mod volpath;

use std::time::Instant;

pub use direct::{DirectConfig, DirectIntegrator};
pub use params::SUPPORTED;
pub use path::{PathConfig, PathTracer};
pub use photonmapper::{Aov, PhotonMapper, PhotonMapperConfig};
pub use ptracer::ParticleTracerConfig;
pub use sppm::SppmConfig;
pub use vcm::{VcmConfig, VcmMode};
pub use volpath::{VolPathConfig, VolPathTracer};

use crate::render::{RenderControl, RenderJob, RenderOutput, with_threads};
use crate::scene::error::{SceneResult, SceneWarning};
use crate::scene::{IntegratorDesc, Scene};
use crate::sensor::Sensor;
use driver::PixelEstimator;

/// An integrator with its parameters (a closed set: Mitsuba's plugin name is the registry).
#[derive(Clone, Debug)]
pub enum Integrator {
    Path(PathTracer),
    Direct(DirectIntegrator),
    VolPath(VolPathTracer),
    /// Mitsuba's `moment`: a per-sample integrator (path, direct or volpath) with second-moment
    /// layers.
    Moment(Box<Integrator>),
    ParticleTracer(ParticleTracerConfig),
    PhotonMapper(PhotonMapperConfig),
    Sppm(SppmConfig),
    /// `vcm` and `bdpt`: bidirectional transport, connections and merges weighted by MIS.
    Vcm(VcmConfig),
}

impl Integrator {
    /// Builds the integrator `desc` describes, checking every parameter (see
    /// `params::build`). Returns it with the warnings building produced.
    pub fn from_desc(desc: &IntegratorDesc, lenient: bool) -> SceneResult<(Integrator, Vec<SceneWarning>)> {
        params::build(desc, lenient)
    }

    /// Plugin name.
    pub fn name(&self) -> &'static str {
        match self {
            Integrator::Path(_) => "path",
            Integrator::Direct(_) => "direct",
            Integrator::VolPath(p) => p.plugin,
            Integrator::Moment(_) => "moment",
            Integrator::ParticleTracer(_) => "ptracer",
            Integrator::PhotonMapper(_) => "photonmapper",
            Integrator::Sppm(_) => "sppm",
            Integrator::Vcm(c) => c.plugin,
        }
    }

    /// Names of the layers the integrator fills: the image first, then AOVs.
    pub fn layer_names(&self) -> Vec<&'static str> {
        match self {
            Integrator::PhotonMapper(c) => PhotonMapper::layer_names(c),
            Integrator::Moment(inner) => match inner.as_ref() {
                Integrator::Path(p) => moment::Moment(p).layer_names(),
                Integrator::Direct(p) => moment::Moment(p).layer_names(),
                Integrator::VolPath(p) => moment::Moment(p).layer_names(),
                _ => vec!["rgb"],
            },
            other => std::iter::once("rgb").chain(other.guides().names()).collect(),
        }
    }

    /// The denoising guide layers it adds.
    pub fn guides(&self) -> guides::Guides {
        match self {
            Integrator::Path(p) => p.config.guides,
            Integrator::Direct(p) => p.config.guides,
            Integrator::VolPath(p) => p.config.guides,
            Integrator::Moment(_) => guides::Guides::default(),
            Integrator::ParticleTracer(c) => c.guides,
            Integrator::PhotonMapper(c) => c.guides,
            Integrator::Sppm(c) => c.guides,
            Integrator::Vcm(c) => c.guides,
        }
    }

    /// Memory the integrator's own data will need (photon maps), in bytes.
    pub fn memory_estimate(&self) -> u64 {
        match self {
            Integrator::Path(_)
            | Integrator::Direct(_)
            | Integrator::VolPath(_)
            | Integrator::ParticleTracer(_)
            | Integrator::Vcm(_) => 0,
            Integrator::Moment(inner) => inner.memory_estimate(),
            Integrator::PhotonMapper(c) => PhotonMapper::memory_estimate(c),
            Integrator::Sppm(c) => c.memory_estimate(),
        }
    }

    /// Asks for extra output layers; an error names the integrators that have them.
    pub fn set_aovs(&mut self, aovs: &[Aov], guides: guides::Guides) -> Result<(), String> {
        match self {
            Integrator::PhotonMapper(c) => {
                c.aovs = aovs.to_vec();
                c.guides = guides;
                return Ok(());
            }
            other if !aovs.is_empty() => {
                return Err(format!(
                    "the AOVs direct, caustic, indirect and photons need the photon mapper, but the integrator is \
                     '{}' (choose photonmapper; albedo and normal come from every integrator)",
                    other.name()
                ));
            }
            Integrator::Moment(_) if guides.count() > 0 => {
                return Err("moment's layers are its image's moments; it adds no albedo or normal".into());
            }
            _ => {}
        }
        match self {
            Integrator::Path(p) => p.config.guides = guides,
            Integrator::Direct(p) => p.config.guides = guides,
            Integrator::VolPath(p) => p.config.guides = guides,
            Integrator::ParticleTracer(c) => c.guides = guides,
            Integrator::Sppm(c) => c.guides = guides,
            Integrator::Vcm(c) => c.guides = guides,
            Integrator::Moment(_) | Integrator::PhotonMapper(_) => {}
        }
        Ok(())
    }

    /// Why this integrator cannot render `scene` as `sensor` sees it, if it cannot (the photon
    /// mapper and participating media, say): refused with that reason rather than rendered by
    /// another method. Integrators that ignore media as Mitsuba's do (`path`, `ptracer`) render
    /// and say so in their notes.
    pub fn unsupported(&self, scene: &Scene, sensor: &Sensor) -> Option<String> {
        match self {
            Integrator::PhotonMapper(c) => photonmapper::unsupported(c, scene, sensor),
            Integrator::Moment(inner) => inner.unsupported(scene, sensor),
            _ => None,
        }
    }

    /// Whether `state` (a render state of this integrator's) fits a render seen by `sensor`:
    /// the film was checked when the state was read; SPPM's statistics are checked here.
    pub fn check_state(&self, state: &crate::resume::RenderState, sensor: &Sensor) -> Result<(), String> {
        let (w, h) = sensor.resolution();
        match self {
            Integrator::Sppm(_) => sppm::check_state(&state.extra, w as usize * h as usize),
            _ if !state.extra.is_empty() => Err(format!("the state holds data {} does not keep", self.name())),
            _ => Ok(()),
        }
    }

    /// Renders `scene` as `sensor` sees it, within `job`'s budget (by default the sensor's
    /// sample count), on `job.threads` workers.
    pub fn render(&self, scene: &Scene, sensor: &Sensor, job: &RenderJob, control: &dyn RenderControl) -> RenderOutput {
        let mut out = with_threads(job.threads, || {
            let (mut out, cuts) =
                crate::transport::event_limit::counting_cuts(|| self.render_inner(scene, sensor, job, control));
            out.cut_paths += cuts;
            out
        });
        out.notes.extend(crate::transport::event_limit::note(out.cut_paths));
        let inner = match self {
            Integrator::Moment(inner) => inner.as_ref(),
            other => other,
        };
        if matches!(inner, Integrator::Path(_) | Integrator::Direct(_) | Integrator::ParticleTracer(_))
            && scene.has_media()
        {
            out.notes.push(format!(
                "{} ignores participating media, as Mitsuba's does; volpath and sppm render them",
                inner.name()
            ));
        }
        out
    }

    fn render_inner(
        &self,
        scene: &Scene,
        sensor: &Sensor,
        job: &RenderJob,
        control: &dyn RenderControl,
    ) -> RenderOutput {
        match self {
            Integrator::Path(p) => driver::render(p, scene, sensor, job, control, Instant::now()),
            Integrator::Direct(p) => driver::render(p, scene, sensor, job, control, Instant::now()),
            Integrator::VolPath(p) => driver::render(p, scene, sensor, job, control, Instant::now()),
            Integrator::Moment(inner) => match inner.as_ref() {
                Integrator::Path(p) => driver::render(&moment::Moment(p), scene, sensor, job, control, Instant::now()),
                Integrator::Direct(p) => {
                    driver::render(&moment::Moment(p), scene, sensor, job, control, Instant::now())
                }
                Integrator::VolPath(p) => {
                    driver::render(&moment::Moment(p), scene, sensor, job, control, Instant::now())
                }
                // the builder wraps nothing else
                other => other.render_inner(scene, sensor, job, control),
            },
            Integrator::ParticleTracer(c) => ptracer::render(c, scene, sensor, job, control),
            Integrator::PhotonMapper(c) => photonmapper::render(c, scene, sensor, job, control),
            Integrator::Sppm(c) => sppm::render(c, scene, sensor, job, control),
            Integrator::Vcm(c) => vcm::render(c, scene, sensor, job, control),
        }
    }
}
