//! The photon mapper's density estimates, for both of its modes: `lookup_size`-nearest with
//! precomputed irradiance (one-shot), or fixed radii from a radius field scaled down pass by
//! pass (progressive); both divide by the disc's part on the surface near edges.

use std::cell::RefCell;
use std::sync::Arc;

use crate::math::{Rgb, Vec3};
use crate::photon::{EdgeProbe, IrradianceCache, KnnResult, Lookup, PhotonMap, RadiusField};

thread_local! {
    /// Each worker's k-nearest buffer: radiance estimates allocate nothing after warm-up.
    static KNN: RefCell<KnnResult> = RefCell::new(KnnResult::new());
}

/// How the photon maps are read.
pub(crate) enum Lookups {
    /// One-shot: `k`-nearest estimates with the edge correction, precomputed irradiance at
    /// gather hits on Lambertian surfaces.
    Adaptive { global: Lookup, caustic: Lookup, irradiance: IrradianceCache },
    /// Progressive: fixed radii, `scale` times the starting radius of each map's field at the
    /// query point.
    Progressive { global: Lookup, caustic: Lookup, global_r: Arc<RadiusField>, caustic_r: Arc<RadiusField>, scale: f32 },
}

/// Which map an estimate reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Map {
    Global,
    Caustic,
}

impl Lookups {
    /// Bytes held beside the maps (precomputed irradiance or the radius fields).
    pub fn memory(&self) -> usize {
        match self {
            Lookups::Adaptive { irradiance, .. } => irradiance.memory(),
            Lookups::Progressive { global_r, caustic_r, .. } => global_r.memory() + caustic_r.memory(),
        }
    }

    /// The radius of `map`'s estimates at `p`: the disc an estimate covers (one-shot: the
    /// largest it may cover), which also decides whether a gather hit is too close to its
    /// gathering point.
    #[inline]
    pub fn radius(&self, map: Map, p: Vec3) -> f32 {
        match self {
            Lookups::Adaptive { global, caustic, .. } => {
                if map == Map::Global {
                    global.r_max
                } else {
                    caustic.r_max
                }
            }
            Lookups::Progressive { global_r, caustic_r, scale, .. } => {
                (if map == Map::Global { global_r } else { caustic_r }).at(p) * scale
            }
        }
    }

    /// Radiance estimate of `map` at `p` (unit normal `n` facing the viewer) from photons of
    /// depth in `min_depth..=max_depth`, `f(ωp)` the BSDF (without cosine) for a photon's
    /// incoming direction; `r` is [`Lookups::radius`] at `p`; `edge` answers where the
    /// surface ends along a tangent direction, for estimates whose disc reaches over an edge.
    #[allow(clippy::too_many_arguments)]
    pub fn radiance(
        &self,
        map: Map,
        photons: &PhotonMap,
        p: Vec3,
        n: Vec3,
        shape: u32,
        r: f32,
        min_depth: u32,
        max_depth: u32,
        edge: &EdgeProbe,
        f: impl Fn(Vec3) -> Rgb,
    ) -> Rgb {
        if photons.is_empty() || max_depth < min_depth {
            return Rgb::BLACK;
        }
        match self {
            Lookups::Adaptive { global, caustic, .. } => {
                let base = if map == Map::Global { global } else { caustic };
                let lookup = Lookup { min_depth, max_depth, shape, ..*base };
                KNN.with(|buf| photons.radiance(p, n, &lookup, &mut buf.borrow_mut(), edge, f))
            }
            Lookups::Progressive { global, caustic, .. } => {
                let base = if map == Map::Global { global } else { caustic };
                let lookup = Lookup { min_depth, max_depth, shape, ..*base };
                photons.radiance_within(p, n, r, &lookup, edge, f)
            }
        }
    }

    /// Precomputed irradiance at `p` (on shape `shape`) from both maps (one-shot), when it can
    /// honour `max_depth`; `None` otherwise (make full estimates instead).
    #[inline]
    pub fn precomputed_irradiance(&self, p: Vec3, n: Vec3, shape: u32, max_depth: u32) -> Option<Rgb> {
        match self {
            Lookups::Adaptive { global, irradiance, .. } => {
                irradiance.lookup(p, n, shape, global.r_max, global.normal_threshold, max_depth)
            }
            Lookups::Progressive { .. } => None,
        }
    }
}
