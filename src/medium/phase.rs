//! Phase functions: how a medium scatters light, as a density over outgoing directions.
//!
//! Convention: `d_in` is the direction the light (or the camera path) travels *before*
//! scattering and `d_out` the direction after, so forward scattering is `d_out = d_in`, and
//! Henyey–Greenstein with `g > 0` favours it (Mitsuba's `hg`). Every phase function here is
//! normalised over the sphere and sampled exactly, so a sample's weight `p / pdf` is 1.
//!
//! Cost: a few flops per evaluation or sample.

use crate::math::{Frame, INV_PI, PI, Vec2, Vec3};

/// A phase function (closed set: Mitsuba's `isotropic` and `hg`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PhaseFunction {
    /// Uniform over the sphere: `1/(4π)`.
    Isotropic,
    /// Henyey and Greenstein's lobe with mean cosine `g` in (−1, 1).
    HenyeyGreenstein { g: f32 },
}

impl PhaseFunction {
    /// Density (per steradian) of scattering from travel direction `d_in` into `d_out`;
    /// the phase function is its own sampling density.
    #[inline]
    pub fn eval(&self, d_in: Vec3, d_out: Vec3) -> f32 {
        match *self {
            PhaseFunction::Isotropic => 0.25 * INV_PI,
            PhaseFunction::HenyeyGreenstein { g } => hg(d_in.dot(d_out), g),
        }
    }

    /// Samples an outgoing direction for travel direction `d_in` (unit): `(d_out, pdf)`.
    #[inline]
    pub fn sample(&self, d_in: Vec3, u: Vec2) -> (Vec3, f32) {
        match *self {
            PhaseFunction::Isotropic => (crate::math::warp::square_to_uniform_sphere(u), 0.25 * INV_PI),
            PhaseFunction::HenyeyGreenstein { g } => {
                let cos = if g.abs() < 1e-3 {
                    1.0 - 2.0 * u.x
                } else {
                    let s = (1.0 - g * g) / (1.0 + g - 2.0 * g * u.x);
                    ((1.0 + g * g - s * s) / (2.0 * g)).clamp(-1.0, 1.0)
                };
                let sin = (1.0 - cos * cos).max(0.0).sqrt();
                let phi = 2.0 * PI * u.y;
                let local = Vec3::new(sin * phi.cos(), sin * phi.sin(), cos);
                let d = Frame::from_z(d_in).to_world(local);
                (d, hg(cos, g))
            }
        }
    }

    /// Mean cosine of the scattering angle (0 for isotropic).
    pub fn mean_cosine(&self) -> f32 {
        match *self {
            PhaseFunction::Isotropic => 0.0,
            PhaseFunction::HenyeyGreenstein { g } => g,
        }
    }
}

/// Henyey–Greenstein density for the cosine between travel directions before and after.
#[inline]
fn hg(cos: f32, g: f32) -> f32 {
    let denom = 1.0 + g * g - 2.0 * g * cos;
    0.25 * INV_PI * (1.0 - g * g) / (denom * denom.max(1e-12).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::chi2::SphereChi2;

    fn phases() -> Vec<PhaseFunction> {
        vec![
            PhaseFunction::Isotropic,
            PhaseFunction::HenyeyGreenstein { g: 0.0 },
            PhaseFunction::HenyeyGreenstein { g: 0.5 },
            PhaseFunction::HenyeyGreenstein { g: -0.7 },
            PhaseFunction::HenyeyGreenstein { g: 0.9 },
        ]
    }

    #[test]
    fn phase_samplers_pass_chi2() {
        let d_in = Vec3::new(0.3, -0.5, 0.81).normalize();
        for ph in phases() {
            let mut t = SphereChi2::new(|u| Some(ph.sample(d_in, u).0), |d| ph.eval(d_in, d));
            t.sample_count = 400_000;
            let r = t.run();
            assert!(r.ok(), "{ph:?}: {r:?}");
        }
    }

    #[test]
    fn sampled_density_is_the_phase_function_and_g_is_the_mean_cosine() {
        let d_in = Vec3::new(0.0, 0.6, 0.8);
        let mut rng = crate::sampler::Pcg32::new(3, 4);
        for ph in phases() {
            let n = 200_000;
            let mut mean = 0.0f64;
            for _ in 0..n {
                let (d, pdf) = ph.sample(d_in, rng.next_vec2());
                assert!((pdf - ph.eval(d_in, d)).abs() <= 1e-3 * pdf.max(1e-3), "{ph:?}");
                mean += d.dot(d_in) as f64;
            }
            mean /= n as f64;
            assert!((mean - ph.mean_cosine() as f64).abs() < 0.01, "{ph:?}: mean cosine {mean}");
        }
    }

    /// Mitsuba's value for g = 0.5 straight ahead, 0.75/(4π·0.125) = 0.4775.
    #[test]
    fn henyey_greenstein_scatters_forward_for_positive_g() {
        let ph = PhaseFunction::HenyeyGreenstein { g: 0.5 };
        assert!((ph.eval(Vec3::Z, Vec3::Z) - 0.477465).abs() < 1e-5);
        assert!((ph.eval(Vec3::Z, -Vec3::Z) - 0.0176839).abs() < 1e-6);
    }
}
