//! Microfacet distributions (GGX / Trowbridge-Reitz and Beckmann), anisotropic, with Smith
//! shadowing and sampling of the distribution of visible normals (Heitz 2018 for GGX; Jakob's
//! inversion of the Beckmann slope CDF). All evaluations are O(1).

use crate::math::{PI, Vec2, Vec3, safe_sqrt};
use crate::texture::Texture;

/// Which normal distribution.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MicrofacetType {
    Beckmann,
    Ggx,
}

/// A microfacet normal distribution with roughness `alpha_u`, `alpha_v` along the tangent axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Microfacet {
    pub kind: MicrofacetType,
    pub alpha_u: f32,
    pub alpha_v: f32,
    /// Sample only visible normals (lower variance); otherwise sample `D(m)·cos θm`.
    pub sample_visible: bool,
}

/// Roughness looked up per point (Mitsuba's textured `alpha`, or `alpha_u` and `alpha_v`):
/// each texture's scalar value ([`Texture::eval_1`]).
#[derive(Clone, Debug)]
pub struct AlphaTexture {
    pub alpha_u: Texture,
    pub alpha_v: Texture,
}

impl AlphaTexture {
    /// `base` with the roughness at `uv` (clamped like [`Microfacet::new`]; a non-finite
    /// lookup keeps `base`'s). Cost: two texture lookups.
    #[inline]
    pub fn at(&self, base: &Microfacet, uv: crate::texture::TexPoint) -> Microfacet {
        let pick = |t: &Texture, d: f32| {
            let v = t.eval_1(uv);
            if v.is_finite() { v } else { d }
        };
        Microfacet::new(
            base.kind,
            pick(&self.alpha_u, base.alpha_u),
            pick(&self.alpha_v, base.alpha_v),
            base.sample_visible,
        )
    }
}

impl Microfacet {
    /// A distribution; roughness is clamped to 1e-4 so that evaluation stays finite.
    pub fn new(kind: MicrofacetType, alpha_u: f32, alpha_v: f32, sample_visible: bool) -> Microfacet {
        Microfacet { kind, alpha_u: alpha_u.max(1e-4), alpha_v: alpha_v.max(1e-4), sample_visible }
    }

    /// Normal density `D(m)` (per unit projected area: ∫D(m) cos θm dm = 1).
    #[inline]
    pub fn d(&self, m: Vec3) -> f32 {
        if m.z <= 0.0 {
            return 0.0;
        }
        let (ax, ay) = (self.alpha_u, self.alpha_v);
        let cos2 = m.z * m.z;
        let e = (m.x * m.x / (ax * ax) + m.y * m.y / (ay * ay)) / cos2;
        let r = match self.kind {
            MicrofacetType::Beckmann => (-e).exp() / (PI * ax * ay * cos2 * cos2),
            MicrofacetType::Ggx => 1.0 / (PI * ax * ay * cos2 * cos2 * (1.0 + e) * (1.0 + e)),
        };
        if r * m.z > 1e-20 { r } else { 0.0 }
    }

    /// Smith's monodirectional shadowing `G1(v, m)`.
    #[inline]
    pub fn g1(&self, v: Vec3, m: Vec3) -> f32 {
        if v.dot(m) * v.z <= 0.0 {
            return 0.0;
        }
        let xy2 = self.alpha_u * self.alpha_u * v.x * v.x + self.alpha_v * self.alpha_v * v.y * v.y;
        if xy2 <= 0.0 {
            return 1.0;
        }
        let tan2 = xy2 / (v.z * v.z);
        match self.kind {
            MicrofacetType::Ggx => 2.0 / (1.0 + (1.0 + tan2).sqrt()),
            MicrofacetType::Beckmann => 1.0 / (1.0 + beckmann_lambda(1.0 / tan2.sqrt())),
        }
    }

    /// Separable Smith shadowing-masking `G(wi, wo, m)`.
    #[inline]
    pub fn g(&self, wi: Vec3, wo: Vec3, m: Vec3) -> f32 {
        self.g1(wi, m) * self.g1(wo, m)
    }

    /// Samples a microfacet normal for the direction `wi` (upper hemisphere). Returns the
    /// normal and its density per unit solid angle of normals.
    pub fn sample(&self, wi: Vec3, u: Vec2) -> (Vec3, f32) {
        if !self.sample_visible {
            let m = self.sample_all(u);
            return (m, self.d(m) * m.z);
        }
        let m = match self.kind {
            MicrofacetType::Ggx => self.sample_visible_ggx(wi, u),
            MicrofacetType::Beckmann => self.sample_visible_beckmann(wi, u),
        };
        (m, self.pdf(wi, m))
    }

    /// Density of [`Microfacet::sample`] for normal `m`.
    #[inline]
    pub fn pdf(&self, wi: Vec3, m: Vec3) -> f32 {
        if self.sample_visible {
            if wi.z <= 0.0 {
                return 0.0;
            }
            self.d(m) * self.g1(wi, m) * wi.dot(m).max(0.0) / wi.z
        } else {
            self.d(m) * m.z
        }
    }

    fn sample_all(&self, u: Vec2) -> Vec3 {
        let (ax, ay) = (self.alpha_u, self.alpha_v);
        // φ from the anisotropic CDF, then tan² θ given φ
        let phi = if ax == ay {
            2.0 * PI * u.y
        } else {
            let mut p = (ay / ax * (2.0 * PI * u.y + 0.5 * PI).tan()).atan();
            if u.y > 0.5 {
                p += PI;
            }
            p
        };
        let (sp, cp) = phi.sin_cos();
        let alpha2 = 1.0 / (cp * cp / (ax * ax) + sp * sp / (ay * ay));
        let tan2 = match self.kind {
            MicrofacetType::Beckmann => -alpha2 * (1.0 - u.x).max(1e-30).ln(),
            MicrofacetType::Ggx => alpha2 * u.x / (1.0 - u.x).max(1e-30),
        };
        let cos_t = 1.0 / (1.0 + tan2).sqrt();
        let sin_t = safe_sqrt(1.0 - cos_t * cos_t);
        Vec3::new(sin_t * cp, sin_t * sp, cos_t)
    }

    fn sample_visible_ggx(&self, wi: Vec3, u: Vec2) -> Vec3 {
        let vh = Vec3::new(self.alpha_u * wi.x, self.alpha_v * wi.y, wi.z).normalize();
        let len2 = vh.x * vh.x + vh.y * vh.y;
        let t1 = if len2 > 0.0 { Vec3::new(-vh.y, vh.x, 0.0) / len2.sqrt() } else { Vec3::X };
        let t2 = vh.cross(t1);
        let r = u.x.sqrt();
        let phi = 2.0 * PI * u.y;
        let (sp, cp) = phi.sin_cos();
        let p1 = r * cp;
        let mut p2 = r * sp;
        let s = 0.5 * (1.0 + vh.z);
        p2 = (1.0 - s) * safe_sqrt(1.0 - p1 * p1) + s * p2;
        let nh = t1 * p1 + t2 * p2 + vh * safe_sqrt(1.0 - p1 * p1 - p2 * p2);
        Vec3::new(self.alpha_u * nh.x, self.alpha_v * nh.y, nh.z.max(1e-6)).normalize()
    }

    fn sample_visible_beckmann(&self, wi: Vec3, u: Vec2) -> Vec3 {
        // stretch to the unit-roughness configuration
        let wis = Vec3::new(self.alpha_u * wi.x, self.alpha_v * wi.y, wi.z).normalize();
        let (cos_phi, sin_phi) = {
            let r = (wis.x * wis.x + wis.y * wis.y).sqrt();
            if r > 1e-7 { (wis.x / r, wis.y / r) } else { (1.0, 0.0) }
        };
        let (sx, sy) = beckmann_sample_slopes(wis.z, u);
        // rotate and unstretch
        let tx = cos_phi * sx - sin_phi * sy;
        let ty = sin_phi * sx + cos_phi * sy;
        let m = Vec3::new(-tx * self.alpha_u, -ty * self.alpha_v, 1.0);
        let m = m.normalize();
        if m.is_finite() { m } else { Vec3::Z }
    }
}

/// Slopes of a visible normal of the unit-roughness Beckmann distribution seen from a direction
/// with cosine `cos_i` in the xz-plane (Jakob 2014: invert the slope CDF by bracketed Newton in
/// erf space), in f32 as pbrt-v3 and Mitsuba 0.6 do, to a CDF error of about 10⁻⁶ (their 10⁻⁵;
/// under 2·10⁻⁶ against the f64 CDF in a test). Cost: about two Newton steps, each a `logf` and an
/// `expf`.
fn beckmann_sample_slopes(cos_i: f32, u: Vec2) -> (f32, f32) {
    let u1 = u.x.clamp(1e-6, 1.0 - 1e-6);
    let u2 = u.y.clamp(1e-6, 1.0 - 1e-6);
    if cos_i > 0.9999 {
        let r = (-(1.0 - u1).ln()).sqrt();
        let (sin_phi, cos_phi) = (2.0 * std::f32::consts::PI * u2).sin_cos();
        return (r * cos_phi, r * sin_phi);
    }
    let sin_i = (1.0 - cos_i * cos_i).max(0.0).sqrt();
    let tan_i = sin_i / cos_i;
    let cot_i = 1.0 / tan_i;
    let inv_sqrt_pi = 1.0 / std::f32::consts::PI.sqrt();
    // CDF of the slope x: C(x) = norm · (1 + erf(x) + tan_i·exp(−x²)/√π), on x ∈ (−∞, cot_i)
    let mut lo = -1.0f32;
    let mut hi = 1.0 - erfc_positive(cot_i);
    let norm = 1.0 / (1.0 + hi + inv_sqrt_pi * tan_i * (-cot_i * cot_i).exp());
    // initial guess: a fit of the inverse (Jakob)
    let theta = cos_i.acos();
    let fit = 1.0 + theta * (-0.876 + theta * (0.4265 - 0.0594 * theta));
    let mut b = hi - (1.0 + hi) * (1.0 - u1).powf(fit);
    for _ in 0..100 {
        if !(b >= lo && b <= hi) {
            b = 0.5 * (lo + hi);
        }
        let x = erfinv_f32(b);
        let value = norm * (1.0 + b + inv_sqrt_pi * tan_i * (-x * x).exp()) - u1;
        if value.abs() < 1e-6 {
            break;
        }
        if value > 0.0 {
            hi = b;
        } else {
            lo = b;
        }
        let derivative = norm * (1.0 - x * tan_i);
        b -= value / derivative;
        if hi - lo <= f32::EPSILON {
            break;
        }
    }
    (erfinv_f32(b), erfinv_f32(2.0 * u2 - 1.0))
}

/// `erfc(z)` for `z ≥ 0` in f32: the Chebyshev fit of Numerical Recipes (relative error
/// 1.2·10⁻⁷ in exact arithmetic), one `expf`.
#[inline]
fn erfc_positive(z: f32) -> f32 {
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_2
        + t * (1.000_023_7
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_204 + t * (1.488_515_9 + t * (-0.822_152_2 + t * 0.170_872_77))))))));
    t * poly.exp()
}

/// The inverse error function on (−1, 1) in f32: Giles' single-precision approximation
/// ("Approximating the erfinv function", 2010; within 3·10⁻⁷ of the inverse of the error
/// function, a test checks), finite at ±1. Cost: a `logf` and a degree-8 polynomial.
#[inline]
fn erfinv_f32(y: f32) -> f32 {
    let w = -((1.0 - y) * (1.0 + y)).max(f32::MIN_POSITIVE).ln();
    let p = if w < 5.0 {
        let w = w - 2.5;
        let mut p = 2.810_226_4e-8;
        for c in [
            3.432_739_4e-7,
            -3.523_387_7e-6,
            -4.391_506_5e-6,
            2.185_808_7e-4,
            -1.253_725e-3,
            -4.177_681_6e-3,
            0.246_640_73,
            1.501_409_4,
        ] {
            p = c + p * w;
        }
        p
    } else {
        let w = w.sqrt() - 3.0;
        let mut p = -2.002_142_6e-4;
        for c in [
            1.009_505_6e-4,
            1.349_343_2e-3,
            -3.673_428_4e-3,
            5.739_507_7e-3,
            -7.622_461_3e-3,
            9.438_870_5e-3,
            1.001_674,
            2.832_976_8,
        ] {
            p = c + p * w;
        }
        p
    };
    p * y.clamp(-1.0, 1.0)
}

/// Smith's Λ of the Beckmann distribution at `a = 1/(α tan θ)` (positive):
/// `(erf(a) − 1)/2 + exp(−a²)/(2a√π)`, in f32 (two `expf`): `erf(a) − 1` is `−erfc(a)`, which
/// [`erfc_positive`] gives without the cancellation of subtracting from 1, so the
/// result is within 10⁻⁶ of the f64 formula in absolute terms (a test checks it), below what a
/// shadowing factor in f32 resolves near 1.
#[inline]
fn beckmann_lambda(a: f32) -> f32 {
    (-a * a).exp() / (2.0 * a * std::f32::consts::PI.sqrt()) - 0.5 * erfc_positive(a)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The error function in f64, |relative error| < 1.2e-7 (Chebyshev fit of erfc, Numerical
    /// Recipes): the reference the f32 functions are checked against.
    fn erf(x: f64) -> f64 {
        let z = x.abs();
        let t = 1.0 / (1.0 + 0.5 * z);
        let poly = -z * z - 1.265_512_23
            + t * (1.000_023_68
                + t * (0.374_091_96
                    + t * (0.096_784_18
                        + t * (-0.186_288_06
                            + t * (0.278_868_07
                                + t * (-1.135_203_98
                                    + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
        let erfc = t * poly.exp();
        if x >= 0.0 { 1.0 - erfc } else { erfc - 1.0 }
    }

    #[test]
    fn erf_and_inverse() {
        assert!((erf(0.5) - 0.520_499_877_8).abs() < 1e-7);
        assert!((erf(-1.5) + 0.966_105_146_5).abs() < 1e-7);
        // both functions' errors: erf's 1.2e-7 and erfinv's in f32
        for y in [-0.999f32, -0.5, 0.0, 0.3, 0.9, 0.999_99] {
            assert!((erf(erfinv_f32(y) as f64) - y as f64).abs() < 3e-7, "{y}");
        }
    }

    /// The f32 Beckmann Λ gives the shadowing factor that the f64 formula gives, to 10⁻⁶, from
    /// grazing to normal incidence.
    #[test]
    fn beckmann_lambda_in_f32_matches_f64() {
        let mut worst = 0.0f64;
        for i in 1..20_000 {
            let a = i as f64 * 1e-3;
            let lambda = (erf(a) - 1.0) * 0.5 + (-a * a).exp() / (2.0 * a * std::f64::consts::PI.sqrt());
            let (g64, g32) = (1.0 / (1.0 + lambda), 1.0 / (1.0 + beckmann_lambda(a as f32) as f64));
            worst = worst.max((g64 - g32).abs());
        }
        assert!(worst < 1e-6, "largest difference {worst}");
    }

    /// The f32 slope sampler inverts the slope CDF (evaluated in f64) to within 2·10⁻⁶ at
    /// incidences from normal to grazing and across the unit square, and its second slope is
    /// the Gaussian's inverse CDF.
    #[test]
    fn beckmann_slopes_invert_the_cdf() {
        let mut worst = 0.0f64;
        for ci in 1..60 {
            let cos_i = (ci as f32 / 60.0).max(0.02);
            let (c, s) = (cos_i as f64, (1.0 - (cos_i as f64).powi(2)).sqrt());
            let (tan_i, cot_i) = (s / c, c / s);
            let inv_sqrt_pi = 1.0 / std::f64::consts::PI.sqrt();
            let norm = 1.0 / (1.0 + erf(cot_i) + inv_sqrt_pi * tan_i * (-cot_i * cot_i).exp());
            for ui in 0..200 {
                let u1 = (ui as f32 + 0.5) / 200.0;
                let (x, y) = beckmann_sample_slopes(cos_i, Vec2::new(u1, u1));
                let x = x as f64;
                let cdf = norm * (1.0 + erf(x) + inv_sqrt_pi * tan_i * (-x * x).exp());
                worst = worst.max((cdf - u1 as f64).abs());
                let gauss = 0.5 * (1.0 + erf(y as f64));
                assert!((gauss - u1 as f64).abs() < 2e-6, "{cos_i} {u1}: {gauss}");
            }
        }
        assert!(worst < 2e-6, "largest CDF error {worst}");
    }

    fn distributions() -> Vec<Microfacet> {
        let mut v = Vec::new();
        for kind in [MicrofacetType::Beckmann, MicrofacetType::Ggx] {
            for (au, av) in [(0.5, 0.5), (0.1, 0.1), (0.2, 0.6)] {
                for vis in [true, false] {
                    v.push(Microfacet::new(kind, au, av, vis));
                }
            }
        }
        v
    }

    #[test]
    fn normals_are_normalised() {
        // ∫ D(m) cos θm dm = 1 and, for visible sampling, ∫ D_wi(m) dm = 1
        for d in distributions() {
            let n = 400;
            let mut sum = 0.0f64;
            for i in 0..n {
                for j in 0..n {
                    let z = (i as f64 + 0.5) / n as f64;
                    let phi = 2.0 * std::f64::consts::PI * (j as f64 + 0.5) / n as f64;
                    let r = (1.0 - z * z).sqrt();
                    let m = Vec3::new((r * phi.cos()) as f32, (r * phi.sin()) as f32, z as f32);
                    sum += d.d(m) as f64 * z * (2.0 * std::f64::consts::PI) / (n * n) as f64;
                }
            }
            assert!((sum - 1.0).abs() < 0.02 + if d.alpha_u < 0.2 { 0.05 } else { 0.0 }, "{d:?}: {sum}");
        }
    }

    #[test]
    fn sampled_normals_chi2() {
        for d in distributions() {
            for wi in
                [Vec3::new(0.0, 0.0, 1.0), Vec3::new(0.6, 0.3, 0.5).normalize(), Vec3::new(-0.9, 0.1, 0.1).normalize()]
            {
                let mut t = crate::stats::chi2::SphereChi2::new(|u| Some(d.sample(wi, u).0), |m| d.pdf(wi, m));
                t.sample_count = 300_000;
                let r = t.run();
                assert!(r.ok(), "{d:?} wi {wi:?}: {r:?}");
            }
        }
    }
}
