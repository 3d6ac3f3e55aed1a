//! A BSDF as the sum of two parts that photon-mapping integrators treat differently:
//!
//! * the **diffuse** part (Lambertian-like lobes: `diffuse`, a plastic's base), whose reflected
//!   light a photon density estimate gives;
//! * the **rest** (glossy and delta lobes), which they follow by sampling: a photon estimate
//!   through a sharp lobe would be noise.
//!
//! `eval = eval_part(Diffuse) + eval_part(Rest)` for every BSDF (tested), and each part can be
//! sampled on its own. Only the plastics, `phong` and the principled BSDFs have both; for the rest of the BSDFs one part is the
//! whole BSDF and the other is empty.
//!
//! The rest's **caustic weight** says how much of the light that a chain of rest bounces
//! carries from a light onto a diffuse surface the caustic photon map takes (the rest is left
//! to final gathering): 1 for delta lobes, falling smoothly with roughness for glossy ones
//! ([`caustic_weight`]). Any weight in `[0, 1]` gives a consistent image, since the two
//! estimators split the light between them; the weight only decides which one carries which
//! share, and so the noise.

use super::{Bsdf, BsdfSample, TransportMode, flip_z};
use crate::math::{Rgb, Vec2, Vec3, warp};
use crate::texture::TexPoint;

/// One of the two parts of a BSDF.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    Diffuse,
    Rest,
}

/// Share of a glossy lobe of roughness `alpha` (the larger microfacet α) that the caustic map
/// carries: `1 / (1 + (α/α₀)³)` with `α₀ = 0.15`, continuous and strictly decreasing from 1 at a
/// mirror (α → 0) towards 0 for rough lobes, where final gathering's BSDF sampling works well
/// (0.96 at α = 0.05, 0.5 at 0.15, 0.11 at 0.3, 0.03 at 0.5).
#[inline]
pub fn caustic_weight(alpha: f32) -> f32 {
    let x = (alpha.max(0.0) / 0.15).powi(3);
    1.0 / (1.0 + x)
}

impl Bsdf {
    /// True when `part` is not empty.
    pub fn has_part(&self, part: Part) -> bool {
        let l = self.lobes();
        match part {
            Part::Diffuse => l.diffuse,
            Part::Rest => l.glossy || l.delta,
        }
    }

    /// Probability that [`Bsdf::sample`] picks the rest at `wi` (0 without a rest, 1 without
    /// a diffuse part). Photon tracing uses it to follow one part at a time.
    pub fn rest_probability(&self, uv: TexPoint, wi: Vec3) -> f32 {
        self.rest_probability_at(uv, wi)
    }

    pub(super) fn rest_probability_at(&self, uv: TexPoint, wi: Vec3) -> f32 {
        match self {
            Bsdf::Plastic(p) => p.rest_probability(wi),
            Bsdf::RoughPlastic(p) => p.rest_probability(wi),
            Bsdf::Phong(p) => p.rest_probability(wi),
            Bsdf::Principled(p) => p.rest_probability(uv, wi),
            Bsdf::PrincipledThin(p) => p.rest_probability(uv),
            Bsdf::Mask(m) => m.nested.rest_probability_at(uv, wi),
            Bsdf::NormalMap(n) => n.nested.rest_probability_at(uv, n.frame(uv, wi).to_local(wi)),
            Bsdf::Blend(b) => b.rest_probability(uv, wi),
            Bsdf::TwoSided(front, back) => {
                if wi.z >= 0.0 {
                    front.rest_probability_at(uv, wi)
                } else {
                    back.rest_probability_at(uv, flip_z(wi))
                }
            }
            _ => {
                if self.has_part(Part::Rest) {
                    1.0
                } else {
                    0.0
                }
            }
        }
    }

    /// The part's BSDF times `|cos θo|`.
    pub fn eval_part(&self, part: Part, uv: TexPoint, wi: Vec3, wo: Vec3, mode: TransportMode) -> Rgb {
        match self {
            Bsdf::Plastic(p) => match part {
                Part::Diffuse => p.eval(uv, wi, wo, mode),
                Part::Rest => Rgb::BLACK,
            },
            Bsdf::RoughPlastic(p) => match part {
                Part::Diffuse => p.eval_base(uv, wi, wo),
                Part::Rest => p.eval_coating(uv, wi, wo),
            },
            Bsdf::Phong(p) => match part {
                Part::Diffuse => p.eval_diffuse(uv, wi, wo),
                Part::Rest => p.eval_lobe(uv, wi, wo),
            },
            Bsdf::Principled(p) => p.eval_impl(Some(part), uv, wi, wo, mode),
            Bsdf::PrincipledThin(p) => p.eval_impl(Some(part), uv, wi, wo),
            Bsdf::Mask(m) => m.nested.eval_part(part, uv, wi, wo, mode),
            Bsdf::Blend(b) => b.eval_impl(Some(part), uv, wi, wo, mode),
            Bsdf::NormalMap(n) => n.eval_impl(Some(part), uv, wi, wo, mode),
            Bsdf::TwoSided(front, back) => {
                if wi.z >= 0.0 {
                    front.eval_part(part, uv, wi, wo, mode)
                } else {
                    back.eval_part(part, uv, flip_z(wi), flip_z(wo), mode)
                }
            }
            _ => {
                if self.has_part(part) {
                    self.eval(uv, wi, wo, mode)
                } else {
                    Rgb::BLACK
                }
            }
        }
    }

    /// Density of [`Bsdf::sample_part`] producing `wo` (non-delta lobes only).
    pub fn pdf_part(&self, part: Part, uv: TexPoint, wi: Vec3, wo: Vec3) -> f32 {
        match self {
            Bsdf::Plastic(_) | Bsdf::RoughPlastic(_) => match part {
                Part::Diffuse => {
                    if wi.z > 0.0 {
                        warp::cosine_hemisphere_pdf(wo)
                    } else {
                        0.0
                    }
                }
                Part::Rest => match self {
                    Bsdf::RoughPlastic(p) => p.pdf_coating(wi, wo),
                    _ => 0.0,
                },
            },
            Bsdf::Phong(p) => match part {
                Part::Diffuse if wi.z > 0.0 => warp::cosine_hemisphere_pdf(wo),
                Part::Diffuse => 0.0,
                Part::Rest => p.pdf_lobe(uv, wi, wo),
            },
            Bsdf::Principled(p) => p.pdf_impl(Some(part), uv, wi, wo),
            Bsdf::PrincipledThin(p) => p.pdf_impl(Some(part), uv, wi, wo),
            Bsdf::Mask(m) => m.nested.pdf_part(part, uv, wi, wo),
            Bsdf::Blend(b) => b.pdf_impl(Some(part), uv, wi, wo),
            Bsdf::NormalMap(n) => n.pdf_impl(Some(part), uv, wi, wo),
            Bsdf::TwoSided(front, back) => {
                if wi.z >= 0.0 {
                    front.pdf_part(part, uv, wi, wo)
                } else {
                    back.pdf_part(part, uv, flip_z(wi), flip_z(wo))
                }
            }
            _ => {
                if self.has_part(part) {
                    self.pdf(uv, wi, wo)
                } else {
                    0.0
                }
            }
        }
    }

    /// Samples `wo` from the part alone; the weight is `eval_part / pdf_part` (for delta lobes,
    /// their throughput). `None` when the part is empty or the sample is absorbed.
    pub fn sample_part(
        &self,
        part: Part,
        uv: TexPoint,
        wi: Vec3,
        u1: f32,
        u2: Vec2,
        mode: TransportMode,
    ) -> Option<BsdfSample> {
        let s = match self {
            Bsdf::Plastic(_) | Bsdf::RoughPlastic(_) => match part {
                Part::Diffuse => {
                    if wi.z <= 0.0 {
                        return None;
                    }
                    let wo = warp::square_to_cosine_hemisphere(u2);
                    let pdf = warp::cosine_hemisphere_pdf(wo);
                    let value = self.eval_part(Part::Diffuse, uv, wi, wo, mode);
                    (pdf > 0.0).then(|| BsdfSample { wo, weight: value / pdf, pdf, eta: 1.0, delta: false })?
                }
                Part::Rest => match self {
                    Bsdf::Plastic(p) => p.sample_coating(uv, wi)?,
                    Bsdf::RoughPlastic(p) => p.sample_coating(uv, wi, u2)?,
                    _ => return None,
                },
            },
            Bsdf::Phong(p) => match part {
                Part::Diffuse => {
                    if wi.z <= 0.0 {
                        return None;
                    }
                    let wo = warp::square_to_cosine_hemisphere(u2);
                    let pdf = warp::cosine_hemisphere_pdf(wo);
                    let value = p.eval_diffuse(uv, wi, wo);
                    (pdf > 0.0).then(|| BsdfSample { wo, weight: value / pdf, pdf, eta: 1.0, delta: false })?
                }
                Part::Rest => p.sample_lobe(uv, wi, u2)?,
            },
            Bsdf::Principled(p) => p.sample_impl(Some(part), uv, wi, u1, u2, mode)?,
            Bsdf::PrincipledThin(p) => p.sample_impl(Some(part), uv, wi, u1, u2, mode)?,
            Bsdf::Mask(m) => m.nested.sample_part(part, uv, wi, u1, u2, mode)?,
            Bsdf::Blend(b) => b.sample_impl(Some(part), uv, wi, u1, u2, mode)?,
            Bsdf::NormalMap(n) => n.sample_impl(Some(part), uv, wi, u1, u2, mode)?,
            Bsdf::TwoSided(front, back) => {
                if wi.z >= 0.0 {
                    front.sample_part(part, uv, wi, u1, u2, mode)?
                } else {
                    let mut s = back.sample_part(part, uv, flip_z(wi), u1, u2, mode)?;
                    s.wo = flip_z(s.wo);
                    s
                }
            }
            _ => {
                if !self.has_part(part) {
                    return None;
                }
                self.sample(uv, wi, u1, u2, mode)?
            }
        };
        (s.weight.is_finite() && s.pdf > 0.0 && s.pdf.is_finite() && s.wo.is_finite()).then_some(s)
    }

    /// The caustic weight of the rest on the side of `wi` (see the module): 1 for delta lobes,
    /// [`caustic_weight`] of the roughness for glossy ones, 0 without a rest or for `null`.
    pub fn rest_caustic_weight(&self, wi: Vec3) -> f32 {
        match self {
            Bsdf::Null | Bsdf::Diffuse(_) => 0.0,
            Bsdf::Dielectric(_) | Bsdf::ThinDielectric(_) | Bsdf::Conductor(_) | Bsdf::Plastic(_) => 1.0,
            Bsdf::RoughConductor(b) => caustic_weight(b.distribution.alpha_u.max(b.distribution.alpha_v)),
            Bsdf::RoughDielectric(b) => caustic_weight(b.distribution.alpha_u.max(b.distribution.alpha_v)),
            Bsdf::RoughPlastic(p) => caustic_weight(p.alpha()),
            Bsdf::Phong(p) => p.caustic_weight(),
            Bsdf::Principled(p) => caustic_weight(p.mean_alpha()),
            Bsdf::PrincipledThin(p) => caustic_weight(p.mean_alpha()),
            Bsdf::Mask(m) => m.nested.rest_caustic_weight(wi),
            Bsdf::NormalMap(n) => n.nested.rest_caustic_weight(wi),
            Bsdf::Blend(b) => {
                // by the weight's mean: the same at both ends of a light path
                let w = b.mean_weight();
                let [b0, b1] = &*b.bsdfs;
                let (r0, r1) = (b0.has_part(Part::Rest), b1.has_part(Part::Rest));
                let (q0, q1) = (if r0 { 1.0 - w } else { 0.0 }, if r1 { w } else { 0.0 });
                if q0 + q1 <= 0.0 {
                    0.0
                } else {
                    (q0 * b0.rest_caustic_weight(wi) + q1 * b1.rest_caustic_weight(wi)) / (q0 + q1)
                }
            }
            Bsdf::TwoSided(front, back) => {
                if wi.z >= 0.0 {
                    front.rest_caustic_weight(wi)
                } else {
                    back.rest_caustic_weight(flip_z(wi))
                }
            }
        }
    }

    /// True when some side of the BSDF can focus light into a caustic (a rest part with a
    /// caustic weight above zero): the caustic photon pass aims at such shapes.
    pub fn focuses_caustics(&self) -> bool {
        match self {
            Bsdf::TwoSided(front, back) => front.focuses_caustics() || back.focuses_caustics(),
            Bsdf::Mask(m) => m.nested.focuses_caustics(),
            Bsdf::NormalMap(n) => n.nested.focuses_caustics(),
            Bsdf::Blend(b) => b.bsdfs.iter().any(|x| x.focuses_caustics()),
            b => b.rest_caustic_weight(Vec3::Z) > 0.0,
        }
    }
}
