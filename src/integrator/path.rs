//! Unidirectional path tracing with next-event estimation and multiple importance sampling
//! (Mitsuba 3's `path` integrator, whose `max_depth` / `rr_depth` semantics it follows).

use super::SampleContext;
use super::lighting::{Sampled, emission_weight, environment_radiance, sample_light};
use crate::bsdf::TransportMode;
use crate::math::{Ray, Rgb};
use crate::scene::Scene;

/// Parameters of the path tracer.
#[derive(Clone, Debug)]
pub struct PathConfig {
    /// Longest path in segments: 1 shows only emitters seen directly, 2 adds direct light;
    /// −1 is unlimited.
    pub max_depth: i32,
    /// Depth from which Russian roulette may end paths.
    pub rr_depth: i32,
    /// Do not show emitters seen directly by the camera.
    pub hide_emitters: bool,
}

impl Default for PathConfig {
    fn default() -> Self {
        PathConfig { max_depth: -1, rr_depth: 5, hide_emitters: false }
    }
}

/// The path tracer.
pub struct PathTracer {
    pub config: PathConfig,
}

impl PathTracer {
    /// Radiance along `ray`. Cost: O(depth) ray casts, two per bounce.
    pub fn li(&self, scene: &Scene, ray: &Ray, ctx: &mut SampleContext) -> Rgb {
        let max_depth = self.config.max_depth;
        let within = |d: i32| max_depth < 0 || d < max_depth;
        let mut l = Rgb::BLACK;
        let mut beta = Rgb::WHITE;
        let mut eta = 1.0f32;
        let mut ray = *ray;
        let mut depth = 0i32;
        let mut prev = Sampled::Specular;
        loop {
            ctx.rays += 1;
            let Some(si) = scene.intersect(&ray) else {
                if !(depth == 0 && self.config.hide_emitters) {
                    l += beta * environment_radiance(scene, ray.d, prev);
                }
                break;
            };
            if let Some((ei, area)) = scene.area_emitter(&si) {
                if !(depth == 0 && self.config.hide_emitters) {
                    let le = area.eval(&si);
                    if !le.is_black() {
                        l += beta * le * emission_weight(scene, prev, ei, si.p, si.sh.z);
                    }
                }
            }
            if !within(depth + 1) {
                break;
            }
            let bsdf = scene.bsdf(&si);
            let wi = si.wi_local();
            let smooth = bsdf.lobes().has_smooth();
            if smooth {
                let (d, rays) = sample_light(scene, &si, ctx.sampler, 1.0, 1.0);
                l += beta * d;
                ctx.rays += rays;
            }
            let Some(bs) =
                bsdf.sample(si.uv, wi, ctx.sampler.next_1d(), ctx.sampler.next_2d(), TransportMode::Radiance)
            else {
                break;
            };
            let wo = si.sh.to_world(bs.wo);
            beta *= bs.weight;
            eta *= bs.eta;
            prev = if bs.delta || !smooth { Sampled::Specular } else { Sampled::smooth(si.p, bs.pdf) };
            ray = si.spawn_ray(wo);
            depth += 1;
            let beta_max = beta.max_channel();
            if !(beta_max > 0.0) || !beta_max.is_finite() {
                break;
            }
            if depth >= self.config.rr_depth {
                let q = (beta_max * eta * eta).min(0.95);
                if ctx.sampler.next_1d() >= q {
                    break;
                }
                beta /= q;
            }
        }
        l
    }
}
