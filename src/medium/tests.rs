use std::sync::Arc;

use super::tracking::{ShadowWeights, ratio_tracking, sample_t_maj};
use super::*;
use crate::math::{Ray, Rgb, Transform, Vec3};
use crate::sampler::{Sampler, SamplerKind};
use crate::spectral::wavelengths::Wavelengths;
use crate::stats::chi2::chi2_survival;

/// RGB transport: the media's colours.
const RGB: Wavelengths = Wavelengths::RGB;

/// A medium whose extinction along x rises from `v0` (x ≤ ¼) to `v1` (x ≥ ¾) linearly, the
/// same in y and z: a 2×1×1 grid, as trilinear interpolation between voxel centres gives it.
fn ramp(v0: f32, v1: f32, scale: f32, albedo: f32) -> Medium {
    let grid = VolumeGrid::from_values([2, 1, 1], 1, vec![v0, v1]);
    let gv = GridVolume::new(Arc::new(grid), &Transform::IDENTITY, false).unwrap();
    {
        let extent = Some(gv.to_local);
        Medium::heterogeneous(
            Volume::Grid(gv),
            Volume::Constant(Rgb::splat(albedo)),
            scale,
            PhaseFunction::Isotropic,
            extent,
        )
    }
}

/// Optical depth of [`ramp`] along x from 0 to `t` (t ≤ 1).
fn ramp_depth(v0: f32, v1: f32, scale: f32, t: f32) -> f64 {
    let (v0, v1, t) = (v0 as f64, v1 as f64, t as f64);
    let sigma = |x: f64| {
        if x <= 0.25 {
            v0
        } else if x >= 0.75 {
            v1
        } else {
            v0 + (v1 - v0) * (x - 0.25) / 0.5
        }
    };
    // Simpson on a fine grid is exact for the piecewise-linear integrand up to rounding
    let n = 2000;
    let h = t / n as f64;
    (0..n)
        .map(|i| (sigma(i as f64 * h) + 4.0 * sigma((i as f64 + 0.5) * h) + sigma((i + 1) as f64 * h)) * h / 6.0)
        .sum::<f64>()
        * scale as f64
}

fn x_ray() -> Ray {
    Ray::new(Vec3::new(0.0, 0.5, 0.5), Vec3::X)
}

/// Mean and standard error of `n` draws of `f`.
fn mean_se(n: usize, mut f: impl FnMut(usize) -> f64) -> (f64, f64) {
    let (mut s, mut s2) = (0.0, 0.0);
    for i in 0..n {
        let v = f(i);
        s += v;
        s2 += v * v;
    }
    let m = s / n as f64;
    (m, ((s2 / n as f64 - m * m).max(0.0) / n as f64).sqrt())
}

#[test]
fn ratio_tracking_gives_exp_minus_sigma_d_in_a_coloured_slab() {
    let sigma = Rgb::new(0.5, 2.0, 4.0);
    let m = Medium::homogeneous(sigma, Rgb::splat(0.5), PhaseFunction::Isotropic);
    let d = 0.8;
    let mut sampler = Sampler::new(SamplerKind::Independent, 7);
    for hero in 0..3 {
        for c in 0..3 {
            let (mean, se) = mean_se(200_000, |i| {
                sampler.start(i as u64, hero as u32);
                let mut w = ShadowWeights::new(Rgb::WHITE, Rgb::WHITE);
                ratio_tracking(&m, &x_ray(), d, RGB, &mut sampler, hero, &mut w);
                w.t_ray[c] as f64
            });
            let want = (-(sigma[c] as f64) * d as f64).exp();
            assert!((mean - want).abs() < 4.0 * se + 1e-4, "hero {hero} channel {c}: {mean} ± {se}, want {want}");
        }
    }
}

/// With the hero channel drawn at random, `T / avg(r_l)` (spectral MIS over the channels'
/// sampling densities) is unbiased too, and far less noisy than one channel's estimate in the
/// channels it was not drawn for.
#[test]
fn spectral_mis_transmittance_is_unbiased() {
    let sigma = Rgb::new(0.2, 1.0, 5.0);
    let m = Medium::homogeneous(sigma, Rgb::splat(0.5), PhaseFunction::Isotropic);
    let d = 0.7;
    let mut sampler = Sampler::new(SamplerKind::Independent, 3);
    for c in 0..3 {
        let (mean, se) = mean_se(300_000, |i| {
            sampler.start(i as u64, 0);
            let hero = crate::spectral::wavelengths::hero_channel(sampler.next_1d());
            let mut w = ShadowWeights::new(Rgb::WHITE, Rgb::WHITE);
            ratio_tracking(&m, &x_ray(), d, RGB, &mut sampler, hero, &mut w);
            if w.t_ray.is_black() { 0.0 } else { (w.t_ray[c] / w.r_l.mean()) as f64 }
        });
        let want = (-(sigma[c] as f64) * d as f64).exp();
        assert!((mean - want).abs() < 4.0 * se + 1e-4, "channel {c}: {mean} ± {se}, want {want}");
    }
}

#[test]
fn ratio_and_delta_tracking_are_unbiased_in_a_heterogeneous_slab() {
    let (v0, v1, scale) = (0.5, 3.0, 2.0);
    let m = ramp(v0, v1, scale, 0.6);
    let mut sampler = Sampler::new(SamplerKind::Independent, 11);
    for d in [0.2f32, 0.5, 1.0] {
        let want = (-ramp_depth(v0, v1, scale, d)).exp();
        let (ratio, se_r) = mean_se(100_000, |i| {
            sampler.start(i as u64, 1);
            let mut w = ShadowWeights::new(Rgb::WHITE, Rgb::WHITE);
            ratio_tracking(&m, &x_ray(), d, RGB, &mut sampler, 0, &mut w);
            w.t_ray.r as f64
        });
        assert!((ratio - want).abs() < 4.0 * se_r + 1e-4, "ratio tracking to {d}: {ratio} ± {se_r}, want {want}");
        // delta tracking: the chance of crossing without a real collision
        let (pass, se_d) = mean_se(100_000, |i| {
            sampler.start(i as u64, 2);
            let u = sampler.next_1d();
            let mut real = false;
            sample_t_maj(&m, &x_ray(), d, RGB, u, &mut sampler, 0, |c, s| {
                real = s.next_1d() < c.props.sigma_t().r / c.sigma_maj.r;
                !real
            });
            if real { 0.0 } else { 1.0 }
        });
        assert!((pass - want).abs() < 4.0 * se_d + 1e-4, "delta tracking to {d}: {pass} ± {se_d}, want {want}");
    }
}

/// The distance to the first real collision has density `σ_t(t) e^{−τ(t)}`: a chi-square test
/// over 20 bins of [0, 1] and the bin "no collision before 1".
#[test]
fn free_flight_distances_pass_chi2() {
    let (v0, v1, scale) = (0.3, 2.5, 1.5);
    let m = ramp(v0, v1, scale, 0.5);
    let bins = 20;
    let n = 200_000;
    let mut observed = vec![0.0f64; bins + 1];
    let mut sampler = Sampler::new(SamplerKind::Independent, 5);
    for i in 0..n {
        sampler.start(i as u64, 0);
        let u = sampler.next_1d();
        let mut at = None;
        sample_t_maj(&m, &x_ray(), 1.0, RGB, u, &mut sampler, 0, |c, s| {
            if s.next_1d() < c.props.sigma_t().r / c.sigma_maj.r {
                at = Some(c.t);
                return false;
            }
            true
        });
        let b = match at {
            Some(t) => ((t * bins as f32) as usize).min(bins - 1),
            None => bins,
        };
        observed[b] += 1.0;
    }
    let cdf = |t: f32| 1.0 - (-ramp_depth(v0, v1, scale, t)).exp();
    let mut chi2 = 0.0;
    for (b, &obs) in observed.iter().enumerate() {
        let p =
            if b == bins { 1.0 - cdf(1.0) } else { cdf((b + 1) as f32 / bins as f32) - cdf(b as f32 / bins as f32) };
        let e = p * n as f64;
        chi2 += (obs - e) * (obs - e) / e;
    }
    let p_value = chi2_survival(chi2, bins);
    assert!(p_value > 1e-4, "chi2 {chi2:.1} over {bins} dof, p = {p_value:.2e}");
}

/// The majorant walk covers the part of the span inside the grid's box without gaps, in
/// order, and bounds the extinction everywhere along it, for rays that start inside, outside
/// and beyond the grid; outside the box the medium is empty.
#[test]
fn majorant_segments_cover_the_ray_and_bound_the_medium() {
    let res = [7usize, 5, 9];
    let mut rng = crate::sampler::Pcg32::new(1, 2);
    let data: Vec<f32> = (0..res[0] * res[1] * res[2] * 3).map(|_| rng.next_f32() * rng.next_f32() * 10.0).collect();
    let grid = VolumeGrid::from_values(res, 3, data);
    let to_world = Transform::new(crate::math::Mat4::from_scale_rotation_translation(
        Vec3::new(2.0, 1.0, 3.0),
        glam::Quat::from_rotation_y(0.4),
        Vec3::new(-1.0, 0.5, 0.0),
    ))
    .unwrap();
    let gv = GridVolume::new(Arc::new(grid), &to_world, false).unwrap();
    let to_local = gv.to_local;
    let extent = Some(to_local);
    let m = Medium::heterogeneous(
        Volume::Grid(gv),
        Volume::Constant(Rgb::splat(0.9)),
        1.3,
        PhaseFunction::Isotropic,
        extent,
    );
    for _ in 0..2000 {
        let o = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 8.0 - 4.0;
        let d = crate::math::warp::square_to_uniform_sphere(rng.next_vec2());
        let ray = Ray::new(o, d);
        let t_max = rng.next_f32() * 10.0;
        // the expected span: the ray clipped to the unit cube in the grid's space
        let (lo, ld) = (to_local.point(o), to_local.vector(d));
        let (mut ta, mut tb) = (0.0f32, t_max);
        for a in 0..3 {
            let (t0, t1) = ((0.0 - lo[a]) / ld[a], (1.0 - lo[a]) / ld[a]);
            ta = ta.max(t0.min(t1));
            tb = tb.min(t0.max(t1));
        }
        let mut t_prev = ta;
        let mut pieces = 0;
        m.for_each_segment(&ray, t_max, RGB, |t0, t1, sigma_maj| {
            assert!((t0 - t_prev).abs() <= 1e-4 * (1.0 + t_prev), "gap: {t_prev} → {t0}");
            assert!(t1 >= t0 - 1e-6);
            for k in 0..4 {
                let t = t0 + (t1 - t0) * (k as f32 + 0.5) / 4.0;
                let s = m.properties(ray.at(t), RGB).sigma_t();
                for c in 0..3 {
                    assert!(s[c] <= sigma_maj[c] * (1.0 + 1e-4) + 1e-5, "σ_t {s:?} above the majorant {sigma_maj:?}");
                }
            }
            t_prev = t1;
            pieces += 1;
            true
        });
        if ta < tb {
            assert!((t_prev - tb).abs() <= 1e-4 * (1.0 + tb), "the walk ended at {t_prev}, not {tb}");
        } else {
            assert_eq!(pieces, 0, "a ray missing the box has no segments");
        }
        for k in 0..8 {
            let t = t_max * (k as f32 + 0.5) / 8.0;
            if t < ta - 1e-3 || t > tb + 1e-3 {
                assert!(m.properties(ray.at(t), RGB).sigma_t().max_channel() == 0.0, "medium outside its box");
            }
        }
    }
}

#[test]
fn medium_interfaces_pick_the_side_the_ray_leaves_into() {
    let mi = MediumInterface { interior: Some(1), exterior: Some(0), is_transition: true };
    let n = Vec3::Y;
    assert_eq!(mi.target(Vec3::Y, n, None), Some(0));
    assert_eq!(mi.target(-Vec3::Y, n, None), Some(1));
    let plain = MediumInterface::default();
    assert_eq!(plain.target(-Vec3::Y, n, Some(3)), Some(3));
}

/// Weighted delta tracking is unbiased per channel in a coloured medium: the weight of
/// crossing averages `exp(−σ_t d)` and the weight of scattering `albedo · (1 − exp(−σ_t d))`.
#[test]
fn weighted_delta_tracking_is_unbiased_per_channel() {
    use super::tracking::{FreeFlight, weighted_delta_tracking};
    let sigma = Rgb::new(0.3, 1.2, 3.0);
    let albedo = Rgb::new(0.9, 0.5, 0.2);
    let m = Medium::homogeneous(sigma, albedo, PhaseFunction::Isotropic);
    let d = 0.9;
    let mut sampler = Sampler::new(SamplerKind::Independent, 21);
    let n = 400_000;
    let (mut pass, mut scat) = ([0.0f64; 3], [0.0f64; 3]);
    let (mut pass2, mut scat2) = ([0.0f64; 3], [0.0f64; 3]);
    for i in 0..n {
        sampler.start(i as u64, 0);
        match weighted_delta_tracking(&m, &x_ray(), d, RGB, &mut sampler) {
            FreeFlight::Passed { weight } => {
                for c in 0..3 {
                    pass[c] += weight[c] as f64;
                    pass2[c] += (weight[c] as f64).powi(2);
                }
            }
            FreeFlight::Scattered { t, weight, .. } => {
                assert!(t > 0.0 && t < d);
                for c in 0..3 {
                    scat[c] += weight[c] as f64;
                    scat2[c] += (weight[c] as f64).powi(2);
                }
            }
            FreeFlight::Absorbed => {}
        }
    }
    for c in 0..3 {
        let tr = (-(sigma[c] as f64) * d as f64).exp();
        let (mp, ms) = (pass[c] / n as f64, scat[c] / n as f64);
        let sep = ((pass2[c] / n as f64 - mp * mp) / n as f64).sqrt();
        let ses = ((scat2[c] / n as f64 - ms * ms) / n as f64).sqrt();
        assert!((mp - tr).abs() < 4.0 * sep + 1e-4, "channel {c}: crossing {mp} ± {sep}, want {tr}");
        let want = albedo[c] as f64 * (1.0 - tr);
        assert!((ms - want).abs() < 4.0 * ses + 1e-4, "channel {c}: scattering {ms} ± {ses}, want {want}");
    }
}
