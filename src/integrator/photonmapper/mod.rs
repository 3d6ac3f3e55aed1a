//! Jensen's photon mapper: a global and a caustic photon map, final gathering, and direct light
//! by shadow rays.
//!
//! Camera paths are traced through mirrors, glass and glossy surfaces to the first surface with
//! a diffuse part ([`crate::bsdf::Part`]). There:
//!
//! * **direct light** comes from light sampling with shadow rays, MIS-weighted against the
//!   final-gather rays that hit emitters;
//! * **caustics** come from the caustic map's radiance estimate;
//! * **indirect light** comes from final gathering: rays sampling the diffuse part, whose first
//!   hit on a surface with a diffuse part reads both maps there (or, for hits closer than the
//!   lookup radius `r`, whose disc reaches over the edge between the two surfaces, lights one
//!   more bounce by sampling, with probability `1 − t/r` at distance `t`). With `final_gather`
//!   off the global map is read at the first hit.
//! * the BSDF's **rest** (a plastic's coating, a glossy lobe) is followed by sampling, with
//!   light sampling for its glossy lobes.
//!
//! Light that a chain of mirror, glass or glossy bounces carries from a light onto the diffuse
//! surface is split between the caustic map and final gathering by the chain's caustic weight
//! (1 through mirrors and glass, falling smoothly with roughness: see
//! [`crate::bsdf::caustic_weight`]); photon tracing splits its photons between the maps by the
//! same weight, so together they count every path once.
//!
//! Two ways to render ([`progressive`]):
//!
//! * **progressive** (the default): each pass traces fresh photons, estimates with radii that
//!   shrink by Knaus and Zwicker's rule from starting radii set by the first pass's photon
//!   density, and adds its samples to the image. The bias of every photon estimate vanishes as
//!   passes accumulate, and every per-pixel count (shadow rays, gather rays, caustic estimates)
//!   grows with them: the image converges, and `--time` keeps improving it.
//! * **one-shot** (`progressive = false`): Jensen's method as a quick preview: one pair of maps
//!   of `global_photons` / `caustic_photons` stored photons, `lookup_size`-nearest estimates with
//!   the angular-sector edge correction, irradiance precomputed at a quarter of the global
//!   photons (Christensen), and per-pixel budgets spread over the camera samples.

mod lookup;
pub mod progressive;
mod shade;

use std::borrow::Cow;
use std::time::Instant;

use super::driver::{self, PixelEstimator, SampleContext};
use crate::math::{Ray, Rgb};
use crate::photon::{IrradianceCache, KernelFilter, Lookup, PhotonMaps, TraceSettings, trace_photons};
use crate::render::{RenderControl, RenderJob, RenderOutput, Stage};
use crate::sampler::SamplerKind;
use crate::scene::Scene;
use crate::sensor::Sensor;
use crate::spectral::wavelengths::SampledWavelengths;

pub(crate) use lookup::Lookups;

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
    /// Progressive passes (true, the default) or Jensen's one-shot maps.
    pub progressive: bool,
    /// Progressive: global photons emitted per pass.
    pub photons_per_pass: usize,
    /// Progressive: caustic photons emitted per pass (aimed at the shapes that focus light).
    pub caustic_photons_per_pass: usize,
    /// Progressive: camera samples per pixel per pass.
    pub spp_per_pass: u32,
    /// Progressive: final-gather rays per pixel per pass (spread over the pass's samples).
    pub gather_rays: u32,
    /// Progressive: shadow rays per pixel per pass at the first diffuse vertex.
    pub shadow_rays: u32,
    /// Progressive: caustic-map estimates per pixel per pass.
    pub caustic_lookups: u32,
    /// Progressive: Knaus and Zwicker's α in (0, 1): radii² shrink by `(i + α)/(i + 1)` at pass
    /// `i`, so the bias falls as `i^(α−1)` and the variance as `i^(−α)`.
    pub alpha: f32,
    /// One-shot: photons stored in the global map (`globalPhotons`).
    pub global_photons: usize,
    /// One-shot: photons stored in the caustic map (`causticPhotons`).
    pub caustic_photons: usize,
    /// One-shot: largest global lookup radius, relative to the scene's bounding-sphere radius
    /// (`globalLookupRadius`).
    pub global_radius: f32,
    /// One-shot: largest caustic lookup radius, relative likewise (`causticLookupRadius`).
    pub caustic_radius: f32,
    /// Photons per radiance estimate (`lookupSize`); progressive mode sets its starting radii
    /// to hold this many photons of the first pass. `None`: 100 one-shot, 32 progressive.
    pub lookup_size: Option<usize>,
    /// One-shot: shadow rays per pixel for direct light (`directSamples`).
    pub direct_samples: u32,
    /// One-shot: camera-path splits at the first glossy surface, per pixel, at least one per
    /// camera sample (`glossySamples`).
    pub glossy_samples: u32,
    /// One-shot: final-gather rays per pixel (`gather_samples`).
    pub gather_samples: u32,
    /// One-shot: caustic-map estimates per pixel.
    pub caustic_samples: u32,
    /// Longest path in segments (`maxDepth`, −1: unlimited).
    pub max_depth: i32,
    /// Depth from which Russian roulette ends camera paths (`rrDepth`).
    pub rr_depth: i32,
    /// Distance weighting of photons (`filter`: none, cone, gaussian, epanechnikov).
    pub filter: KernelFilter,
    /// Gather indirect light with rays (true) or read the global map at the first hit.
    pub final_gather: bool,
    /// Draw camera samples and photons from the Owen-scrambled Sobol sequence whatever the
    /// scene's sampler (`low_discrepancy`); false: the scene's sampler.
    pub low_discrepancy: bool,
    /// Photons whose normal makes a smaller cosine than this with the query normal are
    /// ignored (`normal_threshold`).
    pub normal_threshold: f32,
    pub hide_emitters: bool,
    /// Extra output layers.
    pub aovs: Vec<Aov>,
    /// Denoising guide layers (`albedo`, `normal`) after the integrator's own.
    pub guides: crate::integrator::guides::Guides,
}

impl Default for PhotonMapperConfig {
    fn default() -> Self {
        PhotonMapperConfig {
            guides: Default::default(),
            progressive: true,
            photons_per_pass: 100_000,
            caustic_photons_per_pass: 100_000,
            spp_per_pass: 16,
            gather_rays: 8,
            shadow_rays: 16,
            caustic_lookups: 4,
            alpha: 2.0 / 3.0,
            global_photons: 500_000,
            caustic_photons: 500_000,
            global_radius: 0.05,
            caustic_radius: 0.0125,
            lookup_size: None,
            direct_samples: 64,
            glossy_samples: 16,
            gather_samples: 256,
            caustic_samples: 16,
            max_depth: -1,
            rr_depth: 5,
            filter: KernelFilter::Cone { k: 1.1 },
            final_gather: true,
            low_discrepancy: true,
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
    /// Tells this budget's per-pixel offsets from the other budgets' (see [`Budget::count`]).
    salt: u64,
}

impl Budget {
    /// `per_pixel` samples over `spp` camera samples; `salt` tells its offsets apart from
    /// other budgets' at the same pixel.
    pub(crate) fn new(per_pixel: u32, spp: u32, salt: u64) -> Budget {
        let spp = spp.max(1);
        Budget { mean: per_pixel as f32 / spp as f32, per_pixel: per_pixel as u64, spp: spp as u64, salt }
    }

    /// How many samples camera sample `s` of a pixel takes, `pixel_key` being the pixel's
    /// random key ([`crate::sampler::Sampler::stream_key`]): `⌊((s+1)·P + U)/S⌋ − ⌊(s·P +
    /// U)/S⌋` for `P` samples over `S` camera samples, where the pixel's offset `U` is uniform
    /// in `0..S`. By Hermite's identity the mean over `U` is exactly `P/S` for every `s`, so
    /// every set of camera samples — one, a pass cut short by a deadline, a whole render —
    /// takes its share in expectation, and the counts are independent of the samples' own
    /// numbers (which the MIS weights against `mean` need). Consecutive samples share the
    /// budget exactly: `n` of them take `⌊n·P/S⌋` or one more, so there is no count noise.
    #[inline]
    pub fn count(&self, s: u32, pixel_key: u64) -> u32 {
        self.count_at_offset(s, self.offset(pixel_key))
    }

    /// The pixel's offset `U`, uniform in `0..S` over pixel keys.
    #[inline]
    fn offset(&self, pixel_key: u64) -> u64 {
        crate::sampler::mix64(pixel_key ^ self.salt) % self.spp
    }

    #[inline]
    fn count_at_offset(&self, s: u32, u: u64) -> u32 {
        let s = s as u64;
        (((s + 1) * self.per_pixel + u) / self.spp - (s * self.per_pixel + u) / self.spp) as u32
    }
}

/// Salts of the per-pixel budgets' offsets.
pub(crate) mod salt {
    pub const DIRECT: u64 = 0x6a09_e667_f3bc_c908;
    pub const GATHER: u64 = 0xbb67_ae85_84ca_a73b;
    pub const CAUSTIC: u64 = 0x3c6e_f372_fe94_f82b;
    pub const GLOSSY: u64 = 0xa54f_f53a_5f1d_36f1;
}

/// The photon mapper with the maps of one pass (progressive) or of the whole render (one-shot).
pub struct PhotonMapper {
    pub config: PhotonMapperConfig,
    pub maps: PhotonMaps,
    pub(crate) lookups: Lookups,
    pub(crate) direct: Budget,
    pub(crate) gather: Budget,
    pub(crate) caustic: Budget,
    pub(crate) glossy: Budget,
    /// Photon depth cap for `max_depth` (`u32::MAX` when unlimited).
    pub(crate) depth_limit: u32,
    /// In spectral transport, the wavelengths of this pass's photons, which its camera paths
    /// share (hero first: a camera path refracting through dispersive glass follows the pass's
    /// first wavelength).
    pub(crate) spectrum: Option<SampledWavelengths>,
}

/// Why the photon mapper cannot render `scene` as `sensor` sees it, if it cannot: it does not
/// follow light through participating media (its final gathering and caustic map are surface
/// estimates), and one-shot maps hold one instant, which a moving scene under an open shutter
/// does not have. It refuses rather than render something else.
pub fn unsupported(config: &PhotonMapperConfig, scene: &Scene, sensor: &Sensor) -> Option<String> {
    if scene.has_media() {
        return Some(
            "photonmapper does not render participating media; use sppm (progressive volumetric photon mapping, \
             with volume photons and beam estimates) or volpath"
                .into(),
        );
    }
    if !config.progressive && scene.spectral {
        return Some(
            "photonmapper's one-shot maps (progressive = false) would carry one set of wavelengths for the whole \
             image in spectral transport (--spectral); use the progressive mode (each pass its own wavelengths)"
                .into(),
        );
    }
    if !config.progressive && sensor.motion_blur {
        return Some(
            "photonmapper's one-shot maps (progressive = false) hold one instant, and this scene moves while the \
             shutter is open; use the progressive mode (each pass one instant) for motion blur"
                .into(),
        );
    }
    None
}

/// Renders with the photon mapper, progressively unless the configuration asks for one-shot
/// maps. A scene it cannot render ([`unsupported`]; a [`crate::session::Session`] refuses
/// those when the integrator is built) gives an empty image with the reason in its notes.
pub fn render(
    config: &PhotonMapperConfig,
    scene: &Scene,
    sensor: &Sensor,
    job: &RenderJob,
    control: &dyn RenderControl,
) -> RenderOutput {
    let start = Instant::now();
    if let Some(why) = unsupported(config, scene, sensor) {
        let names = PhotonMapper::layer_names(config);
        let mut out = RenderOutput::empty(sensor.film(names.len()), names, "spp");
        out.notes.push(why);
        return out;
    }
    let sensor = &*sampling_sensor(config, sensor);
    if config.progressive {
        return progressive::render(config, scene, sensor, job, control);
    }
    let spp = job.budget.samples.unwrap_or(sensor.spp).max(1);
    let Some(pm) = PhotonMapper::prepare_one_shot(config, scene, sensor, job.seed, spp, control) else {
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

    fn guides(&self) -> crate::integrator::guides::Guides {
        self.config.guides
    }

    #[inline]
    fn estimate(&self, scene: &Scene, sensor: &Sensor, ray: &Ray, ctx: &mut SampleContext, out: &mut [Rgb]) {
        self.li(scene, sensor, ray, ctx, out);
    }

    fn shared_wavelengths(&self) -> Option<SampledWavelengths> {
        self.spectrum
    }
}

/// The one-shot maps' lookups: `lookup_size` nearest photons within the radii relative to the
/// scene's size.
fn one_shot_lookups(config: &PhotonMapperConfig, scene: &Scene) -> (Lookup, Lookup) {
    let (_, radius) = scene.bounds().bounding_sphere();
    let radius = radius.max(1e-6);
    let global = Lookup {
        k: config.lookup_size.unwrap_or(100).max(1),
        r_max: config.global_radius * radius,
        filter: config.filter,
        normal_threshold: config.normal_threshold,
        min_depth: 1,
        max_depth: u32::MAX,
        shape: u32::MAX,
    };
    (global, Lookup { r_max: config.caustic_radius * radius, ..global })
}

/// The deepest photon a vertex one segment from the camera may use, for `max_depth`
/// (`u32::MAX` when unlimited): a path of `max_depth` segments ends at the light after
/// `max_depth − 1` photon segments.
fn photon_depth_limit(max_depth: i32) -> u32 {
    if max_depth < 0 { u32::MAX } else { max_depth as u32 }
}

/// The sensor the photon mapper samples through: the scene's, with the Sobol sampler under
/// `low_discrepancy`. Stratified pixel, lens
/// and gather samples converge faster than independent ones where a pixel's footprint holds an
/// edge or the light varies within it; every estimate stays unbiased either way.
pub(crate) fn sampling_sensor<'s>(config: &PhotonMapperConfig, sensor: &'s Sensor) -> Cow<'s, Sensor> {
    if config.low_discrepancy && sensor.sampler != SamplerKind::Sobol {
        Cow::Owned(Sensor { sampler: SamplerKind::Sobol, ..sensor.clone() })
    } else {
        Cow::Borrowed(sensor)
    }
}

/// Photon tracing settings for a configuration.
fn trace_settings(config: &PhotonMapperConfig, sensor: &Sensor, seed: u64) -> TraceSettings {
    TraceSettings {
        global_photons: config.global_photons,
        caustic_photons: config.caustic_photons,
        // a photon of k segments ends camera paths of at least k + 1
        max_segments: (config.max_depth >= 0).then(|| (config.max_depth - 1).max(0) as u32),
        seed,
        sampler: sensor.sampler,
        max_emit_factor: 64,
        sheets_are_null: false,
        time: sensor.camera.shutter.open,
        wavelengths: crate::spectral::wavelengths::Wavelengths::RGB,
    }
}

impl PhotonMapper {
    /// One-shot mode: traces the photon maps and precomputes irradiance. `None` when
    /// cancelled.
    pub fn prepare_one_shot(
        config: &PhotonMapperConfig,
        scene: &Scene,
        sensor: &Sensor,
        seed: u64,
        spp: u32,
        control: &dyn RenderControl,
    ) -> Option<PhotonMapper> {
        let maps = trace_photons(scene, &trace_settings(config, sensor, seed), control)?;
        let (global, caustic) = one_shot_lookups(config, scene);
        // gather hits are at least two segments from the camera: their photons at most
        // max_depth − 2 deep
        let top = if config.max_depth < 0 { u32::MAX } else { (config.max_depth - 2).max(0) as u32 };
        let report = |done: u64, total: u64| control.progress(Stage::Irradiance, done, total);
        let irradiance = IrradianceCache::build(
            &maps.global,
            &maps.caustic,
            4,
            top,
            &global,
            &caustic,
            // one-shot maps are built at the shutter's opening (a moving scene is refused)
            |p, n, shape, d, r| {
                shade::probe_edge(scene, p, n, shape, config.normal_threshold, d, r, sensor.camera.shutter.open)
            },
            &report,
        );
        Some(PhotonMapper::one_shot(config, spp, maps, global, caustic, irradiance))
    }

    fn one_shot(
        config: &PhotonMapperConfig,
        spp: u32,
        maps: PhotonMaps,
        global: Lookup,
        caustic: Lookup,
        irradiance: IrradianceCache,
    ) -> PhotonMapper {
        PhotonMapper {
            config: config.clone(),
            maps,
            lookups: Lookups::Adaptive { global, caustic, irradiance },
            direct: Budget::new(config.direct_samples, spp, salt::DIRECT),
            gather: Budget::new(if config.final_gather { config.gather_samples } else { 0 }, spp, salt::GATHER),
            caustic: Budget::new(config.caustic_samples, spp, salt::CAUSTIC),
            // a path always continues at a glossy surface: at least one split per camera sample
            glossy: Budget::new(config.glossy_samples.max(spp), spp, salt::GLOSSY),
            spectrum: None,
            depth_limit: photon_depth_limit(config.max_depth),
        }
    }

    /// A one-shot photon mapper's maps and precomputed irradiance as bytes (38 bytes a photon,
    /// about 40 a cached point), for other machines: [`PhotonMapper::from_one_shot_bytes`]
    /// gives them this mapper without tracing or building anything. `None` for a progressive
    /// pass's mapper.
    pub(crate) fn one_shot_bytes(&self) -> Option<Vec<u8>> {
        let Lookups::Adaptive { irradiance, .. } = &self.lookups else { return None };
        let m = &self.maps;
        let mut b = Vec::with_capacity(64 + (m.global.len() + m.caustic.len()) * 38 + irradiance.len() * 48);
        crate::wire::put_u64(&mut b, m.global_emitted);
        crate::wire::put_u64(&mut b, m.caustic_emitted);
        m.global.encode(&mut b);
        m.caustic.encode(&mut b);
        irradiance.encode(&mut b);
        Some(b)
    }

    /// The one-shot mapper another machine prepared ([`PhotonMapper::one_shot_bytes`]) for a
    /// render of `spp` samples per pixel of `scene` with `config`.
    pub(crate) fn from_one_shot_bytes(
        config: &PhotonMapperConfig,
        scene: &Scene,
        spp: u32,
        bytes: &[u8],
    ) -> Result<PhotonMapper, String> {
        let mut r = crate::wire::Reader::new(bytes, "photon maps");
        let (global_emitted, caustic_emitted) = (r.u64()?, r.u64()?);
        let global_map = crate::photon::PhotonMap::decode(&mut r)?;
        let caustic_map = crate::photon::PhotonMap::decode(&mut r)?;
        let irradiance = IrradianceCache::decode(&mut r)?;
        r.finish()?;
        let maps = PhotonMaps { global: global_map, caustic: caustic_map, global_emitted, caustic_emitted };
        let (global, caustic) = one_shot_lookups(config, scene);
        Ok(PhotonMapper::one_shot(config, spp, maps, global, caustic, irradiance))
    }

    /// Summaries of the photon maps for the log.
    pub fn notes(&self) -> Vec<String> {
        let m = &self.maps;
        let mib = |b: usize| b as f64 / (1 << 20) as f64;
        vec![format!(
            "photon maps: {} global ({} emitted), {} caustic ({} emitted), {:.1} MiB",
            m.global.len(),
            m.global_emitted,
            m.caustic.len(),
            m.caustic_emitted,
            mib(m.global.memory() + m.caustic.memory() + self.lookups.memory())
        )]
    }

    /// Names of the output layers.
    pub fn layer_names(config: &PhotonMapperConfig) -> Vec<&'static str> {
        std::iter::once("rgb").chain(config.aovs.iter().map(|a| a.name())).chain(config.guides.names()).collect()
    }

    /// Memory the photon maps will need, in bytes (records, trees and their temporaries, and
    /// the precomputed irradiance or the radius fields).
    pub fn memory_estimate(config: &PhotonMapperConfig) -> u64 {
        // 28-byte records, 12 bytes of positions, 44 bytes while tracing
        if config.progressive {
            let photons = (config.photons_per_pass + config.caustic_photons_per_pass) as u64;
            photons * (28 + 12 + 44) + photons / 4 * (12 + 12 + 4)
        } else {
            let photons = (config.global_photons + config.caustic_photons) as u64;
            let levels = crate::photon::irradiance::MAX_LEVELS as u64;
            photons * (28 + 12 + 44) + config.global_photons as u64 / 4 * (12 + 12 + 12 * levels)
        }
    }
}

#[cfg(test)]
mod tests;
