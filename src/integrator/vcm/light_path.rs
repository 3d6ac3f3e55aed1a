//! Light subpaths of vertex connection and merging: traced from an emitter chosen by power,
//! with the MIS quantities of [`super::mis`] kept at every vertex; the vertices on smooth
//! surfaces are stored for connections and merges, and (with the light-image technique)
//! connected to the lens and splatted.

use super::mis::{MisState, weight};
use super::{Iteration, VertexTag, hero_weight};
use crate::bsdf::{Bsdf, TransportMode};
use crate::film::SplatList;
use crate::geometry::SurfaceInteraction;
use crate::light::Emitter;
use crate::math::{Rgb, Vec3};
use crate::sampler::Sampler;
use crate::sensor::LensConnection;
use crate::transport::continuation::{DepthLimit, PathState, Roulette};
use crate::transport::event_limit::{EVENT_LIMIT, record_cut};
use crate::transport::lens::splat_lens_connection;

/// A stored light-subpath vertex on a smooth surface. Memory: `size_of::<LightVertex>()`
/// (about 170 bytes), a few per light path.
#[derive(Clone, Copy, Debug)]
pub struct LightVertex {
    /// The hit, `wi` pointing back along the light path.
    pub si: SurfaceInteraction,
    /// Power the path carries into the vertex (per light path: divide by their number).
    pub beta: Rgb,
    pub mis: MisState,
    /// Segments from the light to this vertex, and whether the path refracted through
    /// dispersive glass on the way.
    pub tag: VertexTag,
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
    let mut rays = 0;
    // refracted through dispersive glass: the hero wavelength alone carries on
    let mut hero_only = false;
    for events in 1.. {
        if events > EVENT_LIMIT {
            record_cut();
            break;
        }
        rays += 1;
        let Some(si) = scene.intersect(&ray).map(|si| si.at_wavelengths(it.wavelengths)) else { break };
        let depth = path.depth + 1;
        if depth == 1 {
            let direct = direct_density(it, ei, &emitter, origin, es.n, &si);
            mis.dvcm *= h.apply(direct);
        }
        let dist2 = (!infinite || depth > 1).then(|| si.t * si.t * ray.d.length_squared());
        mis.arrive(h, dist2, si.wi.dot(si.ng));
        let bsdf = scene.bsdf(&si);
        if bsdf.lobes().has_smooth() {
            if it.techniques.stores_light_vertices() {
                vertices.push(LightVertex { si, beta: path.beta, mis, tag: VertexTag::new(depth, hero_only) });
            }
            if it.techniques.light_image && limit.allows(depth + 1) {
                let u_lens = sampler.next_2d();
                let weight = |c: &LensConnection, wi, wo| {
                    hero_weight(hero_only || bsdf.splits_wavelengths(wi, wo))
                        * lens_weight(it, &si, bsdf, &mis, c, wi, wo)
                };
                rays += splat_lens_connection(
                    scene, it.sensor, &it.camera, &si, bsdf, path.beta, it.time, u_lens, splats, weight,
                );
            }
        }
        if !limit.allows(depth + 2) {
            break;
        }
        let Some(next) = path.scatter(&si, bsdf, sampler, TransportMode::Importance, roulette) else { break };
        hero_only |= bsdf.splits_wavelengths(si.wi_local(), next.sample.wo);
        let pdf_rev = if next.sample.delta { 0.0 } else { bsdf.pdf(si.uv, next.sample.wo, si.wi_local()) };
        mis.scatter(&it.factors, next.sample.delta, next.wo.dot(si.ng), next.sample.pdf, pdf_rev, 1.0);
        ray = next.ray;
    }
    rays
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
        return pick * emitter.pdf_env(-si.wi);
    }
    let d = si.p - q;
    let dist2 = d.length_squared();
    if !(dist2 > 0.0) {
        return 0.0;
    }
    let cos = n.dot(d).abs() / dist2.sqrt();
    pick * emitter.pdf_li(&scene.shapes, si.p, q, n) * cos / dist2
}

/// The weight of lens connection `c` of the light vertex `si` (BSDF `bsdf`) whose MIS
/// quantities are `mis` (`t = 1`), against the techniques with longer camera subpaths (1
/// without them); `wi` and `wo` are the directions back along the light path and towards the
/// lens in `si`'s shading frame.
#[allow(clippy::too_many_arguments)]
pub(super) fn lens_weight(
    it: &Iteration,
    si: &SurfaceInteraction,
    bsdf: &Bsdf,
    mis: &MisState,
    c: &LensConnection,
    wi: Vec3,
    wo: Vec3,
) -> f32 {
    if !it.techniques.camera_paths {
        return 1.0;
    }
    let camera_pdf = it.camera.connection_density(c, c.wi.dot(si.ng));
    let pdf_rev = bsdf.pdf(si.uv, wo, wi);
    let h = it.factors.heuristic;
    // merging here would be at the camera path's first vertex
    let vm = it.factors.vm_weight * it.factors.first_vertex_merge_scale(camera_pdf);
    weight(h.apply(camera_pdf / it.light_paths) * (vm + mis.dvcm + mis.dvc * h.apply(pdf_rev)))
}

#[cfg(test)]
mod tests {
    /// 172 bytes since a surface point's texture lookup carries a spectral path's wavelengths
    /// (12 bytes; 160 before).
    #[test]
    fn light_vertex_stays_compact() {
        assert!(std::mem::size_of::<super::LightVertex>() <= 172, "{}", std::mem::size_of::<super::LightVertex>());
    }
}
