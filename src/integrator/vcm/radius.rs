//! The merging radius of vertex connection and merging: where the first iteration starts
//! ([`StartRadius`]: world units, a fraction of the scene, or by default pixel footprints
//! where the camera looks) and how it shrinks: on surfaces `rᵢ = r₀ · (i + 1)^((α − 1)/2)`,
//! in media (merging balls) `r₀ · (i + 1)^((α − 1)/3)`, and across camera beams in media (discs
//! again) as on surfaces, so that every kernel's measure, a disc's area or the ball's volume,
//! shrinks as `(i + 1)^(α − 1)` (Knaus & Zwicker 2011 in `d` dimensions).

use super::{StartRadius, VcmConfig};
use crate::bsdf::TransportMode;
use crate::math::{PI, Ray, Vec2};
use crate::sampler::{Sampler, SamplerKind};
use crate::scene::Scene;
use crate::sensor::Sensor;
use crate::spectral::wavelengths::Wavelengths;
use crate::transport::media::next_medium;

/// The first iteration's radius for `cfg` in `scene` seen by `sensor`.
pub fn start_radius(cfg: &VcmConfig, scene: &Scene, sensor: &Sensor) -> f32 {
    let scene_radius = 0.5 * scene.bounds().extent().length();
    let fallback = 1e-3 * scene_radius.max(1e-3);
    let r = match cfg.radius {
        StartRadius::Absolute(r) => r,
        StartRadius::SceneFactor(f) => f * scene_radius,
        StartRadius::Pixels(k) => k * pixel_footprint(scene, sensor).unwrap_or(fallback / k.max(1e-6)),
    };
    if r.is_finite() && r > 0.0 { r } else { fallback }
}

/// The median, over a 16 × 16 grid of pixels, of the distance between the points where the
/// rays through a pixel's centre and its right neighbour's reach their first vertex that
/// merges ([`distance_to_first_merge`]), at the shutter's opening. `None` when no ray
/// finds one. Cost: 512 short paths.
fn pixel_footprint(scene: &Scene, sensor: &Sensor) -> Option<f32> {
    let (w, h) = sensor.resolution();
    let camera = &sensor.camera;
    let mut sampler = Sampler::new(SamplerKind::Independent, 0x5eed);
    let mut sizes = Vec::new();
    let medium = if scene.has_media() { sensor.medium } else { None };
    for j in 0..16u32 {
        for i in 0..16u32 {
            let film = Vec2::new((i as f32 + 0.5) * w as f32 / 16.0, (j as f32 + 0.5) * h as f32 / 16.0);
            let a = camera.generate_ray(film, Vec2::splat(0.5));
            let b = camera.generate_ray(film + Vec2::new(1.0, 0.0), Vec2::splat(0.5));
            sampler.start(j as u64 * 16 + i as u64, 0);
            if let Some(t) = distance_to_first_merge(scene, a, medium, &mut sampler) {
                let (pa, pb) = (a.o + a.d * t, b.o + b.d * t);
                let s = (pa - pb).length();
                if s.is_finite() && s > 0.0 {
                    sizes.push(s);
                }
            }
        }
    }
    if sizes.is_empty() {
        return None;
    }
    sizes.sort_by(f32::total_cmp);
    Some(sizes[sizes.len() / 2])
}

/// Length of the path from `ray` (unit direction, starting in `medium`) to its first vertex
/// that merges: the first smooth surface, following up to 8 delta bounces and index-matched
/// boundaries, or in a medium its mean free path (`1 / mean σ_t` where the segment starts)
/// where that comes first.
fn distance_to_first_merge(scene: &Scene, mut ray: Ray, mut medium: Option<u32>, sampler: &mut Sampler) -> Option<f32> {
    let mut total = 0.0;
    for _ in 0..8 {
        let hit = scene.intersect(&ray);
        let surface = hit.as_ref().map_or(f32::INFINITY, |si| si.t * ray.d.length());
        if let Some(m) = medium {
            let sigma_t = scene.media[m as usize].properties(ray.o, Wavelengths::RGB).sigma_t().mean();
            if sigma_t > 0.0 && 1.0 / sigma_t < surface {
                return Some(total + 1.0 / sigma_t);
            }
        }
        let si = hit?;
        total += surface;
        let bsdf = scene.bsdf(&si);
        if bsdf.lobes().has_smooth() {
            return Some(total);
        }
        let bs = bsdf.sample(si.uv, si.wi_local(), sampler.next_1d(), sampler.next_2d(), TransportMode::Radiance)?;
        let d = si.sh.to_world(bs.wo);
        if scene.has_media() {
            medium = next_medium(scene, &si, d, medium);
        }
        ray = si.spawn_ray(d);
    }
    None
}

/// The surface merging radius of iteration `index` for a starting radius `r0`.
pub fn iteration_radius(r0: f32, alpha: f32, index: u32) -> f32 {
    shrunk(r0, 0.5 * (alpha - 1.0), index)
}

/// `r0 · (index + 1)^exponent`, kept above 10⁻⁷.
fn shrunk(r0: f32, exponent: f32, index: u32) -> f32 {
    (r0 * ((index + 1) as f32).powf(exponent)).max(1e-7)
}

/// An iteration's merging radii: of the discs on surfaces, of the balls in media and of the
/// discs across camera beams in media.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MergeRadii {
    pub surface: f32,
    pub volume: f32,
    pub beam: f32,
}

impl MergeRadii {
    /// The radii of iteration `index` for a starting radius `r0` and shrinking rate `alpha`.
    pub fn of_iteration(r0: f32, alpha: f32, index: u32) -> MergeRadii {
        let surface = iteration_radius(r0, alpha, index);
        MergeRadii { surface, volume: shrunk(r0, (alpha - 1.0) / 3.0, index), beam: surface }
    }

    /// Every radius `r`.
    pub fn same(r: f32) -> MergeRadii {
        MergeRadii { surface: r, volume: r, beam: r }
    }

    /// `π r²` of the surface radius.
    #[inline]
    pub fn disc_area(&self) -> f32 {
        PI * self.surface * self.surface
    }

    /// `π r_b²` of the beam radius.
    #[inline]
    pub fn beam_area(&self) -> f32 {
        PI * self.beam * self.beam
    }

    /// `4/3 π r³` of the volume radius.
    #[inline]
    pub fn ball_volume(&self) -> f32 {
        4.0 / 3.0 * PI * self.volume * self.volume * self.volume
    }
}
