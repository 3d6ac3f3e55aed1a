//! Camera paths of the photon mapper: shading at the first diffuse vertex, final gathering,
//! and the BSDF's rest followed by sampling.

use super::lookup::Map;
use super::{Aov, PhotonMapper};
use crate::bsdf::{Part, TransportMode};
use crate::geometry::SurfaceInteraction;
use crate::integrator::driver::SampleContext;
use crate::math::{INV_PI, Ray, Rgb, Vec3};
use crate::photon::edges::surface_extent;
use crate::photon::{KernelFilter, Lookup};
use crate::scene::Scene;
use crate::sensor::Sensor;
use crate::transport::continuation::{PathState, Roulette};
use crate::transport::event_limit::{EVENT_LIMIT, record_cut};
use crate::transport::lighting::{Sampled, emission_weight, environment_radiance_at, sample_light_part};

/// Where the surface through `p` (surface `shape`, unit normal `n` facing the viewer) ends
/// along the tangent direction `d` within `r` at scene time `time`: the distance to the first
/// surface, rising from it or turning away at a convex edge, whose photons an estimate with
/// `normal_threshold` refuses ([`surface_extent`]).
#[allow(clippy::too_many_arguments)]
pub(super) fn probe_edge(
    scene: &Scene,
    p: Vec3,
    n: Vec3,
    shape: u32,
    normal_threshold: f32,
    d: Vec3,
    r: f32,
    time: f32,
) -> Option<f32> {
    let lookup =
        Lookup { k: 1, r_max: r, filter: KernelFilter::None, normal_threshold, min_depth: 0, max_depth: 0, shape };
    surface_extent(scene, p, n, d, r, time, &|m, h| !lookup.same_surface(m, h.surface_id(), n))
}

/// Radiance along a camera ray, by component (the AOVs).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Parts {
    direct: Rgb,
    caustic: Rgb,
    indirect: Rgb,
    photons: Rgb,
}

impl Parts {
    fn total(&self) -> Rgb {
        self.direct + self.caustic + self.indirect
    }
}

impl PhotonMapper {
    /// True when a path may go on from a vertex `segments` from the camera.
    #[inline]
    fn within(&self, segments: u32) -> bool {
        self.config.max_depth < 0 || segments < self.config.max_depth as u32
    }

    /// The largest photon depth a vertex `segments` from the camera may use.
    #[inline]
    fn photon_depth_cap(&self, segments: u32) -> u32 {
        if self.depth_limit == u32::MAX { u32::MAX } else { self.depth_limit.saturating_sub(segments) }
    }

    #[inline]
    fn roulette(&self) -> Roulette {
        Roulette::FromDepth(self.config.rr_depth.max(0) as u32)
    }

    /// Radiance along a camera ray into `out` (the image, then the configured AOVs).
    pub fn li(&self, scene: &Scene, sensor: &Sensor, ray: &Ray, ctx: &mut SampleContext, out: &mut [Rgb]) {
        let mut parts = Parts::default();
        self.camera_path(scene, sensor, *ray, PathState::new(Rgb::WHITE), Sampled::Specular, true, ctx, &mut parts);
        out[0] = parts.total();
        // the image's layer becomes film colour in the render loop, the light's AOVs here (in
        // spectral transport they hold values per wavelength too; the photon dots are colours)
        let film = |v: Rgb| ctx.spectrum.map_or(v, |s| s.to_rgb(v));
        for (slot, aov) in out[1..].iter_mut().zip(&self.config.aovs) {
            *slot = match aov {
                Aov::Direct => film(parts.direct),
                Aov::Caustic => film(parts.caustic),
                Aov::Indirect => film(parts.indirect),
                Aov::Photons => parts.photons,
            };
        }
    }

    /// Light sampling at `si` for `part` of its BSDF (`None`: all of it): `count` samples, each
    /// weighted for `n_light` light samples (on average) against `n_bsdf` samples of the same
    /// part taken at the vertex by a path whose wavelengths' relative densities are
    /// `wavelength_pdfs` ([`PathState::wavelength_pdfs`]).
    #[allow(clippy::too_many_arguments)]
    fn direct_light(
        &self,
        scene: &Scene,
        si: &SurfaceInteraction,
        count: u32,
        n_light: f32,
        n_bsdf: f32,
        part: Option<Part>,
        wavelength_pdfs: Rgb,
        ctx: &mut SampleContext,
    ) -> Rgb {
        if count == 0 || n_light <= 0.0 {
            return Rgb::BLACK;
        }
        let mut sum = Rgb::BLACK;
        for _ in 0..count {
            let (l, rays) = sample_light_part(scene, si, ctx.sampler, n_light, n_bsdf, part, wavelength_pdfs);
            sum += l;
            ctx.rays += rays;
        }
        sum / n_light
    }

    /// The diffuse part of the BSDF (without the cosine) at `si` for light arriving from world
    /// direction `wp`.
    #[inline]
    fn diffuse_for_photon(scene: &Scene, si: &SurfaceInteraction, wp: Vec3) -> Rgb {
        let wi = si.wi_local();
        let l = si.sh.to_local(wp);
        if l.z.abs() < 1e-4 {
            return Rgb::BLACK;
        }
        scene.bsdf(si).eval_part(Part::Diffuse, si.uv, wi, l, TransportMode::Radiance) / l.z.abs()
    }

    /// Unit shading normal on the side of `si`'s incoming ray.
    #[inline]
    fn facing_normal(si: &SurfaceInteraction) -> Vec3 {
        if si.wi.dot(si.sh.z) >= 0.0 { si.sh.z } else { -si.sh.z }
    }

    /// Light reflected by the diffuse part at `si` according to one map, from photons of depth
    /// in `min_depth..=max_depth`.
    fn estimate(&self, map: Map, scene: &Scene, si: &SurfaceInteraction, min_depth: u32, max_depth: u32) -> Rgb {
        self.estimate_r(map, scene, si, self.lookups.radius(map, si.p), min_depth, max_depth)
    }

    /// [`PhotonMapper::estimate`] with the radius at `si` known.
    fn estimate_r(
        &self,
        map: Map,
        scene: &Scene,
        si: &SurfaceInteraction,
        r: f32,
        min_depth: u32,
        max_depth: u32,
    ) -> Rgb {
        let photons = if map == Map::Caustic { &self.maps.caustic } else { &self.maps.global };
        if photons.is_empty() || max_depth < min_depth {
            return Rgb::BLACK;
        }
        let n = Self::facing_normal(si);
        let (shape, threshold) = (si.surface_id(), self.config.normal_threshold);
        let edge = |d: Vec3, r: f32| probe_edge(scene, si.p, n, shape, threshold, d, r, si.time);
        // a Lambertian surface reflects every photon alike: sum the powers, evaluate once
        if let Some(rho) = scene.bsdf(si).lambertian(si.uv, si.wi_local()) {
            if rho.is_black() {
                return Rgb::BLACK;
            }
            let e =
                self.lookups
                    .radiance(map, photons, si.p, n, si.surface_id(), r, min_depth, max_depth, &edge, |_| Rgb::WHITE);
            return e * rho * INV_PI;
        }
        self.lookups.radiance(map, photons, si.p, n, si.surface_id(), r, min_depth, max_depth, &edge, |wp| {
            Self::diffuse_for_photon(scene, si, wp)
        })
    }

    /// Light reflected by the diffuse part at a gather hit `segments` from the camera, from
    /// both maps (all the light arriving there); `r` is the global estimate's radius there.
    fn gather_hit_radiance(&self, scene: &Scene, h: &SurfaceInteraction, segments: u32, r: f32) -> Rgb {
        let cap = self.photon_depth_cap(segments);
        if cap == 0 {
            return Rgb::BLACK;
        }
        if let Some(rho) = scene.bsdf(h).lambertian(h.uv, h.wi_local()) {
            if rho.is_black() {
                return Rgb::BLACK;
            }
            if let Some(e) = self.lookups.precomputed_irradiance(h.p, Self::facing_normal(h), h.surface_id(), cap) {
                return e * rho * INV_PI;
            }
        }
        self.estimate_r(Map::Global, scene, h, r, 1, cap) + self.estimate(Map::Caustic, scene, h, 1, cap)
    }

    /// Follows a camera path to the surfaces with a diffuse part and shades them there; the
    /// rest of their BSDFs is followed on.
    #[allow(clippy::too_many_arguments)]
    fn camera_path(
        &self,
        scene: &Scene,
        sensor: &Sensor,
        mut ray: Ray,
        mut path: PathState,
        mut prev: Sampled,
        may_split: bool,
        ctx: &mut SampleContext,
        parts: &mut Parts,
    ) {
        let hide = self.config.hide_emitters;
        let wl = ctx.wavelengths();
        let mut events = 0u32;
        loop {
            events += 1;
            if events > EVENT_LIMIT {
                record_cut();
                return;
            }
            ctx.rays += 1;
            let Some(si) = scene.intersect(&ray).map(|si| si.at_wavelengths(wl)) else {
                if !(path.depth == 0 && hide) {
                    parts.direct += path.mis_beta() * environment_radiance_at(scene, ray.d, prev, wl);
                }
                return;
            };
            // segments from the camera to this vertex
            let depth = path.depth + 1;
            if let Some((ei, area)) = scene.area_emitter(&si) {
                if !(depth == 1 && hide) {
                    let le = area.eval(&si, wl);
                    if !le.is_black() {
                        parts.direct += path.mis_beta() * le * emission_weight(scene, prev, ei, si.p, si.sh.z);
                    }
                }
            }
            if !self.within(depth) {
                return;
            }
            let bsdf = scene.bsdf(&si);
            let lobes = bsdf.lobes();
            let wi = si.wi_local();
            if bsdf.has_part(Part::Diffuse) {
                self.shade_diffuse(scene, sensor, &si, depth, &path, ctx, parts);
                if !bsdf.has_part(Part::Rest) {
                    return;
                }
                // the coating (or other rest) on top of the diffuse part, followed by sampling
                if lobes.glossy {
                    let l = self.direct_light(scene, &si, 1, 1.0, 1.0, Some(Part::Rest), path.wavelength_pdfs, ctx);
                    parts.direct += path.mis_beta() * l;
                }
                let Some(bs) = bsdf.sample_part(
                    Part::Rest,
                    si.uv,
                    wi,
                    ctx.sampler.next_1d(),
                    ctx.sampler.next_2d(),
                    TransportMode::Radiance,
                ) else {
                    return;
                };
                let Some(next) = path.continue_with(&si, bs, ctx.sampler, TransportMode::Radiance, self.roulette())
                else {
                    return;
                };
                prev = if bs.delta { Sampled::Specular } else { Sampled::smooth(si.p, bs.pdf) };
                ray = next.ray;
                continue;
            }
            if lobes.glossy {
                // glossy-only surface: light sampling, then continue (split once per path)
                let n_bsdf = if may_split { self.glossy.mean.max(1e-3) } else { 1.0 };
                let l = self.direct_light(scene, &si, 1, 1.0, n_bsdf, None, path.wavelength_pdfs, ctx);
                parts.direct += path.mis_beta() * l;
                if may_split {
                    let n = self.glossy.count(ctx.sample_index, ctx.sampler.stream_key());
                    for _ in 0..n {
                        let mut split = PathState { beta: path.beta / n_bsdf, ..path };
                        let Some(next) =
                            split.scatter(&si, bsdf, ctx.sampler, TransportMode::Radiance, Roulette::Never)
                        else {
                            continue;
                        };
                        let p = if next.sample.delta {
                            Sampled::Specular
                        } else {
                            let pdf = next.sample.pdf * wavelength_density_change(&path, &split);
                            Sampled::Smooth { p: si.p, pdf, n_bsdf, n_light: 1.0 }
                        };
                        self.camera_path(scene, sensor, next.ray, split, p, false, ctx, parts);
                    }
                    return;
                }
            }
            let before = path;
            let Some(next) = path.scatter(&si, bsdf, ctx.sampler, TransportMode::Radiance, self.roulette()) else {
                return;
            };
            prev = if next.sample.delta || !lobes.glossy {
                Sampled::Specular
            } else {
                let pdf = next.sample.pdf * wavelength_density_change(&before, &path);
                Sampled::Smooth { p: si.p, pdf, n_bsdf: 1.0, n_light: 1.0 }
            };
            ray = next.ray;
        }
    }

    /// Direct light, caustics and indirect light reflected by the diffuse part at a camera
    /// path's vertex `depth` segments from the camera.
    #[allow(clippy::too_many_arguments)]
    fn shade_diffuse(
        &self,
        scene: &Scene,
        sensor: &Sensor,
        si: &SurfaceInteraction,
        depth: u32,
        path: &PathState,
        ctx: &mut SampleContext,
        parts: &mut Parts,
    ) {
        let beta = path.mis_beta();
        if self.config.aovs.contains(&Aov::Photons) {
            parts.photons += self.photon_dots(sensor, si);
        }
        let n_light = self.direct.mean;
        let n_bsdf = self.gather.mean;
        let nl = self.direct.count(ctx.sample_index, ctx.sampler.stream_key());
        let wavelength_pdfs = path.wavelength_pdfs;
        parts.direct +=
            beta * self.direct_light(scene, si, nl, n_light, n_bsdf, Some(Part::Diffuse), wavelength_pdfs, ctx);
        let cap = self.photon_depth_cap(depth);
        let nc = self.caustic.count(ctx.sample_index, ctx.sampler.stream_key());
        if nc > 0 {
            parts.caustic += beta * self.estimate(Map::Caustic, scene, si, 2, cap) * (nc as f32 / self.caustic.mean);
        }
        if !self.config.final_gather {
            parts.indirect += beta * self.estimate(Map::Global, scene, si, 2, cap);
            return;
        }
        let bsdf = scene.bsdf(si);
        let wi = si.wi_local();
        let ng = self.gather.count(ctx.sample_index, ctx.sampler.stream_key());
        // gather rays are splits of the camera path: each is taken, weighted by their mean count
        // (and goes on with the path's wavelength densities, which hero-wavelength MIS weighs
        // the whole path by)
        let gather = PathState { depth: depth - 1, wavelength_pdfs, ..PathState::new(path.beta / n_bsdf) };
        for _ in 0..ng {
            let Some(bs) = bsdf.sample_part(
                Part::Diffuse,
                si.uv,
                wi,
                ctx.sampler.next_1d(),
                ctx.sampler.next_2d(),
                TransportMode::Radiance,
            ) else {
                continue;
            };
            let mut path = gather;
            let Some(next) = path.continue_with(si, bs, ctx.sampler, TransportMode::Radiance, Roulette::Never) else {
                continue;
            };
            let first = Sampled::Smooth { p: si.p, pdf: bs.pdf, n_bsdf, n_light };
            self.gather_path(scene, next.ray, path, first, 1.0, 1, ctx, parts);
        }
    }

    /// Lights the diffuse part of a gather hit where a photon estimate would be wrong (close to
    /// the gathering point: its disc reaches over the edge between the two surfaces) by one more
    /// bounce: light sampling, the caustic map, and one more gather ray.
    #[allow(clippy::too_many_arguments)]
    fn short_gather_hit(
        &self,
        scene: &Scene,
        h: &SurfaceInteraction,
        segments: u32,
        arriving: &PathState,
        bounces_left: u32,
        ctx: &mut SampleContext,
        parts: &mut Parts,
    ) {
        let (beta, wavelength_pdfs) = (arriving.mis_beta(), arriving.wavelength_pdfs);
        parts.indirect += beta * self.direct_light(scene, h, 1, 1.0, 1.0, Some(Part::Diffuse), wavelength_pdfs, ctx);
        let cap = self.photon_depth_cap(segments);
        parts.indirect += beta * self.estimate(Map::Caustic, scene, h, 2, cap);
        let bsdf = scene.bsdf(h);
        let Some(bs) = bsdf.sample_part(
            Part::Diffuse,
            h.uv,
            h.wi_local(),
            ctx.sampler.next_1d(),
            ctx.sampler.next_2d(),
            TransportMode::Radiance,
        ) else {
            return;
        };
        let mut path = PathState { depth: segments - 1, wavelength_pdfs, ..PathState::new(arriving.beta) };
        let Some(next) = path.continue_with(h, bs, ctx.sampler, TransportMode::Radiance, Roulette::Never) else {
            return;
        };
        let first = Sampled::Smooth { p: h.p, pdf: bs.pdf, n_bsdf: 1.0, n_light: 1.0 };
        let mut p = Parts::default();
        self.gather_path(scene, next.ray, path, first, 1.0, bounces_left, ctx, &mut p);
        parts.indirect += p.total();
    }

    /// A final-gather path leaving a diffuse vertex (its state `path` already counts the gather
    /// ray's bounce): through the rest of BSDFs to the first surface with a diffuse part, whose
    /// photon estimate it takes. `chain` is the caustic weight of the rest bounces so far:
    /// light reaching the gathering point through them counts `1 − chain` here (the caustic
    /// map has the rest).
    #[allow(clippy::too_many_arguments)]
    fn gather_path(
        &self,
        scene: &Scene,
        mut ray: Ray,
        mut path: PathState,
        first: Sampled,
        mut chain: f32,
        short_bounces: u32,
        ctx: &mut SampleContext,
        parts: &mut Parts,
    ) {
        let mut prev = first;
        let mut is_first = true;
        let wl = ctx.wavelengths();
        let mut events = 0u32;
        loop {
            events += 1;
            if events > EVENT_LIMIT {
                record_cut();
                return;
            }
            ctx.rays += 1;
            // segments from the camera to the hit
            let segments = path.depth + 1;
            let hit = scene.intersect(&ray).map(|h| h.at_wavelengths(wl));
            // emission reached straight from the gathering point is its direct light; through
            // rest bounces, a caustic the caustic map shares
            let share = if is_first { 1.0 } else { 1.0 - chain };
            let Some(h) = hit else {
                if share > 0.0 {
                    let l = path.mis_beta() * environment_radiance_at(scene, ray.d, prev, wl) * share;
                    if is_first { parts.direct += l } else { parts.indirect += l }
                }
                return;
            };
            if share > 0.0 {
                if let Some((ei, area)) = scene.area_emitter(&h) {
                    let le = area.eval(&h, wl);
                    if !le.is_black() {
                        let l = path.mis_beta() * le * (emission_weight(scene, prev, ei, h.p, h.sh.z) * share);
                        if is_first { parts.direct += l } else { parts.indirect += l }
                    }
                }
            }
            if !self.within(segments) {
                return;
            }
            let bsdf = scene.bsdf(&h);
            let lobes = bsdf.lobes();
            let wi = h.wi_local();
            if bsdf.has_part(Part::Diffuse) {
                let r = self.lookups.radius(Map::Global, h.p);
                // the nearer the hit, the more of its disc reaches over the edge between the
                // two surfaces: one more bounce lights it instead with a probability falling
                // from 1 at the gathering point to 0 at the radius. Either way is a consistent
                // estimate of the same light, so the choice may depend on the distance, and a
                // smooth one keeps the image's expectation continuous in it (a threshold would
                // put a step where the radius falls)
                let p_short = if short_bounces > 0 { 1.0 - h.t / r } else { 0.0 };
                if p_short > 0.0 && (p_short >= 1.0 || ctx.sampler.next_1d() < p_short) {
                    self.short_gather_hit(scene, &h, segments, &path, short_bounces - 1, ctx, parts);
                } else {
                    parts.indirect += path.mis_beta() * self.gather_hit_radiance(scene, &h, segments, r);
                }
                if !bsdf.has_part(Part::Rest) {
                    return;
                }
            }
            // the rest of the BSDF carries the chain on
            let link = chain * bsdf.rest_caustic_weight(wi);
            let rest = if lobes.diffuse { Some(Part::Rest) } else { None };
            if lobes.glossy && link < 1.0 {
                let l = self.direct_light(scene, &h, 1, 1.0, 1.0, rest, path.wavelength_pdfs, ctx);
                parts.indirect += path.mis_beta() * l * (1.0 - link);
            }
            let bs = match rest {
                Some(p) => {
                    bsdf.sample_part(p, h.uv, wi, ctx.sampler.next_1d(), ctx.sampler.next_2d(), TransportMode::Radiance)
                }
                None => bsdf.sample(h.uv, wi, ctx.sampler.next_1d(), ctx.sampler.next_2d(), TransportMode::Radiance),
            };
            let Some(bs) = bs else { return };
            let before = path;
            if path.track_wavelengths(&h, bsdf, &bs).is_none() {
                return;
            }
            let Some(next) = path.continue_with(&h, bs, ctx.sampler, TransportMode::Radiance, self.roulette()) else {
                return;
            };
            prev = if bs.delta || !lobes.glossy {
                Sampled::Specular
            } else {
                Sampled::smooth(h.p, bs.pdf * wavelength_density_change(&before, &path))
            };
            chain = link;
            is_first = false;
            ray = next.ray;
        }
    }

    /// Photons near a visible point, for the `photons` AOV: white where a global photon lies
    /// within about a pixel, yellow for a caustic one.
    fn photon_dots(&self, sensor: &Sensor, si: &SurfaceInteraction) -> Rgb {
        let cam = &*sensor.camera.at_time(si.time);
        let pixel_angle = 2.0 * cam.tan_half.x / cam.width as f32;
        let r = (si.p - cam.position()).length() * pixel_angle * 0.75;
        if self.maps.caustic.tree().nearest_filtered(si.p, r, |_| true).is_some() {
            return Rgb::new(1.0, 0.85, 0.1);
        }
        if self.maps.global.tree().nearest_filtered(si.p, r, |_| true).is_some() {
            return Rgb::WHITE;
        }
        Rgb::BLACK
    }
}

/// How much a bounce changed the mean of a path's wavelength densities (`before` the bounce,
/// `after` it): a BSDF sample's density times this is the bounce's density under
/// hero-wavelength MIS, which light sampling there is weighed against. 1 but at a rough
/// dispersive interface.
#[inline]
fn wavelength_density_change(before: &PathState, after: &PathState) -> f32 {
    after.wavelength_pdf_mean() / before.wavelength_pdf_mean()
}
