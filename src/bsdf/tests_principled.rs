//! `principled` and `principledthin` against values from Mitsuba 3.9.1
//! (`tests/data/principled.txt`, written by `tests/mitsuba_compat/principled_values.py`), and
//! the configurations the generic sampler tests in `tests.rs` run them in.

use super::*;
use crate::math::Vec3;
use crate::sampler::Pcg32;
use crate::texture::TexPoint;
use crate::texture::Texture;

fn c(v: f32) -> Texture {
    Texture::Constant(Rgb::splat(v))
}

/// A `principled` with constant parameters (by name, as in Mitsuba; missing: Mitsuba's default).
fn principled(params: &[(&str, f32)], base: Rgb) -> Bsdf {
    let get = |n: &str, d: f32| params.iter().find(|(k, _)| *k == n).map_or(d, |(_, v)| *v);
    let eta = match params.iter().find(|(k, _)| *k == "eta") {
        Some((_, e)) => *e,
        None => 2.0 / (1.0 - (0.08 * get("specular", 0.5)).sqrt()) - 1.0,
    };
    Bsdf::Principled(Box::new(Principled {
        base_color: Texture::Constant(base),
        roughness: c(get("roughness", 0.5)),
        anisotropic: c(get("anisotropic", 0.0)),
        metallic: c(get("metallic", 0.0)),
        spec_trans: c(get("spec_trans", 0.0)),
        spec_tint: c(get("spec_tint", 0.0)),
        sheen: c(get("sheen", 0.0)),
        sheen_tint: c(get("sheen_tint", 0.0)),
        flatness: c(get("flatness", 0.0)),
        clearcoat: c(get("clearcoat", 0.0)),
        clearcoat_gloss: c(get("clearcoat_gloss", 0.0)),
        eta,
        rates: [1.0; 3],
    }))
}

/// A `principledthin` with constant parameters.
fn principled_thin(params: &[(&str, f32)], base: Rgb) -> Bsdf {
    let get = |n: &str, d: f32| params.iter().find(|(k, _)| *k == n).map_or(d, |(_, v)| *v);
    Bsdf::PrincipledThin(Box::new(PrincipledThin {
        base_color: Texture::Constant(base),
        roughness: c(get("roughness", 0.5)),
        anisotropic: c(get("anisotropic", 0.0)),
        spec_trans: c(get("spec_trans", 0.0)),
        spec_tint: c(get("spec_tint", 0.0)),
        sheen: c(get("sheen", 0.0)),
        sheen_tint: c(get("sheen_tint", 0.0)),
        flatness: c(get("flatness", 0.0)),
        diff_trans: c(get("diff_trans", 0.0)),
        eta: c(get("eta", 1.5)),
        rates: [1.0; 4],
    }))
}

/// Configurations for the chi-square, weight and part tests: every lobe on, alone and mixed
/// (the "smooth" ones are too sharp for the uniform estimate of the furnace test).
pub(super) fn principled_bsdfs() -> Vec<(&'static str, Bsdf)> {
    let base = Rgb::new(0.8, 0.4, 0.2);
    vec![
        ("principled default", principled(&[], base)),
        (
            "principled all lobes",
            principled(
                &[
                    ("roughness", 0.3),
                    ("anisotropic", 0.6),
                    ("metallic", 0.3),
                    ("spec_trans", 0.4),
                    ("spec_tint", 0.5),
                    ("sheen", 0.7),
                    ("sheen_tint", 0.5),
                    ("flatness", 0.4),
                    ("clearcoat", 0.8),
                    ("clearcoat_gloss", 0.6),
                ],
                base,
            ),
        ),
        ("principled glass", principled(&[("roughness", 0.45), ("spec_trans", 1.0), ("eta", 1.5)], base)),
        ("principled smooth glass", principled(&[("roughness", 0.15), ("spec_trans", 0.9), ("eta", 1.33)], base)),
        ("principled metal", principled(&[("roughness", 0.25), ("metallic", 1.0)], base)),
        ("principledthin default", principled_thin(&[], base)),
        (
            "principledthin smooth",
            principled_thin(&[("roughness", 0.3), ("spec_trans", 0.7), ("diff_trans", 0.4), ("eta", 1.5)], base),
        ),
        (
            "principledthin all lobes",
            principled_thin(
                &[
                    ("roughness", 0.6),
                    ("anisotropic", 0.5),
                    ("spec_trans", 0.5),
                    ("spec_tint", 0.3),
                    ("sheen", 0.5),
                    ("sheen_tint", 0.4),
                    ("flatness", 0.5),
                    ("diff_trans", 0.8),
                    ("eta", 1.4),
                ],
                base,
            ),
        ),
    ]
}

struct Case {
    bsdf: Bsdf,
    mode: TransportMode,
    wi: Vec3,
    wo: Vec3,
    value: Rgb,
    pdf: f32,
    line: usize,
}

fn cases() -> Vec<Case> {
    let text = include_str!("../../tests/data/principled.txt");
    let nums = |s: &str| s.split_whitespace().map(|x| x.parse::<f32>().unwrap()).collect::<Vec<_>>();
    let mut out = Vec::new();
    for (line, l) in text.lines().enumerate().filter(|(_, l)| !l.starts_with('#') && !l.trim().is_empty()) {
        let f: Vec<&str> = l.split('|').collect();
        let mut head = f[0].split_whitespace();
        let plugin = head.next().unwrap();
        let mode =
            if head.next().unwrap() == "importance" { TransportMode::Importance } else { TransportMode::Radiance };
        let mut params = Vec::new();
        let mut base = Rgb::splat(0.5);
        for kv in head {
            let (k, v) = kv.split_once('=').unwrap();
            if k == "base_color" {
                let b = v.split(',').map(|x| x.parse::<f32>().unwrap()).collect::<Vec<_>>();
                base = Rgb::new(b[0], b[1], b[2]);
            } else {
                params.push((k, v.parse::<f32>().unwrap()));
            }
        }
        let bsdf = if plugin == "principled" { principled(&params, base) } else { principled_thin(&params, base) };
        let (wi, wo, r) = (nums(f[1]), nums(f[2]), nums(f[3]));
        out.push(Case {
            bsdf,
            mode,
            wi: Vec3::new(wi[0], wi[1], wi[2]),
            wo: Vec3::new(wo[0], wo[1], wo[2]),
            value: Rgb::new(r[0], r[1], r[2]),
            pdf: r[3],
            line: line + 1,
        });
    }
    out
}

/// Every value and density agrees with Mitsuba 3's to float precision.
#[test]
fn principled_matches_mitsuba_values() {
    let cases = cases();
    assert!(cases.len() >= 300);
    let mut nonzero = 0;
    for k in &cases {
        let v = k.bsdf.eval(TexPoint::ZERO, k.wi, k.wo, k.mode);
        let pdf = k.bsdf.pdf(TexPoint::ZERO, k.wi, k.wo);
        let close = |a: f32, b: f32| (a - b).abs() <= 2e-3 * b.abs() + 1e-5;
        for ch in 0..3 {
            assert!(close(v[ch], k.value[ch]), "line {}: eval {v:?}, Mitsuba {:?}", k.line, k.value);
        }
        assert!(close(pdf, k.pdf), "line {}: pdf {pdf}, Mitsuba {}", k.line, k.pdf);
        nonzero += (k.value.max_channel() > 0.0) as usize;
    }
    // the table exercises the lobes, not just the zeros between them
    assert!(nonzero > cases.len() / 2, "{nonzero} of {} cases are non-zero", cases.len());
}

/// White furnace: the albedo that BSDF sampling estimates (the mean sample weight) equals the
/// integral of `eval` over the sphere estimated by uniform sampling, so sampling has no bias.
/// Burley's model is not energy conserving (diffuse and specular lobes are added, and the
/// retro-reflection brightens grazing angles), so the albedo is only bounded loosely.
#[test]
fn principled_white_furnace() {
    for (name, bsdf) in principled_bsdfs().into_iter().filter(|(n, _)| !n.contains("smooth")) {
        let white = match bsdf {
            Bsdf::Principled(mut p) => {
                p.base_color = Texture::Constant(Rgb::WHITE);
                Bsdf::Principled(p)
            }
            Bsdf::PrincipledThin(mut p) => {
                p.base_color = Texture::Constant(Rgb::WHITE);
                Bsdf::PrincipledThin(p)
            }
            b => b,
        };
        for wi in
            [Vec3::new(0.0, 0.0, 1.0), Vec3::new(0.6, 0.1, 0.79).normalize(), Vec3::new(0.9, 0.0, 0.2).normalize()]
        {
            let mode = TransportMode::Importance;
            let n = 400_000;
            let (mut sampled, mut uniform) = (0.0f64, 0.0f64);
            let mut rng = Pcg32::new(11, 5);
            for _ in 0..n {
                if let Some(s) = white.sample(TexPoint::ZERO, wi, rng.next_f32(), rng.next_vec2(), mode) {
                    sampled += s.weight.mean() as f64;
                }
                let wo = crate::math::warp::square_to_uniform_sphere(rng.next_vec2());
                uniform += (white.eval(TexPoint::ZERO, wi, wo, mode).mean() * 4.0 * crate::math::PI) as f64;
            }
            let (a, b) = (sampled / n as f64, uniform / n as f64);
            assert!((a - b).abs() < 0.02 * b.max(0.1), "{name} at {wi:?}: sampled albedo {a}, integral {b}");
            assert!(a > 0.3 && a < 1.3, "{name} at {wi:?}: albedo {a}");
        }
    }
}

/// In spectral transport a principled BSDF's value at a wavelength depends on that wavelength
/// alone, not on the other wavelengths the path carries: the tints (the base colour over its
/// luminance) take the colour's luminance, not a weighted sum of wavelength samples.
#[test]
fn principled_values_per_wavelength_do_not_depend_on_the_others() {
    use crate::spectral::colour::SpectrumKind;
    use crate::spectral::wavelengths::Wavelengths;
    use crate::texture::SpectralTexture;
    let spectral = |b: Bsdf| match b {
        Bsdf::Principled(mut p) => {
            p.base_color = Texture::Spectral(Box::new(SpectralTexture::new(p.base_color, SpectrumKind::Reflectance)));
            Bsdf::Principled(p)
        }
        Bsdf::PrincipledThin(mut p) => {
            p.base_color = Texture::Spectral(Box::new(SpectralTexture::new(p.base_color, SpectrumKind::Reflectance)));
            Bsdf::PrincipledThin(p)
        }
        b => b,
    };
    let params = [("sheen", 1.0), ("sheen_tint", 1.0), ("spec_tint", 1.0), ("metallic", 0.2), ("roughness", 0.4)];
    let base = Rgb::new(0.2, 0.7, 0.9);
    for b in [spectral(principled(&params, base)), spectral(principled_thin(&params, base))] {
        let (wi, wo) = (Vec3::new(0.6, 0.1, 0.79).normalize(), Vec3::new(-0.7, 0.2, 0.68).normalize());
        let at = |l: [f32; 3]| {
            let uv = TexPoint { wavelengths: Wavelengths::new(l), ..TexPoint::ZERO };
            b.eval(uv, wi, wo, TransportMode::Radiance).r
        };
        let (a, c) = (at([520.0, 420.0, 700.0]), at([520.0, 610.0, 450.0]));
        assert!(a > 0.0 && (a / c - 1.0).abs() < 1e-6, "{a} vs {c}");
    }
}
