use obvhs::ray::Ray as BvhRay;

use crate::geometry::{Disk, Sphere};
use crate::math::{Aabb, Vec2, Vec3, Vec3A};

/// What a primitive is, with the data its intersection test needs inline (no indirection).
#[derive(Clone, Copy, Debug)]
pub enum PrimKind {
    /// A triangle as a vertex and two edges (Möller–Trumbore).
    Triangle { v0: Vec3A, e1: Vec3A, e2: Vec3A },
    /// A sphere.
    Sphere { center: Vec3A, radius: f32 },
    /// A disk, by the rows of its world-to-local affine map.
    Disk { rows: [Vec3A; 3], offset: Vec3A },
}

/// One BVH primitive and the shape element it belongs to.
#[derive(Clone, Copy, Debug)]
pub struct Prim {
    pub kind: PrimKind,
    pub shape: u32,
    pub index: u32,
}

impl Prim {
    /// A triangle primitive; `None` when it is degenerate or not finite.
    pub fn triangle(v: [Vec3; 3], shape: u32, index: u32) -> Option<Prim> {
        let e1 = v[1] - v[0];
        let e2 = v[2] - v[0];
        let n = e1.cross(e2);
        if !(n.length_squared() > 0.0) || !n.is_finite() {
            return None;
        }
        Some(Prim { kind: PrimKind::Triangle { v0: v[0].into(), e1: e1.into(), e2: e2.into() }, shape, index })
    }

    /// A sphere primitive.
    pub fn sphere(s: &Sphere, shape: u32) -> Prim {
        Prim { kind: PrimKind::Sphere { center: s.center.into(), radius: s.radius }, shape, index: 0 }
    }

    /// A disk primitive.
    pub fn disk(d: &Disk, shape: u32) -> Prim {
        let inv = d.to_world.inv;
        let rows = [inv.row(0), inv.row(1), inv.row(2)];
        let kind = PrimKind::Disk {
            rows: rows.map(|r| Vec3A::new(r.x, r.y, r.z)),
            offset: Vec3A::new(rows[0].w, rows[1].w, rows[2].w),
        };
        Prim { kind, shape, index: 0 }
    }

    /// Bounding box.
    pub fn bounds(&self) -> Aabb {
        match self.kind {
            PrimKind::Triangle { v0, e1, e2 } => {
                let mut b = Aabb::EMPTY;
                for p in [v0, v0 + e1, v0 + e2] {
                    b.grow(p.into());
                }
                b
            }
            PrimKind::Sphere { center, radius } => {
                Aabb::new((center - Vec3A::splat(radius)).into(), (center + Vec3A::splat(radius)).into())
            }
            PrimKind::Disk { rows, offset } => {
                // invert the affine map for the four corners of the bounding square
                let m = glam::Mat3A::from_cols(rows[0], rows[1], rows[2]).transpose();
                let inv = m.inverse();
                let mut b = Aabb::EMPTY;
                for (x, y) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                    let l = Vec3A::new(x, y, 0.0) - offset;
                    b.grow((inv * l).into());
                }
                b
            }
        }
    }

    /// Ray parameter of the hit within `[tmin, tmax)` (or `+inf`) and the local coordinates
    /// of the hit: barycentrics for triangles, the plane point for disks.
    #[inline]
    pub fn intersect(&self, r: &BvhRay) -> (f32, Vec2) {
        const MISS: (f32, Vec2) = (f32::INFINITY, Vec2::ZERO);
        match self.kind {
            PrimKind::Triangle { v0, e1, e2 } => {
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
            PrimKind::Sphere { center, radius } => {
                // Numerically careful form (Haines et al., Ray Tracing Gems ch. 7): the
                // discriminant is computed from the perpendicular offset, not b² − 4ac.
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
            PrimKind::Disk { rows, offset } => {
                let o = Vec3A::new(rows[0].dot(r.origin), rows[1].dot(r.origin), rows[2].dot(r.origin)) + offset;
                let d = Vec3A::new(rows[0].dot(r.direction), rows[1].dot(r.direction), rows[2].dot(r.direction));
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
        }
    }
}
