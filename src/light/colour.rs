//! The colour of a light that does not vary over it (a point light's intensity, a constant
//! environment's radiance), in RGB and in spectral transport.

use crate::math::Rgb;
use crate::spectral::colour;
use crate::spectral::spectrum::Spectrum;
use crate::spectral::wavelengths::Wavelengths;

/// A light's constant colour: its linear sRGB value, and for spectral transport the spectrum
/// it emits (a scene's own `<spectrum>`, or one fitted to the colour as light). Memory: about
/// 40 bytes (a listed spectrum's values are shared).
#[derive(Clone, Debug, PartialEq)]
pub struct LightColour {
    /// The colour in linear sRGB (what RGB transport emits, and what light selection weighs).
    pub rgb: Rgb,
    spectrum: Option<Spectrum>,
}

impl LightColour {
    /// `rgb`, converted as light where it is looked up at wavelengths ([`colour::emission`]).
    pub fn new(rgb: Rgb) -> LightColour {
        LightColour { rgb, spectrum: None }
    }

    /// `rgb` emitting `spectrum` in spectral transport.
    pub fn with_spectrum(rgb: Rgb, spectrum: Spectrum) -> LightColour {
        LightColour { rgb, spectrum: Some(spectrum) }
    }

    /// The spectrum given for spectral transport, if any.
    pub fn spectrum(&self) -> Option<&Spectrum> {
        self.spectrum.as_ref()
    }

    /// The values at `wl`: the colour itself in RGB transport, the spectrum's values at the
    /// wavelengths in spectral transport. Cost: O(1) (a table interpolation for a colour
    /// without its spectrum).
    #[inline]
    pub fn at(&self, wl: Wavelengths) -> Rgb {
        match (wl.get(), &self.spectrum) {
            (None, _) => self.rgb,
            (Some(lambda), Some(s)) => s.at(lambda),
            (Some(_), None) => colour::emission(self.rgb, wl),
        }
    }
}

impl From<Rgb> for LightColour {
    fn from(rgb: Rgb) -> LightColour {
        LightColour::new(rgb)
    }
}
