//! A hashed uniform grid for the fixed-radius searches of vertex merging: cells of twice the
//! radius, so that the ball around a query point touches at most the 2 × 2 × 2 cells nearest
//! to it; cells are hashed into as many buckets as there are points and the points sorted by
//! bucket (one counting sort), their positions copied in that order so that a query reads
//! each bucket's positions contiguously. Building costs O(n) time and 16 bytes a point plus 4
//! a bucket; a query reads at most 8 buckets and tests every point in them. On an iteration's
//! hundreds of thousands of vertices those reads miss the caches, so a query runs in stages
//! that a caller interleaves with other work: buckets (their offsets asked for), then the
//! offsets read and the points asked for, then the tests.

use crate::math::{Vec3, floor_f32, floor_to_i32};

/// Points bucketed by their grid cell.
pub struct HashGrid {
    inv_cell: f32,
    radius2: f32,
    origin: Vec3,
    /// `buckets + 1` offsets into `order`.
    starts: Vec<u32>,
    /// Point indices sorted by bucket, in increasing index within a bucket.
    order: Vec<u32>,
    /// The points' positions in the order of `order`.
    positions: Vec<Vec3>,
}

impl HashGrid {
    /// Buckets `points` for searches of radius `radius` (> 0). Cost: O(n).
    pub fn new(points: impl Iterator<Item = Vec3> + Clone, radius: f32) -> HashGrid {
        let mut origin = Vec3::splat(f32::INFINITY);
        let mut n = 0usize;
        for p in points.clone() {
            origin = origin.min(p);
            n += 1;
        }
        let buckets = n.max(1).next_power_of_two();
        let mut grid = HashGrid {
            inv_cell: 1.0 / (2.0 * radius),
            radius2: radius * radius,
            origin: if n == 0 { Vec3::ZERO } else { origin },
            starts: vec![0; buckets + 1],
            order: vec![0; n],
            positions: vec![Vec3::ZERO; n],
        };
        let keys: Vec<u32> = points.clone().map(|p| grid.bucket_of(grid.cell(p))).collect();
        for &k in &keys {
            grid.starts[k as usize + 1] += 1;
        }
        for b in 0..buckets {
            grid.starts[b + 1] += grid.starts[b];
        }
        let mut fill = grid.starts.clone();
        for ((i, &k), p) in keys.iter().enumerate().zip(points) {
            let slot = fill[k as usize] as usize;
            grid.order[slot] = i as u32;
            grid.positions[slot] = p;
            fill[k as usize] += 1;
        }
        grid
    }

    #[inline]
    fn cell(&self, p: Vec3) -> [i32; 3] {
        let c = (p - self.origin) * self.inv_cell;
        [floor_to_i32(c.x), floor_to_i32(c.y), floor_to_i32(c.z)]
    }

    #[inline]
    fn bucket_of(&self, c: [i32; 3]) -> u32 {
        let h = (c[0] as u32).wrapping_mul(73_856_093)
            ^ (c[1] as u32).wrapping_mul(19_349_663)
            ^ (c[2] as u32).wrapping_mul(83_492_791);
        h & (self.starts.len() as u32 - 2)
    }

    /// The points' indices in the grid's order: the point in slot `k` is `order()[k]` (for
    /// data a caller keeps in that order, next to the positions).
    pub fn order(&self) -> &[u32] {
        &self.order
    }

    /// The buckets of the 2 × 2 × 2 cells nearest to `q`, with the line of `starts` each one
    /// reads asked for ahead of its use: the first stage of a search, which a caller can start
    /// before other work and finish later ([`HashGrid::prefetch_points`],
    /// [`HashGrid::for_each_in`]), so that the search's loads from memory, which on a large
    /// iteration miss every cache, overlap that work. `None` for an empty grid or a point that
    /// is not finite. Cost: O(1).
    #[inline]
    pub fn query(&self, q: Vec3) -> Option<NearQuery<'_>> {
        if self.order.is_empty() || !q.is_finite() {
            return None;
        }
        let c = (q - self.origin) * self.inv_cell;
        let base = [floor_f32(c.x), floor_f32(c.y), floor_f32(c.z)];
        let step = |f: f32, b: f32| if f - b < 0.5 { -1 } else { 1 };
        let s = [step(c.x, base[0]), step(c.y, base[1]), step(c.z, base[2])];
        let b = [base[0] as i32, base[1] as i32, base[2] as i32];
        let mut buckets = [0u32; 8];
        for (k, bucket) in buckets.iter_mut().enumerate() {
            let cell = [
                b[0] + if k & 1 != 0 { s[0] } else { 0 },
                b[1] + if k & 2 != 0 { s[1] } else { 0 },
                b[2] + if k & 4 != 0 { s[2] } else { 0 },
            ];
            *bucket = self.bucket_of(cell);
            crate::resources::prefetch(self.starts.get(*bucket as usize));
        }
        Some(NearQuery { q, buckets, grid: std::marker::PhantomData })
    }

    /// The second stage of a search: reads the buckets' ranges and asks for the first line of
    /// each one's positions, and calls `also(slot)` with each range's first slot (for data a
    /// caller keeps in the grid's order). Cost: O(1).
    #[inline]
    pub fn prefetch_points(&self, nq: &NearQuery<'_>, mut also: impl FnMut(usize)) {
        for &b in &nq.buckets {
            let (a, e) = (self.starts[b as usize] as usize, self.starts[b as usize + 1] as usize);
            if a < e {
                crate::resources::prefetch(self.positions.get(a));
                also(a);
            }
        }
    }

    /// Calls `visit(slot, i)` for every point `i` within the radius of the query's point
    /// (`slot` its place in [`HashGrid::order`]), in a fixed order. Buckets shared by several
    /// of the 8 cells are visited once. Cost: O(points in ≤ 8 buckets).
    #[inline]
    pub fn for_each_in(&self, nq: &NearQuery<'_>, mut visit: impl FnMut(usize, u32)) {
        let (q, buckets) = (nq.q, &nq.buckets);
        // the ranges first, so that the eight loads from memory are independent and overlap
        let ranges = buckets.map(|b| (self.starts[b as usize] as usize, self.starts[b as usize + 1] as usize));
        for k in 0..8 {
            if buckets[..k].contains(&buckets[k]) {
                continue;
            }
            let (a, e) = ranges[k];
            for (j, (&i, &p)) in self.order[a..e].iter().zip(&self.positions[a..e]).enumerate() {
                if (p - q).length_squared() <= self.radius2 {
                    visit(a + j, i);
                }
            }
        }
    }

    /// [`HashGrid::query`] and [`HashGrid::for_each_in`] at once.
    #[cfg(test)]
    pub fn for_each_near(&self, q: Vec3, visit: impl FnMut(usize, u32)) {
        if let Some(nq) = self.query(q) {
            self.for_each_in(&nq, visit);
        }
    }
}

/// A search of a [`HashGrid`] under way: its point and the buckets of its 8 cells, borrowed
/// from the grid that made it (bucket numbers mean nothing in another).
#[derive(Clone, Copy, Debug)]
pub struct NearQuery<'a> {
    q: Vec3,
    buckets: [u32; 8],
    grid: std::marker::PhantomData<&'a HashGrid>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::Pcg32;

    /// Every point within the radius is found exactly once, and no other: against brute force
    /// over random points and queries, at radii from tiny (all cells distinct) to larger than
    /// the cloud (everything in a few cells).
    #[test]
    fn finds_exactly_the_points_in_the_ball() {
        let mut rng = Pcg32::new(7, 1);
        let pts: Vec<Vec3> =
            (0..3000).map(|_| Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32() * 0.2) * 3.0).collect();
        for &r in &[0.01f32, 0.07, 0.3, 5.0] {
            let grid = HashGrid::new(pts.iter().copied(), r);
            for _ in 0..200 {
                let q = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 3.2 - Vec3::splat(0.1);
                let mut found = Vec::new();
                grid.for_each_near(q, |slot, i| {
                    assert_eq!(grid.order()[slot], i);
                    found.push(i)
                });
                let mut sorted = found.clone();
                sorted.sort_unstable();
                sorted.dedup();
                assert_eq!(sorted.len(), found.len(), "a point was visited twice");
                let brute: Vec<u32> =
                    (0..pts.len() as u32).filter(|&i| (pts[i as usize] - q).length_squared() <= r * r).collect();
                assert_eq!(sorted, brute, "radius {r}");
            }
        }
    }

    #[test]
    fn empty_grid_finds_nothing() {
        let grid = HashGrid::new(std::iter::empty(), 0.1);
        grid.for_each_near(Vec3::ZERO, |_, _| panic!("visited"));
    }
}
