//! Starting radii for progressive photon mapping, from the photon density (not the scene's
//! size): at every `stride`-th photon of a pilot set, the distance within which `k` photons of
//! the same surface lie (Jensen's adaptive radius), binned into a hashed grid of cells the size
//! of the median radius, each cell keeping the mean of the radii that fall in it.
//! Progressive passes then shrink these radii by a common factor, so that the estimate's bias
//! vanishes everywhere while dense regions keep smaller discs than sparse ones.
//!
//! Cost: a k-nearest query per point to build (in parallel); one hash lookup per query.

use std::collections::HashMap;

use rayon::prelude::*;

use super::{KnnResult, Lookup, PhotonMap};
use crate::math::Vec3;

/// Radii by position.
#[derive(Clone, Debug, Default)]
pub struct RadiusField {
    cells: HashMap<(i32, i32, i32), f32>,
    inv_cell: f32,
    /// The median radius: where no point fell (regions the first pass's photons did not reach,
    /// where an estimate finds little whatever its radius).
    median: f32,
    /// The largest radius kept.
    max: f32,
}

/// Radii are kept below this many times the median, so that a sparse spot beside a dense one
/// (a caustic's edge) cannot hand the dense one a disc holding thousands of photons.
const MAX_OVER_MEDIAN: f32 = 4.0;

impl RadiusField {
    /// The field of `map` (a pilot set): at every `stride`-th photon, the radius holding
    /// `lookup.k` accepted photons (capped at `lookup.r_max` when that is finite), kept below
    /// [`MAX_OVER_MEDIAN`] times the median. An empty map gives an empty field whose every
    /// lookup is `default`.
    pub fn build(map: &PhotonMap, stride: usize, lookup: &Lookup, default: f32) -> RadiusField {
        let picks: Vec<usize> = (0..map.len()).step_by(stride.max(1)).collect();
        let per_point: Vec<(Vec3, f32)> = picks
            .par_iter()
            .map_init(KnnResult::new, |buf, &i| {
                let ph = &map.photons()[i];
                let (p, n) = (ph.position(), ph.normal());
                let r2 = map.gather(p, n, &Lookup { shape: ph.shape(), ..*lookup }, buf);
                (p, r2.max(0.0).sqrt())
            })
            .filter(|(_, r)| r.is_finite() && *r > 0.0)
            .collect();
        if per_point.is_empty() {
            return RadiusField { median: default, max: default, ..Default::default() };
        }
        let mut sorted: Vec<f32> = per_point.iter().map(|(_, r)| *r).collect();
        let mid = sorted.len() / 2;
        let median = *sorted.select_nth_unstable_by(mid, f32::total_cmp).1;
        let cap = MAX_OVER_MEDIAN * median;
        let inv_cell = 1.0 / median;
        let mut sums: HashMap<(i32, i32, i32), (f32, u32)> = HashMap::with_capacity(per_point.len());
        for &(p, r) in &per_point {
            let e = sums.entry(cell_of(p, inv_cell)).or_insert((0.0, 0));
            e.0 += r.min(cap);
            e.1 += 1;
        }
        let cells: HashMap<(i32, i32, i32), f32> = sums.into_iter().map(|(k, (s, n))| (k, s / n as f32)).collect();
        let max = cells.values().copied().fold(0.0f32, f32::max);
        RadiusField { cells, inv_cell, median, max }
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.cells.len()
    }

    /// True when the field has no cells (every lookup is the median).
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    /// The radius at `p`: its cell's, else the median.
    #[inline]
    pub fn at(&self, p: Vec3) -> f32 {
        if self.cells.is_empty() {
            return self.median;
        }
        self.cells.get(&cell_of(p, self.inv_cell)).copied().unwrap_or(self.median)
    }

    /// The largest radius.
    pub fn max(&self) -> f32 {
        self.max.max(self.median)
    }

    /// The median radius.
    pub fn median(&self) -> f32 {
        self.median
    }

    /// Bytes used (about, for the hash table's entries).
    pub fn memory(&self) -> usize {
        self.cells.capacity() * 20
    }
}

#[inline]
fn cell_of(p: Vec3, inv_cell: f32) -> (i32, i32, i32) {
    let c = p * inv_cell;
    let q = |x: f32| x.floor().clamp(i32::MIN as f32, i32::MAX as f32) as i32;
    (q(c.x), q(c.y), q(c.z))
}
