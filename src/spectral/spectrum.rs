//! Spectra that colours of a spectral scene are looked up in: fitted to an RGB colour, a
//! constant, or tabulated from the scene's own `<spectrum>` values (wavelength–value lists,
//! `blackbody`), so that a scene written with measured spectra renders with them, as Mitsuba
//! 3's spectral variants do, rather than with a spectrum fitted to their colour.

use std::sync::Arc;

use super::upsample::{LAMBDA_MAX, LAMBDA_MIN, ScaledSpectrum};
use super::wavelengths::N_WAVELENGTHS;
use crate::math::Rgb;
use crate::scene::nodes::SpectrumValue;
use crate::scene::spectrum::planck;

/// Table entries: one per nanometre over 360–830 nm.
const ENTRIES: usize = (LAMBDA_MAX - LAMBDA_MIN) as usize + 1;

/// A function of wavelength. Cost of a lookup: O(1).
#[derive(Clone, Debug, PartialEq)]
pub enum Spectrum {
    Constant(f32),
    Fitted(ScaledSpectrum),
    /// Values at every nanometre from 360 nm, linear between.
    Tabulated(Arc<[f32]>),
    /// `(wavelength nm, value)` pairs, increasing in wavelength, linear between them and zero
    /// outside their range (Mitsuba's irregular spectra). Cost of a lookup: O(log n).
    Sampled(Arc<[(f32, f32)]>),
}

impl Spectrum {
    /// A scene's `<spectrum>` value: uniform, tabulated from its wavelength–value pairs (linear
    /// between them and zero outside their range, as Mitsuba's irregular spectra), or Planck's
    /// law in W/(m²·sr·nm) for `blackbody` (tabulated per nanometre). Cost: a copy of the list,
    /// or 471 evaluations of Planck's law. Negative values become 0; `clamp_to_one` also
    /// bounds them by 1 (reflectances).
    pub fn from_value(v: &SpectrumValue, clamp_to_one: bool) -> Spectrum {
        let bound = |x: f64| {
            let x = if x.is_finite() { x.max(0.0) } else { 0.0 };
            (if clamp_to_one { x.min(1.0) } else { x }) as f32
        };
        match v {
            SpectrumValue::Uniform(c) | SpectrumValue::EqualEnergy(c) => Spectrum::Constant(bound(*c)),
            SpectrumValue::Blackbody { kelvin, scale } => Spectrum::tabulated(|nm| bound(planck(nm, *kelvin) * scale)),
            SpectrumValue::Sampled(pairs) => {
                Spectrum::Sampled(pairs.iter().map(|&(w, v)| (w as f32, bound(v))).collect())
            }
        }
    }

    /// `f` tabulated at every nanometre over 360–830 nm. Cost: 471 evaluations of `f`.
    pub fn tabulated(f: impl Fn(f64) -> f32) -> Spectrum {
        Spectrum::Tabulated((0..ENTRIES).map(|i| f(LAMBDA_MIN as f64 + i as f64)).collect())
    }

    /// This spectrum times `k`. Cost: O(1), or a new table for tabulated and listed spectra.
    pub fn scaled(self, k: f32) -> Spectrum {
        match self {
            _ if k == 1.0 => self,
            Spectrum::Constant(c) => Spectrum::Constant(c * k),
            Spectrum::Fitted(s) => Spectrum::Fitted(ScaledSpectrum { scale: s.scale * k, ..s }),
            Spectrum::Tabulated(t) => Spectrum::Tabulated(t.iter().map(|v| v * k).collect()),
            Spectrum::Sampled(p) => Spectrum::Sampled(p.iter().map(|&(w, v)| (w, v * k)).collect()),
        }
    }

    /// The value at `lambda` nm (0 outside 360–830 nm for a table).
    #[inline]
    pub fn eval(&self, lambda: f32) -> f32 {
        match self {
            Spectrum::Constant(c) => *c,
            Spectrum::Fitted(s) => s.eval(lambda),
            Spectrum::Tabulated(t) => {
                let x = lambda - LAMBDA_MIN;
                if !(x >= 0.0) {
                    return 0.0;
                }
                let i = x as usize;
                if i + 1 >= t.len() {
                    return if i + 1 == t.len() { t[i] } else { 0.0 };
                }
                let f = x - i as f32;
                t[i] * (1.0 - f) + t[i + 1] * f
            }
            Spectrum::Sampled(pairs) => {
                let i = pairs.partition_point(|&(w, _)| w < lambda);
                if i == 0 {
                    // at or before the first wavelength: its value exactly there, else none
                    return if pairs.first().is_some_and(|&(w, _)| w == lambda) { pairs[0].1 } else { 0.0 };
                }
                let Some(&(w1, v1)) = pairs.get(i) else { return 0.0 };
                let (w0, v0) = pairs[i - 1];
                if w1 > w0 { v0 + (v1 - v0) * (lambda - w0) / (w1 - w0) } else { v1 }
            }
        }
    }

    /// The values at a path's wavelengths, one per channel.
    #[inline]
    pub fn at(&self, lambda: &[f32; N_WAVELENGTHS]) -> Rgb {
        Rgb::from_array(lambda.map(|l| self.eval(l)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::spectrum::{SpectrumUse, spectrum_to_rgb};
    use crate::spectral::wavelengths::SampledWavelengths;

    /// A scene's spectrum seen through the film's hero-wavelength integration has the colour
    /// the RGB mode converts it to: lists (zero outside their range), a constant emission and
    /// a black body. 200 000 paths, 1 % of the largest channel.
    #[test]
    fn scene_spectra_have_the_rgb_modes_colour() {
        let cases = [
            SpectrumValue::Sampled(vec![(400.0, 0.0), (500.0, 8.0), (600.0, 15.6), (700.0, 18.4)]),
            SpectrumValue::Sampled(vec![(450.0, 1.0), (520.0, 0.2), (610.0, 2.0)]),
            SpectrumValue::Uniform(3.0),
            SpectrumValue::Blackbody { kelvin: 3000.0, scale: 1.0 },
            SpectrumValue::Blackbody { kelvin: 6500.0, scale: 0.25 },
        ];
        for v in cases {
            let s = Spectrum::from_value(&v, false);
            let (want, _) = spectrum_to_rgb(&v, SpectrumUse::Emission);
            let mut rng = crate::sampler::Pcg32::new(2, 9);
            let n = 200_000;
            let mut sum = [0.0f64; 3];
            for _ in 0..n {
                let wl = SampledWavelengths::sample(rng.next_f32());
                for (s, c) in sum.iter_mut().zip(wl.to_rgb(s.at(&wl.lambda)).to_array()) {
                    *s += c as f64 / n as f64;
                }
            }
            for (k, (&got, w)) in sum.iter().zip(want.to_array()).enumerate() {
                assert!((got - w as f64).abs() < 0.01 * want.max_channel() as f64, "{v:?} {k}: {got} vs {w}");
            }
        }
    }

    #[test]
    fn lists_are_linear_inside_and_zero_outside() {
        let s = Spectrum::from_value(&SpectrumValue::Sampled(vec![(400.0, 0.2), (500.0, 0.6)]), true);
        assert!((s.eval(450.0) - 0.4).abs() < 1e-6 && (s.eval(450.5) - 0.402).abs() < 1e-5);
        assert_eq!((s.eval(399.0), s.eval(501.0), s.eval(100.0), s.eval(f32::NAN)), (0.0, 0.0, 0.0, 0.0));
        let c = Spectrum::from_value(&SpectrumValue::Sampled(vec![(400.0, 3.0), (500.0, -1.0)]), true);
        assert!(c.eval(400.0) == 1.0 && c.eval(500.0) == 0.0);
    }
}
