//! Free-flight sampling and transmittance in one medium, in the null-scattering form (pbrt-v4's
//! `SampleT_maj`): tentative collisions at the hero channel's majorant rate.
//!
//! Cost: O(optical depth of the majorant) collisions per call, plus one piece per majorant
//! segment crossed.

use super::{Medium, MediumProperties};
use crate::math::{Ray, Rgb, Vec3};
use crate::sampler::Sampler;
use crate::spectral::wavelengths::Wavelengths;

/// A tentative collision, as [`sample_t_maj`] hands it to its caller.
#[derive(Clone, Copy, Debug)]
pub struct Collision {
    /// Ray parameter and point.
    pub t: f32,
    pub p: Vec3,
    pub props: MediumProperties,
    /// The majorant there.
    pub sigma_maj: Rgb,
    /// Majorant transmittance since the previous collision (or the start).
    pub t_maj: Rgb,
}

/// `exp(−σ·d)` per channel, 1 where σ is 0 (also for an infinite `d`).
#[inline]
pub fn exp_attenuation(sigma: Rgb, d: f32) -> Rgb {
    sigma.map(|s| if s > 0.0 { (-s * d).exp() } else { 1.0 })
}

/// Walks `ray` over `[0, t_max]` in `medium`, drawing tentative collisions with the majorant of
/// channel `hero`; calls `f` at each one, in order, until it returns false. Returns the
/// majorant transmittance from the last collision to `t_max` (white when `f` stopped the
/// walk). The first distance uses `u`, later ones draw from `sampler`, which `f` is handed
/// too. Coefficients and majorants are at the wavelengths `wl` in spectral transport.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn sample_t_maj(
    medium: &Medium,
    ray: &Ray,
    t_max: f32,
    wl: Wavelengths,
    u: f32,
    sampler: &mut Sampler,
    hero: usize,
    mut f: impl FnMut(&Collision, &mut Sampler) -> bool,
) -> Rgb {
    let mut u = u;
    let mut t_maj = Rgb::WHITE;
    let mut stopped = false;
    medium.for_each_segment(ray, t_max, wl, |t0, t1, sigma_maj| {
        let s = sigma_maj[hero];
        if !(s > 0.0) {
            t_maj *= exp_attenuation(sigma_maj, t1 - t0);
            return true;
        }
        let mut t = t0;
        loop {
            let step = -(1.0 - u).max(f32::MIN_POSITIVE).ln() / s;
            u = sampler.next_1d();
            if !(t + step < t1) {
                t_maj *= exp_attenuation(sigma_maj, t1 - t);
                return true;
            }
            t += step;
            t_maj *= exp_attenuation(sigma_maj, step);
            let p = ray.at(t);
            let c = Collision { t, p, props: medium.properties(p, wl), sigma_maj, t_maj };
            if !f(&c, sampler) {
                stopped = true;
                return false;
            }
            t_maj = Rgb::WHITE;
        }
    });
    if stopped { Rgb::WHITE } else { t_maj }
}

/// The running weights of a shadow ray under spectral MIS: the transmittance estimate and the
/// ratios of unidirectional (`r_u`) and light-sampling (`r_l`) path densities to the hero's.
#[derive(Clone, Copy, Debug)]
pub struct ShadowWeights {
    pub t_ray: Rgb,
    pub r_u: Rgb,
    pub r_l: Rgb,
}

impl ShadowWeights {
    /// Weights of a path whose densities so far are `r_u`, `r_l`, before any transmittance.
    pub fn new(r_u: Rgb, r_l: Rgb) -> ShadowWeights {
        ShadowWeights { t_ray: Rgb::WHITE, r_u, r_l }
    }
}

/// Ratio-tracking transmittance along one medium's span with spectral MIS (pbrt-v4's shadow
/// rays): multiplies `t_ray` by the estimate and `r_u`, `r_l` by the ratios of the path
/// densities of unidirectional and light sampling to the hero channel's. Russian roulette
/// ends estimates that have become small. Returns false when the transmittance is zero.
/// Coefficients are at the wavelengths `wl` in spectral transport.
#[inline]
pub fn ratio_tracking(
    medium: &Medium,
    ray: &Ray,
    t_max: f32,
    wl: Wavelengths,
    sampler: &mut Sampler,
    hero: usize,
    w: &mut ShadowWeights,
) -> bool {
    let ShadowWeights { t_ray, r_u, r_l } = w;
    let u = sampler.next_1d();
    let t_maj = sample_t_maj(medium, ray, t_max, wl, u, sampler, hero, |c, sampler| {
        let sigma_n = (c.sigma_maj - c.props.sigma_t()).max(0.0);
        let pdf = c.t_maj[hero] * c.sigma_maj[hero];
        if !(pdf > 0.0) {
            *t_ray = Rgb::BLACK;
            return false;
        }
        *t_ray *= c.t_maj * sigma_n / pdf;
        *r_l *= c.t_maj * c.sigma_maj / pdf;
        *r_u *= c.t_maj * sigma_n / pdf;
        let tr = *t_ray / (*r_l + *r_u).mean();
        if tr.max_channel() < 0.05 {
            let q = 0.75;
            if sampler.next_1d() < q {
                *t_ray = Rgb::BLACK;
            } else {
                *t_ray /= 1.0 - q;
            }
        }
        !t_ray.is_black()
    });
    if t_ray.is_black() {
        return false;
    }
    let h = t_maj[hero];
    if !(h > 0.0) {
        *t_ray = Rgb::BLACK;
        return false;
    }
    *t_ray *= t_maj / h;
    *r_l *= t_maj / h;
    *r_u *= t_maj / h;
    t_ray.is_finite() && !t_ray.is_black()
}

/// What a free flight found (see [`weighted_delta_tracking`]).
#[derive(Clone, Copy, Debug)]
pub enum FreeFlight {
    /// Absorbed: the path ends.
    Absorbed,
    /// A real scattering event at `t`, point `p`, with the flight's per-channel weight.
    Scattered { t: f32, p: Vec3, weight: Rgb },
    /// Reached `t_max` with this per-channel weight.
    Passed { weight: Rgb },
}

/// Delta tracking along `ray` over `[0, t_max]` for estimators without spectral MIS (photon
/// paths, photon-mapping camera paths): tentative collisions at the largest channel of the
/// majorant `σ̄`, each absorption, real scattering or null with the channel-averaged
/// probabilities `avg(σ_a)/σ̄`, `avg(σ_s)/σ̄`, `avg(σ̄ − σ_t)/σ̄`, and the weights that make every
/// channel unbiased: `σ_s/avg(σ_s)` at the scattering event, `(σ̄ − σ_t)/avg(σ̄ − σ_t)` at each
/// null collision. Grey media keep weight one. Coefficients are at the wavelengths `wl` in
/// spectral transport. Cost: O(optical depth of the majorant).
pub fn weighted_delta_tracking(
    medium: &Medium,
    ray: &Ray,
    t_max: f32,
    wl: Wavelengths,
    sampler: &mut Sampler,
) -> FreeFlight {
    let mut weight = Rgb::WHITE;
    let mut outcome = None;
    max_channel_collisions(medium, ray, t_max, wl, sampler, |t, p, s, sampler| {
        let props = medium.properties(p, wl);
        let (pa, ps) = (props.sigma_a.mean() / s, props.sigma_s.mean() / s);
        let u = sampler.next_1d();
        if u < pa {
            outcome = Some(FreeFlight::Absorbed);
            return false;
        }
        if u < pa + ps {
            weight *= props.sigma_s / props.sigma_s.mean();
            outcome = Some(FreeFlight::Scattered { t, p, weight });
            return false;
        }
        let sigma_n = (Rgb::splat(s) - props.sigma_t()).max(0.0);
        let n = sigma_n.mean();
        if !(n > 0.0) {
            outcome = Some(FreeFlight::Absorbed);
            return false;
        }
        weight *= sigma_n / n;
        true
    });
    outcome.unwrap_or(FreeFlight::Passed { weight })
}

/// Walks `ray` over `[0, t_max]` in `medium`, drawing tentative collisions at the largest
/// channel `s` of each segment's majorant (one number from `sampler` per distance), and calls
/// `f(t, p, s, sampler)` at each, in order, until it returns false; the majorants are at the
/// wavelengths `wl` in spectral transport. Cost: O(optical depth of the majorant).
#[inline]
pub fn max_channel_collisions(
    medium: &Medium,
    ray: &Ray,
    t_max: f32,
    wl: Wavelengths,
    sampler: &mut Sampler,
    mut f: impl FnMut(f32, Vec3, f32, &mut Sampler) -> bool,
) {
    medium.for_each_segment(ray, t_max, wl, |t0, t1, sigma_maj| {
        let s = sigma_maj.max_channel();
        if !(s > 0.0) {
            return true;
        }
        let mut t = t0;
        loop {
            t += -(1.0 - sampler.next_1d()).max(f32::MIN_POSITIVE).ln() / s;
            if !(t < t1) {
                return true;
            }
            if !f(t, ray.at(t), s, sampler) {
                return false;
            }
        }
    });
}
