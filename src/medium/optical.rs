//! Exact optical depth along rays, for estimators whose weights need transmittance and
//! distance densities in closed form (the bidirectional transport), where delta and ratio
//! tracking only give unbiased estimates of them.
//!
//! In a homogeneous medium `τ(t) = σ_t t`. In a grid medium the extinction is the trilinear
//! interpolation of the voxels, clamped at the grid's edge and zero outside the medium's box
//! ([`super::volume`]), so within each cell of the lattice of voxel centres it is a cubic
//! polynomial in the distance along a ray. (In spectral transport a three-channel grid's
//! voxels are spectra `scale · shape(λ)` whose shapes and scales are interpolated apart, as
//! Mitsuba 3 does, so there the extinction is the product of two cubics, of degree six.) A 3D
//! DDA over those cells sums the polynomials' integrals into `τ`, and the distance at which
//! `τ` reaches a target is found in its cell by Newton steps kept inside a bisection bracket
//! (the integral is monotone). What `τ` disagrees with [`Medium::properties`] by is rounding:
//! both read the same eight voxels.
//!
//! Cost: O(cells crossed) per query, eight voxel reads and a few dozen multiplications a cell
//! (a 64³ grid crossed diagonally: about 110 cells); a distance search adds a few Newton steps
//! in the last cell. Nothing is allocated.

use super::spectral::{SpectralVolume, VoxelSpectrum};
use super::volume::{GridVolume, Volume};
use super::{Heterogeneous, Medium};
use crate::math::{Rgb, Vec3};
use crate::spectral::wavelengths::{N_WAVELENGTHS, Wavelengths};

/// Where a distance search along a ray ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DepthSearch {
    /// The target optical depth was reached at distance `t`; `tau` is the optical depth of
    /// `[0, t]` in every channel.
    Reached { t: f32, tau: Rgb },
    /// The span ended first; `tau` is its optical depth.
    Passed { tau: Rgb },
}

/// Most coefficients of a cell's polynomial (degree six: a product of two cubics).
const TERMS: usize = 7;

/// The extinction along one cell of a ray, `σ(t0 + s) = Σₖ cₖ sᵏ` for `s` in `[0, len]`, per
/// channel; coefficients from `degree + 1` on are zero.
#[derive(Clone, Copy, Debug)]
struct CellPolynomial {
    t0: f32,
    len: f32,
    c: [Rgb; TERMS],
    degree: usize,
}

impl CellPolynomial {
    fn constant(t0: f32, len: f32, sigma: Rgb) -> CellPolynomial {
        let mut c = [Rgb::BLACK; TERMS];
        c[0] = sigma;
        CellPolynomial { t0, len, c, degree: 0 }
    }

    /// `∫₀ˢ σ`, per channel.
    #[inline]
    fn integral(&self, s: f32) -> Rgb {
        if self.degree == 0 {
            // (`s` may be infinite, where the nested form would give 0·∞)
            return self.c[0].map(|v| if v > 0.0 { v * s } else { 0.0 });
        }
        let mut sum = Rgb::BLACK;
        for k in (0..=self.degree).rev() {
            sum = sum * s + self.c[k] * (1.0 / (k + 1) as f32);
        }
        sum * s
    }

    #[inline]
    fn at(&self, s: f32) -> Rgb {
        let mut sum = Rgb::BLACK;
        for k in (0..=self.degree).rev() {
            sum = sum * s + self.c[k];
        }
        sum
    }

    /// The `s` in `[0, len]` where channel `ch` of the integral reaches `target` (which must
    /// lie below its value at `len`): Newton steps inside a shrinking bisection bracket.
    fn solve(&self, ch: usize, target: f32) -> f32 {
        let get = |v: Rgb| v.to_array()[ch];
        let (mut lo, mut hi) = (0.0f32, self.len);
        let sigma0 = get(self.c[0]);
        let mut s = if sigma0 > 0.0 { (target / sigma0).min(hi) } else { 0.5 * hi };
        for _ in 0..40 {
            let g = get(self.integral(s)) - target;
            if g > 0.0 {
                hi = s;
            } else {
                lo = s;
            }
            if g.abs() <= 1e-7 * target.max(1e-20) || hi - lo <= 1e-7 * self.len {
                break;
            }
            let slope = get(self.at(s));
            let next = s - g / slope;
            s = if next > lo && next < hi { next } else { 0.5 * (lo + hi) };
        }
        s
    }
}

impl Medium {
    /// The optical depth `∫ σ_t` per channel over `[0, t_end]` along `o + t d` (`d` a unit
    /// vector), at the wavelengths `wl`. Cost: O(1) for homogeneous media, O(cells crossed)
    /// for grids (see the module).
    pub fn optical_depth(&self, o: Vec3, d: Vec3, t_end: f32, wl: Wavelengths) -> Rgb {
        match self.search_depth(o, d, t_end, wl, 0, f32::INFINITY) {
            DepthSearch::Passed { tau } | DepthSearch::Reached { tau, .. } => tau,
        }
    }

    /// Walks `o + t d` (`d` a unit vector) from `t = 0` until channel `channel`'s optical
    /// depth reaches `target` or `t` reaches `t_end`. Cost: as [`Medium::optical_depth`] up to
    /// where it stops.
    pub fn search_depth(
        &self,
        o: Vec3,
        d: Vec3,
        t_end: f32,
        wl: Wavelengths,
        channel: usize,
        target: f32,
    ) -> DepthSearch {
        match self {
            Medium::Homogeneous(h) => {
                search(target, channel, std::iter::once(CellPolynomial::constant(0.0, t_end, h.extinction(wl))), t_end)
            }
            Medium::Heterogeneous(h) => {
                let values = match (wl.get(), &h.spectra) {
                    (Some(lambda), Some(s)) => match &s.sigma_t {
                        SpectralVolume::Uniform(spectrum) => Values::Constant(spectrum.at(lambda)),
                        SpectralVolume::Grey => Values::Colours,
                        SpectralVolume::PerVoxel { voxels, .. } => Values::Spectra(voxels, lambda),
                    },
                    _ => Values::Colours,
                };
                search_heterogeneous(h, values, o, d, t_end, channel, target)
            }
        }
    }
}

/// What a grid medium's extinction is made of at the path's wavelengths.
#[derive(Clone, Copy)]
enum Values<'a> {
    /// The volume's own values (RGB transport, or a one-channel grid).
    Colours,
    /// One value everywhere inside the box (a uniform spectrum).
    Constant(Rgb),
    /// Each voxel's spectrum at these wavelengths, shapes and scales interpolated apart.
    Spectra(&'a [VoxelSpectrum], &'a [f32; N_WAVELENGTHS]),
}

/// Sums the cells' integrals in order until channel `ch` reaches `target`.
fn search(target: f32, ch: usize, cells: impl Iterator<Item = CellPolynomial>, t_end: f32) -> DepthSearch {
    let mut tau = Rgb::BLACK;
    for cell in cells {
        let whole = cell.integral(cell.len);
        let here = tau.to_array()[ch];
        if here + whole.to_array()[ch] >= target && target.is_finite() {
            let s = cell.solve(ch, target - here);
            let t = (cell.t0 + s).min(t_end);
            return DepthSearch::Reached { t, tau: tau + cell.integral(s) };
        }
        tau += whole;
    }
    DepthSearch::Passed { tau }
}

/// [`search`] through a grid medium (or a constant one in a box) whose extinction is made of
/// `values`.
fn search_heterogeneous(
    h: &Heterogeneous,
    values: Values,
    o: Vec3,
    d: Vec3,
    t_end: f32,
    ch: usize,
    target: f32,
) -> DepthSearch {
    let Some((ta, tb)) = h.majorants.box_span(o, d, t_end) else { return DepthSearch::Passed { tau: Rgb::BLACK } };
    let scale = h.scale.max(0.0);
    let constant = |sigma: Rgb| std::iter::once(CellPolynomial::constant(ta, tb - ta, (sigma * scale).max(0.0)));
    match (&h.sigma_t, values) {
        (_, Values::Constant(sigma)) | (&Volume::Constant(sigma), _) => search(target, ch, constant(sigma), t_end),
        (Volume::Grid(g), values) => search(target, ch, GridCells::new(g, values, scale, o, d, ta, tb), t_end),
    }
}

/// The cells of the lattice of voxel centres that a ray crosses between `t` and `end`, in
/// order, as the polynomial of the extinction along each (a 3D DDA in the lattice's coordinates,
/// where voxel `i`'s centre is at `i`).
struct GridCells<'g> {
    grid: &'g GridVolume,
    values: Values<'g>,
    scale: f32,
    /// The ray in lattice coordinates: `origin + t·dir`.
    origin: Vec3,
    dir: Vec3,
    cell: [isize; 3],
    step: [isize; 3],
    t: f32,
    end: f32,
    /// Cells left before the walk gives up (rounding can only add a few to the true count).
    budget: usize,
}

impl<'g> GridCells<'g> {
    fn new(grid: &'g GridVolume, values: Values<'g>, scale: f32, o: Vec3, d: Vec3, t: f32, end: f32) -> GridCells<'g> {
        let res = grid.grid.res.map(|r| r as f32);
        let res = Vec3::new(res[0], res[1], res[2]);
        let origin = grid.to_local.point(o) * res - Vec3::splat(0.5);
        let dir = grid.to_local.vector(d) * res;
        let mid = origin + dir * t;
        let cell = [0, 1, 2].map(|a| mid[a].floor() as isize);
        let step = [0, 1, 2].map(|a| {
            if dir[a] > 0.0 {
                1
            } else if dir[a] < 0.0 {
                -1
            } else {
                0
            }
        });
        let budget = grid.grid.res.iter().sum::<usize>() + 16;
        GridCells { grid, values, scale, origin, dir, cell, step, t, end, budget }
    }

    /// The parameter where the ray leaves the current cell across axis `a`'s plane.
    #[inline]
    fn exit(&self, a: usize) -> f32 {
        match self.step[a] {
            1 => (self.cell[a] as f32 + 1.0 - self.origin[a]) / self.dir[a],
            -1 => (self.cell[a] as f32 - self.origin[a]) / self.dir[a],
            _ => f32::INFINITY,
        }
    }

    /// The extinction along `[t0, t0 + len]` in the current cell.
    fn polynomial(&self, t0: f32, len: f32) -> CellPolynomial {
        let [x, y, z] = self.cell;
        let grid = &self.grid.grid;
        // the fractions within the cell as lines a + b·s
        let p = self.origin + self.dir * t0;
        let (a, b) = (p - Vec3::new(x as f32, y as f32, z as f32), self.dir);
        let corner =
            |k: usize| grid.voxel_index(x + (k & 1) as isize, y + (k >> 1 & 1) as isize, z + (k >> 2) as isize);
        let mut c = [Rgb::BLACK; TERMS];
        let degree = match self.values {
            Values::Colours | Values::Constant(_) => {
                let corners = std::array::from_fn(|k| (grid.voxel_value(corner(k)) * self.scale).max(0.0));
                c[..4].copy_from_slice(&trilinear_along(&corners, a, b));
                3
            }
            Values::Spectra(voxels, lambda) => {
                // shape and scale interpolated apart, then multiplied (a product of cubics)
                let voxel = |k: usize| voxels.get(corner(k));
                let shapes = std::array::from_fn(|k| {
                    voxel(k).map_or(Rgb::BLACK, |v| Rgb::from_array(lambda.map(|l| v.shape.eval(l))))
                });
                let scales = std::array::from_fn(|k| Rgb::splat(voxel(k).map_or(0.0, |v| v.scale * self.scale)));
                let (s, w) = (trilinear_along(&shapes, a, b), trilinear_along(&scales, a, b));
                for i in 0..4 {
                    for j in 0..4 {
                        c[i + j] += s[i] * w[j];
                    }
                }
                6
            }
        };
        CellPolynomial { t0, len, c, degree }
    }
}

/// The trilinear interpolation of `corners` (index `x + 2y + 4z`) along the line of cell
/// fractions `a + b·s`, as the coefficients of `1, s, s², s³`.
fn trilinear_along(corners: &[Rgb; 8], a: Vec3, b: Vec3) -> [Rgb; 4] {
    let v = |k: usize| corners[k];
    // along x: four lines (coefficients of 1 and s)
    let line = |v0: Rgb, v1: Rgb| [v0 + (v1 - v0) * a.x, (v1 - v0) * b.x];
    let (e00, e10) = (line(v(0), v(1)), line(v(2), v(3)));
    let (e01, e11) = (line(v(4), v(5)), line(v(6), v(7)));
    // along y: two quadratics, e0 + (e1 − e0)(a_y + b_y s)
    let quad = |e0: [Rgb; 2], e1: [Rgb; 2]| {
        let (d0, d1) = (e1[0] - e0[0], e1[1] - e0[1]);
        [e0[0] + d0 * a.y, e0[1] + d0 * b.y + d1 * a.y, d1 * b.y]
    };
    let (q0, q1) = (quad(e00, e10), quad(e01, e11));
    // along z: the cubic, q0 + (q1 − q0)(a_z + b_z s)
    let dq = [q1[0] - q0[0], q1[1] - q0[1], q1[2] - q0[2]];
    [q0[0] + dq[0] * a.z, q0[1] + dq[0] * b.z + dq[1] * a.z, q0[2] + dq[1] * b.z + dq[2] * a.z, dq[2] * b.z]
}

impl Iterator for GridCells<'_> {
    type Item = CellPolynomial;

    fn next(&mut self) -> Option<CellPolynomial> {
        if !(self.t < self.end) || self.budget == 0 {
            return None;
        }
        self.budget -= 1;
        let exits = [self.exit(0), self.exit(1), self.exit(2)];
        let a = if exits[0] < exits[1] {
            if exits[0] < exits[2] { 0 } else { 2 }
        } else if exits[1] < exits[2] {
            1
        } else {
            2
        };
        let t1 = exits[a].min(self.end).max(self.t);
        let polynomial = self.polynomial(self.t, t1 - self.t);
        self.t = t1;
        self.cell[a] += self.step[a];
        Some(polynomial)
    }
}

#[cfg(test)]
mod tests;
