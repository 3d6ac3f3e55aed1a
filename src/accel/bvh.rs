//! An 8-wide bounding volume hierarchy built by binned SAH, with SIMD box tests.
//!
//! **Layout.** Nodes are 256 bytes, aligned to cache lines (four lines): the [`WIDTH`]
//! children's boxes as structure-of-arrays (minima and maxima per axis, four children to a SIMD group)
//! and their codes. A code is an inner node's index, a leaf (bit 31 set, its first block in bits
//! 0..27, block count − 1 in bits 27..31), or [`EMPTY`]. Leaves hold their primitives in
//! *blocks* of [`BLOCK`] (the last one padded), so that a caller can test a block's primitives
//! together with SIMD: the build's output order lists the primitives block by block, padding
//! included, and the traversal callbacks are handed block indices. Eight children rather than
//! four make a path from the root about a third shorter: on scenes of millions of triangles,
//! where each level visited waits on memory, that is what a ray costs.
//!
//! **Build.** Top-down over primitive centroids with 16 SAH bins per axis, in parallel over
//! subtrees (and over primitives for the binning of large nodes), into a binary tree, which is
//! then collapsed to [`WIDTH`] children per node by repeatedly opening the child of largest
//! surface area. The SAH counts a leaf's cost in blocks (as Embree does for its 4-triangle
//! leaves), so leaves fill their blocks: a node of at most [`BLOCK`] primitives is always a
//! leaf. Cost: O(n log n); temporaries of about 40 bytes a primitive plus the binary nodes; the
//! result holds about one node (256 bytes) per 6 leaves, and pads leaves to whole blocks (5 %
//! more entries than primitives on a large mesh, up to 3 per leaf on small scenes).
//!
//! **Traversal.** Near to far with a stack of (code, entry distance): one SIMD slab test per
//! group of four children, hit children pushed far to near (and their node or leaf block
//! prefetched), nodes behind the current closest hit skipped when popped. Cost: O(log n) nodes
//! per ray on typical scenes.

use glam::{BVec4A, Vec4};
use rayon::prelude::*;

use crate::math::{Aabb, Vec3, Vec3A};
use crate::resources::huge_vec;

/// Primitives per leaf block: a leaf holds one or more blocks, tested together.
pub const BLOCK: usize = 4;
/// Most primitives in a leaf (two blocks).
pub const MAX_LEAF: usize = 2 * BLOCK;
/// The code of an unused child slot.
pub const EMPTY: u32 = u32::MAX;
const LEAF_BIT: u32 = 1 << 31;
const COUNT_SHIFT: u32 = 27;
const FIRST_MASK: u32 = (1 << COUNT_SHIFT) - 1;
/// Most primitives a BVH can hold (leaf codes keep 27 bits of the first block, and at worst
/// every block holds one primitive).
pub const MAX_PRIMITIVES: usize = FIRST_MASK as usize;
const BINS: usize = 16;
/// Below this many primitives a subtree is built on the calling thread.
const PARALLEL_SUBTREE: usize = 32_768;
/// Above this many primitives a node's binning is spread over threads.
const PARALLEL_BINNING: usize = 262_144;
/// SAH cost of visiting a node, relative to testing one block of primitives.
const TRAVERSAL_COST: f32 = 1.0;

/// Children per node.
pub const WIDTH: usize = 8;
/// SIMD groups of four children per node.
const GROUPS: usize = WIDTH / 4;

/// A node with [`WIDTH`] children: their boxes as structure of arrays, four children to a SIMD
/// group, and their codes. Aligned to the cache line, so that it spans the fewest lines.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub struct Node {
    /// Per axis, the children's minima then maxima (`bounds[2 * axis + 1]` the maxima), so
    /// that a ray picks its near and far planes by index rather than by a select per axis.
    bounds: [[Vec4; GROUPS]; 6],
    child: [u32; WIDTH],
}

impl Node {
    const EMPTY_NODE: Node = Node {
        bounds: [
            [Vec4::INFINITY; GROUPS],
            [Vec4::NEG_INFINITY; GROUPS],
            [Vec4::INFINITY; GROUPS],
            [Vec4::NEG_INFINITY; GROUPS],
            [Vec4::INFINITY; GROUPS],
            [Vec4::NEG_INFINITY; GROUPS],
        ],
        child: [EMPTY; WIDTH],
    };

    fn set(&mut self, slot: usize, b: &Aabb, code: u32) {
        let (g, l) = (slot / 4, slot % 4);
        for axis in 0..3 {
            self.bounds[2 * axis][g][l] = b.min[axis];
            self.bounds[2 * axis + 1][g][l] = b.max[axis];
        }
        self.child[slot] = code;
    }
}

/// A leaf's block range from its code: first block and block count.
#[inline]
fn leaf_range(code: u32) -> (u32, u32) {
    let first = code & FIRST_MASK;
    let count = ((code & !LEAF_BIT) >> COUNT_SHIFT) + 1;
    (first, count)
}

/// Blocks needed for `n` primitives.
#[inline]
fn blocks(n: usize) -> usize {
    n.div_ceil(BLOCK)
}

#[inline]
fn leaf_code(first: usize, count: usize) -> u32 {
    debug_assert!((1..=MAX_LEAF / BLOCK).contains(&count) && first <= FIRST_MASK as usize);
    LEAF_BIT | (((count - 1) as u32) << COUNT_SHIFT) | first as u32
}

/// A ray prepared for box tests: origin, reciprocal direction (finite: zero components become
/// ±1e30) and the parametric interval.
#[derive(Clone, Copy, Debug)]
pub struct RayQuery {
    o: [Vec4; 3],
    inv: [Vec4; 3],
    /// Per axis, the index in [`Node::bounds`] of the near planes (the maxima when the
    /// direction is negative); the far planes are at the other index of the pair.
    near: [usize; 3],
    pub t_min: f32,
    pub t_max: f32,
}

impl RayQuery {
    /// A query for the ray `o + t·d`, `t` in `[t_min, t_max]`.
    #[inline]
    pub fn new(o: Vec3, d: Vec3, t_min: f32, t_max: f32) -> RayQuery {
        let inv = |x: f32| if x.abs() > 1e-30 { 1.0 / x } else { 1e30f32.copysign(x) };
        let (ix, iy, iz) = (inv(d.x), inv(d.y), inv(d.z));
        RayQuery {
            o: [Vec4::splat(o.x), Vec4::splat(o.y), Vec4::splat(o.z)],
            inv: [Vec4::splat(ix), Vec4::splat(iy), Vec4::splat(iz)],
            near: [(ix < 0.0) as usize, 2 + (iy < 0.0) as usize, 4 + (iz < 0.0) as usize],
            t_min,
            t_max,
        }
    }

    /// Entry distances of a node's children and the bit mask of those the ray meets within
    /// `[t_min, t_max]`. Near and far planes are chosen by the direction's signs, so an unused
    /// slot (min = +inf, max = −inf) is never met.
    #[inline(always)]
    fn test(&self, n: &Node, t_max: f32) -> ([f32; WIDTH], u32) {
        let mut near_all = [0f32; WIDTH];
        let mut mask = 0;
        for g in 0..GROUPS {
            let [nx, ny, nz] = self.near;
            let (x0, x1) = (n.bounds[nx][g], n.bounds[nx ^ 1][g]);
            let (y0, y1) = (n.bounds[ny][g], n.bounds[ny ^ 1][g]);
            let (z0, z1) = (n.bounds[nz][g], n.bounds[nz ^ 1][g]);
            let tx0 = (x0 - self.o[0]) * self.inv[0];
            let tx1 = (x1 - self.o[0]) * self.inv[0];
            let ty0 = (y0 - self.o[1]) * self.inv[1];
            let ty1 = (y1 - self.o[1]) * self.inv[1];
            let tz0 = (z0 - self.o[2]) * self.inv[2];
            let tz1 = (z1 - self.o[2]) * self.inv[2];
            let near = tx0.max(ty0).max(tz0).max(Vec4::splat(self.t_min));
            let far = tx1.min(ty1).min(tz1).min(Vec4::splat(t_max));
            // a little slack against rounding in the slab test (Ize: 1 + 2γ₃)
            let hit: BVec4A = near.cmple(far + far.abs() * (2.0 * 3.0 * f32::EPSILON));
            mask |= hit.bitmask() << (4 * g);
            near_all[4 * g..4 * g + 4].copy_from_slice(&near.to_array());
        }
        (near_all, mask)
    }
}

/// The hierarchy: nodes (the root first) or, for a tree of one leaf, just that leaf's code.
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    nodes: Vec<Node>,
    root: u32,
}

/// Traversal stack depth. The build keeps binary depth below [`MEDIAN_DEPTH`] + 27, so a path
/// is at most about 75 / log2([`WIDTH`]) nodes and the stack at most `WIDTH − 1` entries a
/// level.
const STACK: usize = 256;
/// Binary depth from which nodes are split at the median of their longest centroid axis
/// instead of by SAH: it bounds the depth for pathological inputs (exponentially spaced
/// primitives), at the cost of tree quality only there.
const MEDIAN_DEPTH: u32 = 48;

impl Bvh {
    /// Builds the hierarchy over items with the given boxes (finite and non-empty; at most
    /// [`MAX_PRIMITIVES`], the rest are dropped) and returns it with the items in the order it
    /// expects, block by block ([`BLOCK`] entries each, the unused ones `pad`): leaf codes and
    /// the traversal callbacks refer to blocks of that list.
    pub fn build<T: Copy + Send + Sync>(items: Vec<(Aabb, T)>, pad: T) -> (Bvh, Vec<T>) {
        let mut refs = items;
        refs.truncate(MAX_PRIMITIVES);
        if refs.is_empty() {
            return (Bvh { nodes: Vec::new(), root: EMPTY }, Vec::new());
        }
        let mut bin = build_binary(&mut refs, 0, 0);
        // each leaf's first block, kept in its (otherwise unused) `right`
        let mut total = 0u32;
        for n in bin.nodes.iter_mut().filter(|n| n.count > 0) {
            n.right = total;
            total += blocks(n.count as usize) as u32;
        }
        let mut order = huge_vec(total as usize * BLOCK);
        order.resize(total as usize * BLOCK, pad);
        for n in bin.nodes.iter().filter(|n| n.count > 0) {
            let (first, count, block) = (n.first as usize, n.count as usize, n.right as usize);
            for (slot, r) in order[block * BLOCK..].iter_mut().zip(&refs[first..first + count]) {
                *slot = r.1;
            }
        }
        drop(refs);
        // at most one node per inner binary node
        let inner = bin.nodes.iter().filter(|n| n.count == 0).count();
        let mut nodes = huge_vec(inner.max(1));
        let root = collapse(&bin, 0, &mut nodes);
        (Bvh { nodes, root }, order)
    }

    /// Bytes the nodes take.
    pub fn memory(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<Node>()
    }

    /// The nearest hit: `test(block, t_max)` returns the nearest hit distance among the
    /// primitives of `block` if it is below `t_max`. Returns the block and distance.
    /// `leaf_data` (indexed by block, as `test` reads it) is only prefetched: a leaf's data
    /// is asked for when the leaf is pushed, not when it is reached.
    #[inline]
    pub fn closest<D>(
        &self,
        ray: &RayQuery,
        leaf_data: &[D],
        mut test: impl FnMut(u32, f32) -> Option<f32>,
    ) -> Option<(u32, f32)> {
        let mut walk = ClosestWalk::new(self, ray);
        while self.closest_step(&mut walk, ray, leaf_data, &mut test) {}
        walk.best
    }

    /// [`Bvh::closest`] for `ray` and [`Bvh::any`] for `shadow` at once: the two traversals
    /// take turns a node at a time, so that each one's wait for memory overlaps the other's
    /// (on scenes much larger than the caches, most of what a ray costs). Results as the two
    /// calls would give them.
    #[inline]
    pub fn closest_and_any<D>(
        &self,
        ray: &RayQuery,
        shadow: &RayQuery,
        leaf_data: &[D],
        mut test: impl FnMut(u32, f32) -> Option<f32>,
        mut test_shadow: impl FnMut(u32, f32) -> bool,
    ) -> (Option<(u32, f32)>, bool) {
        let mut walk = ClosestWalk::new(self, ray);
        let mut shadow_walk = AnyWalk::new(self);
        let (mut closest_on, mut any_on) = (true, true);
        while closest_on && any_on {
            closest_on = self.closest_step(&mut walk, ray, leaf_data, &mut test);
            any_on = self.any_step(&mut shadow_walk, shadow, leaf_data, &mut test_shadow);
        }
        while closest_on {
            closest_on = self.closest_step(&mut walk, ray, leaf_data, &mut test);
        }
        while any_on {
            any_on = self.any_step(&mut shadow_walk, shadow, leaf_data, &mut test_shadow);
        }
        (walk.best, shadow_walk.hit)
    }

    /// One step of a nearest-hit traversal: the next stack entry visited. False when the
    /// traversal is over.
    #[inline(always)]
    fn closest_step<D>(
        &self,
        walk: &mut ClosestWalk,
        ray: &RayQuery,
        leaf_data: &[D],
        test: &mut impl FnMut(u32, f32) -> Option<f32>,
    ) -> bool {
        let Some((code, t_near)) = walk.stack.pop() else { return false };
        if t_near > walk.t_max {
            return true;
        }
        if code & LEAF_BIT != 0 {
            let (first, count) = leaf_range(code);
            for p in first..first + count {
                if let Some(t) = test(p, walk.t_max) {
                    if t < walk.t_max {
                        walk.t_max = t;
                        walk.best = Some((p, t));
                    }
                }
            }
            return true;
        }
        let node = &self.nodes[code as usize];
        let (near, mut mask) = ray.test(node, walk.t_max);
        // push far to near, so that the nearest child is visited first: insertion into a
        // list sorted by decreasing distance (few children are hit)
        let mut order = [(0f32, EMPTY); WIDTH];
        let mut k = 0;
        while mask != 0 {
            let slot = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            let (t, c) = (near[slot], node.child[slot]);
            let mut i = k;
            while i > 0 && order[i - 1].0 < t {
                order[i] = order[i - 1];
                i -= 1;
            }
            order[i] = (t, c);
            k += 1;
        }
        for &(t, c) in &order[..k] {
            self.prefetch(c, leaf_data);
            walk.stack.push((c, t));
        }
        true
    }

    /// Asks the memory system for what child `code` will read (an inner node, or a leaf's
    /// first entries of `leaf_data`) ahead of its visit: the nodes a ray visits depend on each
    /// other, so without this every visit waits for its data to arrive from memory.
    #[inline(always)]
    fn prefetch<D>(&self, code: u32, leaf_data: &[D]) {
        #[cfg(target_arch = "x86_64")]
        {
            let (p, bytes) = if code & LEAF_BIT == 0 {
                match self.nodes.get(code as usize) {
                    Some(n) => (n as *const Node as *const i8, std::mem::size_of::<Node>()),
                    None => return,
                }
            } else {
                let (first, count) = leaf_range(code);
                match leaf_data.get(first as usize) {
                    Some(d) => (d as *const D as *const i8, count as usize * std::mem::size_of::<D>()),
                    None => return,
                }
            };
            // SAFETY: prefetching is a hint that never faults; the addresses lie within the
            // node or the leaf's entries (the first four cache lines of them at most)
            unsafe {
                use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
                let mut at = 0;
                while at < bytes.min(256) {
                    _mm_prefetch::<_MM_HINT_T0>(p.add(at));
                    at += 64;
                }
            }
        }
    }

    /// True when `test(block, t_max)` is true for some block whose leaf the ray reaches
    /// (any-hit: stops at the first). `leaf_data` as for [`Bvh::closest`].
    #[inline]
    pub fn any<D>(&self, ray: &RayQuery, leaf_data: &[D], mut test: impl FnMut(u32, f32) -> bool) -> bool {
        let mut walk = AnyWalk::new(self);
        while self.any_step(&mut walk, ray, leaf_data, &mut test) {}
        walk.hit
    }

    /// One step of an any-hit traversal. False when it is over.
    #[inline(always)]
    fn any_step<D>(
        &self,
        walk: &mut AnyWalk,
        ray: &RayQuery,
        leaf_data: &[D],
        test: &mut impl FnMut(u32, f32) -> bool,
    ) -> bool {
        let Some(code) = walk.stack.pop() else { return false };
        if code & LEAF_BIT != 0 {
            let (first, count) = leaf_range(code);
            if (first..first + count).any(|p| test(p, ray.t_max)) {
                walk.hit = true;
                return false;
            }
            return true;
        }
        let node = &self.nodes[code as usize];
        let (_, mut mask) = ray.test(node, ray.t_max);
        while mask != 0 {
            let slot = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            let c = node.child[slot];
            self.prefetch(c, leaf_data);
            walk.stack.push(c);
        }
        true
    }
}

/// The state of a nearest-hit traversal: its stack, the interval's current end and the best
/// hit so far.
struct ClosestWalk {
    stack: Stack<(u32, f32)>,
    t_max: f32,
    best: Option<(u32, f32)>,
}

impl ClosestWalk {
    #[inline(always)]
    fn new(bvh: &Bvh, ray: &RayQuery) -> Self {
        let mut stack = Stack::new();
        if bvh.root != EMPTY {
            stack.push((bvh.root, ray.t_min));
        }
        ClosestWalk { stack, t_max: ray.t_max, best: None }
    }
}

/// The state of an any-hit traversal.
struct AnyWalk {
    stack: Stack<u32>,
    hit: bool,
}

impl AnyWalk {
    #[inline(always)]
    fn new(bvh: &Bvh) -> Self {
        let mut stack = Stack::new();
        if bvh.root != EMPTY {
            stack.push(bvh.root);
        }
        AnyWalk { stack, hit: false }
    }
}

/// The traversal stack: [`STACK`] entries, left uninitialised (a ray that needs few entries
/// does not pay for clearing them all); a push beyond the capacity is dropped.
struct Stack<T: Copy> {
    items: [std::mem::MaybeUninit<T>; STACK],
    len: usize,
}

impl<T: Copy> Stack<T> {
    #[inline(always)]
    fn new() -> Self {
        Stack { items: [const { std::mem::MaybeUninit::uninit() }; STACK], len: 0 }
    }

    #[inline(always)]
    fn push(&mut self, v: T) {
        if let Some(slot) = self.items.get_mut(self.len) {
            slot.write(v);
            self.len += 1;
        }
    }

    #[inline(always)]
    fn pop(&mut self) -> Option<T> {
        self.len = self.len.checked_sub(1)?;
        // SAFETY: every entry below `len` was written by `push`
        Some(unsafe { self.items[self.len].assume_init() })
    }
}

/// An item during the build: its box and what it stands for.
type BuildRef<T> = (Aabb, T);

/// Twice the box's centre (the factor ½ cancels out of every comparison).
#[inline(always)]
fn centroid2(b: &Aabb) -> Vec3A {
    Vec3A::from(b.min) + Vec3A::from(b.max)
}

/// A box with SIMD corners, for the build's inner loops (a union is two instructions).
#[derive(Clone, Copy, Debug)]
struct SBox {
    min: Vec3A,
    max: Vec3A,
}

impl SBox {
    const EMPTY: SBox = SBox { min: Vec3A::INFINITY, max: Vec3A::NEG_INFINITY };

    #[inline(always)]
    fn of(b: &Aabb) -> SBox {
        SBox { min: b.min.into(), max: b.max.into() }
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

/// A binary node: inner (two children) or a leaf over `refs[first..first + count]`.
#[derive(Clone, Copy)]
struct Node2 {
    bounds: SBox,
    /// Inner: index of the left child (the right one follows its subtree: `right`); leaf: first
    /// primitive.
    first: u32,
    /// Inner: index of the right child; leaf: its first block, once numbered.
    right: u32,
    /// Leaf: primitive count; inner: 0.
    count: u32,
}

/// A binary tree in depth-first order (root at 0).
struct Binary {
    nodes: Vec<Node2>,
}

/// A binary tree as the parallel build leaves it: the nodes built on one thread (indices local
/// to `nodes`), and for each node whose two subtrees were built on their own, the node and the
/// two pieces. [`Piece::flatten`] joins them with one copy of each node, where appending each
/// subtree to its parent would copy the deep nodes once per level of parallel recursion.
struct Piece {
    nodes: Vec<Node2>,
    split: Vec<(usize, Piece, Piece)>,
}

/// The child index of an inner node whose children are still in separate pieces.
const UNLINKED: u32 = u32::MAX;

impl Piece {
    fn len(&self) -> usize {
        self.nodes.len() + self.split.iter().map(|(_, l, r)| l.len() + r.len()).sum::<usize>()
    }

    /// The whole tree in one array, root at 0.
    fn flatten(self) -> Binary {
        let mut out = huge_vec(self.len());
        self.append_to(&mut out);
        Binary { nodes: out }
    }

    /// Appends the piece's nodes (root first) to `out`, child indices made global; returns the
    /// root's index.
    fn append_to(self, out: &mut Vec<Node2>) -> u32 {
        let base = out.len() as u32;
        out.extend(self.nodes.into_iter().map(|mut n| {
            if n.count == 0 && n.first != UNLINKED {
                n.first += base;
                n.right += base;
            }
            n
        }));
        for (me, l, r) in self.split {
            let left = l.append_to(out);
            let right = r.append_to(out);
            let n = &mut out[base as usize + me];
            (n.first, n.right) = (left, right);
        }
        base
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

/// Bins of the three axes in one pass: `bins[axis][b]`. `lo` and `scale` map a doubled centroid
/// to its bin.
fn bin_refs<T: Copy + Send + Sync>(refs: &[BuildRef<T>], lo: Vec3A, scale: Vec3A) -> [[Bin; BINS]; 3] {
    let fill = |chunk: &[BuildRef<T>]| {
        let mut bins = [[EMPTY_BIN; BINS]; 3];
        for r in chunk {
            let b = SBox::of(&r.0);
            let k = ((b.min + b.max - lo) * scale).min(Vec3A::splat((BINS - 1) as f32)).max(Vec3A::ZERO).as_uvec3();
            for (axis, bins) in bins.iter_mut().enumerate() {
                let bin = &mut bins[k[axis] as usize % BINS];
                bin.bounds = bin.bounds.union(b);
                bin.count += 1;
            }
        }
        bins
    };
    let merge = |mut a: [[Bin; BINS]; 3], b: [[Bin; BINS]; 3]| {
        for (xs, ys) in a.iter_mut().zip(b) {
            for (x, y) in xs.iter_mut().zip(ys) {
                x.bounds = x.bounds.union(y.bounds);
                x.count += y.count;
            }
        }
        a
    };
    if refs.len() >= PARALLEL_BINNING {
        refs.par_chunks(16_384).map(fill).reduce(|| [[EMPTY_BIN; BINS]; 3], merge)
    } else {
        fill(refs)
    }
}

/// Builds the binary tree over `refs` (reordered in place so that leaves are contiguous),
/// numbering leaf ranges from `offset`; `depth` is the depth of its root in the whole tree.
fn build_binary<T: Copy + Send + Sync>(refs: &mut [BuildRef<T>], offset: usize, depth: u32) -> Binary {
    let (bounds, centroids) = bounds_of(refs);
    build_binary_in(refs, offset, depth, bounds, centroids).flatten()
}

/// [`build_binary`] for items whose box and centroid bounds are known.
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
        Some((axis, split)) => {
            let h = partition(refs, axis, split);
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
        (out.nodes[me].first, out.nodes[me].right) = (UNLINKED, UNLINKED);
        out.split.push((me, l, r));
    } else {
        out.nodes[me].first = out.nodes.len() as u32;
        build_node(left, offset, lb, lc, depth + 1, out);
        out.nodes[me].right = out.nodes.len() as u32;
        build_node(right, offset + mid, rb, rc, depth + 1, out);
    }
}

/// The SAH-best split plane (on doubled centroids) over up to 16 centroid bins per axis (as
/// many as there are items, for small nodes), or `None` when a leaf is cheaper (and allowed)
/// or the centroids do not spread.
fn choose_split<T: Copy + Send + Sync>(refs: &[BuildRef<T>], bounds: SBox, centroids: SBox) -> Option<(usize, f32)> {
    let n = refs.len();
    let nb = n.clamp(4, BINS);
    let inv_parent = 1.0 / bounds.half_area().max(1e-30);
    let mut best: Option<(f32, usize, usize)> = None;
    let ext = centroids.extent();
    let scale = Vec3A::select(ext.cmpgt(Vec3A::ZERO), nb as f32 * (1.0 - 1e-6) / ext, Vec3A::ZERO);
    let all_bins = bin_refs(refs, centroids.min, scale);
    for (axis, bins) in all_bins.iter().enumerate() {
        if !(ext[axis] > 0.0) {
            continue;
        }
        // sweep: areas and counts to the right of each plane
        let mut right = [(0f32, 0u32); BINS];
        let mut acc = SBox::EMPTY;
        let mut cnt = 0;
        for b in (1..nb).rev() {
            acc = acc.union(bins[b].bounds);
            cnt += bins[b].count;
            right[b] = (acc.half_area() * blocks(cnt as usize) as f32, cnt);
        }
        let mut acc = SBox::EMPTY;
        let mut cnt = 0;
        for b in 0..nb - 1 {
            acc = acc.union(bins[b].bounds);
            cnt += bins[b].count;
            if cnt == 0 || right[b + 1].1 == 0 {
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
    Some((axis, centroids.min[axis] + plane as f32 / scale[axis]))
}

/// Below this many items a node is partitioned without branches on the items (they are in
/// cache there, and which side an item falls on is a coin toss the branch predictor loses).
const BRANCHLESS_PARTITION: usize = 65_536;

/// Moves the items whose doubled centroid lies below `split` on `axis` to the front, and
/// gathers each side's bounds.
fn partition<T: Copy + Send + Sync>(refs: &mut [BuildRef<T>], axis: usize, split: f32) -> Halves {
    if refs.len() < BRANCHLESS_PARTITION {
        return partition_branchless(refs, axis, split);
    }
    let (mut lb, mut lc, mut rb, mut rc) = (SBox::EMPTY, SBox::EMPTY, SBox::EMPTY, SBox::EMPTY);
    let mut i = 0;
    let mut j = refs.len();
    while i < j {
        let b = SBox::of(&refs[i].0);
        let c = b.min + b.max;
        if c[axis] < split {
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
fn partition_branchless<T: Copy + Send + Sync>(refs: &mut [BuildRef<T>], axis: usize, split: f32) -> Halves {
    let mut i = 0;
    for j in 0..refs.len() {
        let x = refs[j];
        let left = centroid2(&x.0)[axis] < split;
        refs[j] = refs[i];
        refs[i] = x;
        i += left as usize;
    }
    Halves { mid: i, left: bounds_of(&refs[..i]), right: bounds_of(&refs[i..]) }
}

/// Collapses the binary subtree at `at` into [`WIDTH`]-wide nodes appended to `nodes`; returns
/// its code.
fn collapse(bin: &Binary, at: usize, nodes: &mut Vec<Node>) -> u32 {
    let n = &bin.nodes[at];
    if n.count > 0 {
        return leaf_code(n.right as usize, blocks(n.count as usize));
    }
    // open the inner child of largest area until there are WIDTH
    let mut kids = [0usize; WIDTH];
    (kids[0], kids[1]) = (n.first as usize, n.right as usize);
    let mut k = 2;
    while k < WIDTH {
        let Some((open, _)) = kids[..k]
            .iter()
            .enumerate()
            .filter(|(_, c)| bin.nodes[**c].count == 0)
            .max_by(|a, b| bin.nodes[*a.1].bounds.half_area().total_cmp(&bin.nodes[*b.1].bounds.half_area()))
        else {
            break;
        };
        let c = kids[open];
        (kids[open], kids[k]) = (bin.nodes[c].first as usize, bin.nodes[c].right as usize);
        k += 1;
    }
    let me = nodes.len();
    nodes.push(Node::EMPTY_NODE);
    for (slot, &c) in kids[..k].iter().enumerate() {
        let code = collapse(bin, c, nodes);
        nodes[me].set(slot, &bin.nodes[c].bounds.aabb(), code);
    }
    me as u32
}
