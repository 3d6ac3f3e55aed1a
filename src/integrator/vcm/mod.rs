//! Vertex connection and merging (Georgiev, Křivánek, Davidovič & Slusallek 2012) and the
//! estimators it unifies, from one code path as in SmallVCM: `bdpt` (Mitsuba 0.6's
//! bidirectional path tracer: every `(s, t)` connection) and `vcm` with a `mode` of `vcm`
//! (connections and merges), `bpt`, `ppm` (progressive photon mapping: one unweighted merge
//! at the first smooth camera vertex), `bpm` (merges at every smooth camera vertex, weighted
//! together), `pt` (path tracing with light sampling) and `lt` (light tracing), so that each
//! technique can be checked alone against the others.
//!
//! **Iterations.** Iteration `i` traces one light path per pixel (`N = W·H`, or `k` a pixel
//! with `light_paths_per_pixel`; emitters chosen by power), keeps their vertices on smooth
//! surfaces, splats their lens connections, then traces
//! one camera path per pixel, which connects to the vertices of its own pixel's light path
//! and merges with every light vertex of the iteration within the radius
//! `rᵢ = r₀ · (i + 1)^((α − 1)/2)`. The weights are Georgiev's recursive MIS quantities
//! ([`mis`]). An iteration depends only on the seed and its index (its instant under motion
//! blur is [`Sensor::pass_time`]), so the image is the same at any thread count, and a
//! render stopped early keeps its finished passes of iterations.
//!
//! **Starting radius** (`radius.rs`). `radius` (world units) or `radius_factor` (× the scene's bounding
//! sphere, SmallVCM's choice) if given; by default `radius_pixels` (1) times the footprint of
//! a pixel where camera rays first meet a smooth surface (the median over a grid of pixels),
//! which does not depend on the scene's extent.
//!
//! **Memory.** An iteration holds its light vertices ([`LightVertex`], about 170 bytes each, a few per
//! pixel, and in media one at every scattering event) and the merge maps over them (60 bytes
//! a vertex, and with beam merges 52 more a vertex in a medium), freed before the next.
//!
//! **Spectral transport.** An iteration's light and camera subpaths share its wavelengths
//! (channel 0 the hero). A refraction through dispersive glass bends each wavelength its own
//! way, so a path with one, sampled or evaluated at a connection, light sample, merge or lens
//! connection, keeps only the hero, counted [`N_WAVELENGTHS`] times ([`hero_weight`]); the
//! MIS weights are the hero's. This is unbiased at every budget: a path's wavelength
//! treatment does not depend on the technique that made it, so the weights still sum to one,
//! and the hero's channel alone estimates the spectrum as the film integrates it. Reflections
//! and thin sheets keep every wavelength (their directions do not depend on it), each with its
//! own value over the hero's density, which is positive wherever theirs is. It costs colour
//! noise behind dispersive glass (pbrt-v4 does the same); `path`, `ptracer` and `sppm` weigh
//! the wavelengths by hero-wavelength MIS there instead.
//!
//! **Participating media** (homogeneous or grids, chromatic or not, behind index-matched or
//! refracting boundaries, the camera inside or out): subpaths scatter in them by distance
//! sampling ([`crate::transport::segment`]: a channel chosen at random per piece of a segment,
//! so that a segment's density is the mean over channels, known in closed form; in grids
//! through the exact optical depth of [`crate::medium::optical`]), medium vertices
//! ([`scatter`]) are stored, connected, light-sampled and connected to the lens like surface
//! vertices, and every connection's transmittance is exact. The MIS quantities carry the
//! distance densities: a segment's density of reaching its end belongs to the end vertex's
//! forward density, its density of reaching its start (the same pieces, sampled the other
//! way) to the start's reverse density ([`mis::MisState::arrive`]). Index-matched boundaries
//! make no vertex in a scene with media (as in `volpath`, they do not count towards
//! `max_depth`). Merging modes merge at medium vertices too (volume photons, the point–point
//! estimator of Křivánek et al. 2014's unified points, beams and paths; `volume_merging`
//! turns it off): a camera vertex in a medium gathers the light vertices in media within a
//! ball of radius `r_v` ([`merge_map`]), each merge the phase function times the light
//! vertex's power over `σ_s` (both subpaths' distance sampling counted it at the point they
//! merge into) and over `4/3 π r_v³ N`; its MIS weight counts the ball's measure where a
//! surface merge counts the disc's ([`mis::MisFactors::merge_scale`]). With `beam_merging`
//! (`vcm` and `bpm`), every camera segment also gathers the light vertices in media within
//! `r_b` of it (the beam radiance estimate; Křivánek et al.'s point–beam estimator, a short
//! beam through at most [`crate::transport::segment::BEAM_PIECES`] pieces): its MIS counts a
//! vertex by the camera's probability of passing it instead of scattering there
//! ([`mis::MisFactors::beam_scale`]), which for a light vertex depends on the segment after it
//! ([`mis::MisState::merge_left`]). It is off by default: on `fog-room` (thin fog, the camera in
//! it) light tracing already carries the in-scattering the camera sees directly, and the
//! beams cost 1.8 times as much per iteration for 15 % less error. Refused: grid media
//! (their transmittance, which the densities need, has no closed form).
//!
//! **Variance in chromatic media.** The per-piece choice of channel keeps each vertex's density
//! a closed form, but the throughput of a channel is then a product of per-segment ratios
//! (each bounded by 3), whose variance grows with the number of scattering events: in a
//! dense medium whose extinction differs strongly between channels (optical depths of
//! several in one channel and a fraction in another) the rarer channels' estimates are
//! heavy-tailed, mostly low with rare large values. Measured on a furnace (the camera inside a
//! non-absorbing ball of fog of radius 3, extinction 0.5, 1 and 2, under a white sky, 32²
//! pixels, 64–128 samples): `bdpt`'s blue channel averaged between 0.77 and 1.54 over seeds where
//! `volpath`'s (which weighs whole paths over the channels) was within 1 % of one.

mod camera_path;
mod grid;
mod light_path;
mod merge_map;
pub mod mis;
mod radius;
mod scatter;
mod segments;

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use rayon::prelude::*;

use super::driver::{self, PixelEstimator, SampleContext};
use super::guides::Guides;
use crate::film::{Film, FilmTile, SplatList};
use crate::math::{Ray, Rgb};
use crate::render::{PassPlanner, RenderControl, RenderJob, RenderOutput, Stage};
use crate::sampler::Sampler;
use crate::scene::Scene;
use crate::sensor::{Camera, Sensor};
use crate::spectral::wavelengths::{N_WAVELENGTHS, SampledWavelengths, Wavelengths, pass_wavelengths};
use crate::transport::event_limit::SectionCuts;
pub use light_path::LightVertex;
use merge_map::{BeamMap, MergeMap, MergeRecord};
use mis::{Heuristic, MisFactors};
pub use radius::{MergeRadii, iteration_radius, start_radius};

/// Which techniques an iteration uses (SmallVCM's algorithms).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VcmMode {
    /// Connections and merges, all weighted together.
    Vcm,
    /// Bidirectional path tracing: every connection, light sampling and light tracing.
    Bpt,
    /// Progressive photon mapping: one unweighted merge at the first smooth camera vertex.
    Ppm,
    /// Bidirectional photon mapping: merges at every smooth camera vertex, weighted.
    Bpm,
    /// Path tracing with light sampling.
    Pt,
    /// Light tracing.
    Lt,
}

impl VcmMode {
    /// Every mode, in the order the documentation lists them.
    pub const ALL: [VcmMode; 6] = [VcmMode::Vcm, VcmMode::Bpt, VcmMode::Ppm, VcmMode::Bpm, VcmMode::Pt, VcmMode::Lt];

    /// The mode's name in scene files.
    pub fn name(self) -> &'static str {
        match self {
            VcmMode::Vcm => "vcm",
            VcmMode::Bpt => "bpt",
            VcmMode::Ppm => "ppm",
            VcmMode::Bpm => "bpm",
            VcmMode::Pt => "pt",
            VcmMode::Lt => "lt",
        }
    }

    /// The mode called `name`.
    pub fn from_name(name: &str) -> Option<VcmMode> {
        VcmMode::ALL.into_iter().find(|m| m.name() == name)
    }
}

/// How the first iteration's merging radius is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StartRadius {
    /// In world units.
    Absolute(f32),
    /// Times the radius of the scene's bounding sphere.
    SceneFactor(f32),
    /// Times a pixel's footprint at the first smooth surface camera rays meet.
    Pixels(f32),
}

/// Parameters of `vcm` and `bdpt`.
#[derive(Clone, Debug)]
pub struct VcmConfig {
    /// The plugin it was made as (`vcm` or `bdpt`).
    pub plugin: &'static str,
    pub mode: VcmMode,
    /// Longest path in segments (−1: unlimited).
    pub max_depth: i32,
    /// Scattering events from which Russian roulette may end subpaths.
    pub rr_depth: i32,
    /// Light tracing (light vertices connected to the lens), Mitsuba 0.6's `lightImage`.
    pub light_image: bool,
    pub heuristic: Heuristic,
    pub radius: StartRadius,
    /// How fast the radius shrinks (`radius_alpha`, in (0, 1]; 1 keeps it).
    pub radius_alpha: f32,
    /// Weigh merges at the first camera vertex by their correlation
    /// ([`mis::MisFactors::first_vertex_merge_scale`]).
    pub correlation_mis: bool,
    /// Merge at medium vertices (volume photons), in modes that merge.
    pub volume_merging: bool,
    /// Merge along camera segments in media (the beam radiance estimate), in the modes that
    /// weigh their merges (`vcm`, `bpm`). Off by default: see the module's paragraph on media.
    pub beam_merging: bool,
    /// Light paths an iteration traces per pixel (`light_paths_per_pixel`, 1 as in SmallVCM):
    /// the merges and light tracing use them all, a camera path connects to one.
    pub light_paths_per_pixel: u32,
    pub hide_emitters: bool,
    /// Iterations in one pass (at most).
    pub samples_per_pass: Option<u32>,
    /// Denoising guide layers (`albedo`, `normal`) after the integrator's own.
    pub guides: Guides,
}

impl Default for VcmConfig {
    fn default() -> Self {
        VcmConfig {
            plugin: "vcm",
            mode: VcmMode::Vcm,
            max_depth: -1,
            rr_depth: 5,
            light_image: true,
            heuristic: Heuristic::Balance,
            radius: StartRadius::Pixels(1.0),
            radius_alpha: 0.75,
            correlation_mis: true,
            volume_merging: true,
            beam_merging: false,
            light_paths_per_pixel: 1,
            hide_emitters: false,
            samples_per_pass: None,
            guides: Guides::default(),
        }
    }
}

/// Light vertices a light path stores on average in a scene without media, for memory
/// estimates: measured 3.0 on `cbox`, 3.7 on `cornell-box` with `max_depth` 65, 2.2 on
/// `cbox-glass-mirror` (Russian roulette ends the paths).
const VERTICES_PER_LIGHT_PATH: f64 = 4.0;

/// Light paths a memory estimate traces in a scene with media, where a path stores a vertex at
/// every scattering event and their number depends on the media's optical depth.
const PILOT_PATHS: u64 = 1024;

/// Memory an iteration of `cfg` on `scene` seen by `sensor` holds at once: the light vertices
/// and per-path offsets, the merge maps where the mode merges (and the beam map), and the lens connections'
/// splats, which a pass keeps for its iterations. Without media, [`VERTICES_PER_LIGHT_PATH`] vertices and as
/// many splats a path; with media, 1.25 times what [`PILOT_PATHS`] light paths of the first
/// iteration store and splat. Cost: O(1), or the pilot's light paths.
pub fn memory_estimate(cfg: &VcmConfig, scene: &Scene, sensor: &Sensor) -> u64 {
    let paths = light_paths(cfg, sensor);
    let (vertices, splats) = if scene.has_media() {
        let (v, s) = pilot_counts(cfg, scene, sensor);
        (1.25 * v, 1.25 * s)
    } else {
        (VERTICES_PER_LIGHT_PATH, VERTICES_PER_LIGHT_PATH)
    };
    let techniques = Techniques::of(cfg);
    let vertices = if techniques.stores_light_vertices() { vertices } else { 0.0 };
    let splats = if techniques.light_image { splats } else { 0.0 };
    let mut maps = if techniques.merge.is_some() { merge_map::BYTES_PER_VERTEX } else { 0 };
    if techniques.beams && scene.has_media() {
        // every vertex counted as in a medium: the pilot does not tell them apart
        maps += merge_map::BEAM_BYTES_PER_VERTEX;
    }
    let per_vertex = (std::mem::size_of::<LightVertex>() + maps) as f64;
    let per_splat = std::mem::size_of::<(crate::math::Vec2, Rgb)>() as f64;
    let iterations = cfg.samples_per_pass.unwrap_or(SAMPLES_PER_PASS).max(1) as f64;
    (paths as f64 * (vertices * per_vertex + 4.0 + splats * per_splat * iterations)) as u64
}

/// The light vertices and lens splats per light path, on average over [`PILOT_PATHS`] light
/// paths of the first iteration (all techniques' vertices kept).
fn pilot_counts(cfg: &VcmConfig, scene: &Scene, sensor: &Sensor) -> (f64, f64) {
    let pilot = VcmConfig { mode: VcmMode::Vcm, light_image: true, ..cfg.clone() };
    let time = sensor.pass_time(0, 0);
    let pinned = sensor.pinned(time);
    let spectrum = scene.spectral.then(|| pass_wavelengths(0, 0));
    let it = Iteration::new(&pilot, scene, &pinned, time, MergeRadii::same(1.0), spectrum);
    let mut sampler = Sampler::new(sensor.sampler, 0);
    let (mut vertices, mut splats) = (Vec::new(), SplatList::new());
    let mut stored = 0usize;
    for j in 0..PILOT_PATHS {
        light_path::trace(&it, j, &mut sampler, &mut vertices, &mut splats);
        stored += vertices.len();
        vertices.clear();
    }
    (stored as f64 / PILOT_PATHS as f64, splats.len() as f64 / PILOT_PATHS as f64)
}

/// The weight per channel of a contribution whose path does (`hero_only`) or does not refract
/// through dispersive glass: the hero's channel alone, [`N_WAVELENGTHS`] times, or every
/// channel once (see the module's spectral paragraph). Cost: O(1).
#[inline]
pub(crate) fn hero_weight(hero_only: bool) -> Rgb {
    if hero_only { Rgb::new(N_WAVELENGTHS as f32, 0.0, 0.0) } else { Rgb::WHITE }
}

/// A light vertex's depth (segments from the light) and whether its subpath refracted through
/// dispersive glass ([`hero_weight`]), in one word: merges read it for every candidate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VertexTag(u32);

impl VertexTag {
    const HERO_ONLY: u32 = 1 << 31;
    const IN_MEDIUM: u32 = 1 << 30;
    const DEPTH: u32 = Self::IN_MEDIUM - 1;

    /// The tag of a vertex `depth` segments from the light (below 2³⁰: paths are cut at
    /// [`crate::transport::event_limit::EVENT_LIMIT`] events).
    #[inline]
    pub fn new(depth: u32, hero_only: bool) -> VertexTag {
        VertexTag((depth & Self::DEPTH) | if hero_only { Self::HERO_ONLY } else { 0 })
    }

    /// This tag for a vertex in a medium (`in_medium`) or on a surface.
    #[inline]
    pub fn in_medium(self, in_medium: bool) -> VertexTag {
        VertexTag((self.0 & !Self::IN_MEDIUM) | if in_medium { Self::IN_MEDIUM } else { 0 })
    }

    /// Whether the vertex is in a medium.
    #[inline]
    pub fn is_in_medium(self) -> bool {
        self.0 & Self::IN_MEDIUM != 0
    }

    /// Segments from the light.
    #[inline]
    pub fn depth(self) -> u32 {
        self.0 & Self::DEPTH
    }

    /// Whether only the hero wavelength carries on.
    #[inline]
    pub fn hero_only(self) -> bool {
        self.0 & Self::HERO_ONLY != 0
    }
}

/// Which merge a camera vertex makes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Merge {
    /// Weighted with the other techniques (`vcm`, `bpm`).
    Weighted,
    /// The only estimate of the path (progressive photon mapping).
    Unweighted,
}

/// The techniques of a mode.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Techniques {
    /// Camera subpaths beyond their first vertex.
    camera_paths: bool,
    /// Light sampling at camera vertices, and emitters found by camera paths weighted with it.
    light_sampling: bool,
    /// Connections between camera and light vertices (`s ≥ 2`), weighted with everything.
    connect: bool,
    /// Light vertices connected to the lens (`t = 1`).
    light_image: bool,
    merge: Option<Merge>,
    /// Beam merges along camera segments in media (weighted merges with `beam_merging`).
    beams: bool,
}

impl Techniques {
    fn of(cfg: &VcmConfig) -> Techniques {
        let (camera_paths, light_sampling, connect, light_image, merge) = match cfg.mode {
            VcmMode::Vcm => (true, true, true, cfg.light_image, Some(Merge::Weighted)),
            VcmMode::Bpt => (true, true, true, cfg.light_image, None),
            VcmMode::Pt => (true, true, false, false, None),
            VcmMode::Lt => (false, false, false, true, None),
            VcmMode::Ppm => (true, false, false, false, Some(Merge::Unweighted)),
            VcmMode::Bpm => (true, false, false, false, Some(Merge::Weighted)),
        };
        let beams = merge == Some(Merge::Weighted) && cfg.beam_merging;
        Techniques { camera_paths, light_sampling, connect, light_image, merge, beams }
    }

    /// True when light vertices are kept for camera paths (connections or merges).
    fn stores_light_vertices(&self) -> bool {
        self.connect || self.merge.is_some()
    }

    fn traces_light_paths(&self) -> bool {
        self.light_image || self.stores_light_vertices()
    }
}

/// Iterations in a pass unless `samples_per_pass` says otherwise.
pub const SAMPLES_PER_PASS: u32 = 4;

/// Light paths per batch: fixed, so that results do not depend on the thread count.
const BATCH: u64 = 4096;
/// Keeps light-path streams apart from camera and photon streams.
const LIGHT_SALT: u64 = 0x3c6e_f372_fe94_f82b;

/// Light paths an iteration of `cfg` traces: [`VcmConfig::light_paths_per_pixel`] per pixel of
/// `sensor`'s film. Light path `i < W·H` is the one pixel `i`'s camera path connects to.
fn light_paths(cfg: &VcmConfig, sensor: &Sensor) -> u64 {
    let (w, h) = sensor.resolution();
    w as u64 * h as u64 * cfg.light_paths_per_pixel.max(1) as u64
}

/// Everything one iteration's camera paths read: its light paths, radius and weights.
pub(crate) struct Iteration<'a> {
    scene: &'a Scene,
    sensor: &'a Sensor,
    /// The camera at the iteration's instant.
    camera: Camera,
    time: f32,
    techniques: Techniques,
    factors: MisFactors,
    max_depth: i32,
    rr_depth: u32,
    hide_emitters: bool,
    /// Light paths traced ([`VcmConfig::light_paths_per_pixel`] per pixel), as a float for
    /// the weights.
    light_paths: f32,
    /// A lens connection's share of the light image: pixels over light paths (the film
    /// divides splats by the iterations, each of which it counts as one light path a pixel).
    lens_share: f32,
    /// The stored light vertices, one vector per batch of [`BATCH`] light paths (kept apart
    /// so that no concatenated copy doubles the iteration's peak of memory).
    vertices: Vec<Vec<LightVertex>>,
    /// Where each light path's vertices end in its batch's vector.
    path_ends: Vec<u32>,
    /// The light vertices on surfaces, for merges there.
    surface_merges: Option<MergeMap>,
    /// The light vertices in media (volume photons), for merges at camera vertices there.
    volume_merges: Option<MergeMap>,
    /// The same, for beam merges along camera segments in media.
    beam_merges: Option<BeamMap>,
    radii: MergeRadii,
    /// In spectral transport, the wavelengths of every light and camera subpath of the
    /// iteration (connections and merges join subpaths, which must agree on them).
    spectrum: Option<SampledWavelengths>,
    /// [`Iteration::spectrum`]'s wavelengths, [`Wavelengths::RGB`] without.
    wavelengths: Wavelengths,
    /// The scene has participating media: subpaths scatter in them ([`segments`]).
    media: bool,
}

impl<'a> Iteration<'a> {
    /// An iteration of `cfg` at instant `time` (`sensor` pinned to it) with merging radii
    /// `radii`, before its light paths are traced: one per pixel.
    fn new(
        cfg: &VcmConfig,
        scene: &'a Scene,
        sensor: &'a Sensor,
        time: f32,
        radii: MergeRadii,
        spectrum: Option<SampledWavelengths>,
    ) -> Iteration<'a> {
        let techniques = Techniques::of(cfg);
        let n = light_paths(cfg, sensor);
        let media = scene.has_media();
        let (area, volume) = (radii.disc_area(), radii.ball_volume());
        let (eta, eta_volume) = (area * n as f32, volume * n as f32);
        let heuristic = cfg.heuristic;
        let merges_media = techniques.merge.is_some() && media && cfg.volume_merging;
        let merges_beams = techniques.beams && media;
        let beam_area = radii.beam_area();
        let factors = MisFactors {
            heuristic,
            vm_weight: if techniques.merge.is_some() { heuristic.apply(eta) } else { 0.0 },
            vc_weight: if techniques.connect { heuristic.apply(1.0 / eta) } else { 0.0 },
            volume_merge: if merges_media { heuristic.apply(eta_volume / eta) } else { 0.0 },
            merge_area: if cfg.correlation_mis { area } else { 0.0 },
            merge_volume: if cfg.correlation_mis { volume } else { 0.0 },
            beam_merge: if merges_beams { heuristic.apply(beam_area * n as f32 / eta) } else { 0.0 },
            merge_beam_area: if cfg.correlation_mis { beam_area } else { 0.0 },
        };
        Iteration {
            scene,
            sensor,
            camera: sensor.camera.at_time(time).into_owned(),
            time,
            techniques,
            factors,
            max_depth: cfg.max_depth,
            rr_depth: cfg.rr_depth.max(0) as u32,
            hide_emitters: cfg.hide_emitters,
            light_paths: n as f32,
            lens_share: 1.0 / cfg.light_paths_per_pixel.max(1) as f32,
            vertices: Vec::new(),
            path_ends: Vec::new(),
            surface_merges: None,
            volume_merges: None,
            beam_merges: None,
            radii,
            spectrum,
            wavelengths: spectrum.map_or(Wavelengths::RGB, |s| s.wavelengths()),
            media,
        }
    }

    /// The stored vertices of the light path paired with `pixel`.
    fn light_path(&self, pixel: u64) -> &[LightVertex] {
        let p = pixel as usize;
        let batch = BATCH as usize;
        let (Some(stored), Some(&end)) = (self.vertices.get(p / batch), self.path_ends.get(p)) else { return &[] };
        let start = if p % batch == 0 { 0 } else { self.path_ends[p - 1] };
        &stored[start as usize..end as usize]
    }

    /// The light vertices a camera vertex in a medium (`in_medium`) or on a surface merges
    /// with; `None` where it does not merge.
    #[inline]
    fn merge_map(&self, in_medium: bool) -> Option<&MergeMap> {
        if in_medium { self.volume_merges.as_ref() } else { self.surface_merges.as_ref() }
    }

    /// Builds the merge maps over the iteration's light vertices (the volume and beam ones only
    /// where media are merged so).
    fn build_merge_maps(&mut self) {
        let n = self.light_paths;
        let r = self.radii;
        let all = || self.vertices.iter().flatten();
        self.surface_merges = Some(MergeMap::new(all(), false, r.surface, 1.0 / (r.disc_area() * n)));
        if self.factors.volume_merge > 0.0 {
            self.volume_merges = Some(MergeMap::new(all(), true, r.volume, 1.0 / (r.ball_volume() * n)));
        }
        if self.factors.beam_merge > 0.0 {
            self.beam_merges = Some(BeamMap::new(all(), r.beam, 1.0 / (r.beam_area() * n)));
        }
    }
}

/// The camera pass of one iteration, as a pixel estimator for the shared render loop.
struct CameraPass<'a, 'b> {
    it: &'a Iteration<'b>,
    guides: Guides,
}

impl PixelEstimator for CameraPass<'_, '_> {
    fn layer_names(&self) -> Vec<&'static str> {
        std::iter::once("rgb").chain(self.guides.names()).collect()
    }

    fn estimate(&self, _: &Scene, _: &Sensor, ray: &Ray, ctx: &mut SampleContext, out: &mut [Rgb]) {
        out[0] = camera_path::radiance(self.it, ray, ctx.pixel, ctx.sampler, &mut ctx.rays);
    }

    fn guides(&self) -> Guides {
        self.guides
    }

    fn shared_wavelengths(&self) -> Option<SampledWavelengths> {
        self.it.spectrum
    }
}

/// Renders with `cfg` until the budget (iterations, or seconds) is spent.
pub fn render(
    cfg: &VcmConfig,
    scene: &Scene,
    sensor: &Sensor,
    job: &RenderJob,
    control: &dyn RenderControl,
) -> RenderOutput {
    let start = Instant::now();
    let budget = job.budget.or_samples(sensor.spp);
    let mut planner = PassPlanner::new(budget, start, cfg.samples_per_pass.unwrap_or(SAMPLES_PER_PASS).max(1));
    let names: Vec<&'static str> = std::iter::once("rgb").chain(cfg.guides.names()).collect();
    let mut out = RenderOutput::empty(sensor.film(names.len()), names, "iterations");
    if let Some(state) = &job.resume {
        state.restore(&mut out, &mut planner);
    }
    let (w, h) = sensor.resolution();
    let pixels = w as u64 * h as u64;
    let total = budget.samples.map(|s| s as u64 * pixels).unwrap_or(0);
    let r0 = start_radius(cfg, scene, sensor);
    let mut rays = out.rays;
    while let Some(n) = planner.next_pass() {
        let t = Instant::now();
        let first = planner.done();
        let progress = |done: u32| control.progress(Stage::Render, done as u64 * pixels, total);
        let iterations = first..first + n;
        let Some(pass) = render_pass(cfg, scene, sensor, &out.film, job.seed, iterations, r0, progress, control) else {
            out.interrupted = true;
            break;
        };
        for tile in &pass.tiles {
            out.film.merge(tile);
        }
        for l in &pass.splats {
            out.film.add_splats(l);
        }
        rays += pass.rays;
        planner.finished(n, t.elapsed().as_secs_f64());
        out.samples = planner.done();
        out.passes = planner.passes();
        out.rays = rays;
        out.film.set_splat_scale(1.0 / out.samples as f64);
        control.pass_finished(&out.film, &out.status(start));
        crate::resume::offer(control, &planner, &out, Vec::new);
    }
    out.rays = rays;
    crate::resume::offer_when_stopped(control, &planner, &out, Vec::new);
    out.elapsed = start.elapsed();
    out
}

/// A pass of iterations: its camera tiles and light splats in the order the film takes them.
pub struct PassResult {
    pub tiles: Vec<FilmTile>,
    pub splats: Vec<SplatList>,
    pub rays: u64,
}

/// Renders iterations `iterations` with the starting radius `r0` ([`start_radius`]) into tiles
/// shaped like `film`'s (which is only read for its size, layers and filter), calling
/// `progress` with the iterations done after each. `None` when cancelled. What one machine and
/// a split render ([`crate::passes`]) both run: an iteration depends only on the seed and its
/// index.
#[allow(clippy::too_many_arguments)]
pub fn render_pass(
    cfg: &VcmConfig,
    scene: &Scene,
    sensor: &Sensor,
    film: &Film,
    seed: u64,
    iterations: std::ops::Range<u32>,
    r0: f32,
    progress: impl Fn(u32),
    control: &dyn RenderControl,
) -> Option<PassResult> {
    let mut pass = PassResult { tiles: Vec::new(), splats: Vec::new(), rays: 0 };
    for index in iterations {
        let it = render_iteration(cfg, scene, sensor, film, seed, index, r0, control)?;
        pass.tiles.extend(it.tiles);
        pass.splats.extend(it.splats);
        pass.rays += it.rays;
        progress(index + 1);
    }
    Some(pass)
}

/// What one batch of light paths left: their stored vertices, where each path's end in them,
/// and their lens connections.
struct LightBatch {
    vertices: Vec<LightVertex>,
    ends: Vec<u32>,
    splats: SplatList,
}

/// Renders iteration `index`: its light paths, then its camera pass (tiles shaped like
/// `film`'s). `None` when cancelled.
#[allow(clippy::too_many_arguments)]
fn render_iteration(
    cfg: &VcmConfig,
    scene: &Scene,
    sensor: &Sensor,
    film: &Film,
    seed: u64,
    index: u32,
    r0: f32,
    control: &dyn RenderControl,
) -> Option<PassResult> {
    let time = sensor.pass_time(seed, index);
    let pinned = sensor.pinned(time);
    let radii = MergeRadii::of_iteration(r0, cfg.radius_alpha, index);
    let spectrum = scene.spectral.then(|| pass_wavelengths(seed, index));
    let mut it = Iteration::new(cfg, scene, &pinned, time, radii, spectrum);
    let techniques = it.techniques;
    let n = light_paths(cfg, sensor);
    let rays = AtomicU64::new(0);
    let mut splats = Vec::new();
    if techniques.traces_light_paths() {
        let cuts = SectionCuts::new();
        let first = index as u64 * n;
        let batches: Vec<(u64, u64)> = (0..n).step_by(BATCH as usize).map(|a| (a, (a + BATCH).min(n))).collect();
        let traced: Vec<Option<LightBatch>> = batches
            .par_iter()
            .map(|&(a, b)| {
                if control.cancelled() {
                    return None;
                }
                cuts.unit(|| {
                    let mut sampler = Sampler::new(sensor.sampler, seed);
                    let (mut vertices, mut ends, mut list) =
                        (Vec::new(), Vec::with_capacity((b - a) as usize), SplatList::new());
                    let mut r = 0;
                    for j in a..b {
                        r += light_path::trace(&it, first + j, &mut sampler, &mut vertices, &mut list);
                        ends.push(vertices.len() as u32);
                    }
                    rays.fetch_add(r, Ordering::Relaxed);
                    // the growth's spare capacity is up to as much again, for the whole iteration
                    vertices.shrink_to_fit();
                    Some(LightBatch { vertices, ends, splats: list })
                })
            })
            .collect();
        cuts.finish();
        let (mut vertices, mut path_ends) = (Vec::with_capacity(traced.len()), Vec::with_capacity(n as usize));
        for batch in traced {
            let LightBatch { vertices: v, ends, splats: list } = batch?;
            path_ends.extend(ends);
            vertices.push(v);
            splats.push(list);
        }
        it.vertices = vertices;
        it.path_ends = path_ends;
        if techniques.merge.is_some() {
            it.build_merge_maps();
        }
    }
    let camera_pass = CameraPass { it: &it, guides: cfg.guides };
    let (tiles, r) = driver::pass_tiles(&camera_pass, scene, &pinned, film, index, 1, seed, |_| {}, control)?;
    Some(PassResult { tiles, splats, rays: r + rays.load(Ordering::Relaxed) })
}

#[cfg(test)]
mod tests;
