//! Spectral transport: reflectances in RGB upsampled to smooth spectra ([`upsample`], Jakob &
//! Hanika 2019), colours entering transport as their spectra's values at a path's wavelengths
//! ([`colour`]), and hero-wavelength sampling with the film's integration of sampled values
//! against the CIE matching functions ([`wavelengths`], Wilkie et al. 2014).

pub mod colour;
pub mod spectrum;
pub mod upsample;
pub mod wavelengths;
