//! Colours entering spectral transport: a linear sRGB value as the values of a smooth
//! spectrum at a path's wavelengths ([`super::wavelengths::Wavelengths`]), in the three forms
//! pbrt-v4 and Mitsuba 3 use (Jakob & Hanika 2019 for the shape):
//!
//! * **reflectance** (albedos, transmittances): the colour's own fitted spectrum, in [0, 1];
//! * **unbounded** (a conductor's `eta` and `k`, values that may exceed 1): the colour over
//!   twice its largest component, fitted, times that scale;
//! * **emission**: the unbounded form times the D65 illuminant, so that a light keeps its
//!   colour as light.
//!
//! The unbounded and emitted forms are linear in a scalar factor (`f(k·c) = k·f(c)`), so a
//! light's radiance may be converted after its scale or its distance falloff is applied.
//! Constants are fitted once ([`super::upsample::UpsampleTable::fitted_spectrum`]); values looked up per point
//! (bitmaps, emitted radiance) come from the table's interpolation.

use super::upsample::{ScaledSpectrum, srgb_table};
use super::wavelengths::{N_WAVELENGTHS, Wavelengths};
use crate::math::Rgb;

/// How a colour becomes a spectrum.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpectrumKind {
    /// In [0, 1], fitted as it is.
    Reflectance,
    /// Non-negative, scaled into the fit's range and back.
    Unbounded,
    /// The reflectance form for a colour within [0, 1], the unbounded form beyond: the texels
    /// of a light's texture (Mitsuba 3's spectral bitmaps take the reflectance form and clamp
    /// beyond 1, which would change a bright texel's colour).
    ReflectanceOrUnbounded,
}

impl SpectrumKind {
    /// The form `rgb` takes under this kind: `Reflectance` or `Unbounded`.
    #[inline]
    fn form(self, rgb: Rgb) -> SpectrumKind {
        match self {
            SpectrumKind::ReflectanceOrUnbounded if rgb.max_channel() <= 1.0 => SpectrumKind::Reflectance,
            SpectrumKind::ReflectanceOrUnbounded => SpectrumKind::Unbounded,
            k => k,
        }
    }
}

/// The spectrum of `rgb` used as `kind`, fitted for it alone. Cost: a few dozen integrations
/// over 470 wavelengths (for values converted once).
pub fn fitted(rgb: Rgb, kind: SpectrumKind) -> ScaledSpectrum {
    let table = srgb_table();
    match kind.form(rgb) {
        SpectrumKind::Reflectance => {
            ScaledSpectrum { scale: 1.0, shape: table.fitted_spectrum(rgb.to_array()).0, illuminant: false }
        }
        _ => table.unbounded(rgb.to_array()),
    }
}

/// The spectrum of emitted `rgb` (the colour as light), fitted for it alone. Cost: as
/// [`fitted`].
pub fn fitted_emission(rgb: Rgb) -> ScaledSpectrum {
    srgb_table().illuminant(rgb.to_array())
}

/// The spectrum of `rgb` used as `kind`, from the table. Cost: one table interpolation.
#[inline]
pub fn interpolated(rgb: Rgb, kind: SpectrumKind) -> ScaledSpectrum {
    let table = srgb_table();
    match kind.form(rgb) {
        SpectrumKind::Reflectance => {
            ScaledSpectrum { scale: 1.0, shape: table.spectrum(rgb.to_array()), illuminant: false }
        }
        _ => table.interpolated_scaled(rgb.to_array(), false),
    }
}

/// `s` at the wavelengths `lambda`, one per channel.
#[inline]
pub fn at(s: &ScaledSpectrum, lambda: &[f32; N_WAVELENGTHS]) -> Rgb {
    Rgb::from_array(lambda.map(|l| s.eval(l)))
}

/// Emitted radiance (or intensity, irradiance) `rgb` at the wavelengths `wl`: unchanged in RGB
/// transport, the emitted form's values in spectral transport. Cost: one table interpolation
/// and three lookups of D65 in spectral transport, nothing in RGB.
#[inline]
pub fn emission(rgb: Rgb, wl: Wavelengths) -> Rgb {
    match wl.get() {
        None => rgb,
        Some(_) if rgb.is_black() => Rgb::BLACK,
        Some(lambda) => at(&srgb_table().interpolated_scaled(rgb.to_array(), true), lambda),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::Pcg32;
    use crate::spectral::wavelengths::SampledWavelengths;

    /// Averaged over hero wavelengths, a converted colour seen through the film's integration
    /// is the colour again: emission as light (white light is white), reflectances and
    /// unbounded values lit by white light. Tolerance 1.5 % (the table's interpolation and
    /// the Monte Carlo error of 200 000 paths).
    #[test]
    fn colours_come_back_through_the_film() {
        let colours = [
            Rgb::new(1.0, 1.0, 1.0),
            Rgb::new(0.8, 0.6, 0.3),
            Rgb::new(0.1, 0.5, 0.9),
            Rgb::new(0.05, 0.02, 0.01),
            Rgb::new(0.63, 0.065, 0.05),
        ];
        let n = 200_000;
        for c in colours {
            for (case, scale) in
                [("emission", 1.0f32), ("emission ×40", 40.0), ("reflectance", 1.0), ("unbounded", 3.0)]
            {
                let mut rng = Pcg32::new(7, 1);
                let mut sum = [0.0f64; 3];
                let fit_r = fitted(c, SpectrumKind::Reflectance);
                let fit_u = fitted(c * scale, SpectrumKind::Unbounded);
                for _ in 0..n {
                    let wl = SampledWavelengths::sample(rng.next_f32());
                    let lambda = wl.lambda;
                    let v = match case {
                        "reflectance" => at(&fit_r, &lambda) * emission(Rgb::WHITE, wl.wavelengths()),
                        "unbounded" => at(&fit_u, &lambda) * emission(Rgb::WHITE, wl.wavelengths()),
                        _ => emission(c * scale, wl.wavelengths()),
                    };
                    for (s, c) in sum.iter_mut().zip(wl.to_rgb(v).to_array()) {
                        *s += c as f64 / n as f64;
                    }
                }
                let want = c * scale;
                for (k, (&got, w)) in sum.iter().zip(want.to_array()).enumerate() {
                    let tol = 0.015 * want.max_channel() as f64;
                    assert!((got - w as f64).abs() < tol, "{case} {c:?}: channel {k} {got} vs {w}");
                }
            }
        }
    }

    #[test]
    fn rgb_transport_keeps_colours_and_black_stays_black() {
        let c = Rgb::new(0.2, 3.0, 0.5);
        assert_eq!(emission(c, Wavelengths::RGB), c);
        let wl = SampledWavelengths::sample(0.3).wavelengths();
        assert_eq!(emission(Rgb::BLACK, wl), Rgb::BLACK);
        assert!(emission(Rgb::new(f32::NAN, 1.0, 0.0), wl).is_finite());
        let s = interpolated(Rgb::new(-1.0, f32::INFINITY, 0.5), SpectrumKind::Unbounded);
        assert!(at(&s, wl.get().unwrap()).is_finite());
    }
}
