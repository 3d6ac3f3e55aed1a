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
