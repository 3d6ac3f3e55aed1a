//! Mitsuba 3's `projector`: a texture projected through a perspective frustum from a point.

use super::{EmissionSample, LightSample};
use crate::math::{Frame, PI, Ray, Rgb, Vec2, Vec3};
use crate::spectral::wavelengths::Wavelengths;
use crate::texture::{TexPoint, Texture};

/// A point light that projects `irradiance` like a slide projector: the texture covers the
/// frustum of a perspective camera with horizontal field of view `x_fov` and the texture's
/// aspect ratio; a surface facing the light one unit in front of it receives `scale ·
/// irradiance` (Mitsuba: intensity `π · scale · t(uv) / cos³θ` towards the texel at `uv`).
#[derive(Clone, Debug)]
pub struct ProjectorLight {
    pub position: Vec3,
    /// Frame whose `z` is the view axis; `x`, `y` are the light's local axes (`uv` grows
    /// towards −x and −y, as Mitsuba's cameras).
    pub frame: Frame,
    /// The irradiance; in a scene loaded for spectral transport a [`Texture::Spectral`] as light.
    pub irradiance: Texture,
    pub scale: f32,
    /// `tan(x_fov / 2)`.
    tan_x: f32,
    /// Width over height of the texture.
    aspect: f32,
}

impl ProjectorLight {
    /// A projector; `x_fov` in radians (in `(0, π)`), `aspect` the texture's width over height.
    pub fn new(position: Vec3, frame: Frame, irradiance: Texture, scale: f32, x_fov: f32, aspect: f32) -> Self {
        ProjectorLight { position, frame, irradiance, scale, tan_x: (0.5 * x_fov).tan(), aspect: aspect.max(1e-6) }
    }

    /// Area of the image rectangle at unit distance.
    #[inline]
    fn plane_area(&self) -> f32 {
        4.0 * self.tan_x * self.tan_x / self.aspect
    }

    /// Texture coordinates of the local direction `d` (`None` outside the frustum).
    #[inline]
    fn uv(&self, d: Vec3) -> Option<Vec2> {
        if d.z <= 0.0 {
            return None;
        }
        let u = 0.5 - 0.5 * d.x / (d.z * self.tan_x);
        let v = 0.5 - 0.5 * self.aspect * d.y / (d.z * self.tan_x);
        ((0.0..=1.0).contains(&u) && (0.0..=1.0).contains(&v)).then_some(Vec2::new(u, v))
    }

    /// The irradiance at the wavelengths `wl` at texture coordinates `uv`. Cost: one texture
    /// lookup.
    #[inline]
    fn irradiance_at(&self, uv: Vec2, wl: Wavelengths) -> Rgb {
        self.irradiance.eval(TexPoint::at(uv, wl))
    }

    /// Radiant intensity at the wavelengths `wl` towards the unit local direction `d`. Cost:
    /// one texture lookup.
    #[inline]
    pub fn intensity(&self, d: Vec3, wl: Wavelengths) -> Rgb {
        match self.uv(d) {
            Some(uv) => self.irradiance_at(uv, wl) * (PI * self.scale / (d.z * d.z * d.z)),
            None => Rgb::BLACK,
        }
    }

    pub(super) fn sample_li(&self, p: Vec3, wl: Wavelengths) -> Option<LightSample> {
        super::point::sample_positional(self.position, &self.frame, p, |local| self.intensity(local, wl))
    }

    /// A direction through a uniformly chosen point of the image (Mitsuba samples by the
    /// texture's density; both carry the same power).
    pub(super) fn sample_le(&self, u: Vec2, wl: Wavelengths) -> Option<EmissionSample> {
        let x = (1.0 - 2.0 * u.x) * self.tan_x;
        let y = (1.0 - 2.0 * u.y) * self.tan_x / self.aspect;
        let local = Vec3::new(x, y, 1.0).normalize_or_zero();
        if local == Vec3::ZERO {
            return None;
        }
        let weight = self.irradiance_at(u, wl) * (PI * self.scale * self.plane_area());
        Some(EmissionSample { ray: Ray::new(self.position, self.frame.to_world(local)), n: Vec3::ZERO, weight })
    }

    /// Density per unit solid angle of [`ProjectorLight::sample_le`] emitting along world `d`:
    /// uniform over the image rectangle at unit distance, `1 / (area · cos³θ)`.
    pub(super) fn pdf_dir(&self, d: Vec3) -> f32 {
        let local = self.frame.to_local(d);
        match self.uv(local) {
            Some(_) => 1.0 / (self.plane_area() * local.z * local.z * local.z),
            None => 0.0,
        }
    }

    pub(super) fn power(&self) -> Rgb {
        self.irradiance.mean() * (PI * self.scale * self.plane_area())
    }
}
