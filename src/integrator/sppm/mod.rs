//! Stochastic progressive photon mapping (Hachisuka & Jensen 2009): unlike the photon mapper,
//! it converges to the correct image without any tuning of radii, because each pixel's
//! search radius shrinks as the photons it has seen accumulate.
//!
//! Every iteration traces one camera path per pixel to its first diffuse vertex (the visible
//! point; direct light there from light sampling), then a fresh batch of photons. Those go into
//! a kd-tree, and each visible point gathers the photons within its radius `r`. With `M` new
//! photons the statistics update as `N' = N + αM`, `r' = r·√(N'/(N+M))`, `τ' = (τ + Φ)·(r'/r)²`,
//! and the pixel's radiance is `Ld/iterations + τ/(iterations·π r²)`.
//!
//! **Media.** In a scene with participating media camera paths are tracked through them
//! (delta tracking, [`crate::medium::tracking::weighted_delta_tracking`]); where one scatters
//! in a medium it ends at a *volume visible point*: direct light there by light sampling with transmittance, and the
//! rest from a volume photon map ([`VolumeMap`], photons stored at scattering events in media),
//! gathered within the pixel's volume radius `R`, which shrinks by the same rule in three
//! dimensions: `N' = N + αM`, `R' = R·(N'/(N+M))^⅓`, `τ' = (τ + Φ)·(R'/R)³`, radiance
//! `τ/(iterations · 4/3 π R³)` (progressive volumetric photon mapping). A path's first
//! segment through a *homogeneous* medium is taken whole instead, without the choice between
//! scattering and passing: single scattering by light samples along it (see
//! `camera::single_scattering`), the rest by the beam radiance estimate (Jarosz et al. 2008: the photons
//! within the pixel's beam radius of the segment, each times the transmittance to it, over
//! `π R_b²`, `R_b` shrinking by the surface rule), and the path goes on to the surface behind
//! with the segment's exact transmittance. Shadow rays are attenuated exactly in homogeneous
//! media and by ratio tracking in grids; photons by the same delta tracking as camera paths.
//!
//! Gathering per pixel (rather than scattering photons into pixels with atomic adds) keeps
//! images bit-identical at any thread count. A pixel's visible points are placed by filter
//! importance sampling ([`FilterSampler`]): their plain average is the pixel's filtered value,
//! so the sensor's (or `--rfilter`'s) pixel filter is honoured.

use std::time::Instant;

use rayon::prelude::*;

mod camera;

use crate::bsdf::{Part, TransportMode};
use crate::film::{Film, Filter, FilterSampler};
use crate::integrator::guides::GUIDE_SALT;
use crate::math::{PI, Rgb, Vec2, Vec3};
use crate::photon::{KdTree, KernelFilter, Lookup, TraceSettings, VolumeMap, edges, trace_indirect_photons_in_media};
use crate::render::{PassPlanner, RenderControl, RenderJob, RenderOutput, Stage};
use crate::sampler::{Sampler, SamplerKind};
use crate::scene::Scene;
use crate::sensor::Sensor;
use crate::spectral::wavelengths::{Wavelengths, hero_channel, pass_wavelengths, unrotated};
use crate::transport::event_limit::SectionCuts;
use camera::{BeamPoint, TransmittanceMixture, VisiblePoint, VolumePoint, camera_path};

/// Parameters of SPPM (Mitsuba 0.6's names in brackets).
#[derive(Clone, Debug)]
pub struct SppmConfig {
    /// Photons per iteration (`photonCount`).
    pub photons_per_iteration: usize,
    /// Starting search radius relative to the scene's bounding-sphere radius
    /// (`initialRadius`; 0 picks 1 %).
    pub initial_radius: f32,
    /// How much of each iteration's photons the statistics keep (`alpha`, in (0, 1)).
    pub alpha: f32,
    /// Longest path in segments (`maxDepth`, −1: unlimited).
    pub max_depth: i32,
    /// Depth from which Russian roulette ends camera paths (`rrDepth`).
    pub rr_depth: i32,
    /// Iterations (`maxPasses`); by default the sample count.
    pub iterations: Option<u32>,
    pub hide_emitters: bool,
    /// Denoising guide layers (`albedo`, `normal`) after the integrator's own.
    pub guides: crate::integrator::guides::Guides,
}

impl Default for SppmConfig {
    fn default() -> Self {
        SppmConfig {
            guides: Default::default(),
            photons_per_iteration: 250_000,
            initial_radius: 0.0,
            alpha: 0.7,
            max_depth: -1,
            rr_depth: 5,
            iterations: None,
            hide_emitters: false,
        }
    }
}

impl SppmConfig {
    /// Memory the photons of one iteration need (records, tree and their temporaries).
    pub fn memory_estimate(&self) -> u64 {
        self.photons_per_iteration as u64 * 3 * (20 + 12 + 44)
    }
}

/// A pixel's visible point of the current iteration and its running statistics.
#[derive(Clone)]
struct PixelState {
    direct: Rgb,
    tau: Rgb,
    n: f32,
    radius: f32,
    vp: Option<VisiblePoint>,
    /// The volume estimate's statistics (see the module comment).
    vol_tau: Rgb,
    vol_n: f32,
    vol_radius: f32,
    vvp: Option<VolumePoint>,
    /// A visible point of this pixel has had photons of another surface in its disc: the
    /// disc's part on the surface is found for every later one.
    near_edge: bool,
    /// The beam estimate's statistics (a disc kernel: the surface rule).
    beam_tau: Rgb,
    beam_n: f32,
    beam_radius: f32,
    bvp: Option<BeamPoint>,
    /// Sums of the denoising guides over the iterations (albedo, normal).
    guide_sums: [Rgb; 2],
    /// This iteration's direct light and guides, added to the sums once the iteration
    /// completes (an iteration stopped halfway leaves the statistics as they were).
    pending_direct: Rgb,
    pending_guides: [Rgb; 2],
}

/// The image so far: each pixel's `Ld/iterations + τ/(iterations·π r²)`, and the mean of its
/// guides, in a box-filtered film (the filter is already in the visible points' placement).
fn develop(pixels: &[PixelState], w: u32, h: u32, iterations: u32, guides: usize) -> Film {
    let mut film = Film::new(w, h, 1 + guides, Filter::Box);
    let mut tile = film.tile(0, 0, w, h);
    let iters = iterations.max(1) as f32;
    for (i, px) in pixels.iter().enumerate() {
        let vol = px.vol_tau / (iters * 4.0 / 3.0 * PI * px.vol_radius.powi(3))
            + px.beam_tau / (iters * PI * px.beam_radius * px.beam_radius);
        let l = px.direct / iters + px.tau / (iters * PI * px.radius * px.radius) + vol;
        let (x, y) = ((i as u32 % w) as f32 + 0.5, (i as u32 / w) as f32 + 0.5);
        let mut values = [if l.is_finite() { l } else { Rgb::BLACK }, Rgb::BLACK, Rgb::BLACK];
        for g in 0..guides {
            values[1 + g] = px.guide_sums[g] / iters;
        }
        tile.add_sample(Vec2::new(x, y), &values[..1 + guides]);
    }
    film.merge(&tile);
    film
}

/// Renders with SPPM: one iteration per sample of the budget (unless the configuration sets
/// `max_passes`), or as many as fit a time budget.
pub fn render(
    cfg: &SppmConfig,
    scene: &Scene,
    sensor: &Sensor,
    job: &RenderJob,
    control: &dyn RenderControl,
) -> RenderOutput {
    let start = Instant::now();
    let (w, h) = sensor.resolution();
    let (_, scene_radius) = scene.bounds().bounding_sphere();
    let r0 = if cfg.initial_radius > 0.0 { cfg.initial_radius } else { 0.01 } * scene_radius.max(1e-6);
    let mut budget = job.budget.or_samples(sensor.spp);
    if let Some(n) = cfg.iterations {
        budget.samples = Some(n);
    }
    let mut planner = PassPlanner::new(budget, start, 1);
    let fresh = PixelState {
        direct: Rgb::BLACK,
        tau: Rgb::BLACK,
        n: 0.0,
        radius: r0,
        vp: None,
        near_edge: false,
        vol_tau: Rgb::BLACK,
        vol_n: 0.0,
        vol_radius: r0,
        vvp: None,
        beam_tau: Rgb::BLACK,
        beam_n: 0.0,
        beam_radius: r0,
        bvp: None,
        guide_sums: [Rgb::BLACK; 2],
        pending_direct: Rgb::BLACK,
        pending_guides: [Rgb::BLACK; 2],
    };
    let mut pixels = vec![fresh; (w * h) as usize];
    let guides = cfg.guides;
    let names: Vec<&'static str> = std::iter::once("rgb").chain(guides.names()).collect();
    let mut out = RenderOutput::empty(Film::new(w, h, names.len(), Filter::Box), names, "iterations");
    if let Some(state) = &job.resume {
        // the session checked the state's size ([`check_state`])
        let _ = decode_pixels(state.restore(&mut out, &mut planner), &mut pixels);
    }
    let base = TraceSettings {
        global_photons: 0,
        caustic_photons: 0,
        max_segments: (cfg.max_depth >= 0).then(|| (cfg.max_depth - 1).max(0) as u32),
        seed: job.seed,
        sampler: sensor.sampler,
        max_emit_factor: 1,
        sheets_are_null: scene.has_media(),
        time: sensor.camera.shutter.open,
        wavelengths: Wavelengths::RGB,
    };
    let filter = FilterSampler::new(sensor.filter);
    let per_iter = cfg.photons_per_iteration as u64;
    let total = budget.samples.map(|n| n as u64).unwrap_or(0);
    while let Some(_one) = planner.next_pass() {
        let t = Instant::now();
        let it = planner.done();
        // one scene time per iteration, for photons and camera paths alike: each iteration
        // is an image of one instant, and their mean over iterations is the shutter's
        let time = sensor.pass_time(job.seed, it);
        // in spectral transport one set of wavelengths per iteration, for photons and camera
        // paths alike, so that each estimate is per wavelength (a dispersed caustic keeps its
        // colours); the iteration's values become the film's colours before they are added
        let spectrum = scene.spectral.then(|| pass_wavelengths(job.seed, it));
        let wavelengths = spectrum.map_or(Wavelengths::RGB, |s| s.wavelengths());
        let to_film = |v: Rgb| spectrum.map_or(v, |s| s.to_rgb(v));
        let trace = TraceSettings { time, wavelengths, ..base.clone() };
        if control.cancelled() {
            out.interrupted = true;
            break;
        }
        // 1. visible points and direct light
        let cuts = SectionCuts::new();
        let camera_rays: u64 = pixels
            .par_chunks_mut(w as usize)
            .enumerate()
            .map(|(y, row)| {
                cuts.unit(|| {
                    let mut sampler = Sampler::new(sensor.sampler, job.seed);
                    let mut guide_sampler = Sampler::new(SamplerKind::Independent, job.seed ^ GUIDE_SALT);
                    let mut count = 0;
                    for (x, px) in row.iter_mut().enumerate() {
                        sampler.start(y as u64 * w as u64 + x as u64, it);
                        let (offset, weight) = filter.sample(sampler.next_2d());
                        let film = Vec2::new(x as f32 + 0.5, y as f32 + 0.5) + offset;
                        let ray = sensor.ray(film, sampler.next_2d(), time);
                        // a rolling shutter's line sees this instant or not (mean weight 1)
                        let exposure = sensor.exposure_weight(film, time);
                        let weight = weight * exposure;
                        px.pending_direct = Rgb::BLACK;
                        px.pending_guides = [Rgb::BLACK; 2];
                        if exposure == 0.0 {
                            px.vp = None;
                            px.vvp = None;
                            px.bvp = None;
                            continue;
                        }
                        if guides.count() > 0 {
                            guide_sampler.start(y as u64 * w as u64 + x as u64, it);
                            let mut g = [Rgb::BLACK; 2];
                            guides.estimate(scene, &ray, sensor.medium, &mut guide_sampler, &mut g[..guides.count()]);
                            px.pending_guides = g.map(|v| v * weight);
                        }
                        // a spectral path's own hero among the iteration's wavelengths
                        let hero = if spectrum.is_some() { hero_channel(sampler.next_1d()) } else { 0 };
                        let cam = camera_path(scene, cfg, ray, sensor.medium, wavelengths.rotated(hero), &mut sampler);
                        px.pending_direct = to_film(unrotated(cam.direct, hero)) * weight;
                        // the visible point gathers the iteration's photons at their wavelengths
                        px.vp = cam.surface.map(|mut v| {
                            v.si.uv.wavelengths = wavelengths;
                            VisiblePoint { beta: unrotated(v.beta, hero) * weight, ..v }
                        });
                        // volume and beam points too, their extinction in the iteration's order
                        px.vvp = cam.volume.map(|v| VolumePoint { beta: unrotated(v.beta, hero) * weight, ..v });
                        px.bvp = cam.beam.map(|b| BeamPoint {
                            beta: unrotated(b.beta, hero) * weight,
                            sigma_t: unrotated(b.sigma_t, hero),
                            ..b
                        });
                        count += cam.rays;
                    }
                    count
                })
            })
            .sum();
        cuts.finish();
        out.rays += camera_rays;
        // 2. this iteration's photons
        let Some((photons, volume_photons)) =
            trace_indirect_photons_in_media(scene, &trace, it as u64 * per_iter, per_iter, control)
        else {
            out.interrupted = true;
            break;
        };
        let volume_map = VolumeMap::new(volume_photons);
        let positions: Vec<Vec3> = photons.iter().map(|p| p.position()).collect();
        let (tree, perm) = KdTree::build(&positions);
        let photons: Vec<_> = perm.iter().map(|&i| photons[i as usize]).collect();
        // 3. gathering and the progressive update
        pixels.par_iter_mut().for_each(|px| {
            px.direct += std::mem::take(&mut px.pending_direct);
            for (sum, v) in px.guide_sums.iter_mut().zip(std::mem::take(&mut px.pending_guides)) {
                *sum += v;
            }
            // a photon of k segments completes a camera path of d segments to a path of d + k
            let cap = |d: u32| if cfg.max_depth < 0 { u32::MAX } else { (cfg.max_depth as u32).saturating_sub(d) };
            if let Some(v) = px.vvp.take() {
                gather_volume(px, &v, &volume_map, cap(v.depth), cfg.alpha, &to_film);
            }
            if let Some(b) = px.bvp.take() {
                gather_beam(px, &b, &volume_map, cap(b.depth), cfg.alpha, &to_film);
            }
            let Some(vp) = px.vp.take() else { return };
            let si = &vp.si;
            let n = if si.wi.dot(si.sh.z) >= 0.0 { si.sh.z } else { -si.sh.z };
            let cap = cap(vp.depth);
            let bsdf = scene.bsdf(si);
            let wi = si.wi_local();
            // the photons of this surface: the photon mapper's normal test with its default
            // threshold
            let surface = Lookup { shape: si.surface_id(), ..SURFACE_TEST };
            // the photons of this surface in the disc (and apart, those off the disc's plane),
            // and whether photons of another surface lie near it: until a pixel is known to be
            // near an edge the query reaches twice as far, so that an edge within the disc is
            // found sooner (a disc holds few photons); the estimate counts the disc's photons
            let (mut phi, mut m, mut phi_off, mut m_off, mut other_surface) =
                (Rgb::BLACK, 0u32, Rgb::BLACK, 0u32, false);
            let r2 = px.radius * px.radius;
            let reach = if px.near_edge { px.radius } else { 2.0 * px.radius };
            tree.within(si.p, reach, |i, d2| {
                let ph = &photons[i];
                if ph.direction_unnormalised().dot(n) <= 0.0 {
                    return;
                }
                if !surface.same_surface(ph.normal_unnormalised(), ph.shape(), n) {
                    // a surface meeting this one near the disc
                    other_surface = true;
                    return;
                }
                if d2 > r2 || ph.depth() > cap {
                    return;
                }
                let wp = si.sh.to_local(ph.direction());
                if wp.z.abs() < 1e-4 {
                    return;
                }
                let c = bsdf.eval_part(Part::Diffuse, si.uv, wi, wp, TransportMode::Radiance) / wp.z.abs() * ph.power();
                phi += c;
                m += 1;
                if !edges::on_plane(ph.position() - si.p, n, d2) {
                    phi_off += c;
                    m_off += 1;
                }
            });
            // near an edge, the photons on the disc's plane over its part on the surface: once
            // a pixel has seen photons of another surface, every later visible point is
            // checked (they grow rare as the radius shrinks, and the band along the edge with it)
            px.near_edge |= other_surface;
            if px.near_edge && m > 0 {
                let extent = |d: Vec3, r: f32| {
                    edges::surface_extent(scene, si.p, n, d, r, si.time, &|normal, h| {
                        !surface.same_surface(normal, h.surface_id(), n)
                    })
                };
                let region = edges::DiscRegion::probe(n, px.radius, edges::rotation_of(si.p), &extent);
                phi = (phi - phi_off) / region.fraction(KernelFilter::None).max(f32::MIN_POSITIVE);
                m -= m_off;
            }
            if m > 0 {
                let n_new = px.n + cfg.alpha * m as f32;
                let r_new = px.radius * (n_new / (px.n + m as f32)).sqrt();
                px.tau = (px.tau + to_film(vp.beta * phi)) * ((r_new * r_new) / (px.radius * px.radius));
                px.n = n_new;
                px.radius = r_new;
            }
        });
        planner.finished(1, t.elapsed().as_secs_f64());
        out.samples = planner.done();
        out.passes = planner.passes();
        out.photons += per_iter;
        control.progress(Stage::Render, out.samples as u64, total);
        out.film = develop(&pixels, w, h, out.samples, guides.count());
        control.pass_finished(&out.film, &out.status(start));
        crate::resume::offer(control, &planner, &out, || encode_pixels(&pixels));
    }
    // an iteration stopped halfway left the statistics as they were (its direct light waits in
    // `pending_direct`): the state is that of the last finished iteration
    out.film = develop(&pixels, w, h, out.samples, guides.count());
    crate::resume::offer_when_stopped(control, &planner, &out, || encode_pixels(&pixels));
    out.elapsed = start.elapsed();
    out.notes = vec![format!("sppm: {} iterations of {per_iter} photons, initial radius {r0:.4}", out.samples)];
    out
}

/// Bytes a pixel's statistics take in a render state.
const PIXEL_STATE_BYTES: usize = 25 * 4;

/// The pixels' statistics that carry over between iterations, for a render state: 100 bytes a
/// pixel (the visible points are the next iteration's own).
fn encode_pixels(pixels: &[PixelState]) -> Vec<u8> {
    let mut b = Vec::with_capacity(pixels.len() * PIXEL_STATE_BYTES);
    for p in pixels {
        let rgb = |c: Rgb| [c.r, c.g, c.b];
        let values =
            [rgb(p.direct), rgb(p.tau), rgb(p.vol_tau), rgb(p.beam_tau), rgb(p.guide_sums[0]), rgb(p.guide_sums[1])];
        for v in values.iter().flatten().chain(&[p.n, p.radius, p.vol_n, p.vol_radius, p.beam_n, p.beam_radius]) {
            b.extend_from_slice(&v.to_le_bytes());
        }
        b.extend_from_slice(&(p.near_edge as u32).to_le_bytes());
    }
    b
}

/// Reads what [`encode_pixels`] wrote into `pixels`; an error when the sizes differ.
fn decode_pixels(bytes: &[u8], pixels: &mut [PixelState]) -> Result<(), String> {
    if bytes.len() != pixels.len() * PIXEL_STATE_BYTES {
        return Err(format!(
            "the state holds SPPM statistics of {} bytes, this render's {} pixels need {}",
            bytes.len(),
            pixels.len(),
            pixels.len() * PIXEL_STATE_BYTES
        ));
    }
    for (p, c) in pixels.iter_mut().zip(bytes.chunks_exact(PIXEL_STATE_BYTES)) {
        let f = pixel_values(c)?;
        let rgb = |i: usize| Rgb::new(f[i], f[i + 1], f[i + 2]);
        (p.direct, p.tau, p.vol_tau, p.beam_tau) = (rgb(0), rgb(3), rgb(6), rgb(9));
        p.guide_sums = [rgb(12), rgb(15)];
        (p.n, p.radius, p.vol_n, p.vol_radius, p.beam_n, p.beam_radius) = (f[18], f[19], f[20], f[21], f[22], f[23]);
        p.near_edge = f[24].to_bits() != 0;
    }
    Ok(())
}

/// One pixel's values as [`encode_pixels`] wrote them, checked: finite statistics and positive
/// radii, as the iterations leave them.
fn pixel_values(c: &[u8]) -> Result<[f32; 25], String> {
    let mut f = [0.0f32; 25];
    for (v, x) in f.iter_mut().zip(c.chunks_exact(4)) {
        *v = f32::from_le_bytes([x[0], x[1], x[2], x[3]]);
    }
    if f[..24].iter().any(|v| !v.is_finite()) || [f[19], f[21], f[23]].iter().any(|&r| !(r > 0.0)) {
        return Err("render state damaged (SPPM statistics)".into());
    }
    Ok(f)
}

/// Whether `extra` (a render state's own part) holds sound SPPM statistics for a render of
/// `pixels` pixels.
pub(crate) fn check_state(extra: &[u8], pixels: usize) -> Result<(), String> {
    if extra.len() != pixels * PIXEL_STATE_BYTES {
        return Err(format!(
            "the state's SPPM statistics ({} bytes) do not fit this render's {pixels} pixels",
            extra.len()
        ));
    }
    extra.chunks_exact(PIXEL_STATE_BYTES).try_for_each(|c| pixel_values(c).map(|_| ()))
}

/// Which photons belong to a visible point's surface: the photon mapper's test (photons of its
/// own surface facing the same side, of others within its default normal threshold), so that a
/// wall's photons are not gathered on the floor it meets. `shape` is set per point.
const SURFACE_TEST: Lookup = Lookup {
    k: 1,
    r_max: f32::INFINITY,
    filter: KernelFilter::None,
    normal_threshold: 0.9,
    min_depth: 1,
    max_depth: u32::MAX,
    shape: u32::MAX,
};

/// Photons a volume or beam radius holds where a pixel first finds any: until then its radius
/// shrinks to the distance of this many photons (never grows), so a starting radius far too
/// large for a small, dense medium (1 % of the scene is a lot for a glass of milk) does not
/// leave a boundary bias that takes thousands of passes to shrink away. A count, not a
/// threshold on anything in the scene: every value gives a consistent estimate whose
/// expectation varies continuously with the scene; it only sets how fast the bias of the first
/// passes goes (Jensen's k-nearest rule, with a small k since the passes average the noise).
const START_PHOTONS: usize = 16;

/// Gathers volume photons at most `max_depth` deep along the beam `b` into the pixel's beam
/// statistics, the estimate made the film's colour by `to_film` (spectral transport).
fn gather_beam(
    px: &mut PixelState,
    b: &BeamPoint,
    map: &VolumeMap,
    max_depth: u32,
    alpha: f32,
    to_film: &impl Fn(Rgb) -> Rgb,
) {
    if px.beam_n == 0.0 {
        // at the median of the segment's transmittance, where its in-scattered light comes from
        if let Some(t) = TransmittanceMixture::new(b.sigma_t, b.length).map(|m| m.median()) {
            px.beam_radius = map.local_radius(b.o + b.d * t, START_PHOTONS, px.beam_radius);
        }
    }
    let r = px.beam_radius;
    let (phi, m) = map.gather_beam(b.o, b.d, b.length, r, max_depth, b.sigma_t, &b.phase, |t, x| {
        if b.beyond_walls(x) { 0.0 } else { b.disc_inside(t, r) }
    });
    if m == 0 {
        return;
    }
    let n_new = px.beam_n + alpha * m as f32;
    let shrink2 = n_new / (px.beam_n + m as f32);
    px.beam_tau = (px.beam_tau + to_film(b.beta * phi)) * shrink2;
    px.beam_n = n_new;
    px.beam_radius *= shrink2.sqrt();
}

/// Gathers volume photons at most `max_depth` deep at `v` into the pixel's volume statistics,
/// the estimate made the film's colour by `to_film` (spectral transport).
fn gather_volume(
    px: &mut PixelState,
    v: &VolumePoint,
    map: &VolumeMap,
    max_depth: u32,
    alpha: f32,
    to_film: &impl Fn(Rgb) -> Rgb,
) {
    if px.vol_n == 0.0 {
        px.vol_radius = map.local_radius(v.p, START_PHOTONS, px.vol_radius);
    }
    let (phi, m) = map.gather(v.p, v.d, px.vol_radius, max_depth, &v.phase);
    if m == 0 {
        return;
    }
    let n_new = px.vol_n + alpha * m as f32;
    let shrink = (n_new / (px.vol_n + m as f32)).cbrt();
    px.vol_tau = (px.vol_tau + to_film(v.beta * phi)) * shrink.powi(3);
    px.vol_n = n_new;
    px.vol_radius *= shrink;
}
