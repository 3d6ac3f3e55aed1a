//! A balanced kd-tree for k-nearest and fixed-radius queries, in an implicit array layout.
//!
//! Layout: the points are permuted into *leaf order* and stored structure-of-arrays
//! (`xs`, `ys`, `zs`), so that a leaf is a short contiguous run scanned with vectorisable
//! distance computations. Above the leaves is a complete binary tree over `L = 2^d` leaves in
//! heap order (node `i` has children `2i+1`, `2i+2`; no pointers), each node holding its split
//! plane. Leaf `j` holds points `[j·n/L, (j+1)·n/L)`, between [`LEAF_SIZE`]`/2` and
//! [`LEAF_SIZE`] of them. Each split is the median along the box's longest axis, found by
//! selection, so the tree is balanced by construction.
//!
//! Costs: build O(n log n) (parallel for large inputs); memory 12 bytes per point plus
//! 8 bytes per leaf; a k-nearest query visits O(log n + k) nodes on well-spread data. Queries
//! never allocate: results go into a caller-owned [`KnnResult`].

use rayon::join;

use crate::math::{Aabb, Vec3};

/// Most points in a leaf.
pub const LEAF_SIZE: usize = 12;

#[derive(Clone, Copy, Debug, Default)]
struct Split {
    value: f32,
    axis: u32,
}

/// The tree. Point `i` (in leaf order) is `(xs[i], ys[i], zs[i])`.
#[derive(Clone, Debug, Default)]
pub struct KdTree {
    xs: Vec<f32>,
    ys: Vec<f32>,
    zs: Vec<f32>,
    splits: Vec<Split>,
    leaves: usize,
}

/// The k nearest points found by [`KdTree::knn`]: a max-heap on distance once full.
#[derive(Clone, Debug, Default)]
pub struct KnnResult {
    d2: Vec<f32>,
    idx: Vec<u32>,
    k: usize,
    /// Squared search radius at the end of the query: the k-th distance when `k` points were
    /// found, else the maximum radius given.
    pub radius2: f32,
}

impl KnnResult {
    /// A reusable result buffer.
    pub fn new() -> KnnResult {
        KnnResult::default()
    }

    fn reset(&mut self, k: usize, r2: f32) {
        self.d2.clear();
        self.idx.clear();
        self.k = k;
        self.radius2 = r2;
    }

    /// Number of points found.
    pub fn len(&self) -> usize {
        self.idx.len()
    }

    /// True when nothing was found.
    pub fn is_empty(&self) -> bool {
        self.idx.is_empty()
    }

    /// Found points as (index in leaf order, squared distance), in no particular order.
    pub fn iter(&self) -> impl Iterator<Item = (usize, f32)> + '_ {
        self.idx.iter().zip(&self.d2).map(|(&i, &d)| (i as usize, d))
    }

    #[inline]
    fn insert(&mut self, i: u32, d2: f32) {
        let n = self.idx.len();
        if n < self.k {
            self.idx.push(i);
            self.d2.push(d2);
            if n + 1 == self.k {
                // full: heapify, and from now on the radius is the largest distance kept
                for j in (0..self.k / 2).rev() {
                    self.sift_down(j);
                }
                self.radius2 = self.d2[0];
            }
        } else {
            self.d2[0] = d2;
            self.idx[0] = i;
            self.sift_down(0);
            self.radius2 = self.d2[0];
        }
    }

    #[inline]
    fn sift_down(&mut self, mut j: usize) {
        let n = self.idx.len();
        loop {
            let l = 2 * j + 1;
            if l >= n {
                return;
            }
            let r = l + 1;
            let c = if r < n && self.d2[r] > self.d2[l] { r } else { l };
            if self.d2[c] <= self.d2[j] {
                return;
            }
            self.d2.swap(c, j);
            self.idx.swap(c, j);
            j = c;
        }
    }
}

/// A raw pointer shared by the parallel build; each task writes disjoint split slots.
#[derive(Clone, Copy)]
struct SplitsPtr(*mut Split);
unsafe impl Send for SplitsPtr {}
unsafe impl Sync for SplitsPtr {}

impl KdTree {
    /// Builds the tree. Returns it and the permutation from leaf order to input order
    /// (`perm[i]` is the input index of tree point `i`), to reorder payloads. Non-finite points
    /// are accepted but can never be found.
    pub fn build(points: &[Vec3]) -> (KdTree, Vec<u32>) {
        let n = points.len();
        if n == 0 {
            return (KdTree::default(), Vec::new());
        }
        let leaves = n.div_ceil(LEAF_SIZE).next_power_of_two();
        // finite points first: the split comparisons then need no NaN handling, and the
        // non-finite ones end up in the last leaves, beyond every finite split value
        let mut items: Vec<(Vec3, u32)> =
            points.iter().enumerate().filter(|(_, p)| p.is_finite()).map(|(i, p)| (*p, i as u32)).collect();
        items.extend(
            points
                .iter()
                .enumerate()
                .filter(|(_, p)| !p.is_finite())
                .map(|(i, _)| (Vec3::splat(f32::INFINITY), i as u32)),
        );
        let mut splits = vec![Split::default(); leaves - 1];
        let ptr = SplitsPtr(splits.as_mut_ptr());
        build_node(&mut items, 0, 0, leaves, n, leaves, ptr);
        let perm: Vec<u32> = items.iter().map(|&(_, i)| i).collect();
        let tree = KdTree {
            xs: items.iter().map(|(p, _)| p.x).collect(),
            ys: items.iter().map(|(p, _)| p.y).collect(),
            zs: items.iter().map(|(p, _)| p.z).collect(),
            splits,
            leaves,
        };
        (tree, perm)
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.xs.len()
    }

    /// Appends the tree exactly (12 bytes a point, 8 a split).
    pub(crate) fn encode(&self, b: &mut Vec<u8>) {
        use crate::wire::{put_u32, put_u64};
        put_u64(b, self.xs.len() as u64);
        for v in self.xs.iter().chain(&self.ys).chain(&self.zs) {
            put_u32(b, v.to_bits());
        }
        for s in &self.splits {
            put_u32(b, s.value.to_bits());
            put_u32(b, s.axis);
        }
    }

    /// Reads a tree [`KdTree::encode`] wrote, checking that its shape is the one
    /// [`KdTree::build`] gives for its point count (so queries stay within its arrays).
    pub(crate) fn decode(r: &mut crate::wire::Reader) -> Result<KdTree, String> {
        let n = r.u64()? as usize;
        if n > r.left() / 12 {
            return Err("kd-tree cut short".into());
        }
        let mut coord = || -> Result<Vec<f32>, String> { (0..n).map(|_| Ok(f32::from_bits(r.u32()?))).collect() };
        let (xs, ys, zs) = (coord()?, coord()?, coord()?);
        let leaves = if n == 0 { 0 } else { n.div_ceil(LEAF_SIZE).next_power_of_two() };
        let mut splits = Vec::with_capacity(leaves.saturating_sub(1));
        for _ in 0..leaves.saturating_sub(1) {
            let (value, axis) = (f32::from_bits(r.u32()?), r.u32()?);
            if axis > 2 {
                return Err("kd-tree damaged (a split axis)".into());
            }
            splits.push(Split { value, axis });
        }
        Ok(KdTree { xs, ys, zs, splits, leaves })
    }

    /// True when the tree holds no point.
    pub fn is_empty(&self) -> bool {
        self.xs.is_empty()
    }

    /// Point `i` in leaf order.
    #[inline]
    pub fn point(&self, i: usize) -> Vec3 {
        Vec3::new(self.xs[i], self.ys[i], self.zs[i])
    }

    /// Bounds of all points.
    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for i in 0..self.len() {
            b.grow(self.point(i));
        }
        b
    }

    /// Bytes used.
    pub fn memory(&self) -> usize {
        self.xs.len() * 12 + self.splits.len() * std::mem::size_of::<Split>()
    }

    #[inline]
    fn leaf_range(&self, leaf: usize) -> (usize, usize) {
        let n = self.len() as u64;
        let l = self.leaves as u64;
        (((leaf as u64 * n) / l) as usize, (((leaf as u64 + 1) * n) / l) as usize)
    }

    /// Visits leaves that may hold points within the visitor's radius of `q`, near to far.
    #[inline]
    fn traverse<V: LeafVisitor>(&self, q: Vec3, v: &mut V) {
        if self.is_empty() {
            return;
        }
        let qa = [q.x, q.y, q.z];
        let mut stack: [(u32, f32); 64] = [(0, 0.0); 64];
        let mut top = 1usize;
        let internal = self.leaves - 1;
        while top > 0 {
            top -= 1;
            let (mut node, d2) = stack[top];
            if d2 > v.radius2() {
                continue;
            }
            while (node as usize) < internal {
                let s = self.splits[node as usize];
                let diff = qa[s.axis as usize] - s.value;
                let (near, far) = if diff < 0.0 { (2 * node + 1, 2 * node + 2) } else { (2 * node + 2, 2 * node + 1) };
                let fd2 = diff * diff;
                // the stack cannot overflow: the tree is at most 63 levels deep
                if fd2 <= v.radius2() {
                    stack[top] = (far, fd2);
                    top += 1;
                }
                node = near;
            }
            let (a, b) = self.leaf_range(node as usize - internal);
            let mut d = [0.0f32; LEAF_SIZE];
            let n = self.leaf_distances(q, a, b, &mut d);
            v.visit(a, &d[..n]);
        }
    }

    /// Squared distances from `q` to points `a..b`, into `out[..b-a]`.
    #[inline]
    fn leaf_distances(&self, q: Vec3, a: usize, b: usize, out: &mut [f32; LEAF_SIZE]) -> usize {
        let n = (b - a).min(LEAF_SIZE);
        let (xs, ys, zs) = (&self.xs[a..a + n], &self.ys[a..a + n], &self.zs[a..a + n]);
        for j in 0..n {
            let dx = xs[j] - q.x;
            let dy = ys[j] - q.y;
            let dz = zs[j] - q.z;
            out[j] = dx * dx + dy * dy + dz * dz;
        }
        n
    }

    /// The `k` nearest points within `r_max` of `q` that satisfy `accept` (called only for
    /// points inside the current radius). Results go into `out`.
    #[inline]
    pub fn knn_filtered(&self, q: Vec3, k: usize, r_max: f32, out: &mut KnnResult, accept: impl FnMut(usize) -> bool) {
        out.reset(k, r_max * r_max);
        if k == 0 {
            return;
        }
        self.traverse(q, &mut KnnVisitor { out, accept });
    }

    /// The `k` nearest points within `r_max` of `q`.
    #[inline]
    pub fn knn(&self, q: Vec3, k: usize, r_max: f32, out: &mut KnnResult) {
        self.knn_filtered(q, k, r_max, out, |_| true);
    }

    /// Calls `f(index, d²)` for every point within `r` of `q`.
    #[inline]
    pub fn within(&self, q: Vec3, r: f32, f: impl FnMut(usize, f32)) {
        self.traverse(q, &mut WithinVisitor { r2: r * r, f });
    }

    /// Calls `f(index, t, d²)` for every point within `r` of the segment `o + t·d`,
    /// `t ∈ [t0, t1]` (`d` unit), whose closest point on the line lies in the segment: `t` is
    /// that closest point's parameter, `d²` the squared distance to it (the beam query of
    /// Jarosz et al.'s beam radiance estimate). Cost: the nodes whose `r`-widened half-spaces
    /// the segment crosses, and a distance test per point in the leaves reached.
    pub fn along_segment(&self, o: Vec3, d: Vec3, t0: f32, t1: f32, r: f32, mut f: impl FnMut(usize, f32, f32)) {
        if self.is_empty() || !(t1 >= t0) || !(r > 0.0) {
            return;
        }
        let (oa, da) = ([o.x, o.y, o.z], [d.x, d.y, d.z]);
        let r2 = r * r;
        let internal = self.leaves - 1;
        let mut stack: [(u32, f32, f32); 64] = [(0, 0.0, 0.0); 64];
        stack[0] = (0, t0, t1.min(f32::MAX));
        let mut top = 1usize;
        while top > 0 {
            top -= 1;
            let (node, lo, hi) = stack[top];
            if (node as usize) < internal {
                let s = self.splits[node as usize];
                let a = s.axis as usize;
                // left points have coordinates ≤ the split, right ones ≥ it: a point within r
                // of the segment needs the segment within r of its side of the plane
                let left = clip_half_space(oa[a], da[a], lo, hi, s.value + r, true);
                let right = clip_half_space(oa[a], da[a], lo, hi, s.value - r, false);
                for (child, range) in [(2 * node + 1, left), (2 * node + 2, right)] {
                    if let Some((l, h)) = range {
                        // the stack cannot overflow: at most one entry per level is pending
                        stack[top] = (child, l, h);
                        top += 1;
                    }
                }
                continue;
            }
            let (a, b) = self.leaf_range(node as usize - internal);
            for j in a..b {
                let p = Vec3::new(self.xs[j], self.ys[j], self.zs[j]);
                let v = p - o;
                let t = v.dot(d);
                if !(t >= t0 && t <= t1) {
                    continue;
                }
                let d2 = (v - d * t).length_squared();
                if d2 <= r2 {
                    f(j, t, d2);
                }
            }
        }
    }

    /// The nearest point within `r_max` of `q` that satisfies `accept`.
    #[inline]
    pub fn nearest_filtered(&self, q: Vec3, r_max: f32, accept: impl FnMut(usize) -> bool) -> Option<(usize, f32)> {
        let mut v = NearestVisitor { r2: r_max * r_max, best: None, accept };
        self.traverse(q, &mut v);
        v.best
    }
}

/// The part of `[lo, hi]` where `o + t·d` is at most (`below`) or at least `plane`.
#[inline]
fn clip_half_space(o: f32, d: f32, lo: f32, hi: f32, plane: f32, below: bool) -> Option<(f32, f32)> {
    let inside = |x: f32| if below { x <= plane } else { x >= plane };
    if d == 0.0 {
        return inside(o).then_some((lo, hi));
    }
    let t = (plane - o) / d;
    // moving towards increasing coordinates, `below` holds before the crossing
    let (l, h) = if (d > 0.0) == below { (lo, hi.min(t)) } else { (lo.max(t), hi) };
    (l <= h).then_some((l, h))
}

/// What a traversal does at a leaf, and how far it still looks.
trait LeafVisitor {
    /// Current squared search radius.
    fn radius2(&self) -> f32;
    /// Handles the points starting at `first` whose squared distances are `d2`.
    fn visit(&mut self, first: usize, d2: &[f32]);
}

struct KnnVisitor<'a, F> {
    out: &'a mut KnnResult,
    accept: F,
}

impl<F: FnMut(usize) -> bool> LeafVisitor for KnnVisitor<'_, F> {
    #[inline]
    fn radius2(&self) -> f32 {
        self.out.radius2
    }
    #[inline]
    fn visit(&mut self, first: usize, d2: &[f32]) {
        for (j, &dj) in d2.iter().enumerate() {
            if dj <= self.out.radius2 && (self.accept)(first + j) {
                self.out.insert((first + j) as u32, dj);
            }
        }
    }
}

struct WithinVisitor<F> {
    r2: f32,
    f: F,
}

impl<F: FnMut(usize, f32)> LeafVisitor for WithinVisitor<F> {
    #[inline]
    fn radius2(&self) -> f32 {
        self.r2
    }
    #[inline]
    fn visit(&mut self, first: usize, d2: &[f32]) {
        for (j, &dj) in d2.iter().enumerate() {
            if dj <= self.r2 {
                (self.f)(first + j, dj);
            }
        }
    }
}

struct NearestVisitor<F> {
    r2: f32,
    best: Option<(usize, f32)>,
    accept: F,
}

impl<F: FnMut(usize) -> bool> LeafVisitor for NearestVisitor<F> {
    #[inline]
    fn radius2(&self) -> f32 {
        self.r2
    }
    #[inline]
    fn visit(&mut self, first: usize, d2: &[f32]) {
        for (j, &dj) in d2.iter().enumerate() {
            if dj <= self.r2 && (self.accept)(first + j) {
                self.r2 = dj;
                self.best = Some((first + j, dj));
            }
        }
    }
}

/// Builds the subtree `node` over leaves `[la, lb)`, whose points are `items`.
fn build_node(
    items: &mut [(Vec3, u32)],
    node: usize,
    la: usize,
    lb: usize,
    n: usize,
    leaves: usize,
    splits: SplitsPtr,
) {
    if lb - la <= 1 {
        return;
    }
    let start = |leaf: usize| ((leaf as u64 * n as u64) / leaves as u64) as usize;
    let mid = (la + lb) / 2;
    let m = start(mid) - start(la);
    let axis = split_axis(items);
    if m < items.len() {
        select_on_axis(items, m, axis);
    }
    let value = if m < items.len() { items[m].0[axis] } else { f32::INFINITY };
    // SAFETY: node indices of disjoint subtrees never coincide, so each slot is written once.
    unsafe { *splits.0.add(node) = Split { value, axis: axis as u32 } };
    let (left, right) = items.split_at_mut(m);
    if items_len_large(left.len() + right.len()) {
        join(
            || build_node(left, 2 * node + 1, la, mid, n, leaves, splits),
            || build_node(right, 2 * node + 2, mid, lb, n, leaves, splits),
        );
    } else {
        build_node(left, 2 * node + 1, la, mid, n, leaves, splits);
        build_node(right, 2 * node + 2, mid, lb, n, leaves, splits);
    }
}

/// Moves the item of rank `m` along `axis` to position `m`, smaller ones before it. One
/// comparator per axis, so that each reads its coordinate directly (a third faster than
/// indexing by a runtime axis). Coordinates are never NaN here (see [`KdTree::build`]).
fn select_on_axis(items: &mut [(Vec3, u32)], m: usize, axis: usize) {
    use std::cmp::Ordering::Equal;
    match axis {
        0 => items.select_nth_unstable_by(m, |a, b| a.0.x.partial_cmp(&b.0.x).unwrap_or(Equal)),
        1 => items.select_nth_unstable_by(m, |a, b| a.0.y.partial_cmp(&b.0.y).unwrap_or(Equal)),
        _ => items.select_nth_unstable_by(m, |a, b| a.0.z.partial_cmp(&b.0.z).unwrap_or(Equal)),
    };
}

/// The axis of largest extent of the (finite) points: exact for small nodes, from a strided
/// sample of 256 points for large ones (the choice needs extents, not exact bounds).
fn split_axis(items: &[(Vec3, u32)]) -> usize {
    const SAMPLE: usize = 256;
    let step = (items.len() / SAMPLE).max(1);
    let mut b = Aabb::EMPTY;
    for (p, _) in items.iter().step_by(step) {
        if p.x.is_finite() {
            b.grow(*p);
        }
    }
    if b.is_empty() { 0 } else { b.longest_axis() }
}

#[inline]
fn items_len_large(n: usize) -> bool {
    n > 32_768
}

#[cfg(test)]
mod tests;
