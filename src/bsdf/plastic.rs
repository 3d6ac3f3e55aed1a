use super::fresnel::{fresnel_dielectric, fresnel_diffuse_reflectance, reflect_about, reflect_local, refract_about};
use super::{BsdfSample, Lobes, Microfacet, TransportMode};
use rayon::prelude::*;

use crate::math::{INV_PI, Rgb, Vec2, Vec3, warp};
use crate::texture::{TexPoint, Texture};

/// Shared state of the plastic models: a dielectric coating over a Lambertian base, with the
/// internal scattering between them in closed form (Mitsuba's `plastic` / `roughplastic`).
/// `fdr_int` is the coating's hemispherical reflectance from inside.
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

    /// The base's reflectance after internal reflections between it and the coating.
    fn base(&self, base: Rgb) -> Rgb {
        if self.nonlinear { base.map(|c| c / (1.0 - c * self.fdr_int)) } else { base / (1.0 - self.fdr_int) }
    }

    /// The diffuse base as seen through a smooth coating, times `|cos θo|`.
    fn diffuse(&self, base: Rgb, wi: Vec3, wo: Vec3) -> Rgb {
        let (f_i, ..) = fresnel_dielectric(wi.z, self.eta);
        let (f_o, ..) = fresnel_dielectric(wo.z, self.eta);
        self.base(base) * (INV_PI * self.inv_eta2 * wo.z * (1.0 - f_i) * (1.0 - f_o))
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

    pub(super) fn sample(&self, uv: TexPoint, wi: Vec3, u1: f32, u2: Vec2, _m: TransportMode) -> Option<BsdfSample> {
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

    pub(super) fn eval(&self, uv: TexPoint, wi: Vec3, wo: Vec3, _m: TransportMode) -> Rgb {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return Rgb::BLACK;
        }
        self.coating.diffuse(self.diffuse_reflectance.eval(uv), wi, wo)
    }

    pub(super) fn pdf(&self, _uv: TexPoint, wi: Vec3, wo: Vec3) -> f32 {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return 0.0;
        }
        let (f_i, ..) = fresnel_dielectric(wi.z, self.coating.eta);
        (1.0 - self.coating.prob_specular(f_i)) * warp::cosine_hemisphere_pdf(wo)
    }

    pub(super) fn lobes(&self) -> Lobes {
        Lobes { diffuse: true, delta: true, ..Default::default() }
    }

    /// Probability that [`Plastic::sample`] picks the coating's reflection.
    pub(super) fn rest_probability(&self, wi: Vec3) -> f32 {
        if wi.z <= 0.0 {
            return 0.0;
        }
        self.coating.prob_specular(fresnel_dielectric(wi.z, self.coating.eta).0)
    }

    /// The coating's mirror reflection alone (its Fresnel reflectance as weight).
    pub(super) fn sample_coating(&self, uv: TexPoint, wi: Vec3) -> Option<BsdfSample> {
        if wi.z <= 0.0 {
            return None;
        }
        let (f_i, ..) = fresnel_dielectric(wi.z, self.coating.eta);
        let weight = self.specular_reflectance.eval(uv) * f_i;
        Some(BsdfSample { wo: reflect_local(wi), weight, pdf: 1.0, eta: 1.0, delta: true })
    }
}

/// Directions at which [`RoughPlastic`] tabulates its coating's transmittance: `cos θ` from 0
/// to 1 in 63 equal steps (Mitsuba's resolution, so that the two agree closely).
const ROUGH_TRANSMITTANCE_RES: usize = 64;

/// Rough plastic: a microfacet coating over a diffuse base (Mitsuba's `roughplastic`). Light
/// reaching the base is attenuated by the rough interface's transmittance (the fraction its
/// microfacets refract and do not shadow), tabulated over `cos θ` at construction;
/// the base's internal reflections use the rough interface's hemispherical reflectance seen
/// from inside. With a white base these matter: the smooth interface's Fresnel terms would be
/// 3 % too bright at α = 0.05.
#[derive(Clone, Debug)]
pub struct RoughPlastic {
    pub diffuse_reflectance: Texture,
    pub specular_reflectance: Texture,
    pub distribution: Microfacet,
    coating: Coating,
    external_transmittance: Box<[f32; ROUGH_TRANSMITTANCE_RES]>,
}

/// What a rough dielectric interface (relative index `eta`) passes on of light arriving at
/// `cos θ = mu`: `(reflected, transmitted)` fractions, by stratified visible-normal sampling
/// (F·G1 and (1 − F)·G1 of the scattered direction per sample). The two add up to less than
/// one: shadowing loses some light. Cost: `n`² distribution samples.
fn rough_interface(distribution: &Microfacet, mu: f32, eta: f32, n: usize) -> (f32, f32) {
    let visible = Microfacet::new(distribution.kind, distribution.alpha_u, distribution.alpha_v, true);
    let wi = Vec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
    let (mut reflected, mut transmitted) = (0.0f64, 0.0f64);
    for i in 0..n {
        for j in 0..n {
            let u = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
            let (m, pdf) = visible.sample(wi, u);
            if !(pdf > 0.0) {
                continue;
            }
            let (f, cos_t, _, eta_ti) = fresnel_dielectric(wi.dot(m), eta);
            let wr = reflect_about(wi, m);
            if wr.z > 0.0 {
                reflected += (f * visible.g1(wr, m)) as f64;
            }
            let wt = refract_about(wi, m, cos_t, eta_ti);
            if f < 1.0 && wt.z < 0.0 {
                transmitted += ((1.0 - f) * visible.g1(wt, m)) as f64;
            }
        }
    }
    let count = (n * n) as f64;
    ((reflected / count) as f32, (transmitted / count) as f32)
}

impl RoughPlastic {
    /// Builds the BSDF and its transmittance table. Cost: about 4·10⁶ distribution samples
    /// (0.3 s of one core, spread over all), once per material.
    pub fn new(
        eta: f32,
        distribution: Microfacet,
        diffuse_reflectance: Texture,
        specular_reflectance: Texture,
        nonlinear: bool,
    ) -> RoughPlastic {
        let mut coating = Coating::new(eta, &diffuse_reflectance, &specular_reflectance, nonlinear);
        let mu = |i: usize| (i as f32 / (ROUGH_TRANSMITTANCE_RES - 1) as f32).max(1e-6);
        // from outside the integrand is smooth; from inside total internal reflection makes it
        // jump, which needs the finer grid (within 0.1 % of Mitsuba's internal reflectance)
        let external_transmittance =
            Box::new(std::array::from_fn(|i| rough_interface(&distribution, mu(i), eta, 32).1));
        // hemispherical reflectance from inside, as Mitsuba averages it over the same directions
        let internal: f32 = (0..ROUGH_TRANSMITTANCE_RES)
            .into_par_iter()
            .map(|i| rough_interface(&distribution, mu(i), 1.0 / eta, 256).0 * mu(i))
            .collect::<Vec<f32>>()
            .iter()
            .sum::<f32>()
            / ROUGH_TRANSMITTANCE_RES as f32;
        coating.fdr_int = 2.0 * internal;
        RoughPlastic { diffuse_reflectance, specular_reflectance, distribution, coating, external_transmittance }
    }

    /// The coating's transmittance at `cos θ = mu`, interpolated in the table.
    #[inline]
    pub(super) fn transmittance(&self, mu: f32) -> f32 {
        let x = mu.clamp(0.0, 1.0) * (ROUGH_TRANSMITTANCE_RES - 1) as f32;
        let i = (x as usize).min(ROUGH_TRANSMITTANCE_RES - 2);
        let w = x - i as f32;
        (1.0 - w) * self.external_transmittance[i] + w * self.external_transmittance[i + 1]
    }

    /// The coating's hemispherical reflectance seen from inside (what the base's internal
    /// reflections use).
    #[cfg(test)]
    pub(super) fn internal_reflectance(&self) -> f32 {
        self.coating.fdr_int
    }

    /// The diffuse base seen through the rough coating, times `cos θo`.
    #[inline]
    fn diffuse(&self, uv: TexPoint, wi: Vec3, wo: Vec3) -> Rgb {
        let (t_i, t_o) = (self.transmittance(wi.z), self.transmittance(wo.z));
        self.coating.base(self.diffuse_reflectance.eval(uv)) * (INV_PI * self.coating.inv_eta2 * wo.z * t_i * t_o)
    }

    pub(super) fn sample(&self, uv: TexPoint, wi: Vec3, u1: f32, u2: Vec2, mode: TransportMode) -> Option<BsdfSample> {
        if wi.z <= 0.0 {
            return None;
        }
        let ps = self.coating.prob_specular(1.0 - self.transmittance(wi.z));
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

    pub(super) fn eval(&self, uv: TexPoint, wi: Vec3, wo: Vec3, _m: TransportMode) -> Rgb {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return Rgb::BLACK;
        }
        let m = (wi + wo).normalize_or_zero();
        let mut value = self.diffuse(uv, wi, wo);
        if m != Vec3::ZERO {
            let d = self.distribution.d(m);
            let g = self.distribution.g(wi, wo, m);
            let (f, ..) = fresnel_dielectric(wi.dot(m), self.coating.eta);
            value += self.specular_reflectance.eval(uv) * (f * d * g / (4.0 * wi.z));
        }
        value
    }

    pub(super) fn pdf(&self, _uv: TexPoint, wi: Vec3, wo: Vec3) -> f32 {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return 0.0;
        }
        let ps = self.coating.prob_specular(1.0 - self.transmittance(wi.z));
        let m = (wi + wo).normalize_or_zero();
        let spec = if m != Vec3::ZERO { self.distribution.pdf(wi, m) / (4.0 * wo.dot(m)) } else { 0.0 };
        ps * spec + (1.0 - ps) * warp::cosine_hemisphere_pdf(wo)
    }

    pub(super) fn lobes(&self) -> Lobes {
        Lobes { diffuse: true, glossy: true, ..Default::default() }
    }

    /// Probability that [`RoughPlastic::sample`] picks the coating's glossy lobe.
    pub(super) fn rest_probability(&self, wi: Vec3) -> f32 {
        if wi.z <= 0.0 {
            return 0.0;
        }
        self.coating.prob_specular(1.0 - self.transmittance(wi.z))
    }

    /// The base seen through the coating, times `cos θo` (the diffuse part).
    pub(super) fn eval_base(&self, uv: TexPoint, wi: Vec3, wo: Vec3) -> Rgb {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return Rgb::BLACK;
        }
        self.diffuse(uv, wi, wo)
    }

    /// The coating's glossy reflection alone, times `cos θo`.
    pub(super) fn eval_coating(&self, uv: TexPoint, wi: Vec3, wo: Vec3) -> Rgb {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return Rgb::BLACK;
        }
        let m = (wi + wo).normalize_or_zero();
        if m == Vec3::ZERO {
            return Rgb::BLACK;
        }
        let d = self.distribution.d(m);
        let g = self.distribution.g(wi, wo, m);
        let (f, ..) = fresnel_dielectric(wi.dot(m), self.coating.eta);
        self.specular_reflectance.eval(uv) * (f * d * g / (4.0 * wi.z))
    }

    /// Density of [`RoughPlastic::sample_coating`].
    pub(super) fn pdf_coating(&self, wi: Vec3, wo: Vec3) -> f32 {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return 0.0;
        }
        let m = (wi + wo).normalize_or_zero();
        if m == Vec3::ZERO { 0.0 } else { self.distribution.pdf(wi, m) / (4.0 * wo.dot(m)) }
    }

    /// Samples the coating's glossy lobe alone.
    pub(super) fn sample_coating(&self, uv: TexPoint, wi: Vec3, u2: Vec2) -> Option<BsdfSample> {
        if wi.z <= 0.0 {
            return None;
        }
        let (m, pdf_m) = self.distribution.sample(wi, u2);
        if !(pdf_m > 0.0) {
            return None;
        }
        let wo = reflect_about(wi, m);
        let pdf = self.pdf_coating(wi, wo);
        if !(pdf > 0.0) {
            return None;
        }
        Some(BsdfSample { wo, weight: self.eval_coating(uv, wi, wo) / pdf, pdf, eta: 1.0, delta: false })
    }

    /// The coating's roughness: the larger of its two α.
    pub(super) fn alpha(&self) -> f32 {
        self.distribution.alpha_u.max(self.distribution.alpha_v)
    }
}
