//! Test configurations and checks for the wrapping BSDFs (`mask`, `blendbsdf`, `normalmap`).

use super::*;
use crate::math::Vec3;
use crate::sampler::Pcg32;
use crate::texture::TexPoint;
use crate::texture::Texture;

fn grey(v: f32) -> Texture {
    Texture::Constant(Rgb::splat(v))
}

fn rough_plastic() -> Bsdf {
    Bsdf::RoughPlastic(RoughPlastic::new(
        1.49,
        Microfacet::new(MicrofacetType::Ggx, 0.2, 0.2, true),
        grey(0.5),
        grey(1.0),
        false,
    ))
}

fn rough_metal(a: f32, b: f32) -> Bsdf {
    Bsdf::RoughConductor(RoughConductor {
        ior_texture: None,
        eta: Rgb::new(0.2, 0.4, 1.4),
        k: Rgb::new(4.0, 2.4, 1.6),
        distribution: Microfacet::new(MicrofacetType::Beckmann, a, b, true),
        specular_reflectance: grey(1.0),
        alpha_texture: None,
    })
}

fn rough_glass() -> Bsdf {
    Bsdf::RoughDielectric(RoughDielectric {
        eta: 1.5,
        distribution: Microfacet::new(MicrofacetType::Ggx, 0.3, 0.3, true),
        specular_reflectance: grey(1.0),
        specular_transmittance: grey(1.0),
        alpha_texture: None,
        dispersion: None,
    })
}

/// A normal texture encoding the unit normal `n`.
pub(super) fn normal_texture(n: Vec3) -> Texture {
    let n = n.normalize();
    Texture::Constant(Rgb::new(0.5 * (n.x + 1.0), 0.5 * (n.y + 1.0), 0.5 * (n.z + 1.0)))
}

/// Reciprocal wrappers: masks and blends (with smooth and delta components).
pub(super) fn reciprocal_wrappers() -> Vec<(&'static str, Bsdf)> {
    vec![
        ("mask plastic", Bsdf::Mask(Mask { opacity: grey(0.4), nested: Box::new(rough_plastic()) })),
        (
            "blend diffuse metal",
            Bsdf::Blend(Blend {
                weight: grey(0.3),
                bsdfs: Box::new([Bsdf::Diffuse(Diffuse { reflectance: grey(0.6) }), rough_metal(0.1, 0.4)]),
            }),
        ),
        (
            "blend plastic glass",
            Bsdf::Blend(Blend { weight: grey(0.6), bsdfs: Box::new([rough_plastic(), rough_glass()]) }),
        ),
    ]
}

/// Normal-mapped BSDFs: not reciprocal (the cosine is the perturbed frame's).
pub(super) fn normal_mapped() -> Vec<(&'static str, Bsdf)> {
    vec![
        (
            "normalmap diffuse",
            Bsdf::NormalMap(NormalMap {
                normals: Perturbation::NormalTexture(normal_texture(Vec3::new(0.4, -0.2, 0.9))),
                nested: Box::new(Bsdf::Diffuse(Diffuse { reflectance: grey(0.7) })),
                flip_invalid_normals: true,
                use_shadowing_function: true,
            }),
        ),
        (
            "normalmap plastic",
            Bsdf::NormalMap(NormalMap {
                normals: Perturbation::NormalTexture(normal_texture(Vec3::new(-0.3, 0.3, 0.9))),
                nested: Box::new(rough_plastic()),
                flip_invalid_normals: true,
                use_shadowing_function: true,
            }),
        ),
        (
            "normalmap anisotropic metal",
            Bsdf::NormalMap(NormalMap {
                normals: Perturbation::NormalTexture(normal_texture(Vec3::new(0.2, 0.1, 0.95))),
                nested: Box::new(rough_metal(0.1, 0.4)),
                flip_invalid_normals: false,
                use_shadowing_function: false,
            }),
        ),
    ]
}

fn albedo(bsdf: &Bsdf, wi: Vec3) -> Rgb {
    let mut rng = Pcg32::new(3, 3);
    let n = 200_000;
    let mut sum = Rgb::BLACK;
    for _ in 0..n {
        if let Some(s) = bsdf.sample(TexPoint::ZERO, wi, rng.next_f32(), rng.next_vec2(), TransportMode::Importance) {
            sum += s.weight;
        }
    }
    sum / n as f32
}

/// Furnace: a blend of lossless BSDFs (with a delta component) and a mask over one are
/// lossless; a normal map loses what falls below either horizon, never gains.
#[test]
fn wrappers_in_the_white_furnace() {
    let white = || Bsdf::Diffuse(Diffuse { reflectance: grey(1.0) });
    let mirror = Bsdf::Conductor(Conductor {
        ior_texture: None,
        eta: Rgb::BLACK,
        k: Rgb::WHITE,
        specular_reflectance: grey(1.0),
    });
    let blend = Bsdf::Blend(Blend { weight: grey(0.3), bsdfs: Box::new([white(), mirror]) });
    let mask = Bsdf::Mask(Mask { opacity: grey(0.2), nested: Box::new(white()) });
    for wi in [Vec3::Z, Vec3::new(0.5, 0.2, 0.7).normalize(), Vec3::new(-0.8, 0.3, 0.25).normalize()] {
        for b in [&blend, &mask] {
            let a = albedo(b, wi).mean();
            assert!((a - 1.0).abs() < 0.01, "{b:?} at {wi:?}: albedo {a}");
        }
        let tilted = Bsdf::NormalMap(NormalMap {
            normals: Perturbation::NormalTexture(normal_texture(Vec3::new(0.5, 0.0, 0.85))),
            nested: Box::new(white()),
            flip_invalid_normals: true,
            use_shadowing_function: true,
        });
        let a = albedo(&tilted, wi).mean();
        // (black where wi is below the perturbed horizon, as in Mitsuba)
        let floor = if wi == Vec3::Z { 0.5 } else { 0.0 };
        assert!(a <= 1.005 && a >= floor, "normal map at {wi:?}: albedo {a}");
    }
    // an untilted normal map is the nested BSDF
    let flat = Bsdf::NormalMap(NormalMap {
        normals: Perturbation::NormalTexture(normal_texture(Vec3::Z)),
        nested: Box::new(white()),
        flip_invalid_normals: true,
        use_shadowing_function: true,
    });
    let a = albedo(&flat, Vec3::new(0.5, 0.2, 0.7).normalize()).mean();
    assert!((a - 1.0).abs() < 0.01, "flat normal map albedo {a}");
}

/// A blend's value is the weighted sum; its weight and a mask's opacity follow their textures.
#[test]
fn blend_weights_and_mask_opacity() {
    let a = Bsdf::Diffuse(Diffuse { reflectance: grey(0.2) });
    let b = Bsdf::Diffuse(Diffuse { reflectance: grey(0.8) });
    let blend = Bsdf::Blend(Blend { weight: grey(0.25), bsdfs: Box::new([a, b]) });
    let (wi, wo) = (Vec3::Z, Vec3::new(0.3, 0.1, 0.9).normalize());
    let f = blend.eval(TexPoint::ZERO, wi, wo, TransportMode::Radiance).r;
    let expect = (0.75 * 0.2 + 0.25 * 0.8) * wo.z / std::f32::consts::PI;
    assert!((f - expect).abs() < 1e-6, "{f} vs {expect}");
    assert!((blend.lambertian(TexPoint::ZERO, wi).unwrap().r - 0.35).abs() < 1e-6);
    let mask =
        Bsdf::Mask(Mask { opacity: Texture::Constant(Rgb::new(0.2, 0.5, 0.9)), nested: Box::new(blend.clone()) });
    let o = mask.opacity(TexPoint::ZERO, wi).unwrap();
    assert!((o - Rgb::new(0.2, 0.5, 0.9).luminance()).abs() < 1e-6);
    let two = Bsdf::TwoSided(Box::new(mask.clone()), Box::new(blend));
    assert!(two.opacity(TexPoint::ZERO, wi).is_some() && two.opacity(TexPoint::ZERO, -wi).is_none());
    assert!(mask.has_mask() && two.has_mask());
}
