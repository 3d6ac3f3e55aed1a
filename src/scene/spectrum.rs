//! Spectra to RGB, as Mitsuba 3's RGB variants do it when loading a scene, and named indices
//! of refraction.
//!
//! A sampled spectrum is linearly interpolated and integrated against the CIE 1931 matching
//! functions at 1000 wavelengths over 360–830 nm (zero outside the listed range), then
//! converted from XYZ to linear sRGB. Reflectances are integrated under D65 (so a flat
//! spectrum of 1 is white) and clamped to [0, 1]; emission and indices of refraction are
//! integrated as they are and only clamped below at 0.

use super::cie_data::{CIE_D65, CIE_MAX, CIE_MIN, CIE_SAMPLES, CIE_X, CIE_Y, CIE_Z};
use super::nodes::SpectrumValue;
use crate::math::Rgb;

/// Makes the CIE curves integrate a unit spectrum to luminance 1 (Mitsuba's constant).
const CIE_Y_NORMALIZATION: f64 = 1.0 / 106.750_259_399_414_06;
/// Makes D65 integrate to luminance 1 against the normalised curves.
const CIE_D65_NORMALIZATION: f64 = 1.0 / 98.997_417_518_762_55;

fn lerp_table(table: &[f64; CIE_SAMPLES], w: f64) -> f64 {
    if !(CIE_MIN..=CIE_MAX).contains(&w) {
        return 0.0;
    }
    let t = (w - CIE_MIN) * ((CIE_SAMPLES - 1) as f64 / (CIE_MAX - CIE_MIN));
    let i0 = (t as usize).min(CIE_SAMPLES - 2);
    let f = t - i0 as f64;
    table[i0] * (1.0 - f) + table[i0 + 1] * f
}

/// Normalised CIE 1931 XYZ matching functions at wavelength `w` (nm).
pub fn cie_xyz(w: f64) -> [f64; 3] {
    [
        lerp_table(&CIE_X, w) * CIE_Y_NORMALIZATION,
        lerp_table(&CIE_Y, w) * CIE_Y_NORMALIZATION,
        lerp_table(&CIE_Z, w) * CIE_Y_NORMALIZATION,
    ]
}

/// The D65 illuminant at `w` (nm), normalised to unit luminance.
pub fn cie_d65(w: f64) -> f64 {
    lerp_table(&CIE_D65, w) * CIE_D65_NORMALIZATION
}

/// XYZ to linear sRGB (Rec. 709 primaries, D65 white).
pub fn xyz_to_srgb(xyz: [f64; 3]) -> [f64; 3] {
    let [x, y, z] = xyz;
    [
        3.240479 * x - 1.537150 * y - 0.498535 * z,
        -0.969256 * x + 1.875991 * y + 0.041556 * z,
        0.055648 * x - 0.204043 * y + 1.057311 * z,
    ]
}

/// How a spectrum is used, which decides its conversion.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpectrumUse {
    /// A reflectance or transmittance: integrated under D65, clamped to [0, 1].
    Reflectance,
    /// Emitted radiance or intensity: integrated as is.
    Emission,
    /// An index of refraction or absorption coefficient: integrated as is.
    Unbounded,
}

/// A sampled spectrum to linear sRGB. Returns the colour and whether it had to be clamped.
pub fn sampled_to_rgb(pairs: &[(f64, f64)], usage: SpectrumUse) -> (Rgb, bool) {
    let steps = 1000;
    let mut xyz = [0.0f64; 3];
    let (front, back) = (pairs[0].0, pairs[pairs.len() - 1].0);
    let mut k = 0usize;
    for i in 0..steps {
        let w = CIE_MIN + (i as f64 / (steps - 1) as f64) * (CIE_MAX - CIE_MIN);
        if w < front || w > back {
            continue;
        }
        while k + 2 < pairs.len() && pairs[k + 1].0 <= w {
            k += 1;
        }
        let ((w0, v0), (w1, v1)) = (pairs[k], pairs[k + 1]);
        let v = ((w - w1) * v0 + (w0 - w) * v1) / (w0 - w1);
        let c = cie_xyz(w);
        let illum = if usage == SpectrumUse::Reflectance { cie_d65(w) } else { 1.0 };
        for j in 0..3 {
            xyz[j] += c[j] * v * illum;
        }
    }
    let scale = (CIE_MAX - CIE_MIN) / steps as f64;
    let rgb = xyz_to_srgb(xyz.map(|c| c * scale));
    let clamped_rgb = rgb.map(|c| if usage == SpectrumUse::Reflectance { c.clamp(0.0, 1.0) } else { c.max(0.0) });
    let clamped = clamped_rgb != rgb;
    (Rgb::new(clamped_rgb[0] as f32, clamped_rgb[1] as f32, clamped_rgb[2] as f32), clamped)
}

/// Planck's law: spectral radiance of a black body at `t` kelvin, in W/(m²·sr·nm).
pub fn planck(wavelength_nm: f64, t: f64) -> f64 {
    const C: f64 = 299_792_458.0;
    const H: f64 = 6.626_070_15e-34;
    const KB: f64 = 1.380_649e-23;
    let l = wavelength_nm * 1e-9;
    let v = (2.0 * H * C * C) / (l.powi(5) * ((H * C / (l * KB * t)).exp() - 1.0));
    v * 1e-9
}

/// Any spectrum value to RGB for its use. Returns the colour and whether it was clamped.
pub fn spectrum_to_rgb(s: &SpectrumValue, usage: SpectrumUse) -> (Rgb, bool) {
    match s {
        // Mitsuba 3's RGB variants integrate a uniform *emission* spectrum like any other, so
        // equal energy comes out reddish in sRGB (white is D65); a uniform reflectance or
        // index stays grey
        SpectrumValue::Uniform(v) if usage == SpectrumUse::Emission => {
            sampled_to_rgb(&[(CIE_MIN, *v), (CIE_MAX, *v)], SpectrumUse::Emission)
        }
        SpectrumValue::Uniform(v) | SpectrumValue::EqualEnergy(v) => (Rgb::splat(*v as f32), false),
        SpectrumValue::Sampled(p) => sampled_to_rgb(p, usage),
        SpectrumValue::Blackbody { kelvin, scale } => {
            let pairs: Vec<(f64, f64)> = (0..=94)
                .map(|i| {
                    let w = CIE_MIN + 5.0 * i as f64;
                    (w, planck(w, *kelvin) * scale)
                })
                .collect();
            sampled_to_rgb(&pairs, SpectrumUse::Emission)
        }
    }
}

/// Mitsuba's named indices of refraction (at 589 nm).
pub fn named_ior(name: &str) -> Option<f32> {
    Some(match name.trim().to_ascii_lowercase().as_str() {
        "vacuum" => 1.0,
        "helium" => 1.000_036,
        "hydrogen" => 1.000_132,
        "air" => 1.000_277,
        "carbon dioxide" => 1.000_45,
        "water" => 1.333_0,
        "acetone" => 1.36,
        "ethanol" => 1.361,
        "carbon tetrachloride" => 1.461,
        "glycerol" => 1.472_9,
        "benzene" => 1.501,
        "silicone oil" => 1.520_45,
        "bromine" => 1.661,
        "water ice" => 1.31,
        "fused quartz" => 1.458,
        "pyrex" => 1.470,
        "acrylic glass" => 1.49,
        "polypropylene" => 1.49,
        "bk7" => 1.504_6,
        "sodium chloride" => 1.544,
        "amber" => 1.55,
        "pet" => 1.575_0,
        "diamond" => 2.419,
        _ => return None,
    })
}

/// The names [`named_ior`] knows, for messages.
pub const IOR_NAMES: &str = "vacuum, helium, hydrogen, air, carbon dioxide, water, acetone, ethanol, carbon tetrachloride, glycerol, benzene, silicone oil, bromine, water ice, fused quartz, pyrex, acrylic glass, polypropylene, bk7, sodium chloride, amber, pet, diamond";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_reflectance_is_white() {
        let (c, _) = sampled_to_rgb(&[(360.0, 1.0), (830.0, 1.0)], SpectrumUse::Reflectance);
        for v in c.to_array() {
            assert!((v - 1.0).abs() < 0.01, "{c:?}");
        }
    }

    #[test]
    fn unit_emission_has_unit_luminance() {
        let (c, _) = sampled_to_rgb(&[(360.0, 1.0), (830.0, 1.0)], SpectrumUse::Emission);
        assert!((c.luminance() - 1.0).abs() < 0.01, "{c:?}");
    }

    /// Mitsuba 3.9.1 (scalar_rgb) gives `<spectrum name="radiance" value="0.1"/>` on an
    /// emitter as (0.120479, 0.0948291, 0.0908916), and a uniform reflectance as grey.
    #[test]
    fn uniform_emission_spectra_are_integrated_as_mitsuba_does() {
        let (c, _) = spectrum_to_rgb(&SpectrumValue::Uniform(0.1), SpectrumUse::Emission);
        for (a, b) in c.to_array().iter().zip([0.120479f32, 0.0948291, 0.0908916]) {
            assert!((a / b - 1.0).abs() < 2e-3, "{c:?}");
        }
        let (c, _) = spectrum_to_rgb(&SpectrumValue::Uniform(0.5), SpectrumUse::Reflectance);
        assert_eq!(c, Rgb::splat(0.5));
    }

    #[test]
    fn cbox_light_regression() {
        // The cbox scene's light. Renders of cbox.xml with this conversion match Mitsuba 3.9.1's
        // reference per channel to 0.1% (cbox-rgb.xml lists other values, from another tool).
        let (c, _) = sampled_to_rgb(&[(400.0, 0.0), (500.0, 8.0), (600.0, 15.6), (700.0, 18.4)], SpectrumUse::Emission);
        let expect = [20.7108f32, 10.8546, 2.77115];
        for (a, b) in c.to_array().iter().zip(expect) {
            assert!((a / b - 1.0).abs() < 1e-4, "{c:?} vs {expect:?}");
        }
    }
}
