//! Integrators: how radiance for a camera ray is estimated.
//!
//! * [`path`]: unidirectional path tracing with next-event estimation and MIS, the reference
//!   every other estimator is checked against.
//!
//! Integrators are a closed set: [`IntegratorConfig`] holds what the scene file (or the command
//! line) asked for, and [`Integrator`] is that configuration prepared for a scene.

pub mod path;

pub use path::{PathConfig, PathTracer};

use crate::math::{Ray, Rgb};
use crate::sampler::Sampler;
use crate::scene::Scene;

/// The most layers (image plus AOVs) an integrator produces per sample.
pub const MAX_LAYERS: usize = 5;

/// An integrator's parameters as configured.
#[derive(Clone, Debug)]
pub enum IntegratorConfig {
    Path(PathConfig),
}

impl IntegratorConfig {
    /// Plugin name.
    pub fn name(&self) -> &'static str {
        match self {
            IntegratorConfig::Path(_) => "path",
        }
    }
}

/// Per-sample state handed to integrators: the sampler and counters.
pub struct SampleContext<'a> {
    pub sampler: &'a mut Sampler,
    /// Rays traced (camera, bounce and shadow rays).
    pub rays: u64,
}

/// An integrator prepared for one scene.
pub enum Integrator {
    Path(PathTracer),
}

impl Integrator {
    /// Prepares the configured integrator for `scene`.
    pub fn new(config: &IntegratorConfig, _scene: &Scene) -> Integrator {
        match config {
            IntegratorConfig::Path(c) => Integrator::Path(PathTracer { config: c.clone() }),
        }
    }

    /// Names of the layers [`Integrator::li`] fills: the image first, then AOVs.
    pub fn layer_names(&self) -> Vec<&'static str> {
        match self {
            Integrator::Path(_) => vec!["rgb"],
        }
    }

    /// Estimates radiance along a camera ray into `out` (one value per layer).
    #[inline]
    pub fn li(&self, scene: &Scene, ray: &Ray, ctx: &mut SampleContext, out: &mut [Rgb]) {
        match self {
            Integrator::Path(p) => out[0] = p.li(scene, ray, ctx),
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
