//! Ray-scene intersection: a 4-wide BVH built by binned SAH ([`bvh`]) over every primitive
//! of the scene.
//!
//! Primitives are 8-byte references ([`PrimRef`]) in BVH leaf order, so a leaf's range indexes
//! them directly; triangles are tested against the mesh's own vertices, so meshes are stored
//! once. Cost: build O(n log n) with about 32 bytes a primitive of temporaries plus the binary
//! tree; a ray query is O(log n) on typical scenes; memory after the build: 8 bytes a primitive
//! plus about 40 bytes a leaf of nodes.

mod bvh;
mod prim;

pub use bvh::{Bvh4, MAX_PRIMITIVES, RayQuery};
pub use prim::PrimRef;

use rayon::prelude::*;

use crate::resources::huge_vec;

use crate::geometry::Shape;
use crate::math::{Aabb, Ray, Vec2};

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
}

/// A bounding volume hierarchy over the primitives of a list of shapes. Queries take the same
/// shapes it was built over.
pub struct Accel {
    bvh: Bvh4,
    prims: Vec<PrimRef>,
    /// Per primitive in leaf order, a triangle's three vertices (NaN for analytic shapes), so
    /// that a leaf's tests read consecutive memory instead of chasing indices into the mesh.
    tris: Vec<[f32; 9]>,
    bounds: Aabb,
}

impl Accel {
    /// Builds the BVH over all primitives of `shapes`. Degenerate triangles (zero area, or NaN
    /// vertices) are left out: no ray can hit them.
    pub fn build(shapes: &[Shape]) -> Accel {
        let items: Vec<(Aabb, PrimRef)> = shapes
            .par_iter()
            .enumerate()
            .flat_map_iter(|(si, s)| {
                (0..s.primitive_count() as u32).filter_map(move |index| {
                    let p = PrimRef { shape: si as u32, index };
                    p.bounds(shapes).map(|b| (b, p))
                })
            })
            .collect();
        let bounds = items.par_iter().map(|(b, _)| *b).reduce(|| Aabb::EMPTY, |a, b| a.union(&b));
        let (bvh, prims) = Bvh4::build(items);
        let mut tris = huge_vec(prims.len());
        tris.par_extend(prims.par_iter().map(|p| p.vertices(shapes)));
        Accel { bvh, prims, tris, bounds }
    }

    /// Number of primitives in the BVH.
    pub fn primitive_count(&self) -> usize {
        self.prims.len()
    }

    /// Bytes the BVH holds: primitive references, triangle vertices and nodes.
    pub fn memory(&self) -> usize {
        self.prims.len() * (std::mem::size_of::<PrimRef>() + std::mem::size_of::<[f32; 9]>()) + self.bvh.memory()
    }

    /// The hit distance and local coordinates of the primitive at leaf position `i`.
    #[inline(always)]
    fn test(&self, shapes: &[Shape], i: u32, ray: &Ray, t_max: f32) -> (f32, Vec2) {
        let v = &self.tris[i as usize];
        if v[0].is_nan() {
            return self.prims[i as usize].intersect(shapes, ray, t_max);
        }
        prim::triangle_vertices(v, ray, t_max)
    }

    /// Bounds of everything in the BVH.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    #[inline]
    fn query(ray: &Ray) -> Option<RayQuery> {
        if !(ray.o.is_finite() && ray.d.is_finite()) || ray.d == crate::math::Vec3::ZERO || self_empty(ray) {
            return None;
        }
        Some(RayQuery::new(ray.o, ray.d, ray.t_min, ray.t_max))
    }

    /// The nearest hit along `ray` within `[t_min, t_max]`.
    #[inline]
    pub fn intersect(&self, shapes: &[Shape], ray: &Ray) -> Option<Hit> {
        let q = Self::query(ray)?;
        let mut local = Vec2::ZERO;
        let (p, t) = self.bvh.closest(&q, |i, t_max| {
            let (t, l) = self.test(shapes, i, ray, t_max);
            (t < t_max).then(|| {
                local = l;
                t
            })
        })?;
        let p = &self.prims[p as usize];
        Some(Hit { t, shape: p.shape, index: p.index, local })
    }

    /// True when anything blocks `ray` within `[t_min, t_max]` (any-hit, stops at the first).
    #[inline]
    pub fn occluded(&self, shapes: &[Shape], ray: &Ray) -> bool {
        let Some(q) = Self::query(ray) else {
            return false;
        };
        self.bvh.any(&q, |i, t_max| self.test(shapes, i, ray, t_max).0 < t_max)
    }

    /// The nearest hit found by testing every primitive: for tests and benchmarks.
    pub fn intersect_brute_force(&self, shapes: &[Shape], ray: &Ray) -> Option<Hit> {
        Self::query(ray)?;
        let mut t_max = ray.t_max;
        let mut best = None;
        for p in &self.prims {
            let (t, local) = p.intersect(shapes, ray, t_max);
            if t < t_max {
                t_max = t;
                best = Some(Hit { t, shape: p.shape, index: p.index, local });
            }
        }
        best
    }
}

#[inline]
fn self_empty(ray: &Ray) -> bool {
    !(ray.t_max > ray.t_min) || ray.t_min.is_nan()
}

#[cfg(test)]
mod tests;
