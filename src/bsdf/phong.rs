//! Mitsuba 0.6's `phong`: a Lambertian lobe plus the normalised (energy-bounded) Phong lobe of
//! Lafortune & Willems (1994) around the mirror direction, on the front side only:
//!
//! `f·cos θo = [ρd/π + ρs·(n + 2)/(2π)·cosⁿα]·cos θo`, with `α` the angle between `wo` and the
//! mirror reflection of `wi`.
//!
//! Sampling picks the Phong lobe with probability `avg(ρs)/(avg(ρd) + avg(ρs))` (over the
//! textures' means, as Mitsuba 0.6 does) and then `cos α = u^(1/(n+1))` around the mirror
//! direction, or the cosine-weighted hemisphere; the weight is the BSDF over the mixture's
//! density. The lobe is not energy conserving beyond `ρd + ρs ≤ 1`, as in Mitsuba (the builder
//! warns). For photon mapping the Lambertian lobe is the diffuse part and the Phong lobe the
//! rest, whose caustic weight is that of a microfacet roughness `α = √(2/(n + 2))` (the Phong
//! exponent a Beckmann lobe of that roughness matches). Cost: O(1), one `powf` per evaluation.

use super::parts::caustic_weight;
use super::{BsdfSample, Lobes, TransportMode};
use crate::math::{Frame, INV_2PI, INV_PI, Rgb, Vec2, Vec3, warp};
use crate::texture::{TexPoint, Texture};

/// Mitsuba 0.6's `phong` (see the module).
#[derive(Clone, Debug)]
pub struct Phong {
    pub diffuse_reflectance: Texture,
    pub specular_reflectance: Texture,
    /// The Phong exponent `n` (a texture's first channel).
    pub exponent: Texture,
    /// Probability of sampling the Phong lobe.
    specular_weight: f32,
}

impl Phong {
    /// The BSDF; the lobe choice weighs the textures' means.
    pub fn new(diffuse_reflectance: Texture, specular_reflectance: Texture, exponent: Texture) -> Phong {
        let (d, s) = (diffuse_reflectance.mean().mean(), specular_reflectance.mean().mean());
        let specular_weight = if d + s > 0.0 { (s / (d + s)).clamp(0.0, 1.0) } else { 0.0 };
        Phong { diffuse_reflectance, specular_reflectance, exponent, specular_weight }
    }

    fn n(&self, uv: TexPoint) -> f32 {
        self.exponent.eval(uv).r.max(0.0)
    }

    /// `cos α` between `wo` and the mirror direction of `wi` (0 behind it).
    #[inline]
    fn cos_alpha(wi: Vec3, wo: Vec3) -> f32 {
        Vec3::new(-wi.x, -wi.y, wi.z).dot(wo).max(0.0)
    }

    /// The Phong lobe's value times `cos θo`.
    pub(super) fn eval_lobe(&self, uv: TexPoint, wi: Vec3, wo: Vec3) -> Rgb {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return Rgb::BLACK;
        }
        let n = self.n(uv);
        let c = Self::cos_alpha(wi, wo);
        if c <= 0.0 {
            return Rgb::BLACK;
        }
        self.specular_reflectance.eval(uv) * ((n + 2.0) * INV_2PI * c.powf(n) * wo.z)
    }

    /// The Lambertian lobe's value times `cos θo`.
    pub(super) fn eval_diffuse(&self, uv: TexPoint, wi: Vec3, wo: Vec3) -> Rgb {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return Rgb::BLACK;
        }
        self.diffuse_reflectance.eval(uv) * (INV_PI * wo.z)
    }

    /// Density of the Phong lobe's sampling alone.
    pub(super) fn pdf_lobe(&self, uv: TexPoint, wi: Vec3, wo: Vec3) -> f32 {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return 0.0;
        }
        let n = self.n(uv);
        (n + 1.0) * INV_2PI * Self::cos_alpha(wi, wo).powf(n)
    }

    /// A direction from the Phong lobe alone (`None` below the surface).
    fn sample_lobe_direction(&self, uv: TexPoint, wi: Vec3, u: Vec2) -> Option<Vec3> {
        let n = self.n(uv);
        let cos_a = u.x.powf(1.0 / (n + 1.0));
        let sin_a = (1.0 - cos_a * cos_a).max(0.0).sqrt();
        let phi = 2.0 * std::f32::consts::PI * u.y;
        let local = Vec3::new(sin_a * phi.cos(), sin_a * phi.sin(), cos_a);
        let wo = Frame::from_z(Vec3::new(-wi.x, -wi.y, wi.z)).to_world(local);
        (wo.z > 0.0).then_some(wo)
    }

    /// The Phong lobe sampled alone, weighted by its own density (the rest part).
    pub(super) fn sample_lobe(&self, uv: TexPoint, wi: Vec3, u: Vec2) -> Option<BsdfSample> {
        if wi.z <= 0.0 {
            return None;
        }
        let wo = self.sample_lobe_direction(uv, wi, u)?;
        let pdf = self.pdf_lobe(uv, wi, wo);
        (pdf > 0.0).then(|| BsdfSample { wo, weight: self.eval_lobe(uv, wi, wo) / pdf, pdf, eta: 1.0, delta: false })
    }

    pub(super) fn sample(&self, uv: TexPoint, wi: Vec3, u1: f32, u2: Vec2, _m: TransportMode) -> Option<BsdfSample> {
        if wi.z <= 0.0 {
            return None;
        }
        let wo = if u1 < self.specular_weight {
            self.sample_lobe_direction(uv, wi, u2)?
        } else {
            warp::square_to_cosine_hemisphere(u2)
        };
        let pdf = self.pdf(uv, wi, wo);
        if !(pdf > 0.0) {
            return None;
        }
        Some(BsdfSample {
            wo,
            weight: self.eval(uv, wi, wo, TransportMode::Radiance) / pdf,
            pdf,
            eta: 1.0,
            delta: false,
        })
    }

    /// Both lobes (the same in both transport modes: the BSDF is symmetric).
    pub(super) fn eval(&self, uv: TexPoint, wi: Vec3, wo: Vec3, _m: TransportMode) -> Rgb {
        self.eval_diffuse(uv, wi, wo) + self.eval_lobe(uv, wi, wo)
    }

    pub(super) fn pdf(&self, uv: TexPoint, wi: Vec3, wo: Vec3) -> f32 {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return 0.0;
        }
        let w = self.specular_weight;
        w * self.pdf_lobe(uv, wi, wo) + (1.0 - w) * warp::cosine_hemisphere_pdf(wo)
    }

    pub(super) fn lobes(&self) -> Lobes {
        Lobes { diffuse: true, glossy: true, ..Default::default() }
    }

    /// Probability that [`Phong::sample`] takes the Phong lobe (the rest part).
    pub(super) fn rest_probability(&self, wi: Vec3) -> f32 {
        if wi.z > 0.0 { self.specular_weight } else { 0.0 }
    }

    /// The caustic weight of the lobe's equivalent microfacet roughness, at the exponent's mean.
    pub(super) fn caustic_weight(&self) -> f32 {
        caustic_weight((2.0 / (self.exponent.mean().r.max(0.0) + 2.0)).sqrt())
    }
}
