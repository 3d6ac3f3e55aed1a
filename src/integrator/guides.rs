//! Denoising guides: the `albedo` and `normal` layers a denoiser such as Intel Open Image
//! Denoise takes beside the noisy image, from every integrator. Both are of the first vertex
//! along the camera ray that is not a perfect mirror or glass: delta surfaces are followed
//! (one lobe chosen by its weight, which scales the albedo seen through it), null boundaries
//! crossed. At a surface the albedo is the BSDF's directional albedo, estimated from four
//! stratified BSDF samples, and the normal the shading normal facing the camera ray; where the
//! ray scatters in a medium first (found by delta tracking) they are the medium's scattering
//! albedo and the reversed ray direction, as Open PGL does. A ray that escapes gives black.
//!
//! Guides use random numbers of their own (a stream apart from the estimator's), so asking for
//! them does not change the image. Cost per camera sample: one ray per vertex followed (one for
//! a diffuse scene) and four BSDF samples.

use crate::bsdf::TransportMode;
use crate::math::{Ray, Rgb, Vec2, Vec3, offset_ray_origin};
use crate::medium::Medium;
use crate::medium::tracking::max_channel_collisions;
use crate::sampler::Sampler;
use crate::scene::Scene;
use crate::spectral::wavelengths::Wavelengths;
use crate::transport::event_limit::EVENT_LIMIT;
use crate::transport::media::{medium, next_medium};

/// Which guide layers a render adds after its own.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Guides {
    pub albedo: bool,
    pub normal: bool,
}

/// Keeps the guides' random numbers apart from every estimator's.
pub const GUIDE_SALT: u64 = 0x9e6c_63d0_676a_9a99;

/// Delta vertices followed before giving up (a ray trapped between mirrors).
const MAX_DELTA_VERTICES: u32 = 16;

impl Guides {
    /// How many layers they add.
    pub fn count(&self) -> usize {
        self.albedo as usize + self.normal as usize
    }

    /// Their layer names, in layer order.
    pub fn names(&self) -> Vec<&'static str> {
        let mut v = Vec::new();
        if self.albedo {
            v.push("albedo");
        }
        if self.normal {
            v.push("normal");
        }
        v
    }

    /// The guides along the camera ray `ray` (starting in medium `start`) into `out`, one value
    /// per layer of [`Guides::names`]; `sampler` is the guides' own.
    pub fn estimate(&self, scene: &Scene, ray: &Ray, start: Option<u32>, sampler: &mut Sampler, out: &mut [Rgb]) {
        if self.count() == 0 {
            return;
        }
        let (albedo, normal) = first_vertex(scene, ray, start, sampler);
        let mut i = 0;
        if self.albedo {
            out[i] = if albedo.is_finite() { albedo } else { Rgb::BLACK };
            i += 1;
        }
        if self.normal {
            out[i] = if normal.is_finite() { Rgb::new(normal.x, normal.y, normal.z) } else { Rgb::BLACK };
        }
    }
}

/// Albedo and normal of the first non-delta vertex along `ray`.
fn first_vertex(scene: &Scene, ray: &Ray, start: Option<u32>, sampler: &mut Sampler) -> (Rgb, Vec3) {
    let mut ray = *ray;
    let mut medium_id = start;
    let mut weight = Rgb::WHITE;
    let mut delta_vertices = 0;
    for _ in 0..EVENT_LIMIT {
        let hit = scene.intersect(&ray);
        let t_max = hit.as_ref().map(|h| h.t).unwrap_or(f32::INFINITY);
        if let Some(m) = medium(scene, medium_id) {
            if let Some(p) = first_collision(m, &ray, t_max, sampler) {
                let props = m.properties(p, Wavelengths::RGB);
                let t = props.sigma_t();
                let albedo =
                    Rgb::new(ratio(props.sigma_s.r, t.r), ratio(props.sigma_s.g, t.g), ratio(props.sigma_s.b, t.b));
                return (weight * albedo, -ray.d);
            }
        }
        let Some(si) = hit else { return (Rgb::BLACK, Vec3::new(0.0, 0.0, 0.0)) };
        let bsdf = scene.bsdf(&si);
        if bsdf.is_null() {
            medium_id = next_medium(scene, &si, ray.d, medium_id);
            ray = Ray::new(offset_ray_origin(si.p, si.ng, ray.d), ray.d).at_time(ray.time);
            continue;
        }
        let wi = si.wi_local();
        if bsdf.lobes().delta_only() && delta_vertices < MAX_DELTA_VERTICES {
            delta_vertices += 1;
            let Some(s) = bsdf.sample(si.uv, wi, sampler.next_1d(), sampler.next_2d(), TransportMode::Radiance) else {
                return (Rgb::BLACK, Vec3::new(0.0, 0.0, 0.0));
            };
            // the chosen lobe's weight over its probability: the lobe's own reflectance
            weight *= s.weight * s.pdf;
            let wo = si.sh.to_world(s.wo);
            medium_id = next_medium(scene, &si, wo, medium_id);
            ray = si.spawn_ray(wo);
            continue;
        }
        let mut albedo = Rgb::BLACK;
        const STRATA: u32 = 4;
        for k in 0..STRATA {
            let u = sampler.next_2d();
            let u = Vec2::new((k as f32 + u.x) / STRATA as f32, u.y);
            if let Some(s) = bsdf.sample(si.uv, wi, sampler.next_1d(), u, TransportMode::Radiance) {
                albedo += s.weight / STRATA as f32;
            }
        }
        let n = if si.sh.z.dot(ray.d) > 0.0 { -si.sh.z } else { si.sh.z };
        return (weight * albedo.map(|c| c.min(1.0)), n);
    }
    (Rgb::BLACK, Vec3::new(0.0, 0.0, 0.0))
}

/// Where `ray` first collides with the medium's matter before `t_max` (absorbed or scattered:
/// the guide is of what the ray reaches), by delta tracking at the channels' mean extinction.
fn first_collision(m: &Medium, ray: &Ray, t_max: f32, sampler: &mut Sampler) -> Option<Vec3> {
    let mut found = None;
    max_channel_collisions(m, ray, t_max, Wavelengths::RGB, sampler, |_, p, s, sampler| {
        let real = sampler.next_1d() < m.properties(p, Wavelengths::RGB).sigma_t().mean() / s;
        if real {
            found = Some(p);
        }
        !real
    });
    found
}

fn ratio(a: f32, b: f32) -> f32 {
    if b > 0.0 { (a / b).clamp(0.0, 1.0) } else { 0.0 }
}
