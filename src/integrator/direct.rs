//! Direct illumination (Mitsuba's `direct`): emission seen along the camera ray, and at the
//! first surface it hits, `emitter_samples` light samples and `bsdf_samples` BSDF samples
//! combined by multiple importance sampling (the power heuristic over both strategies' densities
//! times their counts, as Mitsuba 3 weighs them). Light that needs more than two segments from
//! the camera is not counted, so the image equals `path` with `max_depth` 2 in expectation,
//! the counts deciding only the noise, as long as `bsdf_samples` is not 0: light sampling finds
//! nothing through delta lobes, so with BSDF samples off mirrors and glass show no light (as in
//! Mitsuba).
//!
//! Cost per camera sample: one ray, plus one shadow ray per light sample and one ray per BSDF
//! sample.

use super::driver::{PixelEstimator, SampleContext};
use super::guides::Guides;
use crate::bsdf::TransportMode;
use crate::math::{Ray, Rgb};
use crate::scene::Scene;
use crate::sensor::Sensor;
use crate::transport::lighting::{Sampled, emission_weight, environment_radiance_at, sample_light};

/// Parameters of the direct-illumination integrator (Mitsuba 3's names).
#[derive(Clone, Debug)]
pub struct DirectConfig {
    /// Light samples per camera sample (`emitter_samples`).
    pub emitter_samples: u32,
    /// BSDF samples per camera sample (`bsdf_samples`).
    pub bsdf_samples: u32,
    /// Do not show emitters seen directly by the camera.
    pub hide_emitters: bool,
    /// Denoising guide layers (`albedo`, `normal`) after the integrator's own.
    pub guides: crate::integrator::guides::Guides,
}

impl Default for DirectConfig {
    fn default() -> Self {
        DirectConfig { emitter_samples: 1, bsdf_samples: 1, hide_emitters: false, guides: Guides::default() }
    }
}

/// The direct-illumination integrator.
#[derive(Clone, Debug)]
pub struct DirectIntegrator {
    pub config: DirectConfig,
}

impl DirectIntegrator {
    /// Radiance along `ray` from emitters seen directly or reached by one bounce.
    pub fn li(&self, scene: &Scene, ray: &Ray, ctx: &mut SampleContext) -> Rgb {
        let hide = self.config.hide_emitters;
        // in spectral transport hits look their colours up at the sample's wavelengths
        let wl = ctx.wavelengths();
        ctx.rays += 1;
        let Some(si) = scene.intersect(ray).map(|si| si.at_wavelengths(wl)) else {
            return if hide { Rgb::BLACK } else { environment_radiance_at(scene, ray.d, Sampled::Specular, wl) };
        };
        let mut l = Rgb::BLACK;
        if let Some((_, area)) = scene.area_emitter(&si) {
            if !hide {
                l += area.eval(&si, wl);
            }
        }
        let bsdf = scene.bsdf(&si);
        let smooth = bsdf.lobes().has_smooth();
        let (ne, nb) = (self.config.emitter_samples, self.config.bsdf_samples);
        // light sampling finds nothing through delta lobes: no samples there, and no MIS
        // against them
        let ne = if smooth { ne } else { 0 };
        let (n_light, n_bsdf) = (ne as f32, nb as f32);
        for _ in 0..ne {
            let (c, rays) = sample_light(scene, &si, ctx.sampler, n_light, n_bsdf);
            l += c / n_light;
            ctx.rays += rays;
        }
        let wi = si.wi_local();
        for _ in 0..nb {
            let Some(bs) =
                bsdf.sample(si.uv, wi, ctx.sampler.next_1d(), ctx.sampler.next_2d(), TransportMode::Radiance)
            else {
                continue;
            };
            // hero-wavelength MIS at a dispersive interface (see `PathState::wavelength_pdfs`):
            // the sample's weight over the wavelengths' mean density, which is also the density
            // emitters found along it are weighed with
            let mean = bsdf.wavelength_pdfs(si.uv, wi, &bs).map_or(1.0, |r| r.mean());
            let wo = si.sh.to_world(bs.wo);
            let sampled = if bs.delta || ne == 0 {
                Sampled::Specular
            } else {
                Sampled::Smooth { p: si.p, pdf: bs.pdf * mean, n_bsdf, n_light }
            };
            let next = si.spawn_ray(wo);
            ctx.rays += 1;
            let le = match scene.intersect(&next) {
                None => environment_radiance_at(scene, wo, sampled, wl),
                Some(h) => match scene.area_emitter(&h) {
                    Some((ei, area)) => area.eval(&h, wl) * emission_weight(scene, sampled, ei, h.p, h.sh.z),
                    None => Rgb::BLACK,
                },
            };
            l += bs.weight * le / (n_bsdf * mean);
        }
        l
    }
}

impl PixelEstimator for DirectIntegrator {
    fn layer_names(&self) -> Vec<&'static str> {
        std::iter::once("rgb").chain(self.config.guides.names()).collect()
    }

    fn guides(&self) -> crate::integrator::guides::Guides {
        self.config.guides
    }

    #[inline]
    fn estimate(&self, scene: &Scene, _sensor: &Sensor, ray: &Ray, ctx: &mut SampleContext, out: &mut [Rgb]) {
        out[0] = self.li(scene, ray, ctx);
    }
}
