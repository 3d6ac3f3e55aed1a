//! Pass 2 of the photon mapper: camera paths, shading at the first diffuse vertex, and final
//! gathering.

use std::cell::RefCell;

use super::{Aov, PhotonMapper};
use crate::bsdf::TransportMode;
use crate::geometry::SurfaceInteraction;
use crate::integrator::continuation::{PathState, Roulette};
use crate::integrator::driver::SampleContext;
use crate::integrator::lighting::{Sampled, emission_weight, environment_radiance, sample_light};
use crate::math::{INV_PI, Ray, Rgb, Vec3};
use crate::photon::{KnnResult, Lookup};
use crate::scene::Scene;
use crate::sensor::Sensor;

/// Where a surface, seen from `p` (normal `n`) along the tangent direction `d`, is blocked by
/// another surface within `r`: the distance, found by one ray just above the surface.
pub(super) fn probe_edge(scene: &Scene, p: Vec3, n: Vec3, d: Vec3, r: f32) -> Option<f32> {
    let lift = 1e-3 * r;
    let o = crate::math::offset_ray_origin(p, n, n) + n * lift;
    scene.hit_distance(&Ray::bounded(o, d, 0.0, r))
}

thread_local! {
    /// Each worker's k-nearest buffer: radiance estimates allocate nothing after warm-up.
    static KNN: RefCell<KnnResult> = RefCell::new(KnnResult::new());
}

/// Radiance along a camera ray, by component (the AOVs).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Parts {
    direct: Rgb,
    caustic: Rgb,
    indirect: Rgb,
    photons: Rgb,
}

/// The first gather vertex's lobe, for classifying what the gather path finds.
#[derive(Clone, Copy, Debug)]
enum Chain {
    /// Straight from the diffuse vertex's smooth lobe, then only delta or near-specular
    /// bounces (the photon tracer's caustic chain): emission here, and light sampled at a
    /// near-specular vertex, is a caustic, which the caustic map already gave.
    Caustic,
    /// Anything else: emission counts (with MIS after smooth bounces).
    Counted,
}

impl PhotonMapper {
    #[inline]
    fn within(&self, segments: u32) -> bool {
        self.config.max_depth < 0 || segments < self.config.max_depth as u32
    }

    /// The largest photon depth a vertex `segments` from the camera may use.
    #[inline]
    fn photon_depth_cap(&self, segments: u32) -> u32 {
        if self.depth_limit == u32::MAX { u32::MAX } else { self.depth_limit.saturating_sub(segments) }
    }

    /// Radiance along a camera ray into `out` (the image, then the configured AOVs).
    pub fn li(&self, scene: &Scene, sensor: &Sensor, ray: &Ray, ctx: &mut SampleContext, out: &mut [Rgb]) {
        let mut parts = Parts::default();
        self.camera_path(scene, sensor, *ray, PathState::new(Rgb::WHITE), Sampled::Specular, true, ctx, &mut parts);
        out[0] = parts.direct + parts.caustic + parts.indirect;
        for (slot, aov) in out[1..].iter_mut().zip(&self.config.aovs) {
            *slot = match aov {
                Aov::Direct => parts.direct,
                Aov::Caustic => parts.caustic,
                Aov::Indirect => parts.indirect,
                Aov::Photons => parts.photons,
            };
        }
    }

    /// Light sampling at `si`: `count` samples, each weighted for `n_light` light samples (on
    /// average) against `n_bsdf` BSDF samples taken at the same vertex.
    fn direct_light(
        &self,
        scene: &Scene,
        si: &SurfaceInteraction,
        count: u32,
        n_light: f32,
        n_bsdf: f32,
        ctx: &mut SampleContext,
    ) -> Rgb {
        if count == 0 || n_light <= 0.0 {
            return Rgb::BLACK;
        }
        let mut sum = Rgb::BLACK;
        for _ in 0..count {
            let (l, rays) = sample_light(scene, si, ctx.sampler, n_light, n_bsdf);
            sum += l;
            ctx.rays += rays;
        }
        sum / n_light
    }

    /// BSDF (without the cosine) at `si` for light arriving from world direction `wp`.
    #[inline]
    fn bsdf_for_photon(scene: &Scene, si: &SurfaceInteraction, wp: Vec3) -> Rgb {
        let wi = si.wi_local();
        let l = si.sh.to_local(wp);
        if l.z.abs() < 1e-4 {
            return Rgb::BLACK;
        }
        scene.bsdf(si).eval(si.uv, wi, l, TransportMode::Radiance) / l.z.abs()
    }

    /// Unit shading normal on the side of `si`'s incoming ray.
    #[inline]
    fn facing_normal(si: &SurfaceInteraction) -> Vec3 {
        if si.wi.dot(si.sh.z) >= 0.0 { si.sh.z } else { -si.sh.z }
    }

    /// Radiance estimate of one map at `si` from photons of depth in `min..=max`.
    fn map_radiance(
        &self,
        scene: &Scene,
        si: &SurfaceInteraction,
        caustic: bool,
        min_depth: u32,
        max_depth: u32,
    ) -> Rgb {
        let (map, base) =
            if caustic { (&self.maps.caustic, &self.caustic_lookup) } else { (&self.maps.global, &self.global_lookup) };
        if map.is_empty() || max_depth < min_depth {
            return Rgb::BLACK;
        }
        let lookup = Lookup { min_depth, max_depth, ..*base };
        let n = Self::facing_normal(si);
        KNN.with(|buf| {
            let mut buf = buf.borrow_mut();
            let edge = |d: Vec3, r: f32| probe_edge(scene, si.p, n, d, r);
            match scene.bsdf(si).lambertian(si.uv, si.wi_local()) {
                Some(rho) => map.irradiance(si.p, n, &lookup, &mut buf, &edge) * rho * INV_PI,
                None => map.radiance(si.p, n, &lookup, &mut buf, &edge, |wp| Self::bsdf_for_photon(scene, si, wp)),
            }
        })
    }

    /// Outgoing radiance at a gather hit `segments` from the camera, from the photon maps.
    fn photon_radiance(&self, scene: &Scene, si: &SurfaceInteraction, segments: u32) -> Rgb {
        let cap = self.photon_depth_cap(segments);
        if cap == 0 {
            return Rgb::BLACK;
        }
        let bsdf = scene.bsdf(si);
        if let Some(rho) = bsdf.lambertian(si.uv, si.wi_local()) {
            if rho.is_black() {
                return Rgb::BLACK;
            }
            let e = self.irradiance.lookup(
                si.p,
                Self::facing_normal(si),
                self.global_lookup.r_max,
                self.config.normal_threshold,
                cap,
            );
            return e * rho * INV_PI;
        }
        self.map_radiance(scene, si, false, 1, cap) + self.map_radiance(scene, si, true, 1, cap)
    }

    #[inline]
    fn roulette(&self) -> Roulette {
        Roulette::FromDepth(self.config.rr_depth.max(0) as u32)
    }

    /// Follows a camera path to the first surface with a diffuse lobe and shades it there.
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
        loop {
            ctx.rays += 1;
            let Some(si) = scene.intersect(&ray) else {
                if !(path.depth == 0 && hide) {
                    parts.direct += path.beta * environment_radiance(scene, ray.d, prev);
                }
                return;
            };
            // segments from the camera to this vertex
            let depth = path.depth + 1;
            if let Some((ei, area)) = scene.area_emitter(&si) {
                if !(depth == 1 && hide) {
                    let le = area.eval(&si);
                    if !le.is_black() {
                        parts.direct += path.beta * le * emission_weight(scene, prev, ei, si.p, si.sh.z);
                    }
                }
            }
            if !self.within(depth) || depth > 1024 {
                return;
            }
            let bsdf = scene.bsdf(&si);
            let lobes = bsdf.lobes();
            if lobes.diffuse {
                self.shade_diffuse(scene, sensor, &si, depth, path.beta, ctx, parts);
                return;
            }
            if lobes.glossy {
                // glossy-only surface: light sampling, then continue (split once per path)
                let n_bsdf = if may_split { self.glossy.mean.max(1e-3) } else { 1.0 };
                parts.direct += path.beta * self.direct_light(scene, &si, 1, 1.0, n_bsdf, ctx);
                if may_split {
                    let n = self.glossy.count(ctx.sample_index);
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
                            Sampled::Smooth { p: si.p, pdf: next.sample.pdf, n_bsdf, n_light: 1.0 }
                        };
                        self.camera_path(scene, sensor, next.ray, split, p, false, ctx, parts);
                    }
                    return;
                }
            }
            let Some(next) = path.scatter(&si, bsdf, ctx.sampler, TransportMode::Radiance, self.roulette()) else {
                return;
            };
            prev = if next.sample.delta || !lobes.glossy {
                Sampled::Specular
            } else {
                Sampled::Smooth { p: si.p, pdf: next.sample.pdf, n_bsdf: 1.0, n_light: 1.0 }
            };
            ray = next.ray;
        }
    }

    /// Direct light, caustics and indirect light at the first diffuse vertex of a camera path.
    #[allow(clippy::too_many_arguments)]
    fn shade_diffuse(
        &self,
        scene: &Scene,
        sensor: &Sensor,
        si: &SurfaceInteraction,
        depth: u32,
        beta: Rgb,
        ctx: &mut SampleContext,
        parts: &mut Parts,
    ) {
        if self.config.aovs.contains(&Aov::Photons) {
            parts.photons += self.photon_dots(sensor, si);
        }
        let n_light = self.direct.mean;
        let n_bsdf = self.gather.mean;
        let nl = self.direct.count(ctx.sample_index);
        parts.direct += beta * self.direct_light(scene, si, nl, n_light, n_bsdf, ctx);
        let nc = self.caustic.count(ctx.sample_index);
        if nc > 0 {
            let cap = self.photon_depth_cap(depth);
            parts.caustic += beta * self.map_radiance(scene, si, true, 2, cap) * (nc as f32 / self.caustic.mean);
        }
        if !self.config.final_gather {
            let cap = self.photon_depth_cap(depth);
            parts.indirect += beta * self.map_radiance(scene, si, false, 2, cap);
            return;
        }
        let bsdf = scene.bsdf(si);
        let ng = self.gather.count(ctx.sample_index);
        // gather rays are splits of the camera path: each is taken, weighted by their mean count
        let gather = PathState { beta: beta / n_bsdf, eta_scale: 1.0, depth: depth - 1 };
        for _ in 0..ng {
            let mut path = gather;
            let Some(next) = path.scatter(si, bsdf, ctx.sampler, TransportMode::Radiance, Roulette::Never) else {
                continue;
            };
            let bs = next.sample;
            let first =
                if bs.delta { Sampled::Specular } else { Sampled::Smooth { p: si.p, pdf: bs.pdf, n_bsdf, n_light } };
            let chain = if bs.delta { Chain::Counted } else { Chain::Caustic };
            self.gather_path(scene, next.ray, path, first, chain, 1, ctx, parts);
        }
    }

    /// Shades a diffuse gather hit where a photon estimate would be wrong: too close to the
    /// gathering point (its disc would reach over the edge between the two surfaces), or on an
    /// object smaller than the disc. Light sampling, the caustic map, and one more gather ray.
    #[allow(clippy::too_many_arguments)]
    fn short_gather_hit(
        &self,
        scene: &Scene,
        h: &SurfaceInteraction,
        segments: u32,
        beta: Rgb,
        bounces_left: u32,
        ctx: &mut SampleContext,
        parts: &mut Parts,
    ) {
        parts.indirect += beta * self.direct_light(scene, h, 1, 1.0, 1.0, ctx);
        let cap = self.photon_depth_cap(segments);
        parts.indirect += beta * self.map_radiance(scene, h, true, 2, cap);
        let bsdf = scene.bsdf(h);
        let mut path = PathState { beta, eta_scale: 1.0, depth: segments - 1 };
        let Some(next) = path.scatter(h, bsdf, ctx.sampler, TransportMode::Radiance, Roulette::Never) else {
            return;
        };
        let bs = next.sample;
        let first = if bs.delta {
            Sampled::Specular
        } else {
            Sampled::Smooth { p: h.p, pdf: bs.pdf, n_bsdf: 1.0, n_light: 1.0 }
        };
        let chain = if bs.delta { Chain::Counted } else { Chain::Caustic };
        let mut p = Parts::default();
        self.gather_path(scene, next.ray, path, first, chain, bounces_left, ctx, &mut p);
        parts.indirect += p.direct + p.caustic + p.indirect;
    }

    /// A final-gather path leaving a diffuse vertex (its state `path` already counts the gather
    /// ray's bounce): through specular and glossy surfaces to the first diffuse one, whose
    /// photon radiance it takes.
    #[allow(clippy::too_many_arguments)]
    fn gather_path(
        &self,
        scene: &Scene,
        mut ray: Ray,
        mut path: PathState,
        first: Sampled,
        mut chain: Chain,
        short_bounces: u32,
        ctx: &mut SampleContext,
        parts: &mut Parts,
    ) {
        let origin_depth = path.depth;
        let mut prev = first;
        let mut is_first = true;
        loop {
            ctx.rays += 1;
            // segments from the camera to the hit
            let segments = path.depth + 1;
            let hit = scene.intersect(&ray);
            // emission reached along the gather path
            let counted = matches!(chain, Chain::Counted) || is_first;
            let Some(h) = hit else {
                if counted {
                    let l = path.beta * environment_radiance(scene, ray.d, prev);
                    if is_first { parts.direct += l } else { parts.indirect += l }
                }
                return;
            };
            if counted {
                if let Some((ei, area)) = scene.area_emitter(&h) {
                    let le = area.eval(&h);
                    if !le.is_black() {
                        let l = path.beta * le * emission_weight(scene, prev, ei, h.p, h.sh.z);
                        if is_first { parts.direct += l } else { parts.indirect += l }
                    }
                }
            }
            if !self.within(segments) || segments > origin_depth + 64 {
                return;
            }
            let bsdf = scene.bsdf(&h);
            let lobes = bsdf.lobes();
            if lobes.diffuse {
                // a photon disc would reach over the edge between the two surfaces, or beyond
                // an object smaller than the disc: light one more bounce by sampling instead
                let small = self.small_shapes.get(h.shape as usize).copied().unwrap_or(false);
                if small || (short_bounces > 0 && h.t < self.global_lookup.r_max) {
                    // small objects do not use up the budget: their photons are never read
                    let left = if small { short_bounces } else { short_bounces - 1 };
                    self.short_gather_hit(scene, &h, segments, path.beta, left, ctx, parts);
                } else {
                    parts.indirect += path.beta * self.photon_radiance(scene, &h, segments);
                }
                return;
            }
            // light a near-specular surface focuses onto the gathering point is in the caustic map
            let focusing = matches!(chain, Chain::Caustic) && bsdf.is_near_specular();
            if lobes.glossy && !focusing {
                parts.indirect += path.beta * self.direct_light(scene, &h, 1, 1.0, 1.0, ctx);
            }
            let Some(next) = path.scatter(&h, bsdf, ctx.sampler, TransportMode::Radiance, self.roulette()) else {
                return;
            };
            if next.sample.delta || !lobes.glossy {
                prev = Sampled::Specular;
            } else {
                prev = Sampled::Smooth { p: h.p, pdf: next.sample.pdf, n_bsdf: 1.0, n_light: 1.0 };
                if !focusing {
                    chain = Chain::Counted;
                }
            }
            is_first = false;
            ray = next.ray;
        }
    }

    /// Photons near a visible point, for the `photons` AOV: white where a global photon lies
    /// within about a pixel, yellow for a caustic one.
    fn photon_dots(&self, sensor: &Sensor, si: &SurfaceInteraction) -> Rgb {
        let cam = &sensor.camera;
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
