//! Statistical tests of every BSDF: chi-square of the sampled directions against `pdf`, sample
//! weights against `eval / pdf`, white-furnace energy bounds, and reciprocity.

use super::*;
use crate::math::Vec3;
use crate::sampler::Pcg32;
use crate::stats::chi2::SphereChi2;
use crate::texture::TexPoint;
use crate::texture::Texture;

fn white() -> Texture {
    Texture::Constant(Rgb::WHITE)
}

fn rough(kind: MicrofacetType, a: f32, b: f32) -> Microfacet {
    Microfacet::new(kind, a, b, true)
}

/// Every non-delta BSDF configuration worth testing.
fn smooth_bsdfs() -> Vec<(&'static str, Bsdf)> {
    let gold_eta = Rgb::new(0.143, 0.374, 1.442);
    let gold_k = Rgb::new(3.983, 2.385, 1.603);
    let mut v: Vec<(&'static str, Bsdf)> = vec![
        ("diffuse", Bsdf::Diffuse(Diffuse { reflectance: Texture::Constant(Rgb::splat(0.5)) })),
        ("plastic", Bsdf::Plastic(Plastic::new(1.49, Texture::Constant(Rgb::splat(0.5)), white(), false))),
        (
            "twosided diffuse",
            Bsdf::TwoSided(
                Box::new(Bsdf::Diffuse(Diffuse { reflectance: white() })),
                Box::new(Bsdf::Diffuse(Diffuse { reflectance: white() })),
            ),
        ),
    ];
    for (name, kind) in [("ggx", MicrofacetType::Ggx), ("beckmann", MicrofacetType::Beckmann)] {
        for (a, b) in [(0.3, 0.3), (0.1, 0.4)] {
            let d = rough(kind, a, b);
            v.push((
                name,
                Bsdf::RoughConductor(RoughConductor {
                    ior_texture: None,
                    eta: gold_eta,
                    k: gold_k,
                    distribution: d,
                    specular_reflectance: white(),
                    alpha_texture: None,
                }),
            ));
            v.push((
                name,
                Bsdf::RoughDielectric(RoughDielectric {
                    eta: 1.5,
                    distribution: d,
                    specular_reflectance: white(),
                    specular_transmittance: white(),
                    alpha_texture: None,
                    dispersion: None,
                }),
            ));
            v.push((
                name,
                Bsdf::RoughPlastic(RoughPlastic::new(1.49, d, Texture::Constant(Rgb::splat(0.5)), white(), false)),
            ));
        }
        // the non-visible sampling path
        let d = Microfacet::new(kind, 0.4, 0.4, false);
        v.push((
            name,
            Bsdf::RoughConductor(RoughConductor {
                ior_texture: None,
                eta: gold_eta,
                k: gold_k,
                distribution: d,
                specular_reflectance: white(),
                alpha_texture: None,
            }),
        ));
        v.push((
            name,
            Bsdf::RoughDielectric(RoughDielectric {
                eta: 1.33,
                distribution: d,
                specular_reflectance: white(),
                specular_transmittance: white(),
                alpha_texture: None,
                dispersion: None,
            }),
        ));
    }
    for n in [1.0, 30.0, 400.0] {
        let c = |v: f32| Texture::Constant(Rgb::splat(v));
        v.push(("phong", Bsdf::Phong(Phong::new(c(0.5), c(0.4), c(n)))));
    }
    // a textured exponent, and all light in the lobe
    v.push((
        "phong",
        Bsdf::Phong(Phong::new(Texture::Constant(Rgb::BLACK), white(), Texture::Constant(Rgb::splat(8.0)))),
    ));
    v.extend(super::tests_wrappers::reciprocal_wrappers());
    v
}

/// [`smooth_bsdfs`] and the non-reciprocal normal-mapped ones.
fn all_smooth_bsdfs() -> Vec<(&'static str, Bsdf)> {
    let mut v = smooth_bsdfs();
    v.extend(super::tests_wrappers::normal_mapped());
    v.extend(super::tests_principled::principled_bsdfs());
    v
}

fn incident_directions() -> [Vec3; 4] {
    [
        Vec3::new(0.0, 0.0, 1.0),
        Vec3::new(0.5, 0.2, 0.7).normalize(),
        Vec3::new(-0.8, 0.3, 0.25).normalize(),
        Vec3::new(0.3, -0.4, -0.6).normalize(),
    ]
}

#[test]
fn bsdf_samplers_pass_chi2() {
    let uv = TexPoint::ZERO;
    let mode = TransportMode::Radiance;
    for (name, bsdf) in all_smooth_bsdfs() {
        for wi in incident_directions() {
            let mut rng = Pcg32::new(5, 77);
            let mut t = SphereChi2::new(
                |u| {
                    let s = bsdf.sample(uv, wi, rng.next_f32(), u, mode)?;
                    (!s.delta).then_some(s.wo)
                },
                |wo| bsdf.pdf(uv, wi, wo),
            );
            t.sample_count = 400_000;
            let r = t.run();
            assert!(r.ok(), "{name} {bsdf:?} wi {wi:?}: {r:?}");
        }
    }
}

#[test]
fn sample_weights_match_eval_over_pdf() {
    let uv = TexPoint::ZERO;
    for mode in [TransportMode::Radiance, TransportMode::Importance] {
        for (name, bsdf) in all_smooth_bsdfs() {
            for wi in incident_directions() {
                let mut rng = Pcg32::new(9, 1);
                for _ in 0..2000 {
                    let Some(s) = bsdf.sample(uv, wi, rng.next_f32(), rng.next_vec2(), mode) else {
                        continue;
                    };
                    if s.delta {
                        continue;
                    }
                    let pdf = bsdf.pdf(uv, wi, s.wo);
                    let f = bsdf.eval(uv, wi, s.wo, mode);
                    assert!((pdf - s.pdf).abs() <= 2e-3 * pdf.max(1e-3), "{name}: pdf {pdf} vs sample {}", s.pdf);
                    let expect = f / pdf;
                    for c in 0..3 {
                        assert!(
                            (expect[c] - s.weight[c]).abs() <= 2e-3 * expect[c].max(1e-2),
                            "{name} {mode:?} wi {wi:?} wo {:?}: weight {:?} vs eval/pdf {expect:?}",
                            s.wo,
                            s.weight
                        );
                    }
                }
            }
        }
    }
}

/// Monte Carlo albedo: the mean sample weight.
fn albedo(bsdf: &Bsdf, wi: Vec3, mode: TransportMode) -> Rgb {
    let mut rng = Pcg32::new(3, 3);
    let n = 200_000;
    let mut sum = Rgb::BLACK;
    for _ in 0..n {
        if let Some(s) = bsdf.sample(TexPoint::ZERO, wi, rng.next_f32(), rng.next_vec2(), mode) {
            sum += s.weight;
        }
    }
    sum / n as f32
}

#[test]
fn white_furnace() {
    let imp = TransportMode::Importance;
    // Lossless BSDFs scatter everything.
    let lossless = [
        Bsdf::Diffuse(Diffuse { reflectance: white() }),
        Bsdf::Dielectric(Dielectric {
            eta: 1.5,
            specular_reflectance: white(),
            specular_transmittance: white(),
            dispersion: None,
        }),
        Bsdf::ThinDielectric(ThinDielectric {
            eta: 1.5,
            specular_reflectance: white(),
            specular_transmittance: white(),
            dispersion: None,
        }),
        Bsdf::Conductor(Conductor { ior_texture: None, eta: Rgb::BLACK, k: Rgb::WHITE, specular_reflectance: white() }),
    ];
    for b in &lossless {
        for wi in incident_directions() {
            if wi.z < 0.0 && !b.lobes().transmission {
                continue;
            }
            let a = albedo(b, wi, imp);
            assert!((a.mean() - 1.0).abs() < 0.01, "{b:?} at {wi:?}: albedo {a:?}");
        }
    }
    // Single-scattering microfacet models lose energy, never gain it, and lose little when smooth.
    for kind in [MicrofacetType::Ggx, MicrofacetType::Beckmann] {
        for alpha in [0.05f32, 0.3, 0.8] {
            let d = rough(kind, alpha, alpha);
            let metal = Bsdf::RoughConductor(RoughConductor {
                ior_texture: None,
                eta: Rgb::BLACK,
                k: Rgb::WHITE,
                distribution: d,
                specular_reflectance: white(),
                alpha_texture: None,
            });
            let glass = Bsdf::RoughDielectric(RoughDielectric {
                eta: 1.5,
                distribution: d,
                specular_reflectance: white(),
                specular_transmittance: white(),
                alpha_texture: None,
                dispersion: None,
            });
            for b in [metal, glass] {
                for wi in incident_directions() {
                    if wi.z < 0.0 && !b.lobes().transmission {
                        continue;
                    }
                    let a = albedo(&b, wi, imp).mean();
                    assert!(a <= 1.01, "{kind:?} {alpha} {wi:?}: albedo {a} > 1");
                    let floor = if alpha <= 0.05 {
                        0.95
                    } else if alpha <= 0.3 {
                        0.75
                    } else {
                        0.35
                    };
                    assert!(a >= floor, "{b:?} {wi:?}: albedo {a} below {floor}");
                }
            }
        }
    }
    // The normalised Phong lobe reflects all light at normal incidence and less elsewhere (the
    // lobe dips below the horizon); with ρd + ρs = 1 the BSDF never gains energy.
    for n in [1.0f32, 10.0, 100.0] {
        let lobe = Bsdf::Phong(Phong::new(Texture::Constant(Rgb::BLACK), white(), Texture::Constant(Rgb::splat(n))));
        let a = albedo(&lobe, Vec3::Z, imp).mean();
        assert!((a - 1.0).abs() < 0.01, "phong n = {n}: normal-incidence albedo {a}");
        let both = Bsdf::Phong(Phong::new(
            Texture::Constant(Rgb::splat(0.6)),
            Texture::Constant(Rgb::splat(0.4)),
            Texture::Constant(Rgb::splat(n)),
        ));
        for wi in incident_directions().into_iter().filter(|w| w.z > 0.0) {
            let a = albedo(&both, wi, imp).mean();
            assert!((0.6..=1.01).contains(&a), "phong n = {n} at {wi:?}: albedo {a}");
        }
    }
    // Plastic with a white base keeps at most the incident energy.
    let p = Bsdf::Plastic(Plastic::new(1.5, white(), white(), false));
    let a = albedo(&p, Vec3::new(0.3, 0.0, 0.9).normalize(), imp).mean();
    assert!(a <= 1.01 && a > 0.8, "plastic albedo {a}");
}

#[test]
fn smooth_dielectric_splits_by_fresnel() {
    let b = Bsdf::Dielectric(Dielectric {
        eta: 1.5,
        specular_reflectance: white(),
        specular_transmittance: white(),
        dispersion: None,
    });
    let wi = Vec3::new(0.0, 0.0, 1.0);
    let mut rng = Pcg32::new(1, 1);
    let mut refl = 0;
    let n = 100_000;
    for _ in 0..n {
        let s = b.sample(TexPoint::ZERO, wi, rng.next_f32(), rng.next_vec2(), TransportMode::Radiance).unwrap();
        if s.wo.z > 0.0 {
            refl += 1;
            assert!((s.wo - Vec3::Z).length() < 1e-6);
        } else {
            // radiance entering glass is compressed by 1/η²
            assert!((s.weight.r - 1.0 / 2.25).abs() < 1e-5);
            assert!((s.eta - 1.5).abs() < 1e-6);
        }
    }
    assert!((refl as f32 / n as f32 - 0.04).abs() < 0.003);
    // Snell's law at 45°
    let wi = Vec3::new(std::f32::consts::FRAC_1_SQRT_2, 0.0, std::f32::consts::FRAC_1_SQRT_2);
    let s = b.sample(TexPoint::ZERO, wi, 0.99, Vec2::ZERO, TransportMode::Importance).unwrap();
    let sin_t = (s.wo.x * s.wo.x + s.wo.y * s.wo.y).sqrt();
    assert!((sin_t * 1.5 - std::f32::consts::FRAC_1_SQRT_2).abs() < 1e-5);
    assert!(s.wo.x < 0.0 && s.wo.z < 0.0);
}

#[test]
fn reflection_is_reciprocal() {
    let mut rng = Pcg32::new(4, 4);
    for (name, bsdf) in smooth_bsdfs() {
        for _ in 0..200 {
            let wi = crate::math::warp::square_to_uniform_hemisphere(rng.next_vec2());
            let wo = crate::math::warp::square_to_uniform_hemisphere(rng.next_vec2());
            if wi.z < 0.05 || wo.z < 0.05 {
                continue;
            }
            let a = bsdf.eval(TexPoint::ZERO, wi, wo, TransportMode::Radiance) / wo.z;
            let b = bsdf.eval(TexPoint::ZERO, wo, wi, TransportMode::Radiance) / wi.z;
            for c in 0..3 {
                assert!((a[c] - b[c]).abs() <= 1e-3 * a[c].max(1e-3), "{name}: {a:?} vs {b:?}");
            }
        }
    }
}

#[test]
fn twosided_mirrors_the_back() {
    let b = Bsdf::TwoSided(
        Box::new(Bsdf::Diffuse(Diffuse { reflectance: Texture::Constant(Rgb::splat(0.8)) })),
        Box::new(Bsdf::Diffuse(Diffuse { reflectance: Texture::Constant(Rgb::splat(0.2)) })),
    );
    let wi = Vec3::new(0.0, 0.0, -1.0);
    let s = b.sample(TexPoint::ZERO, wi, 0.5, Vec2::new(0.3, 0.3), TransportMode::Radiance).unwrap();
    assert!(s.wo.z < 0.0);
    assert!((s.weight.r - 0.2).abs() < 1e-6);
    let one = Bsdf::Diffuse(Diffuse { reflectance: white() });
    assert!(one.sample(TexPoint::ZERO, wi, 0.5, Vec2::new(0.3, 0.3), TransportMode::Radiance).is_none());
}

/// The two parts add up to the BSDF, each part's sampler follows its own density, and its
/// weights are its value over that density.
#[test]
fn parts_add_up_and_sample_themselves() {
    let uv = TexPoint::ZERO;
    let mode = TransportMode::Radiance;
    for (name, bsdf) in all_smooth_bsdfs() {
        for wi in incident_directions() {
            let mut rng = Pcg32::new(4, 4);
            for _ in 0..500 {
                let wo = crate::math::warp::square_to_uniform_sphere(rng.next_vec2());
                let whole = bsdf.eval(uv, wi, wo, mode);
                let sum =
                    bsdf.eval_part(Part::Diffuse, uv, wi, wo, mode) + bsdf.eval_part(Part::Rest, uv, wi, wo, mode);
                for c in 0..3 {
                    assert!((whole[c] - sum[c]).abs() <= 1e-5 * whole[c].max(1.0), "{name}: {whole:?} vs {sum:?}");
                }
            }
            for part in [Part::Diffuse, Part::Rest] {
                if !bsdf.has_part(part) || bsdf.lobes().delta {
                    continue;
                }
                let mut rng = Pcg32::new(5, 78);
                let mut t = SphereChi2::new(
                    |u| Some(bsdf.sample_part(part, uv, wi, rng.next_f32(), u, mode)?.wo),
                    |wo| bsdf.pdf_part(part, uv, wi, wo),
                );
                t.sample_count = 300_000;
                let r = t.run();
                assert!(r.ok(), "{name} {part:?} wi {wi:?}: {r:?}");
                let mut rng = Pcg32::new(9, 2);
                for _ in 0..1000 {
                    let Some(s) = bsdf.sample_part(part, uv, wi, rng.next_f32(), rng.next_vec2(), mode) else {
                        continue;
                    };
                    let expect = bsdf.eval_part(part, uv, wi, s.wo, mode) / bsdf.pdf_part(part, uv, wi, s.wo);
                    for c in 0..3 {
                        assert!((expect[c] - s.weight[c]).abs() <= 2e-3 * expect[c].max(1e-2), "{name} {part:?}");
                    }
                }
            }
        }
    }
    // the smooth plastic's rest is its coating: a mirror reflection of Fresnel strength
    let plastic = Bsdf::Plastic(Plastic::new(1.5, Texture::Constant(Rgb::splat(0.5)), white(), false));
    let wi = Vec3::new(0.6, 0.0, 0.8);
    let s = plastic.sample_part(Part::Rest, TexPoint::ZERO, wi, 0.5, Vec2::splat(0.5), mode).unwrap();
    let (f, ..) = fresnel::fresnel_dielectric(0.8, 1.5);
    assert!(s.delta && (s.wo - Vec3::new(-0.6, 0.0, 0.8)).length() < 1e-5 && (s.weight.r - f).abs() < 1e-5);
}

/// The caustic weight of a lobe falls continuously with its roughness: no threshold decides
/// which estimator sees a glossy chain.
#[test]
fn caustic_weight_is_continuous_in_roughness() {
    assert_eq!(caustic_weight(0.0), 1.0);
    let mut prev = 1.0;
    for i in 1..=1000 {
        let a = i as f32 * 0.002;
        let w = caustic_weight(a);
        assert!(w < prev && prev - w < 0.02, "jump at alpha {a}: {prev} -> {w}");
        prev = w;
    }
    assert!(prev < 0.03);
    let metal = |a: f32| {
        Bsdf::RoughConductor(RoughConductor {
            ior_texture: None,
            eta: Rgb::BLACK,
            k: Rgb::WHITE,
            distribution: rough(MicrofacetType::Ggx, a, a),
            specular_reflectance: white(),
            alpha_texture: None,
        })
    };
    assert!((metal(0.1).rest_caustic_weight(Vec3::Z) - metal(0.11).rest_caustic_weight(Vec3::Z)).abs() < 0.1);
    let diffuse = Bsdf::Diffuse(Diffuse { reflectance: white() });
    assert!(!diffuse.focuses_caustics() && metal(0.3).focuses_caustics() && !Bsdf::Null.focuses_caustics());
}

/// A nearly smooth rough-plastic coating must transmit what a smooth interface transmits and
/// reflect internally what smooth Fresnel gives on the same directions.
#[test]
fn rough_plastic_coating_tables_approach_the_smooth_interface() {
    let eta = 1.5;
    let smooth = RoughPlastic::new(eta, rough(MicrofacetType::Ggx, 0.002, 0.002), white(), white(), false);
    for mu in [1.0f32, 0.8, 0.5, 0.3] {
        let expected = 1.0 - fresnel::fresnel_dielectric(mu, eta).0;
        let t = smooth.transmittance(mu);
        assert!((t - expected).abs() < 2e-3, "cos θ = {mu}: transmittance {t}, smooth {expected}");
    }
    // Mitsuba's average over 64 evenly spaced cosines, with smooth Fresnel
    let mu = |i: usize| (i as f32 / 63.0).max(1e-6);
    let fdr = 2.0 * (0..64).map(|i| fresnel::fresnel_dielectric(mu(i), 1.0 / eta).0 * mu(i)).sum::<f32>() / 64.0;
    let internal = smooth.internal_reflectance();
    assert!((internal - fdr).abs() < 0.003 * fdr, "internal reflectance {internal}, smooth {fdr}");
    let rough_coat = RoughPlastic::new(eta, rough(MicrofacetType::Ggx, 0.5, 0.5), white(), white(), false);
    for mu in [0.0f32, 0.2, 0.6, 1.0] {
        let t = rough_coat.transmittance(mu);
        assert!((0.0..=1.0).contains(&t), "cos θ = {mu}: transmittance {t}");
    }
}
