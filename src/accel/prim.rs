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

    /// A sphere's centre and radius, `None` for other shapes and for references that name no
    /// shape.
    pub fn sphere(&self, shapes: &[Shape]) -> Option<(Vec3A, f32)> {
        match shapes.get(self.shape as usize).map(|s| &s.geometry) {
            Some(ShapeGeometry::Sphere(s)) => Some((s.center.into(), s.radius)),
            _ => None,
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
    /// A sphere's centre and radius.
    Sphere(Vec3A, f32),
    /// A primitive tested on its own (analytic shape, instance).
    Other,
    /// Nothing (padding of a leaf's last block).
    Empty,
}

/// Four primitives of a BVH leaf: their references, and their triangles as structure of
/// arrays (the three vertices, one SIMD lane per triangle), tested together
/// by [`LeafBlock::intersect`]. A lane that holds another kind of primitive has a NaN first
/// vertex ([`LeafBlock::others`]); an empty lane a degenerate triangle no ray hits. A sphere's
/// lane holds its radius as the first vertex's y and its centre as the second vertex, so that
/// a block's spheres are tested together too ([`LeafBlock::sphere_hits`]). The
/// references sit beside the vertices so that a hit's reference is read from memory already
/// fetched, and the triangles' vertex indices after them, so that shading a hit (which reads
/// vertex normals by index) need not first wait for the mesh's index array. Memory: 224 bytes.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
pub struct LeafBlock {
    /// The three vertices, each as x, y and z over the four lanes.
    v: [[Vec4; 3]; 3],
    /// The primitives of the four lanes (empty lanes hold the caller's padding reference).
    pub prims: [PrimRef; 4],
    /// The triangles' vertex indices, for shading a hit.
    vertices: [[u32; 3]; 4],
}

/// The per-ray part of the watertight triangle test (Woop, Benthin & Wald 2013): the axes
/// permuted so that `kz` is the direction's largest, and the shear that turns the direction
/// into `+z` there. A triangle is then tested in 2D by the signs of its three edge functions,
/// which two triangles sharing an edge compute from the same sheared vertices with opposite
/// signs exactly, so a ray through the edge is inside one of them.
#[derive(Clone, Copy, Debug)]
struct Shear {
    k: [usize; 3],
    origin: [f32; 3],
    s: [f32; 3],
}

impl Shear {
    #[inline(always)]
    fn new(o: [f32; 3], d: [f32; 3]) -> Shear {
        let (ax, ay, az) = (d[0].abs(), d[1].abs(), d[2].abs());
        let kz = if ax > ay {
            if ax > az { 0 } else { 2 }
        } else if ay > az {
            1
        } else {
            2
        };
        // one arm per permutation, so that each reads the ray's coordinates at constant
        // indices rather than through memory
        #[inline(always)]
        fn permuted(o: [f32; 3], d: [f32; 3], [kx, ky, kz]: [usize; 3]) -> Shear {
            let sz = 1.0 / d[kz];
            Shear { k: [kx, ky, kz], origin: [o[kx], o[ky], o[kz]], s: [-d[kx] * sz, -d[ky] * sz, sz] }
        }
        match kz {
            0 => permuted(o, d, [1, 2, 0]),
            1 => permuted(o, d, [2, 0, 1]),
            _ => permuted(o, d, [0, 1, 2]),
        }
    }
}

/// A ray as [`LeafBlock::intersect`] takes it: its [`Shear`] with each value in every lane.
#[derive(Clone, Copy, Debug)]
pub struct Ray4 {
    k: [usize; 3],
    origin: [Vec4; 3],
    s: [Vec4; 3],
    t_min: Vec4,
}

impl Ray4 {
    #[inline(always)]
    pub fn new(ray: &Ray) -> Ray4 {
        let sh = Shear::new(ray.o.to_array(), ray.d.to_array());
        Ray4 { k: sh.k, origin: sh.origin.map(Vec4::splat), s: sh.s.map(Vec4::splat), t_min: Vec4::splat(ray.t_min) }
    }
}

impl LeafBlock {
    /// The block of four primitives and what their lanes hold.
    pub fn new(prims: [PrimRef; 4], lanes: [Lane; 4]) -> LeafBlock {
        let mut t = LeafBlock { v: [[Vec4::ZERO; 3]; 3], prims, vertices: [[0; 3]; 4] };
        for (i, lane) in lanes.iter().enumerate() {
            match lane {
                Lane::Triangle(corners, vertices) => {
                    t.vertices[i] = *vertices;
                    for (v, corner) in t.v.iter_mut().zip(corners) {
                        for k in 0..3 {
                            v[k][i] = corner[k];
                        }
                    }
                }
                Lane::Sphere(centre, radius) => {
                    t.v[0][0][i] = f32::NAN;
                    t.v[0][1][i] = *radius;
                    for k in 0..3 {
                        t.v[1][k][i] = centre[k];
                    }
                }
                Lane::Other => t.v[0][0][i] = f32::NAN,
                Lane::Empty => {}
            }
        }
        t
    }

    /// The triangle in `lane` as a hit record carries it (zero for a lane of another kind).
    #[inline]
    pub fn triangle(&self, lane: usize) -> HitTriangle {
        // (written out: `map` over the vertices is compiled to an out-of-line call here)
        let vertex = |v: &[Vec4; 3]| Vec3::new(v[0][lane], v[1][lane], v[2][lane]);
        let (a, b, c) = (vertex(&self.v[0]), vertex(&self.v[1]), vertex(&self.v[2]));
        HitTriangle { vertices: self.vertices[lane], edges: [b - a, c - a] }
    }

    /// Bit mask of the lanes that hold primitives other than triangles.
    #[inline(always)]
    pub fn others(&self) -> u32 {
        self.v[0][0].is_nan_mask().bitmask()
    }

    /// Bit mask of the lanes that hold spheres of positive radius (the others of
    /// [`LeafBlock::others`] are tested one by one).
    #[inline(always)]
    pub fn spheres(&self) -> u32 {
        self.v[0][1].cmpgt(Vec4::ZERO).bitmask() & self.others()
    }

    /// The sphere test of [`PrimRef::intersect`] on all four lanes at once, as if each held a
    /// sphere (meaningful in the lanes of [`LeafBlock::spheres`]): the bit mask of the lanes hit
    /// within `(ray.t_min, t_max)` and their distances. The same operations in the same order
    /// as the one-sphere test, lane by lane, so the two give the same bits.
    #[inline(always)]
    pub fn sphere_hits(&self, ray: &Ray, t_max: f32) -> (u32, Vec4) {
        let [ox, oy, oz] = ray.o.to_array().map(Vec4::splat);
        let [dx, dy, dz] = ray.d.to_array().map(Vec4::splat);
        let [cx, cy, cz] = self.v[1];
        let radius = self.v[0][1];
        let (fx, fy, fz) = (ox - cx, oy - cy, oz - cz);
        let a = dx * dx + dy * dy + dz * dz;
        let b = -(fx * dx + fy * dy + fz * dz);
        let s = b / a;
        let (lx, ly, lz) = (fx + s * dx, fy + s * dy, fz + s * dz);
        let r2 = radius * radius;
        let disc = r2 - (lx * lx + ly * ly + lz * lz);
        let q = b + Vec4::ONE.copysign(b) * (a * disc).sqrt();
        let q_zero = q.cmpeq(Vec4::ZERO);
        let t0 = Vec4::select(q_zero, Vec4::ZERO, q / a);
        let t1 = Vec4::select(q_zero, Vec4::ZERO, (fx * fx + fy * fy + fz * fz - r2) / q);
        let swap = t0.cmpgt(t1);
        let (near, far) = (Vec4::select(swap, t1, t0), Vec4::select(swap, t0, t1));
        let (t_min, t_max) = (Vec4::splat(ray.t_min), Vec4::splat(t_max));
        let near_in = near.cmpgt(t_min) & near.cmplt(t_max);
        let far_in = far.cmpgt(t_min) & far.cmplt(t_max);
        let t = Vec4::select(near_in, near, Vec4::select(far_in, far, Vec4::INFINITY));
        let hit = !disc.cmplt(Vec4::ZERO) & (near_in | far_in);
        (hit.bitmask(), t)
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

    /// The watertight test ([`Shear`]) on the four triangles: the bit mask of the lanes hit
    /// within `(t_min, t_max)`, and per lane the distance and barycentrics `(b1, b2)`. The
    /// same arithmetic as the one-triangle test, lane by lane, so the two give the same bits.
    #[inline(always)]
    fn hits(&self, r: &Ray4, t_max: f32) -> (u32, Vec4, Vec4, Vec4) {
        let [kx, ky, kz] = r.k;
        let [sx, sy, sz] = r.s;
        // the vertices relative to the origin, sheared: (x, y) in the plane across the ray
        let sheared = |v: &[Vec4; 3]| {
            let (x, y, z) = (v[kx] - r.origin[0], v[ky] - r.origin[1], v[kz] - r.origin[2]);
            (x + sx * z, y + sy * z, sz * z)
        };
        let (ax, ay, az) = sheared(&self.v[0]);
        let (bx, by, bz) = sheared(&self.v[1]);
        let (cx, cy, cz) = sheared(&self.v[2]);
        let u = cx * by - cy * bx;
        let v = ax * cy - ay * cx;
        let w = bx * ay - by * ax;
        let zero = Vec4::ZERO;
        let mixed = (u.cmplt(zero) | v.cmplt(zero) | w.cmplt(zero)) & (u.cmpgt(zero) | v.cmpgt(zero) | w.cmpgt(zero));
        let det = u + v + w;
        let inv = Vec4::ONE / det;
        let t = (u * az + v * bz + w * cz) * inv;
        let ok: BVec4A = !mixed & det.cmpne(zero) & t.cmpgt(r.t_min) & t.cmplt(Vec4::splat(t_max));
        (ok.bitmask(), t, v * inv, w * inv)
    }
}

/// The watertight test ([`Shear`]) on one triangle, with [`LeafBlock`]'s arithmetic.
#[inline]
fn triangle(v0: Vec3A, v1: Vec3A, v2: Vec3A, r: &TestRay) -> (f32, Vec2) {
    let sh = Shear::new(r.origin.to_array(), r.direction.to_array());
    let [kx, ky, kz] = sh.k;
    let [sx, sy, sz] = sh.s;
    let sheared = |p: Vec3A| {
        let (x, y, z) = (p[kx] - sh.origin[0], p[ky] - sh.origin[1], p[kz] - sh.origin[2]);
        (x + sx * z, y + sy * z, sz * z)
    };
    let (ax, ay, az) = sheared(v0);
    let (bx, by, bz) = sheared(v1);
    let (cx, cy, cz) = sheared(v2);
    let u = cx * by - cy * bx;
    let v = ax * cy - ay * cx;
    let w = bx * ay - by * ax;
    if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
        return MISS;
    }
    let det = u + v + w;
    if det == 0.0 {
        return MISS;
    }
    let inv = 1.0 / det;
    let t = (u * az + v * bz + w * cz) * inv;
    if t > r.tmin && t < r.tmax { (t, Vec2::new(v * inv, w * inv)) } else { MISS }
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

    /// Each lane of a block gives exactly what the one-triangle test gives, and the nearest lane
    /// wins.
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
                    // the same bits
                    assert_eq!(t.to_bits(), nearest.1.0.to_bits(), "{t} vs {:?}", nearest);
                    assert_eq!(single[lane], (t, b));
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

    /// Each sphere lane of a block gives exactly what the one-sphere test gives (distance bits,
    /// hit or miss), for rays from outside and inside, tangent and behind, with intervals that
    /// end before, inside and beyond the spheres; lanes of other kinds are not spheres.
    #[test]
    fn four_lane_sphere_test_agrees_with_one_sphere_test() {
        let mut rng = crate::sampler::Pcg32::new(7, 3);
        let mut v = || Vec3A::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - 1.0;
        let (mut hits, mut inside) = (0, 0);
        for i in 0..20_000 {
            let spheres: Vec<(Vec3A, f32)> = (0..4).map(|_| (v(), v().x.abs() + 0.05)).collect();
            let o = v() * if i % 4 == 0 { 0.5 } else { 3.0 };
            let d = (v() - o * 0.3).normalize();
            let t_max = match i % 3 {
                0 => f32::INFINITY,
                1 => v().x.abs() * 4.0,
                _ => 0.5,
            };
            let ray = Ray::bounded(o.into(), d.into(), if i % 5 == 0 { 0.0 } else { 1e-4 }, f32::INFINITY);
            let block = LeafBlock::new(
                [PrimRef { shape: 0, index: 0 }; 4],
                [0, 1, 2, 3].map(|i| Lane::Sphere(spheres[i].0, spheres[i].1)),
            );
            assert_eq!(block.spheres(), 0b1111);
            assert!(block.intersect(&Ray4::new(&ray), t_max).is_none(), "a sphere lane is no triangle");
            let (mask, t) = block.sphere_hits(&ray, t_max);
            let tr = TestRay { origin: o, direction: d, tmin: ray.t_min, tmax: t_max };
            for (lane, &(c, r)) in spheres.iter().enumerate() {
                let (t1, local) = sphere(c, r, &tr);
                assert_eq!(local, Vec2::ZERO);
                assert_eq!(mask & (1 << lane) != 0, t1 < t_max, "lane {lane} of {spheres:?}, {ray:?}");
                if t1 < t_max {
                    assert_eq!(t[lane].to_bits(), t1.to_bits(), "lane {lane}: {} vs {t1}", t[lane]);
                    hits += 1;
                    inside += ((o - c).length() < r) as u32;
                }
            }
        }
        assert!(hits > 5_000 && inside > 500, "{hits} hits, {inside} from inside");
        let block = LeafBlock::new(
            [PrimRef { shape: 0, index: 0 }; 4],
            [Lane::Sphere(Vec3A::ZERO, 1.0), Lane::Other, Lane::Empty, Lane::Sphere(Vec3A::ONE, 0.0)],
        );
        // a sphere of zero radius is left to the one-by-one test, as other shapes are
        assert_eq!((block.spheres(), block.others()), (0b0001, 0b1011));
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
