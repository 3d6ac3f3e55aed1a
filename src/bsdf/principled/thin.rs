//! Mitsuba 3's `principledthin`: a two-sided sheet with GGX reflection, a transmission lobe
//! that goes straight through with IOR-scaled roughness, diffuse reflection and diffuse
//! transmission (see the parent module for what is Mitsuba's and what the parts are).

use super::{compatible, diffuse_lobe, ggx, mean_alpha, pick, schlick, schlick_r0, tint};
use crate::bsdf::fresnel::{fresnel_dielectric, reflect_about};
use crate::bsdf::{BsdfSample, Lobes, Microfacet, Part, TransportMode};
use crate::math::{INV_PI, Rgb, Vec2, Vec3, warp};
use crate::texture::{TexPoint, Texture};

/// Mitsuba's `principledthin` (see the module).
#[derive(Clone, Debug)]
pub struct PrincipledThin {
    pub base_color: Texture,
    pub roughness: Texture,
    pub anisotropic: Texture,
    pub spec_trans: Texture,
    pub spec_tint: Texture,
    pub sheen: Texture,
    pub sheen_tint: Texture,
    pub flatness: Texture,
    /// Diffuse transmission in `[0, 2]` (Mitsuba's range; halved where used).
    pub diff_trans: Texture,
    /// The sheet's IOR.
    pub eta: Texture,
    /// Sampling rates: specular reflection, specular transmission, diffuse reflection, diffuse
    /// transmission.
    pub rates: [f32; 4],
}

struct ThinAt {
    base: Rgb,
    /// [`tint`] of `base`.
    tint: Rgb,
    roughness: f32,
    anisotropic: f32,
    spec_trans: f32,
    spec_tint: f32,
    sheen: f32,
    sheen_tint: f32,
    flatness: f32,
    diff_trans: f32,
    eta: f32,
}

impl ThinAt {
    fn reflection_dist(&self) -> Microfacet {
        ggx(self.roughness, self.anisotropic)
    }

    /// Transmission roughness scaled by the IOR (Burley 2015, figure 15).
    fn transmission_dist(&self) -> Microfacet {
        ggx((0.65 * self.eta - 0.35) * self.roughness, self.anisotropic)
    }
}

/// Lobe indices in [`PrincipledThin::probabilities`].
const THIN_SPEC_REFLECT: usize = 0;
const THIN_SPEC_TRANS: usize = 1;
const THIN_DIFFUSE: usize = 2;
const THIN_DIFF_TRANS: usize = 3;

impl PrincipledThin {
    fn at(&self, uv: TexPoint) -> ThinAt {
        let s = |t: &Texture| t.eval_1(uv);
        let base = self.base_color.eval(uv);
        ThinAt {
            base,
            tint: tint(&self.base_color, uv, base),
            roughness: s(&self.roughness),
            anisotropic: s(&self.anisotropic),
            spec_trans: s(&self.spec_trans),
            spec_tint: s(&self.spec_tint),
            sheen: s(&self.sheen),
            sheen_tint: s(&self.sheen_tint),
            flatness: s(&self.flatness),
            diff_trans: s(&self.diff_trans) / 2.0,
            eta: s(&self.eta),
        }
    }

    fn probabilities(&self, p: &ThinAt, part: Option<Part>) -> Option<[f32; 4]> {
        let [r_sr, r_st, r_dr, r_dt] = self.rates;
        let (st, dt) = (p.spec_trans, p.diff_trans);
        let mut q = [st * r_sr / 2.0, st * r_st / 2.0, r_dr * (1.0 - st) * (1.0 - dt), r_dt * (1.0 - st) * dt];
        match part {
            Some(Part::Diffuse) => q = [0.0, 0.0, q[THIN_DIFFUSE], 0.0],
            Some(Part::Rest) => q[THIN_DIFFUSE] = 0.0,
            None => {}
        }
        let total: f32 = q.iter().sum();
        (total > 0.0 && total.is_finite()).then(|| q.map(|x| x / total))
    }

    /// `wi`, `wo` turned so that `wi` is on the front, and the half vector of `wi` and `wo`
    /// mirrored to the front.
    fn frame(wi: Vec3, wo: Vec3) -> (Vec3, Vec3, Vec3) {
        let s = if wi.z < 0.0 { -1.0 } else { 1.0 };
        let (wi, wo) = (wi * s, wo * s);
        let wo_r = Vec3::new(wo.x, wo.y, wo.z.abs());
        (wi, wo, (wi + wo_r).normalize_or_zero())
    }

    fn eval_parts(&self, p: &ThinAt, wi: Vec3, wo: Vec3) -> (Rgb, Rgb) {
        if wi.z == 0.0 || wo.z == 0.0 {
            return (Rgb::BLACK, Rgb::BLACK);
        }
        let (wi, wo, wh) = Self::frame(wi, wo);
        let (ci, co) = (wi.z, wo.z);
        let (reflect, refract) = (co > 0.0, co < 0.0);
        let (st, dt) = (p.spec_trans, p.diff_trans);
        let mut rest = Rgb::BLACK;
        if st > 0.0 {
            let (f, ..) = fresnel_dielectric(wi.dot(wh), p.eta);
            if reflect && compatible(wh, wi, wo, ci, true) {
                let mut fr = Rgb::splat(f);
                if p.spec_tint != 0.0 {
                    let fs = schlick(p.tint * schlick_r0(p.eta), wi.dot(wh), p.eta);
                    fr = fr + (fs - fr) * p.spec_tint;
                }
                let d = p.reflection_dist();
                rest += fr * (st * d.d(wh) * d.g(wi, wo, wh) / (4.0 * ci));
            }
            if refract && compatible(wh, wi, wo, ci, false) {
                let d = p.transmission_dist();
                rest += p.base * (st * (1.0 - f) * d.d(wh) * d.g(wi, wo, wh) / (4.0 * ci));
            }
        }
        let mut diffuse = Rgb::BLACK;
        if reflect && st < 1.0 && dt < 1.0 {
            let (dl, sheen) =
                diffuse_lobe(p.base, p.tint, p.roughness, p.flatness, p.sheen, p.sheen_tint, ci, co, wh.dot(wo));
            diffuse = (dl + sheen) * ((1.0 - st) * (1.0 - dt));
        }
        if refract && st < 1.0 && dt > 0.0 {
            rest += p.base * ((1.0 - st) * dt * INV_PI * co.abs());
        }
        (diffuse, rest)
    }

    fn pdf_at(&self, p: &ThinAt, part: Option<Part>, wi: Vec3, wo: Vec3) -> f32 {
        if wi.z == 0.0 {
            return 0.0;
        }
        let Some(q) = self.probabilities(p, part) else {
            return 0.0;
        };
        let (wi, wo, wh) = Self::frame(wi, wo);
        let co = wo.z;
        let mut pdf = 0.0;
        if p.spec_trans > 0.0 {
            let wo_r = Vec3::new(wo.x, wo.y, co.abs());
            let dwh_dwo = (1.0 / (4.0 * wo_r.dot(wh))).abs();
            if co > 0.0 && compatible(wh, wi, wo, wi.z, true) {
                pdf += q[THIN_SPEC_REFLECT] * p.reflection_dist().pdf(wi, wh) * dwh_dwo;
            }
            if co < 0.0 && compatible(wh, wi, wo, wi.z, false) {
                pdf += q[THIN_SPEC_TRANS] * p.transmission_dist().pdf(wi, wh) * dwh_dwo;
            }
        }
        if co > 0.0 {
            pdf += q[THIN_DIFFUSE] * warp::cosine_hemisphere_pdf(wo);
        } else {
            pdf += q[THIN_DIFF_TRANS] * warp::cosine_hemisphere_pdf(-wo);
        }
        if pdf.is_finite() { pdf } else { 0.0 }
    }

    pub(in crate::bsdf) fn pdf_impl(&self, part: Option<Part>, uv: TexPoint, wi: Vec3, wo: Vec3) -> f32 {
        self.pdf_at(&self.at(uv), part, wi, wo)
    }

    pub(in crate::bsdf) fn sample_impl(
        &self,
        part: Option<Part>,
        uv: TexPoint,
        wi: Vec3,
        u1: f32,
        u2: Vec2,
        _mode: TransportMode,
    ) -> Option<BsdfSample> {
        if wi.z == 0.0 {
            return None;
        }
        let p = self.at(uv);
        let q = self.probabilities(&p, part)?;
        let s = if wi.z < 0.0 { -1.0 } else { 1.0 };
        let wi_f = wi * s;
        let wo_f = if u1 < q[THIN_SPEC_REFLECT] {
            let m = p.reflection_dist().sample(wi_f, u2).0;
            let wo = reflect_about(wi_f, m);
            (wo.z > 0.0 && compatible(m, wi_f, wo, wi_f.z, true)).then_some(wo)?
        } else if u1 < q[THIN_SPEC_REFLECT] + q[THIN_SPEC_TRANS] {
            let m = p.transmission_dist().sample(wi_f, u2).0;
            let r = reflect_about(wi_f, m);
            let wo = Vec3::new(r.x, r.y, -r.z);
            (wo.z < 0.0 && compatible(m, wi_f, wo, wi_f.z, false)).then_some(wo)?
        } else if u1 < q[THIN_SPEC_REFLECT] + q[THIN_SPEC_TRANS] + q[THIN_DIFFUSE] {
            warp::square_to_cosine_hemisphere(u2)
        } else {
            -warp::square_to_cosine_hemisphere(u2)
        };
        let wo = wo_f * s;
        let pdf = self.pdf_at(&p, part, wi, wo);
        if !(pdf > 0.0) {
            return None;
        }
        let value = pick(part, self.eval_parts(&p, wi, wo));
        Some(BsdfSample { wo, weight: value / pdf, pdf, eta: 1.0, delta: false })
    }

    pub(in crate::bsdf) fn eval_impl(&self, part: Option<Part>, uv: TexPoint, wi: Vec3, wo: Vec3) -> Rgb {
        pick(part, self.eval_parts(&self.at(uv), wi, wo))
    }

    pub(in crate::bsdf) fn sample(
        &self,
        uv: TexPoint,
        wi: Vec3,
        u1: f32,
        u2: Vec2,
        m: TransportMode,
    ) -> Option<BsdfSample> {
        self.sample_impl(None, uv, wi, u1, u2, m)
    }

    pub(in crate::bsdf) fn eval(&self, uv: TexPoint, wi: Vec3, wo: Vec3, _m: TransportMode) -> Rgb {
        self.eval_impl(None, uv, wi, wo)
    }

    pub(in crate::bsdf) fn pdf(&self, uv: TexPoint, wi: Vec3, wo: Vec3) -> f32 {
        self.pdf_impl(None, uv, wi, wo)
    }

    pub(in crate::bsdf) fn lobes(&self) -> Lobes {
        let transmits = self.spec_trans.max_value() > 0.0 || self.diff_trans.max_value() > 0.0;
        Lobes { diffuse: true, glossy: true, delta: false, transmission: transmits }
    }

    pub(in crate::bsdf) fn rest_probability(&self, uv: TexPoint) -> f32 {
        match self.probabilities(&self.at(uv), None) {
            Some(q) => 1.0 - q[THIN_DIFFUSE],
            None => 1.0,
        }
    }

    pub(in crate::bsdf) fn diffuse_reflectance(&self, uv: TexPoint) -> Rgb {
        let p = self.at(uv);
        p.base * ((1.0 - p.spec_trans) * (1.0 - p.diff_trans))
    }

    pub(in crate::bsdf) fn mean_alpha(&self) -> f32 {
        mean_alpha(&self.roughness, &self.anisotropic)
    }
}
