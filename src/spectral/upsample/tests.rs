use super::*;
use crate::sampler::Pcg32;
use crate::scene::spectrum::{SpectrumUse, sampled_to_rgb};

/// The RGB-mode conversion of a spectrum (what loading a `<spectrum>` reflectance gives),
/// sampled every nanometre.
fn rgb_of(s: &SigmoidPolynomial) -> [f32; 3] {
    let pairs: Vec<(f64, f64)> = (360..=830).map(|w| (w as f64, s.eval(w as f32) as f64)).collect();
    let (rgb, _) = sampled_to_rgb(&pairs, SpectrumUse::Reflectance);
    [rgb.r, rgb.g, rgb.b]
}

/// Upsampled reflectances convert back to the colour they came from, by the RGB mode's own
/// conversion of spectra (an independent integration), over random colours of the whole
/// gamut, saturated ones included.
#[test]
fn upsampled_reflectances_keep_their_colour() {
    let table = srgb_table();
    let mut rng = Pcg32::new(5, 2);
    let mut worst = 0f32;
    let mut colours: Vec<[f32; 3]> = (0..2000).map(|_| [rng.next_f32(), rng.next_f32(), rng.next_f32()]).collect();
    colours.extend([
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 1.0],
        [0.9, 0.1, 0.6],
    ]);
    for rgb in colours {
        let back = rgb_of(&table.spectrum(rgb));
        for n in 0..3 {
            worst = worst.max((back[n] - rgb[n]).abs());
        }
    }
    assert!(worst < 0.0075, "largest round-trip difference {worst}");
}

/// Spectra fitted for one colour alone keep it within the accuracy of the spectral
/// integrations (0.3 % of each component, 2·10⁻⁵ for components near 0), dark and saturated
/// colours included; every fit reaches its colour (CIELAB distance below 10⁻³).
#[test]
fn fitted_reflectances_keep_their_colour() {
    let table = srgb_table();
    let mut rng = Pcg32::new(6, 3);
    let mut colours: Vec<[f32; 3]> = (0..300).map(|_| [rng.next_f32(), rng.next_f32(), rng.next_f32()]).collect();
    colours.extend((0..100).map(|_| [rng.next_f32() * 0.05, rng.next_f32() * 0.05, rng.next_f32() * 0.05]));
    colours.extend([[0.05, 0.04, 0.03], [0.9, 0.1, 0.6], [0.02, 0.5, 0.01], [0.8, 0.8, 0.79]]);
    for rgb in colours {
        let (s, distance) = table.fitted_spectrum(rgb);
        assert!(distance < 1e-3, "{rgb:?}: CIELAB distance {distance}");
        let back = rgb_of(&s);
        for n in 0..3 {
            let d = (back[n] - rgb[n]).abs();
            assert!(d <= 3e-3 * rgb[n] + 2e-5, "{rgb:?} -> {back:?}");
        }
    }
}

/// Near-white reflectances fit smooth spectra, high wherever the eye sees (430–650 nm): an
/// undamped step from the table's spectrum lands on a narrow notch in an otherwise flat
/// spectrum of the same colour (zero at 464 nm for (0.99, 0.999, 0.99)), whose powers, light
/// scattered many times in a high-albedo medium, keep the wrong colour (red 11 % too bright,
/// blue 24 % too dark on Mitsuba's `homo_area_light` scene).
#[test]
fn near_white_reflectances_fit_smooth_spectra() {
    let table = srgb_table();
    let mut rng = Pcg32::new(8, 1);
    let mut colours: Vec<[f32; 3]> = (0..500)
        .map(|_| [0.98 + 0.02 * rng.next_f32(), 0.98 + 0.02 * rng.next_f32(), 0.98 + 0.02 * rng.next_f32()])
        .collect();
    colours.extend([[0.99, 0.999, 0.99], [0.99, 0.99, 0.999], [0.999, 0.99, 0.99]]);
    for rgb in colours {
        let (s, distance) = table.fitted_spectrum(rgb);
        assert!(distance < 1e-3, "{rgb:?}: CIELAB distance {distance}");
        for nm in 430..=650 {
            let v = s.eval(nm as f32);
            assert!(v > 0.95, "{rgb:?}: {v} at {nm} nm");
        }
    }
}

/// Emission and unbounded values keep their colour: as light (integrated as it is) and under
/// D65 respectively, by the RGB mode's conversions, at scales from 10⁻³ to 10³.
#[test]
fn emission_and_unbounded_values_keep_their_colour() {
    let table = srgb_table();
    let mut rng = Pcg32::new(2, 7);
    for _ in 0..100 {
        let scale = 10f32.powf(rng.next_f32() * 6.0 - 3.0);
        let rgb = [rng.next_f32() * scale, rng.next_f32() * scale, rng.next_f32() * scale];
        for (s, usage) in
            [(table.illuminant(rgb), SpectrumUse::Emission), (table.unbounded(rgb), SpectrumUse::Reflectance)]
        {
            let pairs: Vec<(f64, f64)> = (360..=830).map(|w| (w as f64, s.eval(w as f32) as f64)).collect();
            let back = if usage == SpectrumUse::Emission {
                let (c, _) = sampled_to_rgb(&pairs, usage);
                [c.r, c.g, c.b]
            } else {
                // unclamped: the reflectance conversion clamps to [0, 1]
                let shape: Vec<(f64, f64)> = pairs.iter().map(|&(w, v)| (w, v / s.scale as f64)).collect();
                let (c, _) = sampled_to_rgb(&shape, usage);
                [c.r * s.scale, c.g * s.scale, c.b * s.scale]
            };
            for n in 0..3 {
                let d = (back[n] - rgb[n]).abs();
                assert!(d <= 4e-3 * rgb[n] + 1e-4 * scale, "{usage:?} {rgb:?} -> {back:?}");
            }
        }
    }
    assert_eq!(table.illuminant([0.0, -1.0, f32::NAN]).eval(500.0), 0.0);
}

/// Every upsampled spectrum lies within [0, 1]; greys are flat and exact, black and white
/// included.
#[test]
fn spectra_are_bounded_and_greys_flat() {
    let table = srgb_table();
    let mut rng = Pcg32::new(8, 1);
    for _ in 0..500 {
        let s = table.spectrum([rng.next_f32(), rng.next_f32(), rng.next_f32()]);
        for w in (360..=830).step_by(5) {
            let v = s.eval(w as f32);
            assert!((0.0..=1.0).contains(&v), "{v} at {w} nm");
        }
    }
    for g in [0.0, 0.18, 0.5, 1.0] {
        let s = table.spectrum([g, g, g]);
        for w in [360.0, 550.0, 830.0] {
            assert!((s.eval(w) - g).abs() < 1e-6, "grey {g}: {} at {w}", s.eval(w));
        }
    }
    assert_eq!(table.spectrum([f32::NAN, 2.0, -1.0]).eval(500.0), table.spectrum([0.0, 1.0, 0.0]).eval(500.0));
    // colours too dark for a float's range of ratios
    for rgb in [[1e-39, 0.0, 0.0], [1e-39, 1e-45, 0.0], [0.0, 1e-30, 1e-38]] {
        let s = table.spectrum(rgb);
        assert!(s.c.iter().all(|c| c.is_finite()), "{rgb:?}: {s:?}");
        assert!(s.eval(550.0) < 1e-3, "{rgb:?}: {}", s.eval(550.0));
    }
}

#[test]
fn linear_systems_are_solved() {
    let a = [[2.0, 1.0, 0.0], [0.0, 0.0, 3.0], [1.0, -1.0, 1.0]];
    let x = solve3(a, [3.0, 6.0, 2.0]).unwrap();
    for (v, e) in x.iter().zip([1.0, 1.0, 2.0]) {
        assert!((v - e).abs() < 1e-12);
    }
    assert!(solve3([[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 0.0, 1.0]], [1.0, 2.0, 3.0]).is_none());
}
