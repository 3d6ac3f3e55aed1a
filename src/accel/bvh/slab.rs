//! A ray against the eight child boxes of a [`Node`]: the slab test, eight lanes at once with
//! AVX where the CPU has it (detected at run time), two groups of four otherwise, the two
//! giving the same results bit for bit. Cost: one test of a node is six subtractions and six
//! multiplications per group, then minima, maxima and one comparison.

use glam::{BVec4A, Vec4};

use super::{GROUPS, Node, WIDTH};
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
    pub(super) fn test<const AVX: bool>(&self, n: &Node, t_max: f32) -> ([f32; WIDTH], u32) {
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
pub fn has_avx() -> bool {
    std::arch::is_x86_feature_detected!("avx")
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
