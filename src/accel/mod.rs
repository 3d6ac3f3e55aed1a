//! Ray-scene intersection: an 8-wide BVH built by binned SAH ([`bvh`]) over every primitive
//! of the scene, and for shape groups a BVH per group under the top-level one ([`instance`]).
//!
//! Primitives are 8-byte references ([`PrimRef`]) stored in BVH leaf order, in blocks of four
//! ([`LeafBlock`]) beside a copy of their triangles' vertices (first vertex and edges, structure
//! of arrays), so that a leaf's four triangles are tested at once and from consecutive memory,
//! and a hit's reference, vertex indices and edges (what shading reads instead of the mesh's
//! indices and positions) are read from the same block. A block's spheres are stored there too
//! (centre and radius) and tested four at once; other shapes and instances one by one. Cost: build O(n log n) with about 32
//! bytes a primitive of temporaries plus the binary tree; a ray query is O(log n) on typical
//! scenes; memory after the build: 56 bytes a block entry (1.05 entries a primitive on a large
//! mesh, for padding) plus about 10 bytes a primitive of nodes. An instance is one top-level
//! primitive plus its [`Instance`] record, whatever the size of its group.

mod bvh;
mod instance;
mod prim;

pub use bvh::{BLOCK, Bvh, MAX_PRIMITIVES, RayQuery};
pub use instance::{Instance, Instancing, NO_INSTANCE, is_affine, transform_bounds};
pub use prim::{Lane, LeafBlock, PrimRef, Ray4};

use rayon::prelude::*;

use crate::resources::huge_vec;

use crate::geometry::{HitTriangle, Shape};
use crate::math::{Aabb, Ray, Vec2};

/// The `shape` of a [`PrimRef`] that stands for an instance (its `index` is the instance's).
const INSTANCE_PRIM: u32 = u32::MAX;
/// Bytes of a hierarchy ([`Accel::memory`]: nodes, leaf blocks, instances and their groups)
/// above which its queries prefetch (`Accel`'s `prefetch`): a
/// quarter of a typical core's L2, so that the scenes below it (a few thousand triangles)
/// stay in the caches while their shading data is read too.
const PREFETCH_ABOVE: usize = 256 << 10;
/// The `shape` of a [`PrimRef`] that pads a leaf's last block.
const PAD_PRIM: u32 = u32::MAX - 1;
const PAD: PrimRef = PrimRef { shape: PAD_PRIM, index: 0 };

/// The nearest hit of a ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Ray parameter of the hit.
    pub t: f32,
    /// Index of the shape in the scene.
    pub shape: u32,
    /// Triangle index within a mesh (0 for analytic shapes).
    pub index: u32,
    /// Barycentrics `(b1, b2)` for triangles, the local point for disks.
    pub local: Vec2,
    /// The instance the hit shape was reached through ([`NO_INSTANCE`] for a shape of the top
    /// level); `shape`, `index`, `local` and `triangle` then describe the hit in the group's space.
    pub instance: u32,
    /// For a triangle, its vertex indices and edges as its leaf block holds them, so that
    /// shading reads neither the mesh's indices nor its positions (on a large mesh, cache
    /// misses that depend on each other); [`HitTriangle::NONE`] for other shapes.
    pub triangle: HitTriangle,
}

/// A bounding volume hierarchy over the primitives of a list of shapes, and over instances of
/// shape groups (each with its own BVH, below). Queries take the same shapes it was built over.
pub struct Accel {
    bvh: Bvh,
    /// The primitives in leaf order, [`BLOCK`] a block (leaves' last blocks padded with
    /// [`PAD`]), with their triangles' vertices, so that a leaf's tests read consecutive memory
    /// instead of chasing indices into the mesh.
    blocks: Vec<LeafBlock>,
    /// Primitives, padding not counted.
    count: usize,
    bounds: Aabb,
    /// The instances the top level refers to (empty in a group's BVH: groups do not nest).
    instances: Vec<Instance>,
    /// Whether queries ask the memory system ahead for the nodes, blocks and vertex attributes
    /// they will read: only where those exceed [`PREFETCH_ABOVE`] (a hierarchy that stays in
    /// the caches gains nothing from the hints and pays their instructions).
    prefetch: bool,
    /// One BVH per shape group, over the group's shapes in group space.
    groups: Vec<Accel>,
}

impl Accel {
    /// Builds the BVH over all primitives of `shapes`. Degenerate triangles (zero area, or NaN
    /// vertices) are left out: no ray can hit them.
    pub fn build(shapes: &[Shape]) -> Accel {
        Self::build_over(shapes, (0..shapes.len() as u32).collect(), Vec::new(), Vec::new())
    }

    /// Builds one BVH per group of `inst` (each once, however often it is placed) and a top
    /// level over the shapes in no group and one primitive per instance. Instances of an empty
    /// group are left out. Cost: the builds of all groups and of the top level, O(n log n) in
    /// their primitives; memory per instance: one primitive and its [`Instance`] (about 180
    /// bytes), independent of the group's size.
    pub fn build_instanced(shapes: &[Shape], inst: &Instancing) -> Accel {
        let grouped = inst.grouped(shapes.len());
        let top = (0..shapes.len() as u32).filter(|&i| !grouped[i as usize]).collect();
        let groups: Vec<Accel> =
            inst.groups.iter().map(|g| Self::build_over(shapes, g.clone(), Vec::new(), Vec::new())).collect();
        Self::build_over(shapes, top, inst.instances.clone(), groups)
    }

    /// The BVH over the primitives of the shapes `ids` and the instances `instances` of
    /// `groups`.
    fn build_over(shapes: &[Shape], ids: Vec<u32>, instances: Vec<Instance>, groups: Vec<Accel>) -> Accel {
        // in parallel over the primitives of each shape (a scene may be one large mesh)
        let ids: Vec<u32> = ids.into_iter().filter(|&si| (si as usize) < shapes.len()).collect();
        let total: usize = ids.iter().map(|&si| shapes[si as usize].primitive_count()).sum();
        let mut items: Vec<(Aabb, PrimRef)> = huge_vec(total + instances.len());
        for &si in &ids {
            // an indexed iterator writes in place (a filtering one would collect aside and copy)
            items.par_extend((0..shapes[si as usize].primitive_count() as u32).into_par_iter().map(|index| {
                let p = PrimRef { shape: si, index };
                (p.bounds(shapes).unwrap_or(Aabb::EMPTY), p)
            }));
        }
        items.retain(|(b, _)| !b.is_empty());
        for (i, inst) in instances.iter().enumerate() {
            let Some(g) = groups.get(inst.group as usize) else { continue };
            let b = inst.bounds(&g.bounds);
            if !b.is_empty() && b.is_finite() {
                items.push((b, PrimRef { shape: INSTANCE_PRIM, index: i as u32 }));
            }
        }
        let bounds = items.par_iter().map(|(b, _)| *b).reduce(|| Aabb::EMPTY, |a, b| a.union(&b));
        let count = items.len();
        let (bvh, prims) = Bvh::build(items, PAD);
        let mut blocks = huge_vec(prims.len() / BLOCK);
        blocks.par_extend(prims.par_chunks_exact(BLOCK).map(|block| {
            let prims: [PrimRef; BLOCK] = std::array::from_fn(|i| block[i]);
            LeafBlock::new(
                prims,
                prims.map(|p| match p {
                    PAD => Lane::Empty,
                    p => match (p.triangle(shapes), p.sphere(shapes)) {
                        (Some((v, vertices)), _) => Lane::Triangle(v, vertices),
                        (None, Some((centre, radius))) => Lane::Sphere(centre, radius),
                        (None, None) => Lane::Other,
                    },
                }),
            )
        }));
        drop(prims);
        let mut accel = Accel { bvh, blocks, count, bounds, instances, groups, prefetch: false };
        accel.prefetch = accel.memory() > PREFETCH_ABOVE;
        accel
    }

    /// Number of primitives in the top-level BVH (an instance counts one).
    pub fn primitive_count(&self) -> usize {
        self.count
    }

    /// Number of primitives in the BVHs of the shape groups (each group counted once).
    pub fn group_primitive_count(&self) -> usize {
        self.groups.iter().map(|g| g.count).sum()
    }

    /// The instances, indexed by [`Hit::instance`].
    pub fn instances(&self) -> &[Instance] {
        &self.instances
    }

    /// Bytes the BVHs hold: primitive references, triangle blocks and nodes, of the top level
    /// and of each group once, and the instance records.
    pub fn memory(&self) -> usize {
        self.blocks.len() * std::mem::size_of::<LeafBlock>()
            + self.bvh.memory()
            + self.instances.len() * std::mem::size_of::<Instance>()
            + self.groups.iter().map(Accel::memory).sum::<usize>()
    }

    /// The top-level BVH's surface-area cost ([`Bvh::sah_cost`]): how good its tree is, for
    /// comparing builds. Cost: O(nodes).
    pub fn sah_cost(&self) -> f64 {
        self.bvh.sah_cost()
    }

    /// Bytes the BVHs of the shape groups hold (part of [`Accel::memory`]).
    pub fn group_memory(&self) -> usize {
        self.groups.iter().map(Accel::memory).sum()
    }

    /// The nearest hit within instance `i` closer than `t_max`, in the group's terms. Not
    /// inlined: it recurses into [`Accel::intersect`], whose leaf tests are.
    #[inline(never)]
    fn instance_hit(&self, shapes: &[Shape], i: u32, ray: &Ray, t_max: f32) -> Option<Hit> {
        let inst = self.instances.get(i as usize)?;
        let group = self.groups.get(inst.group as usize)?;
        let local = Ray { t_max, ..inst.ray_to_local(ray) };
        let h = group.intersect(shapes, &local)?;
        Some(Hit { instance: i, ..h })
    }

    /// True when something in instance `i` blocks `ray` before `t_max`. Not inlined, as
    /// [`Accel::instance_hit`].
    #[inline(never)]
    fn instance_occluded(&self, shapes: &[Shape], i: u32, ray: &Ray, t_max: f32) -> bool {
        let Some(inst) = self.instances.get(i as usize) else { return false };
        let Some(group) = self.groups.get(inst.group as usize) else { return false };
        group.occluded(shapes, &Ray { t_max, ..inst.ray_to_local(ray) })
    }

    /// Bounds of everything in the BVH.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    #[inline]
    fn query(ray: &Ray) -> Option<RayQuery> {
        // (the checks on SIMD registers: one comparison a vector rather than three)
        let (o, d) = (crate::math::Vec3A::from(ray.o), crate::math::Vec3A::from(ray.d));
        if !(o.is_finite() & d.is_finite()) || d.cmpeq(crate::math::Vec3A::ZERO).all() || self_empty(ray) {
            return None;
        }
        Some(RayQuery::new(ray.o, ray.d, ray.t_min, ray.t_max))
    }

    /// The nearest hit along `ray` within `[t_min, t_max]`.
    ///
    /// The three queries pick the instruction set once, at the top: the ray's preparation, the
    /// traversal and the block tests are then compiled together for it (eight-lane node tests
    /// with AVX), rather than the ray being prepared in SSE code and handed across a call to an
    /// AVX traversal that reloads it.
    #[inline]
    pub fn intersect(&self, shapes: &[Shape], ray: &Ray) -> Option<Hit> {
        #[cfg(target_arch = "x86_64")]
        if bvh::has_avx() {
            // SAFETY: the CPU has AVX
            return unsafe { self.intersect_avx(shapes, ray) };
        }
        // SAFETY: the four-lane node test needs nothing beyond the baseline
        unsafe { self.intersect_in::<false>(shapes, ray) }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn intersect_avx(&self, shapes: &[Shape], ray: &Ray) -> Option<Hit> {
        // SAFETY: compiled for, and only called on, CPUs with AVX
        unsafe { self.intersect_in::<true>(shapes, ray) }
    }

    /// # Safety
    /// With `AVX`, the CPU must have AVX.
    #[inline(always)]
    unsafe fn intersect_in<const AVX: bool>(&self, shapes: &[Shape], ray: &Ray) -> Option<Hit> {
        let q = Self::query(ray)?;
        let r4 = Ray4::new(ray);
        let mut found = Found::NONE;
        // SAFETY: passed on from the caller
        let (_, t) = unsafe {
            self.bvh.closest::<AVX, _>(
                &q,
                &self.blocks,
                self.prefetch,
                #[inline(always)]
                |b, t_max| self.block_closest(shapes, b, &r4, ray, t_max, &mut found),
            )
        }?;
        Some(found.hit(t, &self.blocks))
    }

    /// True when anything blocks `ray` within `[t_min, t_max]` (any-hit, stops at the first).
    #[inline]
    pub fn occluded(&self, shapes: &[Shape], ray: &Ray) -> bool {
        #[cfg(target_arch = "x86_64")]
        if bvh::has_avx() {
            // SAFETY: the CPU has AVX
            return unsafe { self.occluded_avx(shapes, ray) };
        }
        // SAFETY: the four-lane node test needs nothing beyond the baseline
        unsafe { self.occluded_in::<false>(shapes, ray) }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn occluded_avx(&self, shapes: &[Shape], ray: &Ray) -> bool {
        // SAFETY: compiled for, and only called on, CPUs with AVX
        unsafe { self.occluded_in::<true>(shapes, ray) }
    }

    /// # Safety
    /// With `AVX`, the CPU must have AVX.
    #[inline(always)]
    unsafe fn occluded_in<const AVX: bool>(&self, shapes: &[Shape], ray: &Ray) -> bool {
        let Some(q) = Self::query(ray) else {
            return false;
        };
        let r4 = Ray4::new(ray);
        // SAFETY: passed on from the caller
        unsafe {
            self.bvh.any::<AVX, _>(
                &q,
                &self.blocks,
                self.prefetch,
                #[inline(always)]
                |b, t_max| self.block_any(shapes, b, &r4, ray, t_max),
            )
        }
    }

    /// [`Accel::intersect`] of `ray` and [`Accel::occluded`] of `shadow` together, their
    /// traversals interleaved so that their waits for memory overlap (see
    /// [`Bvh::closest_and_any`]). Same results as the two calls.
    #[inline]
    pub fn intersect_and_occluded(&self, shapes: &[Shape], ray: &Ray, shadow: &Ray) -> (Option<Hit>, bool) {
        #[cfg(target_arch = "x86_64")]
        if bvh::has_avx() {
            // SAFETY: the CPU has AVX
            return unsafe { self.intersect_and_occluded_avx(shapes, ray, shadow) };
        }
        // SAFETY: the four-lane node test needs nothing beyond the baseline
        unsafe { self.intersect_and_occluded_in::<false>(shapes, ray, shadow) }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn intersect_and_occluded_avx(&self, shapes: &[Shape], ray: &Ray, shadow: &Ray) -> (Option<Hit>, bool) {
        // SAFETY: compiled for, and only called on, CPUs with AVX
        unsafe { self.intersect_and_occluded_in::<true>(shapes, ray, shadow) }
    }

    /// # Safety
    /// With `AVX`, the CPU must have AVX.
    #[inline(always)]
    unsafe fn intersect_and_occluded_in<const AVX: bool>(
        &self,
        shapes: &[Shape],
        ray: &Ray,
        shadow: &Ray,
    ) -> (Option<Hit>, bool) {
        let (Some(q), Some(qs)) = (Self::query(ray), Self::query(shadow)) else {
            return (self.intersect(shapes, ray), self.occluded(shapes, shadow));
        };
        let (r4, s4) = (Ray4::new(ray), Ray4::new(shadow));
        let mut found = Found::NONE;
        // SAFETY: passed on from the caller
        let (closest, blocked) = unsafe {
            self.bvh.closest_and_any::<AVX, _>(
                &q,
                &qs,
                &self.blocks,
                self.prefetch,
                #[inline(always)]
                |b, t_max| self.block_closest(shapes, b, &r4, ray, t_max, &mut found),
                #[inline(always)]
                |b, t_max| self.block_any(shapes, b, &s4, shadow, t_max),
            )
        };
        (closest.map(|(_, t)| found.hit(t, &self.blocks)), blocked)
    }

    /// The nearest hit closer than `t_max` among the primitives of block `b`, recorded in
    /// `found`; its distance.
    #[inline(always)]
    fn block_closest(
        &self,
        shapes: &[Shape],
        b: u32,
        r4: &Ray4,
        ray: &Ray,
        t_max: f32,
        found: &mut Found,
    ) -> Option<f32> {
        let block = &self.blocks[b as usize];
        let mut best = None;
        if let Some((lane, t, l)) = block.intersect(r4, t_max) {
            *found = Found { prim: block.prims[lane], local: l, block: b, lane: lane as u32, inner: None };
            if let (true, Some(s)) = (self.prefetch, shapes.get(found.prim.shape as usize)) {
                s.prefetch_shading(&block.triangle(lane));
            }
            best = Some(t);
        }
        let others = block.others();
        if others == 0 {
            return best;
        }
        // a block's spheres in one test against the block's interval; a sphere's nearest hit in
        // it is nearer than the best so far exactly when the one-sphere test given that best
        // as its end would find it, so the lanes are still taken in order
        let spheres = block.spheres();
        let (sphere_hit, sphere_t) = match spheres {
            0 => (0, [f32::INFINITY; BLOCK]),
            _ => {
                let (hit, t) = block.sphere_hits(ray, t_max);
                (hit & spheres, t.to_array())
            }
        };
        for lane in set_bits(others) {
            let p = block.prims[lane];
            let t_max = best.unwrap_or(t_max);
            if spheres & (1 << lane) != 0 {
                let t = sphere_t[lane];
                if sphere_hit & (1 << lane) != 0 && t < t_max {
                    *found = Found { prim: p, local: Vec2::ZERO, block: b, lane: OTHER_LANE, inner: None };
                    best = Some(t);
                }
                continue;
            }
            if p.shape == INSTANCE_PRIM {
                if let Some(h) = self.instance_hit(shapes, p.index, ray, t_max) {
                    found.inner = Some(h);
                    best = Some(h.t);
                }
                continue;
            }
            let (t, l) = p.intersect(shapes, ray, t_max);
            if t < t_max {
                *found = Found { prim: p, local: l, block: b, lane: OTHER_LANE, inner: None };
                best = Some(t);
            }
        }
        best
    }

    /// True when a primitive of block `b` blocks `ray` before `t_max`.
    #[inline(always)]
    fn block_any(&self, shapes: &[Shape], b: u32, r4: &Ray4, ray: &Ray, t_max: f32) -> bool {
        let block = &self.blocks[b as usize];
        if block.any(r4, t_max) {
            return true;
        }
        let others = block.others();
        if others == 0 {
            return false;
        }
        let spheres = block.spheres();
        if spheres != 0 && block.sphere_hits(ray, t_max).0 & spheres != 0 {
            return true;
        }
        for lane in set_bits(others & !spheres) {
            let p = &block.prims[lane];
            let blocked = if p.shape == INSTANCE_PRIM {
                self.instance_occluded(shapes, p.index, ray, t_max)
            } else {
                p.intersect(shapes, ray, t_max).0 < t_max
            };
            if blocked {
                return true;
            }
        }
        false
    }

    /// The nearest hit found by testing every primitive: for tests and benchmarks.
    pub fn intersect_brute_force(&self, shapes: &[Shape], ray: &Ray) -> Option<Hit> {
        Self::query(ray)?;
        let mut t_max = ray.t_max;
        let mut best = None;
        for p in self.blocks.iter().flat_map(|b| &b.prims).filter(|p| **p != PAD) {
            if p.shape == INSTANCE_PRIM {
                let Some(inst) = self.instances.get(p.index as usize) else { continue };
                let Some(group) = self.groups.get(inst.group as usize) else { continue };
                let local = Ray { t_max, ..inst.ray_to_local(ray) };
                if let Some(h) = group.intersect_brute_force(shapes, &local) {
                    t_max = h.t;
                    best = Some(Hit { instance: p.index, ..h });
                }
                continue;
            }
            let (t, local) = p.intersect(shapes, ray, t_max);
            if t < t_max {
                t_max = t;
                let triangle = match &shapes[p.shape as usize].geometry {
                    crate::geometry::ShapeGeometry::Mesh(m) => m.hit_triangle(p.index as usize),
                    _ => HitTriangle::NONE,
                };
                best = Some(Hit { t, shape: p.shape, index: p.index, local, instance: NO_INSTANCE, triangle });
            }
        }
        best
    }
}

/// The best hit of a nearest-hit traversal so far: a primitive of this BVH (with the block
/// and lane it was found in) and its local coordinates, or a hit inside an instance.
struct Found {
    prim: PrimRef,
    local: Vec2,
    block: u32,
    /// The triangle lane, or [`OTHER_LANE`] for a primitive tested on its own.
    lane: u32,
    inner: Option<Hit>,
}

/// [`Found::lane`] of a primitive that is not one of a block's triangles.
const OTHER_LANE: u32 = u32::MAX;

impl Found {
    const NONE: Found = Found { prim: PAD, local: Vec2::ZERO, block: 0, lane: OTHER_LANE, inner: None };

    /// The hit record, at distance `t` for a primitive of this BVH, whose blocks are `blocks`.
    #[inline(always)]
    fn hit(&self, t: f32, blocks: &[LeafBlock]) -> Hit {
        if let Some(h) = self.inner {
            return h;
        }
        let triangle = match blocks.get(self.block as usize) {
            Some(b) if self.lane != OTHER_LANE => b.triangle(self.lane as usize),
            _ => HitTriangle::NONE,
        };
        Hit { t, shape: self.prim.shape, index: self.prim.index, local: self.local, instance: NO_INSTANCE, triangle }
    }
}

/// The positions of the set bits of `mask`, lowest first: the children a box test hit, the
/// lanes of a block. Inlined to the `trailing_zeros` loop.
#[inline(always)]
fn set_bits(mut mask: u32) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        (mask != 0).then(|| {
            let bit = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            bit
        })
    })
}

#[inline]
fn self_empty(ray: &Ray) -> bool {
    !(ray.t_max > ray.t_min) || ray.t_min.is_nan()
}

#[cfg(test)]
mod tests;
