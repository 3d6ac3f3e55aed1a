//! BVH primitives: 8-byte references to a shape and the element within it, the intersection
//! tests they resolve to, and [`LeafBlock`], four of them as a BVH leaf stores them: triangles
//! laid out for testing four at once.

use glam::{BVec4A, Vec4};

use super::set_bits;
use crate::geometry::{HitTriangle, Shape, ShapeGeometry};
use crate::math::{Aabb, Mat4, Ray, Vec2, Vec3, Vec3A};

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

    /// A triangle's vertex positions and indices, `None` for analytic shapes and for
    /// references that name no shape (instances, padding).
    pub fn triangle(&self, shapes: &[Shape]) -> Option<([Vec3A; 3], [u32; 3])> {
        match shapes.get(self.shape as usize).map(|s| &s.geometry) {
            Some(ShapeGeometry::Mesh(m)) => {
                let i = self.index as usize;
                Some((m.triangle(i).map(Vec3A::from), m.indices[i]))
            }
            _ => None,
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

/// What one lane of a [`LeafBlock`] holds.
#[derive(Clone, Copy, Debug)]
pub enum Lane {
    /// A triangle's vertex positions and indices.
    Triangle([Vec3A; 3], [u32; 3]),
    /// A primitive tested on its own (analytic shape, instance).
    Other,
    /// Nothing (padding of a leaf's last block).
    Empty,
}

/// Four primitives of a BVH leaf: their references, and their triangles as structure of
/// arrays (first vertex and the two edges from it, one SIMD lane per triangle), tested together
/// by [`LeafBlock::intersect`]. A lane that holds another kind of primitive has a NaN first
/// vertex ([`LeafBlock::others`]); an empty lane a degenerate triangle no ray hits. The
/// references sit beside the vertices so that a hit's reference is read from memory already
/// fetched, and the triangles' vertex indices after them, so that shading a hit (which reads
/// vertex normals by index) need not first wait for the mesh's index array. Memory: 224 bytes.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
pub struct LeafBlock {
    v0: [Vec4; 3],
    e1: [Vec4; 3],
    e2: [Vec4; 3],
    /// The primitives of the four lanes (empty lanes hold the caller's padding reference).
    pub prims: [PrimRef; 4],
    /// The triangles' vertex indices, for shading a hit.
    vertices: [[u32; 3]; 4],
}

/// A ray as [`LeafBlock::intersect`] takes it: origin and direction, each coordinate in every lane.
#[derive(Clone, Copy, Debug)]
pub struct Ray4 {
    o: [Vec4; 3],
    d: [Vec4; 3],
    t_min: Vec4,
}

impl Ray4 {
    #[inline(always)]
    pub fn new(ray: &Ray) -> Ray4 {
        Ray4 {
            o: [Vec4::splat(ray.o.x), Vec4::splat(ray.o.y), Vec4::splat(ray.o.z)],
            d: [Vec4::splat(ray.d.x), Vec4::splat(ray.d.y), Vec4::splat(ray.d.z)],
            t_min: Vec4::splat(ray.t_min),
        }
    }
}

impl LeafBlock {
    /// The block of four primitives and what their lanes hold.
    pub fn new(prims: [PrimRef; 4], lanes: [Lane; 4]) -> LeafBlock {
        let mut t =
            LeafBlock { v0: [Vec4::ZERO; 3], e1: [Vec4::ZERO; 3], e2: [Vec4::ZERO; 3], prims, vertices: [[0; 3]; 4] };
        for (i, lane) in lanes.iter().enumerate() {
            match lane {
                Lane::Triangle([a, b, c], vertices) => {
                    t.vertices[i] = *vertices;
                    let (e1, e2) = (*b - *a, *c - *a);
                    for k in 0..3 {
                        t.v0[k][i] = a[k];
                        t.e1[k][i] = e1[k];
                        t.e2[k][i] = e2[k];
                    }
                }
                Lane::Other => t.v0[0][i] = f32::NAN,
                Lane::Empty => {}
            }
        }
        t
    }

    /// The triangle in `lane` as a hit record carries it (zero for a lane of another kind).
    #[inline]
    pub fn triangle(&self, lane: usize) -> HitTriangle {
        let e = |v: &[Vec4; 3]| Vec3::new(v[0][lane], v[1][lane], v[2][lane]);
        HitTriangle { vertices: self.vertices[lane], edges: [e(&self.e1), e(&self.e2)] }
    }

    /// Bit mask of the lanes that hold primitives other than triangles.
    #[inline(always)]
    pub fn others(&self) -> u32 {
        self.v0[0].is_nan_mask().bitmask()
    }

    /// The nearest lane hit within `(t_min, t_max)`, with its distance and barycentrics
    /// `(b1, b2)`.
    #[inline(always)]
    pub fn intersect(&self, r: &Ray4, t_max: f32) -> Option<(usize, f32, Vec2)> {
        let (mask, t, b1, b2) = self.hits(r, t_max);
        let t = t.to_array();
        let lane = set_bits(mask).reduce(|a, b| if t[b] < t[a] { b } else { a })?;
        Some((lane, t[lane], Vec2::new(b1[lane], b2[lane])))
    }

    /// True when some lane's triangle is hit within `(t_min, t_max)`.
    #[inline(always)]
    pub fn any(&self, r: &Ray4, t_max: f32) -> bool {
        self.hits(r, t_max).0 != 0
    }

    /// Möller–Trumbore on the four triangles: the bit mask of the lanes hit within
    /// `(t_min, t_max)`, and per lane the distance and barycentrics `(b1, b2)`. The same
    /// arithmetic as the one-triangle test, lane by lane.
    #[inline(always)]
    fn hits(&self, r: &Ray4, t_max: f32) -> (u32, Vec4, Vec4, Vec4) {
        let [e1x, e1y, e1z] = self.e1;
        let [e2x, e2y, e2z] = self.e2;
        let [dx, dy, dz] = r.d;
        // p = d × e2
        let (px, py, pz) = (dy * e2z - dz * e2y, dz * e2x - dx * e2z, dx * e2y - dy * e2x);
        let det = e1x * px + e1y * py + e1z * pz;
        let inv = Vec4::ONE / det;
        let (sx, sy, sz) = (r.o[0] - self.v0[0], r.o[1] - self.v0[1], r.o[2] - self.v0[2]);
        let b1 = (sx * px + sy * py + sz * pz) * inv;
        // q = s × e1
        let (qx, qy, qz) = (sy * e1z - sz * e1y, sz * e1x - sx * e1z, sx * e1y - sy * e1x);
        let b2 = (dx * qx + dy * qy + dz * qz) * inv;
        let t = (e2x * qx + e2y * qy + e2z * qz) * inv;
        let ok: BVec4A = det.abs().cmpge(Vec4::splat(1e-20))
            & b1.cmpge(Vec4::ZERO)
            & b1.cmple(Vec4::ONE)
            & b2.cmpge(Vec4::ZERO)
            & (b1 + b2).cmple(Vec4::ONE)
            & t.cmpgt(r.t_min)
            & t.cmplt(Vec4::splat(t_max));
        (ok.bitmask(), t, b1, b2)
    }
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
        assert_eq!(std::mem::size_of::<LeafBlock>(), 224);
    }

    /// Each lane of a block gives what the one-triangle test gives, and the nearest lane wins.
    #[test]
    fn four_lane_test_agrees_with_one_triangle_test() {
        let mut rng = crate::sampler::Pcg32::new(3, 9);
        let mut v = || Vec3A::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - 1.0;
        for _ in 0..2000 {
            let tris: Vec<[Vec3A; 3]> = (0..4).map(|_| [v(), v(), v()]).collect();
            let o = v() * 3.0;
            let d = (v() - o * 0.3).normalize();
            let ray = Ray::new(o.into(), d.into());
            let block = LeafBlock::new(
                [PrimRef { shape: 0, index: 0 }; 4],
                [0, 1, 2, 3].map(|i| Lane::Triangle(tris[i], [0; 3])),
            );
            let tr = TestRay { origin: o, direction: d, tmin: ray.t_min, tmax: f32::INFINITY };
            let single: Vec<(f32, Vec2)> = tris.iter().map(|t| triangle(t[0], t[1], t[2], &tr)).collect();
            let nearest = single.iter().enumerate().min_by(|a, b| a.1.0.total_cmp(&b.1.0)).unwrap();
            match block.intersect(&Ray4::new(&ray), f32::INFINITY) {
                Some((lane, t, b)) => {
                    assert!((t - nearest.1.0).abs() <= 1e-5 * t.max(1.0), "{t} vs {:?}", nearest);
                    assert!((single[lane].0 - t).abs() <= 1e-5 * t.max(1.0));
                    assert!((single[lane].1 - b).length() < 1e-4);
                }
                None => assert!(nearest.1.0.is_infinite(), "missed {:?}", nearest),
            }
        }
        // empty lanes are never hit, other lanes are reported
        let ray = Ray::new(crate::math::Vec3::new(0.2, 0.2, 1.0), crate::math::Vec3::new(0.0, 0.0, -1.0));
        let block =
            LeafBlock::new([PrimRef { shape: 0, index: 0 }; 4], [Lane::Empty, Lane::Other, Lane::Empty, Lane::Empty]);
        assert!(block.intersect(&Ray4::new(&ray), f32::INFINITY).is_none());
        assert_eq!(block.others(), 0b10);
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
