//! Camera subpaths of vertex connection and merging: at every smooth vertex, light sampling
//! (`s = 1`), connections to the vertices of the pixel's light path (`s ≥ 2`) and merges with
//! every light vertex of the iteration within the radius; emitters found along the path
//! (`s = 0`). Each contribution is weighted by the MIS quantities of both subpaths
//! ([`super::mis`]).

use super::light_path::{LightVertex, continue_from, passes_null_components};
use super::mis::{MergeScales, MisState, weight};
use super::scatter::{Scatter, medium_point};
use super::segments::Place;
use super::{Iteration, MergeRecord, hero_weight};
use crate::bsdf::TransportMode;
use crate::geometry::SurfaceInteraction;
use crate::light::{Emitter, LightSample};
use crate::math::{INV_PI, Ray, Rgb, Vec3};
use crate::sampler::Sampler;
use crate::transport::continuation::{DepthLimit, PathState, Roulette};
use crate::transport::event_limit::{EVENT_LIMIT, record_cut};
use crate::transport::lighting::sample_emitter_from;
use crate::transport::segment::{Passage, Pieces, SegmentEnd};

/// The camera subpath's state at its current vertex.
pub(super) struct CameraVertex<'a> {
    pub si: &'a SurfaceInteraction,
    pub scatter: Scatter<'a>,
    /// The medium the vertex is in (a surface vertex's: the side the path arrived from).
    pub medium: Option<u32>,
    pub beta: Rgb,
    pub mis: MisState,
    /// Segments from the camera.
    pub depth: u32,
    /// The path refracted through dispersive glass on the way ([`hero_weight`]).
    pub hero_only: bool,
    /// How merges at this vertex count relative to a surface merge, at its point and (a medium
    /// vertex) along the camera segment that reached it.
    pub scales: MergeScales,
    /// The throughput merges multiply: `beta`, over `σ_s` at a medium vertex (the distance
    /// sampling of both subpaths counted it at the point they merge into one).
    pub merge_beta: Rgb,
    /// The reflectance where the BSDF is one Lambertian lobe on the side of the vertex's `wi`
    /// ([`crate::bsdf::Bsdf::lambertian_lobe`]), so that merges there need no BSDF calls;
    /// `None` otherwise.
    pub lambertian: Option<Rgb>,
}

impl<'a> CameraVertex<'a> {
    /// Where the vertex stands, for connections.
    #[inline]
    pub(super) fn place(&self) -> Place<'a, 'a> {
        Place { si: self.si, scatter: self.scatter, medium: self.medium }
    }
}

/// The MIS quantities of a camera subpath at its first vertex, reached along the unit
/// direction `d` at distance `dist` and cosine `cos` with the geometric normal there (one in
/// a medium, `in_medium`), with the segment's distance density `forward` (one without
/// media) and its density `beam` of covering the vertex (passing it:
/// [`Passage::beam_forward`]), and how merging counts there. Cost: O(1).
pub(super) fn first_vertex_mis(
    it: &Iteration,
    d: Vec3,
    dist: f32,
    cos: f32,
    forward: f32,
    in_medium: bool,
    beam: Option<f32>,
) -> (MisState, MergeScales) {
    let h = it.factors.heuristic;
    // the light-tracing technique's density relative to this camera sample's
    let area_density = it.camera.hit_density(d, dist, cos);
    let density = area_density * forward;
    let dvcm = if it.techniques.light_image { h.apply(it.light_paths / density) } else { 0.0 };
    let scales = it.factors.first_vertex_scales(area_density, forward, in_medium, beam);
    (MisState { dvcm, dvc: 0.0, dvm: 0.0 }, scales)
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
    let mut scales;
    // refracted through dispersive glass: the hero wavelength alone carries on
    let mut hero_only = false;
    let wl = it.wavelengths;
    let mut medium = if it.media { it.sensor.medium } else { None };
    // the previous vertex scattered in a medium (the camera does not)
    let mut from_medium = false;
    for events in 1.. {
        if events > EVENT_LIMIT {
            record_cut();
            break;
        }
        let depth = path.depth + 1;
        let Some(seg) = it.advance(&ray, medium, sampler) else {
            *rays += 1;
            break;
        };
        *rays += seg.rays;
        if let Some(map) = &it.beam_merges {
            let pieces = &seg.pieces;
            let beam = Beam { ray: &ray, pieces, beta: path.beta, mis: &mis, events, depth, from_medium };
            l += beam_merges(it, map, &beam, hero_only);
        }
        let (si, scatter) = match seg.end {
            SegmentEnd::Escaped => {
                if limit.allows(depth) {
                    l += path.beta
                        * seg.weight
                        * hero_weight(hero_only)
                        * environment(it, ray.d, depth, &mis, specular, &seg.passage, from_medium);
                }
                break;
            }
            SegmentEnd::Surface(si) => (si.at_wavelengths(wl), Scatter::Surface(scene.bsdf(&si))),
            SegmentEnd::Medium(p) => {
                let Some(m) = seg.medium else { break };
                (medium_point(p, ray.d, it.time, wl), Scatter::in_medium(scene, m))
            }
        };
        medium = seg.medium;
        path.beta *= seg.weight;
        let medium_vertex = scatter.is_medium();
        let (forward, reverse) = (seg.passage.forward(medium_vertex), seg.passage.reverse(from_medium));
        let dist = if it.media { seg.length } else { si.t * ray.d.length() };
        let cos_in = scatter.cos(&si, si.wi);
        let beam = seg.passage.beam_forward();
        if events == 1 {
            (mis, scales) = first_vertex_mis(it, ray.d, dist, cos_in, forward, medium_vertex, beam);
        } else {
            scales = it.factors.scales(medium_vertex, forward, beam);
            mis.arrive(h, Some(dist * dist), cos_in, forward, reverse);
        }
        if let Some((ei, area)) = (!medium_vertex).then(|| scene.area_emitter(&si)).flatten() {
            let le = area.eval(&si, wl);
            if !le.is_black() && limit.allows(depth) {
                let w = emission_weight(it, ei as usize, prev, &si, depth, &mis, specular);
                l += path.beta * le * hero_weight(hero_only) * w;
            }
        }
        let here = Place { si: &si, scatter, medium };
        let passes_null = passes_null_components(it, &here);
        if !tech.camera_paths || !limit.allows(depth + 1) && !passes_null {
            break;
        }
        if scatter.is_smooth() {
            let map = tech.merge.and_then(|_| it.merge_map(medium_vertex));
            let lambertian = match (map, scatter) {
                (Some(_), Scatter::Surface(bsdf)) => bsdf.lambertian_lobe(si.uv, si.wi_local()),
                _ => None,
            };
            let merge_beta = match (map, medium) {
                (Some(_), Some(m)) if medium_vertex => merge_throughput(it, path.beta, m, si.p),
                _ => path.beta,
            };
            let v = CameraVertex {
                si: &si,
                scatter,
                medium,
                beta: path.beta,
                mis,
                depth,
                hero_only,
                scales,
                merge_beta,
                lambertian,
            };
            // the merge's search starts first: its loads from memory overlap the shadow rays
            let search = map.and_then(|m| Some((m, m.query(si.p)?)));
            if tech.light_sampling {
                l += light_sample(it, &v, sampler, rays);
            }
            if let Some((m, s)) = &search {
                m.prefetch(s);
            }
            if tech.connect {
                for lv in light_path {
                    if !limit.allows(lv.tag.depth() + 1 + depth) {
                        break;
                    }
                    l += connect(it, &v, lv, rays);
                }
            }
            if let (Some(merge), Some(_)) = (tech.merge, map) {
                if let Some((m, s)) = &search {
                    l += m.merge(s, |lv| merge_one(it, &v, lv, merge == super::Merge::Unweighted));
                }
                if merge == super::Merge::Unweighted {
                    // progressive photon mapping gathers once, at the first vertex that merges
                    break;
                }
            }
            // emission found from here on is the merges' (photon mapping without light
            // sampling), where this vertex merges (at its point or along its beam)
            specular &= tech.merge.is_some() && map.is_none() && !(scales.beam > 0.0);
        }
        let Some(next) = continue_from(it, &here, &mut path, sampler, TransportMode::Radiance, roulette) else { break };
        if !next.null_crossing && !limit.allows(depth + 1) {
            break;
        }
        hero_only |= scatter.splits_wavelengths(si.wi_local(), next.wo_local);
        mis.scatter(&it.factors, next.delta, next.cos_out, next.pdf, next.pdf_rev, scales.total());
        medium = next.medium;
        from_medium = medium_vertex;
        prev = si.p;
        ray = next.ray;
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
/// segments, each emitter weighted against its other techniques; `passage` is the escaping
/// segment's, which leaves a medium vertex when `from_medium`.
fn environment(
    it: &Iteration,
    d: Vec3,
    depth: u32,
    mis: &MisState,
    specular: bool,
    passage: &Passage,
    from_medium: bool,
) -> Rgb {
    let scene = it.scene;
    let mut l = Rgb::BLACK;
    // densities at infinity are per solid angle: the arrival adds only the passage's
    let mut arrived = *mis;
    arrived.arrive(it.factors.heuristic, None, 1.0, passage.forward(false), passage.reverse(from_medium));
    let mis = &arrived;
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
    let f = v.scatter.eval(si, wi, wo, TransportMode::Radiance);
    if f.is_black() || !(pick > 0.0) {
        return Rgb::BLACK;
    }
    *rays += 1;
    let Some(passage) = it.passage_to_light(&v.place(), ls.p, ls.wi, !ls.dist.is_finite()) else {
        return Rgb::BLACK;
    };
    let light_pdf = pick * ls.pdf;
    let w = light_sample_weight(it, v, ei, pick, &emitter, &ls, wi, wo, &passage);
    let hero = hero_weight(v.hero_only || v.scatter.splits_wavelengths(wi, wo));
    v.beta * f * hero * ls.radiance * passage.transmittance * (w / light_pdf)
}

/// The weight of light sample `ls` of emitter `ei` (chosen with probability `pick`) at camera
/// vertex `v` (`s = 1`), against reaching the light by the BSDF and, with connections, against
/// the light subpaths that start at the sampled point; `wi` and `wo` are the directions towards
/// the previous camera vertex and the light in `v`'s shading frame, `passage` the way from
/// the vertex to the light.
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
    passage: &Passage,
) -> f32 {
    let scene = it.scene;
    let h = it.factors.heuristic;
    let si = v.si;
    let light_pdf = pick * ls.pdf;
    let bsdf_pdf = if ls.delta { 0.0 } else { v.scatter.pdf(si, wi, wo) * passage.forward(false) };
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
        let reverse = passage.reverse(v.scatter.is_medium());
        let ratio =
            scene.emitter_power_pmf(ei) * pos * dir * v.scatter.cos(si, ls.wi) * reverse / (pick * direct * cos_light);
        let pdf_rev = v.scatter.pdf(si, wo, wi);
        others +=
            h.apply(ratio) * (it.factors.vm_weight * v.scales.total() + v.mis.dvcm + v.mis.dvc * h.apply(pdf_rev));
    }
    weight(others)
}

/// The segment joining a camera vertex to a light vertex, as a connection and its weight read
/// it: the unit direction from the camera vertex, the squared distance, the directions
/// towards the neighbours and along the segment in each vertex's shading frame, and what
/// scatters at the light vertex.
pub(super) struct Joint<'a> {
    pub dir: Vec3,
    pub dist2: f32,
    pub wi_c: Vec3,
    pub wo_c: Vec3,
    pub scatter_l: Scatter<'a>,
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
            scatter_l: lv.scatter(it),
            wi_l: ls.wi_local(),
            wo_l: ls.sh.to_local(-dir),
        })
    }
}

/// Connects camera vertex `v` with light vertex `lv` (`s ≥ 2`).
fn connect(it: &Iteration, v: &CameraVertex, lv: &LightVertex, rays: &mut u64) -> Rgb {
    let (si, ls) = (v.si, &lv.si);
    let Some(j) = Joint::new(it, v, lv) else { return Rgb::BLACK };
    let f_c = v.scatter.eval(si, j.wi_c, j.wo_c, TransportMode::Radiance);
    if f_c.is_black() {
        return Rgb::BLACK;
    }
    let f_l = j.scatter_l.eval(ls, j.wi_l, j.wo_l, TransportMode::Importance);
    if f_l.is_black() {
        return Rgb::BLACK;
    }
    let Some(corr) = j.scatter_l.importance_correction(ls, j.wi_l, j.wo_l, -j.dir) else { return Rgb::BLACK };
    let hero_only = v.hero_only
        || lv.tag.hero_only()
        || v.scatter.splits_wavelengths(j.wi_c, j.wo_c)
        || j.scatter_l.splits_wavelengths(j.wi_l, j.wo_l);
    *rays += 1;
    let light_place = Place { si: ls, scatter: j.scatter_l, medium: lv.medium() };
    let Some(passage) = it.passage(&v.place(), &light_place) else { return Rgb::BLACK };
    let w = connection_weight(it, v, lv, &j, &passage);
    let c = v.beta * f_c * f_l * lv.beta * hero_weight(hero_only) * (corr * w / j.dist2);
    if c.is_black() || !c.is_finite() {
        return Rgb::BLACK;
    }
    c * passage.transmittance
}

/// The weight of the connection of camera vertex `v` with light vertex `lv` along `j`
/// (`s ≥ 2`), against every other technique; `passage` is the way from `v` to `lv`.
pub(super) fn connection_weight(
    it: &Iteration,
    v: &CameraVertex,
    lv: &LightVertex,
    j: &Joint,
    passage: &Passage,
) -> f32 {
    let h = it.factors.heuristic;
    let (si, ls) = (v.si, &lv.si);
    let (cos_c, cos_l) = (v.scatter.cos(si, j.dir), j.scatter_l.cos(ls, j.dir));
    let camera_dir = v.scatter.pdf(si, j.wi_c, j.wo_c) * cos_l / j.dist2 * passage.forward(j.scatter_l.is_medium());
    let camera_rev = v.scatter.pdf(si, j.wo_c, j.wi_c);
    let light_dir = j.scatter_l.pdf(ls, j.wi_l, j.wo_l) * cos_c / j.dist2 * passage.reverse(v.scatter.is_medium());
    let light_rev = j.scatter_l.pdf(ls, j.wo_l, j.wi_l);
    let vm = it.factors.vm_weight;
    // a merge at the light vertex: at its point, and in a medium along the camera's beam,
    // which would be this segment
    let light_medium = j.scatter_l.is_medium();
    let light_scales = it.factors.scales(light_medium, passage.forward(light_medium), passage.beam_forward());
    let vm_light = vm * light_scales.total();
    let w_light = h.apply(camera_dir) * (vm_light + lv.mis.dvcm + lv.mis.dvc * h.apply(light_rev));
    let w_camera = h.apply(light_dir) * (vm * v.scales.total() + v.mis.dvcm + v.mis.dvc * h.apply(camera_rev));
    weight(w_light + w_camera)
}

/// [`CameraVertex::merge_beta`] of a medium vertex at `p` in medium `m` with throughput
/// `beta`: per channel over `σ_s` (zero where `σ_s` is, as `beta` is there). Cost: one lookup
/// of the medium's coefficients.
fn merge_throughput(it: &Iteration, beta: Rgb, m: u32, p: Vec3) -> Rgb {
    let sigma_s = it.scene.media[m as usize].properties(p, it.wavelengths).sigma_s;
    let over = |b: f32, s: f32| if s > 0.0 { b / s } else { 0.0 };
    Rgb::new(over(beta.r, sigma_s.r), over(beta.g, sigma_s.g), over(beta.b, sigma_s.b))
}

/// One merge of camera vertex `v` with light vertex `lv` found within the radius: the BSDF
/// (without the cosine) or the phase function times the light vertex's power, weighted
/// against the other merges and the connections (`unweighted`: progressive photon mapping's
/// single merge). The caller divides by the kernel's measure (`π r²` or `4/3 π r_v³`) times
/// the light paths.
fn merge_one(it: &Iteration, v: &CameraVertex, lv: &MergeRecord, unweighted: bool) -> Rgb {
    if !DepthLimit(it.max_depth).allows(lv.tag.depth() + v.depth) {
        return Rgb::BLACK;
    }
    let si = v.si;
    let (wi, wo) = (si.wi_local(), si.sh.to_local(lv.wi));
    // the phase function has no cosine to take out
    let cos = if v.scatter.is_medium() { 1.0 } else { wo.z.abs() };
    let (f, dir, rev) = merge_bsdf(v, wi, wo, !unweighted);
    if f.is_black() || !(cos > 1e-6) {
        return Rgb::BLACK;
    }
    let w = if unweighted { 1.0 } else { merge_weight(it, v, lv, dir, rev, v.scales.point) };
    let hero_only = v.hero_only || lv.tag.hero_only() || v.scatter.splits_wavelengths(wi, wo);
    v.merge_beta * f * lv.beta * hero_weight(hero_only) * (w / cos)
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
    let f = v.scatter.eval(si, wi, wo, TransportMode::Radiance);
    if !densities || f.is_black() {
        return (f, 0.0, 0.0);
    }
    (f, v.scatter.pdf(si, wi, wo), v.scatter.pdf(si, wo, wi))
}

/// The weight of a merge of camera vertex `v` with light vertex `lv` that counts `own`
/// (one of [`CameraVertex::scales`]) against the other merges
/// and the connections, `dir` being the BSDF's density at `v` of the direction towards the
/// light vertex and `rev` that of the reverse ([`merge_bsdf`]).
pub(super) fn merge_weight(it: &Iteration, v: &CameraVertex, lv: &MergeRecord, dir: f32, rev: f32, own: f32) -> f32 {
    merge_weight_of(it, &v.mis, v.scales.total(), lv, dir, rev, own)
}

/// [`merge_weight`] for a camera vertex with MIS quantities `mis` where every merge counts
/// `all` (the merge weighed included).
#[inline]
fn merge_weight_of(it: &Iteration, mis: &MisState, all: f32, lv: &MergeRecord, dir: f32, rev: f32, own: f32) -> f32 {
    let h = it.factors.heuristic;
    let vc = it.factors.vc_weight;
    let w_light = lv.dvcm * vc + lv.dvm * h.apply(dir);
    let w_camera = mis.dvcm * vc + mis.dvm * h.apply(rev);
    // every other technique relative to this merge, the other merges at the vertex included
    weight((w_light + w_camera + (all - own)) / own)
}

/// A camera segment, as beam merges along it read it: the ray it follows (unit direction),
/// its pieces, the throughput and MIS quantities of the camera subpath before it, the path's
/// events and segments up to its end, and whether it starts at a medium vertex.
pub(super) struct Beam<'r> {
    pub ray: &'r Ray,
    pub pieces: &'r Pieces,
    pub beta: Rgb,
    pub mis: &'r MisState,
    pub events: u32,
    pub depth: u32,
    pub from_medium: bool,
}

/// A point `t` along a [`Beam`], as a camera vertex there would be: the passage to it, the
/// density `cover` with which the beam covers it, the camera subpath's MIS quantities, how
/// merges count there, and its medium.
pub(super) struct BeamPoint {
    pub passage: Passage,
    pub cover: f32,
    pub mis: MisState,
    pub scales: MergeScales,
    pub medium: u32,
}

/// The camera vertex at distance `t` along beam `b` ([`BeamPoint`]); `None` where `t` is not
/// positive or lies beyond the pieces the beam follows or outside media. Cost: O(pieces).
#[inline]
pub(super) fn beam_point(it: &Iteration, b: &Beam, t: f32) -> Option<BeamPoint> {
    if !(t > 0.0) {
        return None;
    }
    let (passage, medium) = b.pieces.passage_to(t, b.ray, it.scene, it.wavelengths)?;
    let (collision, cover) = (passage.forward(true), passage.forward(false));
    let (mis, scales) = if b.events == 1 {
        first_vertex_mis(it, b.ray.d, t, 1.0, collision, true, Some(cover))
    } else {
        let mut mis = *b.mis;
        mis.arrive(it.factors.heuristic, Some(t * t), 1.0, collision, passage.reverse(b.from_medium));
        (mis, it.factors.scales(true, collision, Some(cover)))
    };
    Some(BeamPoint { passage, cover, mis, scales, medium })
}

/// The weight of the beam merge at `p` with light vertex `lv` against every other technique,
/// `dir` and `rev` the phase function's densities there ([`merge_weight`]).
#[inline]
pub(super) fn beam_merge_weight(it: &Iteration, p: &BeamPoint, lv: &MergeRecord, dir: f32, rev: f32) -> f32 {
    merge_weight_of(it, &p.mis, p.scales.total(), lv, dir, rev, p.scales.beam)
}

/// The beam merges along camera segment `b` (the beam radiance estimate of Jarosz, Zwicker &
/// Jensen 2008, weighted as Křivánek et al. 2014's point–beam estimator), through each of its
/// first [`crate::transport::segment::BEAM_PIECES`] pieces that lies in a medium: every light
/// vertex in a medium within `r_b` of the segment, at the point `t` along it nearest to the
/// vertex, is the phase function there times the light vertex's power and the transmittance
/// `T(t)` over the probability that the camera's distance sampling passes `t` (a short beam,
/// which stops where the segment does), over `π r_b² N`. Its weight compares it with every
/// technique that makes the path through a vertex at `t`, among them the point merge there.
/// Cost: one kd-tree segment query per piece, O(pieces) a vertex found.
pub(super) fn beam_merges(it: &Iteration, map: &super::BeamMap, b: &Beam, hero_only: bool) -> Rgb {
    let limit = DepthLimit(it.max_depth);
    let d = b.ray.d;
    let si = medium_point(b.ray.o, d, it.time, it.wavelengths);
    let mut l = Rgb::BLACK;
    for (t0, t1) in b.pieces.in_media() {
        l += map.merge(b.ray.o, d, t0, t1, |lv, t| {
            if !limit.allows(lv.tag.depth() + b.depth) {
                return Rgb::BLACK;
            }
            let Some(p) = beam_point(it, b, t) else { return Rgb::BLACK };
            let scatter = Scatter::in_medium(it.scene, p.medium);
            let (wi, wo) = (-d, lv.wi);
            let f = scatter.eval(&si, wi, wo, TransportMode::Radiance);
            let w = beam_merge_weight(it, &p, lv, scatter.pdf(&si, wi, wo), scatter.pdf(&si, wo, wi));
            let hero = hero_weight(hero_only || lv.tag.hero_only());
            b.beta * p.passage.transmittance * f * lv.beta * hero * (w / p.cover)
        });
    }
    l
}
