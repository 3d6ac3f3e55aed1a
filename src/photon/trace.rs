//! Pass 1: photon tracing from every emitter into a global and a caustic photon map.
//!
//! Photon `i` of a pass draws from its own sampler stream (seeded by the render seed, the pass
//! and `i`), photons are traced in fixed batches on all cores, and each map keeps the first
//! photons in index order, so the maps are identical at any thread count. Emitters are chosen
//! in proportion to their power; a photon's power is its emission weight divided by that
//! probability and by the number of photons *emitted* in its pass.
//!
//! * At surfaces with a diffuse lobe a photon is stored, then continues by Russian roulette on
//!   the surface's scattering albedo (the sampled weight), its power divided by the survival
//!   probability, which carries colour bleeding without bias.
//! * Mirrors and glass reflect and refract by their BSDFs (Fresnel decides between the two).
//! * The **caustic map** holds photons whose path is light → specular⁺ → diffuse (L S⁺ D),
//!   where S is a delta lobe or a near-specular glossy BSDF
//!   ([`Bsdf::is_near_specular`](crate::bsdf::Bsdf::is_near_specular)); it
//!   has its own pass, which stops when its count is reached, independently of the global one.
//! * The **global map** holds every other diffuse hit, direct ones (L D) included. Caustic
//!   photons are left out of it: lookups that need all light add the (denser) caustic map.

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use super::targets::CausticTargets;
use super::{Photon, PhotonMap};
use crate::bsdf::TransportMode;
use crate::integrator::continuation::{PathState, Roulette};
use crate::math::{Rgb, Vec3};
use crate::render::{RenderControl, Stage};
use crate::sampler::{Sampler, SamplerKind};
use crate::scene::Scene;

/// How many photons to trace and how far.
#[derive(Clone, Debug)]
pub struct TraceSettings {
    /// Photons to store in the global map.
    pub global_photons: usize,
    /// Photons to store in the caustic map.
    pub caustic_photons: usize,
    /// Longest photon path in segments from the light (`None`: unbounded, ended by roulette).
    pub max_segments: Option<u32>,
    pub seed: u64,
    pub sampler: SamplerKind,
    /// A pass gives up after emitting this many times its target (for scenes where few
    /// photons land where the map wants them).
    pub max_emit_factor: u64,
}

/// The photon maps of a scene.
#[derive(Clone, Debug, Default)]
pub struct PhotonMaps {
    pub global: PhotonMap,
    pub caustic: PhotonMap,
    /// Photons emitted to fill each map (their powers are divided by these).
    pub global_emitted: u64,
    pub caustic_emitted: u64,
}

/// Which map a pass fills.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Pass {
    Global,
    Caustic,
    /// Every diffuse hit after the first segment (progressive photon mapping: direct light
    /// comes from light sampling).
    Indirect,
}

/// A photon before its power is normalised by the emitted count.
#[derive(Clone, Copy, Debug)]
struct Traced {
    emitted_index: u64,
    pos: Vec3,
    power: Rgb,
    wi: Vec3,
    n: Vec3,
    depth: u32,
}

/// Photons emitted per batch (a fixed size keeps results independent of the thread count).
const BATCH: u64 = 4096;
/// Longest photon path when unbounded (roulette ends paths long before this).
const SAFETY_SEGMENTS: u32 = 256;

/// Traces both maps. Returns `None` when `control` cancels.
pub fn trace_photons(scene: &Scene, s: &TraceSettings, control: &dyn RenderControl) -> Option<PhotonMaps> {
    let has_specular = scene.bsdfs.iter().any(|b| b.focuses_caustics());
    let (global, global_emitted) = run_pass(scene, s, Pass::Global, s.global_photons, control)?;
    let (caustic, caustic_emitted) =
        if has_specular { run_pass(scene, s, Pass::Caustic, s.caustic_photons, control)? } else { (Vec::new(), 0) };
    Some(PhotonMaps {
        global: PhotonMap::new(global),
        caustic: PhotonMap::new(caustic),
        global_emitted,
        caustic_emitted,
    })
}

fn run_pass(
    scene: &Scene,
    s: &TraceSettings,
    pass: Pass,
    target: usize,
    control: &dyn RenderControl,
) -> Option<(Vec<Photon>, u64)> {
    if target == 0 || scene.emitters.is_empty() {
        return Some((Vec::new(), 0));
    }
    let targets = if pass == Pass::Caustic { CausticTargets::new(scene) } else { None };
    let cap = (target as u64).saturating_mul(s.max_emit_factor).max(BATCH);
    let per_round = (rayon::current_num_threads() as u64 * 4).max(1);
    let mut stored: Vec<Traced> = Vec::with_capacity(target + 1024);
    let mut next_batch = 0u64;
    let cancelled = AtomicBool::new(false);
    let emitted = loop {
        let batches: Vec<u64> = (next_batch..next_batch + per_round).collect();
        next_batch += per_round;
        let results: Vec<Vec<Traced>> = batches
            .par_iter()
            .map(|&b| {
                if cancelled.load(Ordering::Relaxed) || control.cancelled() {
                    cancelled.store(true, Ordering::Relaxed);
                    return Vec::new();
                }
                let mut out = Vec::new();
                let mut sampler = Sampler::new(s.sampler, s.seed ^ pass_salt(pass));
                for i in b * BATCH..(b + 1) * BATCH {
                    trace_one(scene, s, pass, targets.as_ref(), i, &mut sampler, &mut out);
                }
                out
            })
            .collect();
        if cancelled.load(Ordering::Relaxed) {
            return None;
        }
        for r in results {
            stored.extend(r);
        }
        let emitted_so_far = next_batch * BATCH;
        control.progress(Stage::Photons, (stored.len() as u64).min(target as u64), target as u64);
        if stored.len() >= target {
            // keep exactly the first `target` photons in emission order
            stored.truncate(target);
            break stored[target - 1].emitted_index + 1;
        }
        if emitted_so_far >= cap {
            break emitted_so_far;
        }
    };
    let scale = 1.0 / emitted as f32;
    let photons = stored.iter().map(|t| Photon::new(t.pos, t.power * scale, t.wi, t.n, t.depth)).collect();
    Some((photons, emitted))
}

/// Traces photons `first..first + count` of the progressive pass (every diffuse hit but the
/// first-segment ones), each with power divided by `count`. The result is in photon order
/// whatever the thread count. Returns `None` when `control` cancels.
pub fn trace_indirect_photons(
    scene: &Scene,
    s: &TraceSettings,
    first: u64,
    count: u64,
    control: &dyn RenderControl,
) -> Option<Vec<Photon>> {
    if count == 0 || scene.emitters.is_empty() {
        return Some(Vec::new());
    }
    let batches: Vec<(u64, u64)> =
        (0..count.div_ceil(BATCH)).map(|b| (first + b * BATCH, (first + (b + 1) * BATCH).min(first + count))).collect();
    let cancelled = AtomicBool::new(false);
    let results: Vec<Vec<Traced>> = batches
        .par_iter()
        .map(|&(a, b)| {
            if cancelled.load(Ordering::Relaxed) || control.cancelled() {
                cancelled.store(true, Ordering::Relaxed);
                return Vec::new();
            }
            let mut out = Vec::new();
            let mut sampler = Sampler::new(s.sampler, s.seed ^ pass_salt(Pass::Indirect));
            for i in a..b {
                trace_one(scene, s, Pass::Indirect, None, i, &mut sampler, &mut out);
            }
            out
        })
        .collect();
    if cancelled.load(Ordering::Relaxed) {
        return None;
    }
    let scale = 1.0 / count as f32;
    Some(results.iter().flatten().map(|t| Photon::new(t.pos, t.power * scale, t.wi, t.n, t.depth)).collect())
}

fn pass_salt(pass: Pass) -> u64 {
    match pass {
        Pass::Global => 0x51ed_270b_2b7e_a9c1,
        Pass::Caustic => 0x7c3a_99d5_1f0e_4b23,
        Pass::Indirect => 0x2f6b_1d3e_9a48_c5e7,
    }
}

/// Traces photon `index` of a pass, appending the photons it stores.
fn trace_one(
    scene: &Scene,
    s: &TraceSettings,
    pass: Pass,
    targets: Option<&CausticTargets>,
    index: u64,
    sampler: &mut Sampler,
    out: &mut Vec<Traced>,
) {
    // the stream changes every 2³² photons, so that very long progressive renders never repeat
    sampler.start(pass_salt(pass) ^ (index >> 32).wrapping_mul(0x9e37_79b9_7f4a_7c15), index as u32);
    let Some((ei, pmf, _)) = scene.sample_emitter(sampler.next_1d()) else { return };
    let u_pos = sampler.next_2d();
    let u_dir = sampler.next_2d();
    // separate numbers for the light's triangle and the target cone: one number for both
    // would tie each target to a part of the light
    let u_pick = sampler.next_u64();
    let u_cone = sampler.next_1d();
    let emitter = &scene.emitters[ei];
    let aimed = targets.and_then(|t| t.sample_emission(scene, emitter, u_pos, u_dir, u_pick, u_cone));
    let es = match aimed {
        Some(sample) => sample,
        None => emitter.sample_le(&scene.shapes, u_pos, u_dir, u_pick),
    };
    let Some(es) = es else { return };
    if !(pmf > 0.0) {
        return;
    }
    let mut path = PathState::new(es.weight / pmf);
    let mut ray = es.ray;
    let max_segments = s.max_segments.unwrap_or(SAFETY_SEGMENTS).min(SAFETY_SEGMENTS);
    let mut depth = 1u32; // segments travelled when the next hit is reached
    let mut specular_chain = true; // every bounce so far was a delta lobe or near-specular
    let mut bounced = false;
    let mut null_crossings = 0;
    while depth <= max_segments {
        let Some(si) = scene.intersect(&ray) else { return };
        let bsdf = scene.bsdf(&si);
        if bsdf.is_null() {
            // invisible surfaces neither store nor change the path
            null_crossings += 1;
            if null_crossings > 64 {
                return;
            }
            ray = si.spawn_ray(ray.d);
            continue;
        }
        let lobes = bsdf.lobes();
        if lobes.diffuse {
            let caustic = specular_chain && bounced;
            let keep = match pass {
                Pass::Global => !caustic,
                Pass::Caustic => caustic,
                Pass::Indirect => bounced,
            };
            if keep {
                let n = if si.wi.dot(si.sh.z) >= 0.0 { si.sh.z } else { -si.sh.z };
                out.push(Traced { emitted_index: index, pos: si.p, power: path.beta, wi: si.wi, n, depth });
            }
        }
        if depth == max_segments {
            return;
        }
        let Some(next) = path.scatter(&si, bsdf, sampler, TransportMode::Importance, Roulette::Albedo) else {
            return;
        };
        specular_chain &= next.sample.delta || bsdf.is_near_specular();
        bounced = true;
        if pass == Pass::Caustic && !specular_chain {
            // no later hit can be a caustic photon
            return;
        }
        ray = next.ray;
        depth += 1;
    }
}

#[cfg(test)]
mod tests;
