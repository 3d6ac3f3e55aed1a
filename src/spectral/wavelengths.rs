//! Hero-wavelength sampling (Wilkie, Nawaz, Droske, Weidlich & Hanika 2014): a path carries
//! three wavelengths, one per transport channel, the hero drawn by [`sample_visible`] and the
//! others at equal steps from it in sample space, so that each is distributed like the hero
//! and their sum integrates a spectrum against the CIE matching functions with low colour
//! noise; [`SampledWavelengths::to_xyz`] is that integration.
//!
//! Wilkie et al. carry four; Caustica carries as many as its transport type has channels, so
//! that every BSDF, light and integrator written for RGB runs on wavelengths unchanged (a
//! channel is a colour in RGB mode and a wavelength's value in spectral mode).
//!
//! The density is Radziszewski, Boryczko & Alda's fit to the eye's sensitivity,
//! `p(λ) ∝ 1/cosh²(0.0072 (λ − 538))` over 360–830 nm, so that wavelengths the matching
//! functions weigh little are drawn rarely. Cost: one `atanh` to sample, one `cosh` for a
//! density.

use super::upsample::{LAMBDA_MAX, LAMBDA_MIN};
use crate::math::Rgb;
use crate::scene::spectrum::{cie_xyz, xyz_to_srgb};

/// Wavelengths a path carries: one per channel of [`Rgb`].
pub const N_WAVELENGTHS: usize = 3;

const A: f32 = 0.0072;
const CENTRE: f32 = 538.0;
/// `tanh(A (λ − CENTRE))` at 360 and 830 nm: the inverse CDF's bounds (checked by a test).
const TANH_LO: f32 = -0.856_910_6;
const TANH_HI: f32 = 0.970_591_4;

/// The wavelengths (nm) at which a surface point's colours are looked up: a path's, in
/// spectral mode, or none ([`Wavelengths::RGB`]), where colours stay linear sRGB. Memory: 12
/// bytes (a hero of 0 nm means none).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Wavelengths([f32; N_WAVELENGTHS]);

impl Wavelengths {
    /// RGB transport: no wavelengths.
    pub const RGB: Wavelengths = Wavelengths([0.0; N_WAVELENGTHS]);

    /// Given wavelengths (nm, positive; the first is the hero).
    pub fn new(lambda: [f32; N_WAVELENGTHS]) -> Wavelengths {
        Wavelengths(lambda)
    }

    /// The wavelengths, `None` in RGB transport.
    #[inline]
    pub fn get(&self) -> Option<&[f32; N_WAVELENGTHS]> {
        (self.0[0] > 0.0).then_some(&self.0)
    }

    /// A value found by a path with these wavelengths as the film's linear sRGB: unchanged in
    /// RGB transport, [`SampledWavelengths::to_rgb`] with the wavelengths' densities in
    /// spectral transport (for paths whose wavelengths travelled without their densities:
    /// light paths splatting onto the film). Cost: three `cosh` and the integration.
    #[inline]
    pub fn film_rgb(&self, v: Rgb) -> Rgb {
        match self.get() {
            None => v,
            Some(&lambda) => SampledWavelengths { lambda, pdf: lambda.map(visible_pdf) }.to_rgb(v),
        }
    }
}

impl Wavelengths {
    /// These wavelengths with channel `hero` first: channel `k` of the result is channel
    /// `(k + hero) % 3` of these. A path that shares its wavelengths with others (every path of
    /// a photon-mapping pass has the pass's) follows a hero of its own choosing this way, since
    /// transport treats channel 0 as the hero; [`unrotated`] puts its values back. Cost: a
    /// shuffle.
    #[inline]
    pub fn rotated(&self, hero: usize) -> Wavelengths {
        Wavelengths(std::array::from_fn(|k| self.0[(k + hero) % N_WAVELENGTHS]))
    }
}

/// Values found at [`Wavelengths::rotated`]`(hero)` in the channel order of the wavelengths
/// before the rotation.
#[inline]
pub fn unrotated(v: Rgb, hero: usize) -> Rgb {
    let a = v.to_array();
    Rgb::from_array(std::array::from_fn(|c| a[(c + N_WAVELENGTHS - hero % N_WAVELENGTHS) % N_WAVELENGTHS]))
}

/// A hero channel for the number `u` in [0, 1): each of the three with probability 1/3.
#[inline]
pub fn hero_channel(u: f32) -> usize {
    ((u * N_WAVELENGTHS as f32) as usize).min(N_WAVELENGTHS - 1)
}

/// The wavelengths of pass `pass` of a render with seed `seed`, shared by all its paths, for
/// estimators whose paths meet (photons and the camera paths that gather them must agree on
/// the wavelengths for a density estimate per wavelength): hero-wavelength sets whose numbers
/// follow the golden-ratio sequence from an offset given by the seed, so that successive
/// passes cover the spectrum evenly and every pass's set is distributed as
/// [`SampledWavelengths::sample`]'s. Each path still picks its own hero among the three
/// ([`hero_channel`], [`Wavelengths::rotated`]). Cost: three inverse CDFs.
pub fn pass_wavelengths(seed: u64, pass: u32) -> SampledWavelengths {
    const GOLDEN: f64 = 0.618_033_988_749_894_8;
    let offset = (seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 11) as f64 / (1u64 << 53) as f64;
    let u = (offset + pass as f64 * GOLDEN).fract();
    SampledWavelengths::sample(u as f32)
}

/// A path's wavelengths (nm) and the density each was drawn with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampledWavelengths {
    pub lambda: [f32; N_WAVELENGTHS],
    pub pdf: [f32; N_WAVELENGTHS],
}

/// The density of [`sample_visible`] at `lambda` (per nm; 0 outside 360–830 nm).
pub fn visible_pdf(lambda: f32) -> f32 {
    if !(LAMBDA_MIN..=LAMBDA_MAX).contains(&lambda) {
        return 0.0;
    }
    let c = (A * (lambda - CENTRE)).cosh();
    A / ((TANH_HI - TANH_LO) * c * c)
}

/// A wavelength for `u` in [0, 1) with density [`visible_pdf`].
pub fn sample_visible(u: f32) -> f32 {
    let t = TANH_LO + u.clamp(0.0, 1.0) * (TANH_HI - TANH_LO);
    (CENTRE + t.atanh() / A).clamp(LAMBDA_MIN, LAMBDA_MAX)
}

impl SampledWavelengths {
    /// The hero wavelength for `u` and the others at `u + k/N` (mod 1).
    pub fn sample(u: f32) -> SampledWavelengths {
        let lambda: [f32; N_WAVELENGTHS] = std::array::from_fn(|k| {
            let v = u + k as f32 / N_WAVELENGTHS as f32;
            sample_visible(if v >= 1.0 { v - 1.0 } else { v })
        });
        SampledWavelengths { lambda, pdf: lambda.map(visible_pdf) }
    }

    /// The wavelengths alone, for looking colours up.
    #[inline]
    pub fn wavelengths(&self) -> Wavelengths {
        Wavelengths(self.lambda)
    }

    /// The linear sRGB colour of the values `v` (one per wavelength, in channel order) of a
    /// spectrum: [`SampledWavelengths::to_xyz`], then XYZ to linear sRGB. Cost: three lookups
    /// of the matching functions.
    #[inline]
    pub fn to_rgb(&self, v: Rgb) -> Rgb {
        let xyz = self.to_xyz(v.to_array());
        let c = xyz_to_srgb(xyz.map(|x| x as f64));
        Rgb::new(c[0] as f32, c[1] as f32, c[2] as f32)
    }

    /// The estimate of `∫ v(λ) x̄ȳz̄(λ) dλ` (CIE XYZ, normalised so that a flat spectrum of 1 has
    /// luminance 1) from the values `v` of a spectrum at these wavelengths. Cost: three lookups
    /// of the matching functions.
    pub fn to_xyz(&self, v: [f32; N_WAVELENGTHS]) -> [f32; 3] {
        let mut xyz = [0.0f32; 3];
        for ((&lambda, &pdf), &value) in self.lambda.iter().zip(&self.pdf).zip(&v) {
            if !(pdf > 0.0) {
                continue;
            }
            let c = cie_xyz(lambda as f64);
            let w = value / (pdf * N_WAVELENGTHS as f32);
            for n in 0..3 {
                xyz[n] += c[n] as f32 * w;
            }
        }
        xyz
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::Pcg32;

    /// How many of `n` wavelengths drawn by [`sample_visible`] should fall in each of `bins`
    /// equal bins over the visible range (the density integrated by the midpoint rule).
    fn expected_counts(bins: usize, n: u64) -> Vec<f64> {
        let width = (LAMBDA_MAX - LAMBDA_MIN) / bins as f32;
        (0..bins)
            .map(|b| {
                let steps = 100;
                (0..steps)
                    .map(|s| {
                        let l = LAMBDA_MIN + (b as f32 + (s as f32 + 0.5) / steps as f32) * width;
                        visible_pdf(l) as f64 * width as f64 / steps as f64
                    })
                    .sum::<f64>()
                    * n as f64
            })
            .collect()
    }

    /// Rotating wavelengths and putting values back are inverse shuffles, for every hero.
    #[test]
    fn rotation_round_trips() {
        let wl = Wavelengths::new([450.0, 550.0, 650.0]);
        let v = Rgb::new(1.0, 2.0, 3.0);
        for hero in 0..N_WAVELENGTHS {
            let r = wl.rotated(hero);
            assert_eq!(r.get().unwrap()[0], wl.get().unwrap()[hero]);
            // a value per rotated wavelength (here: the wavelength's index) goes back to its own
            let found = Rgb::from_array(r.get().unwrap().map(|l| (l - 350.0) / 100.0));
            assert_eq!(unrotated(found, hero), v);
        }
        assert_eq!((0..3000).map(|i| hero_channel(i as f32 / 3000.0)).filter(|&h| h == 1).count(), 1000);
    }

    /// Passes' wavelengths are distributed as the hero sampling's: the heroes of many passes
    /// pass the same chi-square test of their density as independent samples do.
    #[test]
    fn pass_wavelengths_follow_the_visible_density() {
        let bins = 40;
        let width = (LAMBDA_MAX - LAMBDA_MIN) / bins as f32;
        let n = 20_000u32;
        let mut counts = vec![0u64; bins];
        for pass in 0..n {
            let wl = pass_wavelengths(7, pass);
            counts[(((wl.lambda[0] - LAMBDA_MIN) / width) as usize).min(bins - 1)] += 1;
        }
        let expected = expected_counts(bins, n as u64);
        let chi2: f64 = counts.iter().zip(&expected).map(|(&c, &e)| (c as f64 - e).powi(2) / e).sum();
        let p = crate::stats::chi2::chi2_survival(chi2, bins - 1);
        // a low-discrepancy sequence is more even than independent samples: p near 1
        assert!(p > 1e-3, "chi2 {chi2}, p {p}");
        assert_ne!(pass_wavelengths(1, 0), pass_wavelengths(2, 0));
        assert_eq!(pass_wavelengths(1, 5), pass_wavelengths(1, 5));
    }

    #[test]
    fn inverse_cdf_bounds_are_the_tanh_of_the_range() {
        assert!(((A * (LAMBDA_MIN - CENTRE)).tanh() - TANH_LO).abs() < 1e-6);
        assert!(((A * (LAMBDA_MAX - CENTRE)).tanh() - TANH_HI).abs() < 1e-6);
        assert!((sample_visible(0.0) - LAMBDA_MIN).abs() < 0.05 && (sample_visible(1.0) - LAMBDA_MAX).abs() < 0.05);
    }

    /// The sampled wavelengths follow their density: a chi-square test over 40 bins, and the
    /// density integrates to one.
    #[test]
    fn visible_wavelengths_follow_their_density() {
        let bins = 40;
        let width = (LAMBDA_MAX - LAMBDA_MIN) / bins as f32;
        let mut counts = vec![0u64; bins];
        let mut rng = Pcg32::new(1, 3);
        let n = 200_000;
        for _ in 0..n {
            let l = sample_visible(rng.next_f32());
            counts[(((l - LAMBDA_MIN) / width) as usize).min(bins - 1)] += 1;
        }
        let expected = expected_counts(bins, n as u64);
        let total: f64 = expected.iter().sum::<f64>() / n as f64;
        assert!((total - 1.0).abs() < 1e-4, "density integrates to {total}");
        let chi2: f64 = counts.iter().zip(&expected).map(|(&c, &e)| (c as f64 - e).powi(2) / e).sum();
        let p = crate::stats::chi2::chi2_survival(chi2, bins - 1);
        assert!(p > 1e-3, "chi2 {chi2}, p {p}");
    }

    /// Averaged over paths, the hero-wavelength estimate of a spectrum's XYZ is its integral:
    /// a flat spectrum of 1 has luminance 1 and the XYZ the matching functions integrate to.
    #[test]
    fn hero_wavelengths_integrate_spectra() {
        let mut rng = Pcg32::new(4, 4);
        let n = 200_000;
        let mut sum = [0.0f64; 3];
        let mut sum_ramp = [0.0f64; 3];
        for _ in 0..n {
            let wl = SampledWavelengths::sample(rng.next_f32());
            let flat = wl.to_xyz([1.0; N_WAVELENGTHS]);
            let ramp = wl.to_xyz(wl.lambda.map(|l| (l - LAMBDA_MIN) / (LAMBDA_MAX - LAMBDA_MIN)));
            for k in 0..3 {
                sum[k] += flat[k] as f64 / n as f64;
                sum_ramp[k] += ramp[k] as f64 / n as f64;
            }
        }
        let exact = |f: &dyn Fn(f64) -> f64| {
            let mut xyz = [0.0f64; 3];
            for i in 0..47000 {
                let l = 360.0 + (i as f64 + 0.5) * 0.01;
                let c = cie_xyz(l);
                for k in 0..3 {
                    xyz[k] += c[k] * f(l) * 0.01;
                }
            }
            xyz
        };
        let flat = exact(&|_| 1.0);
        let ramp = exact(&|l| (l - 360.0) / 470.0);
        assert!((flat[1] - 1.0).abs() < 2e-3, "flat luminance {}", flat[1]);
        for k in 0..3 {
            assert!((sum[k] / flat[k] - 1.0).abs() < 5e-3, "flat {k}: {} vs {}", sum[k], flat[k]);
            assert!((sum_ramp[k] / ramp[k] - 1.0).abs() < 5e-3, "ramp {k}: {} vs {}", sum_ramp[k], ramp[k]);
        }
    }
}
