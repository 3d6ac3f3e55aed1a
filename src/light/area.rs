use super::{EmissionSample, LightSample};
use crate::geometry::{Shape, SurfaceInteraction};
use crate::math::{Frame, PI, Ray, Rgb, Vec2, Vec3, offset_ray_origin, warp};
use crate::spectral::wavelengths::Wavelengths;
use crate::texture::{TexPoint, Texture};

/// A diffuse area light on a shape, emitting `radiance` from the side its normals face
/// (Mitsuba's `area`).
#[derive(Clone, Debug)]
pub struct AreaLight {
    /// Index of the shape in the scene.
    pub shape: u32,
    /// The radiance; in a scene loaded for spectral transport a [`Texture::Spectral`] as light.
    pub radiance: Texture,
}

impl AreaLight {
    /// Radiance at the wavelengths `wl` leaving the hit surface towards the ray's origin.
    /// Cost: one texture lookup.
    #[inline]
    pub fn eval(&self, si: &SurfaceInteraction, wl: Wavelengths) -> Rgb {
        if si.wi.dot(si.sh.z) <= 0.0 {
            return Rgb::BLACK;
        }
        self.radiance.eval(TexPoint { wavelengths: wl, ..si.uv })
    }

    /// Radiance at the wavelengths `wl` at texture coordinates `uv` of the light's shape.
    /// Cost: one texture lookup.
    #[inline]
    pub fn radiance_at(&self, uv: Vec2, wl: Wavelengths) -> Rgb {
        self.radiance.eval(TexPoint::at(uv, wl))
    }

    pub(super) fn sample_li(
        &self,
        shapes: &[Shape],
        p: Vec3,
        u: Vec2,
        u_pick: u64,
        wl: Wavelengths,
    ) -> Option<LightSample> {
        let shape = &shapes[self.shape as usize];
        let (ps, pdf) = shape.sample_direction(p, u, u_pick)?;
        let d = ps.p - p;
        let dist = d.length();
        if !(dist > 0.0) {
            return None;
        }
        let wi = d / dist;
        if ps.n.dot(-wi) <= 0.0 {
            return None;
        }
        Some(LightSample { wi, p: ps.p, dist, radiance: self.radiance_at(ps.uv, wl), pdf, delta: false, n: ps.n })
    }

    pub(super) fn sample_le(
        &self,
        shapes: &[Shape],
        u_pos: Vec2,
        u_dir: Vec2,
        u_pick: u64,
        wl: Wavelengths,
    ) -> Option<EmissionSample> {
        let shape = &shapes[self.shape as usize];
        let ps = shape.sample_position(u_pos, u_pick);
        if !(ps.pdf > 0.0) {
            return None;
        }
        let local = warp::square_to_cosine_hemisphere(u_dir);
        let d = Frame::from_z(ps.n).to_world(local);
        let o = offset_ray_origin(ps.p, ps.n, d);
        // Le·cos / (pdf_A · cos/π)
        let weight = self.radiance_at(ps.uv, wl) * (PI / ps.pdf);
        Some(EmissionSample { ray: Ray::new(o, d), n: ps.n, weight })
    }

    pub(super) fn power(&self, shapes: &[Shape]) -> Rgb {
        self.radiance.mean() * (PI * shapes[self.shape as usize].area())
    }
}
