//! The render driver: samples the image in passes of whole samples per pixel, tiles in
//! parallel, with progress reporting, cancellation and a time budget.
//!
//! Pass sizes are a fixed function of the sample count and every sample's random numbers
//! depend only on (seed, pixel, sample index), and tiles are merged in a fixed order, so the
//! image is bit-identical for any thread count. An interrupted render keeps every finished pass.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use rayon::prelude::*;

use crate::film::Film;
use crate::integrator::{Integrator, IntegratorConfig, MAX_LAYERS, SampleContext};
use crate::math::{Rgb, Vec2};
use crate::sampler::Sampler;
use crate::scene::Scene;

/// How the caller follows and steers a render. The library calls these from worker threads.
pub trait RenderControl: Sync {
    /// Work done so far in the current stage (`done` of `total` units, e.g. samples).
    fn progress(&self, _stage: Stage, _done: u64, _total: u64) {}
    /// Polled between tiles; returning true stops the render after keeping finished passes.
    fn cancelled(&self) -> bool {
        false
    }
}

/// Stages reported to [`RenderControl::progress`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// Tracing photons (units: photons emitted).
    Photons,
    /// Rendering the image (units: pixel samples).
    Render,
}

/// A control that reports nothing and never cancels.
pub struct Silent;
impl RenderControl for Silent {}

/// Settings of one render.
#[derive(Clone, Debug)]
pub struct RenderOptions {
    /// Samples per pixel (the most that will be taken under a time budget).
    pub spp: u32,
    pub seed: u64,
    /// Worker threads; `None` uses every core.
    pub threads: Option<usize>,
    /// Stop at the first pass boundary after this much time.
    pub time_limit: Option<Duration>,
    /// Tile edge in pixels.
    pub tile_size: u32,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions { spp: 16, seed: 0, threads: None, time_limit: None, tile_size: 32 }
    }
}

/// What a render produced.
pub struct RenderOutput {
    pub film: Film,
    /// Names of the film's layers (the image first).
    pub layer_names: Vec<&'static str>,
    /// Samples per pixel in the film.
    pub spp: u32,
    /// True when cancelled before reaching the requested sample count.
    pub interrupted: bool,
    /// Rays traced.
    pub rays: u64,
    /// Wall-clock time of the render.
    pub elapsed: Duration,
    /// Time spent preparing the integrator (tracing photons).
    pub prepare_time: Duration,
    /// One-line summaries of what preparation built (photon maps and their sizes).
    pub notes: Vec<String>,
}

/// Pass sizes: 1, 1, 2, 4, … doubling up to 16, then 16 at a time, summing to `spp`.
pub fn pass_schedule(spp: u32) -> Vec<u32> {
    let mut passes = Vec::new();
    let mut done = 0u32;
    let mut next = 1u32;
    while done < spp {
        let n = next.min(spp - done);
        passes.push(n);
        done += n;
        if passes.len() > 1 {
            next = (next * 2).min(16);
        }
    }
    passes
}

/// Runs `f` on a pool of `threads` workers (or the global pool).
pub fn with_threads<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> T {
    match threads {
        Some(n) => match rayon::ThreadPoolBuilder::new().num_threads(n.max(1)).build() {
            Ok(pool) => pool.install(f),
            Err(_) => f(),
        },
        None => f(),
    }
}

/// Renders `scene` with the integrator `config` (usually `scene.integrator`): prepares it (for
/// the photon mapper: traces the photon maps), then samples the image.
pub fn render(
    scene: &Scene,
    config: &IntegratorConfig,
    opts: &RenderOptions,
    control: &dyn RenderControl,
) -> RenderOutput {
    if let IntegratorConfig::Sppm(c) = config {
        return with_threads(opts.threads, || crate::integrator::sppm::render(scene, c, opts, control));
    }
    with_threads(opts.threads, || {
        let start = Instant::now();
        let layer_names = config.layer_names();
        match Integrator::prepare(config, scene, opts.seed, opts.spp, control) {
            Some(integrator) => {
                let prepare_time = start.elapsed();
                let mut out = render_in_pool(scene, &integrator, layer_names, opts, control, start);
                out.prepare_time = prepare_time;
                out.notes = integrator.notes();
                out
            }
            None => {
                let (w, h) = scene.resolution();
                let film = Film::new(w, h, layer_names.len(), scene.sensor.filter);
                RenderOutput {
                    film,
                    layer_names,
                    spp: 0,
                    interrupted: true,
                    rays: 0,
                    elapsed: start.elapsed(),
                    prepare_time: start.elapsed(),
                    notes: Vec::new(),
                }
            }
        }
    })
}

fn render_in_pool(
    scene: &Scene,
    integrator: &Integrator,
    layer_names: Vec<&'static str>,
    opts: &RenderOptions,
    control: &dyn RenderControl,
    start: Instant,
) -> RenderOutput {
    let (w, h) = scene.resolution();
    let mut film = Film::new(w, h, layer_names.len(), scene.sensor.filter);
    let ts = opts.tile_size.max(1);
    let tiles: Vec<(u32, u32)> =
        (0..h.div_ceil(ts)).flat_map(|ty| (0..w.div_ceil(ts)).map(move |tx| (tx * ts, ty * ts))).collect();
    let total = w as u64 * h as u64 * opts.spp as u64;
    let done = AtomicU64::new(0);
    let rays = AtomicU64::new(0);
    let mut spp_done = 0u32;
    let mut interrupted = false;
    for pass in pass_schedule(opts.spp) {
        if let Some(limit) = opts.time_limit {
            if start.elapsed() >= limit && spp_done > 0 {
                break;
            }
        }
        let first = spp_done;
        let results: Vec<Option<crate::film::FilmTile>> = tiles
            .par_iter()
            .map(|&(x0, y0)| {
                if control.cancelled() {
                    return None;
                }
                let (x1, y1) = ((x0 + ts).min(w), (y0 + ts).min(h));
                let mut tile = film.tile(x0, y0, x1, y1);
                let mut sampler = Sampler::new(scene.sensor.sampler, opts.seed);
                let mut ctx = SampleContext { sampler: &mut sampler, rays: 0, sample_index: 0 };
                let mut values = [Rgb::BLACK; MAX_LAYERS];
                let n_layers = layer_names.len();
                for y in y0..y1 {
                    for x in x0..x1 {
                        let pixel = y as u64 * w as u64 + x as u64;
                        for s in first..first + pass {
                            ctx.sampler.start(pixel, s);
                            ctx.sample_index = s;
                            let film_pos = Vec2::new(x as f32, y as f32) + ctx.sampler.next_2d();
                            let u_lens = ctx.sampler.next_2d();
                            let ray = scene.camera_ray(film_pos, u_lens);
                            values[..n_layers].fill(Rgb::BLACK);
                            integrator.li(scene, &ray, &mut ctx, &mut values[..n_layers]);
                            tile.add_sample(film_pos, &values[..n_layers]);
                        }
                    }
                }
                rays.fetch_add(ctx.rays, Ordering::Relaxed);
                let n = (x1 - x0) as u64 * (y1 - y0) as u64 * pass as u64;
                let d = done.fetch_add(n, Ordering::Relaxed) + n;
                control.progress(Stage::Render, d, total);
                Some(tile)
            })
            .collect();
        if results.iter().any(|t| t.is_none()) {
            interrupted = true;
            break;
        }
        for t in results.iter().flatten() {
            film.merge(t);
        }
        spp_done += pass;
    }
    RenderOutput {
        film,
        layer_names,
        spp: spp_done,
        interrupted,
        rays: rays.load(Ordering::Relaxed),
        elapsed: start.elapsed(),
        prepare_time: Duration::ZERO,
        notes: Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedule_sums_and_is_deterministic() {
        for spp in [1u32, 2, 7, 64, 1000] {
            let s = pass_schedule(spp);
            assert_eq!(s.iter().sum::<u32>(), spp);
            assert!(s.iter().all(|p| (1..=16).contains(p)));
        }
        assert_eq!(pass_schedule(8), vec![1, 1, 2, 4]);
    }
}
