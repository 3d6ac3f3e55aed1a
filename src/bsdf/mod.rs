//! Surface scattering: a closed set of BSDFs with sampling, evaluation and densities.
//!
//! Conventions follow Mitsuba 3: directions are in the local shading frame (normal +z), `wi`
//! points towards where the path came from (the camera, or the light for photons), `wo` is the
//! scattered direction, and [`Bsdf::eval`] returns the BSDF times the foreshortening
//! `|cos θo|`. A sample's `weight` is `eval / pdf` (for delta lobes: the lobe's throughput).
//! Every sampler is checked by a chi-square test and a white-furnace test in `tests.rs`.

mod adapters;
mod conductor;
mod dielectric;
mod diffuse;
pub mod fresnel;
pub mod microfacet;
mod parts;
mod phong;
mod plastic;
mod principled;

pub use adapters::{Blend, Mask, NormalMap, Perturbation};
pub use conductor::{Conductor, IorTexture, RoughConductor};
pub use dielectric::{Dielectric, RoughDielectric, ThinDielectric};
pub use diffuse::Diffuse;
pub use microfacet::{AlphaTexture, Microfacet, MicrofacetType};
pub use parts::{Part, caustic_weight};
pub use phong::Phong;
pub use plastic::{Plastic, RoughPlastic};
pub use principled::{Principled, PrincipledThin};

use crate::math::{Rgb, Vec2, Vec3};
use crate::texture::TexPoint;

/// Which quantity a path carries: radiance (camera paths) or importance/power (photons).
/// Refraction scales radiance by `1/η²` but not power, and shading normals need Veach's
/// correction for the adjoint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TransportMode {
    Radiance,
    Importance,
}

/// A sampled scattering direction.
#[derive(Clone, Copy, Debug)]
pub struct BsdfSample {
    /// Outgoing direction in the local frame.
    pub wo: Vec3,
    /// `eval(wi, wo) / pdf`: the throughput factor for this sample.
    pub weight: Rgb,
    /// Density per unit solid angle (for a delta lobe: the discrete probability of the lobe).
    pub pdf: f32,
    /// Relative index of refraction crossed (`η_t/η_i`), 1 for reflection.
    pub eta: f32,
    /// True for a perfectly specular (delta) lobe.
    pub delta: bool,
}

/// What kinds of lobes a BSDF has, for integrators choosing where to store photons and where to
/// sample lights.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Lobes {
    /// A Lambertian-like lobe.
    pub diffuse: bool,
    /// A rough (non-delta, non-diffuse) lobe.
    pub glossy: bool,
    /// A perfectly specular lobe.
    pub delta: bool,
    /// Light passes through the surface.
    pub transmission: bool,
}

impl Lobes {
    /// True when every lobe is a delta (light sampling is useless).
    pub fn delta_only(&self) -> bool {
        self.delta && !self.diffuse && !self.glossy
    }

    /// True when some lobe can be evaluated for arbitrary direction pairs.
    pub fn has_smooth(&self) -> bool {
        self.diffuse || self.glossy
    }

    /// The lobes of either.
    fn union(self, other: Lobes) -> Lobes {
        Lobes {
            diffuse: self.diffuse || other.diffuse,
            glossy: self.glossy || other.glossy,
            delta: self.delta || other.delta,
            transmission: self.transmission || other.transmission,
        }
    }
}

/// A surface's scattering model (Mitsuba's plugins of the same names).
#[derive(Clone, Debug)]
pub enum Bsdf {
    Diffuse(Diffuse),
    Dielectric(Dielectric),
    ThinDielectric(ThinDielectric),
    RoughDielectric(RoughDielectric),
    Conductor(Conductor),
    RoughConductor(RoughConductor),
    Plastic(Plastic),
    RoughPlastic(RoughPlastic),
    /// Mitsuba 0.6's `phong`: Lambertian plus a normalised Phong lobe.
    Phong(Phong),
    /// Scatters on both sides: `front` for `wi.z > 0`, `back` (mirrored to the front) otherwise.
    TwoSided(Box<Bsdf>, Box<Bsdf>),
    /// Does nothing: paths pass straight through (Mitsuba's `null`).
    Null,
    /// An opacity texture over a BSDF (Mitsuba's `mask`); applied where rays hit surfaces.
    Mask(Mask),
    /// A texture-weighted mix of two BSDFs (Mitsuba's `blendbsdf`).
    Blend(Blend),
    /// A BSDF in a frame perturbed by a normal texture (Mitsuba's `normalmap`).
    NormalMap(NormalMap),
    /// Burley's principled BSDF as Mitsuba 3 has it (`principled`).
    Principled(Box<Principled>),
    /// The thin-sheet principled BSDF (`principledthin`).
    PrincipledThin(Box<PrincipledThin>),
}

macro_rules! dispatch {
    ($self:expr, $b:ident => $e:expr, $two:pat => $t:expr, null => $n:expr) => {
        match $self {
            Bsdf::Diffuse($b) => $e,
            Bsdf::Dielectric($b) => $e,
            Bsdf::ThinDielectric($b) => $e,
            Bsdf::RoughDielectric($b) => $e,
            Bsdf::Conductor($b) => $e,
            Bsdf::RoughConductor($b) => $e,
            Bsdf::Plastic($b) => $e,
            Bsdf::RoughPlastic($b) => $e,
            Bsdf::Phong($b) => $e,
            Bsdf::Mask($b) => $e,
            Bsdf::Blend($b) => $e,
            Bsdf::NormalMap($b) => $e,
            Bsdf::Principled($b) => $e,
            Bsdf::PrincipledThin($b) => $e,
            $two => $t,
            Bsdf::Null => $n,
        }
    };
}

#[inline]
fn flip_z(v: Vec3) -> Vec3 {
    Vec3::new(v.x, v.y, -v.z)
}

impl Bsdf {
    /// The BSDF that scatters light arriving from `wi`, and whether its frame is this one
    /// mirrored (`z → −z`): a two-sided BSDF's front, or its back for `wi` below the surface;
    /// any other BSDF itself. [`Bsdf::sample`], [`Bsdf::eval`] and [`Bsdf::pdf`] pick the side
    /// first and then match once, rather than calling themselves for it. Cost: a compare.
    #[inline(always)]
    fn side_at(&self, wi: Vec3) -> (&Bsdf, bool) {
        match self {
            Bsdf::TwoSided(front, back) => {
                if wi.z >= 0.0 {
                    (front, false)
                } else {
                    (back, true)
                }
            }
            _ => (self, false),
        }
    }

    /// Samples `wo` for `wi`; `u1` picks a lobe, `u2` the direction. `None` when the sample is
    /// absorbed or invalid. Cost: O(1).
    #[inline]
    pub fn sample(&self, uv: TexPoint, wi: Vec3, u1: f32, u2: Vec2, mode: TransportMode) -> Option<BsdfSample> {
        let (side, mirrored) = self.side_at(wi);
        let wi = if mirrored { flip_z(wi) } else { wi };
        let mut s = dispatch!(side, b => b.sample(uv, wi, u1, u2, mode),
            Bsdf::TwoSided(..) => side.sample(uv, wi, u1, u2, mode),
            null => Some(BsdfSample { wo: -wi, weight: Rgb::WHITE, pdf: 1.0, eta: 1.0, delta: true }))?;
        if mirrored {
            s.wo = flip_z(s.wo);
        }
        (s.weight.is_finite() && s.pdf > 0.0 && s.pdf.is_finite() && s.wo.is_finite()).then_some(s)
    }

    /// The BSDF times `|cos θo|` for the pair; zero for delta lobes. Cost: O(1).
    #[inline]
    pub fn eval(&self, uv: TexPoint, wi: Vec3, wo: Vec3, mode: TransportMode) -> Rgb {
        let (side, mirrored) = self.side_at(wi);
        let (wi, wo) = if mirrored { (flip_z(wi), flip_z(wo)) } else { (wi, wo) };
        dispatch!(side, b => b.eval(uv, wi, wo, mode),
            Bsdf::TwoSided(..) => side.eval(uv, wi, wo, mode),
            null => Rgb::BLACK)
    }

    /// Density of [`Bsdf::sample`] producing `wo` (non-delta lobes only). Cost: O(1).
    #[inline]
    pub fn pdf(&self, uv: TexPoint, wi: Vec3, wo: Vec3) -> f32 {
        let (side, mirrored) = self.side_at(wi);
        let (wi, wo) = if mirrored { (flip_z(wi), flip_z(wo)) } else { (wi, wo) };
        dispatch!(side, b => b.pdf(uv, wi, wo),
            Bsdf::TwoSided(..) => side.pdf(uv, wi, wo),
            null => 0.0)
    }

    /// At a dispersive interface (a dielectric with an index per wavelength) hit by a
    /// spectral path: each wavelength's probability or density of the sample `bs` (drawn with
    /// the hero wavelength, channel 0) over the hero's, for hero-wavelength MIS
    /// ([`crate::transport::continuation::PathState::wavelength_pdfs`]). `None` everywhere
    /// else, where every wavelength samples alike, and in RGB transport (no wavelengths, so no
    /// dispersion), which is answered before anything else is read. Cost: a match, and at a
    /// dispersive interface a Fresnel term or a density per wavelength.
    #[inline(always)]
    pub fn wavelength_pdfs(&self, uv: TexPoint, wi: Vec3, bs: &BsdfSample) -> Option<Rgb> {
        uv.wavelengths.get()?;
        match self {
            Bsdf::Dielectric(d) => d.wavelength_pdfs(uv, wi, bs),
            Bsdf::ThinDielectric(d) => d.wavelength_pdfs(uv, wi, bs),
            Bsdf::RoughDielectric(d) => d.wavelength_pdfs(uv, wi, bs),
            _ => None,
        }
    }

    /// Each wavelength's density of sampling `wo` from `wi` (channel 0 the hero's, which
    /// [`Bsdf::pdf`] gives) where the BSDF is a rough dispersive interface hit by a spectral
    /// path; `None` where every wavelength has [`Bsdf::pdf`] (as in RGB transport, answered
    /// first). Cost: a density per wavelength.
    #[inline(always)]
    pub fn pdfs(&self, uv: TexPoint, wi: Vec3, wo: Vec3) -> Option<Rgb> {
        uv.wavelengths.get()?;
        match self {
            Bsdf::RoughDielectric(d) => d.pdfs(uv, wi, wo),
            _ => None,
        }
    }

    /// True where going from `wi` to `wo` (shading frame) refracts through a dispersive
    /// dielectric (smooth or rough): each wavelength bends its own way there, unlike a
    /// reflection or a thin sheet's straight passage, which every wavelength takes alike.
    /// Cost: a match.
    #[inline]
    pub fn splits_wavelengths(&self, wi: Vec3, wo: Vec3) -> bool {
        let refracts = wi.z * wo.z < 0.0;
        match self {
            Bsdf::Dielectric(d) => refracts && d.dispersion.is_some(),
            Bsdf::RoughDielectric(d) => refracts && d.dispersion.is_some(),
            _ => false,
        }
    }

    /// True for a dielectric whose index depends on wavelength (in a spectral scene). Cost: a
    /// match.
    pub fn is_dispersive(&self) -> bool {
        match self {
            Bsdf::Dielectric(d) => d.dispersion.is_some(),
            Bsdf::ThinDielectric(d) => d.dispersion.is_some(),
            Bsdf::RoughDielectric(d) => d.dispersion.is_some(),
            _ => false,
        }
    }

    /// The lobes present. Cost: a match per side for the plain BSDFs and `twosided` over them
    /// (a call per nested BSDF only under `mask`, `normalmap`, `bumpmap` and `blendbsdf`).
    pub fn lobes(&self) -> Lobes {
        match self {
            Bsdf::TwoSided(front, back) => Self::two_sided_lobes(front, back),
            _ => self.side_lobes(),
        }
    }

    /// The lobes of a two-sided BSDF's sides. The loader refuses a two-sided side, so each
    /// side is one inlined match rather than a call; kept out of [`Bsdf::lobes`] so that the
    /// one-sided case does not pay for this one's registers.
    #[inline(never)]
    fn two_sided_lobes(front: &Bsdf, back: &Bsdf) -> Lobes {
        front.side_lobes().union(back.side_lobes())
    }

    /// [`Bsdf::lobes`] of one side (a two-sided BSDF, which no side is, asks `lobes`).
    #[inline(always)]
    fn side_lobes(&self) -> Lobes {
        dispatch!(self, b => b.lobes(),
            Bsdf::TwoSided(..) => self.lobes(),
            null => Lobes { delta: true, transmission: true, ..Default::default() })
    }

    /// Diffuse reflectance at `uv` where the BSDF has a Lambertian lobe (used by photon
    /// Russian roulette and for AOVs); black otherwise.
    pub fn diffuse_reflectance(&self, uv: TexPoint, wi: Vec3) -> Rgb {
        match self {
            Bsdf::Diffuse(d) => d.reflectance.eval(uv),
            Bsdf::Plastic(p) => p.diffuse_reflectance.eval(uv),
            Bsdf::RoughPlastic(p) => p.diffuse_reflectance.eval(uv),
            Bsdf::Phong(p) => p.diffuse_reflectance.eval(uv),
            Bsdf::Principled(p) => p.diffuse_reflectance(uv),
            Bsdf::PrincipledThin(p) => p.diffuse_reflectance(uv),
            Bsdf::Mask(m) => m.nested.diffuse_reflectance(uv, wi),
            Bsdf::NormalMap(n) => n.nested.diffuse_reflectance(uv, n.frame(uv, wi).to_local(wi)),
            Bsdf::Blend(b) => {
                let w = b.weight_at(uv);
                b.bsdfs[0].diffuse_reflectance(uv, wi) * (1.0 - w) + b.bsdfs[1].diffuse_reflectance(uv, wi) * w
            }
            Bsdf::TwoSided(front, back) => {
                if wi.z >= 0.0 {
                    front.diffuse_reflectance(uv, wi)
                } else {
                    back.diffuse_reflectance(uv, flip_z(wi))
                }
            }
            _ => Rgb::BLACK,
        }
    }

    /// The reflectance when the BSDF (on the side `wi` is on) is purely Lambertian, so that
    /// outgoing radiance is `ρ/π · E`; `None` for anything else.
    pub fn lambertian(&self, uv: TexPoint, wi: Vec3) -> Option<Rgb> {
        match self {
            Bsdf::Diffuse(d) => Some(if wi.z > 0.0 { d.reflectance.eval(uv) } else { Rgb::BLACK }),
            Bsdf::Mask(m) => m.nested.lambertian(uv, wi),
            Bsdf::Blend(b) => {
                let w = b.weight_at(uv);
                Some(b.bsdfs[0].lambertian(uv, wi)? * (1.0 - w) + b.bsdfs[1].lambertian(uv, wi)? * w)
            }
            Bsdf::TwoSided(front, back) => {
                if wi.z >= 0.0 {
                    front.lambertian(uv, wi)
                } else {
                    back.lambertian(uv, flip_z(wi))
                }
            }
            _ => None,
        }
    }

    /// The reflectance where the BSDF, on the side `wi` is on, is one Lambertian lobe sampled
    /// by the cosine: then for every `wo` on that side `eval = ρ/π · |cos θo|` and
    /// `pdf(wi, wo) = pdf(wo, wi)·|cos θo|/|cos θi| = |cos θo|/π`, and both are zero on the other
    /// side. Stricter than [`Bsdf::lambertian`], which also answers for the back of a
    /// one-sided diffuse surface (black) and for blends whose parts face different ways; `None`
    /// there and for anything else. Cost: the reflectance's texture lookups.
    pub fn lambertian_lobe(&self, uv: TexPoint, wi: Vec3) -> Option<Rgb> {
        match self {
            Bsdf::Diffuse(d) => (wi.z > 0.0).then(|| d.reflectance.eval(uv)),
            Bsdf::Mask(m) => m.nested.lambertian_lobe(uv, wi),
            Bsdf::Blend(b) => {
                let w = b.weight_at(uv);
                Some(b.bsdfs[0].lambertian_lobe(uv, wi)? * (1.0 - w) + b.bsdfs[1].lambertian_lobe(uv, wi)? * w)
            }
            Bsdf::TwoSided(front, back) => {
                if wi.z >= 0.0 {
                    front.lambertian_lobe(uv, wi)
                } else {
                    back.lambertian_lobe(uv, flip_z(wi))
                }
            }
            _ => None,
        }
    }

    /// True for the `null` BSDF (paths pass through without scattering).
    pub fn is_null(&self) -> bool {
        matches!(self, Bsdf::Null)
    }

    /// The weight with which light passes straight through (Mitsuba's null component): one for
    /// `null`, the sheet's transmission for `thindielectric`, zero for the rest. Volume
    /// integrators let shadow rays through such surfaces and do not count the crossing as a
    /// bounce. Cost: O(1).
    pub fn null_transmission(&self, uv: TexPoint, wi: Vec3) -> Rgb {
        match self {
            Bsdf::Null => Rgb::WHITE,
            Bsdf::ThinDielectric(b) => b.null_transmission(uv, wi),
            Bsdf::Mask(m) => m.nested.null_transmission(uv, wi),
            Bsdf::NormalMap(n) => n.nested.null_transmission(uv, wi),
            Bsdf::Blend(b) => {
                let w = b.weight_at(uv);
                b.bsdfs[0].null_transmission(uv, wi) * (1.0 - w) + b.bsdfs[1].null_transmission(uv, wi) * w
            }
            _ => Rgb::BLACK,
        }
    }

    /// True when `bs`, sampled for `wi`, went straight through a null component (see
    /// [`Bsdf::null_transmission`]).
    #[inline]
    pub fn is_null_sample(&self, wi: Vec3, bs: &BsdfSample) -> bool {
        match self {
            Bsdf::Null => true,
            Bsdf::ThinDielectric(_) => bs.delta && bs.wo == -wi,
            Bsdf::Mask(m) => m.nested.is_null_sample(wi, bs),
            Bsdf::NormalMap(n) => n.nested.is_null_sample(wi, bs),
            Bsdf::Blend(b) => b.bsdfs.iter().any(|x| x.has_null_component()) && bs.delta && bs.wo == -wi,
            _ => false,
        }
    }

    /// True when some component passes light straight through.
    pub fn has_null_component(&self) -> bool {
        match self {
            Bsdf::Null | Bsdf::ThinDielectric(_) => true,
            Bsdf::Mask(m) => m.nested.has_null_component(),
            Bsdf::NormalMap(n) => n.nested.has_null_component(),
            Bsdf::Blend(b) => b.bsdfs.iter().any(|x| x.has_null_component()),
            _ => false,
        }
    }

    /// The opacity of a `mask` at `uv` on the side `wi` is on (`None`: the BSDF has no mask,
    /// it is opaque). Rays pass a masked hit with probability `1 − opacity`. Cost: one
    /// texture lookup.
    #[inline]
    pub fn opacity(&self, uv: TexPoint, wi: Vec3) -> Option<f32> {
        match self {
            Bsdf::Mask(m) => Some(m.opacity_at(uv)),
            Bsdf::TwoSided(front, back) => {
                if wi.z >= 0.0 {
                    front.opacity(uv, wi)
                } else {
                    back.opacity(uv, flip_z(wi))
                }
            }
            _ => None,
        }
    }

    /// The bump map (height texture and scale) of the side `wi` is on, looked through
    /// `twosided` and `mask`; `None` without one. Cost: O(1).
    pub fn bump(&self, wi: Vec3) -> Option<(&crate::texture::Texture, f32)> {
        match self {
            Bsdf::NormalMap(NormalMap { normals: Perturbation::Bump { height, scale }, .. }) => Some((height, *scale)),
            Bsdf::Mask(m) => m.nested.bump(wi),
            Bsdf::TwoSided(front, back) => {
                if wi.z >= 0.0 {
                    front.bump(wi)
                } else {
                    back.bump(flip_z(wi))
                }
            }
            _ => None,
        }
    }

    /// True when the BSDF holds a `bumpmap` anywhere.
    #[inline]
    pub fn has_bump(&self) -> bool {
        match self {
            Bsdf::NormalMap(n) => matches!(n.normals, Perturbation::Bump { .. }) || n.nested.has_bump(),
            Bsdf::Mask(m) => m.nested.has_bump(),
            Bsdf::Blend(b) => b.bsdfs.iter().any(|x| x.has_bump()),
            Bsdf::TwoSided(front, back) => front.has_bump() || back.has_bump(),
            _ => false,
        }
    }

    /// True when some side of the BSDF is a `mask`.
    pub fn has_mask(&self) -> bool {
        match self {
            Bsdf::Mask(_) => true,
            Bsdf::TwoSided(front, back) => front.has_mask() || back.has_mask(),
            _ => false,
        }
    }
}

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_dispersion;
#[cfg(test)]
mod tests_principled;
#[cfg(test)]
mod tests_wrappers;
