use super::fresnel::{fresnel_dielectric, fresnel_diffuse_reflectance, reflect_about, reflect_local};
use super::{BsdfSample, Lobes, Microfacet, TransportMode};
use crate::math::{INV_PI, Rgb, Vec2, Vec3, warp};
use crate::texture::Texture;

/// Shared state of the plastic models: a dielectric coating over a Lambertian base, with the
/// internal scattering between them in closed form (Mitsuba's `plastic` / `roughplastic`).
#[derive(Clone, Debug)]
struct Coating {
    eta: f32,
    inv_eta2: f32,
    fdr_int: f32,
    specular_sampling_weight: f32,
    nonlinear: bool,
}

impl Coating {
    fn new(eta: f32, diffuse: &Texture, specular: &Texture, nonlinear: bool) -> Coating {
        let d = diffuse.mean().mean();
        let s = specular.mean().mean();
        let w = if d + s > 0.0 { s / (d + s) } else { 0.5 };
        Coating {
            eta,
            inv_eta2: 1.0 / (eta * eta),
            fdr_int: fresnel_diffuse_reflectance(1.0 / eta),
            specular_sampling_weight: w,
            nonlinear,
        }
    }

    /// Probability of choosing the specular lobe given the Fresnel reflectance at `wi`.
    fn prob_specular(&self, f_i: f32) -> f32 {
        let ps = f_i * self.specular_sampling_weight;
        let pd = (1.0 - f_i) * (1.0 - self.specular_sampling_weight);
        if ps + pd > 0.0 { ps / (ps + pd) } else { 0.0 }
    }

    /// The diffuse base as seen through the coating, times `|cos θo|`.
    fn diffuse(&self, base: Rgb, wi: Vec3, wo: Vec3) -> Rgb {
        let (f_i, ..) = fresnel_dielectric(wi.z, self.eta);
        let (f_o, ..) = fresnel_dielectric(wo.z, self.eta);
        let base =
            if self.nonlinear { base.map(|c| c / (1.0 - c * self.fdr_int)) } else { base / (1.0 - self.fdr_int) };
        base * (INV_PI * self.inv_eta2 * wo.z * (1.0 - f_i) * (1.0 - f_o))
    }
}

/// Smooth plastic: a delta specular coating over a diffuse base.
#[derive(Clone, Debug)]
pub struct Plastic {
    pub diffuse_reflectance: Texture,
    pub specular_reflectance: Texture,
    coating: Coating,
}

impl Plastic {
    pub fn new(eta: f32, diffuse_reflectance: Texture, specular_reflectance: Texture, nonlinear: bool) -> Plastic {
        let coating = Coating::new(eta, &diffuse_reflectance, &specular_reflectance, nonlinear);
        Plastic { diffuse_reflectance, specular_reflectance, coating }
    }

    pub(super) fn sample(&self, uv: Vec2, wi: Vec3, u1: f32, u2: Vec2, _m: TransportMode) -> Option<BsdfSample> {
        if wi.z <= 0.0 {
            return None;
        }
        let (f_i, ..) = fresnel_dielectric(wi.z, self.coating.eta);
        let ps = self.coating.prob_specular(f_i);
        if u1 < ps {
            let weight = self.specular_reflectance.eval(uv) * (f_i / ps);
            return Some(BsdfSample { wo: reflect_local(wi), weight, pdf: ps, eta: 1.0, delta: true });
        }
        let wo = warp::square_to_cosine_hemisphere(u2);
        let pdf = (1.0 - ps) * warp::cosine_hemisphere_pdf(wo);
        if !(pdf > 0.0) {
            return None;
        }
        let value = self.coating.diffuse(self.diffuse_reflectance.eval(uv), wi, wo);
        Some(BsdfSample { wo, weight: value / pdf, pdf, eta: 1.0, delta: false })
    }

    pub(super) fn eval(&self, uv: Vec2, wi: Vec3, wo: Vec3, _m: TransportMode) -> Rgb {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return Rgb::BLACK;
        }
        self.coating.diffuse(self.diffuse_reflectance.eval(uv), wi, wo)
    }

    pub(super) fn pdf(&self, _uv: Vec2, wi: Vec3, wo: Vec3) -> f32 {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return 0.0;
        }
        let (f_i, ..) = fresnel_dielectric(wi.z, self.coating.eta);
        (1.0 - self.coating.prob_specular(f_i)) * warp::cosine_hemisphere_pdf(wo)
    }

    pub(super) fn lobes(&self) -> Lobes {
        Lobes { diffuse: true, delta: true, ..Default::default() }
    }
}

/// Rough plastic: a microfacet coating over a diffuse base. The base's attenuation uses the
/// smooth interface's Fresnel transmittance (Mitsuba tabulates the rough one; the two differ by
/// a few percent at high roughness and grazing angles).
#[derive(Clone, Debug)]
pub struct RoughPlastic {
    pub diffuse_reflectance: Texture,
    pub specular_reflectance: Texture,
    pub distribution: Microfacet,
    coating: Coating,
}

impl RoughPlastic {
    pub fn new(
        eta: f32,
        distribution: Microfacet,
        diffuse_reflectance: Texture,
        specular_reflectance: Texture,
        nonlinear: bool,
    ) -> RoughPlastic {
        let coating = Coating::new(eta, &diffuse_reflectance, &specular_reflectance, nonlinear);
        RoughPlastic { diffuse_reflectance, specular_reflectance, distribution, coating }
    }

    pub(super) fn sample(&self, uv: Vec2, wi: Vec3, u1: f32, u2: Vec2, mode: TransportMode) -> Option<BsdfSample> {
        if wi.z <= 0.0 {
            return None;
        }
        let (f_i, ..) = fresnel_dielectric(wi.z, self.coating.eta);
        let ps = self.coating.prob_specular(f_i);
        let wo = if u1 < ps {
            let (m, pdf_m) = self.distribution.sample(wi, u2);
            if !(pdf_m > 0.0) {
                return None;
            }
            reflect_about(wi, m)
        } else {
            warp::square_to_cosine_hemisphere(u2)
        };
        if wo.z <= 0.0 {
            return None;
        }
        let pdf = self.pdf(uv, wi, wo);
        if !(pdf > 0.0) {
            return None;
        }
        let weight = self.eval(uv, wi, wo, mode) / pdf;
        Some(BsdfSample { wo, weight, pdf, eta: 1.0, delta: false })
    }

    pub(super) fn eval(&self, uv: Vec2, wi: Vec3, wo: Vec3, _m: TransportMode) -> Rgb {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return Rgb::BLACK;
        }
        let m = (wi + wo).normalize_or_zero();
        let mut value = self.coating.diffuse(self.diffuse_reflectance.eval(uv), wi, wo);
        if m != Vec3::ZERO {
            let d = self.distribution.d(m);
            let g = self.distribution.g(wi, wo, m);
            let (f, ..) = fresnel_dielectric(wi.dot(m), self.coating.eta);
            value += self.specular_reflectance.eval(uv) * (f * d * g / (4.0 * wi.z));
        }
        value
    }

    pub(super) fn pdf(&self, _uv: Vec2, wi: Vec3, wo: Vec3) -> f32 {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return 0.0;
        }
        let (f_i, ..) = fresnel_dielectric(wi.z, self.coating.eta);
        let ps = self.coating.prob_specular(f_i);
        let m = (wi + wo).normalize_or_zero();
        let spec = if m != Vec3::ZERO { self.distribution.pdf(wi, m) / (4.0 * wo.dot(m)) } else { 0.0 };
        ps * spec + (1.0 - ps) * warp::cosine_hemisphere_pdf(wo)
    }

    pub(super) fn lobes(&self) -> Lobes {
        Lobes { diffuse: true, glossy: true, ..Default::default() }
    }
}
