//! Unidirectional path tracing with next-event estimation and multiple importance sampling
//! (Mitsuba 3's `path` integrator, whose `max_depth` / `rr_depth` semantics it follows).

use super::{SampleContext, mis_power};
use crate::bsdf::TransportMode;
use crate::math::{Ray, Rgb, Vec3};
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

/// Where the previous bounce came from, for weighting emitters that a BSDF sample hits.
#[derive(Clone, Copy)]
struct PrevVertex {
    p: Vec3,
    pdf: f32,
    delta: bool,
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
        let mut prev: Option<PrevVertex> = None;
        loop {
            ctx.rays += 1;
            let Some(si) = scene.intersect(&ray) else {
                if !(depth == 0 && self.config.hide_emitters) {
                    l += beta * environment(scene, ray.d, prev);
                }
                break;
            };
            if let Some((ei, area)) = scene.area_emitter(&si) {
                if !(depth == 0 && self.config.hide_emitters) {
                    let le = area.eval(&si);
                    if !le.is_black() {
                        let w = match prev {
                            Some(pv) if !pv.delta => {
                                let e = &scene.emitters[ei as usize];
                                let pdf_light =
                                    scene.emitter_pmf(ei as usize) * e.pdf_li(&scene.shapes, pv.p, si.p, si.sh.z);
                                mis_power(pv.pdf, pdf_light)
                            }
                            _ => 1.0,
                        };
                        l += beta * le * w;
                    }
                }
            }
            if !within(depth + 1) {
                break;
            }
            let bsdf = scene.bsdf(&si);
            let wi = si.wi_local();
            if bsdf.lobes().has_smooth() {
                l += beta * self.sample_direct(scene, &si, ctx);
            }
            let Some(bs) =
                bsdf.sample(si.uv, wi, ctx.sampler.next_1d(), ctx.sampler.next_2d(), TransportMode::Radiance)
            else {
                break;
            };
            let wo = si.sh.to_world(bs.wo);
            beta *= bs.weight;
            eta *= bs.eta;
            prev = Some(PrevVertex { p: si.p, pdf: bs.pdf, delta: bs.delta });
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

    /// Next-event estimation: one light sample, MIS-weighted against BSDF sampling.
    fn sample_direct(&self, scene: &Scene, si: &crate::geometry::SurfaceInteraction, ctx: &mut SampleContext) -> Rgb {
        let u_light = ctx.sampler.next_1d();
        let u_pos = ctx.sampler.next_2d();
        let Some((ei, pmf, u_pick)) = scene.sample_emitter(u_light) else {
            return Rgb::BLACK;
        };
        let emitter = &scene.emitters[ei];
        let Some(ls) = emitter.sample_li(&scene.shapes, si.p, u_pos, u_pick) else {
            return Rgb::BLACK;
        };
        let bsdf = scene.bsdf(si);
        let wi = si.wi_local();
        let wo = si.sh.to_local(ls.wi);
        let f = bsdf.eval(si.uv, wi, wo, TransportMode::Radiance);
        if f.is_black() {
            return Rgb::BLACK;
        }
        let shadow = if ls.dist.is_finite() { si.spawn_ray_to(ls.p) } else { si.spawn_ray(ls.wi) };
        ctx.rays += 1;
        if scene.occluded(&shadow) {
            return Rgb::BLACK;
        }
        let light_pdf = pmf * ls.pdf;
        let w = if ls.delta { 1.0 } else { mis_power(light_pdf, bsdf.pdf(si.uv, wi, wo)) };
        f * ls.radiance * (w / light_pdf)
    }
}

/// Radiance from environment emitters along an escaping direction, each MIS-weighted against
/// its own light sampling.
fn environment(scene: &Scene, d: Vec3, prev: Option<PrevVertex>) -> Rgb {
    let mut l = Rgb::BLACK;
    for &i in scene.environment_emitters() {
        let e = &scene.emitters[i as usize];
        let le = e.eval_env(d);
        if le.is_black() {
            continue;
        }
        let w = match prev {
            Some(pv) if !pv.delta => mis_power(pv.pdf, scene.emitter_pmf(i as usize) * e.pdf_env(d)),
            _ => 1.0,
        };
        l += le * w;
    }
    l
}
