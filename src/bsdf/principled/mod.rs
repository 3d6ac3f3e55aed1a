//! Mitsuba 3's `principled` and `principledthin` BSDFs (Burley 2012, 2015: the Disney BSDF),
//! term for term as Mitsuba 3 evaluates them, so that scenes exported for Mitsuba (the Blender
//! add-on writes `principled`) render the same.
//!
//! `principled` has four lobes: a diffuse lobe (Burley's diffuse with retro-reflection, the
//! Hanrahan–Krueger "flatness" blend and sheen), a clearcoat (GTR1 normals, Schlick Fresnel), and
//! a GGX lobe that reflects (dielectric Fresnel blended with a Schlick metallic/tint term) and,
//! with `spec_trans`, refracts. `principledthin` is a two-sided sheet: GGX reflection, a
//! transmission lobe that goes straight through with IOR-scaled roughness, diffuse reflection
//! and diffuse transmission. Where Mitsuba's formulas differ from the papers (its clearcoat has
//! no `1/(4 cos θi cos θo)`, its thin transmission is tested against a mirrored half vector),
//! Mitsuba's are kept: the point of these plugins is to match it, and `tests/data/principled.txt`
//! holds values from Mitsuba 3.9.1 that the tests compare against.
//!
//! For the photon-mapping integrators the **diffuse part** ([`Part::Diffuse`]) is the diffuse
//! lobe with its sheen (reflection only); everything else is the rest. Sampling picks a lobe with
//! Mitsuba's probabilities, which depend on the sampled microfacet's Fresnel term only in how
//! they split the GGX lobe between reflection and refraction, so the mixture density in
//! [`Principled::pdf_impl`] is exact. Cost: every call looks up the eleven textures once and
//! does O(1) work.

mod thin;

pub use thin::PrincipledThin;

use super::fresnel::{fresnel_dielectric, reflect_about, refract_about};
use super::{BsdfSample, Lobes, Microfacet, MicrofacetType, Part, TransportMode};
use crate::math::{INV_PI, PI, Rgb, Vec2, Vec3, safe_sqrt, warp};
use crate::spectral::wavelengths::Wavelengths;
use crate::texture::{TexPoint, Texture};

/// `(1 − cos)⁵` clamped to `[0, 1]`.
#[inline]
fn schlick_weight(cos: f32) -> f32 {
    let m = (1.0 - cos).clamp(0.0, 1.0);
    m * m * m * m * m
}

/// Schlick's Fresnel with reflectance `r0` at normal incidence, using the transmitted angle
/// when light leaves the denser side (as Mitsuba's `calc_schlick`).
#[inline]
fn schlick(r0: Rgb, cos_i: f32, eta: f32) -> Rgb {
    let eta_it = if cos_i >= 0.0 { eta } else { 1.0 / eta };
    let eta_ti = 1.0 / eta_it;
    let w = if eta_it > 1.0 {
        schlick_weight(cos_i.abs())
    } else {
        schlick_weight(safe_sqrt(1.0 - (1.0 - cos_i * cos_i) * eta_ti * eta_ti))
    };
    r0 + (Rgb::WHITE - r0) * w
}

#[inline]
fn schlick_r0(eta: f32) -> f32 {
    let r = (eta - 1.0) / (eta + 1.0);
    r * r
}

#[inline]
fn lerp(a: f32, b: f32, t: f32) -> f32 {
    a + (b - a) * t
}

/// The base colour over its luminance (white for black), the hue that tints apply. In
/// spectral transport `base` holds the colour's values at a path's wavelengths, and its
/// luminance is the colour's, looked up at the same point without them (a weighted sum of
/// wavelength samples would not be a luminance). Cost: one more texture lookup there.
#[inline]
fn tint(texture: &Texture, uv: TexPoint, base: Rgb) -> Rgb {
    let lum = if uv.wavelengths.get().is_some() {
        texture.eval(TexPoint { wavelengths: Wavelengths::RGB, ..uv }).luminance()
    } else {
        base.luminance()
    };
    if lum > 0.0 { base / lum } else { Rgb::WHITE }
}

/// GGX roughness from Burley's `roughness` and `anisotropic`.
#[inline]
fn ggx(roughness: f32, anisotropic: f32) -> Microfacet {
    let r2 = roughness * roughness;
    let aspect = safe_sqrt(1.0 - 0.9 * anisotropic);
    let (ax, ay) = if aspect > 0.0 { (r2 / aspect, r2 * aspect) } else { (1.0, 1.0) };
    Microfacet::new(MicrofacetType::Ggx, ax.max(0.001), ay.max(0.001), true)
}

/// The part of an evaluation `(diffuse, rest)` that `part` asks for (`None`: the whole).
#[inline]
fn pick(part: Option<Part>, (diffuse, rest): (Rgb, Rgb)) -> Rgb {
    match part {
        None => diffuse + rest,
        Some(Part::Diffuse) => diffuse,
        Some(Part::Rest) => rest,
    }
}

/// The larger GGX α at the textures' means (for the caustic weight, which must not vary over
/// the surface).
fn mean_alpha(roughness: &Texture, anisotropic: &Texture) -> f32 {
    let d = ggx(roughness.mean().luminance(), anisotropic.mean().luminance());
    d.alpha_u.max(d.alpha_v)
}

/// Both directions on the sides the lobe needs of the microfacet `m` (Mitsuba's
/// `mac_mic_compatibility`); `m` is turned to the side of `wi`'s hemisphere first.
#[inline]
fn compatible(m: Vec3, wi: Vec3, wo: Vec3, cos_i: f32, reflection: bool) -> bool {
    let m_i = if cos_i < 0.0 { -m } else { m };
    wi.dot(m_i) > 0.0 && if reflection { wo.dot(m_i) > 0.0 } else { wo.dot(-m_i) > 0.0 }
}

/// Burley's GTR1 distribution of the clearcoat's normals.
struct Gtr1 {
    alpha2: f32,
}

impl Gtr1 {
    fn new(alpha: f32) -> Gtr1 {
        Gtr1 { alpha2: alpha * alpha }
    }

    fn d(&self, m: Vec3) -> f32 {
        let a2 = self.alpha2;
        let r = (a2 - 1.0) / (PI * a2.ln() * (1.0 + (a2 - 1.0) * m.z * m.z));
        if r * m.z > 1e-20 { r } else { 0.0 }
    }

    fn pdf(&self, m: Vec3) -> f32 {
        if m.z < 0.0 { 0.0 } else { m.z * self.d(m) }
    }

    fn sample(&self, u: Vec2) -> Vec3 {
        let a2 = self.alpha2;
        let (s, c) = (2.0 * PI * u.x).sin_cos();
        let cos2 = (1.0 - a2.powf(1.0 - u.y)) / (1.0 - a2);
        let (sin_t, cos_t) = (safe_sqrt(1.0 - cos2), safe_sqrt(cos2));
        Vec3::new(c * sin_t, s * sin_t, cos_t)
    }
}

/// Smith's shadowing of the clearcoat (GGX with α = 0.25, as Mitsuba).
fn clearcoat_g1(v: Vec3, m: Vec3) -> f32 {
    if v.dot(m) * v.z <= 0.0 {
        return 0.0;
    }
    if v.z == 1.0 {
        return 1.0;
    }
    let c2 = v.z * v.z;
    let tan2 = (1.0 - c2) / c2;
    2.0 / (1.0 + (1.0 + 0.0625 * tan2).sqrt())
}

/// Burley's diffuse, retro-reflection, flatness and sheen for the cosines `cos_i`, `cos_o`
/// (positive) and `cos_d = wh·wo`, without the lobe weight; times `cos_o`.
#[allow(clippy::too_many_arguments)]
fn diffuse_lobe(
    base: Rgb,
    tint: Rgb,
    roughness: f32,
    flatness: f32,
    sheen: f32,
    sheen_tint: f32,
    cos_i: f32,
    cos_o: f32,
    cos_d: f32,
) -> (Rgb, Rgb) {
    let (fo, fi) = (schlick_weight(cos_o), schlick_weight(cos_i));
    let f_diff = (1.0 - 0.5 * fi) * (1.0 - 0.5 * fo);
    let rr = 2.0 * roughness * cos_d * cos_d;
    let f_retro = rr * (fo + fi + fo * fi * (rr - 1.0));
    let mut f = f_diff + f_retro;
    if flatness != 0.0 {
        let fss90 = rr / 2.0;
        let fss = lerp(1.0, fss90, fo) * lerp(1.0, fss90, fi);
        let f_ss = 1.25 * (fss * (1.0 / (cos_o + cos_i) - 0.5) + 0.5);
        f = lerp(f, f_ss, flatness);
    }
    let diffuse = base * (cos_o * INV_PI * f);
    let sheen = if sheen > 0.0 {
        let c = Rgb::WHITE + (tint - Rgb::WHITE) * sheen_tint;
        c * (sheen * schlick_weight(cos_d.abs()) * cos_o)
    } else {
        Rgb::BLACK
    };
    (diffuse, sheen)
}

/// Mitsuba's `principled` (see the module).
#[derive(Clone, Debug)]
pub struct Principled {
    pub base_color: Texture,
    pub roughness: Texture,
    pub anisotropic: Texture,
    pub metallic: Texture,
    pub spec_trans: Texture,
    pub spec_tint: Texture,
    pub sheen: Texture,
    pub sheen_tint: Texture,
    pub flatness: Texture,
    pub clearcoat: Texture,
    pub clearcoat_gloss: Texture,
    /// Relative IOR (from `eta`, or from `specular` by `2 / (1 − √(0.08·specular)) − 1`).
    pub eta: f32,
    /// Sampling rates of the GGX, clearcoat and diffuse lobes.
    pub rates: [f32; 3],
}

/// The parameters at one point.
struct PrincipledAt {
    base: Rgb,
    /// [`tint`] of `base`.
    tint: Rgb,
    roughness: f32,
    metallic: f32,
    spec_trans: f32,
    spec_tint: f32,
    sheen: f32,
    sheen_tint: f32,
    flatness: f32,
    clearcoat: f32,
    dist: Microfacet,
    cc: Gtr1,
}

impl PrincipledAt {
    /// Weight of the diffuse lobe.
    fn brdf(&self) -> f32 {
        (1.0 - self.metallic) * (1.0 - self.spec_trans)
    }

    /// Weight of the refracting GGX lobe.
    fn bsdf(&self) -> f32 {
        (1.0 - self.metallic) * self.spec_trans
    }
}

/// Lobe indices in [`Principled::probabilities`].
const DIFFUSE: usize = 0;
const CLEARCOAT: usize = 1;
const SPEC_TRANS: usize = 2;
const SPEC_REFLECT: usize = 3;

impl Principled {
    fn at(&self, uv: TexPoint) -> PrincipledAt {
        let s = |t: &Texture| t.eval_1(uv);
        let roughness = s(&self.roughness);
        let base = self.base_color.eval(uv);
        PrincipledAt {
            base,
            tint: tint(&self.base_color, uv, base),
            roughness,
            metallic: s(&self.metallic),
            spec_trans: s(&self.spec_trans),
            spec_tint: s(&self.spec_tint),
            sheen: s(&self.sheen),
            sheen_tint: s(&self.sheen_tint),
            flatness: s(&self.flatness),
            clearcoat: s(&self.clearcoat),
            dist: ggx(roughness, s(&self.anisotropic)),
            cc: Gtr1::new(lerp(0.1, 0.001, s(&self.clearcoat_gloss))),
        }
    }

    /// Lobe probabilities (diffuse, clearcoat, refraction, reflection) for `wi` given the GGX
    /// lobe's dielectric Fresnel `f`, restricted to `part` and normalised.
    fn probabilities(&self, p: &PrincipledAt, front: bool, f: f32, part: Option<Part>) -> Option<[f32; 4]> {
        let [rs, rc, rd] = self.rates;
        let bsdf = p.bsdf();
        let mut q = if front {
            [p.brdf() * rd, 0.25 * p.clearcoat * rc, rs * bsdf * (1.0 - f), rs * (1.0 - bsdf * (1.0 - f))]
        } else {
            [0.0, 0.0, 1.0 - f, f]
        };
        match part {
            Some(Part::Diffuse) => q = [q[DIFFUSE], 0.0, 0.0, 0.0],
            Some(Part::Rest) => q[DIFFUSE] = 0.0,
            None => {}
        }
        let total: f32 = q.iter().sum();
        (total > 0.0 && total.is_finite()).then(|| q.map(|x| x / total))
    }

    /// The half vector of a pair, turned outwards, and whether the pair reflects.
    fn half_vector(&self, wi: Vec3, wo: Vec3) -> (Vec3, bool) {
        let reflect = wi.z * wo.z > 0.0;
        let eta_path = if wi.z > 0.0 { self.eta } else { 1.0 / self.eta };
        let wh = (wi + wo * if reflect { 1.0 } else { eta_path }).normalize_or_zero();
        (if wh.z < 0.0 { -wh } else { wh }, reflect)
    }

    /// The diffuse part and the rest at a pair, each times `|cos θo|`.
    fn eval_parts(&self, p: &PrincipledAt, wi: Vec3, wo: Vec3, mode: TransportMode) -> (Rgb, Rgb) {
        let (ci, co) = (wi.z, wo.z);
        if ci == 0.0 || co == 0.0 {
            return (Rgb::BLACK, Rgb::BLACK);
        }
        let front = ci > 0.0;
        let eta_path = if front { self.eta } else { 1.0 / self.eta };
        let (wh, reflect) = self.half_vector(wi, wo);
        let refract = !reflect;
        let (f, ..) = fresnel_dielectric(wi.dot(wh), self.eta);
        let refl_ok = reflect && compatible(wh, wi, wo, ci, true);
        let refr_ok = refract && compatible(wh, wi, wo, ci, false);
        let (brdf, bsdf) = (p.brdf(), p.bsdf());
        let d = p.dist.d(wh);
        let g = p.dist.g(wi, wo, wh);
        let mut rest = Rgb::BLACK;
        if refl_ok && f > 0.0 {
            let fr = if front {
                let cos = wi.dot(wh);
                let mut fr = Rgb::splat((1.0 - p.metallic) * (1.0 - p.spec_tint) * f);
                if p.metallic != 0.0 {
                    fr += schlick(p.base, cos, self.eta) * p.metallic;
                }
                if p.spec_tint != 0.0 {
                    let eta_it = if cos >= 0.0 { self.eta } else { 1.0 / self.eta };
                    fr += schlick(p.tint * schlick_r0(eta_it), cos, self.eta) * ((1.0 - p.metallic) * p.spec_tint);
                }
                fr
            } else {
                Rgb::splat(bsdf * f)
            };
            rest += fr * (d * g / (4.0 * ci.abs()));
        }
        if refr_ok && bsdf > 0.0 && f < 1.0 {
            let scale = if mode == TransportMode::Radiance { 1.0 / (eta_path * eta_path) } else { 1.0 };
            let (dih, doh) = (wi.dot(wh), wo.dot(wh));
            let denom = dih + eta_path * doh;
            let v = scale * (1.0 - f) * d * g * eta_path * eta_path * dih * doh / (ci * denom * denom);
            rest += p.base.sqrt() * (bsdf * v.abs());
        }
        if refl_ok && front && p.clearcoat > 0.0 {
            let fcc = schlick(Rgb::splat(0.04), wi.dot(wh), self.eta).r;
            let gcc = clearcoat_g1(wi, wh) * clearcoat_g1(wo, wh);
            rest += Rgb::splat(p.clearcoat * 0.25 * fcc * p.cc.d(wh) * gcc * co.abs());
        }
        let mut diffuse = Rgb::BLACK;
        if reflect && front {
            let (dl, sheen) = diffuse_lobe(
                p.base,
                p.tint,
                p.roughness,
                p.flatness,
                p.sheen * (1.0 - p.metallic),
                p.sheen_tint,
                ci.abs(),
                co.abs(),
                wh.dot(wo),
            );
            if brdf > 0.0 {
                diffuse += dl * brdf;
            }
            if p.metallic < 1.0 {
                diffuse += sheen;
            }
        }
        (diffuse, rest)
    }

    pub(super) fn eval_impl(&self, part: Option<Part>, uv: TexPoint, wi: Vec3, wo: Vec3, mode: TransportMode) -> Rgb {
        pick(part, self.eval_parts(&self.at(uv), wi, wo, mode))
    }

    fn pdf_at(&self, p: &PrincipledAt, part: Option<Part>, wi: Vec3, wo: Vec3) -> f32 {
        let ci = wi.z;
        if ci == 0.0 {
            return 0.0;
        }
        let front = ci > 0.0;
        // without refraction nothing reaches the back side, and the sampler draws nothing there
        if !front && p.bsdf() <= 0.0 {
            return 0.0;
        }
        let eta_path = if front { self.eta } else { 1.0 / self.eta };
        let (wh, reflect) = self.half_vector(wi, wo);
        let (f, ..) = fresnel_dielectric(wi.dot(wh), self.eta);
        let Some(q) = self.probabilities(p, front, f, part) else {
            return 0.0;
        };
        let (dih, doh) = (wi.dot(wh), wo.dot(wh));
        let dwh_dwo = if reflect {
            (1.0 / (4.0 * doh)).abs()
        } else {
            (eta_path * eta_path * doh / ((dih + eta_path * doh) * (dih + eta_path * doh))).abs()
        };
        let wi_up = if ci < 0.0 { -wi } else { wi };
        let mut pdf = 0.0;
        if reflect {
            if compatible(wh, wi, wo, ci, true) {
                pdf += q[SPEC_REFLECT] * p.dist.pdf(wi_up, wh) * dwh_dwo;
                pdf += q[CLEARCOAT] * p.cc.pdf(wh) * dwh_dwo;
            }
            pdf += q[DIFFUSE] * warp::cosine_hemisphere_pdf(wo);
        } else if compatible(wh, wi, wo, ci, false) {
            pdf += q[SPEC_TRANS] * p.dist.pdf(wi_up, wh) * dwh_dwo;
        }
        if pdf.is_finite() { pdf } else { 0.0 }
    }

    pub(super) fn pdf_impl(&self, part: Option<Part>, uv: TexPoint, wi: Vec3, wo: Vec3) -> f32 {
        self.pdf_at(&self.at(uv), part, wi, wo)
    }

    pub(super) fn sample_impl(
        &self,
        part: Option<Part>,
        uv: TexPoint,
        wi: Vec3,
        u1: f32,
        u2: Vec2,
        mode: TransportMode,
    ) -> Option<BsdfSample> {
        let ci = wi.z;
        if ci == 0.0 {
            return None;
        }
        let p = self.at(uv);
        let front = ci > 0.0;
        if !front && p.bsdf() <= 0.0 {
            return None;
        }
        let wi_up = if ci < 0.0 { -wi } else { wi };
        let m = if part == Some(Part::Diffuse) { Vec3::Z } else { p.dist.sample(wi_up, u2).0 };
        let (f, cos_t, eta_it, eta_ti) = fresnel_dielectric(wi.dot(m), self.eta);
        let q = self.probabilities(&p, front, f, part)?;
        let mut eta = 1.0;
        let wo = if u1 < q[DIFFUSE] {
            warp::square_to_cosine_hemisphere(u2)
        } else if u1 < q[DIFFUSE] + q[CLEARCOAT] {
            let wo = reflect_about(wi, p.cc.sample(u2));
            (ci * wo.z > 0.0).then_some(wo)?
        } else if u1 < q[DIFFUSE] + q[CLEARCOAT] + q[SPEC_TRANS] {
            let wo = refract_about(wi, m, cos_t, eta_ti);
            eta = eta_it;
            (ci * wo.z < 0.0 && compatible(m, wi, wo, ci, false)).then_some(wo)?
        } else {
            let wo = reflect_about(wi, m);
            (ci * wo.z > 0.0 && compatible(m, wi, wo, ci, true)).then_some(wo)?
        };
        let pdf = self.pdf_at(&p, part, wi, wo);
        if !(pdf > 0.0) {
            return None;
        }
        let value = pick(part, self.eval_parts(&p, wi, wo, mode));
        Some(BsdfSample { wo, weight: value / pdf, pdf, eta, delta: false })
    }

    pub(super) fn sample(&self, uv: TexPoint, wi: Vec3, u1: f32, u2: Vec2, m: TransportMode) -> Option<BsdfSample> {
        self.sample_impl(None, uv, wi, u1, u2, m)
    }

    pub(super) fn eval(&self, uv: TexPoint, wi: Vec3, wo: Vec3, m: TransportMode) -> Rgb {
        self.eval_impl(None, uv, wi, wo, m)
    }

    pub(super) fn pdf(&self, uv: TexPoint, wi: Vec3, wo: Vec3) -> f32 {
        self.pdf_impl(None, uv, wi, wo)
    }

    pub(super) fn lobes(&self) -> Lobes {
        Lobes { diffuse: true, glossy: true, delta: false, transmission: self.spec_trans.max_value() > 0.0 }
    }

    /// Probability that [`Principled::sample`] picks a lobe of the rest.
    pub(super) fn rest_probability(&self, uv: TexPoint, wi: Vec3) -> f32 {
        if wi.z <= 0.0 {
            return 1.0;
        }
        match self.probabilities(&self.at(uv), true, 0.0, None) {
            Some(q) => 1.0 - q[DIFFUSE],
            None => 1.0,
        }
    }

    /// The diffuse lobe's albedo-like colour (for AOVs).
    pub(super) fn diffuse_reflectance(&self, uv: TexPoint) -> Rgb {
        let p = self.at(uv);
        p.base * p.brdf()
    }

    /// The larger GGX α at the parameters' means (for the caustic weight).
    pub(super) fn mean_alpha(&self) -> f32 {
        mean_alpha(&self.roughness, &self.anisotropic)
    }
}
