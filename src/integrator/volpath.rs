//! Volumetric path tracing for Mitsuba 3's `volpath` and `volpathmis` plugins (one estimator
//! serves both, pbrt-v4's null-scattering formulation): the reference every media estimator is
//! checked against.
//!
//! Free flights are sampled by delta tracking against the media's majorants, shadow rays by
//! ratio tracking, both in pbrt-v4's null-scattering form: the path carries, besides its
//! throughput `β`, the ratios `r_u` (unidirectional sampling) and `r_l` (light sampling) of
//! each channel's path density to the hero channel's, and every contribution is divided by
//! their channel average. That is spectral MIS (what `volpathmis` adds to `volpath`), so
//! chromatic media do not turn into colour noise, and it is also the balance heuristic
//! between light sampling and BSDF or phase sampling, through media as well. `max_depth`
//! counts segments as Mitsuba does: surface and medium scattering both count, null surfaces
//! (index-matched boundaries) do not.
//!
//! In spectral transport the channels are the path's wavelengths, the hero channel is the
//! hero wavelength (channel 0, which dispersive interfaces sample with), and each
//! wavelength's density through a dispersive interface joins `r_u` ([`Bsdf::wavelength_pdfs`],
//! [`Bsdf::pdfs`]), so the same channel average is hero-wavelength MIS as well.
//!
//! Cost per path: one ray cast per surface reached, a shadow ray (one cast per boundary it
//! crosses) per scattering event, and O(optical depth) collisions per segment in a medium.

use super::driver::{PixelEstimator, SampleContext};
use super::guides::Guides;
use crate::bsdf::{Bsdf, TransportMode};
use crate::geometry::SurfaceInteraction;
use crate::light::LightSample;
use crate::math::{Ray, Rgb, Vec3, offset_ray_origin};
use crate::medium::tracking::ShadowWeights;
use crate::medium::tracking::sample_t_maj;
use crate::sampler::Sampler;
use crate::scene::Scene;
use crate::sensor::Sensor;
use crate::spectral::wavelengths::hero_channel;
use crate::transport::continuation::DepthLimit;
use crate::transport::event_limit::{EVENT_LIMIT, record_cut};
use crate::transport::lighting::sample_emitter_from;
use crate::transport::media::{ShadowRays, medium, next_medium, shadow_transmittance};

/// Parameters of the volumetric path tracer.
#[derive(Clone, Debug)]
pub struct VolPathConfig {
    /// Longest path in segments (−1: unlimited).
    pub max_depth: i32,
    /// Depth from which Russian roulette may end paths.
    pub rr_depth: i32,
    /// Do not show emitters seen directly by the camera.
    pub hide_emitters: bool,
    /// Denoising guide layers (`albedo`, `normal`) after the integrator's own.
    pub guides: crate::integrator::guides::Guides,
}

impl Default for VolPathConfig {
    fn default() -> Self {
        VolPathConfig { max_depth: -1, rr_depth: 5, hide_emitters: false, guides: Guides::default() }
    }
}

/// The volumetric path tracer.
#[derive(Clone, Debug)]
pub struct VolPathTracer {
    pub config: VolPathConfig,
    /// The plugin it was built as: `volpath` or `volpathmis` (the same estimator, which
    /// always weights by spectral MIS).
    pub plugin: &'static str,
}

/// Where the path last scattered, for weighting emission it then finds against the light
/// sampling done there.
#[derive(Clone, Copy, Debug)]
enum Previous {
    /// The camera, or a delta lobe: emission counts fully.
    Specular,
    /// A smooth surface lobe or a phase function at `p`.
    Smooth { p: Vec3 },
}

/// Channel average.
#[inline]
fn avg(c: Rgb) -> f32 {
    c.mean()
}

impl VolPathTracer {
    /// Radiance along `ray`, which starts in medium `start`.
    pub fn li(&self, scene: &Scene, start: Option<u32>, ray: &Ray, ctx: &mut SampleContext) -> Rgb {
        let limit = DepthLimit(self.config.max_depth);
        let rr_depth = self.config.rr_depth.max(0) as u32;
        let u_hero = ctx.sampler.next_1d();
        let wl = ctx.wavelengths();
        // a spectral path's hero is its hero wavelength: the channels are already a random
        // rotation of one wavelength set (see `spectral::wavelengths`)
        let hero = if wl.get().is_some() { 0 } else { hero_channel(u_hero) };
        let mut l = Rgb::BLACK;
        let (mut beta, mut r_u, mut r_l) = (Rgb::WHITE, Rgb::WHITE, Rgb::WHITE);
        let mut medium_id = start;
        let mut ray = *ray;
        let mut prev = Previous::Specular;
        let mut depth = 0u32;
        let mut eta_scale = 1.0f32;
        let mut events = 0u32;
        loop {
            events += 1;
            if events > EVENT_LIMIT {
                record_cut();
                return l;
            }
            ctx.rays += 1;
            let mut hit = scene.intersect(&ray);
            SurfaceInteraction::set_wavelengths(&mut hit, wl);
            if let Some(m) = medium(scene, medium_id) {
                let t_max = hit.as_ref().map(|h| h.t).unwrap_or(f32::INFINITY);
                let (mut scattered, mut terminated) = (false, false);
                let u = ctx.sampler.next_1d();
                let mut events = Events::default();
                let t_maj = sample_t_maj(m, &ray, t_max, wl, u, ctx.sampler, hero, |c, sampler| {
                    let sigma_t = c.props.sigma_t();
                    let (pa, ps) =
                        (c.props.sigma_a[hero] / c.sigma_maj[hero], c.props.sigma_s[hero] / c.sigma_maj[hero]);
                    let um = sampler.next_1d();
                    if um < pa {
                        terminated = true;
                        return false;
                    }
                    if um < pa + ps {
                        if !limit.allows(depth + 2) {
                            terminated = true;
                            return false;
                        }
                        let pdf = c.t_maj[hero] * c.props.sigma_s[hero];
                        beta *= c.t_maj * c.props.sigma_s / pdf;
                        r_u *= c.t_maj * c.props.sigma_s / pdf;
                        if beta.is_black() || r_u.is_black() || !beta.is_finite() {
                            terminated = true;
                            return false;
                        }
                        events.scatter_at = Some(c.p);
                        scattered = true;
                        return false;
                    }
                    let sigma_n = (c.sigma_maj - sigma_t).max(0.0);
                    let pdf = c.t_maj[hero] * sigma_n[hero];
                    if !(pdf > 0.0) {
                        terminated = true;
                        return false;
                    }
                    beta *= c.t_maj * sigma_n / pdf;
                    r_u *= c.t_maj * sigma_n / pdf;
                    r_l *= c.t_maj * c.sigma_maj / pdf;
                    !beta.is_black() && !r_u.is_black() && beta.is_finite()
                });
                if terminated {
                    return l;
                }
                if scattered {
                    let p = events.scatter_at.expect("scattered at a point");
                    let phase = *m.phase();
                    l += beta * self.light_at_medium(scene, p, &ray, &phase, medium_id, r_u, hero, ctx);
                    let (wo, pdf) = phase.sample(ray.d, ctx.sampler.next_2d());
                    if !(pdf > 0.0) {
                        return l;
                    }
                    // phase sampling is exact: p / pdf = 1
                    r_l = r_u / pdf;
                    prev = Previous::Smooth { p };
                    ray = Ray::new(p, wo).at_time(ray.time);
                    depth += 1;
                    if !self.survives_roulette(&mut beta, r_u, eta_scale, depth, rr_depth, ctx.sampler) {
                        return l;
                    }
                    continue;
                }
                let h = t_maj[hero];
                if !(h > 0.0) {
                    return l;
                }
                beta *= t_maj / h;
                r_u *= t_maj / h;
                r_l *= t_maj / h;
                if beta.is_black() || !beta.is_finite() {
                    return l;
                }
            }
            let seen_directly = depth == 0 && self.config.hide_emitters;
            let Some(si) = hit else {
                if !seen_directly {
                    for &i in scene.environment_emitters() {
                        let e = &scene.emitters[i as usize];
                        let le = e.eval_env(ray.d, wl);
                        if le.is_black() {
                            continue;
                        }
                        l += match prev {
                            Previous::Specular => beta * le / avg(r_u),
                            Previous::Smooth { .. } => {
                                let p_l = scene.emitter_pmf(i as usize) * e.pdf_env(ray.d);
                                beta * le / avg(r_u + r_l * p_l)
                            }
                        };
                    }
                }
                return l;
            };
            if let Some((ei, area)) = scene.area_emitter(&si) {
                let le = area.eval(&si, wl);
                if !le.is_black() && !seen_directly {
                    l += match prev {
                        Previous::Specular => beta * le / avg(r_u),
                        Previous::Smooth { p } => {
                            let p_l = scene.emitter_pmf(ei as usize)
                                * scene.emitters[ei as usize].pdf_li(&scene.shapes, p, si.p, si.sh.z);
                            beta * le / avg(r_u + r_l * p_l)
                        }
                    };
                }
            }
            let bsdf = scene.bsdf(&si);
            if bsdf.is_null() {
                // an index-matched boundary: pass it without counting a bounce
                medium_id = next_medium(scene, &si, ray.d, medium_id);
                ray = Ray::new(offset_ray_origin(si.p, si.ng, ray.d), ray.d).at_time(ray.time);
                continue;
            }
            let smooth = bsdf.lobes().has_smooth();
            let bounce_allowed = limit.allows(depth + 2);
            if smooth && bounce_allowed {
                l += beta * self.light_at_surface(scene, &si, medium_id, r_u, hero, ctx);
            }
            let wi = si.wi_local();
            let Some(bs) =
                bsdf.sample(si.uv, wi, ctx.sampler.next_1d(), ctx.sampler.next_2d(), TransportMode::Radiance)
            else {
                return l;
            };
            let wo = si.sh.to_world(bs.wo);
            if bsdf.is_null_sample(wi, &bs) {
                // straight through a thin sheet: like a null boundary, no bounce and no new
                // vertex for the light sampling weights. r_u and r_l stay as they are: shadow
                // rays pass sheets without a choice, and weights need only be the same for
                // every technique (the choice's own probability is in the weight)
                beta *= bs.weight;
                if beta.is_black() || !beta.is_finite() {
                    return l;
                }
                medium_id = next_medium(scene, &si, wo, medium_id);
                ray = si.spawn_ray(wo);
                continue;
            }
            if !bounce_allowed {
                return l;
            }
            beta *= bs.weight;
            r_l = r_u / bs.pdf;
            if let Some(ratios) = bsdf.wavelength_pdfs(si.uv, wi, &bs) {
                // each wavelength's density of the bounce over the hero's
                r_u *= ratios;
                if !r_u.is_finite() || r_u.is_black() {
                    return l;
                }
            }
            eta_scale *= bs.eta;
            prev = if bs.delta || !smooth { Previous::Specular } else { Previous::Smooth { p: si.p } };
            medium_id = next_medium(scene, &si, wo, medium_id);
            ray = si.spawn_ray(wo);
            depth += 1;
            if !beta.is_finite() || beta.is_black() {
                return l;
            }
            if !self.survives_roulette(&mut beta, r_u, eta_scale, depth, rr_depth, ctx.sampler) {
                return l;
            }
        }
    }

    /// Mitsuba's roulette from `rr_depth` on: survive with `min(max(β/avg(r_u))·η², 0.95)`.
    #[inline]
    fn survives_roulette(
        &self,
        beta: &mut Rgb,
        r_u: Rgb,
        eta_scale: f32,
        depth: u32,
        rr_depth: u32,
        sampler: &mut Sampler,
    ) -> bool {
        if depth < rr_depth {
            return true;
        }
        let q = ((*beta / avg(r_u)).max_channel() * eta_scale * eta_scale).min(0.95);
        if !(q > 0.0) || sampler.next_1d() >= q {
            return false;
        }
        *beta /= q;
        true
    }

    /// Light sampled from a surface point, with its transmittance, weighted against BSDF
    /// sampling (`r_p` the path's `r_u`).
    #[allow(clippy::too_many_arguments)]
    fn light_at_surface(
        &self,
        scene: &Scene,
        si: &SurfaceInteraction,
        medium_id: Option<u32>,
        r_p: Rgb,
        hero: usize,
        ctx: &mut SampleContext,
    ) -> Rgb {
        let wl = si.uv.wavelengths;
        let Some((_, pmf, ls)) = sample_emitter_from(scene, si.p, si.time, wl, ctx.sampler) else {
            return Rgb::BLACK;
        };
        let bsdf = scene.bsdf(si);
        let (wi, wo) = (si.wi_local(), si.sh.to_local(ls.wi));
        let f = bsdf.eval(si.uv, wi, wo, TransportMode::Radiance);
        if f.is_black() {
            return Rgb::BLACK;
        }
        let shadow = if ls.dist.is_finite() { si.spawn_ray_to(ls.p) } else { si.spawn_ray(ls.wi) };
        let from = next_medium(scene, si, ls.wi, medium_id);
        ctx.rays += 1;
        let Some(w) = shadow_transmittance(scene, shadow, from, wl, ctx.sampler, hero, ShadowRays::VolPath) else {
            return Rgb::BLACK;
        };
        f * weighted_light(w, r_p, &ls, pmf, || scatter_pdfs(bsdf, si, wi, wo))
    }

    /// Light sampled from a scattering point in a medium, weighted against phase sampling.
    #[allow(clippy::too_many_arguments)]
    fn light_at_medium(
        &self,
        scene: &Scene,
        p: Vec3,
        ray: &Ray,
        phase: &crate::medium::PhaseFunction,
        medium_id: Option<u32>,
        r_p: Rgb,
        hero: usize,
        ctx: &mut SampleContext,
    ) -> Rgb {
        let wl = ctx.wavelengths();
        let Some((_, pmf, ls)) = sample_emitter_from(scene, p, ray.time, wl, ctx.sampler) else {
            return Rgb::BLACK;
        };
        let f = phase.eval(ray.d, ls.wi);
        if !(f > 0.0) {
            return Rgb::BLACK;
        }
        let shadow = ls.shadow_ray_from(p).at_time(ray.time);
        ctx.rays += 1;
        let Some(w) = shadow_transmittance(scene, shadow, medium_id, wl, ctx.sampler, hero, ShadowRays::VolPath) else {
            return Rgb::BLACK;
        };
        weighted_light(w, r_p, &ls, pmf, || Rgb::splat(f)) * f
    }
}

/// The attenuated emission of light sample `ls` (emitter chosen with `pmf`) over the
/// spectral-MIS sum of both strategies' path densities: `r_p` is the path's `r_u` before the
/// vertex, `w` the shadow ray's weights, `scatter_pdfs` the BSDF's or phase function's density
/// of the light's direction per channel (not needed for delta lights). Multiply by the BSDF
/// or phase value.
#[inline]
fn weighted_light(w: ShadowWeights, r_p: Rgb, ls: &LightSample, pmf: f32, scatter_pdfs: impl FnOnce() -> Rgb) -> Rgb {
    let ShadowWeights { t_ray, mut r_u, mut r_l } = w;
    r_l *= r_p * (pmf * ls.pdf);
    if ls.delta {
        return t_ray * ls.radiance / avg(r_l);
    }
    r_u *= r_p * scatter_pdfs();
    t_ray * ls.radiance / avg(r_l + r_u)
}

/// The BSDF's density of `wo` per channel: each wavelength's own at a dispersive interface
/// hit by a spectral path, the one density otherwise.
#[inline]
fn scatter_pdfs(bsdf: &Bsdf, si: &SurfaceInteraction, wi: Vec3, wo: Vec3) -> Rgb {
    bsdf.pdfs(si.uv, wi, wo).unwrap_or_else(|| Rgb::splat(bsdf.pdf(si.uv, wi, wo)))
}

/// What happened during a free flight.
#[derive(Default)]
struct Events {
    scatter_at: Option<Vec3>,
}

impl PixelEstimator for VolPathTracer {
    fn layer_names(&self) -> Vec<&'static str> {
        std::iter::once("rgb").chain(self.config.guides.names()).collect()
    }

    fn guides(&self) -> crate::integrator::guides::Guides {
        self.config.guides
    }

    #[inline]
    fn estimate(&self, scene: &Scene, sensor: &Sensor, ray: &Ray, ctx: &mut SampleContext, out: &mut [Rgb]) {
        out[0] = self.li(scene, sensor.medium, ray, ctx);
    }
}
