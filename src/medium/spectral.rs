//! A medium's coefficients in spectral transport: the values of its extinction and albedo at a
//! path's wavelengths, and majorants that bound the extinction there.
//!
//! Constants become spectra once, when the scene is built: the scene's own `<spectrum>` where
//! it gives one, else the colour's fitted spectrum: an albedo as a reflectance, an extinction
//! colour within [0, 1] as a reflectance too (Mitsuba 3's spectral variants read it so, and
//! take no other; `scale` makes it larger), a larger one in the unbounded form (pbrt-v4's). A
//! grid's colours are converted where they are looked up (the table's interpolation), its
//! extinction in the unbounded form, whose bound the majorants below rely on (Mitsuba fits
//! those as reflectances too, whose values no bound in the colour's components is known to
//! hold); a one-channel grid is grey, its value the same at every wavelength, as Mitsuba
//! reads it.
//!
//! **Majorants.** A constant extinction's majorant is its own value at the wavelengths, and a
//! one-channel grid's is its RGB majorant. A three-channel grid's looked-up spectrum is
//! `2m · s(λ)` with `m` the largest component of the interpolated colour and `0 ≤ s ≤ 1`
//! ([`crate::spectral::colour`]'s unbounded form), so twice the largest channel of a cell's RGB
//! majorant bounds it at every wavelength.
//!
//! Cost: a constant's value is one sigmoid per wavelength (a square root); a three-channel
//! grid's adds one table interpolation per lookup.

use crate::math::Rgb;
use crate::spectral::colour::{self, SpectrumKind};
use crate::spectral::spectrum::Spectrum;
use crate::spectral::wavelengths::N_WAVELENGTHS;

/// How one of a medium's volumes (extinction or albedo) becomes values at wavelengths.
#[derive(Clone, Debug, PartialEq)]
pub enum SpectralVolume {
    /// A constant: the same spectrum everywhere.
    Uniform(Spectrum),
    /// A grid's colours, converted as `kind` where they are looked up; a grey grid's (one
    /// channel) values are the same at every wavelength.
    PerLookup { kind: SpectrumKind, grey: bool },
}

impl SpectralVolume {
    /// The values at `lambda` of the volume whose colour at the point is `rgb`.
    #[inline]
    pub fn at(&self, rgb: Rgb, lambda: &[f32; N_WAVELENGTHS]) -> Rgb {
        match self {
            SpectralVolume::Uniform(s) => s.at(lambda),
            SpectralVolume::PerLookup { grey: true, .. } => Rgb::splat(rgb.r),
            SpectralVolume::PerLookup { kind, grey: false } => colour::at(&colour::interpolated(rgb, *kind), lambda),
        }
    }

    /// A bound at `lambda` on `scale` times the values of this (extinction) volume wherever
    /// `scale` times its colour is bounded per channel by `rgb_majorant`, for delta tracking.
    #[inline]
    pub fn majorant(&self, rgb_majorant: Rgb, scale: f32, lambda: &[f32; N_WAVELENGTHS]) -> Rgb {
        match self {
            SpectralVolume::Uniform(s) => s.at(lambda) * scale,
            SpectralVolume::PerLookup { grey: true, .. } => rgb_majorant,
            SpectralVolume::PerLookup { grey: false, .. } => Rgb::splat(2.0 * rgb_majorant.max_channel()),
        }
    }
}

/// A medium's extinction and albedo in spectral transport.
#[derive(Clone, Debug, PartialEq)]
pub struct MediumSpectra {
    pub sigma_t: SpectralVolume,
    pub albedo: SpectralVolume,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::Pcg32;

    /// The majorant of a three-channel grid bounds its looked-up spectrum at every wavelength,
    /// for colours anywhere in the cell's bound (saturated ones included); a grey grid's
    /// values and majorant are its value; a constant's majorant is its own value times the
    /// scale.
    #[test]
    fn majorants_bound_the_values_at_every_wavelength() {
        let mut rng = Pcg32::new(3, 5);
        let colour = SpectralVolume::PerLookup { kind: SpectrumKind::Unbounded, grey: false };
        for _ in 0..2000 {
            let bound = Rgb::new(rng.next_f32() * 4.0, rng.next_f32() * 4.0, rng.next_f32() * 4.0);
            // a colour within the bound, one channel often near zero (the most saturated)
            let c = Rgb::new(
                bound.r * rng.next_f32().powi(3),
                bound.g * rng.next_f32().powi(3),
                bound.b * rng.next_f32().powi(3),
            );
            let lambda =
                [360.0 + 470.0 * rng.next_f32(), 360.0 + 470.0 * rng.next_f32(), 360.0 + 470.0 * rng.next_f32()];
            let v = colour.at(c, &lambda);
            let m = colour.majorant(bound, 1.0, &lambda);
            for k in 0..3 {
                assert!(v[k] >= 0.0 && v[k] <= m[k] * (1.0 + 1e-5), "{c:?} at {lambda:?}: {v:?} over {m:?}");
            }
        }
        let grey = SpectralVolume::PerLookup { kind: SpectrumKind::Unbounded, grey: true };
        let lambda = [400.0, 550.0, 700.0];
        assert_eq!(grey.at(Rgb::splat(0.7), &lambda), Rgb::splat(0.7));
        assert_eq!(grey.majorant(Rgb::splat(0.9), 1.0, &lambda), Rgb::splat(0.9));
        let constant = SpectralVolume::Uniform(Spectrum::Constant(2.0));
        assert_eq!(constant.majorant(Rgb::splat(123.0), 0.5, &lambda), Rgb::splat(1.0));
    }
}
