//! Vectors, rays, bounding boxes, frames, colours and sampling warps.
//!
//! Everything here is small, `Copy` and allocation-free; the renderer's hot loops are built from it.

mod aabb;
mod alias;
mod distribution;
mod frame;
mod motion;
mod rgb;
mod transform;
pub mod warp;

pub use aabb::Aabb;
pub use alias::AliasTable;
pub use distribution::{Distribution1D, Distribution2D};
pub use frame::Frame;
pub use glam::{Mat3, Mat4, Quat, UVec2, Vec2, Vec3, Vec3A, Vec4};
pub use motion::{BOUND_STEPS, Motion, MotionError};
pub use rgb::Rgb;
pub use transform::Transform;

/// π as f32.
pub const PI: f32 = std::f32::consts::PI;
/// 1/π.
pub const INV_PI: f32 = std::f32::consts::FRAC_1_PI;
/// 1/(2π).
pub const INV_2PI: f32 = 0.5 * std::f32::consts::FRAC_1_PI;
/// 1/(4π).
pub const INV_4PI: f32 = 0.25 * std::f32::consts::FRAC_1_PI;

/// A ray `o + t·d` for `t` in `[t_min, t_max]`, at the scene time `time` (what animated
/// objects it meets are placed at; 0 unless a shutter is open). `d` need not be normalised,
/// but every ray the renderer spawns is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub o: Vec3,
    pub d: Vec3,
    pub t_min: f32,
    pub t_max: f32,
    pub time: f32,
}

impl Ray {
    /// A ray from `o` along `d` with an unbounded far end, at time 0.
    #[inline]
    pub fn new(o: Vec3, d: Vec3) -> Self {
        Ray { o, d, t_min: 0.0, t_max: f32::INFINITY, time: 0.0 }
    }

    /// A ray limited to `[t_min, t_max]`, at time 0.
    #[inline]
    pub fn bounded(o: Vec3, d: Vec3, t_min: f32, t_max: f32) -> Self {
        Ray { o, d, t_min, t_max, time: 0.0 }
    }

    /// The same ray at scene time `time`.
    #[inline]
    pub fn at_time(self, time: f32) -> Self {
        Ray { time, ..self }
    }

    /// The point at parameter `t`.
    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.o + self.d * t
    }
}

/// Offsets a ray origin off a surface along its geometric normal, on the side `w` leaves to,
/// so that the new ray does not hit the surface it starts on. The offset scales with the
/// magnitude of the position (float error grows with it).
#[inline]
pub fn offset_ray_origin(p: Vec3, ng: Vec3, w: Vec3) -> Vec3 {
    let scale = 1e-4 * (1.0 + p.abs().max_element());
    let offset = ng * scale;
    if ng.dot(w) < 0.0 { p - offset } else { p + offset }
}

/// `x.floor() as i32` without the call to `floorf` that the x86-64 baseline (no SSE4.1, so no
/// rounding instruction) makes of `floor`: the same value for every input, NaN and
/// out-of-range ones included. Cost: two conversions and a comparison.
#[inline(always)]
pub fn floor_to_i32(x: f32) -> i32 {
    let i = x as i32;
    i.saturating_sub(((i as f32) > x) as i32)
}

/// `x.floor()` without the call to `floorf` (see [`floor_to_i32`]): bit for bit the same for
/// every input, the sign of zero and NaN included (a float of magnitude 2²³ or more is an
/// integer already).
#[inline(always)]
pub fn floor_f32(x: f32) -> f32 {
    if x.abs() < 8_388_608.0 { (floor_to_i32(x) as f32).copysign(x) } else { x }
}

/// Square of `x`.
#[inline]
pub fn sqr(x: f32) -> f32 {
    x * x
}

/// `sqrt(max(x, 0))`: a square root that never yields NaN for slightly negative round-off.
#[inline]
pub fn safe_sqrt(x: f32) -> f32 {
    x.max(0.0).sqrt()
}

/// Reflects `w` about the normal `n` (both pointing away from the surface).
#[inline]
pub fn reflect(w: Vec3, n: Vec3) -> Vec3 {
    2.0 * w.dot(n) * n - w
}

/// Builds an arbitrary unit vector orthogonal to the unit vector `n`.
#[inline]
pub fn any_orthogonal(n: Vec3) -> Vec3 {
    Frame::from_z(n).x
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The integer floors are `floor`, bit for bit, on special values and random ones across
    /// scales.
    #[test]
    fn floors_without_floorf_are_floor() {
        let mut rng = crate::sampler::Pcg32::new(1, 2);
        let special = [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            -1e-30,
            8_388_607.5,
            -8_388_607.5,
            8_388_608.0,
            3e9,
            -3e9,
            f32::MAX,
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
        ];
        let random = (0..20_000).map(|i| (rng.next_f32() - 0.5) * 10f32.powi(i % 12 - 3));
        for x in special.into_iter().chain(random) {
            assert_eq!(floor_to_i32(x), x.floor() as i32, "{x}");
            assert_eq!(floor_f32(x).to_bits(), x.floor().to_bits(), "{x}");
        }
    }
}
