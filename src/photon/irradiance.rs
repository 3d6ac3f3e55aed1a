//! Precomputed irradiance at photon positions (Christensen, "Faster Photon Map Global
//! Illumination", 1999): final-gather rays then need one nearest-neighbour lookup instead of a
//! k-nearest radiance estimate, which makes final gathering several times cheaper.
//!
//! Each point stores cumulative irradiance by light-path depth counted down from the deepest
//! photon a lookup may use (`top`): `values[k]` counts photons of depth ≤ `top − k`, for the
//! first [`MAX_LEVELS`] values of `k`. Gather hits near the camera (the common case) need caps
//! just below `top`; a lookup whose cap falls below the kept levels gets `None`, and the caller
//! makes a full estimate instead. So `max_depth` is honoured exactly at any depth, with memory
//! bounded by `MAX_LEVELS`.

use rayon::prelude::*;

use super::map::boundary_photon;
use super::{KdTree, KnnResult, Lookup, PhotonMap};
use crate::math::{Rgb, Vec3};

/// Most depth levels kept per point.
pub const MAX_LEVELS: usize = 8;

/// Irradiance at a subset of photon positions, with their normals.
#[derive(Clone, Debug, Default)]
pub struct IrradianceCache {
    tree: KdTree,
    normals: Vec<Vec3>,
    shapes: Vec<u32>,
    values: Vec<Rgb>,
    levels: usize,
    /// The deepest depth counted (`u32::MAX`: unlimited, then one level of all photons).
    top: u32,
}

impl IrradianceCache {
    /// Computes irradiance at every `stride`-th photon of `global`, from the global and
    /// caustic maps, counting photons of depth at most `top` (`u32::MAX`: all) in up to
    /// [`MAX_LEVELS`] cumulative levels below it. Cost: two k-nearest lookups per point, in
    /// parallel. `edge(p, n, shape, direction, r)` gives the geometric edge probe at a point
    /// of surface `shape` (see [`PhotonMap::radiance`]). `progress(done, total)` hears of the points computed.
    #[allow(clippy::too_many_arguments)]
    pub fn build<E>(
        global: &PhotonMap,
        caustic: &PhotonMap,
        stride: usize,
        top: u32,
        global_lookup: &Lookup,
        caustic_lookup: &Lookup,
        edge: E,
        progress: &(dyn Fn(u64, u64) + Sync),
    ) -> IrradianceCache
    where
        E: Fn(Vec3, Vec3, u32, Vec3, f32) -> Option<f32> + Sync,
    {
        let levels = if top == u32::MAX { 1 } else { (top as usize).clamp(1, MAX_LEVELS) };
        let stride = stride.max(1);
        let picks: Vec<usize> = (0..global.len()).step_by(stride).collect();
        let total = picks.len() as u64;
        let done = std::sync::atomic::AtomicU64::new(0);
        progress(0, total);
        let per_point: Vec<(Vec3, Vec3, u32, Vec<Rgb>)> = picks
            .par_iter()
            .map_init(KnnResult::new, |buf, &i| {
                let ph = &global.photons()[i];
                let (p, n) = (ph.position(), ph.normal());
                let mut acc = vec![Rgb::BLACK; levels];
                for (map, lookup) in [(global, global_lookup), (caustic, caustic_lookup)] {
                    if map.is_empty() {
                        continue;
                    }
                    let lookup = &Lookup { shape: ph.shape(), ..*lookup };
                    let r2 = map.gather(p, n, lookup, buf);
                    if buf.is_empty() || !(r2 > 0.0) {
                        continue;
                    }
                    let probe = |d: Vec3, r: f32| edge(p, n, ph.shape(), d, r);
                    let area = map.estimate_area(p, n, lookup, buf, r2, &probe);
                    if !(area > 0.0) {
                        continue;
                    }
                    let norm = 1.0 / area;
                    let skip = boundary_photon(buf, lookup.k);
                    for (pos, (j, d2)) in buf.iter().enumerate() {
                        if Some(pos) == skip {
                            continue;
                        }
                        let q = &map.photons()[j];
                        let d = q.depth();
                        if d > top {
                            continue;
                        }
                        // the photon counts in every level k with d ≤ top − k
                        let deepest = if top == u32::MAX { 0 } else { ((top - d) as usize).min(levels - 1) };
                        acc[deepest] += q.power() * (lookup.filter.weight(d2, r2) * norm);
                    }
                }
                // acc[k] holds photons whose last level is k: sum from the shallowest down
                for l in (0..levels - 1).rev() {
                    let next = acc[l + 1];
                    acc[l] += next;
                }
                let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                if d % 1024 == 0 || d == total {
                    progress(d, total);
                }
                (p, n, ph.shape(), acc)
            })
            .collect();
        let positions: Vec<Vec3> = per_point.iter().map(|(p, ..)| *p).collect();
        let (tree, perm) = KdTree::build(&positions);
        let normals = perm.iter().map(|&i| per_point[i as usize].1).collect();
        let shapes = perm.iter().map(|&i| per_point[i as usize].2).collect();
        let values = perm.iter().flat_map(|&i| per_point[i as usize].3.iter().copied()).collect();
        IrradianceCache { tree, normals, shapes, values, levels, top }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.normals.len()
    }

    /// Appends the cache exactly (about 40 bytes a point and 12 a level).
    pub(crate) fn encode(&self, b: &mut Vec<u8>) {
        use crate::wire::put_u32;
        self.tree.encode(b);
        put_u32(b, self.levels as u32);
        put_u32(b, self.top);
        for n in &self.normals {
            for v in [n.x, n.y, n.z] {
                put_u32(b, v.to_bits());
            }
        }
        for s in &self.shapes {
            put_u32(b, *s);
        }
        for c in &self.values {
            for v in [c.r, c.g, c.b] {
                put_u32(b, v.to_bits());
            }
        }
    }

    /// Reads a cache [`IrradianceCache::encode`] wrote.
    pub(crate) fn decode(r: &mut crate::wire::Reader) -> Result<IrradianceCache, String> {
        let tree = KdTree::decode(r)?;
        let (levels, top) = (r.u32()? as usize, r.u32()?);
        let n = tree.len();
        if !(1..=MAX_LEVELS).contains(&levels) || n.saturating_mul(16 + 12 * levels) > r.left() {
            return Err("irradiance cache damaged or cut short".into());
        }
        let mut f = || r.u32().map(f32::from_bits);
        let normals = (0..n).map(|_| Ok(Vec3::new(f()?, f()?, f()?))).collect::<Result<_, String>>()?;
        let shapes = (0..n).map(|_| r.u32()).collect::<Result<_, String>>()?;
        let mut f = || r.u32().map(f32::from_bits);
        let values: Vec<Rgb> =
            (0..n * levels).map(|_| Ok(Rgb::new(f()?, f()?, f()?))).collect::<Result<_, String>>()?;
        if values.iter().any(|v| !v.is_finite()) {
            return Err("irradiance cache damaged (a value)".into());
        }
        Ok(IrradianceCache { tree, normals, shapes, values, levels, top })
    }

    /// True when there are no points.
    pub fn is_empty(&self) -> bool {
        self.normals.is_empty()
    }

    /// Bytes used.
    pub fn memory(&self) -> usize {
        self.tree.memory() + self.normals.len() * 16 + self.values.len() * 12
    }

    /// Irradiance at `p` (normal `n` facing the side of interest, on shape `shape`) from
    /// photons of depth at most `max_depth`: the value of the nearest point within `r_max` whose
    /// normal agrees (for a point of the same shape: faces the same side). `None` when
    /// `max_depth` is below the levels kept (make a full estimate then).
    #[inline]
    pub fn lookup(
        &self,
        p: Vec3,
        n: Vec3,
        shape: u32,
        r_max: f32,
        normal_threshold: f32,
        max_depth: u32,
    ) -> Option<Rgb> {
        if max_depth == 0 {
            return Some(Rgb::BLACK);
        }
        let level = if max_depth >= self.top { 0 } else { (self.top - max_depth) as usize };
        if level >= self.levels {
            return None;
        }
        let agrees = |i: usize| {
            let c = self.normals[i].dot(n);
            if self.shapes[i] == shape { c > super::record::NORMAL_TOLERANCE } else { c >= normal_threshold }
        };
        Some(match self.tree.nearest_filtered(p, r_max, agrees) {
            Some((i, _)) => self.values[i * self.levels + level],
            None => Rgb::BLACK,
        })
    }
}
