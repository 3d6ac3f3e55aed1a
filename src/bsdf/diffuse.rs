use super::{BsdfSample, Lobes, TransportMode};
use crate::math::{INV_PI, Rgb, Vec2, Vec3, warp};
use crate::texture::{TexPoint, Texture};

/// Lambertian reflection on the front side (Mitsuba's `diffuse`).
#[derive(Clone, Debug)]
pub struct Diffuse {
    pub reflectance: Texture,
}

impl Diffuse {
    pub(super) fn sample(&self, uv: TexPoint, wi: Vec3, _u1: f32, u2: Vec2, _m: TransportMode) -> Option<BsdfSample> {
        if wi.z <= 0.0 {
            return None;
        }
        let wo = warp::square_to_cosine_hemisphere(u2);
        let pdf = warp::cosine_hemisphere_pdf(wo);
        if pdf <= 0.0 {
            return None;
        }
        Some(BsdfSample { wo, weight: self.reflectance.eval(uv), pdf, eta: 1.0, delta: false })
    }

    pub(super) fn eval(&self, uv: TexPoint, wi: Vec3, wo: Vec3, _m: TransportMode) -> Rgb {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return Rgb::BLACK;
        }
        self.reflectance.eval(uv) * (INV_PI * wo.z)
    }

    pub(super) fn pdf(&self, _uv: TexPoint, wi: Vec3, wo: Vec3) -> f32 {
        if wi.z <= 0.0 { 0.0 } else { warp::cosine_hemisphere_pdf(wo) }
    }

    pub(super) fn lobes(&self) -> Lobes {
        Lobes { diffuse: true, ..Default::default() }
    }
}
