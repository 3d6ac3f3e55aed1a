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
//! **Build.** Top-down with 16 SAH bins per axis of the primitives' centroids and 16 of their
//! sizes (halvings of box area relative to the node's: a split there gives a node's largest
//! primitives, say a room's walls around a finely tessellated object, a child of their own,
//! which no plane through centroids can when they surround the small ones), in parallel over
//! subtrees (and over primitives for the binning of large nodes), into a binary tree, which is
//! then collapsed to [`WIDTH`] children per node by repeatedly opening the child of largest
//! surface area. The SAH counts a leaf's cost in blocks (as Embree does for its 4-triangle
//! leaves), so leaves fill their blocks: a node of at most [`BLOCK`] primitives is always a
//! leaf. Cost: O(n log n); temporaries of about 40 bytes a primitive plus the binary nodes; the
//! result holds about one node (256 bytes) per 6 leaves, and pads leaves to whole blocks (5 %
//! more entries than primitives on a large mesh, up to 3 per leaf on small scenes).
//!
//! **Traversal.** Near to far with a stack of (code, entry distance): one SIMD slab test per
//! node (eight lanes with AVX, two groups of four otherwise), hit children pushed far to near
//! (and their node or leaf block prefetched), nodes behind the current closest hit skipped when
//! popped. When the entry below the popped node is an inner node too, both are tested in one
//! step (the second's children pushed below the first's, so the order of visits is kept): the
//! nearest child is usually the very next node visited, its prefetch has not arrived, and the
//! second test fills that wait (about 20 % more rays per second on the 4M-triangle scene).
//! Cost: O(log n) nodes per ray on typical scenes.

use glam::Vec4;

use crate::math::Aabb;

mod binary;
mod build;
mod slab;
mod traverse;

pub use slab::RayQuery;
#[cfg(target_arch = "x86_64")]
pub use slab::has_avx;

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

/// The hierarchy: nodes (the root first) or, for a tree of one leaf, just that leaf's code.
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    nodes: Vec<Node>,
    root: u32,
}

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
        let (nodes, root, order) = build::build(refs, pad);
        (Bvh { nodes, root }, order)
    }

    /// Bytes the nodes take.
    pub fn memory(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<Node>()
    }

    /// The tree's surface-area cost, the measure its build minimises: the sum over nodes of
    /// their boxes' areas (one node test each) plus, over leaves, their boxes' areas times
    /// their blocks, relative to the root's box area (the expected tests of a ray that
    /// crosses the root's box, for uniformly distributed rays). 0 for an empty tree, a single
    /// leaf's block count for a tree of one leaf. Cost: O(nodes).
    pub fn sah_cost(&self) -> f64 {
        let area = |b: &Aabb| b.half_area() as f64;
        let child = |n: &Node, slot: usize| {
            let (g, l) = (slot / 4, slot % 4);
            let corner =
                |k: usize| crate::math::Vec3::new(n.bounds[k][g][l], n.bounds[k + 2][g][l], n.bounds[k + 4][g][l]);
            Aabb { min: corner(0), max: corner(1) }
        };
        if self.root != EMPTY && self.root & LEAF_BIT != 0 {
            return leaf_range(self.root).1 as f64;
        }
        let Some(root) = self.nodes.get(self.root as usize) else { return 0.0 };
        let root_box =
            (0..WIDTH).filter(|&s| root.child[s] != EMPTY).fold(Aabb::EMPTY, |b, s| b.union(&child(root, s)));
        let mut cost = 0.0;
        for n in &self.nodes {
            let mut node_box = Aabb::EMPTY;
            for slot in (0..WIDTH).filter(|&s| n.child[s] != EMPTY) {
                let b = child(n, slot);
                node_box = node_box.union(&b);
                if n.child[slot] & LEAF_BIT != 0 {
                    cost += area(&b) * leaf_range(n.child[slot]).1 as f64;
                }
            }
            cost += area(&node_box);
        }
        cost / area(&root_box).max(f64::MIN_POSITIVE)
    }
}
