//! Starting radii for progressive photon mapping, from the photon density (not the scene's
//! size): at every `stride`-th photon of a pilot set, the distance within which `k` photons of
//! the same surface lie (Jensen's adaptive radius), binned into a hashed grid of cells the size
//! of the median radius. Each cell keeps the radius that holds `k` photons at the *mean density*
//! of its points, `1/√mean(1/r²)`: where a cell straddles a dense and a sparse region (a
//! caustic's edge) the dense points set it, so a dense query never gets a disc sized for the
//! sparse side (a mean of the radii would give it thousands of photons), and no cap relative to
//! the scene's other radii is needed. A query in a cell that holds no point takes the median:
//! in regions where the pilot's points lie further apart than the median radius, only the
//! points' own cells keep their large radii (climbing to coarser cells for the others lowers the
//! error per sample on cbox-glass-mirror by a tenth but costs a third more time, in queries
//! whose large discs visit the photons of the surfaces around).
//! Progressive passes then shrink these radii by a common factor, so that the estimate's bias
//! vanishes everywhere while dense regions keep smaller discs than sparse ones.
//!
//! Cost: a k-nearest query per point to build (in parallel); one hash lookup per query.

use std::collections::HashMap;

use rayon::prelude::*;

use super::{KnnResult, Lookup, PhotonMap};
use crate::math::{Vec3, floor_to_i32};

/// Radii by position.
#[derive(Clone, Debug, Default)]
pub struct RadiusField {
    cells: HashMap<(i32, i32, i32), f32>,
    inv_cell: f32,
    /// The median radius: where no point fell (regions the first pass's photons did not reach
    /// or reached sparsely).
    median: f32,
    /// The largest radius kept.
    max: f32,
}

impl RadiusField {
    /// The field of `map` (a pilot set): at every `stride`-th photon, the radius holding
    /// `lookup.k` accepted photons (capped at `lookup.r_max` when that is finite), and per cell
    /// the radius of its points' mean density. An empty map gives an empty field whose every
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
        let inv_cell = 1.0 / median;
        // Σ 1/r² per cell (densities up to the constant k/π), in f64: a dense point's 1/r² may
        // be many orders above a sparse one's
        let mut sums: HashMap<(i32, i32, i32), (f64, u32)> = HashMap::with_capacity(per_point.len());
        for &(p, r) in &per_point {
            let e = sums.entry(cell_of(p, inv_cell)).or_insert((0.0, 0));
            e.0 += 1.0 / (r as f64 * r as f64);
            e.1 += 1;
        }
        let cells: HashMap<(i32, i32, i32), f32> =
            sums.into_iter().map(|(k, (s, n))| (k, (n as f64 / s).sqrt() as f32)).collect();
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

    /// Appends the field exactly (16 bytes a cell, in cell order so that equal fields give
    /// equal bytes), for sending a render's preparation to other machines.
    pub(crate) fn encode(&self, b: &mut Vec<u8>) {
        use crate::wire::{put_u32, put_u64};
        for v in [self.inv_cell, self.median, self.max] {
            put_u32(b, v.to_bits());
        }
        let mut cells: Vec<_> = self.cells.iter().collect();
        cells.sort_unstable_by_key(|(k, _)| **k);
        put_u64(b, cells.len() as u64);
        for (&(x, y, z), r) in cells {
            for v in [x as u32, y as u32, z as u32, r.to_bits()] {
                put_u32(b, v);
            }
        }
    }

    /// Reads a field [`RadiusField::encode`] wrote.
    pub(crate) fn decode(r: &mut crate::wire::Reader) -> Result<RadiusField, String> {
        let (inv_cell, median, max) = (f32::from_bits(r.u32()?), f32::from_bits(r.u32()?), f32::from_bits(r.u32()?));
        let n = r.u64()? as usize;
        if n > r.left() / 16 {
            return Err("radius field cut short".into());
        }
        let mut cells = HashMap::with_capacity(n);
        for _ in 0..n {
            let (x, y, z, v) = (r.u32()? as i32, r.u32()? as i32, r.u32()? as i32, f32::from_bits(r.u32()?));
            if !(v.is_finite() && v > 0.0) {
                return Err("radius field damaged (a radius)".into());
            }
            cells.insert((x, y, z), v);
        }
        if !(median.is_finite() && median > 0.0 && max.is_finite() && inv_cell.is_finite() && inv_cell >= 0.0) {
            return Err("radius field damaged".into());
        }
        Ok(RadiusField { cells, inv_cell, median, max })
    }
}

#[inline]
fn cell_of(p: Vec3, inv_cell: f32) -> (i32, i32, i32) {
    let c = p * inv_cell;
    (floor_to_i32(c.x), floor_to_i32(c.y), floor_to_i32(c.z))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Rgb;
    use crate::photon::{KernelFilter, Photon};

    /// Photons on the plane z = 0: a dense region (x < 0) beside one a hundred times sparser.
    fn two_densities() -> PhotonMap {
        let mut rng = crate::sampler::Pcg32::new(11, 3);
        let mut photons = Vec::new();
        for _ in 0..200_000 {
            let (x, y) = (-rng.next_f32(), rng.next_f32());
            photons.push(Photon::new(Vec3::new(x, y, 0.0), Rgb::WHITE, Vec3::Z, Vec3::Z, 2, 0));
        }
        for _ in 0..2_000 {
            let (x, y) = (rng.next_f32(), rng.next_f32());
            photons.push(Photon::new(Vec3::new(x, y, 0.0), Rgb::WHITE, Vec3::Z, Vec3::Z, 2, 0));
        }
        PhotonMap::new(photons)
    }

    /// Within the dense region the radius holds `k` photons of its density, and a query on the
    /// dense side of the border gets a disc for the dense side (never one sized for the sparse
    /// side, which would hold 100 times `k` there); the sparse region's own points keep their
    /// large radii.
    #[test]
    fn radii_follow_the_local_density_and_dense_points_set_mixed_cells() {
        let map = two_densities();
        let lookup = Lookup {
            k: 32,
            r_max: f32::INFINITY,
            filter: KernelFilter::None,
            normal_threshold: 0.9,
            min_depth: 1,
            max_depth: u32::MAX,
            shape: u32::MAX,
        };
        let field = RadiusField::build(&map, 1, &lookup, 1.0);
        let held = |r: f32, density: f32| std::f32::consts::PI * r * r * density;
        // densities 200 000 and 2 000 per unit area
        let dense = held(field.at(Vec3::new(-0.5, 0.5, 0.0)), 200_000.0);
        assert!((dense / 32.0 - 1.0).abs() < 0.3, "the dense region's disc holds {dense}");
        let sparse_point = map.photons().iter().map(|p| p.position()).find(|p| p.x > 0.3).unwrap();
        let sparse = held(field.at(sparse_point), 2_000.0);
        assert!((sparse / 32.0 - 1.0).abs() < 0.3, "a sparse point's disc holds {sparse}");
        // just inside the dense side of the border, in cells the sparse side shares
        for y in [0.1f32, 0.3, 0.5, 0.7, 0.9] {
            let n = held(field.at(Vec3::new(-0.001, y, 0.0)), 200_000.0);
            assert!(n < 4.0 * 32.0, "a disc at the border holds {n} photons of the dense side");
        }
    }
}
