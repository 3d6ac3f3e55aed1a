//! Traversal of the [`Bvh`]: near-to-far nearest-hit, any-hit, and the two interleaved, a node
//! per step, with prefetching of what the pushed children will read.

use super::slab::RayQuery;
use super::{Bvh, EMPTY, LEAF_BIT, Node, WIDTH, leaf_range};
use crate::accel::set_bits;

/// Traversal stack depth. The build keeps binary depth below
/// [`MEDIAN_DEPTH`](super::build::MEDIAN_DEPTH) + 27, so a path is at most about
/// 75 / log2([`WIDTH`]) nodes and the stack at most `WIDTH − 1` entries a level.
const STACK: usize = 256;

impl Bvh {
    /// The nearest hit: `test(block, t_max)` returns the nearest hit distance among the
    /// primitives of `block` if it is below `t_max`. Returns the block and distance.
    /// `leaf_data` (indexed by block, as `test` reads it) is only prefetched: a leaf's data
    /// is asked for when the leaf is pushed, not when it is reached, and only where `prefetch`
    /// (on hierarchies that stay in the caches the hints are instructions for nothing). `AVX` picks the
    /// eight-lane node test; the caller inlines this into code compiled for the instruction set
    /// it picks (see [`crate::accel::Accel::intersect`]), so that the ray's preparation and
    /// its traversal share registers rather than meeting across a call.
    ///
    /// # Safety
    /// With `AVX`, the CPU must have AVX.
    #[inline(always)]
    pub unsafe fn closest<const AVX: bool, D>(
        &self,
        ray: &RayQuery,
        leaf_data: &[D],
        prefetch: bool,
        mut test: impl FnMut(u32, f32) -> Option<f32>,
    ) -> Option<(u32, f32)> {
        let mut walk = ClosestWalk::new(self, ray, prefetch);
        while self.closest_step::<AVX, D>(&mut walk, ray, leaf_data, &mut test) {}
        walk.best
    }

    /// [`Bvh::closest`] for `ray` and [`Bvh::any`] for `shadow` at once: the two traversals
    /// take turns a node at a time, so that each one's wait for memory overlaps the other's
    /// (on scenes much larger than the caches, most of what a ray costs). Results as the two
    /// calls would give them.
    ///
    /// # Safety
    /// With `AVX`, the CPU must have AVX.
    #[inline(always)]
    pub unsafe fn closest_and_any<const AVX: bool, D>(
        &self,
        ray: &RayQuery,
        shadow: &RayQuery,
        leaf_data: &[D],
        prefetch: bool,
        mut test: impl FnMut(u32, f32) -> Option<f32>,
        mut test_shadow: impl FnMut(u32, f32) -> bool,
    ) -> (Option<(u32, f32)>, bool) {
        let mut walk = ClosestWalk::new(self, ray, prefetch);
        let mut shadow_walk = AnyWalk::new(self, prefetch);
        let (mut closest_on, mut any_on) = (true, true);
        while closest_on && any_on {
            closest_on = self.closest_step::<AVX, D>(&mut walk, ray, leaf_data, &mut test);
            any_on = self.any_step::<AVX, D>(&mut shadow_walk, shadow, leaf_data, &mut test_shadow);
        }
        while closest_on {
            closest_on = self.closest_step::<AVX, D>(&mut walk, ray, leaf_data, &mut test);
        }
        while any_on {
            any_on = self.any_step::<AVX, D>(&mut shadow_walk, shadow, leaf_data, &mut test_shadow);
        }
        (walk.best, shadow_walk.hit)
    }

    /// One step of a nearest-hit traversal: the next stack entry visited. False when the
    /// traversal is over.
    #[inline(always)]
    fn closest_step<const AVX: bool, D>(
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
        // the next entry too, when it is an inner node in range: its test then overlaps this
        // node's wait for memory (its children go below this node's, so the order of visits
        // is kept; they are skipped when popped if this node's subtree gives a nearer hit)
        let t_max = walk.t_max;
        let second = walk.stack.pop_if(|&(c, t)| c & LEAF_BIT == 0 && t <= t_max).map(|(c, _)| c);
        let node = &self.nodes[code as usize];
        let (near, mask) = ray.test::<AVX>(node, walk.t_max);
        if let Some(c) = second {
            let other = &self.nodes[c as usize];
            let (near2, mask2) = ray.test::<AVX>(other, walk.t_max);
            self.push_sorted(walk, other, &near2, mask2, leaf_data);
        }
        self.push_sorted(walk, node, &near, mask, leaf_data);
        true
    }

    /// Pushes the children of `node` in `mask` far to near, so that the nearest is visited
    /// first: insertion into a list sorted by decreasing distance (few children are hit).
    #[inline(always)]
    fn push_sorted<D>(&self, walk: &mut ClosestWalk, node: &Node, near: &[f32; WIDTH], mask: u32, leaf_data: &[D]) {
        if mask & mask.wrapping_sub(1) == 0 {
            // one child (or none): nothing to sort
            if mask != 0 {
                let slot = mask.trailing_zeros() as usize;
                let c = node.child[slot];
                if walk.prefetch {
                    self.prefetch(c, leaf_data);
                }
                walk.stack.push((c, near[slot]));
            }
            return;
        }
        let mut order = [(0f32, EMPTY); WIDTH];
        let mut k = 0;
        for slot in set_bits(mask) {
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
            if walk.prefetch {
                self.prefetch(c, leaf_data);
            }
            walk.stack.push((c, t));
        }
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
    /// (any-hit: stops at the first). `leaf_data` and `AVX` as for [`Bvh::closest`].
    ///
    /// # Safety
    /// With `AVX`, the CPU must have AVX.
    #[inline(always)]
    pub unsafe fn any<const AVX: bool, D>(
        &self,
        ray: &RayQuery,
        leaf_data: &[D],
        prefetch: bool,
        mut test: impl FnMut(u32, f32) -> bool,
    ) -> bool {
        let mut walk = AnyWalk::new(self, prefetch);
        while self.any_step::<AVX, D>(&mut walk, ray, leaf_data, &mut test) {}
        walk.hit
    }

    /// One step of an any-hit traversal. False when it is over.
    #[inline(always)]
    fn any_step<const AVX: bool, D>(
        &self,
        walk: &mut AnyWalk,
        ray: &RayQuery,
        leaf_data: &[D],
        test: &mut impl FnMut(u32, f32) -> bool,
    ) -> bool {
        let Some(code) = walk.stack.pop() else { return false };
        if code & LEAF_BIT != 0 {
            let (first, count) = leaf_range(code);
            // a plain loop: `Iterator::any` here is compiled out of line, a call per leaf
            for p in first..first + count {
                if test(p, ray.t_max) {
                    walk.hit = true;
                    return false;
                }
            }
            return true;
        }
        // the next entry too when it is an inner node, as in the nearest-hit traversal
        let second = walk.stack.pop_if(|&c| c & LEAF_BIT == 0);
        let node = &self.nodes[code as usize];
        let (_, mask) = ray.test::<AVX>(node, ray.t_max);
        if let Some(c) = second {
            let other = &self.nodes[c as usize];
            let (_, mask2) = ray.test::<AVX>(other, ray.t_max);
            self.push_all(walk, other, mask2, leaf_data);
        }
        self.push_all(walk, node, mask, leaf_data);
        true
    }

    /// Pushes the children of `node` in `mask`, in slot order.
    #[inline(always)]
    fn push_all<D>(&self, walk: &mut AnyWalk, node: &Node, mask: u32, leaf_data: &[D]) {
        for slot in set_bits(mask) {
            let c = node.child[slot];
            if walk.prefetch {
                self.prefetch(c, leaf_data);
            }
            walk.stack.push(c);
        }
    }
}

/// The state of a nearest-hit traversal: its stack, the interval's current end and the best
/// hit so far.
struct ClosestWalk {
    stack: Stack<(u32, f32)>,
    t_max: f32,
    best: Option<(u32, f32)>,
    prefetch: bool,
}

impl ClosestWalk {
    #[inline(always)]
    fn new(bvh: &Bvh, ray: &RayQuery, prefetch: bool) -> Self {
        let mut stack = Stack::new();
        if bvh.root != EMPTY {
            stack.push((bvh.root, ray.t_min));
        }
        ClosestWalk { stack, t_max: ray.t_max, best: None, prefetch }
    }
}

/// The state of an any-hit traversal.
struct AnyWalk {
    stack: Stack<u32>,
    hit: bool,
    prefetch: bool,
}

impl AnyWalk {
    #[inline(always)]
    fn new(bvh: &Bvh, prefetch: bool) -> Self {
        let mut stack = Stack::new();
        if bvh.root != EMPTY {
            stack.push(bvh.root);
        }
        AnyWalk { stack, hit: false, prefetch }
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

    /// The top entry, taken off when `take` accepts it (left in place otherwise).
    #[inline(always)]
    fn pop_if(&mut self, take: impl FnOnce(&T) -> bool) -> Option<T> {
        let top = self.len.checked_sub(1)?;
        // SAFETY: every entry below `len` was written by `push`
        let v = unsafe { self.items[top].assume_init() };
        take(&v).then(|| {
            self.len = top;
            v
        })
    }

    #[inline(always)]
    fn pop(&mut self) -> Option<T> {
        self.len = self.len.checked_sub(1)?;
        // SAFETY: every entry below `len` was written by `push`
        Some(unsafe { self.items[self.len].assume_init() })
    }
}
