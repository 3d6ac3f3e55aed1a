//! Light subpaths of vertex connection and merging: traced from an emitter chosen by power,
//! with the MIS quantities of [`super::mis`] kept at every vertex; the vertices on smooth
//! surfaces are stored for connections and merges, and (with the light-image technique)
//! connected to the lens and splatted.

use super::mis::{MisState, weight};
use super::scatter::{Scatter, medium_point};
use super::segments::Place;
use super::{Iteration, VertexTag, hero_weight};
use crate::bsdf::TransportMode;
use crate::film::SplatList;
use crate::geometry::SurfaceInteraction;
use crate::light::Emitter;
use crate::math::{Ray, Rgb, Vec2, Vec3};
use crate::sampler::Sampler;
use crate::sensor::LensConnection;
use crate::transport::continuation::{DepthLimit, PathState, Roulette};
use crate::transport::event_limit::{EVENT_LIMIT, record_cut};
use crate::transport::lens::splat_lens_connection;
use crate::transport::media::{emission_medium, next_medium};
use crate::transport::segment::{Passage, SegmentEnd};

/// A stored light-subpath vertex on a smooth surface or in a medium. Memory:
/// `size_of::<LightVertex>()` (about 180 bytes), a few per light path.
#[derive(Clone, Copy, Debug)]
pub struct LightVertex {
    /// The hit, `wi` pointing back along the light path (a medium vertex:
    /// [`super::scatter::medium_point`]).
    pub si: SurfaceInteraction,
    /// Power the path carries into the vertex (per light path: divide by their number).
    pub beta: Rgb,
    pub mis: MisState,
    /// Segments from the light to this vertex, whether the path refracted through
    /// dispersive glass on the way, and whether the vertex is in a medium.
    pub tag: VertexTag,
    /// The medium the vertex is in ([`NO_MEDIUM`] for none; a surface vertex's: the side
    /// the light path arrived from).
    pub medium: u32,
}

/// [`LightVertex::medium`] of a vertex in no medium.
pub const NO_MEDIUM: u32 = u32::MAX;

impl LightVertex {
    /// The medium the vertex is in.
    #[inline]
    pub fn medium(&self) -> Option<u32> {
        (self.medium != NO_MEDIUM).then_some(self.medium)
    }

    /// What scatters at the vertex.
    #[inline]
    pub(super) fn scatter<'s>(&self, it: &Iteration<'s>) -> Scatter<'s> {
        match (self.tag.is_in_medium(), self.medium()) {
            (true, Some(m)) => Scatter::in_medium(it.scene, m),
            _ => Scatter::Surface(it.scene.bsdf(&self.si)),
        }
    }
}

/// Traces light path `index` of iteration `it`, appending its stored vertices to `vertices`
/// and its lens connections to `splats`. Returns the rays traced.
pub fn trace(
    it: &Iteration,
    index: u64,
    sampler: &mut Sampler,
    vertices: &mut Vec<LightVertex>,
    splats: &mut SplatList,
) -> u64 {
    let scene = it.scene;
    let h = it.factors.heuristic;
    sampler.start(super::LIGHT_SALT ^ (index >> 32).wrapping_mul(0x9e37_79b9_7f4a_7c15), index as u32);
    let Some((ei, pick, _)) = scene.sample_emitter_by_power(sampler.next_1d()) else { return 0 };
    let (u_pos, u_dir, u_pick) = (sampler.next_2d(), sampler.next_2d(), sampler.next_u64());
    let emitter = scene.emitter_at(ei, it.time);
    let Some(es) = emitter.sample_le(&scene.shapes, u_pos, u_dir, u_pick, it.wavelengths) else { return 0 };
    let (pdf_pos, pdf_dir) = emitter.pdf_emission(&scene.shapes, es.n, es.ray.d);
    let emission_pdf = pick * pdf_pos * pdf_dir;
    if !(emission_pdf > 0.0 && pick > 0.0) {
        return 0;
    }
    let infinite = emitter.is_at_infinity();
    let mut mis = emission_mis(it, &emitter, emission_pdf, es.n.dot(es.ray.d));
    let mut path = PathState::new(es.weight / pick);
    let roulette = Roulette::FromDepth(it.rr_depth);
    let limit = DepthLimit(it.max_depth);
    let origin = es.ray.o;
    let mut ray = es.ray.at_time(it.time);
    let mut medium = if it.media { emission_medium(scene, ei, &ray) } else { None };
    // the previous vertex scattered in a medium (the light's point does not)
    let mut from_medium = false;
    let mut rays = 0;
    // refracted through dispersive glass: the hero wavelength alone carries on
    let mut hero_only = false;
    // leaving a medium vertex with beams merged: `h(cos/pdf)` of the direction left, for the
    // beam merge there, which the next segment weighs (the camera's beam would be that segment)
    let mut beam_pending = 0.0;
    for events in 1.. {
        if events > EVENT_LIMIT {
            record_cut();
            break;
        }
        let Some(seg) = it.advance(&ray, medium, sampler) else {
            rays += 1;
            break;
        };
        rays += seg.rays;
        let (si, scatter) = match seg.end {
            SegmentEnd::Escaped => break,
            SegmentEnd::Surface(si) => (si.at_wavelengths(it.wavelengths), Scatter::Surface(scene.bsdf(&si))),
            SegmentEnd::Medium(p) => {
                let Some(m) = seg.medium else { break };
                (medium_point(p, ray.d, it.time, it.wavelengths), Scatter::in_medium(scene, m))
            }
        };
        medium = seg.medium;
        path.beta *= seg.weight;
        let depth = path.depth + 1;
        if events == 1 {
            let direct = direct_density(it, ei, &emitter, origin, es.n, &si);
            mis.dvcm *= h.apply(direct);
        }
        let dist2 = match (it.media, infinite && events == 1) {
            (_, true) => None,
            (false, _) => Some(si.t * si.t * ray.d.length_squared()),
            (true, _) => Some(seg.length * seg.length),
        };
        let medium_vertex = scatter.is_medium();
        let (cos_in, forward, reverse) =
            (scatter.cos(&si, si.wi), seg.passage.forward(medium_vertex), seg.passage.reverse(from_medium));
        mis.arrive(h, dist2, cos_in, forward, reverse);
        if beam_pending > 0.0 {
            let scale = it.factors.beam_scale(reverse, seg.passage.beam_reverse());
            mis.merge_left(&it.factors, beam_pending, scale, cos_in, forward, reverse);
        }
        let here = Place { si: &si, scatter, medium };
        if scatter.is_smooth() {
            if it.techniques.stores_light_vertices() {
                vertices.push(LightVertex {
                    si,
                    beta: path.beta,
                    mis,
                    tag: VertexTag::new(depth, hero_only).in_medium(medium_vertex),
                    medium: medium.unwrap_or(NO_MEDIUM),
                });
            }
            if it.techniques.light_image && limit.allows(depth + 1) {
                rays += lens_connection(it, &here, &mis, path.beta, hero_only, sampler.next_2d(), splats);
            }
        }
        let passes_null = passes_null_components(it, &here);
        if !limit.allows(depth + 2) && !passes_null {
            break;
        }
        let Some(next) = continue_from(it, &here, &mut path, sampler, TransportMode::Importance, roulette) else {
            break;
        };
        if !next.null_crossing && !limit.allows(depth + 2) {
            break;
        }
        hero_only |= scatter.splits_wavelengths(si.wi_local(), next.wo_local);
        let merge_scale = it.factors.merge_scale(medium_vertex);
        let k = mis.scatter(&it.factors, next.delta, next.cos_out, next.pdf, next.pdf_rev, merge_scale);
        beam_pending = if medium_vertex && it.factors.beam_merge > 0.0 { k } else { 0.0 };
        medium = next.medium;
        from_medium = medium_vertex;
        ray = next.ray;
    }
    rays
}

/// A subpath's next direction from its vertex, as the MIS quantities and the next segment
/// need it.
pub(super) struct Continued {
    pub ray: Ray,
    /// The new direction in the vertex's shading frame.
    pub wo_local: Vec3,
    pub delta: bool,
    pub pdf: f32,
    /// The density of the reverse direction.
    pub pdf_rev: f32,
    /// `|cos|` of the new direction with the geometric normal (one in a medium).
    pub cos_out: f32,
    /// The medium the new ray travels in.
    pub medium: Option<u32>,
    /// The path went straight through a null component in a scene with media (no bounce:
    /// [`passes_null_components`]).
    pub null_crossing: bool,
}

/// True where a subpath at `here` may go straight through a null component (a thin
/// dielectric's transmission, in a scene with media), which counts as no bounce: its depth
/// limit is checked after the sample, as `volpath` does.
#[inline]
pub(super) fn passes_null_components(it: &Iteration, here: &Place) -> bool {
    it.media && matches!(here.scatter, Scatter::Surface(b) if b.has_null_component())
}

/// Continues `path` from `here` by its BSDF or phase function (in `mode`), with Russian
/// roulette; `None` where the path ends. Cost: one BSDF sample and evaluation.
#[inline]
pub(super) fn continue_from(
    it: &Iteration,
    here: &Place,
    path: &mut PathState,
    sampler: &mut Sampler,
    mode: TransportMode,
    roulette: Roulette,
) -> Option<Continued> {
    let si = here.si;
    match here.scatter {
        Scatter::Surface(bsdf) => {
            let next = path.scatter(si, bsdf, sampler, mode, roulette)?;
            let null_crossing = it.media && bsdf.is_null_sample(si.wi_local(), &next.sample);
            if null_crossing {
                // in a scene with media, passing a null component (a thin dielectric's straight
                // transmission) is no bounce, as in volpath and Mitsuba's volpath
                path.depth -= 1;
            }
            let wo = next.sample.wo;
            let pdf_rev = if next.sample.delta { 0.0 } else { bsdf.pdf(si.uv, wo, si.wi_local()) };
            let medium = if it.media { next_medium(it.scene, si, next.wo, here.medium) } else { None };
            Some(Continued {
                ray: next.ray,
                wo_local: wo,
                delta: next.sample.delta,
                pdf: next.sample.pdf,
                pdf_rev,
                cos_out: next.wo.dot(si.ng),
                medium,
                null_crossing,
            })
        }
        Scatter::Medium(phase) => {
            let (d, pdf) = phase.sample(-si.wi, sampler.next_2d());
            if !path.continue_in_medium(sampler, mode, roulette) {
                return None;
            }
            Some(Continued {
                ray: Ray::new(si.p, d).at_time(si.time),
                wo_local: d,
                delta: false,
                pdf,
                pdf_rev: pdf,
                cos_out: 1.0,
                medium: here.medium,
                null_crossing: false,
            })
        }
    }
}

/// Connects the light vertex at `here` (MIS quantities `mis`, throughput `beta`) to the lens
/// point `u_lens` picks and splats what it carries, weighted against the longer camera
/// subpaths. Returns the rays traced.
fn lens_connection(
    it: &Iteration,
    here: &Place,
    mis: &MisState,
    beta: Rgb,
    hero_only: bool,
    u_lens: Vec2,
    splats: &mut SplatList,
) -> u64 {
    let (si, scatter) = (here.si, here.scatter);
    let weight = |c: &LensConnection, wi, wo, passage: &Passage| {
        hero_weight(hero_only || scatter.splits_wavelengths(wi, wo))
            * lens_weight(it, si, &scatter, mis, c, wi, wo, passage)
            * it.lens_share
    };
    if let (false, Scatter::Surface(bsdf)) = (it.media, scatter) {
        let weight = |c: &LensConnection, wi, wo| weight(c, wi, wo, &Passage::EMPTY);
        return splat_lens_connection(it.scene, it.sensor, &it.camera, si, bsdf, beta, it.time, u_lens, splats, weight);
    }
    let Some(c) = it.camera.sample_lens_connection(si.p, u_lens) else { return 0 };
    let (wi, wo) = (si.wi_local(), si.sh.to_local(c.wi));
    let f = scatter.eval(si, wi, wo, TransportMode::Importance);
    if f.is_black() {
        return 0;
    }
    let Some(corr) = scatter.importance_correction(si, wi, wo, c.wi) else { return 0 };
    let Some(passage) = it.passage_to_lens(here, c.lens) else { return 1 };
    let w = weight(&c, wi, wo, &passage);
    let exposure = it.sensor.exposure_weight(c.film, it.time);
    let contribution = beta * f * w * passage.transmittance * (corr * c.weight * exposure);
    let contribution = it.wavelengths.film_rgb(contribution);
    if contribution.is_finite() && !contribution.is_black() {
        splats.add(c.film, contribution);
    }
    1
}

/// The MIS quantities of a light subpath leaving `emitter` with density `emission_pdf` (the
/// product of the emitter's choice, position and direction densities) at cosine `cos_light`
/// with the light's normal; `dvcm` still waits for the first hit, where the density of light
/// sampling from it is known ([`direct_density`]). Cost: O(1).
pub(super) fn emission_mis(it: &Iteration, emitter: &Emitter, emission_pdf: f32, cos_light: f32) -> MisState {
    let h = it.factors.heuristic;
    let cos_light = if emitter.is_delta_position() || emitter.is_at_infinity() { 1.0 } else { cos_light.abs() };
    let dvc = if emitter.is_delta() { 0.0 } else { h.apply(cos_light / emission_pdf) };
    MisState { dvcm: h.apply(1.0 / emission_pdf), dvc, dvm: dvc * it.factors.vc_weight }
}

/// Density per unit area (solid angle for lights at infinity, 1 for delta lights) with which
/// light sampling at the first hit `si` would pick the light point `q` (normal `n`) of emitter
/// `ei`, times that emitter's probability of being chosen for it.
pub(super) fn direct_density(
    it: &Iteration,
    ei: usize,
    emitter: &Emitter,
    q: Vec3,
    n: Vec3,
    si: &SurfaceInteraction,
) -> f32 {
    let scene = it.scene;
    let pick = scene.emitter_pmf(ei);
    if emitter.is_delta() {
        return pick;
    }
    if emitter.is_at_infinity() {
        return pick * emitter.pdf_env(si.wi);
    }
    let d = si.p - q;
    let dist2 = d.length_squared();
    if !(dist2 > 0.0) {
        return 0.0;
    }
    let cos = n.dot(d).abs() / dist2.sqrt();
    pick * emitter.pdf_li(&scene.shapes, si.p, q, n) * cos / dist2
}

/// The weight of lens connection `c` of the light vertex `si` (scattering by `scatter`) whose
/// MIS quantities are `mis` (`t = 1`), against the techniques with longer camera subpaths (1
/// without them); `wi` and `wo` are the directions back along the light path and towards the
/// lens in `si`'s shading frame, `passage` the way from the vertex to the lens.
#[allow(clippy::too_many_arguments)]
pub(super) fn lens_weight(
    it: &Iteration,
    si: &SurfaceInteraction,
    scatter: &Scatter,
    mis: &MisState,
    c: &LensConnection,
    wi: Vec3,
    wo: Vec3,
    passage: &Passage,
) -> f32 {
    if !it.techniques.camera_paths {
        return 1.0;
    }
    // the camera's density of this vertex: through the passage from the lens
    let medium = scatter.is_medium();
    let area_density = it.camera.connection_density(c, scatter.cos(si, c.wi));
    let collision = passage.reverse(medium);
    let camera_pdf = area_density * collision;
    let pdf_rev = scatter.pdf(si, wo, wi);
    let h = it.factors.heuristic;
    // merging here would be at the camera path's first vertex, in a medium also along the
    // camera ray's beam
    let f = &it.factors;
    let vm = f.vm_weight * f.first_vertex_scales(area_density, collision, medium, passage.beam_reverse()).total();
    weight(h.apply(camera_pdf / it.light_paths) * (vm + mis.dvcm + mis.dvc * h.apply(pdf_rev)))
}

#[cfg(test)]
mod tests {
    /// 176 bytes: a surface point's texture lookup carries a spectral path's wavelengths, and
    /// the vertex its medium.
    #[test]
    fn light_vertex_stays_compact() {
        assert!(std::mem::size_of::<super::LightVertex>() <= 176, "{}", std::mem::size_of::<super::LightVertex>());
    }
}
