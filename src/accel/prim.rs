//! BVH primitives: 8-byte references to a shape and the element within it, and the
//! intersection tests they resolve to. A triangle is tested with the mesh's own vertices
//! (Möller–Trumbore), so a mesh is stored once.

use crate::geometry::{Shape, ShapeGeometry};
use crate::math::{Aabb, Mat4, Ray, Vec2, Vec3A};

/// One BVH primitive: shape `shape`'s element `index` (a triangle of a mesh; 0 for analytic
/// shapes). Memory: 8 bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PrimRef {
    pub shape: u32,
    pub index: u32,
}

/// A ray as the primitive tests take it: SIMD-aligned origin and direction, and the interval
/// `(t_min, t_max)` a hit must fall in.
struct TestRay {
    origin: Vec3A,
    direction: Vec3A,
    tmin: f32,
    tmax: f32,
}

const MISS: (f32, Vec2) = (f32::INFINITY, Vec2::ZERO);

impl PrimRef {
    /// Bounding box of the primitive, `None` for a degenerate (zero-area or non-finite)
    /// triangle, which no ray can hit.
    pub fn bounds(&self, shapes: &[Shape]) -> Option<Aabb> {
        match &shapes[self.shape as usize].geometry {
            ShapeGeometry::Mesh(m) => {
                let v = m.triangle(self.index as usize);
                let n = (v[1] - v[0]).cross(v[2] - v[0]);
                if !(n.length_squared() > 0.0) || !n.is_finite() {
                    return None;
                }
                let mut b = Aabb::EMPTY;
                for p in v {
                    b.grow(p);
                }
                Some(b)
            }
            ShapeGeometry::Sphere(s) => Some(s.bounds()),
            ShapeGeometry::Disk(d) => Some(d.bounds()),
            ShapeGeometry::Cylinder(c) => Some(c.bounds()),
        }
    }

    /// A triangle's vertices as nine floats (NaN for analytic shapes), for
    /// [`triangle_vertices`].
    pub fn vertices(&self, shapes: &[Shape]) -> [f32; 9] {
        // an instance's reference names no shape: it is tested as an analytic primitive
        match shapes.get(self.shape as usize).map(|s| &s.geometry) {
            Some(ShapeGeometry::Mesh(m)) => {
                let [a, b, c] = m.triangle(self.index as usize);
                [a.x, a.y, a.z, b.x, b.y, b.z, c.x, c.y, c.z]
            }
            _ => [f32::NAN; 9],
        }
    }

    /// Ray parameter of the hit within `(ray.t_min, t_max)` (or `+inf`) and the local
    /// coordinates of the hit: barycentrics for triangles, the plane point for disks.
    #[inline]
    pub fn intersect(&self, shapes: &[Shape], ray: &Ray, t_max: f32) -> (f32, Vec2) {
        let r = &TestRay { origin: ray.o.into(), direction: ray.d.into(), tmin: ray.t_min, tmax: t_max };
        match &shapes[self.shape as usize].geometry {
            ShapeGeometry::Mesh(m) => {
                let [a, b, c] = m.triangle(self.index as usize);
                triangle(a.into(), b.into(), c.into(), r)
            }
            ShapeGeometry::Sphere(s) => sphere(s.center.into(), s.radius, r),
            ShapeGeometry::Disk(d) => disk(&d.to_world.inv, r),
            ShapeGeometry::Cylinder(c) => (c.intersect(ray.o, ray.d, ray.t_min, t_max), Vec2::ZERO),
        }
    }
}

/// The triangle test on vertices stored as nine floats ([`PrimRef::vertices`]).
#[inline(always)]
pub fn triangle_vertices(v: &[f32; 9], ray: &Ray, t_max: f32) -> (f32, Vec2) {
    let r = &TestRay { origin: ray.o.into(), direction: ray.d.into(), tmin: ray.t_min, tmax: t_max };
    triangle(Vec3A::new(v[0], v[1], v[2]), Vec3A::new(v[3], v[4], v[5]), Vec3A::new(v[6], v[7], v[8]), r)
}

/// Möller–Trumbore.
#[inline]
fn triangle(v0: Vec3A, v1: Vec3A, v2: Vec3A, r: &TestRay) -> (f32, Vec2) {
    let (e1, e2) = (v1 - v0, v2 - v0);
    let p = r.direction.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-20 {
        return MISS;
    }
    let inv = 1.0 / det;
    let s = r.origin - v0;
    let b1 = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&b1) {
        return MISS;
    }
    let q = s.cross(e1);
    let b2 = r.direction.dot(q) * inv;
    if b2 < 0.0 || b1 + b2 > 1.0 {
        return MISS;
    }
    let t = e2.dot(q) * inv;
    if t > r.tmin && t < r.tmax { (t, Vec2::new(b1, b2)) } else { MISS }
}

/// Numerically careful form (Haines et al., Ray Tracing Gems ch. 7): the discriminant is
/// computed from the perpendicular offset, not b² − 4ac.
#[inline]
fn sphere(center: Vec3A, radius: f32, r: &TestRay) -> (f32, Vec2) {
    let f = r.origin - center;
    let a = r.direction.length_squared();
    let b = -f.dot(r.direction);
    let l = f + (b / a) * r.direction;
    let disc = radius * radius - l.length_squared();
    if disc < 0.0 {
        return MISS;
    }
    let q = b + b.signum() * (a * disc).sqrt();
    let (mut t0, mut t1) = (q / a, (f.length_squared() - radius * radius) / q);
    if q == 0.0 {
        t0 = 0.0;
        t1 = 0.0;
    }
    if t0 > t1 {
        std::mem::swap(&mut t0, &mut t1);
    }
    if t0 > r.tmin && t0 < r.tmax {
        (t0, Vec2::ZERO)
    } else if t1 > r.tmin && t1 < r.tmax {
        (t1, Vec2::ZERO)
    } else {
        MISS
    }
}

/// The unit disk in the plane z = 0 of the disk's local space (`to_local` its world-to-local
/// map).
#[inline]
fn disk(to_local: &Mat4, r: &TestRay) -> (f32, Vec2) {
    let o = to_local.transform_point3a(r.origin);
    let d = to_local.transform_vector3a(r.direction);
    if d.z == 0.0 {
        return MISS;
    }
    let t = -o.z / d.z;
    if !(t > r.tmin && t < r.tmax) {
        return MISS;
    }
    let x = o.x + t * d.x;
    let y = o.y + t * d.y;
    if x * x + y * y <= 1.0 { (t, Vec2::new(x, y)) } else { MISS }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn primitive_references_are_small() {
        assert_eq!(std::mem::size_of::<PrimRef>(), 8);
    }

    #[test]
    fn triangle_test_hits_inside_only() {
        let ray = |x: f32, y: f32| TestRay {
            origin: Vec3A::new(x, y, 1.0),
            direction: Vec3A::new(0.0, 0.0, -1.0),
            tmin: 0.0,
            tmax: f32::INFINITY,
        };
        let (t, b) = triangle(Vec3A::ZERO, Vec3A::X, Vec3A::Y, &ray(0.2, 0.2));
        assert!((t - 1.0).abs() < 1e-6 && (b - Vec2::new(0.2, 0.2)).length() < 1e-6);
        assert_eq!(triangle(Vec3A::ZERO, Vec3A::X, Vec3A::Y, &ray(0.8, 0.8)).0, f32::INFINITY);
    }
}
