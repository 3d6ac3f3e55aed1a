use crate::math::{Aabb, INV_2PI, PI, Transform, Vec2, Vec3};

use super::PositionSample;

/// An analytic open cylinder (Mitsuba's `cylinder`): in its local space the unit-radius tube
/// x² + y² = 1 for 0 ≤ z ≤ 1, without caps, normals pointing away from the axis, placed by
/// `to_world` (which includes Mitsuba's `p0`, `p1` and `radius`). Texture coordinates are
/// `(φ/2π, z)`. As in Mitsuba, the area is `2π r l` with `r` and `l` the lengths of the local
/// x and z axes in world space, and points are sampled uniformly in `(φ, z)`, which is
/// uniform in area unless `to_world` stretches the cross-section into an ellipse.
#[derive(Clone, Debug)]
pub struct Cylinder {
    pub to_world: Transform,
    area: f32,
}

impl Cylinder {
    /// A cylinder placed by `to_world`; `None` when the transform collapses it.
    pub fn new(to_world: Transform) -> Option<Cylinder> {
        let r = to_world.vector(Vec3::X).length();
        let l = to_world.vector(Vec3::Z).length();
        let area = 2.0 * PI * r * l;
        (area > 0.0 && area.is_finite()).then_some(Cylinder { to_world, area })
    }

    /// Mitsuba's parameters: the axis from `p0` to `p1` and the radius, then `to_world`.
    pub fn from_axis(p0: Vec3, p1: Vec3, radius: f32, to_world: &Transform) -> Option<Cylinder> {
        let axis = p1 - p0;
        let len = axis.length();
        if !(len > 0.0 && radius > 0.0) {
            return None;
        }
        let frame = crate::math::Frame::from_z(axis / len);
        let local = crate::math::Mat4::from_cols(
            (frame.x * radius).extend(0.0),
            (frame.y * radius).extend(0.0),
            axis.extend(0.0),
            p0.extend(1.0),
        );
        Cylinder::new(Transform::new(to_world.m * local)?)
    }

    /// Surface area.
    pub fn area(&self) -> f32 {
        self.area
    }

    /// Bounding box of the transformed local box [−1, 1]² × [0, 1].
    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for i in 0..8 {
            let c = Vec3::new(
                if i & 1 == 0 { -1.0 } else { 1.0 },
                if i & 2 == 0 { -1.0 } else { 1.0 },
                if i & 4 == 0 { 0.0 } else { 1.0 },
            );
            b.grow(self.to_world.point(c));
        }
        b
    }

    /// The nearer hit in `(t_min, t_max)` of the ray `o + t d` (world space), or `+inf`. Solved
    /// in local space in double precision (the ray parameter is the same there: the map is
    /// affine and `d` is not renormalised).
    pub fn intersect(&self, o: Vec3, d: Vec3, t_min: f32, t_max: f32) -> f32 {
        let lo = self.to_world.inv.transform_point3(o).as_dvec3();
        let ld = self.to_world.inv.transform_vector3(d).as_dvec3();
        let a = ld.x * ld.x + ld.y * ld.y;
        if !(a > 0.0) {
            return f32::INFINITY;
        }
        let b = lo.x * ld.x + lo.y * ld.y;
        let c = lo.x * lo.x + lo.y * lo.y - 1.0;
        let disc = b * b - a * c;
        if disc < 0.0 {
            return f32::INFINITY;
        }
        // numerically stable roots
        let q = -(b + b.signum() * disc.sqrt());
        let (mut t0, mut t1) = if q == 0.0 { (0.0, 0.0) } else { (q / a, c / q) };
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        for t in [t0, t1] {
            let tf = t as f32;
            if tf > t_min && tf < t_max {
                let z = lo.z + t * ld.z;
                if (0.0..=1.0).contains(&z) {
                    return tf;
                }
            }
        }
        f32::INFINITY
    }

    /// Outward normal, texture coordinates `(φ/2π, z)` and the tangents ∂p/∂u, ∂p/∂v at the
    /// surface point `p`.
    pub fn shading(&self, p: Vec3) -> (Vec3, Vec2, Vec3, Vec3) {
        let l = self.to_world.inv.transform_point3(p);
        let mut phi = l.y.atan2(l.x);
        if phi < 0.0 {
            phi += 2.0 * PI;
        }
        let n = self.to_world.normal(Vec3::new(l.x, l.y, 0.0)).normalize_or_zero();
        let dpdu = self.to_world.vector(Vec3::new(-l.y, l.x, 0.0) * (2.0 * PI));
        let dpdv = self.to_world.vector(Vec3::Z);
        (n, Vec2::new(phi * INV_2PI, l.z), dpdu, dpdv)
    }

    /// A point uniform in `(φ, z)` (uniform in area for a round cross-section).
    pub fn sample_position(&self, u: Vec2) -> PositionSample {
        let phi = 2.0 * PI * u.y;
        let p = self.to_world.point(Vec3::new(phi.cos(), phi.sin(), u.x));
        let (n, uv, ..) = self.shading(p);
        PositionSample { p, n, uv, pdf: 1.0 / self.area }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Ray;

    #[test]
    fn rays_hit_the_open_tube_only() {
        let c = Cylinder::from_axis(Vec3::ZERO, Vec3::new(0.0, 0.0, 2.0), 0.5, &Transform::IDENTITY).unwrap();
        assert!((c.area() - 2.0 * PI * 0.5 * 2.0).abs() < 1e-5);
        // from outside, through the side
        let r = Ray::new(Vec3::new(-3.0, 0.0, 1.0), Vec3::X);
        let t = c.intersect(r.o, r.d, r.t_min, r.t_max);
        assert!((t - 2.5).abs() < 1e-5, "{t}");
        let (n, uv, ..) = c.shading(r.at(t));
        assert!((n + Vec3::X).length() < 1e-5 && (uv.y - 0.5).abs() < 1e-5 && (uv.x - 0.5).abs() < 1e-5);
        // along the axis: the ends are open
        let r = Ray::new(Vec3::new(0.0, 0.0, -1.0), Vec3::Z);
        assert_eq!(c.intersect(r.o, r.d, r.t_min, r.t_max), f32::INFINITY);
        // from inside: the far wall
        let r = Ray::new(Vec3::new(0.0, 0.0, 1.0), Vec3::Y);
        assert!((c.intersect(r.o, r.d, 0.0, f32::INFINITY) - 0.5).abs() < 1e-5);
        // above the top
        let r = Ray::new(Vec3::new(-3.0, 0.0, 2.1), Vec3::X);
        assert_eq!(c.intersect(r.o, r.d, r.t_min, r.t_max), f32::INFINITY);
    }

    #[test]
    fn samples_lie_on_the_surface() {
        let m = crate::math::Mat4::from_rotation_x(0.7);
        let c =
            Cylinder::from_axis(Vec3::new(1.0, 0.0, 0.0), Vec3::new(1.0, 3.0, 0.0), 0.25, &Transform::new(m).unwrap())
                .unwrap();
        let mut rng = crate::sampler::Pcg32::new(1, 2);
        for _ in 0..100 {
            let ps = c.sample_position(rng.next_vec2());
            let l = c.to_world.inv.transform_point3(ps.p);
            assert!(((l.x * l.x + l.y * l.y) - 1.0).abs() < 1e-4 && (-1e-5..=1.0 + 1e-5).contains(&l.z));
            let (n, ..) = c.shading(ps.p);
            assert!((n - ps.n).length() < 1e-5);
        }
    }
}
