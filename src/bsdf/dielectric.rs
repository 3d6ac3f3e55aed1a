use super::fresnel::{fresnel_dielectric, reflect_about, reflect_local, refract_about, refract_local};
use super::{AlphaTexture, BsdfSample, Lobes, Microfacet, TransportMode};
use crate::math::{Rgb, Vec2, Vec3};
use crate::texture::{TexPoint, Texture};

/// Radiance crossing into a medium with relative index `eta_it` is compressed by `1/η²`;
/// power (importance transport) is not.
#[inline]
fn radiance_scale(mode: TransportMode, eta_ti: f32) -> f32 {
    if mode == TransportMode::Radiance { eta_ti * eta_ti } else { 1.0 }
}

/// A smooth dielectric interface (Mitsuba's `dielectric`): Fresnel-weighted choice between
/// mirror reflection and Snell refraction, with total internal reflection.
#[derive(Clone, Debug)]
pub struct Dielectric {
    /// Interior over exterior index of refraction.
    pub eta: f32,
    pub specular_reflectance: Texture,
    pub specular_transmittance: Texture,
}

impl Dielectric {
    pub(super) fn sample(&self, uv: TexPoint, wi: Vec3, u1: f32, _u2: Vec2, mode: TransportMode) -> Option<BsdfSample> {
        if wi.z == 0.0 {
            return None;
        }
        let (r, cos_t, eta_it, eta_ti) = fresnel_dielectric(wi.z, self.eta);
        if u1 < r {
            let weight = self.specular_reflectance.eval(uv);
            Some(BsdfSample { wo: reflect_local(wi), weight, pdf: r, eta: 1.0, delta: true })
        } else {
            let wo = refract_local(wi, cos_t, eta_ti);
            let weight = self.specular_transmittance.eval(uv) * radiance_scale(mode, eta_ti);
            Some(BsdfSample { wo, weight, pdf: 1.0 - r, eta: eta_it, delta: true })
        }
    }

    pub(super) fn eval(&self, _uv: TexPoint, _wi: Vec3, _wo: Vec3, _m: TransportMode) -> Rgb {
        Rgb::BLACK
    }

    pub(super) fn pdf(&self, _uv: TexPoint, _wi: Vec3, _wo: Vec3) -> f32 {
        0.0
    }

    pub(super) fn lobes(&self) -> Lobes {
        Lobes { delta: true, transmission: true, ..Default::default() }
    }
}

/// An infinitely thin dielectric sheet (Mitsuba's `thindielectric`): internal reflections
/// summed in closed form, transmission without bending.
#[derive(Clone, Debug)]
pub struct ThinDielectric {
    pub eta: f32,
    pub specular_reflectance: Texture,
    pub specular_transmittance: Texture,
}

impl ThinDielectric {
    /// Reflectance of the sheet with its internal reflections summed, at `|cos θ|`.
    #[inline]
    fn sheet_reflectance(&self, cos: f32) -> f32 {
        let (mut r, ..) = fresnel_dielectric(cos, self.eta);
        if r < 1.0 {
            r += (1.0 - r) * (1.0 - r) * r / (1.0 - r * r);
        }
        r
    }

    /// The weight of light passing straight through (Mitsuba's `eval_null_transmission`).
    pub(super) fn null_transmission(&self, uv: TexPoint, wi: Vec3) -> Rgb {
        self.specular_transmittance.eval(uv) * (1.0 - self.sheet_reflectance(wi.z.abs()))
    }

    pub(super) fn sample(
        &self,
        uv: TexPoint,
        wi: Vec3,
        u1: f32,
        _u2: Vec2,
        _mode: TransportMode,
    ) -> Option<BsdfSample> {
        if wi.z == 0.0 {
            return None;
        }
        let r = self.sheet_reflectance(wi.z.abs());
        if u1 < r {
            Some(BsdfSample {
                wo: reflect_local(wi),
                weight: self.specular_reflectance.eval(uv),
                pdf: r,
                eta: 1.0,
                delta: true,
            })
        } else {
            Some(BsdfSample {
                wo: -wi,
                weight: self.specular_transmittance.eval(uv),
                pdf: 1.0 - r,
                eta: 1.0,
                delta: true,
            })
        }
    }

    pub(super) fn eval(&self, _uv: TexPoint, _wi: Vec3, _wo: Vec3, _m: TransportMode) -> Rgb {
        Rgb::BLACK
    }

    pub(super) fn pdf(&self, _uv: TexPoint, _wi: Vec3, _wo: Vec3) -> f32 {
        0.0
    }

    pub(super) fn lobes(&self) -> Lobes {
        Lobes { delta: true, transmission: true, ..Default::default() }
    }
}

/// A rough dielectric interface (Mitsuba's `roughdielectric`; Walter et al. 2007).
#[derive(Clone, Debug)]
pub struct RoughDielectric {
    pub eta: f32,
    /// The distribution (with textured roughness: its α are the textures' means).
    pub distribution: Microfacet,
    pub specular_reflectance: Texture,
    pub specular_transmittance: Texture,
    /// Roughness from textures (Mitsuba's textured `alpha`, `alpha_u`, `alpha_v`).
    pub alpha_texture: Option<Box<AlphaTexture>>,
}

impl RoughDielectric {
    /// The distribution at `uv`. Cost: two texture lookups with textured roughness.
    #[inline]
    fn dist(&self, uv: TexPoint) -> Microfacet {
        match &self.alpha_texture {
            None => self.distribution,
            Some(t) => t.at(&self.distribution, uv),
        }
    }

    /// The half vector of a pair, turned into the upper hemisphere, and whether it reflects.
    #[inline]
    fn half_vector(&self, wi: Vec3, wo: Vec3) -> Option<(Vec3, bool, f32)> {
        let reflect = wi.z * wo.z > 0.0;
        let eta_it = if wi.z > 0.0 { self.eta } else { 1.0 / self.eta };
        let m = (wi + wo * if reflect { 1.0 } else { eta_it }).normalize_or_zero();
        if m == Vec3::ZERO {
            return None;
        }
        let m = if m.z < 0.0 { -m } else { m };
        // the microfacet must face both directions from their own sides
        if wi.dot(m) * wi.z <= 0.0 || wo.dot(m) * wo.z <= 0.0 {
            return None;
        }
        Some((m, reflect, eta_it))
    }

    pub(super) fn sample(&self, uv: TexPoint, wi: Vec3, u1: f32, u2: Vec2, mode: TransportMode) -> Option<BsdfSample> {
        if wi.z == 0.0 {
            return None;
        }
        let wi_up = if wi.z < 0.0 { -wi } else { wi };
        let d = &self.dist(uv);
        let (m, pdf_m) = d.sample(wi_up, u2);
        // (sampling all normals can pick one that faces away from wi: no light goes that way)
        if !(pdf_m > 0.0) || wi_up.dot(m) <= 0.0 {
            return None;
        }
        let (f, cos_t, eta_it, eta_ti) = fresnel_dielectric(wi.dot(m), self.eta);
        // throughput of the normal sample: G1(wo) for visible sampling, else the full ratio
        let normal_weight = |wo: Vec3| {
            if d.sample_visible { d.g1(wo, m) } else { d.g(wi, wo, m) * wi.dot(m).abs() / (wi.z.abs() * m.z) }
        };
        if u1 < f {
            let wo = reflect_about(wi, m);
            if wo.z * wi.z <= 0.0 {
                return None;
            }
            let pdf = pdf_m * f / (4.0 * wo.dot(m).abs());
            let weight = self.specular_reflectance.eval(uv) * normal_weight(wo);
            Some(BsdfSample { wo, weight, pdf, eta: 1.0, delta: false })
        } else {
            let wo = refract_about(wi, m, cos_t, eta_ti).normalize_or_zero();
            if wo.z * wi.z >= 0.0 {
                return None;
            }
            let denom = wi.dot(m) + eta_it * wo.dot(m);
            let dwh_dwo = eta_it * eta_it * wo.dot(m).abs() / (denom * denom);
            let pdf = pdf_m * (1.0 - f) * dwh_dwo;
            let weight = self.specular_transmittance.eval(uv) * (normal_weight(wo) * radiance_scale(mode, eta_ti));
            Some(BsdfSample { wo, weight, pdf, eta: eta_it, delta: false })
        }
    }

    pub(super) fn eval(&self, uv: TexPoint, wi: Vec3, wo: Vec3, mode: TransportMode) -> Rgb {
        if wi.z == 0.0 || wo.z == 0.0 {
            return Rgb::BLACK;
        }
        let Some((m, reflect, eta_it)) = self.half_vector(wi, wo) else {
            return Rgb::BLACK;
        };
        let dist = self.dist(uv);
        let d = dist.d(m);
        let g = dist.g(wi, wo, m);
        let (f, ..) = fresnel_dielectric(wi.dot(m), self.eta);
        if reflect {
            self.specular_reflectance.eval(uv) * (f * d * g / (4.0 * wi.z.abs()))
        } else {
            let denom = wi.dot(m) + eta_it * wo.dot(m);
            let scale = radiance_scale(mode, 1.0 / eta_it);
            let v = scale * d * g * eta_it * eta_it * wi.dot(m) * wo.dot(m) / (wi.z * denom * denom);
            self.specular_transmittance.eval(uv) * ((1.0 - f) * v.abs())
        }
    }

    pub(super) fn pdf(&self, uv: TexPoint, wi: Vec3, wo: Vec3) -> f32 {
        if wi.z == 0.0 || wo.z == 0.0 {
            return 0.0;
        }
        let Some((m, reflect, eta_it)) = self.half_vector(wi, wo) else {
            return 0.0;
        };
        let wi_up = if wi.z < 0.0 { -wi } else { wi };
        let pdf_m = self.dist(uv).pdf(wi_up, m);
        let (f, ..) = fresnel_dielectric(wi.dot(m), self.eta);
        if reflect {
            pdf_m * f / (4.0 * wo.dot(m).abs())
        } else {
            let denom = wi.dot(m) + eta_it * wo.dot(m);
            pdf_m * (1.0 - f) * eta_it * eta_it * wo.dot(m).abs() / (denom * denom)
        }
    }

    pub(super) fn lobes(&self) -> Lobes {
        Lobes { glossy: true, transmission: true, ..Default::default() }
    }
}
