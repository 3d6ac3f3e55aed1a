//! Dispersive dielectrics under hero-wavelength MIS: each wavelength's energy is kept, and a
//! wavelength sees its own index.

use super::*;
use crate::math::Vec3;
use crate::sampler::Pcg32;
use crate::spectral::spectrum::Spectrum;
use crate::spectral::wavelengths::Wavelengths;
use crate::texture::{TexPoint, Texture};

const SET: [f32; 3] = [430.0, 540.0, 680.0];

/// A strongly dispersive glass (Cauchy `1.45 + 0.02/λ²`, λ in µm: 1.558 at 430 nm, 1.493 at
/// 680 nm), tabulated per nanometre as the loader does.
fn dispersion() -> Spectrum {
    Spectrum::tabulated(|nm| (1.45 + 0.02 / ((nm * 1e-3) * (nm * 1e-3))) as f32)
}

fn white() -> Texture {
    Texture::Constant(Rgb::WHITE)
}

fn smooth(dispersion: Option<Spectrum>, eta: f32) -> Bsdf {
    Bsdf::Dielectric(Dielectric { eta, specular_reflectance: white(), specular_transmittance: white(), dispersion })
}

fn thin(dispersion: Option<Spectrum>, eta: f32) -> Bsdf {
    Bsdf::ThinDielectric(ThinDielectric {
        eta,
        specular_reflectance: white(),
        specular_transmittance: white(),
        dispersion,
    })
}

fn rough(dispersion: Option<Spectrum>, eta: f32) -> Bsdf {
    Bsdf::RoughDielectric(RoughDielectric {
        eta,
        dispersion,
        distribution: Microfacet::new(MicrofacetType::Ggx, 0.3, 0.3, true),
        specular_reflectance: white(),
        specular_transmittance: white(),
        alpha_texture: None,
    })
}

/// Per wavelength of [`SET`], the hero-wavelength MIS estimate of the directional albedo
/// `E[weight_k / mean(wavelength_pdfs)]`, averaged over the three rotations of the set (each
/// wavelength the hero in turn, as hero sampling makes them equally likely), and the plain
/// estimate of each wavelength's albedo with a non-dispersive BSDF of that wavelength's index.
fn albedos(make: fn(Option<Spectrum>, f32) -> Bsdf, wi: Vec3, n: usize) -> ([f64; 3], [f64; 3]) {
    let d = dispersion();
    let dispersive = make(Some(d.clone()), 1.5);
    let mut mis = [0.0f64; 3];
    let mut plain = [0.0f64; 3];
    let mut rng = Pcg32::new(11, 5);
    for rotation in 0..3 {
        let lambda: [f32; 3] = std::array::from_fn(|c| SET[(rotation + c) % 3]);
        let uv = TexPoint { wavelengths: Wavelengths::new(lambda), ..TexPoint::ZERO };
        for _ in 0..n {
            let (u1, u2) = (rng.next_f32(), rng.next_vec2());
            if let Some(bs) = dispersive.sample(uv, wi, u1, u2, TransportMode::Importance) {
                let r = dispersive.wavelength_pdfs(uv, wi, &bs).expect("dispersive at a spectral point");
                assert_eq!(r.r, 1.0, "the hero's own ratio");
                let est = bs.weight / r.mean();
                for c in 0..3 {
                    mis[(rotation + c) % 3] += est.to_array()[c] as f64 / (3 * n) as f64;
                }
            }
        }
    }
    for (k, &nm) in SET.iter().enumerate() {
        let fixed = make(None, d.eval(nm));
        for _ in 0..n {
            let (u1, u2) = (rng.next_f32(), rng.next_vec2());
            if let Some(bs) = fixed.sample(TexPoint::ZERO, wi, u1, u2, TransportMode::Importance) {
                plain[k] += bs.weight.r as f64 / n as f64;
            }
        }
    }
    (mis, plain)
}

/// Smooth glass and a thin sheet lose nothing at any wavelength: reflection and transmission
/// add to one per wavelength, from outside, from inside and past the critical angle of some
/// wavelengths only. 100 000 samples per rotation, 0.5 %.
#[test]
fn dispersive_glass_conserves_each_wavelengths_energy() {
    for make in [smooth as fn(Option<Spectrum>, f32) -> Bsdf, thin] {
        for wi in [
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(0.6, 0.0, 0.8),
            Vec3::new(0.0, 0.8, -0.6),
            Vec3::new(0.6525, 0.0, -0.7578),
        ] {
            let (mis, plain) = albedos(make, wi.normalize(), 100_000);
            for k in 0..3 {
                assert!(
                    (mis[k] - 1.0).abs() < 5e-3,
                    "{:?} wi {wi:?} {} nm: {}",
                    make(None, 1.5).lobes(),
                    SET[k],
                    mis[k]
                );
                assert!((plain[k] - 1.0).abs() < 5e-3);
            }
        }
    }
}

/// At a rough dispersive interface every wavelength keeps its own albedo, the one a
/// non-dispersive interface of its index has: the three wavelengths stay on the hero's path,
/// weighted by the balance heuristic over which was the hero. 200 000 samples per rotation,
/// 1 % (the albedos differ by several per cent between the wavelengths at grazing angles).
#[test]
fn rough_dispersive_glass_keeps_each_wavelengths_albedo() {
    for wi in
        [Vec3::new(0.0, 0.0, 1.0), Vec3::new(0.8, 0.0, 0.6), Vec3::new(0.3, 0.0, -0.954), Vec3::new(0.75, 0.0, -0.66)]
    {
        let (mis, plain) = albedos(rough, wi.normalize(), 200_000);
        for k in 0..3 {
            assert!(
                (mis[k] / plain[k] - 1.0).abs() < 0.01,
                "wi {wi:?} {} nm: MIS {} vs its own index {}",
                SET[k],
                mis[k],
                plain[k]
            );
        }
    }
}

/// The rough interface's densities per wavelength are its densities at each wavelength's index.
#[test]
fn rough_dispersive_densities_are_each_wavelengths() {
    let d = dispersion();
    let b = rough(Some(d.clone()), 1.5);
    let uv = TexPoint { wavelengths: Wavelengths::new(SET), ..TexPoint::ZERO };
    let (wi, wo) = (Vec3::new(0.3, 0.1, 0.95).normalize(), Vec3::new(-0.2, 0.3, -0.93).normalize());
    let pdfs = b.pdfs(uv, wi, wo).unwrap();
    for (k, &nm) in SET.iter().enumerate() {
        let own = rough(None, d.eval(nm)).pdf(TexPoint::ZERO, wi, wo);
        assert!((pdfs.to_array()[k] / own - 1.0).abs() < 1e-5, "{nm}: {} vs {own}", pdfs.to_array()[k]);
        let f = rough(None, d.eval(nm)).eval(TexPoint::ZERO, wi, wo, TransportMode::Radiance);
        let fk = b.eval(uv, wi, wo, TransportMode::Radiance).to_array()[k];
        assert!((fk / f.r - 1.0).abs() < 1e-5, "{nm}: eval {fk} vs {}", f.r);
    }
    assert!((pdfs.r - b.pdf(uv, wi, wo)).abs() < 1e-9, "the hero's density is pdf()'s");
    // outside spectral transport nothing differs by wavelength
    assert!(b.pdfs(TexPoint::ZERO, wi, wo).is_none() && !smooth(None, 1.5).is_dispersive());
}

/// The two sides of MIS at a rough dispersive vertex see the same density for a direction:
/// what the path tracer weighs emitters found by BSDF sampling with (the hero's density times
/// the change in the wavelengths' mean path density) and what light sampling weighs its
/// samples against (the wavelengths' mixture of their own densities), for a path whose
/// wavelengths already have different densities.
#[test]
fn both_sides_of_mis_see_one_density_at_a_rough_dispersive_vertex() {
    let b = rough(Some(dispersion()), 1.5);
    let uv = TexPoint { wavelengths: Wavelengths::new(SET), ..TexPoint::ZERO };
    let before = Rgb::new(1.0, 0.6, 1.7);
    let mut rng = Pcg32::new(3, 8);
    let mut checked = 0;
    for _ in 0..2000 {
        let wi = Vec3::new(rng.next_f32() - 0.5, rng.next_f32() - 0.5, rng.next_f32() * 2.0 - 1.0).normalize();
        let Some(bs) = b.sample(uv, wi, rng.next_f32(), rng.next_vec2(), TransportMode::Radiance) else { continue };
        let after = before * b.wavelength_pdfs(uv, wi, &bs).unwrap();
        let bsdf_side = bs.pdf * after.mean() / before.mean();
        let light_side = (b.pdfs(uv, wi, bs.wo).unwrap() * before).mean() / before.mean();
        assert!((bsdf_side / light_side - 1.0).abs() < 1e-4, "{bsdf_side} vs {light_side}");
        checked += 1;
    }
    assert!(checked > 1000);
}
