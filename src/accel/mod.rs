//! Ray-scene intersection: a compressed 8-wide BVH (obvhs' CWBVH, built by PLOC with
//! reinsertion) over every primitive of the scene.
//!
//! Primitives are stored in BVH leaf order, so a leaf's primitive index is a direct index into
//! [`Accel::prims`]. Cost: build O(n log n); a ray query is O(log n) on typical scenes.

mod prim;

pub use prim::{Prim, PrimKind};

use obvhs::BvhBuildParams;
use obvhs::cwbvh::CwBvh;
use obvhs::ray::RayHit;

use crate::geometry::{Shape, ShapeGeometry};
use crate::math::{Aabb, Ray, Vec2, Vec3A};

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

/// A bounding volume hierarchy over the primitives of a list of shapes.
pub struct Accel {
    bvh: CwBvh,
    prims: Vec<Prim>,
    bounds: Aabb,
}

impl Accel {
    /// Builds the BVH over all primitives of `shapes`. Degenerate triangles (zero area, or NaN
    /// vertices) are left out: no ray can hit them. Cost: O(n log n) time, ~100 bytes per
    /// primitive.
    pub fn build(shapes: &[Shape]) -> Accel {
        let mut prims = Vec::new();
        for (si, shape) in shapes.iter().enumerate() {
            let si = si as u32;
            match &shape.geometry {
                ShapeGeometry::Mesh(m) => {
                    for (ti, _) in m.indices.iter().enumerate() {
                        if let Some(p) = Prim::triangle(m.triangle(ti), si, ti as u32) {
                            prims.push(p);
                        }
                    }
                }
                ShapeGeometry::Sphere(s) => prims.push(Prim::sphere(s, si)),
                ShapeGeometry::Disk(d) => prims.push(Prim::disk(d, si)),
            }
        }
        let mut bounds = Aabb::EMPTY;
        let aabbs: Vec<obvhs::aabb::Aabb> = prims
            .iter()
            .map(|p| {
                let b = p.bounds();
                bounds = bounds.union(&b);
                // CWBVH quantises child boxes on a per-node exponent grid, which breaks down for
                // boxes of zero thickness (axis-aligned walls): pad every box a little.
                let pad = 1e-5 * b.extent().max_element() + 1e-6 * (1.0 + b.max.abs().max(b.min.abs()).max_element());
                obvhs::aabb::Aabb::new((b.min - pad).into(), (b.max + pad).into())
            })
            .collect();
        if prims.is_empty() {
            return Accel { bvh: CwBvh::default(), prims, bounds };
        }
        let bvh = obvhs::cwbvh::builder::build_cwbvh(&aabbs, BvhBuildParams::medium_build(), &mut Default::default());
        let ordered: Vec<Prim> = bvh.primitive_indices.iter().map(|&i| prims[i as usize]).collect();
        Accel { bvh, prims: ordered, bounds }
    }

    /// Number of primitives in the BVH.
    pub fn primitive_count(&self) -> usize {
        self.prims.len()
    }

    /// The primitives in leaf order.
    pub fn prims(&self) -> &[Prim] {
        &self.prims
    }

    /// Bounds of everything in the BVH.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    #[inline]
    fn to_bvh_ray(ray: &Ray) -> Option<obvhs::ray::Ray> {
        if !(ray.o.is_finite() && ray.d.is_finite()) || ray.d == crate::math::Vec3::ZERO || self_empty(ray) {
            return None;
        }
        // obvhs picks the traversal octant from the sign of each direction component but the slab
        // inverse from its signum: a -0.0 component would disagree with itself, so make it +0.0.
        let d = Vec3A::from(ray.d) + Vec3A::ZERO;
        Some(obvhs::ray::Ray::new(Vec3A::from(ray.o), d, ray.t_min, ray.t_max))
    }

    /// The nearest hit along `ray` within `[t_min, t_max]`.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        if self.prims.is_empty() {
            return None;
        }
        let r = Self::to_bvh_ray(ray)?;
        let mut hit = RayHit::none();
        let mut local = Vec2::ZERO;
        let prims = &self.prims;
        let found = self.bvh.ray_traverse(r, &mut hit, |r, id| {
            let (t, l) = prims[id].intersect(r);
            if t < r.tmax {
                local = l;
            }
            t
        });
        if !found {
            return None;
        }
        let p = &self.prims[hit.primitive_id as usize];
        Some(Hit { t: hit.t, shape: p.shape, index: p.index, local })
    }

    /// True when anything blocks `ray` within `[t_min, t_max]` (any-hit, stops at the first).
    #[inline]
    pub fn occluded(&self, ray: &Ray) -> bool {
        if self.prims.is_empty() {
            return false;
        }
        let Some(r) = Self::to_bvh_ray(ray) else {
            return false;
        };
        let prims = &self.prims;
        !self.bvh.ray_traverse_miss(r, |r, id| prims[id].intersect(r).0)
    }

    /// The nearest hit found by testing every primitive: for tests and benchmarks.
    pub fn intersect_brute_force(&self, ray: &Ray) -> Option<Hit> {
        let mut r = Self::to_bvh_ray(ray)?;
        let mut best = None;
        for p in &self.prims {
            let (t, local) = p.intersect(&r);
            if t < r.tmax {
                r.tmax = t;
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
