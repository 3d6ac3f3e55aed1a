use std::sync::Arc;

use super::*;
use crate::math::{Mat4, Transform};
use crate::medium::{GridVolume, PhaseFunction, VolumeGrid};
use crate::sampler::Pcg32;

const RGB: Wavelengths = Wavelengths::RGB;

/// A 5×4×6 grid of three channels of random values in [0, 3) (a few voxels zero), stretched,
/// rotated and moved off the origin, filling its own box.
fn random_grid(seed: u64) -> Medium {
    let mut rng = Pcg32::new(seed, 3);
    let res = [5, 4, 6];
    let data =
        (0..res.iter().product::<usize>() * 3).map(|i| if i % 11 == 0 { 0.0 } else { 3.0 * rng.next_f32() }).collect();
    let grid = VolumeGrid::from_values(res, 3, data);
    let m = Mat4::from_translation(glam::Vec3::new(-1.0, 0.5, -2.0))
        * Mat4::from_rotation_y(0.6)
        * Mat4::from_rotation_x(-0.3)
        * Mat4::from_scale(glam::Vec3::new(2.0, 1.5, 3.0));
    let gv = GridVolume::new(Arc::new(grid), &Transform::new(m).unwrap(), false).unwrap();
    let extent = Some(gv.to_local);
    Medium::heterogeneous(Volume::Grid(gv), Volume::Constant(Rgb::splat(0.8)), 0.7, PhaseFunction::Isotropic, extent)
}

/// `∫ σ_t` over `[0, t]` by the midpoint rule on `n` steps of the medium's own point lookups,
/// over the part of the ray inside the medium's box (where the extinction is continuous, so
/// the rule's error is second order).
/// At the wavelengths `wl` ([`RGB`]: the colours).
fn quadrature(m: &Medium, o: Vec3, d: Vec3, t: f32, n: usize, wl: Wavelengths) -> [f64; 3] {
    let Medium::Heterogeneous(h) = m else { unreachable!() };
    let mut sum = [0f64; 3];
    let Some((ta, tb)) = h.majorants.box_span(o, d, t) else { return sum };
    let step = (tb - ta) as f64 / n as f64;
    for i in 0..n {
        let p = o + d * (ta as f64 + (i as f64 + 0.5) * step) as f32;
        let s = m.properties(p, wl).sigma_t().to_array();
        for c in 0..3 {
            sum[c] += s[c] as f64 * step;
        }
    }
    sum
}

/// A ray from around the grid's box through it, unit direction.
fn random_ray(rng: &mut Pcg32) -> (Vec3, Vec3) {
    let mut v = |s: f32, c: Vec3| c + Vec3::new(rng.next_f32() - 0.5, rng.next_f32() - 0.5, rng.next_f32() - 0.5) * s;
    let centre = Vec3::new(-1.0, 0.5, -2.0);
    let (from, to) = (v(8.0, centre), v(2.0, centre));
    (from, (to - from).normalize())
}

/// The optical depth through a grid medium agrees with fine quadrature of the extinction the
/// medium reports point by point, for rays entering, leaving, crossing and missing its box
/// (so across cell faces, in the clamped half-voxels at its edges and outside it), to 10⁻⁵.
#[test]
fn grid_optical_depth_is_the_integral_of_the_extinction() {
    let m = random_grid(1);
    let mut rng = Pcg32::new(7, 1);
    let mut crossed = 0;
    for _ in 0..300 {
        let (o, d) = random_ray(&mut rng);
        let t_end = 10.0 * rng.next_f32();
        let tau = m.optical_depth(o, d, t_end, RGB).to_array();
        let want = quadrature(&m, o, d, t_end, 20_000, RGB);
        for c in 0..3 {
            let err = (tau[c] as f64 - want[c]).abs();
            assert!(
                err <= 1e-5 * want[c].max(1.0),
                "channel {c}: {} against {} (ray {o} {d} to {t_end})",
                tau[c],
                want[c]
            );
        }
        crossed += (want[0] > 0.0) as usize;
    }
    assert!(crossed > 60, "enough rays cross the medium ({crossed})");
}

/// A distance search stops where the optical depth of its channel reaches the target, and
/// reports the depth of every channel there; a target beyond the span passes it with the
/// span's depth.
#[test]
fn depth_search_stops_at_the_target_depth() {
    let m = random_grid(2);
    let mut rng = Pcg32::new(9, 2);
    let (mut reached, mut passed) = (0, 0);
    for i in 0..400 {
        let (o, d) = random_ray(&mut rng);
        let t_end = 12.0;
        let ch = i % 3;
        let target = -(1.0 - rng.next_f32()).ln() * 2.0;
        let whole = m.optical_depth(o, d, t_end, RGB);
        match m.search_depth(o, d, t_end, RGB, ch, target) {
            DepthSearch::Reached { t, tau } => {
                reached += 1;
                assert!(t > 0.0 && t <= t_end);
                let at = m.optical_depth(o, d, t, RGB);
                let close = |a: f32, b: f32| (a - b).abs() <= 1e-4 * b.max(1.0);
                assert!(close(tau.to_array()[ch], target), "{tau:?} vs target {target} in channel {ch}");
                for c in 0..3 {
                    assert!(close(tau.to_array()[c], at.to_array()[c]), "{tau:?} vs {at:?}");
                }
            }
            DepthSearch::Passed { tau } => {
                passed += 1;
                assert!(whole.to_array()[ch] < target * (1.0 + 1e-5));
                assert_eq!(tau, whole);
            }
        }
    }
    assert!(reached > 50 && passed > 50, "{reached} reached, {passed} passed");
}

/// Homogeneous media: the depth is `σ_t t`, and the search's distance is the target over `σ_t`.
#[test]
fn homogeneous_depth_is_linear() {
    let sigma = Rgb::new(0.5, 1.0, 2.0);
    let m = Medium::homogeneous(sigma, Rgb::splat(0.5), PhaseFunction::Isotropic);
    let (o, d) = (Vec3::new(1.0, 2.0, 3.0), Vec3::Y);
    assert_eq!(m.optical_depth(o, d, 4.0, RGB), sigma * 4.0);
    match m.search_depth(o, d, 4.0, RGB, 2, 3.0) {
        DepthSearch::Reached { t, tau } => {
            assert!((t - 1.5).abs() < 1e-6);
            assert!((tau.g - 1.5).abs() < 1e-5);
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(m.search_depth(o, d, 4.0, RGB, 0, 3.0), DepthSearch::Passed { tau: sigma * 4.0 });
}

/// In spectral transport a three-channel grid's voxels are spectra whose shapes and scales are
/// interpolated apart (a product of two trilinear interpolations): its optical depth at the
/// path's wavelengths agrees with quadrature of the extinction the medium reports there.
#[test]
fn spectral_grid_optical_depth_is_the_integral_of_the_extinction() {
    use crate::medium::{MediumSpectra, SpectralVolume};
    use crate::spectral::colour::SpectrumKind;
    use crate::spectral::wavelengths::SampledWavelengths;
    let Medium::Heterogeneous(h) = random_grid(3) else { unreachable!() };
    let Volume::Grid(g) = &h.sigma_t else { unreachable!() };
    let spectra = MediumSpectra {
        sigma_t: SpectralVolume::per_voxel(&g.grid, SpectrumKind::Unbounded),
        albedo: SpectralVolume::Uniform(crate::spectral::spectrum::Spectrum::Constant(0.8)),
    };
    let m = Medium::Heterogeneous(h).with_spectra(Some(spectra));
    let mut rng = Pcg32::new(11, 4);
    let mut crossed = 0;
    for i in 0..200 {
        let wl = SampledWavelengths::sample(rng.next_f32()).wavelengths();
        let (o, d) = random_ray(&mut rng);
        let t_end = 10.0 * rng.next_f32();
        let tau = m.optical_depth(o, d, t_end, wl).to_array();
        let want = quadrature(&m, o, d, t_end, 20_000, wl);
        for c in 0..3 {
            let err = (tau[c] as f64 - want[c]).abs();
            assert!(err <= 1e-5 * want[c].max(1.0), "ray {i} channel {c}: {} against {}", tau[c], want[c]);
        }
        crossed += (want[0] > 0.0) as usize;
    }
    assert!(crossed > 40, "enough rays cross the medium ({crossed})");
}
