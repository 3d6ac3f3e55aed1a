//! Chi-square goodness-of-fit tests for samplers on the sphere and on the unit square.
//!
//! Cost: `sample_count` sampler calls plus `bins × sub²` density evaluations.

use crate::math::{PI, Vec2, Vec3};
use crate::sampler::Pcg32;

/// The outcome of a chi-square test.
#[derive(Clone, Debug)]
pub struct Chi2Result {
    /// Pearson's statistic over the pooled bins.
    pub chi2: f64,
    /// Degrees of freedom (pooled bins − 1).
    pub dof: usize,
    /// Probability of a statistic at least this large if the sampler matches its density.
    pub p_value: f64,
    /// Why the test failed outright (a sample where the density is zero, a density that does
    /// not integrate to the sample mass), if it did.
    pub failure: Option<String>,
}

impl Chi2Result {
    /// Significance level below which the hypothesis "the sampler follows its density" is
    /// rejected. Small, so that the many tests in the suite rarely fail by chance.
    pub const SIGNIFICANCE: f64 = 1e-4;

    /// True when the test passes.
    pub fn ok(&self) -> bool {
        self.failure.is_none() && self.p_value >= Self::SIGNIFICANCE
    }

    /// Panics with the statistics when the test fails.
    #[track_caller]
    pub fn assert_ok(&self) {
        if let Some(f) = &self.failure {
            panic!("chi-square test failed: {f}");
        }
        assert!(
            self.p_value >= Self::SIGNIFICANCE,
            "chi-square test rejected the sampler: chi2 = {:.2}, dof = {}, p = {:.3e}",
            self.chi2,
            self.dof,
            self.p_value
        );
    }
}

/// A chi-square test of a direction sampler against its solid-angle density, with bins of equal
/// area in `(cos θ, φ)`.
pub struct SphereChi2<S, P> {
    sample: S,
    pdf: P,
    /// Bins along `cos θ`.
    pub theta_res: usize,
    /// Bins along `φ`.
    pub phi_res: usize,
    /// Number of samples drawn.
    pub sample_count: usize,
    /// Midpoint grid per cell side of the adaptive integration of the density.
    pub integration_res: usize,
    /// Seed of the uniform points fed to the sampler.
    pub seed: u64,
}

impl<S, P> SphereChi2<S, P>
where
    S: FnMut(Vec2) -> Option<Vec3>,
    P: Fn(Vec3) -> f32,
{
    /// A test with 10×20 bins and 10⁶ samples.
    pub fn new(sample: S, pdf: P) -> Self {
        SphereChi2 { sample, pdf, theta_res: 10, phi_res: 20, sample_count: 1_000_000, integration_res: 8, seed: 1 }
    }

    /// Runs the test.
    pub fn run(mut self) -> Chi2Result {
        let (nt, np) = (self.theta_res, self.phi_res);
        let mut observed = vec![0.0f64; nt * np];
        let mut rng = Pcg32::new(self.seed, 0xda3e39cb94b95bdb);
        let bin_of = |v: Vec3| -> Option<usize> {
            let v = v.normalize_or_zero();
            if v == Vec3::ZERO || !v.is_finite() {
                return None;
            }
            let t = (((v.z + 1.0) * 0.5 * nt as f32) as usize).min(nt - 1);
            let mut phi = v.y.atan2(v.x);
            if phi < 0.0 {
                phi += 2.0 * PI;
            }
            let p = ((phi / (2.0 * PI) * np as f32) as usize).min(np - 1);
            Some(t * np + p)
        };
        for _ in 0..self.sample_count {
            let u = rng.next_vec2();
            if let Some(v) = (self.sample)(u) {
                match bin_of(v) {
                    Some(b) => observed[b] += 1.0,
                    None => {
                        return Chi2Result {
                            chi2: f64::INFINITY,
                            dof: 0,
                            p_value: 0.0,
                            failure: Some(format!("sampler returned a non-finite or zero direction {v:?}")),
                        };
                    }
                }
            }
        }
        let mut expected = vec![0.0f64; nt * np];
        for t in 0..nt {
            let z0 = -1.0 + 2.0 * t as f64 / nt as f64;
            let z1 = -1.0 + 2.0 * (t + 1) as f64 / nt as f64;
            let (theta_a, theta_b) = (z1.clamp(-1.0, 1.0).acos(), z0.clamp(-1.0, 1.0).acos());
            for p in 0..np {
                let phi_a = 2.0 * std::f64::consts::PI * p as f64 / np as f64;
                let phi_b = 2.0 * std::f64::consts::PI * (p + 1) as f64 / np as f64;
                let cell = Cell { theta: (theta_a, theta_b), phi: (phi_a, phi_b) };
                let mass = integrate_adaptive(&self.pdf, cell, self.integration_res, 8);
                expected[t * np + p] = mass * self.sample_count as f64;
            }
        }
        pearson(&observed, &expected, self.sample_count)
    }
}

/// A chi-square test of a sampler on `[0,1]²` with `res × res` bins; `expected_fraction(x0, y0,
/// x1, y1)` gives the probability mass of a cell.
pub fn chi2_test_2d(
    res: usize,
    sample_count: usize,
    mut sample: impl FnMut(Vec2) -> Option<[f32; 2]>,
    expected_fraction: impl Fn(f64, f64, f64, f64) -> f64,
) -> Chi2Result {
    let mut observed = vec![0.0f64; res * res];
    let mut rng = Pcg32::new(2, 0x9e3779b97f4a7c15);
    for _ in 0..sample_count {
        if let Some([x, y]) = sample(rng.next_vec2()) {
            if !(0.0..=1.0).contains(&x) || !(0.0..=1.0).contains(&y) {
                return Chi2Result {
                    chi2: f64::INFINITY,
                    dof: 0,
                    p_value: 0.0,
                    failure: Some(format!("sample ({x}, {y}) outside the unit square")),
                };
            }
            let i = ((x * res as f32) as usize).min(res - 1);
            let j = ((y * res as f32) as usize).min(res - 1);
            observed[j * res + i] += 1.0;
        }
    }
    let mut expected = vec![0.0; res * res];
    for j in 0..res {
        for i in 0..res {
            let (x0, x1) = (i as f64 / res as f64, (i + 1) as f64 / res as f64);
            let (y0, y1) = (j as f64 / res as f64, (j + 1) as f64 / res as f64);
            expected[j * res + i] = expected_fraction(x0, y0, x1, y1) * sample_count as f64;
        }
    }
    pearson(&observed, &expected, sample_count)
}

#[derive(Clone, Copy)]
struct Cell {
    theta: (f64, f64),
    phi: (f64, f64),
}

/// Midpoint rule on an `n × n` grid over a cell in (θ, φ), with the sin θ Jacobian.
fn integrate_midpoint(pdf: &impl Fn(Vec3) -> f32, c: Cell, n: usize) -> f64 {
    let dt = (c.theta.1 - c.theta.0) / n as f64;
    let dp = (c.phi.1 - c.phi.0) / n as f64;
    let mut sum = 0.0;
    for i in 0..n {
        let theta = c.theta.0 + (i as f64 + 0.5) * dt;
        let (st, ct) = theta.sin_cos();
        for j in 0..n {
            let phi = c.phi.0 + (j as f64 + 0.5) * dp;
            let v = Vec3::new((st * phi.cos()) as f32, (st * phi.sin()) as f32, ct as f32);
            sum += pdf(v) as f64 * st;
        }
    }
    sum * dt * dp
}

/// Integrates the density over a cell, subdividing where a refined estimate disagrees with the
/// coarse one: discontinuities (cone rims, horizons) and narrow peaks get resolved.
fn integrate_adaptive(pdf: &impl Fn(Vec3) -> f32, c: Cell, n: usize, depth: u32) -> f64 {
    let quarters = |c: Cell| {
        let tm = 0.5 * (c.theta.0 + c.theta.1);
        let pm = 0.5 * (c.phi.0 + c.phi.1);
        [
            Cell { theta: (c.theta.0, tm), phi: (c.phi.0, pm) },
            Cell { theta: (tm, c.theta.1), phi: (c.phi.0, pm) },
            Cell { theta: (c.theta.0, tm), phi: (pm, c.phi.1) },
            Cell { theta: (tm, c.theta.1), phi: (pm, c.phi.1) },
        ]
    };
    // two grids that do not nest, so that a step between samples cannot fool both alike
    let coarse = integrate_midpoint(pdf, c, n);
    let fine = integrate_midpoint(pdf, c, n + 1);
    if depth == 0 || (fine - coarse).abs() <= 1e-7 + 1e-4 * fine.abs() {
        return fine;
    }
    quarters(c).iter().map(|&q| integrate_adaptive(pdf, q, n, depth - 1)).sum()
}

/// Pearson's test with bins of expected count below 5 pooled into one.
fn pearson(observed: &[f64], expected: &[f64], sample_count: usize) -> Chi2Result {
    let total_expected: f64 = expected.iter().sum();
    let total_observed: f64 = observed.iter().sum();
    // The density must integrate to the fraction of successful samples (within noise and
    // integration error); a mismatch means pdf() and sample() disagree on normalisation.
    let tol = 5.0 * (sample_count as f64).sqrt() + 1e-3 * sample_count as f64;
    if (total_expected - total_observed).abs() > tol {
        return Chi2Result {
            chi2: f64::INFINITY,
            dof: 0,
            p_value: 0.0,
            failure: Some(format!(
                "density integrates to {:.5} of the samples but {:.5} were drawn",
                total_expected / sample_count as f64,
                total_observed / sample_count as f64
            )),
        };
    }
    let mut order: Vec<usize> = (0..observed.len()).collect();
    order.sort_by(|&a, &b| expected[a].total_cmp(&expected[b]));
    let (mut pooled_obs, mut pooled_exp) = (0.0, 0.0);
    let mut chi2 = 0.0;
    let mut bins = 0usize;
    for &i in &order {
        if expected[i] == 0.0 && observed[i] > 0.0 {
            // a few may come from slivers of the support that the bin integration missed
            if observed[i] > 1e-4 * sample_count as f64 + 5.0 {
                return Chi2Result {
                    chi2: f64::INFINITY,
                    dof: 0,
                    p_value: 0.0,
                    failure: Some(format!("{} samples fell in bin {i}, where the density is zero", observed[i])),
                };
            }
        }
        if expected[i] < 5.0 {
            pooled_obs += observed[i];
            pooled_exp += expected[i];
            continue;
        }
        if pooled_exp > 0.0 && pooled_exp < 5.0 {
            // fold the still-small pool into this bin
            let e = expected[i] + pooled_exp;
            let o = observed[i] + pooled_obs;
            chi2 += (o - e) * (o - e) / e;
            pooled_exp = 0.0;
            pooled_obs = 0.0;
        } else {
            chi2 += (observed[i] - expected[i]).powi(2) / expected[i];
        }
        bins += 1;
    }
    if pooled_exp >= 5.0 {
        chi2 += (pooled_obs - pooled_exp).powi(2) / pooled_exp;
        bins += 1;
    }
    let dof = bins.saturating_sub(1).max(1);
    let p_value = chi2_survival(chi2, dof);
    Chi2Result { chi2, dof, p_value, failure: None }
}

/// `P(X ≥ x)` for a chi-square variable with `dof` degrees of freedom.
pub fn chi2_survival(x: f64, dof: usize) -> f64 {
    if !x.is_finite() {
        return 0.0;
    }
    regularized_gamma_q(dof as f64 / 2.0, x / 2.0)
}

/// ln Γ(x) for x > 0 by the Lanczos approximation (g = 7, n = 9).
fn ln_gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + 7.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Regularised upper incomplete gamma function Q(a, x): series below `a + 1`, Lentz's continued
/// fraction above.
fn regularized_gamma_q(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    let gln = ln_gamma(a);
    if x < a + 1.0 {
        let mut sum = 1.0 / a;
        let mut term = sum;
        let mut ap = a;
        for _ in 0..10_000 {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * 1e-15 {
                break;
            }
        }
        1.0 - sum * (-x + a * x.ln() - gln).exp()
    } else {
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < 1e-15 {
                break;
            }
        }
        (-x + a * x.ln() - gln).exp() * h
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn survival_matches_known_values() {
        // chi-square quantiles: P(X >= 3.841) = 0.05 at 1 dof; P(X >= 18.307) = 0.05 at 10 dof
        assert!((chi2_survival(3.841, 1) - 0.05).abs() < 1e-3);
        assert!((chi2_survival(18.307, 10) - 0.05).abs() < 1e-3);
        assert!((chi2_survival(124.342, 100) - 0.05).abs() < 1e-3);
        assert!((ln_gamma(5.0) - 24.0f64.ln()).abs() < 1e-10);
    }

    #[test]
    fn detects_a_wrong_density() {
        // uniform sphere samples tested against a cosine-like density must fail
        let r = SphereChi2::new(
            |u| Some(crate::math::warp::square_to_uniform_sphere(u)),
            |v| (1.0 + 0.3 * v.z) / (4.0 * PI),
        )
        .run();
        assert!(!r.ok(), "{r:?}");
    }
}
