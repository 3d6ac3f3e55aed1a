//! Building blocks of spectral transport: reflectances in RGB upsampled to smooth spectra
//! ([`upsample`], Jakob & Hanika 2019) and hero-wavelength sampling with the film's
//! integration of sampled values against the CIE matching functions ([`wavelengths`], Wilkie
//! et al. 2014).

pub mod upsample;
pub mod wavelengths;
