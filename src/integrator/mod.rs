//! Integrators: how radiance for a camera ray is estimated.
//!
//! * [`path`]: unidirectional path tracing with next-event estimation and MIS, the reference
//!   every other estimator is checked against.
//! * [`photonmapper`]: Jensen's two-pass photon mapping with final gathering.
//! * [`sppm`]: stochastic progressive photon mapping, which converges without tuning.
//!
//! Integrators are a closed set: [`IntegratorConfig`] holds what the scene file (or the command
//! line) asked for, and [`Integrator`] is that configuration prepared for a scene.

pub mod lighting;
pub mod path;
pub mod photonmapper;
pub mod sppm;

pub use path::{PathConfig, PathTracer};
pub use photonmapper::{Aov, PhotonMapper, PhotonMapperConfig};
pub use sppm::SppmConfig;

use crate::math::{Ray, Rgb};
use crate::render::RenderControl;
use crate::sampler::Sampler;
use crate::scene::Scene;

/// The most layers (image plus AOVs) an integrator produces per sample.
pub const MAX_LAYERS: usize = 5;

/// An integrator's parameters as configured.
#[derive(Clone, Debug)]
pub enum IntegratorConfig {
    Path(PathConfig),
    PhotonMapper(PhotonMapperConfig),
    Sppm(SppmConfig),
}

impl IntegratorConfig {
    /// Plugin name.
    pub fn name(&self) -> &'static str {
        match self {
            IntegratorConfig::Path(_) => "path",
            IntegratorConfig::PhotonMapper(_) => "photonmapper",
            IntegratorConfig::Sppm(_) => "sppm",
        }
    }

    /// Names of the layers the integrator fills: the image first, then AOVs.
    pub fn layer_names(&self) -> Vec<&'static str> {
        match self {
            IntegratorConfig::Path(_) | IntegratorConfig::Sppm(_) => vec!["rgb"],
            IntegratorConfig::PhotonMapper(c) => PhotonMapper::layer_names(c),
        }
    }

    /// Memory the integrator's own data will need (photon maps), in bytes.
    pub fn memory_estimate(&self) -> u64 {
        match self {
            IntegratorConfig::Path(_) => 0,
            IntegratorConfig::PhotonMapper(c) => PhotonMapper::memory_estimate(c),
            IntegratorConfig::Sppm(c) => c.memory_estimate(),
        }
    }
}

/// Per-sample state handed to integrators: the sampler and counters.
pub struct SampleContext<'a> {
    pub sampler: &'a mut Sampler,
    /// Rays traced (camera, bounce and shadow rays).
    pub rays: u64,
    /// Index of the current camera sample within its pixel.
    pub sample_index: u32,
}

/// An integrator prepared for one scene.
pub enum Integrator {
    Path(PathTracer),
    PhotonMapper(Box<PhotonMapper>),
}

impl Integrator {
    /// Prepares the configured integrator for `scene` (traces photon maps, for the photon
    /// mapper, with `seed`, and spreads its per-pixel budgets over `spp` camera samples).
    /// `None` when `control` cancels.
    pub fn prepare(
        config: &IntegratorConfig,
        scene: &Scene,
        seed: u64,
        spp: u32,
        control: &dyn RenderControl,
    ) -> Option<Integrator> {
        Some(match config {
            IntegratorConfig::Path(c) => Integrator::Path(PathTracer { config: c.clone() }),
            IntegratorConfig::PhotonMapper(c) => {
                Integrator::PhotonMapper(Box::new(PhotonMapper::prepare(c, scene, seed, spp, control)?))
            }
            // SPPM has its own driver (crate::render::render dispatches to it); as a per-sample
            // integrator it is a path tracer
            IntegratorConfig::Sppm(c) => Integrator::Path(PathTracer {
                config: PathConfig { max_depth: c.max_depth, rr_depth: c.rr_depth, hide_emitters: c.hide_emitters },
            }),
        })
    }

    /// One-line summaries of what preparation built.
    pub fn notes(&self) -> Vec<String> {
        match self {
            Integrator::Path(_) => Vec::new(),
            Integrator::PhotonMapper(p) => p.notes(),
        }
    }

    /// Estimates radiance along a camera ray into `out` (one value per layer).
    #[inline]
    pub fn li(&self, scene: &Scene, ray: &Ray, ctx: &mut SampleContext, out: &mut [Rgb]) {
        match self {
            Integrator::Path(p) => out[0] = p.li(scene, ray, ctx),
            Integrator::PhotonMapper(p) => p.li(scene, ray, ctx, out),
        }
    }
}

/// Balance of two sampling densities by the power heuristic (β = 2).
#[inline]
pub fn mis_power(a: f32, b: f32) -> f32 {
    let (a2, b2) = (a * a, b * b);
    if a2 + b2 > 0.0 && (a2 + b2).is_finite() {
        a2 / (a2 + b2)
    } else if a > b {
        1.0
    } else {
        0.0
    }
}
