//! Light tracing (Mitsuba 3's `ptracer`): paths start at the emitters and every vertex is
//! connected to the camera's lens, splatting its contribution wherever on the film it lands.
//! The adjoint of path tracing: it finds caustics seen directly (light → specular → diffuse →
//! camera) that a path tracer struggles with, and cannot see specular surfaces at all.
//!
//! As in Mitsuba, each light path is paired with one sample of the emitters seen directly: a
//! point on an area emitter (or a direction of an environment, from the lens) connected to the
//! camera, so that `max_depth` 1 shows the lights alone. Delta lights cannot be seen.
//!
//! A pass traces `spp · W · H` light paths (`spp` of the pass) in fixed batches, each batch
//! splatting into its own list; lists are merged in batch order, so the image is bit-identical
//! at any thread count. The film's splat scale is `W·H / paths traced`
//! ([`crate::sensor::camera`] derives the connection factor).

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use rayon::prelude::*;

use super::driver;
use super::guides::Guides;
use crate::bsdf::TransportMode;
use crate::film::SplatList;
use crate::light::Emitter;
use crate::math::{Ray, Rgb, offset_ray_origin};
use crate::render::{PassPlanner, RenderControl, RenderJob, RenderOutput, Stage};
use crate::sampler::Sampler;
use crate::scene::Scene;
use crate::sensor::{Camera, Sensor};
use crate::spectral::wavelengths::{SampledWavelengths, Wavelengths};
use crate::transport::continuation::{DepthLimit, PathState, Roulette};
use crate::transport::event_limit::{EVENT_LIMIT, SectionCuts, record_cut};
use crate::transport::lens::splat_lens_connection;

/// Parameters of the particle tracer (Mitsuba 3's names).
#[derive(Clone, Debug)]
pub struct ParticleTracerConfig {
    /// Longest path in segments, light to camera (−1: unlimited; 1: the lights alone).
    pub max_depth: i32,
    /// Scattering events from which Russian roulette may end light paths.
    pub rr_depth: i32,
    /// Do not show emitters seen directly.
    pub hide_emitters: bool,
    /// Light paths per pixel in one pass (at most).
    pub samples_per_pass: Option<u32>,
    /// Denoising guide layers (`albedo`, `normal`) after the integrator's own.
    pub guides: crate::integrator::guides::Guides,
}

impl Default for ParticleTracerConfig {
    fn default() -> Self {
        ParticleTracerConfig {
            max_depth: -1,
            rr_depth: 5,
            hide_emitters: false,
            samples_per_pass: None,
            guides: Guides::default(),
        }
    }
}

/// Light paths per batch: fixed, so that results do not depend on the thread count.
const BATCH: u64 = 8192;
/// Batches traced before their splats are merged (bounds the memory of pending splats).
const BATCHES_PER_ROUND: u64 = 32;
/// Keeps light-path streams apart from camera and photon streams.
const STREAM_SALT: u64 = 0x6a09_e667_f3bc_c908;

/// Renders with light tracing until the budget (light paths per pixel, or seconds) is spent.
pub fn render(
    cfg: &ParticleTracerConfig,
    scene: &Scene,
    sensor: &Sensor,
    job: &RenderJob,
    control: &dyn RenderControl,
) -> RenderOutput {
    let start = Instant::now();
    let budget = job.budget.or_samples(sensor.spp);
    let mut planner = PassPlanner::new(budget, start, cfg.samples_per_pass.unwrap_or(16).max(1));
    let names: Vec<&'static str> = std::iter::once("rgb").chain(cfg.guides.names()).collect();
    let mut out = RenderOutput::empty(sensor.film(names.len()), names, "light paths per pixel");
    let (w, h) = sensor.resolution();
    let pixels = w as u64 * h as u64;
    let total = budget.samples.map(|s| s as u64 * pixels).unwrap_or(0);
    if let Some(state) = &job.resume {
        state.restore(&mut out, &mut planner);
    }
    let rays = AtomicU64::new(out.rays);
    let cuts = SectionCuts::new();
    'passes: while let Some(n) = planner.next_pass() {
        let t = Instant::now();
        let first = planner.done() as u64 * pixels;
        let end = first + n as u64 * pixels;
        let batches: Vec<(u64, u64)> =
            (first..end).step_by(BATCH as usize).map(|a| (a, (a + BATCH).min(end))).collect();
        // a pass is merged whole or not at all, so an interrupted render keeps whole passes
        let mut pass_splats: Vec<SplatList> = Vec::with_capacity(batches.len());
        for round in batches.chunks(BATCHES_PER_ROUND as usize) {
            let lists: Vec<Option<SplatList>> = round
                .par_iter()
                .map(|&(a, b)| {
                    if control.cancelled() {
                        return None;
                    }
                    cuts.unit(|| {
                        let mut splats = SplatList::new();
                        let mut sampler = Sampler::new(sensor.sampler, job.seed);
                        let mut r = 0;
                        for i in a..b {
                            r += trace_path(cfg, scene, sensor, i, &mut sampler, &mut splats);
                        }
                        rays.fetch_add(r, Ordering::Relaxed);
                        Some(splats)
                    })
                })
                .collect();
            if lists.iter().any(|l| l.is_none()) {
                out.interrupted = true;
                break 'passes;
            }
            pass_splats.extend(lists.into_iter().flatten());
            let done = round.last().map(|r| r.1).unwrap_or(first);
            control.progress(Stage::Render, done, total);
        }
        if cfg.guides.count() > 0 {
            // the guides by camera samples (which add weight, not light, to the image layer)
            let guides = GuideSamples(cfg.guides);
            let done = planner.done();
            let Some(r) =
                driver::render_pass(&guides, scene, sensor, &mut out.film, done, n, job.seed, |_| {}, control)
            else {
                out.interrupted = true;
                break 'passes;
            };
            rays.fetch_add(r, Ordering::Relaxed);
        }
        for l in &pass_splats {
            out.film.add_splats(l);
        }
        planner.finished(n, t.elapsed().as_secs_f64());
        out.samples = planner.done();
        out.passes = planner.passes();
        out.film.set_splat_scale(1.0 / out.samples as f64);
        control.pass_finished(&out.film, &out.status(start));
        out.rays = rays.load(Ordering::Relaxed);
        crate::resume::offer(control, &planner, &out, Vec::new);
    }
    out.rays = rays.load(Ordering::Relaxed);
    crate::resume::offer_when_stopped(control, &planner, &out, Vec::new);
    cuts.finish();
    out.elapsed = start.elapsed();
    out
}

/// Camera samples that estimate nothing but the denoising guides (the image is the splats').
struct GuideSamples(Guides);

impl driver::PixelEstimator for GuideSamples {
    fn layer_names(&self) -> Vec<&'static str> {
        std::iter::once("rgb").chain(self.0.names()).collect()
    }

    fn estimate(&self, _: &Scene, _: &Sensor, _: &crate::math::Ray, ctx: &mut driver::SampleContext, _: &mut [Rgb]) {
        ctx.rays += 1;
    }

    fn guides(&self) -> Guides {
        self.0
    }
}

/// Traces light path `index` (and its sample of the emitters seen directly), adding its
/// connections to `splats`. Returns the rays traced.
fn trace_path(
    cfg: &ParticleTracerConfig,
    scene: &Scene,
    sensor: &Sensor,
    index: u64,
    sampler: &mut Sampler,
    splats: &mut SplatList,
) -> u64 {
    // the stream changes every 2³² paths, so that very long renders never repeat
    sampler.start(STREAM_SALT ^ (index >> 32).wrapping_mul(0x9e37_79b9_7f4a_7c15), index as u32);
    // the path's time, uniform over the shutter; what it splats is weighed by the exposure
    // of the line it lands on (1 for a global shutter)
    let time = sensor.light_time(|| sampler.next_1d());
    let camera = &*sensor.camera.at_time(time);
    // in spectral transport the path's wavelengths (hero sampling), one more number
    let wl =
        if scene.spectral { SampledWavelengths::sample(sampler.next_1d()).wavelengths() } else { Wavelengths::RGB };
    let limit = DepthLimit(cfg.max_depth);
    let mut rays = 0;
    if !cfg.hide_emitters && cfg.max_depth != 0 {
        rays += visible_emitter(scene, sensor, camera, time, wl, sampler, splats);
    }
    let Some((ei, pmf, _)) = scene.sample_emitter(sampler.next_1d()) else { return rays };
    let (u_pos, u_dir, u_pick) = (sampler.next_2d(), sampler.next_2d(), sampler.next_u64());
    let Some(es) = scene.emitter_at(ei, time).sample_le(&scene.shapes, u_pos, u_dir, u_pick, wl) else { return rays };
    if !(pmf > 0.0) {
        return rays;
    }
    let mut path = PathState::new(es.weight / pmf);
    let roulette = Roulette::FromDepth(cfg.rr_depth.max(0) as u32);
    let mut ray = es.ray.at_time(time);
    for events in 1.. {
        if events > EVENT_LIMIT {
            record_cut();
            break;
        }
        rays += 1;
        let Some(si) = scene.intersect(&ray).map(|si| si.at_wavelengths(wl)) else { break };
        // the vertex is `depth + 1` segments from the light; its connection adds one more
        if !limit.allows(path.depth + 2) {
            break;
        }
        let bsdf = scene.bsdf(&si);
        if bsdf.lobes().has_smooth() {
            let u_lens = sampler.next_2d();
            let beta = path.mis_beta();
            rays += splat_lens_connection(scene, sensor, camera, &si, bsdf, beta, time, u_lens, splats, |_, _, _| {
                Rgb::WHITE
            });
        }
        let Some(next) = path.scatter(&si, bsdf, sampler, TransportMode::Importance, roulette) else { break };
        ray = next.ray;
    }
    rays
}

/// One sample of the emitters the camera (placed at `time`) sees directly, splatted: a point on
/// an area emitter connected to the lens, or a direction of an environment emitter seen from
/// it. Returns the rays traced.
fn visible_emitter(
    scene: &Scene,
    sensor: &Sensor,
    camera: &Camera,
    time: f32,
    wl: Wavelengths,
    sampler: &mut Sampler,
    splats: &mut SplatList,
) -> u64 {
    let Some((ei, pmf, _)) = scene.sample_emitter(sampler.next_1d()) else { return 0 };
    let (u, u_pick, u_lens) = (sampler.next_2d(), sampler.next_u64(), sampler.next_2d());
    match &scene.emitters[ei] {
        Emitter::Area(a) => {
            let ps = scene.shapes[a.shape as usize].sample_position(u, u_pick);
            let Some(c) = camera.sample_lens_connection(ps.p, u_lens) else { return 0 };
            let cos = ps.n.dot(c.wi);
            if !(cos > 0.0 && ps.pdf > 0.0 && pmf > 0.0) {
                return 0;
            }
            let exposure = sensor.exposure_weight(c.film, time);
            let le = a.radiance_at(ps.uv, wl);
            let contribution = wl.film_rgb(le * (cos * c.weight * exposure / (ps.pdf * pmf)));
            let o = offset_ray_origin(ps.p, ps.n, c.wi);
            let d = c.lens - o;
            let dist = d.length();
            if !(dist > 0.0) {
                return 0;
            }
            if !scene.occluded(&Ray::bounded(o, d / dist, 0.0, dist * (1.0 - 1e-4)).at_time(time)) {
                splats.add(c.film, contribution);
            }
            1
        }
        e @ (Emitter::Constant(_) | Emitter::EnvMap(_)) => {
            let Some(ls) = e.sample_li(&scene.shapes, camera.position(), u, u_pick, wl) else { return 0 };
            let Some((o, film, weight)) = camera.sample_lens_direction(ls.wi, u_lens) else { return 0 };
            if !(pmf > 0.0) {
                return 0;
            }
            if !scene.occluded(&Ray::new(o, ls.wi).at_time(time)) {
                let exposure = sensor.exposure_weight(film, time);
                splats.add(film, wl.film_rgb(ls.radiance * (weight * exposure / (ls.pdf * pmf))));
            }
            1
        }
        _ => 0,
    }
}
