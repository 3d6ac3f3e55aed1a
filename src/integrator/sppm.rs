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
//! images bit-identical at any thread count.

use std::time::{Duration, Instant};

use rayon::prelude::*;

use crate::bsdf::TransportMode;
use crate::film::{Film, Filter};
use crate::geometry::SurfaceInteraction;
use crate::integrator::lighting::{Sampled, emission_weight, environment_radiance, sample_light};
use crate::math::{PI, Ray, Rgb, Vec2, Vec3};
use crate::photon::{KdTree, TraceSettings, trace_indirect_photons};
use crate::render::{RenderControl, RenderOptions, RenderOutput, Stage};
use crate::sampler::Sampler;
use crate::scene::Scene;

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

/// Renders with SPPM. `opts.spp` is the number of iterations unless the configuration sets it.
pub fn render(scene: &Scene, cfg: &SppmConfig, opts: &RenderOptions, control: &dyn RenderControl) -> RenderOutput {
    let start = Instant::now();
    let (w, h) = scene.resolution();
    let (_, scene_radius) = scene.bounds().bounding_sphere();
    let r0 = if cfg.initial_radius > 0.0 { cfg.initial_radius } else { 0.01 } * scene_radius.max(1e-6);
    let iterations = cfg.iterations.unwrap_or(opts.spp).max(1);
    let mut pixels =
        vec![PixelState { direct: Rgb::BLACK, tau: Rgb::BLACK, n: 0.0, radius: r0, vp: None }; (w * h) as usize];
    let trace = TraceSettings {
        global_photons: 0,
        caustic_photons: 0,
        max_segments: (cfg.max_depth >= 0).then(|| (cfg.max_depth - 1).max(0) as u32),
        seed: opts.seed,
        sampler: scene.sensor.sampler,
        max_emit_factor: 1,
    };
    let mut done = 0u32;
    let mut rays = 0u64;
    let mut interrupted = false;
    let per_iter = cfg.photons_per_iteration as u64;
    for it in 0..iterations {
        if let Some(limit) = opts.time_limit {
            if start.elapsed() >= limit && done > 0 {
                break;
            }
        }
        if control.cancelled() {
            interrupted = true;
            break;
        }
        // 1. visible points and direct light
        let camera_rays: u64 = pixels
            .par_chunks_mut(w as usize)
            .enumerate()
            .map(|(y, row)| {
                let mut sampler = Sampler::new(scene.sensor.sampler, opts.seed);
                let mut count = 0;
                for (x, px) in row.iter_mut().enumerate() {
                    sampler.start(y as u64 * w as u64 + x as u64, it);
                    let film = Vec2::new(x as f32, y as f32) + sampler.next_2d();
                    let ray = scene.camera_ray(film, sampler.next_2d());
                    let (ld, vp, r) = camera_path(scene, cfg, ray, &mut sampler);
                    px.direct += ld;
                    px.vp = vp;
                    count += r;
                }
                count
            })
            .sum();
        rays += camera_rays;
        // 2. this iteration's photons
        let Some(photons) = trace_indirect_photons(scene, &trace, it as u64 * per_iter, per_iter, control) else {
            interrupted = true;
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
                let f = bsdf.eval(si.uv, wi, wp, TransportMode::Radiance) / wp.z.abs();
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
        done += 1;
        control.progress(Stage::Render, done as u64, iterations as u64);
    }
    let mut film = Film::new(w, h, 1, Filter::Box);
    let mut tile = film.tile(0, 0, w, h);
    let iters = done.max(1) as f32;
    for (i, px) in pixels.iter().enumerate() {
        let l = px.direct / iters + px.tau / (iters * PI * px.radius * px.radius);
        let (x, y) = ((i as u32 % w) as f32 + 0.5, (i as u32 / w) as f32 + 0.5);
        tile.add_sample(Vec2::new(x, y), &[if l.is_finite() { l } else { Rgb::BLACK }]);
    }
    film.merge(&tile);
    RenderOutput {
        film,
        layer_names: vec!["rgb"],
        spp: done,
        interrupted: interrupted && done < iterations,
        rays,
        elapsed: start.elapsed(),
        prepare_time: Duration::ZERO,
        notes: vec![format!("sppm: {done} iterations of {per_iter} photons, initial radius {r0:.4}")],
    }
}

/// A camera path to the first diffuse vertex: the light it collects on the way (emission, and
/// light sampling at every non-specular vertex), the visible point, and the rays traced.
fn camera_path(
    scene: &Scene,
    cfg: &SppmConfig,
    mut ray: Ray,
    sampler: &mut Sampler,
) -> (Rgb, Option<VisiblePoint>, u64) {
    let mut l = Rgb::BLACK;
    let mut beta = Rgb::WHITE;
    let mut depth = 0u32;
    let mut rays = 0;
    let mut prev = Sampled::Specular;
    // once the visible point is taken, the path only goes on through delta lobes (a plastic's
    // coating), path-traced: the visible point covers everything else
    let mut visible: Option<VisiblePoint> = None;
    loop {
        rays += 1;
        let Some(si) = scene.intersect(&ray) else {
            if !(depth == 0 && cfg.hide_emitters) {
                l += beta * environment_radiance(scene, ray.d, prev);
            }
            return (l, visible, rays);
        };
        depth += 1;
        if let Some((ei, area)) = scene.area_emitter(&si) {
            if !(depth == 1 && cfg.hide_emitters) {
                l += beta * area.eval(&si) * emission_weight(scene, prev, ei, si.p, si.sh.z);
            }
        }
        if cfg.max_depth >= 0 && depth >= cfg.max_depth as u32 || depth > 1024 {
            return (l, visible, rays);
        }
        let bsdf = scene.bsdf(&si);
        let lobes = bsdf.lobes();
        let smooth = lobes.has_smooth();
        let becomes_visible = lobes.diffuse && visible.is_none();
        if smooth {
            // light sampling, MIS-weighted against the BSDF sample taken next (none at a
            // visible point, whose photons give everything but direct light)
            let (d, r) = sample_light(scene, &si, sampler, 1.0, if becomes_visible { 0.0 } else { 1.0 });
            l += beta * d;
            rays += r;
        }
        if becomes_visible {
            visible = Some(VisiblePoint { si, beta, depth });
            if !lobes.delta {
                return (l, visible, rays);
            }
        }
        let Some(bs) = bsdf.sample(si.uv, si.wi_local(), sampler.next_1d(), sampler.next_2d(), TransportMode::Radiance)
        else {
            return (l, visible, rays);
        };
        if becomes_visible && !bs.delta {
            return (l, visible, rays);
        }
        beta *= bs.weight;
        prev = if bs.delta || !smooth { Sampled::Specular } else { Sampled::smooth(si.p, bs.pdf) };
        ray = si.spawn_ray(si.sh.to_world(bs.wo));
        if depth as i32 >= cfg.rr_depth {
            let q = beta.max_channel().min(0.95);
            if !(q > 0.0) || sampler.next_1d() >= q {
                return (l, visible, rays);
            }
            beta /= q;
        }
    }
}
