//! The merging radius of vertex connection and merging: where the first iteration starts
//! ([`StartRadius`]: world units, a fraction of the scene, or by default pixel footprints
//! where the camera looks) and how it shrinks, `rᵢ = r₀ · (i + 1)^((α − 1)/2)`.

use super::{StartRadius, VcmConfig};
use crate::math::{Ray, Vec2};
use crate::sampler::{Sampler, SamplerKind};
use crate::scene::Scene;
use crate::sensor::Sensor;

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
/// rays through a pixel's centre and its right neighbour's first meet a smooth surface (delta
/// surfaces followed along a sampled lobe, at the shutter's opening). `None` when no
/// ray finds one. Cost: 512 short paths.
fn pixel_footprint(scene: &Scene, sensor: &Sensor) -> Option<f32> {
    let (w, h) = sensor.resolution();
    let camera = &sensor.camera;
    let mut sampler = Sampler::new(SamplerKind::Independent, 0x5eed);
    let mut sizes = Vec::new();
    for j in 0..16u32 {
        for i in 0..16u32 {
            let film = Vec2::new((i as f32 + 0.5) * w as f32 / 16.0, (j as f32 + 0.5) * h as f32 / 16.0);
            let a = camera.generate_ray(film, Vec2::splat(0.5));
            let b = camera.generate_ray(film + Vec2::new(1.0, 0.0), Vec2::splat(0.5));
            sampler.start(j as u64 * 16 + i as u64, 0);
            if let Some(t) = distance_to_smooth(scene, a, &mut sampler) {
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

/// Length of the path from `ray` to the first smooth surface, following up to 8 delta bounces.
fn distance_to_smooth(scene: &Scene, mut ray: Ray, sampler: &mut Sampler) -> Option<f32> {
    let mut total = 0.0;
    for _ in 0..8 {
        let si = scene.intersect(&ray)?;
        total += si.t * ray.d.length();
        let bsdf = scene.bsdf(&si);
        if bsdf.lobes().has_smooth() {
            return Some(total);
        }
        let bs = bsdf.sample(
            si.uv,
            si.wi_local(),
            sampler.next_1d(),
            sampler.next_2d(),
            crate::bsdf::TransportMode::Radiance,
        )?;
        ray = si.spawn_ray(si.sh.to_world(bs.wo));
    }
    None
}

/// The radius of iteration `index` for a starting radius `r0`.
pub fn iteration_radius(r0: f32, alpha: f32, index: u32) -> f32 {
    (r0 * ((index + 1) as f32).powf(0.5 * (alpha - 1.0))).max(1e-7)
}
