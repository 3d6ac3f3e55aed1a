//! Precomputed irradiance at photon positions (Christensen, "Faster Photon Map Global
//! Illumination", 1999): final-gather rays then need one nearest-neighbour lookup instead of a
//! k-nearest radiance estimate, which makes final gathering several times cheaper.
//!
//! Each point stores cumulative irradiance by light-path depth (`values[l]` counts photons of
//! depth ≤ l + 1), so that lookups can still honour `max_depth`.

use rayon::prelude::*;

use super::map::boundary_photon;
use super::{KdTree, KnnResult, Lookup, PhotonMap};
use crate::math::{Rgb, Vec3};

/// Irradiance at a subset of photon positions, with their normals.
#[derive(Clone, Debug, Default)]
pub struct IrradianceCache {
    tree: KdTree,
    normals: Vec<Vec3>,
    values: Vec<Rgb>,
    levels: usize,
}

impl IrradianceCache {
    /// Computes irradiance at every `stride`-th photon of `global`, from the global and
    /// caustic maps, in `levels` cumulative depth levels (`levels = 1`: all depths).
    /// Cost: two k-nearest lookups per point, in parallel.
    /// `edge(p, n)` gives the geometric edge probe at a point (see [`PhotonMap::radiance`]).
    pub fn build<E>(
        global: &PhotonMap,
        caustic: &PhotonMap,
        stride: usize,
        levels: usize,
        global_lookup: &Lookup,
        caustic_lookup: &Lookup,
        edge: E,
    ) -> IrradianceCache
    where
        E: Fn(Vec3, Vec3, Vec3, f32) -> Option<f32> + Sync,
    {
        let levels = levels.max(1);
        let stride = stride.max(1);
        let picks: Vec<usize> = (0..global.len()).step_by(stride).collect();
        let per_point: Vec<(Vec3, Vec3, Vec<Rgb>)> = picks
            .par_iter()
            .map_init(KnnResult::new, |buf, &i| {
                let ph = &global.photons()[i];
                let (p, n) = (ph.position(), ph.normal());
                let mut acc = vec![Rgb::BLACK; levels];
                for (map, lookup) in [(global, global_lookup), (caustic, caustic_lookup)] {
                    if map.is_empty() {
                        continue;
                    }
                    let r2 = map.gather(p, n, lookup, buf);
                    if buf.is_empty() || !(r2 > 0.0) {
                        continue;
                    }
                    let probe = |d: Vec3, r: f32| edge(p, n, d, r);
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
                        let level = (q.depth() as usize - 1).min(levels - 1);
                        acc[level] += q.power() * (lookup.filter.weight(d2, r2) * norm);
                    }
                }
                for l in 1..levels {
                    let prev = acc[l - 1];
                    acc[l] += prev;
                }
                (p, n, acc)
            })
            .collect();
        let positions: Vec<Vec3> = per_point.iter().map(|(p, _, _)| *p).collect();
        let (tree, perm) = KdTree::build(&positions);
        let normals = perm.iter().map(|&i| per_point[i as usize].1).collect();
        let values = perm.iter().flat_map(|&i| per_point[i as usize].2.iter().copied()).collect();
        IrradianceCache { tree, normals, values, levels }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.normals.len()
    }

    /// True when there are no points.
    pub fn is_empty(&self) -> bool {
        self.normals.is_empty()
    }

    /// Bytes used.
    pub fn memory(&self) -> usize {
        self.tree.memory() + self.normals.len() * 12 + self.values.len() * 12
    }

    /// Irradiance at `p` (normal `n` facing the side of interest) from photons of depth at most
    /// `max_depth`: the value of the nearest point within `r_max` whose normal agrees.
    #[inline]
    pub fn lookup(&self, p: Vec3, n: Vec3, r_max: f32, normal_threshold: f32, max_depth: u32) -> Rgb {
        if max_depth == 0 {
            return Rgb::BLACK;
        }
        let level = (max_depth as usize - 1).min(self.levels - 1);
        match self.tree.nearest_filtered(p, r_max, |i| self.normals[i].dot(n) >= normal_threshold) {
            Some((i, _)) => self.values[i * self.levels + level],
            None => Rgb::BLACK,
        }
    }
}
