use crate::math::{Aabb, INV_2PI, PI, Transform, Vec2, Vec3, warp};

use super::PositionSample;

/// An analytic unit disk in the plane z = 0 with normal +z, placed by `to_world` (Mitsuba's
/// `disk`). Any affine `to_world` is allowed: area sampling stays uniform because the map is
/// linear on the plane.
#[derive(Clone, Debug)]
pub struct Disk {
    pub to_world: Transform,
    /// Unit world-space normal.
    pub normal: Vec3,
    area: f32,
}

impl Disk {
    /// A disk placed by `to_world`; `None` when the transform collapses it.
    pub fn new(to_world: Transform) -> Option<Disk> {
        let dx = to_world.vector(Vec3::X);
        let dy = to_world.vector(Vec3::Y);
        let area = PI * dx.cross(dy).length();
        let normal = to_world.normal(Vec3::Z).normalize_or_zero();
        (area > 0.0 && area.is_finite() && normal != Vec3::ZERO).then_some(Disk { to_world, normal, area })
    }

    /// Surface area.
    pub fn area(&self) -> f32 {
        self.area
    }

    /// Bounding box (of the transformed bounding square).
    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for (x, y) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            b.grow(self.to_world.point(Vec3::new(x, y, 0.0)));
        }
        b
    }

    /// Normal, texture coordinates `(r, φ/2π)` and the tangents ∂p/∂u, ∂p/∂v at local point
    /// `(x, y)`.
    pub fn shading(&self, local: Vec2) -> (Vec3, Vec2, Vec3, Vec3) {
        let r = local.length();
        let mut phi = local.y.atan2(local.x);
        if phi < 0.0 {
            phi += 2.0 * PI;
        }
        let dpdu = self.to_world.vector(if r > 0.0 { Vec3::new(local.x / r, local.y / r, 0.0) } else { Vec3::X });
        let dpdv = self.to_world.vector(Vec3::new(-local.y, local.x, 0.0) * (2.0 * PI));
        (self.normal, Vec2::new(r, phi * INV_2PI), dpdu, dpdv)
    }

    /// Uniform point on the disk.
    pub fn sample_position(&self, u: Vec2) -> PositionSample {
        let d = warp::square_to_disk_concentric(u);
        let p = self.to_world.point(Vec3::new(d.x, d.y, 0.0));
        let (n, uv, ..) = self.shading(d);
        PositionSample { p, n, uv, pdf: 1.0 / self.area }
    }
}
