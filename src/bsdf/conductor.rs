use super::fresnel::{fresnel_conductor, reflect_about, reflect_local};
use super::{AlphaTexture, BsdfSample, Lobes, Microfacet, TransportMode};
use crate::math::{Rgb, Vec2, Vec3};
use crate::texture::{TexPoint, Texture};

/// A smooth metal (Mitsuba's `conductor`): mirror reflection weighted by the conductor Fresnel
/// term. `eta = 0, k = 1` is a perfect mirror (`material="none"`).
#[derive(Clone, Debug)]
pub struct Conductor {
    pub eta: Rgb,
    pub k: Rgb,
    pub specular_reflectance: Texture,
    /// `eta` and `k` from textures (Mitsuba's textured forms; `eta`, `k` above are unused).
    pub ior_texture: Option<Box<IorTexture>>,
}

/// A conductor's complex index of refraction looked up per point.
#[derive(Clone, Debug)]
pub struct IorTexture {
    pub eta: Texture,
    pub k: Texture,
}

/// `(eta, k)` at `uv`. Cost: two texture lookups when textured.
#[inline]
fn ior_at(eta: Rgb, k: Rgb, t: &Option<Box<IorTexture>>, uv: TexPoint) -> (Rgb, Rgb) {
    match t {
        None => (eta, k),
        Some(t) => (t.eta.eval(uv), t.k.eval(uv)),
    }
}

impl Conductor {
    pub(super) fn sample(&self, uv: TexPoint, wi: Vec3, _u1: f32, _u2: Vec2, _m: TransportMode) -> Option<BsdfSample> {
        if wi.z <= 0.0 {
            return None;
        }
        let (eta, k) = ior_at(self.eta, self.k, &self.ior_texture, uv);
        let weight = self.specular_reflectance.eval(uv) * fresnel_conductor(wi.z, eta, k);
        Some(BsdfSample { wo: reflect_local(wi), weight, pdf: 1.0, eta: 1.0, delta: true })
    }

    pub(super) fn eval(&self, _uv: TexPoint, _wi: Vec3, _wo: Vec3, _m: TransportMode) -> Rgb {
        Rgb::BLACK
    }

    pub(super) fn pdf(&self, _uv: TexPoint, _wi: Vec3, _wo: Vec3) -> f32 {
        0.0
    }

    pub(super) fn lobes(&self) -> Lobes {
        Lobes { delta: true, ..Default::default() }
    }
}

/// A rough metal (Mitsuba's `roughconductor`): a microfacet BRDF with the conductor Fresnel term.
#[derive(Clone, Debug)]
pub struct RoughConductor {
    pub eta: Rgb,
    pub k: Rgb,
    /// The distribution (with textured roughness: its α are the textures' means).
    pub distribution: Microfacet,
    pub specular_reflectance: Texture,
    /// `eta` and `k` from textures (`eta`, `k` above are then unused).
    pub ior_texture: Option<Box<IorTexture>>,
    /// Roughness from textures (Mitsuba's textured `alpha`, `alpha_u`, `alpha_v`).
    pub alpha_texture: Option<Box<AlphaTexture>>,
}

impl RoughConductor {
    /// The distribution at `uv`. Cost: two texture lookups with textured roughness.
    #[inline]
    fn dist(&self, uv: TexPoint) -> Microfacet {
        match &self.alpha_texture {
            None => self.distribution,
            Some(t) => t.at(&self.distribution, uv),
        }
    }

    pub(super) fn sample(&self, uv: TexPoint, wi: Vec3, _u1: f32, u2: Vec2, _m: TransportMode) -> Option<BsdfSample> {
        if wi.z <= 0.0 {
            return None;
        }
        let d = &self.dist(uv);
        let (m, pdf_m) = d.sample(wi, u2);
        if !(pdf_m > 0.0) {
            return None;
        }
        let wo = reflect_about(wi, m);
        if wo.z <= 0.0 {
            return None;
        }
        let (eta, k) = ior_at(self.eta, self.k, &self.ior_texture, uv);
        let f = fresnel_conductor(wi.dot(m), eta, k);
        let normal_weight = if d.sample_visible { d.g1(wo, m) } else { d.g(wi, wo, m) * wi.dot(m) / (wi.z * m.z) };
        let weight = self.specular_reflectance.eval(uv) * f * normal_weight;
        let pdf = pdf_m / (4.0 * wo.dot(m));
        Some(BsdfSample { wo, weight, pdf, eta: 1.0, delta: false })
    }

    pub(super) fn eval(&self, uv: TexPoint, wi: Vec3, wo: Vec3, _m: TransportMode) -> Rgb {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return Rgb::BLACK;
        }
        let m = (wi + wo).normalize_or_zero();
        if m == Vec3::ZERO {
            return Rgb::BLACK;
        }
        let dist = self.dist(uv);
        let d = dist.d(m);
        let g = dist.g(wi, wo, m);
        let (eta, k) = ior_at(self.eta, self.k, &self.ior_texture, uv);
        let f = fresnel_conductor(wi.dot(m), eta, k);
        self.specular_reflectance.eval(uv) * f * (d * g / (4.0 * wi.z))
    }

    pub(super) fn pdf(&self, uv: TexPoint, wi: Vec3, wo: Vec3) -> f32 {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return 0.0;
        }
        let m = (wi + wo).normalize_or_zero();
        if m == Vec3::ZERO {
            return 0.0;
        }
        self.dist(uv).pdf(wi, m) / (4.0 * wo.dot(m))
    }

    pub(super) fn lobes(&self) -> Lobes {
        Lobes { glossy: true, ..Default::default() }
    }
}
