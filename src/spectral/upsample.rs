//! RGB to smooth spectra (Jakob & Hanika, "A Low-Dimensional Function Space for Efficient
//! Spectral Upsampling", 2019): a reflectance in [0, 1]³ (linear sRGB) becomes the spectrum
//! `s(λ) = S(c₀λ² + c₁λ + c₂)`, `S(x) = ½ + x / (2√(1 + x²))`, whose colour under D65 is the
//! given one. `S` keeps every such spectrum within [0, 1] and smooth, as real reflectances are.
//!
//! **The table.** The three coefficients are found by Gauss–Newton on the CIELAB difference
//! between the target colour and the spectrum's, once per entry of a grid over the colours and
//! then interpolated. The grid has three parts, one per largest component `m` (as the paper
//! lays it out): `z` = the largest component, on [`RES`] nodes crowded towards 0 and 1
//! (`smoothstep(smoothstep(t))`), and the two others over `z`, uniform on `RES` nodes each.
//! Each row in `z` is solved outwards from a fifth of the way up, every solve starting from its
//! neighbour's coefficients, so that few Gauss–Newton steps are needed and the coefficients
//! vary smoothly along the row. The table is computed on first use ([`srgb_table`]), in
//! parallel, from the CIE data in `scene/cie_data.rs`: about a second of CPU time and
//! `3·RES³·12` bytes (1.2 MB); nothing generated is kept in the repository.
//!
//! Cost of a lookup: a binary search over `RES` nodes and a trilinear interpolation of three
//! coefficients; of evaluating a spectrum at a wavelength: one square root.

use std::sync::OnceLock;

use rayon::prelude::*;

use crate::scene::spectrum::{cie_d65, cie_xyz};

/// Nodes of the table along each of its three axes.
pub const RES: usize = 32;
/// The wavelength range of the spectra (nm), that of the CIE tables.
pub const LAMBDA_MIN: f32 = 360.0;
pub const LAMBDA_MAX: f32 = 830.0;
/// Wavelengths at which the table's optimisation integrates spectra.
const QUADRATURE: usize = 128;
/// Wavelengths at which a fit for one colour integrates them (every nanometre): sharp spectra
/// need it to agree with other integrations to 10⁻⁴.
const FINE_QUADRATURE: usize = 470;
/// Largest coefficient magnitude the table's solver lets through (in normalised wavelength),
/// which bounds how sharp a spectrum's edge can be, so that neighbouring entries interpolate.
const MAX_COEFFICIENT: f64 = 200.0;
/// The same bound for fits of single colours, which interpolate nothing: high enough for the
/// narrow spectra of very dark saturated colours.
const MAX_FINE_COEFFICIENT: f64 = 20_000.0;

/// The constant coefficient of black in the table (`S(−10⁴) ≈ 2.5·10⁻⁹`).
const BLACK_C2: f32 = -1e4;

/// `S(c₀λ² + c₁λ + c₂)` with `λ` in nm: a smooth spectrum with values in [0, 1].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SigmoidPolynomial {
    pub c: [f32; 3],
}

impl SigmoidPolynomial {
    /// The constant spectrum `v` (`v` in [0, 1]).
    pub fn constant(v: f32) -> SigmoidPolynomial {
        SigmoidPolynomial { c: [0.0, 0.0, inverse_sigmoid(v.clamp(0.0, 1.0))] }
    }

    /// The value at wavelength `lambda` (nm). Cost: one square root.
    #[inline]
    pub fn eval(&self, lambda: f32) -> f32 {
        let [a, b, c] = self.c;
        sigmoid((a * lambda + b) * lambda + c)
    }
}

/// `S(x) = ½ + x / (2√(1 + x²))`, with its limits at ±∞.
#[inline]
fn sigmoid(x: f32) -> f32 {
    if x.is_infinite() {
        return if x > 0.0 { 1.0 } else { 0.0 };
    }
    0.5 + x / (2.0 * (1.0 + x * x).sqrt())
}

/// `S⁻¹(v)`: ±∞ at 1 and 0.
fn inverse_sigmoid(v: f32) -> f32 {
    if v <= 0.0 {
        return f32::NEG_INFINITY;
    }
    if v >= 1.0 {
        return f32::INFINITY;
    }
    (v - 0.5) / (v * (1.0 - v)).sqrt()
}

/// The coefficient table for linear sRGB reflectances.
pub struct UpsampleTable {
    /// The `z` nodes, increasing from 0 to 1.
    z_nodes: [f32; RES],
    /// Coefficients (for `λ` in nm), indexed `[m][z][y][x]`.
    coefficients: Vec<[f32; 3]>,
    /// The optimisation at [`FINE_QUADRATURE`] wavelengths, for fits of single colours.
    fine: Fit,
}

/// The table for linear sRGB under D65, computed on first use. Cost: the first call solves
/// `3·RES³` small optimisations (about a second of CPU time, spread over the thread pool).
pub fn srgb_table() -> &'static UpsampleTable {
    static TABLE: OnceLock<UpsampleTable> = OnceLock::new();
    TABLE.get_or_init(UpsampleTable::compute)
}

impl UpsampleTable {
    fn compute() -> UpsampleTable {
        let fit = Fit::new(QUADRATURE, MAX_COEFFICIENT);
        let z_nodes: [f32; RES] = std::array::from_fn(|k| {
            let smoothstep = |t: f64| t * t * (3.0 - 2.0 * t);
            smoothstep(smoothstep(k as f64 / (RES - 1) as f64)) as f32
        });
        // one task per (m, y, x) row along z
        let rows: Vec<(usize, usize, usize)> =
            (0..3).flat_map(|m| (0..RES).flat_map(move |y| (0..RES).map(move |x| (m, y, x)))).collect();
        let solved: Vec<[[f32; 3]; RES]> = rows.par_iter().map(|&(m, y, x)| fit.row(m, y, x, &z_nodes)).collect();
        let mut coefficients = vec![[0.0f32; 3]; 3 * RES * RES * RES];
        for (&(m, y, x), row) in rows.iter().zip(&solved) {
            for (z, c) in row.iter().enumerate() {
                coefficients[index(m, z, y, x)] = *c;
            }
        }
        UpsampleTable { z_nodes, coefficients, fine: Fit::new(FINE_QUADRATURE, MAX_FINE_COEFFICIENT) }
    }

    /// The spectrum of the reflectance `rgb` fitted for it alone, and the CIELAB distance
    /// between its colour and `rgb` that remains: the table's spectrum refined by damped
    /// Gauss–Newton (to within 10⁻⁶ where a spectrum of this form reaches the colour, which the
    /// tests find for every colour they try, very dark saturated ones included; damped, so
    /// that near-white colours keep their smooth spectrum, not a notch of the same colour). For
    /// values converted once, such as a scene's constant reflectances, where the table's
    /// interpolation (about 10⁻³ in the components, a few per cent of very dark ones) is not
    /// good enough. Cost: a few dozen integrations over 470 wavelengths.
    pub fn fitted_spectrum(&self, rgb: [f32; 3]) -> (SigmoidPolynomial, f32) {
        let start = self.spectrum(rgb);
        let clamped = reflectance(rgb);
        if clamped[0] == clamped[1] && clamped[1] == clamped[2] {
            return (start, 0.0);
        }
        let target = lab(srgb_to_xyz(clamped.map(|v| v as f64)), self.fine.white);
        let mut c = from_nanometres(&start.c);
        self.fine.solve(target, &mut c);
        let result = SigmoidPolynomial { c: to_nanometres(&c) };
        // the distance of what is returned: the coefficients rounded to f32 in nm
        let l = self.fine.lab_of(&from_nanometres(&result.c));
        let distance = ((l[0] - target[0]).powi(2) + (l[1] - target[1]).powi(2) + (l[2] - target[2]).powi(2)).sqrt();
        (result, distance as f32)
    }

    /// The spectrum of the reflectance `rgb` (linear sRGB; components clamped to [0, 1]).
    /// Cost: O(log RES) and a trilinear interpolation.
    pub fn spectrum(&self, rgb: [f32; 3]) -> SigmoidPolynomial {
        let rgb = reflectance(rgb);
        if rgb[0] == rgb[1] && rgb[1] == rgb[2] {
            return SigmoidPolynomial::constant(rgb[0]);
        }
        let m = if rgb[0] >= rgb[1] && rgb[0] >= rgb[2] {
            0
        } else if rgb[1] >= rgb[2] {
            1
        } else {
            2
        };
        let z = rgb[m];
        // ratios first: they are at most 1 however small `z` is
        let nodes = (RES - 1) as f32;
        let (x, y) = ((rgb[(m + 1) % 3] / z).min(1.0) * nodes, (rgb[(m + 2) % 3] / z).min(1.0) * nodes);
        let xi = (x as usize).min(RES - 2);
        let yi = (y as usize).min(RES - 2);
        let zi = self.z_nodes.partition_point(|&n| n <= z).clamp(1, RES - 1) - 1;
        let (dx, dy) = (x - xi as f32, y - yi as f32);
        let dz = (z - self.z_nodes[zi]) / (self.z_nodes[zi + 1] - self.z_nodes[zi]);
        let mut c = [0.0f32; 3];
        for (k, w_z) in [(0, 1.0 - dz), (1, dz)] {
            for (j, w_y) in [(0, 1.0 - dy), (1, dy)] {
                for (i, w_x) in [(0, 1.0 - dx), (1, dx)] {
                    let e = self.coefficients[index(m, zi + k, yi + j, xi + i)];
                    let w = w_z * w_y * w_x;
                    for n in 0..3 {
                        c[n] += w * e[n];
                    }
                }
            }
        }
        SigmoidPolynomial { c }
    }
}

/// A spectrum of any non-negative scale: `scale · s(λ)`, times the D65 illuminant for emitted
/// light, so that emission keeps its colour as light (integrated as it is) and other values
/// keep theirs as reflectances do (integrated under D65). The shape is the fitted spectrum of
/// the colour over twice its largest component, so that the shape stays in the well-behaved
/// middle of [0, 1] (pbrt-v4's `RGBIlluminantSpectrum` and `RGBUnboundedSpectrum`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScaledSpectrum {
    pub scale: f32,
    pub shape: SigmoidPolynomial,
    /// Times the D65 illuminant (emitted light).
    pub illuminant: bool,
}

impl ScaledSpectrum {
    /// The value at wavelength `lambda` (nm). Cost: a square root and, for emission, a lookup
    /// of D65.
    #[inline]
    pub fn eval(&self, lambda: f32) -> f32 {
        let v = self.scale * self.shape.eval(lambda);
        if self.illuminant { v * cie_d65(lambda as f64) as f32 } else { v }
    }
}

impl UpsampleTable {
    /// Emitted radiance `rgb` (linear sRGB, components ≥ 0) as a spectrum whose colour as light
    /// is `rgb`. Cost: [`UpsampleTable::fitted_spectrum`].
    pub fn illuminant(&self, rgb: [f32; 3]) -> ScaledSpectrum {
        ScaledSpectrum { illuminant: true, ..self.unbounded(rgb) }
    }

    /// A non-negative value `rgb` that may exceed 1 (a coefficient, an albedo times a
    /// scale) as a spectrum whose colour under D65 is `rgb`. Cost:
    /// [`UpsampleTable::fitted_spectrum`].
    pub fn unbounded(&self, rgb: [f32; 3]) -> ScaledSpectrum {
        scaled(rgb, false, |c| self.fitted_spectrum(c).0)
    }

    /// [`UpsampleTable::unbounded`] (or, with `illuminant`, [`UpsampleTable::illuminant`])
    /// with the shape from the table's interpolation instead of a fit, for values converted
    /// per lookup. Cost: [`UpsampleTable::spectrum`].
    #[inline]
    pub fn interpolated_scaled(&self, rgb: [f32; 3], illuminant: bool) -> ScaledSpectrum {
        scaled(rgb, illuminant, |c| self.spectrum(c))
    }
}

/// `rgb` (components ≥ 0, what is not a number black) as `scale · shape(rgb / scale)` with
/// `scale` twice its largest component, the shape from `shape`.
#[inline]
fn scaled(rgb: [f32; 3], illuminant: bool, shape: impl FnOnce([f32; 3]) -> SigmoidPolynomial) -> ScaledSpectrum {
    let rgb = rgb.map(|c| if c.is_finite() { c.max(0.0) } else { 0.0 });
    let m = rgb[0].max(rgb[1]).max(rgb[2]);
    if !(m > 0.0) {
        return ScaledSpectrum { scale: 0.0, shape: SigmoidPolynomial::constant(0.0), illuminant };
    }
    let scale = 2.0 * m;
    ScaledSpectrum { scale, shape: shape(rgb.map(|c| c / scale)), illuminant }
}

/// `rgb` as a reflectance: components in [0, 1], what is not a number black.
fn reflectance(rgb: [f32; 3]) -> [f32; 3] {
    rgb.map(|c| if c.is_finite() { c.clamp(0.0, 1.0) } else { 0.0 })
}

fn index(m: usize, z: usize, y: usize, x: usize) -> usize {
    ((m * RES + z) * RES + y) * RES + x
}

/// What an optimisation integrates with: per quadrature wavelength (normalised to [0, 1]),
/// D65 times the CIE matching functions times the step, so that `Σ s(λₖ) wₖ` is a
/// reflectance's XYZ under D65 (white: luminance 1).
struct Fit {
    max_coefficient: f64,
    lambda: Vec<f64>,
    weights: Vec<[f64; 3]>,
    white: [f64; 3],
}

impl Fit {
    /// The optimisation integrating at `n` wavelengths (midpoints of equal steps), with
    /// coefficients bounded by `max_coefficient`.
    fn new(n: usize, max_coefficient: f64) -> Fit {
        let span = (LAMBDA_MAX - LAMBDA_MIN) as f64;
        let step = span / n as f64;
        let lambda: Vec<f64> = (0..n).map(|k| (k as f64 + 0.5) / n as f64).collect();
        let weights: Vec<[f64; 3]> = lambda
            .iter()
            .map(|t| {
                let w = LAMBDA_MIN as f64 + t * span;
                cie_xyz(w).map(|c| c * cie_d65(w) * step)
            })
            .collect();
        let mut white = [0.0; 3];
        for w in &weights {
            for n in 0..3 {
                white[n] += w[n];
            }
        }
        Fit { max_coefficient, lambda, weights, white }
    }

    /// The CIELAB colour (against the D65 white of this quadrature) of the spectrum with
    /// coefficients `c` in normalised wavelength.
    fn lab_of(&self, c: &[f64; 3]) -> [f64; 3] {
        let mut xyz = [0.0; 3];
        for (t, w) in self.lambda.iter().zip(&self.weights) {
            let x = (c[0] * t + c[1]) * t + c[2];
            let s = 0.5 + x / (2.0 * (1.0 + x * x).sqrt());
            for n in 0..3 {
                xyz[n] += s * w[n];
            }
        }
        lab(xyz, self.white)
    }

    /// Gauss–Newton from `c` towards the coefficients whose spectrum has CIELAB colour
    /// `target`; returns the remaining distance.
    fn solve(&self, target: [f64; 3], c: &mut [f64; 3]) -> f64 {
        let residual = |c: &[f64; 3]| {
            let l = self.lab_of(c);
            [l[0] - target[0], l[1] - target[1], l[2] - target[2]]
        };
        let norm = |r: &[f64; 3]| (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
        let mut r = residual(c);
        for _ in 0..60 {
            if norm(&r) < 1e-6 {
                break;
            }
            let mut jacobian = [[0.0f64; 3]; 3];
            for j in 0..3 {
                let mut probe = *c;
                let h = 1e-5 * probe[j].abs().max(1.0);
                probe[j] += h;
                let rp = residual(&probe);
                for i in 0..3 {
                    jacobian[i][j] = (rp[i] - r[i]) / h;
                }
            }
            let Some(step) = solve3(jacobian, r) else { break };
            // a step is taken only where it brings the colour closer (halved until it does):
            // a full step from near a smooth solution can land on a far one, a narrow notch in
            // an otherwise flat spectrum of the same colour, which no reflectance looks like
            // and whose powers (light bounced many times) keep the wrong colour
            let (mut t, r_norm) = (1.0, norm(&r));
            let accepted = loop {
                let mut next = *c;
                for j in 0..3 {
                    next[j] -= t * step[j];
                }
                let largest = next.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                if largest > self.max_coefficient {
                    for v in next.iter_mut() {
                        *v *= self.max_coefficient / largest;
                    }
                }
                let rn = residual(&next);
                if norm(&rn) < r_norm {
                    break Some((next, rn));
                }
                t *= 0.5;
                if t < 1e-6 {
                    break None;
                }
            };
            let Some((next, rn)) = accepted else { break };
            *c = next;
            r = rn;
        }
        norm(&r)
    }

    /// The coefficients (for `λ` in nm) of row `(m, y, x)` along the `z` nodes.
    fn row(&self, m: usize, y: usize, x: usize, z_nodes: &[f32; RES]) -> [[f32; 3]; RES] {
        let mut out = [[0.0f32; 3]; RES];
        let start = RES / 5;
        let mut solve_at = |k: usize, c: &mut [f64; 3]| {
            let z = z_nodes[k] as f64;
            let mut rgb = [0.0f64; 3];
            rgb[m] = z;
            rgb[(m + 1) % 3] = x as f64 / (RES - 1) as f64 * z;
            rgb[(m + 2) % 3] = y as f64 / (RES - 1) as f64 * z;
            self.solve(lab(srgb_to_xyz(rgb), self.white), c);
            out[k] = to_nanometres(c);
        };
        let mut c = [0.0f64; 3];
        solve_at(start, &mut c);
        let at_start = c;
        for k in start + 1..RES {
            solve_at(k, &mut c);
        }
        let mut c = at_start;
        for k in (1..start).rev() {
            solve_at(k, &mut c);
        }
        // z = 0 is black whatever the hue: a steep constant, which interpolates towards the
        // first fitted node without overflowing
        out[0] = [0.0, 0.0, BLACK_C2];
        out
    }
}

/// Coefficients in normalised wavelength `t = (λ − λmin)/(λmax − λmin)` to coefficients in nm.
fn to_nanometres(c: &[f64; 3]) -> [f32; 3] {
    let (a, w) = (LAMBDA_MIN as f64, (LAMBDA_MAX - LAMBDA_MIN) as f64);
    [
        (c[0] / (w * w)) as f32,
        (c[1] / w - 2.0 * c[0] * a / (w * w)) as f32,
        (c[2] - c[1] * a / w + c[0] * a * a / (w * w)) as f32,
    ]
}

/// Coefficients in nm to coefficients in normalised wavelength (the inverse of
/// [`to_nanometres`]).
fn from_nanometres(c: &[f32; 3]) -> [f64; 3] {
    let (a, w) = (LAMBDA_MIN as f64, (LAMBDA_MAX - LAMBDA_MIN) as f64);
    let [c0, c1, c2] = c.map(|v| v as f64);
    [c0 * w * w, (2.0 * c0 * a + c1) * w, c0 * a * a + c1 * a + c2]
}

/// Linear sRGB (Rec. 709 primaries, D65) to XYZ.
pub fn srgb_to_xyz(rgb: [f64; 3]) -> [f64; 3] {
    let [r, g, b] = rgb;
    [
        0.412453 * r + 0.357580 * g + 0.180423 * b,
        0.212671 * r + 0.715160 * g + 0.072169 * b,
        0.019334 * r + 0.119193 * g + 0.950227 * b,
    ]
}

/// CIELAB of `xyz` against the white `white`.
fn lab(xyz: [f64; 3], white: [f64; 3]) -> [f64; 3] {
    let f = |t: f64| {
        let d = 6.0 / 29.0;
        if t > d * d * d { t.cbrt() } else { t / (3.0 * d * d) + 4.0 / 29.0 }
    };
    let (fx, fy, fz) = (f(xyz[0] / white[0]), f(xyz[1] / white[1]), f(xyz[2] / white[2]));
    [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
}

/// `x` with `a x = b` (Gaussian elimination with partial pivoting); `None` when `a` is
/// singular.
fn solve3(mut a: [[f64; 3]; 3], mut b: [f64; 3]) -> Option<[f64; 3]> {
    for col in 0..3 {
        let pivot = (col..3).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if !(a[pivot][col].abs() > 1e-15) {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        for row in col + 1..3 {
            let f = a[row][col] / a[col][col];
            let pivot_row = a[col];
            for (v, p) in a[row].iter_mut().zip(pivot_row).skip(col) {
                *v -= f * p;
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; 3];
    for row in (0..3).rev() {
        let s: f64 = (row + 1..3).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
mod tests;
