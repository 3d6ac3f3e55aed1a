//! The binned-SAH build of the binary tree that [`Bvh::build`](super::Bvh::build) collapses
//! into wide nodes: SIMD boxes, bins of centroid position and of size, parallel binning and
//! subtrees, two partition schemes.

use rayon::prelude::*;

use super::binary::{At, Node2, Piece, UNLINKED};
use super::{BLOCK, MAX_LEAF, Node, WIDTH, blocks, leaf_code};
use crate::math::{Aabb, Vec3A};
use crate::resources::huge_vec;

/// SAH bins per axis.
const BINS: usize = 16;
/// Below this many primitives a subtree is built on the calling thread.
const PARALLEL_SUBTREE: usize = 32_768;
/// Above this many primitives a node's binning is spread over threads.
const PARALLEL_BINNING: usize = 262_144;
/// SAH cost of visiting a node, relative to testing one block of primitives.
const TRAVERSAL_COST: f32 = 1.0;
/// Binary depth from which nodes are split at the median of their longest centroid axis
/// instead of by SAH: it bounds the depth for pathological inputs (exponentially spaced
/// primitives), at the cost of tree quality only there.
pub(super) const MEDIAN_DEPTH: u32 = 48;

/// The wide nodes (root code returned beside them) and the items in block order, `pad` in the
/// unused entries, for items with the given boxes (not empty).
pub(super) fn build<T: Copy + Send + Sync>(mut refs: Vec<BuildRef<T>>, pad: T) -> (Vec<Node>, u32, Vec<T>) {
    let mut tree = build_binary(&mut refs);
    // the leaves' blocks, numbered in tree order: each block's first item and item count
    let mut block_items = Vec::with_capacity(refs.len().div_ceil(BLOCK));
    tree.number_leaves(&mut block_items);
    // the items block by block, each block's items then its padding, written in parallel
    let mut order = huge_vec(block_items.len() * BLOCK);
    order.par_extend((0..block_items.len() * BLOCK).into_par_iter().map(|i| {
        let (first, count) = block_items[i / BLOCK];
        let lane = (i % BLOCK) as u32;
        if lane < count { refs[(first + lane) as usize].1 } else { pad }
    }));
    drop((block_items, refs));
    // at most one node per inner binary node
    let mut nodes = huge_vec(tree.inner_count().max(1));
    let root = collapse(At { piece: &tree, node: 0 }, &mut nodes);
    (nodes, root, order)
}

/// An item during the build: its box and what it stands for.
type BuildRef<T> = (Aabb, T);

/// Twice the box's centre ([`SBox::centroid2`]).
#[inline(always)]
fn centroid2(b: &Aabb) -> Vec3A {
    SBox::of(b).centroid2()
}

/// A box with SIMD corners, for the build's inner loops (a union is two instructions).
#[derive(Clone, Copy, Debug)]
pub(super) struct SBox {
    min: Vec3A,
    max: Vec3A,
}

impl SBox {
    const EMPTY: SBox = SBox { min: Vec3A::INFINITY, max: Vec3A::NEG_INFINITY };

    #[inline(always)]
    fn of(b: &Aabb) -> SBox {
        SBox { min: b.min.into(), max: b.max.into() }
    }

    /// Twice the centre (the factor ½ cancels out of every comparison).
    #[inline(always)]
    fn centroid2(&self) -> Vec3A {
        self.min + self.max
    }

    #[inline(always)]
    fn union(self, o: SBox) -> SBox {
        SBox { min: self.min.min(o.min), max: self.max.max(o.max) }
    }

    #[inline(always)]
    fn grow(&mut self, p: Vec3A) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    /// Extent along each axis (zero for the empty box).
    #[inline(always)]
    fn extent(&self) -> Vec3A {
        if self.min.cmpgt(self.max).any() { Vec3A::ZERO } else { self.max - self.min }
    }

    /// Half the surface area (0 for the empty box), as [`Aabb::half_area`].
    #[inline(always)]
    fn half_area(&self) -> f32 {
        let e = self.extent();
        e.x * e.y + e.y * e.z + e.z * e.x
    }

    fn aabb(&self) -> Aabb {
        Aabb { min: self.min.into(), max: self.max.into() }
    }
}

#[derive(Clone, Copy)]
struct Bin {
    bounds: SBox,
    count: u32,
}

const EMPTY_BIN: Bin = Bin { bounds: SBox::EMPTY, count: 0 };

/// The bounds of the boxes and of their (doubled) centroids.
fn bounds_of<T: Copy + Send + Sync>(refs: &[BuildRef<T>]) -> (SBox, SBox) {
    let fold = |(b, c): (SBox, SBox), r: &BuildRef<T>| {
        let mut c = c;
        c.grow(centroid2(&r.0));
        (b.union(SBox::of(&r.0)), c)
    };
    let merge = |a: (SBox, SBox), b: (SBox, SBox)| (a.0.union(b.0), a.1.union(b.1));
    if refs.len() >= PARALLEL_BINNING {
        refs.par_chunks(16_384)
            .map(|c| c.iter().fold((SBox::EMPTY, SBox::EMPTY), fold))
            .reduce(|| (SBox::EMPTY, SBox::EMPTY), merge)
    } else {
        refs.iter().fold((SBox::EMPTY, SBox::EMPTY), fold)
    }
}

/// The float exponent of a half area: size classes count halvings of it.
#[inline(always)]
fn exponent(half_area: f32) -> i32 {
    (half_area.to_bits() >> 23) as i32
}

/// The size class of box `b` in a node whose half area has [`exponent`] `node`: 0 for a box
/// about as large as the node, one more for each halving of its half area, at most `BINS − 1`
/// (the class of an empty-area box).
#[inline(always)]
fn size_class(b: &SBox, node: i32) -> u32 {
    (node - exponent(b.half_area())).clamp(0, BINS as i32 - 1) as u32
}

/// The axes binned: three of centroid position, then one of size ([`SIZE_AXIS`]).
const AXES: usize = 4;
/// The bin axis of size classes: splitting there puts a node's largest items on one side.
const SIZE_AXIS: usize = 3;

/// Bins of the four axes in one pass: `bins[axis][b]`. `lo` and `scale` map a doubled centroid
/// to its bin; `node` is the [`exponent`] of the node's half area, for the size classes.
fn bin_refs<T: Copy + Send + Sync>(refs: &[BuildRef<T>], lo: Vec3A, scale: Vec3A, node: i32) -> [[Bin; BINS]; AXES] {
    let fill = |chunk: &[BuildRef<T>]| {
        let mut bins = [[EMPTY_BIN; BINS]; AXES];
        for r in chunk {
            let b = SBox::of(&r.0);
            let k = ((b.centroid2() - lo) * scale).min(Vec3A::splat((BINS - 1) as f32)).max(Vec3A::ZERO).as_uvec3();
            let k = [k.x, k.y, k.z, size_class(&b, node)];
            for (axis, bins) in bins.iter_mut().enumerate() {
                let bin = &mut bins[k[axis] as usize % BINS];
                bin.bounds = bin.bounds.union(b);
                bin.count += 1;
            }
        }
        bins
    };
    let merge = |mut a: [[Bin; BINS]; AXES], b: [[Bin; BINS]; AXES]| {
        for (xs, ys) in a.iter_mut().zip(b) {
            for (x, y) in xs.iter_mut().zip(ys) {
                x.bounds = x.bounds.union(y.bounds);
                x.count += y.count;
            }
        }
        a
    };
    if refs.len() >= PARALLEL_BINNING {
        refs.par_chunks(16_384).map(fill).reduce(|| [[EMPTY_BIN; BINS]; AXES], merge)
    } else {
        fill(refs)
    }
}

/// Builds the binary tree over `refs` (reordered in place so that leaves are contiguous).
fn build_binary<T: Copy + Send + Sync>(refs: &mut [BuildRef<T>]) -> Piece {
    let (bounds, centroids) = bounds_of(refs);
    build_binary_in(refs, 0, 0, bounds, centroids)
}

/// The subtree over `refs`, whose box and centroid bounds are known, as a [`Piece`]: leaf
/// ranges numbered from `offset`, its root at `depth` in the whole tree.
fn build_binary_in<T: Copy + Send + Sync>(
    refs: &mut [BuildRef<T>],
    offset: usize,
    depth: u32,
    bounds: SBox,
    centroids: SBox,
) -> Piece {
    let mut out =
        Piece { nodes: Vec::with_capacity((2 * refs.len() / 3 + 1).min(PARALLEL_SUBTREE)), split: Vec::new() };
    build_node(refs, offset, bounds, centroids, depth, &mut out);
    out
}

/// Appends the subtree over `refs` to `out`, its root at the index `out.nodes.len()` had on
/// entry.
fn build_node<T: Copy + Send + Sync>(
    refs: &mut [BuildRef<T>],
    offset: usize,
    bounds: SBox,
    centroids: SBox,
    depth: u32,
    out: &mut Piece,
) {
    let n = refs.len();
    let me = out.nodes.len();
    out.nodes.push(Node2 { bounds, first: offset as u32, right: 0, count: n as u32 });
    if n <= BLOCK {
        return;
    }
    let sah = if depth < MEDIAN_DEPTH { choose_split(refs, bounds, centroids) } else { None };
    let halves = match sah {
        Some(split) => {
            let h = match split {
                Split::Plane { axis, at } => partition(refs, |b| b.centroid2()[axis] < at),
                Split::Size { below, node } => partition(refs, |b| size_class(b, node) < below),
            };
            if h.mid == 0 || h.mid == n { median_split(refs, centroids) } else { h }
        }
        // a leaf is cheaper
        None if n <= MAX_LEAF && depth < MEDIAN_DEPTH => return,
        None => median_split(refs, centroids),
    };
    split_children(refs, offset, halves, me, depth, out);
}

/// A node's items split in two: `refs[..mid]` and `refs[mid..]`, with each side's box and
/// (doubled) centroid bounds.
struct Halves {
    mid: usize,
    left: (SBox, SBox),
    right: (SBox, SBox),
}

/// Splits at the median of the longest centroid axis (any order when the centroids coincide).
fn median_split<T: Copy + Send + Sync>(refs: &mut [BuildRef<T>], centroids: SBox) -> Halves {
    let mid = refs.len() / 2;
    let axis = centroids.aabb().longest_axis();
    refs.select_nth_unstable_by(mid, |a, b| centroid2(&a.0)[axis].total_cmp(&centroid2(&b.0)[axis]));
    Halves { mid, left: bounds_of(&refs[..mid]), right: bounds_of(&refs[mid..]) }
}

/// Builds the two children of node `me` over `refs[..mid]` and `refs[mid..]`, the large ones in
/// parallel.
fn split_children<T: Copy + Send + Sync>(
    refs: &mut [BuildRef<T>],
    offset: usize,
    halves: Halves,
    me: usize,
    depth: u32,
    out: &mut Piece,
) {
    let Halves { mid, left: (lb, lc), right: (rb, rc) } = halves;
    let (left, right) = refs.split_at_mut(mid);
    out.nodes[me].count = 0;
    if left.len() + right.len() >= PARALLEL_SUBTREE {
        let (l, r) = rayon::join(
            || build_binary_in(left, offset, depth + 1, lb, lc),
            || build_binary_in(right, offset + mid, depth + 1, rb, rc),
        );
        (out.nodes[me].first, out.nodes[me].right) = (UNLINKED, out.split.len() as u32);
        out.split.push((l, r));
    } else {
        out.nodes[me].first = out.nodes.len() as u32;
        build_node(left, offset, lb, lc, depth + 1, out);
        out.nodes[me].right = out.nodes.len() as u32;
        build_node(right, offset + mid, rb, rc, depth + 1, out);
    }
}

/// Where a node's items are split in two.
#[derive(Clone, Copy, Debug)]
enum Split {
    /// Doubled centroids below `at` on `axis` go left.
    Plane { axis: usize, at: f32 },
    /// Items of [`size_class`] below `below` in a node of half-area [`exponent`] `node` (its
    /// largest items) go left.
    Size { below: u32, node: i32 },
}

/// The SAH-best split over up to 16 centroid bins per axis (as many as there are items, for
/// small nodes) and over the items' size classes, or `None` when a leaf is cheaper (and
/// allowed) or the items neither spread nor differ in size. The size classes let the SAH put a
/// node's few large items (a room's walls around a finely tessellated object) in a child of
/// their own, which no plane through centroids can do when the large items surround the
/// small ones; it is chosen only where its cost is lower than every plane's.
fn choose_split<T: Copy + Send + Sync>(refs: &[BuildRef<T>], bounds: SBox, centroids: SBox) -> Option<Split> {
    let n = refs.len();
    let nb = n.clamp(4, BINS);
    let inv_parent = 1.0 / bounds.half_area().max(1e-30);
    let node = exponent(bounds.half_area());
    let mut best: Option<(f32, usize, usize)> = None;
    let ext = centroids.extent();
    let scale = Vec3A::select(ext.cmpgt(Vec3A::ZERO), nb as f32 * (1.0 - 1e-6) / ext, Vec3A::ZERO);
    let all_bins = bin_refs(refs, centroids.min, scale, node);
    for (axis, bins) in all_bins.iter().enumerate() {
        let nb = if axis == SIZE_AXIS { BINS } else { nb };
        if axis != SIZE_AXIS && !(ext[axis] > 0.0) {
            continue;
        }
        // sweep: areas and counts to the right of each plane (an empty bin changes neither)
        let mut right = [(0f32, 0u32); BINS];
        let (mut acc, mut cnt, mut cost) = (SBox::EMPTY, 0, 0.0);
        for b in (1..nb).rev() {
            if bins[b].count > 0 {
                acc = acc.union(bins[b].bounds);
                cnt += bins[b].count;
                cost = acc.half_area() * blocks(cnt as usize) as f32;
            }
            right[b] = (cost, cnt);
        }
        let mut acc = SBox::EMPTY;
        let mut cnt = 0;
        for b in 0..nb - 1 {
            // the plane after an empty bin costs what the plane before it did
            if bins[b].count == 0 {
                continue;
            }
            acc = acc.union(bins[b].bounds);
            cnt += bins[b].count;
            if right[b + 1].1 == 0 {
                continue;
            }
            let cost = acc.half_area() * blocks(cnt as usize) as f32 + right[b + 1].0;
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, axis, b + 1));
            }
        }
    }
    let (cost, axis, plane) = best?;
    if n <= MAX_LEAF && TRAVERSAL_COST + cost * inv_parent >= blocks(n) as f32 {
        return None;
    }
    Some(if axis == SIZE_AXIS {
        Split::Size { below: plane as u32, node }
    } else {
        Split::Plane { axis, at: centroids.min[axis] + plane as f32 / scale[axis] }
    })
}

/// Below this many items a node is partitioned without branches on the items (they are in
/// cache there, and which side an item falls on is a coin toss the branch predictor loses).
const BRANCHLESS_PARTITION: usize = 65_536;

/// Moves the items whose box satisfies `left` to the front, and gathers each side's bounds.
#[inline(always)]
fn partition<T: Copy + Send + Sync>(refs: &mut [BuildRef<T>], left: impl Fn(&SBox) -> bool) -> Halves {
    if refs.len() < BRANCHLESS_PARTITION {
        return partition_branchless(refs, left);
    }
    let (mut lb, mut lc, mut rb, mut rc) = (SBox::EMPTY, SBox::EMPTY, SBox::EMPTY, SBox::EMPTY);
    let mut i = 0;
    let mut j = refs.len();
    while i < j {
        let b = SBox::of(&refs[i].0);
        let c = b.centroid2();
        if left(&b) {
            lb = lb.union(b);
            lc.grow(c);
            i += 1;
        } else {
            rb = rb.union(b);
            rc.grow(c);
            j -= 1;
            refs.swap(i, j);
        }
    }
    Halves { mid: i, left: (lb, lc), right: (rb, rc) }
}

/// [`partition`] by Lomuto's scheme with an unconditional swap (`refs[..i]` below the split,
/// `refs[i..j]` above it), then each side's bounds in a second pass over the cached items.
fn partition_branchless<T: Copy + Send + Sync>(refs: &mut [BuildRef<T>], left: impl Fn(&SBox) -> bool) -> Halves {
    let mut i = 0;
    for j in 0..refs.len() {
        let x = refs[j];
        let left = left(&SBox::of(&x.0));
        refs[j] = refs[i];
        refs[i] = x;
        i += left as usize;
    }
    Halves { mid: i, left: bounds_of(&refs[..i]), right: bounds_of(&refs[i..]) }
}

/// Collapses the binary subtree at `at` into [`WIDTH`]-wide nodes appended to `nodes`; returns
/// its code.
fn collapse(at: At, nodes: &mut Vec<Node>) -> u32 {
    let n = at.get();
    if n.count > 0 {
        return leaf_code(n.right as usize, blocks(n.count as usize));
    }
    // open the inner child of largest area until there are WIDTH
    let mut kids = [at; WIDTH];
    [kids[0], kids[1]] = at.children();
    let mut k = 2;
    while k < WIDTH {
        let Some((open, _)) = kids[..k]
            .iter()
            .enumerate()
            .filter(|(_, c)| c.get().count == 0)
            .max_by(|a, b| a.1.get().bounds.half_area().total_cmp(&b.1.get().bounds.half_area()))
        else {
            break;
        };
        [kids[open], kids[k]] = kids[open].children();
        k += 1;
    }
    let me = nodes.len();
    nodes.push(Node::EMPTY_NODE);
    for (slot, c) in kids[..k].iter().enumerate() {
        let code = collapse(*c, nodes);
        nodes[me].set(slot, &c.get().bounds.aabb(), code);
    }
    me as u32
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;

    /// Items in the subtree at `at`: (those below `large`, the others), and the fewest items
    /// of any subtree holding all `all` of the first kind.
    fn census(at: At, refs: &[BuildRef<u32>], large: u32, all: usize, best: &mut usize) -> (usize, usize) {
        let n = at.get();
        let (l, s) = if n.count > 0 {
            let items = &refs[n.first as usize..(n.first + n.count) as usize];
            let l = items.iter().filter(|r| r.1 < large).count();
            (l, items.len() - l)
        } else {
            let [l, r] = at.children();
            let a = census(l, refs, large, all, best);
            let b = census(r, refs, large, all, best);
            (a.0 + b.0, a.1 + b.1)
        };
        if l == all {
            *best = (*best).min(l + s);
        }
        (l, s)
    }

    /// Two clusters of four unit boxes far apart: a root with two leaves of a block each, whose
    /// cost is the root's test plus each leaf's area relative to the root's (1 + 2 · 3/300);
    /// one leaf alone costs its block count.
    #[test]
    fn sah_cost_counts_node_tests_and_leaf_blocks_by_area() {
        let cube = |o: f32| Aabb { min: Vec3::splat(o), max: Vec3::splat(o + 1.0) };
        let items: Vec<(Aabb, u32)> = (0..8).map(|i| (cube(if i < 4 { 0.0 } else { 9.0 }), i)).collect();
        let (bvh, _) = super::super::Bvh::build(items, u32::MAX);
        assert!((bvh.sah_cost() - 1.02).abs() < 1e-6, "{}", bvh.sah_cost());
        let (one, _) = super::super::Bvh::build(vec![(cube(0.0), 0u32)], u32::MAX);
        assert_eq!(one.sah_cost(), 1.0);
        assert_eq!(super::super::Bvh::default().sah_cost(), 0.0);
    }

    /// Small boxes filling the middle of a room whose six walls are large flat boxes around
    /// them. The walls' centroids lie on every side of the small items, so no centroid plane
    /// separates the two; a tree of plane splits alone carries wall boxes down into the small
    /// items' subtrees, each node on the way as large as the room. The size classes let the SAH
    /// give the walls a subtree of their own. (Enough items that subtrees are built as pieces
    /// of their own, in parallel.)
    #[test]
    fn large_items_around_small_ones_get_a_subtree_of_their_own() {
        let mut refs: Vec<BuildRef<u32>> = Vec::new();
        for axis in 0..3 {
            for side in [-1.0f32, 1.0] {
                for half in 0..2 {
                    let (mut min, mut max) = (Vec3::splat(-1.0), Vec3::splat(1.0));
                    (min[axis], max[axis]) = (side, side);
                    let other = (axis + 1) % 3;
                    if half == 0 {
                        max[other] = 0.0
                    } else {
                        min[other] = 0.0
                    }
                    refs.push((Aabb { min, max }, refs.len() as u32));
                }
            }
        }
        let walls = refs.len();
        let mut rng = crate::sampler::Pcg32::new(1, 2);
        for _ in 0..40_000 {
            let c = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 1.2 - 0.6;
            refs.push((Aabb { min: c - 0.005, max: c + 0.005 }, refs.len() as u32));
        }
        let tree = build_binary(&mut refs);
        let mut fewest = usize::MAX;
        census(At { piece: &tree, node: 0 }, &refs, walls as u32, walls, &mut fewest);
        assert_eq!(fewest, walls, "the smallest subtree holding every wall holds {} small items too", fewest - walls);
    }
}
