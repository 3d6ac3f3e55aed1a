//! BSDFs that wrap others (Mitsuba 3's `mask`, `blendbsdf`, `normalmap`).
//!
//! * [`Mask`] scatters as its nested BSDF: the opacity is applied where rays meet surfaces
//!   ([`crate::scene::Scene::intersect`] lets a ray through a masked hit with probability
//!   `1 − opacity`), so transparent parts pass camera rays, shadow rays and photons without a
//!   bounce, and every integrator sees the same thing.
//! * [`Blend`] is `(1 − w)·f₀ + w·f₁` with a texture weight `w`; each component is sampled with
//!   its weight's probability and the sample's density is the mixture's.
//! * [`NormalMap`] evaluates its nested BSDF in a frame whose normal is `2·t − 1` for a texture
//!   value `t` (in the shading frame), or a bump map's normal; directions on opposite sides of the two frames' horizons
//!   are dropped, and (by default, as Mitsuba 3.9) a normal facing away from `wi` is mirrored
//!   and the response is attenuated by a shadow-terminator term.

use super::{Bsdf, BsdfSample, Lobes, Part, TransportMode};
use crate::math::{Frame, Rgb, Vec2, Vec3};
use crate::texture::{TexPoint, Texture};

/// Mitsuba's `mask`: an opacity texture over a nested BSDF (see the module).
#[derive(Clone, Debug)]
pub struct Mask {
    /// Opacity (the texture's scalar value, [`Texture::eval_1`], clamped to `[0, 1]`).
    pub opacity: Texture,
    pub nested: Box<Bsdf>,
}

impl Mask {
    /// Opacity at `uv`, in `[0, 1]`. Cost: one texture lookup.
    #[inline]
    pub fn opacity_at(&self, uv: TexPoint) -> f32 {
        let o = self.opacity.eval_1(uv);
        if o.is_nan() { 1.0 } else { o.clamp(0.0, 1.0) }
    }

    pub(super) fn sample(&self, uv: TexPoint, wi: Vec3, u1: f32, u2: Vec2, m: TransportMode) -> Option<BsdfSample> {
        self.nested.sample(uv, wi, u1, u2, m)
    }

    pub(super) fn eval(&self, uv: TexPoint, wi: Vec3, wo: Vec3, m: TransportMode) -> Rgb {
        self.nested.eval(uv, wi, wo, m)
    }

    pub(super) fn pdf(&self, uv: TexPoint, wi: Vec3, wo: Vec3) -> f32 {
        self.nested.pdf(uv, wi, wo)
    }

    pub(super) fn lobes(&self) -> Lobes {
        self.nested.lobes()
    }
}

/// Mitsuba's `blendbsdf`: `(1 − w)·f₀ + w·f₁`.
#[derive(Clone, Debug)]
pub struct Blend {
    /// The weight of the second BSDF ([`Texture::eval_1`], clamped to `[0, 1]`).
    pub weight: Texture,
    pub bsdfs: Box<[Bsdf; 2]>,
}

impl Blend {
    /// The weight of the second BSDF at `uv`, in `[0, 1]`. Cost: one texture lookup.
    #[inline]
    pub fn weight_at(&self, uv: TexPoint) -> f32 {
        let w = self.weight.eval_1(uv);
        if w.is_nan() { 0.0 } else { w.clamp(0.0, 1.0) }
    }

    /// The weight's mean over the texture (for quantities that must not vary over the surface).
    pub fn mean_weight(&self) -> f32 {
        self.weight.mean().luminance().clamp(0.0, 1.0)
    }

    /// Probabilities of picking each component for `part` (`None`: all of them), by weight
    /// among the components that have the part.
    fn picks(&self, uv: TexPoint, part: Option<Part>) -> [f32; 2] {
        let w = self.weight_at(uv);
        let mut q = [1.0 - w, w];
        if let Some(part) = part {
            for (i, b) in self.bsdfs.iter().enumerate() {
                if !b.has_part(part) {
                    q[i] = 0.0;
                }
            }
            let s = q[0] + q[1];
            if s > 0.0 {
                q = [q[0] / s, q[1] / s];
            }
        }
        q
    }

    /// Samples the whole BSDF (`part` `None`) or one part; weights are the mixture's value over
    /// the mixture's density (delta lobes: their throughput times weight over pick probability).
    pub(super) fn sample_impl(
        &self,
        part: Option<Part>,
        uv: TexPoint,
        wi: Vec3,
        u1: f32,
        u2: Vec2,
        m: TransportMode,
    ) -> Option<BsdfSample> {
        let w = self.weight_at(uv);
        let q = self.picks(uv, part);
        let (i, u1) = if u1 < q[0] {
            (0, (u1 / q[0]).min(1.0 - f32::EPSILON))
        } else {
            (1, ((u1 - q[0]) / q[1]).clamp(0.0, 1.0 - f32::EPSILON))
        };
        if q[i] <= 0.0 {
            return None;
        }
        let b = &self.bsdfs[i];
        let mut s = match part {
            None => b.sample(uv, wi, u1, u2, m)?,
            Some(p) => b.sample_part(p, uv, wi, u1, u2, m)?,
        };
        let wt = [1.0 - w, w];
        if s.delta {
            s.weight *= wt[i] / q[i];
            s.pdf *= q[i];
            return Some(s);
        }
        let pdf = self.pdf_impl(part, uv, wi, s.wo);
        if !(pdf > 0.0) {
            return None;
        }
        s.weight = self.eval_impl(part, uv, wi, s.wo, m) / pdf;
        s.pdf = pdf;
        Some(s)
    }

    pub(super) fn eval_impl(&self, part: Option<Part>, uv: TexPoint, wi: Vec3, wo: Vec3, m: TransportMode) -> Rgb {
        let w = self.weight_at(uv);
        let f = |b: &Bsdf| match part {
            None => b.eval(uv, wi, wo, m),
            Some(p) => b.eval_part(p, uv, wi, wo, m),
        };
        let mut sum = Rgb::BLACK;
        for (i, wt) in [1.0 - w, w].into_iter().enumerate() {
            if wt > 0.0 {
                sum += f(&self.bsdfs[i]) * wt;
            }
        }
        sum
    }

    pub(super) fn pdf_impl(&self, part: Option<Part>, uv: TexPoint, wi: Vec3, wo: Vec3) -> f32 {
        let q = self.picks(uv, part);
        let mut sum = 0.0;
        for (i, qi) in q.into_iter().enumerate() {
            if qi > 0.0 {
                let b = &self.bsdfs[i];
                sum += qi
                    * match part {
                        None => b.pdf(uv, wi, wo),
                        Some(p) => b.pdf_part(p, uv, wi, wo),
                    };
            }
        }
        sum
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
        let (a, b) = (self.bsdfs[0].lobes(), self.bsdfs[1].lobes());
        Lobes {
            diffuse: a.diffuse || b.diffuse,
            glossy: a.glossy || b.glossy,
            delta: a.delta || b.delta,
            transmission: a.transmission || b.transmission,
        }
    }

    /// Probability that [`Bsdf::sample`] picks the rest.
    pub(super) fn rest_probability(&self, uv: TexPoint, wi: Vec3) -> f32 {
        let w = self.weight_at(uv);
        (1.0 - w) * self.bsdfs[0].rest_probability_at(uv, wi) + w * self.bsdfs[1].rest_probability_at(uv, wi)
    }
}

/// Where a perturbed frame's normal comes from.
#[derive(Clone, Debug)]
pub enum Perturbation {
    /// Mitsuba's `normalmap`: normals in the shading frame, encoded as `(n + 1) / 2` (read raw:
    /// no colour conversion).
    NormalTexture(Texture),
    /// Mitsuba's `bumpmap`: a height texture and a factor on its gradient. The normal needs the
    /// surface's tangents, so it is computed where hits are completed and arrives as
    /// [`TexPoint::normal`].
    Bump { height: Texture, scale: f32 },
}

/// Mitsuba 3.9's `normalmap` and `bumpmap` (both its `PerturbedBSDF`): the nested BSDF in a
/// frame with a perturbed normal.
#[derive(Clone, Debug)]
pub struct NormalMap {
    pub normals: Perturbation,
    pub nested: Box<Bsdf>,
    /// Mirror a perturbed normal that `wi` sees from behind (Schüssler et al. 2017).
    pub flip_invalid_normals: bool,
    /// Attenuate by Estevez et al.'s (2019) shadowing term against the shadow terminator.
    pub use_shadowing_function: bool,
}

/// Estevez et al.'s shadowing term for a perturbed normal `n` and a direction `wo` (both in
/// the shading frame): `2 / (1 + √(1 + α²·tan²θo))` with `α² = min(tan²θn / 8, 1)`.
#[inline]
fn shadow_terminator(n: Vec3, wo: Vec3) -> f32 {
    let tan2 = |v: Vec3| {
        let c2 = v.z * v.z;
        ((1.0 - c2).max(0.0) / c2).min(f32::MAX)
    };
    let alpha2 = (0.125 * tan2(n)).min(1.0);
    let g = 2.0 / (1.0 + (1.0 + alpha2 * tan2(wo)).sqrt());
    if g.is_finite() { g } else { 0.0 }
}

impl NormalMap {
    /// The perturbed frame at `uv` seen from `wi`, in shading-frame coordinates; its `x` axis
    /// is the shading frame's projected (as Mitsuba 3.9). Cost: one texture lookup.
    #[inline]
    pub fn frame(&self, uv: TexPoint, wi: Vec3) -> Frame {
        let mut n = match &self.normals {
            Perturbation::NormalTexture(t) => {
                let t = t.eval(uv);
                Vec3::new(2.0 * t.r - 1.0, 2.0 * t.g - 1.0, 2.0 * t.b - 1.0)
            }
            Perturbation::Bump { .. } => uv.normal,
        };
        if self.flip_invalid_normals && wi.z * wi.dot(n) <= 0.0 {
            n = Vec3::new(-n.x, -n.y, n.z);
        }
        let len = n.length();
        if !(len > 0.0) || !len.is_finite() {
            return Frame { x: Vec3::X, y: Vec3::Y, z: Vec3::Z };
        }
        let n = n / len;
        let x = Vec3::X - n * n.x;
        let lx = x.length();
        let x = if lx > 0.0 && lx.is_finite() { x / lx } else { Vec3::Y };
        Frame { x, y: n.cross(x), z: n }
    }

    #[inline]
    fn shadowing(&self, f: &Frame, wo: Vec3) -> f32 {
        if self.use_shadowing_function { shadow_terminator(f.z, wo) } else { 1.0 }
    }

    /// Samples the whole BSDF (`part` `None`) or one part in the perturbed frame.
    pub(super) fn sample_impl(
        &self,
        part: Option<Part>,
        uv: TexPoint,
        wi: Vec3,
        u1: f32,
        u2: Vec2,
        m: TransportMode,
    ) -> Option<BsdfSample> {
        let f = self.frame(uv, wi);
        let wi_p = f.to_local(wi);
        let mut s = match part {
            None => self.nested.sample(uv, wi_p, u1, u2, m)?,
            Some(p) => self.nested.sample_part(p, uv, wi_p, u1, u2, m)?,
        };
        let wo = f.to_world(s.wo);
        if wo.z * s.wo.z <= 0.0 {
            return None;
        }
        s.wo = wo;
        s.weight *= self.shadowing(&f, wo);
        Some(s)
    }

    pub(super) fn eval_impl(&self, part: Option<Part>, uv: TexPoint, wi: Vec3, wo: Vec3, m: TransportMode) -> Rgb {
        let f = self.frame(uv, wi);
        let wo_p = f.to_local(wo);
        if wo.z * wo_p.z <= 0.0 {
            return Rgb::BLACK;
        }
        let wi_p = f.to_local(wi);
        let v = match part {
            None => self.nested.eval(uv, wi_p, wo_p, m),
            Some(p) => self.nested.eval_part(p, uv, wi_p, wo_p, m),
        };
        v * self.shadowing(&f, wo)
    }

    pub(super) fn pdf_impl(&self, part: Option<Part>, uv: TexPoint, wi: Vec3, wo: Vec3) -> f32 {
        let f = self.frame(uv, wi);
        let wo_p = f.to_local(wo);
        if wo.z * wo_p.z <= 0.0 {
            return 0.0;
        }
        let wi_p = f.to_local(wi);
        match part {
            None => self.nested.pdf(uv, wi_p, wo_p),
            Some(p) => self.nested.pdf_part(p, uv, wi_p, wo_p),
        }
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
        self.nested.lobes()
    }
}
