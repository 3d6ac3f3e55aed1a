//! Jensen's two-pass photon mapper.
//!
//! Pass 1 traces photons into a global and a caustic map ([`crate::photon::trace`]) and
//! precomputes irradiance at a quarter of the global photons. Pass 2 traces camera paths:
//! through mirrors and glass, and through glossy surfaces (with light sampling and MIS), to
//! the first surface with a diffuse lobe. There:
//!
//! * **direct light** comes from light sampling with shadow rays, MIS-weighted against the
//!   final-gather rays that hit emitters;
//! * **caustics** come from the caustic map's radiance estimate;
//! * **indirect light** comes from final gathering: BSDF-sampled rays whose first diffuse hit
//!   reads the precomputed irradiance (or, for non-Lambertian surfaces, a full radiance
//!   estimate of both maps). With `final_gather` off the global map is read at the first hit.
//!
//! Light, gather and caustic samples are per-pixel budgets spread over the pixel's camera
//! samples (at least one sample every few camera samples, each weighted so the estimate stays
//! unbiased), so quality does not collapse, nor cost explode, with the scene's sample count.

mod shade;

use std::time::Instant;

use super::driver::{self, PixelEstimator, SampleContext};
use crate::math::{Ray, Rgb};
use crate::photon::record::MAX_RECORDED_DEPTH;
use crate::photon::{IrradianceCache, KernelFilter, Lookup, PhotonMaps, TraceSettings, trace_photons};
use crate::render::{RenderControl, RenderJob, RenderOutput};
use crate::scene::Scene;
use crate::sensor::Sensor;

/// Extra outputs of the photon mapper.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Aov {
    /// Emission seen directly and direct light at the first diffuse vertex.
    Direct,
    /// The caustic map's estimate.
    Caustic,
    /// Final gathering (or the global map).
    Indirect,
    /// The photon maps' photons drawn as points on the visible surfaces (white: global,
    /// yellow: caustic).
    Photons,
}

impl Aov {
    /// Parses an AOV name.
    pub fn from_name(s: &str) -> Option<Aov> {
        Some(match s.trim() {
            "direct" => Aov::Direct,
            "caustic" => Aov::Caustic,
            "indirect" => Aov::Indirect,
            "photons" => Aov::Photons,
            _ => return None,
        })
    }

    /// The layer name.
    pub fn name(&self) -> &'static str {
        match self {
            Aov::Direct => "direct",
            Aov::Caustic => "caustic",
            Aov::Indirect => "indirect",
            Aov::Photons => "photons",
        }
    }
}

/// Parameters of the photon mapper (Mitsuba 0.6's names in brackets).
#[derive(Clone, Debug)]
pub struct PhotonMapperConfig {
    /// Photons stored in the global map (`globalPhotons`).
    pub global_photons: usize,
    /// Photons stored in the caustic map (`causticPhotons`).
    pub caustic_photons: usize,
    /// Largest global lookup radius, relative to the scene's bounding-sphere radius
    /// (`globalLookupRadius`).
    pub global_radius: f32,
    /// Largest caustic lookup radius, relative likewise (`causticLookupRadius`).
    pub caustic_radius: f32,
    /// Photons per radiance estimate (`lookupSize`).
    pub lookup_size: usize,
    /// Shadow rays per pixel for direct light (`directSamples`).
    pub direct_samples: u32,
    /// Camera-path splits at the first glossy surface, per pixel, at least one per camera
    /// sample (`glossySamples`).
    pub glossy_samples: u32,
    /// Final-gather rays per pixel (`gather_samples`).
    pub gather_samples: u32,
    /// Caustic-map estimates per pixel.
    pub caustic_samples: u32,
    /// Longest path in segments (`maxDepth`, −1: unlimited).
    pub max_depth: i32,
    /// Depth from which Russian roulette ends camera paths (`rrDepth`).
    pub rr_depth: i32,
    /// Distance weighting of photons (`filter`: none, cone, gaussian, epanechnikov).
    pub filter: KernelFilter,
    /// Gather indirect light with rays (true) or read the global map at the first hit.
    pub final_gather: bool,
    /// Photons whose normal makes a smaller cosine than this with the query normal are
    /// ignored (`normal_threshold`).
    pub normal_threshold: f32,
    pub hide_emitters: bool,
    /// Extra output layers.
    pub aovs: Vec<Aov>,
}

impl Default for PhotonMapperConfig {
    fn default() -> Self {
        PhotonMapperConfig {
            global_photons: 500_000,
            caustic_photons: 500_000,
            global_radius: 0.05,
            caustic_radius: 0.0125,
            lookup_size: 100,
            direct_samples: 64,
            glossy_samples: 16,
            gather_samples: 256,
            caustic_samples: 16,
            max_depth: -1,
            rr_depth: 5,
            filter: KernelFilter::Cone { k: 1.1 },
            final_gather: true,
            normal_threshold: 0.9,
            hide_emitters: false,
            aovs: Vec::new(),
        }
    }
}

/// How many samples of a per-pixel budget each camera sample takes: `mean` on average.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Budget {
    pub mean: f32,
    per_pixel: u64,
    spp: u64,
}

impl Budget {
    fn new(per_pixel: u32, spp: u32) -> Budget {
        let spp = spp.max(1);
        Budget { mean: per_pixel as f32 / spp as f32, per_pixel: per_pixel as u64, spp: spp as u64 }
    }

    /// How many samples camera sample `s` of a pixel takes: `⌊(s+1)·mean⌋ − ⌊s·mean⌋`, so that
    /// consecutive camera samples share the budget exactly (no count noise), `mean` on
    /// average. Any fixed choice is unbiased because a pixel's camera samples are exchangeable.
    #[inline]
    pub fn count(&self, s: u32) -> u32 {
        let s = s as u64;
        ((s + 1) * self.per_pixel / self.spp - s * self.per_pixel / self.spp) as u32
    }
}

/// The photon mapper prepared for a scene.
pub struct PhotonMapper {
    pub config: PhotonMapperConfig,
    pub maps: PhotonMaps,
    pub(crate) irradiance: IrradianceCache,
    pub(crate) global_lookup: Lookup,
    pub(crate) caustic_lookup: Lookup,
    pub(crate) direct: Budget,
    pub(crate) gather: Budget,
    pub(crate) caustic: Budget,
    pub(crate) glossy: Budget,
    /// Photon depth cap for `max_depth` (`u32::MAX` when unlimited).
    pub(crate) depth_limit: u32,
    /// Per shape: smaller than the global lookup radius (bounding-sphere radius below it), so
    /// that no photon estimate on it can have a disc that lies on the surface.
    pub(crate) small_shapes: Vec<bool>,
}

/// Levels of depth-resolved precomputed irradiance kept for a finite `max_depth`: one per
/// photon depth that photon tracing can store (up to `max_depth − 1`), so that the top level
/// holds every photon and each lower one exactly the photons a shorter path may use. Beyond
/// the depths a record can tell apart, one level (all photons).
fn irradiance_levels(max_depth: i32) -> usize {
    if !(0..=MAX_RECORDED_DEPTH as i32 + 1).contains(&max_depth) { 1 } else { (max_depth - 1).max(1) as usize }
}

/// Renders with the photon mapper: traces the maps with the job's seed, then samples the image
/// through the shared driver, the per-pixel budgets spread over the job's sample count (the
/// sensor's when the budget is only a time).
pub fn render(
    config: &PhotonMapperConfig,
    scene: &Scene,
    sensor: &Sensor,
    job: &RenderJob,
    control: &dyn RenderControl,
) -> RenderOutput {
    let start = Instant::now();
    let spp = job.budget.samples.unwrap_or(sensor.spp).max(1);
    let Some(pm) = PhotonMapper::prepare(config, scene, sensor, job.seed, spp, control) else {
        let names = PhotonMapper::layer_names(config);
        let mut out = RenderOutput::empty(sensor.film(names.len()), names, "spp");
        out.interrupted = true;
        out.elapsed = start.elapsed();
        return out;
    };
    let prepare_time = start.elapsed();
    let mut out = driver::render(&pm, scene, sensor, job, control, start);
    out.prepare_time = prepare_time;
    out.photons = pm.maps.global_emitted + pm.maps.caustic_emitted;
    out.notes = pm.notes();
    out
}

impl PixelEstimator for PhotonMapper {
    fn layer_names(&self) -> Vec<&'static str> {
        PhotonMapper::layer_names(&self.config)
    }

    #[inline]
    fn estimate(&self, scene: &Scene, sensor: &Sensor, ray: &Ray, ctx: &mut SampleContext, out: &mut [Rgb]) {
        self.li(scene, sensor, ray, ctx, out);
    }
}

impl PhotonMapper {
    /// Traces the photon maps and precomputes irradiance. `None` when cancelled.
    pub fn prepare(
        config: &PhotonMapperConfig,
        scene: &Scene,
        sensor: &Sensor,
        seed: u64,
        spp: u32,
        control: &dyn RenderControl,
    ) -> Option<PhotonMapper> {
        let (_, radius) = scene.bounds().bounding_sphere();
        let radius = radius.max(1e-6);
        let depth_limit = if config.max_depth < 0 { u32::MAX } else { config.max_depth as u32 };
        let settings = TraceSettings {
            global_photons: config.global_photons,
            caustic_photons: config.caustic_photons,
            // a photon of k segments ends camera paths of at least k + 1
            max_segments: (config.max_depth >= 0).then(|| (config.max_depth - 1).max(0) as u32),
            seed,
            sampler: sensor.sampler,
            max_emit_factor: 64,
        };
        let maps = trace_photons(scene, &settings, control)?;
        let global_lookup = Lookup {
            k: config.lookup_size.max(1),
            r_max: config.global_radius * radius,
            filter: config.filter,
            normal_threshold: config.normal_threshold,
            min_depth: 1,
            max_depth: u32::MAX,
        };
        let caustic_lookup = Lookup { r_max: config.caustic_radius * radius, ..global_lookup };
        let levels = irradiance_levels(config.max_depth);
        let irradiance = IrradianceCache::build(
            &maps.global,
            &maps.caustic,
            4,
            levels,
            &global_lookup,
            &caustic_lookup,
            |p, n, d, r| shade::probe_edge(scene, p, n, d, r),
        );
        let small_shapes = scene.shapes.iter().map(|s| s.bounds().bounding_sphere().1 < global_lookup.r_max).collect();
        Some(PhotonMapper {
            small_shapes,
            config: config.clone(),
            maps,
            irradiance,
            global_lookup,
            caustic_lookup,
            direct: Budget::new(config.direct_samples, spp),
            gather: Budget::new(if config.final_gather { config.gather_samples } else { 0 }, spp),
            caustic: Budget::new(config.caustic_samples, spp),
            // a path always continues at a glossy surface: at least one split per camera sample
            glossy: Budget::new(config.glossy_samples.max(spp), spp),
            depth_limit,
        })
    }

    /// Summaries of the photon maps for the log.
    pub fn notes(&self) -> Vec<String> {
        let m = &self.maps;
        let mib = |b: usize| b as f64 / (1 << 20) as f64;
        vec![format!(
            "photon maps: {} global ({} emitted), {} caustic ({} emitted), {} irradiance points, {:.1} MiB",
            m.global.len(),
            m.global_emitted,
            m.caustic.len(),
            m.caustic_emitted,
            self.irradiance.len(),
            mib(m.global.memory() + m.caustic.memory() + self.irradiance.memory())
        )]
    }

    /// Names of the output layers.
    pub fn layer_names(config: &PhotonMapperConfig) -> Vec<&'static str> {
        std::iter::once("rgb").chain(config.aovs.iter().map(|a| a.name())).collect()
    }

    /// Memory the photon maps will need, in bytes (records, trees and precomputed irradiance).
    pub fn memory_estimate(config: &PhotonMapperConfig) -> u64 {
        let photons = (config.global_photons + config.caustic_photons) as u64;
        // 20-byte records, 12 bytes of positions, 44 bytes while tracing, and the irradiance
        let levels = irradiance_levels(config.max_depth) as u64;
        photons * (20 + 12 + 44) + config.global_photons as u64 / 4 * (12 + 12 + 12 * levels)
    }
}

#[cfg(test)]
mod tests;
