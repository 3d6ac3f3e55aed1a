//! Paths through media, shared by the volume integrators: which medium a ray travels in, and
//! shadow rays that pass index-matched (`null`) boundaries and are attenuated by the media
//! they cross (ratio tracking with spectral MIS, see [`crate::medium::tracking`]).

use super::event_limit::{EVENT_LIMIT, record_cut};
use crate::geometry::SurfaceInteraction;
use crate::math::{Ray, Rgb, Vec3, offset_ray_origin};
use crate::medium::Medium;
use crate::medium::tracking::{ShadowWeights, exp_attenuation, ratio_tracking};
use crate::sampler::Sampler;
use crate::scene::Scene;
use crate::spectral::wavelengths::Wavelengths;

/// How shadow rays treat what they cross.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShadowRays {
    /// As Mitsuba's volpath: thin dielectrics are null components too (passed, weighted by
    /// their straight-through transmission), and transmittance is ratio-tracked with the
    /// spectral-MIS ratios of [`ShadowWeights`].
    VolPath,
    /// For the photon mappers: homogeneous media attenuate by `exp(−σ_t d)` exactly, grid
    /// media by ratio tracking (only `t_ray` is meaningful); thin dielectrics are passed as
    /// null components when `sheets_are_null` (their photons then count as direct light),
    /// and block otherwise (their photons are bounced light).
    PhotonMapping { sheets_are_null: bool },
}

/// Where a photon-mapping path is, for its shadow rays: the medium it travels in, whether
/// thin dielectric sheets are null components in this render (see
/// [`crate::integrator::sppm`]), and the path's wavelengths (hero first) in spectral transport.
#[derive(Clone, Copy, Debug)]
pub struct MediumContext {
    pub medium: Option<u32>,
    pub sheets_are_null: bool,
    pub wavelengths: Wavelengths,
}

/// The medium at index `m`, unless it is a vacuum.
#[inline]
pub fn medium(scene: &Scene, m: Option<u32>) -> Option<&Medium> {
    let m = &scene.media[m? as usize];
    (!m.is_vacuum()).then_some(m)
}

/// The medium a ray leaving `si` in direction `d` travels in, coming from `current`.
#[inline]
pub fn next_medium(scene: &Scene, si: &SurfaceInteraction, d: Vec3, current: Option<u32>) -> Option<u32> {
    scene.shapes[si.shape as usize].media.target(d, si.ng, current)
}

/// The medium `ray` starts in, found from the first medium boundary it meets: the inside of a
/// shape it leaves, the outside of one it enters (`None` when it meets none). Right for
/// closed, properly nested boundaries, which is what a scene's media are. Cost: one ray cast
/// per surface passed before the first boundary.
pub fn medium_along(scene: &Scene, ray: &Ray) -> Option<u32> {
    let mut ray = *ray;
    for _ in 0..EVENT_LIMIT {
        let h = scene.intersect(&ray)?;
        let media = &scene.shapes[h.shape as usize].media;
        if media.is_transition {
            return if ray.d.dot(h.ng) > 0.0 { media.interior } else { media.exterior };
        }
        ray = ray_past(&h, &ray, None)?;
    }
    record_cut();
    None
}

/// The ray that goes on past the surface `h` that `ray` crossed: from just beyond it, along
/// `ray`'s direction to infinity when `end` is `None`, else aimed again at the segment's end
/// point `end` and stopping just short of it (the offset moved the origin off the old line,
/// and a ray beside it could meet the end's own surface, a light's, just before the end).
/// `None` where the end is reached. Cost: O(1).
#[inline]
pub fn ray_past(h: &SurfaceInteraction, ray: &Ray, end: Option<Vec3>) -> Option<Ray> {
    let o = offset_ray_origin(h.p, h.ng, ray.d);
    let Some(end) = end else { return Some(Ray::new(o, ray.d).at_time(ray.time)) };
    let to_end = end - o;
    let left = to_end.length();
    if !(left > 0.0) || to_end.dot(ray.d) <= 0.0 {
        return None;
    }
    Some(Ray::bounded(o, to_end / left, 0.0, left * (1.0 - 1e-4)).at_time(ray.time))
}

/// The medium light leaves emitter `ei` in along `ray`: the one the scene gives a point, spot
/// or directional light, or else the one the ray is in by the boundaries around it (see
/// [`medium_along`]), which is also where shadow rays towards the emitter arrive from.
pub fn emission_medium(scene: &Scene, ei: usize, ray: &Ray) -> Option<u32> {
    if scene.media.is_empty() {
        return None;
    }
    if let Some(m) = scene.emitter_media.get(ei).copied().flatten() {
        return Some(m);
    }
    medium_along(scene, ray)
}

/// The medium on the side of `si` that its incoming ray came from (the ray travelled in it).
#[inline]
pub fn incoming_medium(scene: &Scene, si: &SurfaceInteraction, current: Option<u32>) -> Option<u32> {
    next_medium(scene, si, si.wi, current)
}

/// Transmittance estimate of a shadow ray and its path-density ratios (`(T, r_u, r_l)`, all
/// starting at one), or `None` when an opaque surface blocks it. `ray` starts in `medium` and
/// runs to `ray.t_max`; null surfaces are crossed (changing the medium where they bound one).
/// Media attenuate at the wavelengths `wl` in spectral transport.
/// `mode` says what else: see [`ShadowRays`]. A ray still crossing surfaces after
/// [`EVENT_LIMIT`] of them is taken as blocked and counted ([`record_cut`]).
/// Cost: one ray cast per surface crossed, plus ratio tracking in each grid medium.
pub fn shadow_transmittance(
    scene: &Scene,
    mut ray: Ray,
    mut medium_id: Option<u32>,
    wl: Wavelengths,
    sampler: &mut Sampler,
    hero: usize,
    mode: ShadowRays,
) -> Option<ShadowWeights> {
    let through_sheets = matches!(mode, ShadowRays::VolPath | ShadowRays::PhotonMapping { sheets_are_null: true });
    let mut w = ShadowWeights::new(Rgb::WHITE, Rgb::WHITE);
    if scene.media.is_empty() && !scene.has_null_surfaces() {
        return (!scene.occluded(&ray)).then_some(w);
    }
    for _ in 0..EVENT_LIMIT {
        let hit = scene.intersect(&ray);
        if let Some(h) = &hit {
            let bsdf = scene.bsdf(h);
            if !bsdf.is_null() {
                if !(through_sheets && bsdf.has_null_component()) {
                    return None;
                }
                w.t_ray *= bsdf.null_transmission(h.uv, h.wi_local());
                if w.t_ray.is_black() {
                    return None;
                }
            }
        }
        if let Some(m) = medium(scene, medium_id) {
            let t_max = hit.as_ref().map(|h| h.t).unwrap_or(ray.t_max);
            match m.homogeneous_extinction(wl) {
                Some(sigma_t) if mode != ShadowRays::VolPath => {
                    w.t_ray *= exp_attenuation(sigma_t, t_max * ray.d.length());
                    if w.t_ray.max_channel() < 1e-30 {
                        return None;
                    }
                }
                _ => {
                    if !ratio_tracking(m, &ray, t_max, wl, sampler, hero, &mut w) {
                        return None;
                    }
                }
            }
        }
        let Some(h) = hit else { return Some(w) };
        medium_id = next_medium(scene, &h, ray.d, medium_id);
        let end = ray.t_max.is_finite().then(|| ray.at(ray.t_max));
        let Some(next) = ray_past(&h, &ray, end) else { return Some(w) };
        ray = next;
    }
    record_cut();
    None
}
