use super::fresnel::{fresnel_dielectric, reflect_about, reflect_local, refract_about, refract_local};
use super::{AlphaTexture, BsdfSample, Lobes, Microfacet, TransportMode};
use crate::math::{Rgb, Vec2, Vec3};
use crate::spectral::spectrum::Spectrum;
use crate::spectral::upsample::{LAMBDA_MAX, LAMBDA_MIN};
use crate::spectral::wavelengths::N_WAVELENGTHS;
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
    /// The relative index per wavelength, for spectral transport (a dispersive glass).
    pub dispersion: Option<Spectrum>,
}

/// The relative index at each of a spectral path's wavelengths where the interface is
/// dispersive (`dispersion`) and the point carries wavelengths; `None` otherwise.
#[inline]
fn etas_at(dispersion: &Option<Spectrum>, uv: TexPoint) -> Option<[f32; N_WAVELENGTHS]> {
    let d = dispersion.as_ref()?;
    // (an index holds its end values beyond the table, as a dispersive index's list does)
    uv.wavelengths.get().map(|l| l.map(|x| d.eval(x.clamp(LAMBDA_MIN, LAMBDA_MAX))))
}

/// Scales channels 1.. of `v` by `f(k) / f(0)`: a sample taken with the hero wavelength's
/// probability `f(0)`, seen by wavelength `k`, whose own probability is `f(k)`.
#[inline]
fn hero_ratio(f: impl Fn(usize) -> f32) -> Rgb {
    let f0 = f(0);
    Rgb::from_array(std::array::from_fn(|k| if k == 0 { 1.0 } else { f(k) / f0 }))
}

impl Dielectric {
    pub(super) fn sample(&self, uv: TexPoint, wi: Vec3, u1: f32, _u2: Vec2, mode: TransportMode) -> Option<BsdfSample> {
        if wi.z == 0.0 {
            return None;
        }
        if let Some(etas) = etas_at(&self.dispersion, uv) {
            return self.sample_dispersive(uv, wi, u1, mode, &etas);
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

    /// A sample at a dispersive interface, chosen by the hero wavelength (channel 0).
    /// Reflection goes the same way at every wavelength: each channel keeps its own Fresnel
    /// weight over the hero's probability. Refraction bends each wavelength its own way, so
    /// only the hero's channel carries on (the others' BSDFs are zero in the hero's direction).
    fn sample_dispersive(
        &self,
        uv: TexPoint,
        wi: Vec3,
        u1: f32,
        mode: TransportMode,
        etas: &[f32; N_WAVELENGTHS],
    ) -> Option<BsdfSample> {
        let (r, cos_t, eta_it, eta_ti) = fresnel_dielectric(wi.z, etas[0]);
        if u1 < r {
            let rk = Rgb::from_array(etas.map(|e| fresnel_dielectric(wi.z, e).0));
            let weight = self.specular_reflectance.eval(uv) * rk / r;
            Some(BsdfSample { wo: reflect_local(wi), weight, pdf: r, eta: 1.0, delta: true })
        } else {
            let wo = refract_local(wi, cos_t, eta_ti);
            let weight = self.specular_transmittance.eval(uv) * HERO_ONLY * radiance_scale(mode, eta_ti);
            Some(BsdfSample { wo, weight, pdf: 1.0 - r, eta: eta_it, delta: true })
        }
    }

    /// Each wavelength's probability of `bs` over the hero's ([`super::Bsdf::wavelength_pdfs`]).
    pub(super) fn wavelength_pdfs(&self, uv: TexPoint, wi: Vec3, bs: &BsdfSample) -> Option<Rgb> {
        let etas = etas_at(&self.dispersion, uv)?;
        if bs.wo.z * wi.z > 0.0 { Some(hero_ratio(|k| fresnel_dielectric(wi.z, etas[k]).0)) } else { Some(HERO_ONLY) }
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

/// The hero wavelength's channel alone.
const HERO_ONLY: Rgb = Rgb::new(1.0, 0.0, 0.0);

/// An infinitely thin dielectric sheet (Mitsuba's `thindielectric`): internal reflections
/// summed in closed form, transmission without bending.
#[derive(Clone, Debug)]
pub struct ThinDielectric {
    pub eta: f32,
    pub specular_reflectance: Texture,
    pub specular_transmittance: Texture,
    /// The relative index per wavelength, for spectral transport.
    pub dispersion: Option<Spectrum>,
}

/// Reflectance of a thin sheet of relative index `eta` with its internal reflections summed,
/// at `|cos θ|`.
#[inline]
fn sheet_reflectance(cos: f32, eta: f32) -> f32 {
    let (mut r, ..) = fresnel_dielectric(cos, eta);
    if r < 1.0 {
        r += (1.0 - r) * (1.0 - r) * r / (1.0 - r * r);
    }
    r
}

impl ThinDielectric {
    /// The weight of light passing straight through (Mitsuba's `eval_null_transmission`),
    /// per wavelength at a dispersive sheet.
    pub(super) fn null_transmission(&self, uv: TexPoint, wi: Vec3) -> Rgb {
        let t = match etas_at(&self.dispersion, uv) {
            Some(etas) => Rgb::from_array(etas.map(|e| 1.0 - sheet_reflectance(wi.z.abs(), e))),
            None => Rgb::splat(1.0 - sheet_reflectance(wi.z.abs(), self.eta)),
        };
        self.specular_transmittance.eval(uv) * t
    }

    /// Each wavelength's probability of `bs` over the hero's: a thin sheet sends every
    /// wavelength the same way, with its own chance of reflecting.
    pub(super) fn wavelength_pdfs(&self, uv: TexPoint, wi: Vec3, bs: &BsdfSample) -> Option<Rgb> {
        let etas = etas_at(&self.dispersion, uv)?;
        let reflected = bs.wo.z * wi.z > 0.0;
        Some(hero_ratio(|k| {
            let r = sheet_reflectance(wi.z.abs(), etas[k]);
            if reflected { r } else { 1.0 - r }
        }))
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
        let etas = etas_at(&self.dispersion, uv);
        let r = match etas {
            Some(e) => sheet_reflectance(wi.z.abs(), e[0]),
            None => sheet_reflectance(wi.z.abs(), self.eta),
        };
        // at a dispersive sheet, each wavelength's weight over the hero's probability
        let per_wavelength = |reflected: bool| match etas {
            Some(e) => Rgb::from_array(e.map(|eta| {
                let rk = sheet_reflectance(wi.z.abs(), eta);
                if reflected { rk / r } else { (1.0 - rk) / (1.0 - r) }
            })),
            None => Rgb::WHITE,
        };
        if u1 < r {
            Some(BsdfSample {
                wo: reflect_local(wi),
                weight: self.specular_reflectance.eval(uv) * per_wavelength(true),
                pdf: r,
                eta: 1.0,
                delta: true,
            })
        } else {
            Some(BsdfSample {
                wo: -wi,
                weight: self.specular_transmittance.eval(uv) * per_wavelength(false),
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
    /// The relative index per wavelength, for spectral transport.
    pub dispersion: Option<Spectrum>,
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

    /// The half vector of a pair for relative index `eta`, turned into the upper hemisphere,
    /// and whether it reflects.
    #[inline]
    fn half_vector(wi: Vec3, wo: Vec3, eta: f32) -> Option<(Vec3, bool, f32)> {
        let reflect = wi.z * wo.z > 0.0;
        let eta_it = if wi.z > 0.0 { eta } else { 1.0 / eta };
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
        let etas = etas_at(&self.dispersion, uv);
        let mut bs = self.sample_with(uv, wi, u1, u2, mode, etas.map_or(self.eta, |e| e[0]))?;
        if let Some(etas) = etas {
            // the other wavelengths see the hero's direction through their own index: their
            // BSDF values over the hero's density
            let f = self.scalar_parts(uv, wi, bs.wo, mode, &etas);
            let texture = if bs.wo.z * wi.z > 0.0 { &self.specular_reflectance } else { &self.specular_transmittance };
            let c = texture.eval(uv);
            let w0 = bs.weight.r;
            bs.weight =
                Rgb::from_array(std::array::from_fn(|k| if k == 0 { w0 } else { c.to_array()[k] * f[k] / bs.pdf }));
        }
        Some(bs)
    }

    /// [`RoughDielectric::sample`] through the relative index `eta`.
    fn sample_with(
        &self,
        uv: TexPoint,
        wi: Vec3,
        u1: f32,
        u2: Vec2,
        mode: TransportMode,
        eta: f32,
    ) -> Option<BsdfSample> {
        let wi_up = if wi.z < 0.0 { -wi } else { wi };
        let d = &self.dist(uv);
        let (m, pdf_m) = d.sample(wi_up, u2);
        // (sampling all normals can pick one that faces away from wi: no light goes that way)
        if !(pdf_m > 0.0) || wi_up.dot(m) <= 0.0 {
            return None;
        }
        let (f, cos_t, eta_it, eta_ti) = fresnel_dielectric(wi.dot(m), eta);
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
        let texture = if wi.z * wo.z > 0.0 { &self.specular_reflectance } else { &self.specular_transmittance };
        match etas_at(&self.dispersion, uv) {
            Some(etas) => texture.eval(uv) * Rgb::from_array(self.scalar_parts(uv, wi, wo, mode, &etas)),
            None => {
                let f = self.scalar_part(&self.dist(uv), wi, wo, mode, self.eta);
                if f == 0.0 { Rgb::BLACK } else { texture.eval(uv) * f }
            }
        }
    }

    /// The BSDF times `|cos θo|` without its texture, per wavelength through each one's index.
    fn scalar_parts(
        &self,
        uv: TexPoint,
        wi: Vec3,
        wo: Vec3,
        mode: TransportMode,
        etas: &[f32; N_WAVELENGTHS],
    ) -> [f32; N_WAVELENGTHS] {
        let dist = self.dist(uv);
        etas.map(|eta| self.scalar_part(&dist, wi, wo, mode, eta))
    }

    /// The BSDF times `|cos θo|` without its texture, through the relative index `eta`.
    #[inline]
    fn scalar_part(&self, dist: &Microfacet, wi: Vec3, wo: Vec3, mode: TransportMode, eta: f32) -> f32 {
        let Some((m, reflect, eta_it)) = Self::half_vector(wi, wo, eta) else {
            return 0.0;
        };
        let d = dist.d(m);
        let g = dist.g(wi, wo, m);
        let (f, ..) = fresnel_dielectric(wi.dot(m), eta);
        if reflect {
            f * d * g / (4.0 * wi.z.abs())
        } else {
            let denom = wi.dot(m) + eta_it * wo.dot(m);
            let scale = radiance_scale(mode, 1.0 / eta_it);
            let v = scale * d * g * eta_it * eta_it * wi.dot(m) * wo.dot(m) / (wi.z * denom * denom);
            (1.0 - f) * v.abs()
        }
    }

    pub(super) fn pdf(&self, uv: TexPoint, wi: Vec3, wo: Vec3) -> f32 {
        let eta = etas_at(&self.dispersion, uv).map_or(self.eta, |e| e[0]);
        self.pdf_with(uv, wi, wo, eta)
    }

    /// Each wavelength's density of sampling `wo` (the hero's in channel 0), at a dispersive
    /// interface of a spectral path.
    pub(super) fn pdfs(&self, uv: TexPoint, wi: Vec3, wo: Vec3) -> Option<Rgb> {
        let etas = etas_at(&self.dispersion, uv)?;
        Some(Rgb::from_array(etas.map(|e| self.pdf_with(uv, wi, wo, e))))
    }

    /// Each wavelength's density of `bs` over the hero's.
    pub(super) fn wavelength_pdfs(&self, uv: TexPoint, wi: Vec3, bs: &BsdfSample) -> Option<Rgb> {
        let etas = etas_at(&self.dispersion, uv)?;
        Some(hero_ratio(|k| if k == 0 { bs.pdf } else { self.pdf_with(uv, wi, bs.wo, etas[k]) }))
    }

    /// [`RoughDielectric::pdf`] through the relative index `eta`.
    fn pdf_with(&self, uv: TexPoint, wi: Vec3, wo: Vec3, eta: f32) -> f32 {
        if wi.z == 0.0 || wo.z == 0.0 {
            return 0.0;
        }
        let Some((m, reflect, eta_it)) = Self::half_vector(wi, wo, eta) else {
            return 0.0;
        };
        let wi_up = if wi.z < 0.0 { -wi } else { wi };
        let pdf_m = self.dist(uv).pdf(wi_up, m);
        let (f, ..) = fresnel_dielectric(wi.dot(m), eta);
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
