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
//! Gathering per pixel (rather than scattering photons into pixels with atomic adds) keeps
//! images bit-identical at any thread count. A pixel's visible points are placed by filter
//! importance sampling ([`FilterSampler`]): their plain average is the pixel's filtered value,
//! so the sensor's (or `--rfilter`'s) pixel filter is honoured.

use std::time::Instant;

use rayon::prelude::*;

use super::continuation::{DepthLimit, PathState, Roulette};
use crate::bsdf::{Part, TransportMode};
use crate::film::{Film, Filter, FilterSampler};
use crate::geometry::SurfaceInteraction;
use crate::integrator::lighting::{Sampled, emission_weight, environment_radiance, sample_light, sample_light_part};
use crate::math::{PI, Ray, Rgb, Vec2, Vec3};
use crate::photon::{KdTree, TraceSettings, trace_indirect_photons};
use crate::render::{PassPlanner, RenderControl, RenderJob, RenderOutput, Stage};
use crate::sampler::Sampler;
use crate::scene::Scene;
use crate::sensor::Sensor;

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
}

impl Default for SppmConfig {
    fn default() -> Self {
        SppmConfig {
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
}

#[derive(Clone)]
struct VisiblePoint {
    si: SurfaceInteraction,
    beta: Rgb,
    /// Segments from the camera.
    depth: u32,
}

/// The image so far: each pixel's `Ld/iterations + τ/(iterations·π r²)`, in a box-filtered
/// film (the filter is already in the visible points' placement).
fn develop(pixels: &[PixelState], w: u32, h: u32, iterations: u32) -> Film {
    let mut film = Film::new(w, h, 1, Filter::Box);
    let mut tile = film.tile(0, 0, w, h);
    let iters = iterations.max(1) as f32;
    for (i, px) in pixels.iter().enumerate() {
        let l = px.direct / iters + px.tau / (iters * PI * px.radius * px.radius);
        let (x, y) = ((i as u32 % w) as f32 + 0.5, (i as u32 / w) as f32 + 0.5);
        tile.add_sample(Vec2::new(x, y), &[if l.is_finite() { l } else { Rgb::BLACK }]);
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
    let mut pixels =
        vec![PixelState { direct: Rgb::BLACK, tau: Rgb::BLACK, n: 0.0, radius: r0, vp: None }; (w * h) as usize];
    let trace = TraceSettings {
        global_photons: 0,
        caustic_photons: 0,
        max_segments: (cfg.max_depth >= 0).then(|| (cfg.max_depth - 1).max(0) as u32),
        seed: job.seed,
        sampler: sensor.sampler,
        max_emit_factor: 1,
    };
    let filter = FilterSampler::new(sensor.filter);
    let mut out = RenderOutput::empty(Film::new(w, h, 1, Filter::Box), vec!["rgb"], "iterations");
    let per_iter = cfg.photons_per_iteration as u64;
    let total = budget.samples.map(|n| n as u64).unwrap_or(0);
    while let Some(_one) = planner.next_pass() {
        let t = Instant::now();
        let it = planner.done();
        if control.cancelled() {
            out.interrupted = true;
            break;
        }
        // 1. visible points and direct light
        let camera_rays: u64 = pixels
            .par_chunks_mut(w as usize)
            .enumerate()
            .map(|(y, row)| {
                let mut sampler = Sampler::new(sensor.sampler, job.seed);
                let mut count = 0;
                for (x, px) in row.iter_mut().enumerate() {
                    sampler.start(y as u64 * w as u64 + x as u64, it);
                    let (offset, weight) = filter.sample(sampler.next_2d());
                    let film = Vec2::new(x as f32 + 0.5, y as f32 + 0.5) + offset;
                    let ray = sensor.ray(film, sampler.next_2d());
                    let (ld, vp, r) = camera_path(scene, cfg, ray, &mut sampler);
                    px.direct += ld * weight;
                    px.vp = vp.map(|v| VisiblePoint { beta: v.beta * weight, ..v });
                    count += r;
                }
                count
            })
            .sum();
        out.rays += camera_rays;
        // 2. this iteration's photons
        let Some(photons) = trace_indirect_photons(scene, &trace, it as u64 * per_iter, per_iter, control) else {
            out.interrupted = true;
            break;
        };
        let positions: Vec<Vec3> = photons.iter().map(|p| p.position()).collect();
        let (tree, perm) = KdTree::build(&positions);
        let photons: Vec<_> = perm.iter().map(|&i| photons[i as usize]).collect();
        // 3. gathering and the progressive update
        pixels.par_iter_mut().for_each(|px| {
            let Some(vp) = px.vp.take() else { return };
            let si = &vp.si;
            let n = if si.wi.dot(si.sh.z) >= 0.0 { si.sh.z } else { -si.sh.z };
            let cap = if cfg.max_depth < 0 { u32::MAX } else { (cfg.max_depth as u32).saturating_sub(vp.depth) };
            let bsdf = scene.bsdf(si);
            let wi = si.wi_local();
            let mut phi = Rgb::BLACK;
            let mut m = 0u32;
            tree.within(si.p, px.radius, |i, _| {
                let ph = &photons[i];
                if ph.depth() > cap
                    || ph.normal_unnormalised().dot(n) <= 0.0
                    || ph.direction_unnormalised().dot(n) <= 0.0
                {
                    return;
                }
                let wp = si.sh.to_local(ph.direction());
                if wp.z.abs() < 1e-4 {
                    return;
                }
                let f = bsdf.eval_part(Part::Diffuse, si.uv, wi, wp, TransportMode::Radiance) / wp.z.abs();
                phi += f * ph.power();
                m += 1;
            });
            if m > 0 {
                let n_new = px.n + cfg.alpha * m as f32;
                let r_new = px.radius * (n_new / (px.n + m as f32)).sqrt();
                px.tau = (px.tau + vp.beta * phi) * ((r_new * r_new) / (px.radius * px.radius));
                px.n = n_new;
                px.radius = r_new;
            }
        });
        planner.finished(1, t.elapsed().as_secs_f64());
        out.samples = planner.done();
        out.passes = planner.passes();
        out.photons += per_iter;
        control.progress(Stage::Render, out.samples as u64, total);
        out.film = develop(&pixels, w, h, out.samples);
        control.pass_finished(&out.film, &out.status(start));
    }
    out.film = develop(&pixels, w, h, out.samples);
    out.elapsed = start.elapsed();
    out.notes = vec![format!("sppm: {} iterations of {per_iter} photons, initial radius {r0:.4}", out.samples)];
    out
}

/// A camera path to the first vertex with a diffuse part: the light it collects on the way
/// (emission, and light sampling at every non-specular vertex), the visible point, and the rays
/// traced. The visible point's photons give the light its diffuse part reflects; the rest of
/// its BSDF (a coating, a glossy lobe) is path-traced on from there, since gathering photons
/// through a sharp lobe would be all noise.
fn camera_path(
    scene: &Scene,
    cfg: &SppmConfig,
    mut ray: Ray,
    sampler: &mut Sampler,
) -> (Rgb, Option<VisiblePoint>, u64) {
    let limit = DepthLimit(cfg.max_depth);
    let roulette = Roulette::FromDepth(cfg.rr_depth.max(0) as u32);
    let mut l = Rgb::BLACK;
    let mut path = PathState::new(Rgb::WHITE);
    let mut rays = 0;
    let mut prev = Sampled::Specular;
    let mut visible: Option<VisiblePoint> = None;
    loop {
        rays += 1;
        let Some(si) = scene.intersect(&ray) else {
            if !(path.depth == 0 && cfg.hide_emitters) {
                l += path.beta * environment_radiance(scene, ray.d, prev);
            }
            return (l, visible, rays);
        };
        // segments from the camera to this vertex
        let depth = path.depth + 1;
        if let Some((ei, area)) = scene.area_emitter(&si) {
            if !(depth == 1 && cfg.hide_emitters) {
                l += path.beta * area.eval(&si) * emission_weight(scene, prev, ei, si.p, si.sh.z);
            }
        }
        if !limit.allows(depth + 1) || depth > 1024 {
            return (l, visible, rays);
        }
        let bsdf = scene.bsdf(&si);
        let lobes = bsdf.lobes();
        if visible.is_none() && bsdf.has_part(Part::Diffuse) {
            // direct light for the diffuse part (gathering never finds emitters: no MIS)
            let (d, r) = sample_light_part(scene, &si, sampler, 1.0, 0.0, Some(Part::Diffuse));
            l += path.beta * d;
            rays += r;
            visible = Some(VisiblePoint { si, beta: path.beta, depth });
            if !bsdf.has_part(Part::Rest) {
                return (l, visible, rays);
            }
            if lobes.glossy {
                let (d, r) = sample_light_part(scene, &si, sampler, 1.0, 1.0, Some(Part::Rest));
                l += path.beta * d;
                rays += r;
            }
            let Some(bs) = bsdf.sample_part(
                Part::Rest,
                si.uv,
                si.wi_local(),
                sampler.next_1d(),
                sampler.next_2d(),
                TransportMode::Radiance,
            ) else {
                return (l, visible, rays);
            };
            let Some(next) = path.continue_with(&si, bs, sampler, TransportMode::Radiance, roulette) else {
                return (l, visible, rays);
            };
            prev = if bs.delta { Sampled::Specular } else { Sampled::smooth(si.p, bs.pdf) };
            ray = next.ray;
            continue;
        }
        // before the visible point (no diffuse part yet), or path tracing after it
        let smooth = lobes.has_smooth();
        if smooth {
            let (d, r) = sample_light(scene, &si, sampler, 1.0, 1.0);
            l += path.beta * d;
            rays += r;
        }
        let Some(next) = path.scatter(&si, bsdf, sampler, TransportMode::Radiance, roulette) else {
            return (l, visible, rays);
        };
        prev = if next.sample.delta || !smooth { Sampled::Specular } else { Sampled::smooth(si.p, next.sample.pdf) };
        ray = next.ray;
    }
}
