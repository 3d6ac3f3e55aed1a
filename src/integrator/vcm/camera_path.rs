//! Camera subpaths of vertex connection and merging: at every smooth vertex, light sampling
//! (`s = 1`), connections to the vertices of the pixel's light path (`s ≥ 2`) and merges with
//! every light vertex of the iteration within the radius; emitters found along the path
//! (`s = 0`). Each contribution is weighted by the MIS quantities of both subpaths
//! ([`super::mis`]).

use super::light_path::LightVertex;
use super::mis::{MisState, weight};
use super::{Iteration, MergeRecord, hero_weight};
use crate::bsdf::{Bsdf, TransportMode};
use crate::geometry::SurfaceInteraction;
use crate::light::{Emitter, LightSample};
use crate::math::{INV_PI, Ray, Rgb, Vec3, offset_ray_origin};
use crate::sampler::Sampler;
use crate::transport::continuation::{DepthLimit, PathState, Roulette, shading_correction};
use crate::transport::event_limit::{EVENT_LIMIT, record_cut};
use crate::transport::lighting::sample_emitter_from;

/// The camera subpath's state at its current vertex.
pub(super) struct CameraVertex<'a> {
    pub si: &'a SurfaceInteraction,
    pub bsdf: &'a Bsdf,
    pub beta: Rgb,
    pub mis: MisState,
    /// Segments from the camera.
    pub depth: u32,
    /// The path refracted through dispersive glass on the way ([`hero_weight`]).
    pub hero_only: bool,
    /// How merging at this vertex counts ([`super::mis::MisFactors::first_vertex_merge_scale`]).
    pub merge_scale: f32,
    /// The reflectance where the BSDF is one Lambertian lobe on the side of the vertex's `wi`
    /// ([`Bsdf::lambertian_lobe`]), so that merges there need no BSDF calls; `None` otherwise.
    pub lambertian: Option<Rgb>,
}

/// The MIS quantities of a camera subpath at its first vertex, reached along the unit
/// direction `d` at distance `dist` and cosine `cos` with the geometric normal there, and how
/// merging counts there. Cost: O(1).
pub(super) fn first_vertex_mis(it: &Iteration, d: Vec3, dist: f32, cos: f32) -> (MisState, f32) {
    let h = it.factors.heuristic;
    // the light-tracing technique's density relative to this camera sample's
    let density = it.camera.hit_density(d, dist, cos);
    let dvcm = if it.techniques.light_image { h.apply(it.light_paths / density) } else { 0.0 };
    (MisState { dvcm, dvc: 0.0, dvm: 0.0 }, it.factors.first_vertex_merge_scale(density))
}

/// Radiance along the camera ray `ray` of pixel `pixel`, by every technique the iteration
/// uses. Adds the rays traced to `rays`.
pub fn radiance(it: &Iteration, ray: &Ray, pixel: u64, sampler: &mut Sampler, rays: &mut u64) -> Rgb {
    let scene = it.scene;
    let tech = &it.techniques;
    let h = it.factors.heuristic;
    let limit = DepthLimit(it.max_depth);
    let roulette = Roulette::FromDepth(it.rr_depth);
    let light_path = it.light_path(pixel);
    let mut l = Rgb::BLACK;
    let mut path = PathState::new(Rgb::WHITE);
    let mut mis = MisState::default();
    let mut ray = *ray;
    // no smooth vertex yet (what the photon mappers' emission and first merge depend on)
    let mut specular = true;
    let mut prev = ray.o;
    let mut merge_scale;
    // refracted through dispersive glass: the hero wavelength alone carries on
    let mut hero_only = false;
    *rays += 1;
    let wl = it.wavelengths;
    let mut hit = scene.intersect(&ray);
    SurfaceInteraction::set_wavelengths(&mut hit, wl);
    for events in 1.. {
        if events > EVENT_LIMIT {
            record_cut();
            break;
        }
        let depth = path.depth + 1;
        let Some(si) = hit else {
            if limit.allows(depth) {
                l += path.beta * hero_weight(hero_only) * environment(it, ray.d, depth, &mis, specular);
            }
            break;
        };
        let dist = si.t * ray.d.length();
        if depth == 1 {
            (mis, merge_scale) = first_vertex_mis(it, ray.d, dist, si.wi.dot(si.ng));
        } else {
            merge_scale = 1.0;
            mis.arrive(h, Some(dist * dist), si.wi.dot(si.ng));
        }
        if let Some((ei, area)) = scene.area_emitter(&si) {
            let le = area.eval(&si, wl);
            if !le.is_black() && limit.allows(depth) {
                let w = emission_weight(it, ei as usize, prev, &si, depth, &mis, specular);
                l += path.beta * le * hero_weight(hero_only) * w;
            }
        }
        if !tech.camera_paths || !limit.allows(depth + 1) {
            break;
        }
        let bsdf = scene.bsdf(&si);
        if bsdf.lobes().has_smooth() {
            let lambertian = tech.merge.and_then(|_| bsdf.lambertian_lobe(si.uv, si.wi_local()));
            let v = CameraVertex { si: &si, bsdf, beta: path.beta, mis, depth, hero_only, merge_scale, lambertian };
            // the merge's search starts first: its loads from memory overlap the shadow rays
            let search = tech.merge.and_then(|_| it.merge_query(si.p));
            if tech.light_sampling {
                l += light_sample(it, &v, sampler, rays);
            }
            if let Some(s) = &search {
                it.prefetch_merge(s);
            }
            if tech.connect {
                for lv in light_path {
                    if !limit.allows(lv.tag.depth() + 1 + depth) {
                        break;
                    }
                    l += connect(it, &v, lv, rays);
                }
            }
            if let Some(merge) = tech.merge {
                if let Some(s) = &search {
                    l += it.merge(s, |lv| merge_one(it, &v, lv, merge == super::Merge::Unweighted));
                }
                if merge == super::Merge::Unweighted {
                    // progressive photon mapping gathers once, at the first smooth vertex
                    break;
                }
            }
            specular = false;
        }
        let Some(next) = path.scatter(&si, bsdf, sampler, TransportMode::Radiance, roulette) else { break };
        hero_only |= bsdf.splits_wavelengths(si.wi_local(), next.sample.wo);
        let pdf_rev = if next.sample.delta { 0.0 } else { bsdf.pdf(si.uv, next.sample.wo, si.wi_local()) };
        mis.scatter(&it.factors, next.sample.delta, next.wo.dot(si.ng), next.sample.pdf, pdf_rev, merge_scale);
        prev = si.p;
        ray = next.ray;
        *rays += 1;
        hit = scene.intersect(&ray);
        SurfaceInteraction::set_wavelengths(&mut hit, wl);
    }
    l
}

/// The weight of emission from area emitter `ei` found at `si` by a camera subpath of `depth`
/// segments whose previous vertex is `prev` (`s = 0`).
pub(super) fn emission_weight(
    it: &Iteration,
    ei: usize,
    prev: Vec3,
    si: &SurfaceInteraction,
    depth: u32,
    mis: &MisState,
    specular: bool,
) -> f32 {
    if let Some(w) = unweighted_emission(it, depth, specular) {
        return w;
    }
    let scene = it.scene;
    let emitter = scene.emitter_at(ei, it.time);
    let n = si.sh.z;
    let d = si.p - prev;
    let dist2 = d.length_squared();
    let cos = n.dot(si.wi).abs();
    let direct = scene.emitter_pmf(ei) * emitter.pdf_li(&scene.shapes, prev, si.p, n) * cos / dist2;
    found_emitter_weight(it, mis, direct, || {
        let (pos, dir) = emitter.pdf_emission(&scene.shapes, n, si.wi);
        scene.emitter_power_pmf(ei) * pos * dir
    })
}

/// The weight of emission found by a camera subpath of `depth` segments where no MIS applies:
/// 1 seen directly (0 with `hide_emitters`); without light sampling (photon mapping) 1 on
/// paths with no smooth vertex yet, 0 after one, whose merges carry it. `None` where the
/// emission is weighted against the other techniques.
fn unweighted_emission(it: &Iteration, depth: u32, specular: bool) -> Option<f32> {
    if depth == 1 {
        return Some(if it.hide_emitters { 0.0 } else { 1.0 });
    }
    let tech = &it.techniques;
    (!tech.light_sampling).then_some(if specular && tech.camera_paths { 1.0 } else { 0.0 })
}

/// The weight of emission found by a camera subpath (`s = 0`) against light sampling, whose
/// density of the emitter's point (or direction, at infinity) is `direct`, and, with
/// connections, against the longer light subpaths, which start there with density
/// `emission()`.
fn found_emitter_weight(it: &Iteration, mis: &MisState, direct: f32, emission: impl FnOnce() -> f32) -> f32 {
    let h = it.factors.heuristic;
    let mut others = h.apply(direct) * mis.dvcm;
    if it.techniques.connect {
        others += h.apply(emission()) * mis.dvc;
    }
    weight(others)
}

/// Environment emission along the escaping direction `d` of a camera subpath of `depth`
/// segments, each emitter weighted against its other techniques.
fn environment(it: &Iteration, d: Vec3, depth: u32, mis: &MisState, specular: bool) -> Rgb {
    let scene = it.scene;
    let mut l = Rgb::BLACK;
    for &i in scene.environment_emitters() {
        let i = i as usize;
        let e = &scene.emitters[i];
        let le = e.eval_env(d, it.wavelengths);
        if le.is_black() {
            continue;
        }
        let w = unweighted_emission(it, depth, specular).unwrap_or_else(|| {
            found_emitter_weight(it, mis, scene.emitter_pmf(i) * e.pdf_env(d), || {
                let (pos, dir) = e.pdf_emission(&scene.shapes, Vec3::ZERO, -d);
                scene.emitter_power_pmf(i) * pos * dir
            })
        });
        l += le * w;
    }
    l
}

/// Light sampling at a camera vertex (`s = 1`), weighted against reaching the light by the
/// BSDF (`s = 0`) and, with connections, against longer light subpaths.
fn light_sample(it: &Iteration, v: &CameraVertex, sampler: &mut Sampler, rays: &mut u64) -> Rgb {
    let scene = it.scene;
    let si = v.si;
    let Some((ei, pick, ls)) = sample_emitter_from(scene, si.p, it.time, it.wavelengths, sampler) else {
        return Rgb::BLACK;
    };
    let emitter = scene.emitter_at(ei, it.time);
    let (wi, wo) = (si.wi_local(), si.sh.to_local(ls.wi));
    let f = v.bsdf.eval(si.uv, wi, wo, TransportMode::Radiance);
    if f.is_black() || !(pick > 0.0) {
        return Rgb::BLACK;
    }
    let light_pdf = pick * ls.pdf;
    let w = light_sample_weight(it, v, ei, pick, &emitter, &ls, wi, wo);
    let hero = hero_weight(v.hero_only || v.bsdf.splits_wavelengths(wi, wo));
    let c = v.beta * f * hero * ls.radiance * (w / light_pdf);
    if c.is_black() {
        return Rgb::BLACK;
    }
    *rays += 1;
    let shadow = if ls.dist.is_finite() { si.spawn_ray_to(ls.p) } else { si.spawn_ray(ls.wi) };
    if scene.occluded(&shadow) { Rgb::BLACK } else { c }
}

/// The weight of light sample `ls` of emitter `ei` (chosen with probability `pick`) at camera
/// vertex `v` (`s = 1`), against reaching the light by the BSDF and, with connections, against
/// the light subpaths that start at the sampled point; `wi` and `wo` are the directions towards
/// the previous camera vertex and the light in `v`'s shading frame.
#[allow(clippy::too_many_arguments)]
pub(super) fn light_sample_weight(
    it: &Iteration,
    v: &CameraVertex,
    ei: usize,
    pick: f32,
    emitter: &Emitter,
    ls: &LightSample,
    wi: Vec3,
    wo: Vec3,
) -> f32 {
    let scene = it.scene;
    let h = it.factors.heuristic;
    let si = v.si;
    let light_pdf = pick * ls.pdf;
    let bsdf_pdf = if ls.delta { 0.0 } else { v.bsdf.pdf(si.uv, wi, wo) };
    let mut others = h.apply(bsdf_pdf / light_pdf);
    if it.techniques.connect {
        let (pos, dir) = emitter.pdf_emission(&scene.shapes, ls.n, -ls.wi);
        let (direct, cos_light) = if emitter.is_delta_position() {
            (ls.dist * ls.dist, 1.0)
        } else if emitter.is_at_infinity() {
            (ls.pdf, 1.0)
        } else {
            (ls.pdf, ls.n.dot(ls.wi).abs())
        };
        let ratio = scene.emitter_power_pmf(ei) * pos * dir * ls.wi.dot(si.ng).abs() / (pick * direct * cos_light);
        let pdf_rev = v.bsdf.pdf(si.uv, wo, wi);
        others += h.apply(ratio) * (it.factors.vm_weight * v.merge_scale + v.mis.dvcm + v.mis.dvc * h.apply(pdf_rev));
    }
    weight(others)
}

/// The segment joining a camera vertex to a light vertex, as a connection and its weight read
/// it: the unit direction from the camera vertex, the squared distance, and the directions
/// towards the neighbours and along the segment in each vertex's shading frame.
pub(super) struct Joint<'a> {
    pub dir: Vec3,
    pub dist2: f32,
    pub wi_c: Vec3,
    pub wo_c: Vec3,
    pub bsdf_l: &'a Bsdf,
    pub wi_l: Vec3,
    pub wo_l: Vec3,
}

impl<'a> Joint<'a> {
    /// The segment from `v` to `lv`; `None` where they coincide. Cost: four frame rotations.
    pub(super) fn new(it: &Iteration<'a>, v: &CameraVertex, lv: &LightVertex) -> Option<Joint<'a>> {
        let (si, ls) = (v.si, &lv.si);
        let d = ls.p - si.p;
        let dist2 = d.length_squared();
        if !(dist2 > 0.0) {
            return None;
        }
        let dir = d / dist2.sqrt();
        Some(Joint {
            dir,
            dist2,
            wi_c: si.wi_local(),
            wo_c: si.sh.to_local(dir),
            bsdf_l: it.scene.bsdf(ls),
            wi_l: ls.wi_local(),
            wo_l: ls.sh.to_local(-dir),
        })
    }
}

/// Connects camera vertex `v` with light vertex `lv` (`s ≥ 2`).
fn connect(it: &Iteration, v: &CameraVertex, lv: &LightVertex, rays: &mut u64) -> Rgb {
    let (si, ls) = (v.si, &lv.si);
    let Some(j) = Joint::new(it, v, lv) else { return Rgb::BLACK };
    let f_c = v.bsdf.eval(si.uv, j.wi_c, j.wo_c, TransportMode::Radiance);
    if f_c.is_black() {
        return Rgb::BLACK;
    }
    let f_l = j.bsdf_l.eval(ls.uv, j.wi_l, j.wo_l, TransportMode::Importance);
    if f_l.is_black() {
        return Rgb::BLACK;
    }
    let Some(corr) = shading_correction(ls, j.wi_l, j.wo_l, -j.dir) else { return Rgb::BLACK };
    let w = connection_weight(it, v, lv, &j);
    let hero_only = v.hero_only
        || lv.tag.hero_only()
        || v.bsdf.splits_wavelengths(j.wi_c, j.wo_c)
        || j.bsdf_l.splits_wavelengths(j.wi_l, j.wo_l);
    let c = v.beta * f_c * f_l * lv.beta * hero_weight(hero_only) * (corr * w / j.dist2);
    if c.is_black() || !c.is_finite() {
        return Rgb::BLACK;
    }
    *rays += 1;
    let target = offset_ray_origin(ls.p, ls.ng, -j.dir);
    if it.scene.occluded(&si.spawn_ray_to(target)) { Rgb::BLACK } else { c }
}

/// The weight of the connection of camera vertex `v` with light vertex `lv` along `j`
/// (`s ≥ 2`), against every other technique.
pub(super) fn connection_weight(it: &Iteration, v: &CameraVertex, lv: &LightVertex, j: &Joint) -> f32 {
    let h = it.factors.heuristic;
    let (si, ls) = (v.si, &lv.si);
    let (cos_c, cos_l) = (j.dir.dot(si.ng).abs(), j.dir.dot(ls.ng).abs());
    let camera_dir = v.bsdf.pdf(si.uv, j.wi_c, j.wo_c) * cos_l / j.dist2;
    let camera_rev = v.bsdf.pdf(si.uv, j.wo_c, j.wi_c);
    let light_dir = j.bsdf_l.pdf(ls.uv, j.wi_l, j.wo_l) * cos_c / j.dist2;
    let light_rev = j.bsdf_l.pdf(ls.uv, j.wo_l, j.wi_l);
    let vm = it.factors.vm_weight;
    let w_light = h.apply(camera_dir) * (vm + lv.mis.dvcm + lv.mis.dvc * h.apply(light_rev));
    let w_camera = h.apply(light_dir) * (vm * v.merge_scale + v.mis.dvcm + v.mis.dvc * h.apply(camera_rev));
    weight(w_light + w_camera)
}

/// One merge of camera vertex `v` with light vertex `lv` found within the radius: the BSDF
/// (without the cosine) times the light vertex's power, weighted against the other merges and
/// the connections (`unweighted`: progressive photon mapping's single merge). The caller
/// divides by `π r² ·` light paths.
fn merge_one(it: &Iteration, v: &CameraVertex, lv: &MergeRecord, unweighted: bool) -> Rgb {
    if !DepthLimit(it.max_depth).allows(lv.tag.depth() + v.depth) {
        return Rgb::BLACK;
    }
    let si = v.si;
    let (wi, wo) = (si.wi_local(), si.sh.to_local(lv.wi));
    let cos = wo.z.abs();
    let (f, dir, rev) = merge_bsdf(v, wi, wo, !unweighted);
    if f.is_black() || !(cos > 1e-6) {
        return Rgb::BLACK;
    }
    let w = if unweighted { 1.0 } else { merge_weight(it, v, lv, dir, rev) };
    let hero_only = v.hero_only || lv.tag.hero_only() || v.bsdf.splits_wavelengths(wi, wo);
    v.beta * f * lv.beta * hero_weight(hero_only) * (w / cos)
}

/// The BSDF value (with the cosine) of camera vertex `v` for the directions `wi` (towards the
/// previous camera vertex) and `wo` (towards the light vertex) in its shading frame, and with
/// `densities` the BSDF's densities of `wo` from `wi` and of `wi` from `wo` (else zeros).
/// Lambertian vertices take the closed form the diffuse BSDF evaluates (two-sided ones on the
/// side of `wi`), without a BSDF call per merge.
#[inline]
pub(super) fn merge_bsdf(v: &CameraVertex, wi: Vec3, wo: Vec3, densities: bool) -> (Rgb, f32, f32) {
    if let Some(rho) = v.lambertian {
        let side = if wi.z >= 0.0 { 1.0 } else { -1.0 };
        let (cos_i, cos_o) = (wi.z * side, wo.z * side);
        if cos_i <= 0.0 || cos_o <= 0.0 {
            return (Rgb::BLACK, 0.0, 0.0);
        }
        return (rho * (INV_PI * cos_o), cos_o * INV_PI, cos_i * INV_PI);
    }
    let si = v.si;
    let f = v.bsdf.eval(si.uv, wi, wo, TransportMode::Radiance);
    if !densities || f.is_black() {
        return (f, 0.0, 0.0);
    }
    (f, v.bsdf.pdf(si.uv, wi, wo), v.bsdf.pdf(si.uv, wo, wi))
}

/// The weight of the merge of camera vertex `v` with light vertex `lv` against the other
/// merges and the connections, `dir` being the BSDF's density at `v` of the direction towards
/// the light vertex and `rev` that of the reverse ([`merge_bsdf`]).
pub(super) fn merge_weight(it: &Iteration, v: &CameraVertex, lv: &MergeRecord, dir: f32, rev: f32) -> f32 {
    let h = it.factors.heuristic;
    let vc = it.factors.vc_weight;
    let w_light = lv.dvcm * vc + lv.dvm * h.apply(dir);
    let w_camera = v.mis.dvcm * vc + v.mis.dvm * h.apply(rev);
    // relative to this merge, which counts `merge_scale`
    weight((w_light + w_camera) / v.merge_scale)
}
