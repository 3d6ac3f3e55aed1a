//! Traversal of the [`Bvh`]: near-to-far nearest-hit, any-hit, and the two interleaved, a node
//! per step, with prefetching of what the pushed children will read.

use glam::{BVec4A, Vec4};

use super::{Bvh, EMPTY, GROUPS, LEAF_BIT, Node, WIDTH, leaf_range};
use crate::accel::set_bits;
use crate::math::Vec3;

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
    /// `[t_min, t_max]`, by the eight-lane test where `AVX` (which the caller must have checked
    /// the CPU for) and by two four-lane ones otherwise; the two give identical results.
    #[inline(always)]
    fn test<const AVX: bool>(&self, n: &Node, t_max: f32) -> ([f32; WIDTH], u32) {
        #[cfg(target_arch = "x86_64")]
        if AVX {
            // SAFETY: `AVX` is only set on paths entered after the CPU was found to have AVX
            return unsafe { self.test_avx(n, t_max) };
        }
        self.test_sse(n, t_max)
    }

    /// [`RayQuery::test`] four children at a time. Near and far planes are chosen by the
    /// direction's signs, so an unused slot (min = +inf, max = −inf) is never met.
    #[inline(always)]
    fn test_sse(&self, n: &Node, t_max: f32) -> ([f32; WIDTH], u32) {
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
            let hit: BVec4A = near.cmple(far + far.abs() * SLACK);
            mask |= hit.bitmask() << (4 * g);
            near_all[4 * g..4 * g + 4].copy_from_slice(&near.to_array());
        }
        (near_all, mask)
    }

    /// [`RayQuery::test_sse`] for all eight children at once, with 256-bit AVX vectors: the
    /// same operations in the same order, so the same results bit for bit, in half the
    /// instructions.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    #[inline]
    fn test_avx(&self, n: &Node, t_max: f32) -> ([f32; WIDTH], u32) {
        use std::arch::x86_64::*;
        const { assert!(WIDTH == 8 && std::mem::size_of::<[Vec4; GROUPS]>() == 32) };
        // SAFETY: `bounds[k]` is eight consecutive f32 (two 16-byte vectors), in bounds
        let plane = |k: usize| unsafe { _mm256_loadu_ps(n.bounds[k].as_ptr() as *const f32) };
        let slab = |k: usize, axis: usize| {
            let (o, inv) = (_mm256_set1_ps(self.o[axis].x), _mm256_set1_ps(self.inv[axis].x));
            _mm256_mul_ps(_mm256_sub_ps(plane(k), o), inv)
        };
        let [nx, ny, nz] = self.near;
        let (tx0, tx1) = (slab(nx, 0), slab(nx ^ 1, 0));
        let (ty0, ty1) = (slab(ny, 1), slab(ny ^ 1, 1));
        let (tz0, tz1) = (slab(nz, 2), slab(nz ^ 1, 2));
        let near = _mm256_max_ps(_mm256_max_ps(_mm256_max_ps(tx0, ty0), tz0), _mm256_set1_ps(self.t_min));
        let far = _mm256_min_ps(_mm256_min_ps(_mm256_min_ps(tx1, ty1), tz1), _mm256_set1_ps(t_max));
        let abs_far = _mm256_andnot_ps(_mm256_set1_ps(-0.0), far);
        let bound = _mm256_add_ps(far, _mm256_mul_ps(abs_far, _mm256_set1_ps(SLACK)));
        let hit = _mm256_cmp_ps::<_CMP_LE_OQ>(near, bound);
        let mut near_all = [0f32; WIDTH];
        // SAFETY: `near_all` holds eight f32
        unsafe { _mm256_storeu_ps(near_all.as_mut_ptr(), near) };
        (near_all, _mm256_movemask_ps(hit) as u32)
    }
}

/// Relative slack of the slab test's far distance against rounding (Ize: 1 + 2γ₃).
const SLACK: f32 = 2.0 * 3.0 * f32::EPSILON;

/// Whether this CPU runs the eight-lane node test. Cost: a cached load after the first call.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn has_avx() -> bool {
    std::arch::is_x86_feature_detected!("avx")
}

/// Traversal stack depth. The build keeps binary depth below
/// [`MEDIAN_DEPTH`](super::build::MEDIAN_DEPTH) + 27, so a path is at most about
/// 75 / log2([`WIDTH`]) nodes and the stack at most `WIDTH − 1` entries a level.
const STACK: usize = 256;

impl Bvh {
    /// The nearest hit: `test(block, t_max)` returns the nearest hit distance among the
    /// primitives of `block` if it is below `t_max`. Returns the block and distance.
    /// `leaf_data` (indexed by block, as `test` reads it) is only prefetched: a leaf's data
    /// is asked for when the leaf is pushed, not when it is reached.
    #[inline]
    pub fn closest<D>(
        &self,
        ray: &RayQuery,
        leaf_data: &[D],
        test: impl FnMut(u32, f32) -> Option<f32>,
    ) -> Option<(u32, f32)> {
        #[cfg(target_arch = "x86_64")]
        if has_avx() {
            // SAFETY: the CPU has AVX
            return unsafe { self.closest_avx(ray, leaf_data, test) };
        }
        self.closest_in::<false, D>(ray, leaf_data, test)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn closest_avx<D>(
        &self,
        ray: &RayQuery,
        leaf_data: &[D],
        test: impl FnMut(u32, f32) -> Option<f32>,
    ) -> Option<(u32, f32)> {
        self.closest_in::<true, D>(ray, leaf_data, test)
    }

    #[inline(always)]
    fn closest_in<const AVX: bool, D>(
        &self,
        ray: &RayQuery,
        leaf_data: &[D],
        mut test: impl FnMut(u32, f32) -> Option<f32>,
    ) -> Option<(u32, f32)> {
        let mut walk = ClosestWalk::new(self, ray);
        while self.closest_step::<AVX, D>(&mut walk, ray, leaf_data, &mut test) {}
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
        test: impl FnMut(u32, f32) -> Option<f32>,
        test_shadow: impl FnMut(u32, f32) -> bool,
    ) -> (Option<(u32, f32)>, bool) {
        #[cfg(target_arch = "x86_64")]
        if has_avx() {
            // SAFETY: the CPU has AVX
            return unsafe { self.closest_and_any_avx(ray, shadow, leaf_data, test, test_shadow) };
        }
        self.closest_and_any_in::<false, D>(ray, shadow, leaf_data, test, test_shadow)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn closest_and_any_avx<D>(
        &self,
        ray: &RayQuery,
        shadow: &RayQuery,
        leaf_data: &[D],
        test: impl FnMut(u32, f32) -> Option<f32>,
        test_shadow: impl FnMut(u32, f32) -> bool,
    ) -> (Option<(u32, f32)>, bool) {
        self.closest_and_any_in::<true, D>(ray, shadow, leaf_data, test, test_shadow)
    }

    #[inline(always)]
    fn closest_and_any_in<const AVX: bool, D>(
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
            self.prefetch(c, leaf_data);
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
    /// (any-hit: stops at the first). `leaf_data` as for [`Bvh::closest`].
    #[inline]
    pub fn any<D>(&self, ray: &RayQuery, leaf_data: &[D], test: impl FnMut(u32, f32) -> bool) -> bool {
        #[cfg(target_arch = "x86_64")]
        if has_avx() {
            // SAFETY: the CPU has AVX
            return unsafe { self.any_avx(ray, leaf_data, test) };
        }
        self.any_in::<false, D>(ray, leaf_data, test)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn any_avx<D>(&self, ray: &RayQuery, leaf_data: &[D], test: impl FnMut(u32, f32) -> bool) -> bool {
        self.any_in::<true, D>(ray, leaf_data, test)
    }

    #[inline(always)]
    fn any_in<const AVX: bool, D>(
        &self,
        ray: &RayQuery,
        leaf_data: &[D],
        mut test: impl FnMut(u32, f32) -> bool,
    ) -> bool {
        let mut walk = AnyWalk::new(self);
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
            if (first..first + count).any(|p| test(p, ray.t_max)) {
                walk.hit = true;
                return false;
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
            self.prefetch(c, leaf_data);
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

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;
    use crate::math::Aabb;
    use crate::sampler::Pcg32;

    /// The eight-lane node test gives what the four-lane one gives, bit for bit (entry
    /// distances of every slot, hit masks), for boxes around and away from the origin, unused
    /// slots, rays along the axes and finite or infinite ends: the traversal, and so every
    /// image, does not depend on which one the CPU runs.
    #[test]
    fn eight_lane_node_test_equals_four_lane_one() {
        if !has_avx() {
            eprintln!("no AVX on this CPU: only the four-lane test runs here");
            return;
        }
        let mut rng = Pcg32::new(5, 17);
        let mut v = |s: f32| Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 * s - s;
        let mut masks = 0u32;
        for i in 0..20_000 {
            let mut node = Node::EMPTY_NODE;
            for slot in 0..WIDTH - (i % 3) {
                let (a, b) = (v(2.0), v(2.0));
                node.set(slot, &Aabb { min: a.min(b), max: a.max(b) }, slot as u32);
            }
            let mut d = v(1.0);
            if i % 4 == 0 {
                d[i % 3] = 0.0;
            }
            let t_max = if i % 2 == 0 { f32::INFINITY } else { 3.0 };
            let q = RayQuery::new(v(3.0), d, 0.0, t_max);
            let (near4, mask4) = q.test_sse(&node, t_max);
            // SAFETY: the CPU has AVX
            let (near8, mask8) = unsafe { q.test_avx(&node, t_max) };
            assert_eq!(mask4, mask8, "ray {q:?}");
            assert_eq!(near4.map(f32::to_bits), near8.map(f32::to_bits), "ray {q:?}");
            masks |= mask4;
        }
        assert_eq!(masks, 0xff, "every slot is hit by some ray");
    }
}
