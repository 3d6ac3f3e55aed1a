//! Progressive photon mapping with final gathering (Knaus and Zwicker's probabilistic form of
//! Hachisuka and Jensen's method): the photon mapper's render loop.
//!
//! Pass `i` (from 1) traces fresh photons (their own indices, so passes are independent),
//! builds both maps, and renders `spp_per_pass` camera samples per pixel into the film with
//! fixed-radius estimates. Each map's radius at a point `x` is `r₁(x) · sᵢ` with
//! `sᵢ² = Π_{k<i} (k + α)/(k + 1)`: `r₁` is set once, before the first pass, from the photon
//! density of a pilot set of photons that no estimate uses (the distance holding `lookup_size`
//! photons, see [`RadiusField`]), so radii never depend on the photons they gather, and not on
//! the scene's size. The estimate of pass `i` has a bias of order `r²ᵢ` and a variance of order
//! `1/(N r²ᵢ)`; averaging passes makes both vanish (the mean of `i` passes has bias
//! `O(i^(α−1))` and variance `O(i^(−α))`), so the image converges. Every per-pixel count grows
//! with the passes: each pass adds its camera samples, with their shadow rays, gather rays and
//! caustic estimates.
//!
//! The film averages the passes' samples; passes are rendered in a fixed order over fixed tiles,
//! so the same seed gives the same image at any thread count.

use std::borrow::Cow;
use std::sync::Arc;
use std::time::Instant;

use super::{Budget, Lookups, PhotonMapper, PhotonMapperConfig, photon_depth_limit, salt, trace_settings};
use crate::integrator::driver;
use crate::photon::{Lookup, PhotonMaps, RadiusField, trace_pass};
use crate::render::{PassPlanner, RenderControl, RenderJob, RenderOutput, Stage};
use crate::scene::Scene;
use crate::sensor::Sensor;
use crate::spectral::wavelengths::{SampledWavelengths, Wavelengths, pass_wavelengths};

/// Photons the starting radii hold by default: fewer than a one-shot estimate needs, since the
/// passes average their noise away.
const PROGRESSIVE_LOOKUP: usize = 32;

/// Photon index of the pilot set: far beyond any pass's photons.
const PILOT_FIRST: u64 = 1 << 62;

/// Every how many photons of the pilot set the radius fields keep a point.
const FIELD_STRIDE: usize = 4;

/// `s_i` for pass `i` (0-based): the radius scale `√(Π_{k=1}^{i} (k + α)/(k + 1))`.
pub fn radius_scale(pass: u32, alpha: f32) -> f32 {
    let mut s2 = 1.0f64;
    for k in 1..=pass as u64 {
        s2 *= (k as f64 + alpha as f64) / (k as f64 + 1.0);
    }
    s2.sqrt() as f32
}

/// The photon mapper of each pass: the pilot set's starting radii (traced once) and every
/// pass's fresh maps. Pass `i`'s photons, radii and samples depend only on the seed and `i`,
/// so a range of passes can be rendered anywhere ([`crate::passes`]) and give, merged in
/// order, the image of one machine.
pub(crate) struct PassMappers<'a> {
    config: &'a PhotonMapperConfig,
    scene: &'a Scene,
    settings: crate::photon::TraceSettings,
    fields: Option<(Arc<RadiusField>, Arc<RadiusField>)>,
    /// Photons per pass after the pilot (a map the pilot could not fill traces none).
    counts: (u64, u64),
    /// The instant of the pilot's photons: pass 0's, whichever pass is rendered first.
    pilot_time: f32,
    /// What the pilot found.
    pub notes: Vec<String>,
}

impl<'a> PassMappers<'a> {
    /// The passes of a render with `seed`.
    pub fn new(config: &'a PhotonMapperConfig, scene: &'a Scene, sensor: &Sensor, seed: u64) -> PassMappers<'a> {
        PassMappers {
            config,
            scene,
            settings: trace_settings(config, sensor, seed),
            fields: None,
            counts: (config.photons_per_pass as u64, config.caustic_photons_per_pass as u64),
            pilot_time: sensor.pass_time(seed, 0),
            notes: Vec::new(),
        }
    }

    /// The render's preparation as bytes, for other machines ([`PassMappers::use_prepared`]):
    /// the pilot set's starting radii (traced here if they were not yet), the photon counts
    /// and the pilot's note. `None` when cancelled. Size: 16 bytes a radius-field cell.
    pub fn prepared(&mut self, control: &dyn RenderControl) -> Option<Vec<u8>> {
        let (g, c) = self.pilot(control)?;
        let mut b = Vec::new();
        crate::wire::put_u64(&mut b, self.counts.0);
        crate::wire::put_u64(&mut b, self.counts.1);
        crate::wire::put_str(&mut b, self.notes.first().map(String::as_str).unwrap_or(""));
        g.encode(&mut b);
        c.encode(&mut b);
        Some(b)
    }

    /// Takes the preparation another machine made ([`PassMappers::prepared`]) instead of
    /// tracing the pilot set here: the passes are the same, bit for bit.
    pub fn use_prepared(&mut self, bytes: &[u8]) -> Result<(), String> {
        let mut r = crate::wire::Reader::new(bytes, "photon mapper preparation");
        let counts = (r.u64()?, r.u64()?);
        let note = r.string()?;
        let g = RadiusField::decode(&mut r)?;
        let c = RadiusField::decode(&mut r)?;
        r.finish()?;
        if counts.0 > self.counts.0 || counts.1 > self.counts.1 {
            return Err("the preparation belongs to a render with more photons per pass".into());
        }
        self.counts = counts;
        self.notes = vec![note];
        self.fields = Some((Arc::new(g), Arc::new(c)));
        Ok(())
    }

    /// Traces the pilot set and sets the starting radii, once. `None` when cancelled.
    fn pilot(&mut self, control: &dyn RenderControl) -> Option<(Arc<RadiusField>, Arc<RadiusField>)> {
        if let Some(f) = &self.fields {
            return Some(f.clone());
        }
        let config = self.config;
        let field_lookup = progressive_lookup(config);
        // the pilot photons: indices no pass uses
        // at pass 0's wavelengths too, whichever pass asks first (the radii depend on the
        // photons' density only, and so must not on which passes a machine renders)
        let wavelengths = self.pass_spectrum(0).map_or(Wavelengths::RGB, |s| s.wavelengths());
        let settings = crate::photon::TraceSettings { time: self.pilot_time, wavelengths, ..self.settings.clone() };
        let pilot = trace_pass(self.scene, &settings, PILOT_FIRST, self.counts.0, self.counts.1, control)?;
        let (_, radius) = self.scene.bounds().bounding_sphere();
        // only for a map with no photons at all: any radius finds nothing there
        let default = radius.max(1e-6);
        let global_r = Arc::new(RadiusField::build(&pilot.global, FIELD_STRIDE, &field_lookup, default));
        let caustic_r = Arc::new(RadiusField::build(&pilot.caustic, FIELD_STRIDE, &field_lookup, default));
        self.notes.push(pilot_note(&pilot, &global_r, &caustic_r));
        // a map the pilot could store nothing in (a light in a closed mirror box) would cost a
        // probe of photons every pass for nothing
        if pilot.global.is_empty() {
            self.counts.0 = 0;
        }
        if pilot.caustic.is_empty() {
            self.counts.1 = 0;
        }
        self.fields = Some((global_r, caustic_r));
        self.fields.clone()
    }

    /// The photon mapper of pass `pass` (from 0) with its fresh maps of photons at scene time
    /// `time`, and the photons it emitted. `None` when cancelled.
    pub fn mapper(&mut self, pass: u32, time: f32, control: &dyn RenderControl) -> Option<(PhotonMapper, u64)> {
        let config = self.config;
        self.settings.time = time;
        let spectrum = self.pass_spectrum(pass);
        self.settings.wavelengths = spectrum.map_or(Wavelengths::RGB, |s| s.wavelengths());
        let first = pass as u64 * (config.photons_per_pass.max(config.caustic_photons_per_pass) as u64);
        // the first pass traces its photons before the pilot exists, at the full counts
        let maps = if pass == 0 {
            let (g, c) = (config.photons_per_pass as u64, config.caustic_photons_per_pass as u64);
            let maps = trace_pass(self.scene, &self.settings, first, g, c, control)?;
            self.pilot(control)?;
            maps
        } else {
            self.pilot(control)?;
            trace_pass(self.scene, &self.settings, first, self.counts.0, self.counts.1, control)?
        };
        let emitted = maps.global_emitted + maps.caustic_emitted;
        let (global_r, caustic_r) = self.fields.clone()?;
        Some((pass_mapper(config, maps, global_r, caustic_r, radius_scale(pass, config.alpha), spectrum), emitted))
    }

    /// In spectral transport, the wavelengths of pass `pass` ([`pass_wavelengths`]).
    fn pass_spectrum(&self, pass: u32) -> Option<SampledWavelengths> {
        self.scene.spectral.then(|| pass_wavelengths(self.settings.seed, pass))
    }
}

/// Renders progressively until the budget is spent: samples per pixel (the passes hold
/// `spp_per_pass` each), or seconds.
pub fn render(
    config: &PhotonMapperConfig,
    scene: &Scene,
    sensor: &Sensor,
    job: &RenderJob,
    control: &dyn RenderControl,
) -> RenderOutput {
    let start = Instant::now();
    let names = PhotonMapper::layer_names(config);
    let mut out = RenderOutput::empty(sensor.film(names.len()), names, "spp");
    let budget = job.budget.or_samples(sensor.spp);
    let mut planner = PassPlanner::new(budget, start, spp_per_pass(config));
    let mut mappers = PassMappers::new(config, scene, sensor, job.seed);
    let (w, h) = sensor.resolution();
    let total = budget.samples.map(|s| s as u64).unwrap_or(0);
    if let Some(state) = &job.resume {
        state.restore(&mut out, &mut planner);
    }
    let mut pass = planner.passes();
    while let Some(n) = planner.next_pass() {
        let t = Instant::now();
        if control.cancelled() {
            out.interrupted = true;
            break;
        }
        // a pass shows one instant (its photons and camera paths alike); the passes' mean is
        // the shutter's
        let time = sensor.pass_time(job.seed, pass);
        let pass_sensor = if sensor.motion_blur { Cow::Owned(sensor.pinned(time)) } else { Cow::Borrowed(sensor) };
        let Some((pm, emitted)) = mappers.mapper(pass, time, control) else {
            out.interrupted = true;
            break;
        };
        out.photons += emitted;
        let done = planner.done();
        let progress = |d: u64| {
            if total > 0 {
                control.progress(Stage::Render, done as u64 * w as u64 * h as u64 + d, total * w as u64 * h as u64)
            } else {
                control.progress(Stage::Render, done as u64 * w as u64 * h as u64 + d, 0)
            }
        };
        let Some(rays) =
            driver::render_pass(&pm, scene, &pass_sensor, &mut out.film, done, n, job.seed, progress, control)
        else {
            out.interrupted = true;
            break;
        };
        out.rays += rays;
        pass += 1;
        planner.finished(n, t.elapsed().as_secs_f64());
        out.samples = planner.done();
        out.passes = planner.passes();
        control.pass_finished(&out.film, &out.status(start));
        crate::resume::offer(control, &planner, &out, Vec::new);
    }
    crate::resume::offer_when_stopped(control, &planner, &out, Vec::new);
    out.notes.append(&mut mappers.notes);
    out.notes.push(format!(
        "progressive photon mapping: {pass} passes, radii now {:.3} of the first pass's",
        radius_scale(pass.saturating_sub(1), config.alpha)
    ));
    out.elapsed = start.elapsed();
    out
}

/// Most samples per pixel in one pass.
pub(crate) fn spp_per_pass(config: &PhotonMapperConfig) -> u32 {
    config.spp_per_pass.max(1)
}

fn pilot_note(maps: &PhotonMaps, global_r: &RadiusField, caustic_r: &RadiusField) -> String {
    format!(
        "pilot photons: {} global stored of {} emitted, {} caustic of {}; starting radii (median) {:.4} and {:.4}",
        maps.global.len(),
        maps.global_emitted,
        maps.caustic.len(),
        maps.caustic_emitted,
        global_r.median(),
        caustic_r.median()
    )
}

/// The photon mapper for one pass: fixed-radius lookups at `scale` times the fields' radii,
/// and the pass's per-pixel counts spread over its camera samples.
fn pass_mapper(
    config: &PhotonMapperConfig,
    maps: PhotonMaps,
    global_r: Arc<RadiusField>,
    caustic_r: Arc<RadiusField>,
    scale: f32,
    spectrum: Option<SampledWavelengths>,
) -> PhotonMapper {
    let base = progressive_lookup(config);
    let gather = if config.final_gather { config.gather_rays } else { 0 };
    PhotonMapper {
        config: config.clone(),
        maps,
        lookups: Lookups::Progressive { global: base, caustic: base, global_r, caustic_r, scale },
        direct: Budget::new(config.shadow_rays, config.spp_per_pass, salt::DIRECT),
        gather: Budget::new(gather, config.spp_per_pass, salt::GATHER),
        caustic: Budget::new(config.caustic_lookups, config.spp_per_pass, salt::CAUSTIC),
        glossy: Budget::new(config.spp_per_pass, config.spp_per_pass, salt::GLOSSY),
        depth_limit: photon_depth_limit(config.max_depth),
        spectrum,
    }
}

/// The estimates' settings in progressive mode (the radius fields' `k` and every map's filter
/// and normal test), before each query narrows depth and shape.
fn progressive_lookup(config: &PhotonMapperConfig) -> Lookup {
    Lookup {
        k: config.lookup_size.unwrap_or(PROGRESSIVE_LOOKUP).max(1),
        r_max: f32::INFINITY,
        filter: config.filter,
        normal_threshold: config.normal_threshold,
        min_depth: 1,
        max_depth: u32::MAX,
        shape: u32::MAX,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn radii_shrink_by_the_progressive_rule() {
        assert_eq!(radius_scale(0, 2.0 / 3.0), 1.0);
        // r²_{i+1} / r²_i = (i + α)/(i + 1)
        for i in 1..50u32 {
            let a = radius_scale(i - 1, 0.7);
            let b = radius_scale(i, 0.7);
            let want = (i as f32 + 0.7) / (i as f32 + 1.0);
            assert!(((b * b) / (a * a) - want).abs() < 1e-5);
        }
        // and they go to zero, slowly: i^((α−1)/2) asymptotically
        assert!(radius_scale(100_000, 2.0 / 3.0) < 0.2);
    }
}
