//! Paths through media, shared by the volume integrators: which medium a ray travels in, and
//! shadow rays that pass index-matched (`null`) boundaries and are attenuated by the media
//! they cross (ratio tracking with spectral MIS, see [`crate::medium::tracking`]).

use crate::geometry::SurfaceInteraction;
use crate::math::{Ray, Rgb, Vec3, offset_ray_origin};
use crate::medium::Medium;
use crate::medium::tracking::{ShadowWeights, ratio_tracking};
use crate::sampler::Sampler;
use crate::scene::Scene;

/// Boundaries a shadow ray may cross before it is taken as blocked (a stack of null
/// surfaces).
const MAX_CROSSINGS: u32 = 64;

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

/// The medium on the side of `si` that its incoming ray came from (the ray travelled in it).
#[inline]
pub fn incoming_medium(scene: &Scene, si: &SurfaceInteraction, current: Option<u32>) -> Option<u32> {
    next_medium(scene, si, si.wi, current)
}

/// Transmittance estimate of a shadow ray and its path-density ratios (`(T, r_u, r_l)`, all
/// starting at one), or `None` when an opaque surface blocks it. `ray` starts in `medium` and
/// runs to `ray.t_max`; null surfaces are crossed (changing the medium where they bound one).
/// Cost: one ray cast per surface crossed, plus ratio tracking in each medium.
pub fn shadow_transmittance(
    scene: &Scene,
    mut ray: Ray,
    mut medium_id: Option<u32>,
    sampler: &mut Sampler,
    hero: usize,
) -> Option<ShadowWeights> {
    let mut w = ShadowWeights::new(Rgb::WHITE, Rgb::WHITE);
    if scene.media.is_empty() && !scene.has_null_surfaces() {
        return (!scene.occluded(&ray)).then_some(w);
    }
    for _ in 0..MAX_CROSSINGS {
        let hit = scene.intersect(&ray);
        if let Some(h) = &hit {
            if !scene.bsdf(h).is_null() {
                return None;
            }
        }
        if let Some(m) = medium(scene, medium_id) {
            let t_max = hit.as_ref().map(|h| h.t).unwrap_or(ray.t_max);
            if !ratio_tracking(m, &ray, t_max, sampler, hero, &mut w) {
                return None;
            }
        }
        let Some(h) = hit else { return Some(w) };
        medium_id = next_medium(scene, &h, ray.d, medium_id);
        let o = offset_ray_origin(h.p, h.ng, ray.d);
        let left = ray.t_max - h.t;
        if !(left > 0.0) {
            return Some(w);
        }
        ray = Ray::bounded(o, ray.d, 0.0, left);
    }
    None
}
