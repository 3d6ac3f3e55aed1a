//! A medium's coefficients in spectral transport: the values of its extinction and albedo at a
//! path's wavelengths, and majorants that bound the extinction there.
//!
//! Constants become spectra once, when the scene is built: the scene's own `<spectrum>` where
//! it gives one, else the colour's fitted spectrum: an albedo as a reflectance, an extinction
//! colour within [0, 1] as a reflectance too (Mitsuba 3's spectral variants read it so, and
//! take no other; `scale` makes it larger), a larger one in the unbounded form (pbrt-v4's). A
//! three-channel grid is converted voxel by voxel when the scene is built, as Mitsuba 3.9's
//! `gridvolume` does (checked against it in Python): each voxel's colour `c` as `k · s(λ)`
//! with `k = 2·max(c)` and `s` the table's spectrum of `c / k` (in [0, 1]), and a lookup
//! blends the eight voxels' `s` and their `k` trilinearly, each on its own, and multiplies
//! them. An albedo grid's voxels are reflectances instead (`k = 1`): Mitsuba converts it as
//! any grid, which gives saturated albedos values above 1, light out of nothing. A
//! one-channel grid is grey, its value the same at every wavelength, as Mitsuba reads it.
//!
//! **Majorants.** A constant extinction's majorant is its own value at the wavelengths, and a
//! one-channel grid's is its RGB majorant. A three-channel grid's blend of `s ≤ 1` times a
//! blend of `k` is at most the largest `k` of the voxels it reads, twice the largest channel
//! of their colours: twice the largest channel of a cell's RGB majorant bounds it at every
//! wavelength (a grid of reflectances is bounded by its scale).
//!
//! Cost: a constant's value is one sigmoid per wavelength (a square root); a three-channel
//! grid's lookup eight; its voxels' spectra take 16 bytes a voxel.

use std::sync::Arc;

use crate::math::{Rgb, Vec3};
use crate::medium::volume::Volume;
use crate::spectral::colour::SpectrumKind;
use crate::spectral::spectrum::Spectrum;
use crate::spectral::upsample::SigmoidPolynomial;
use crate::spectral::wavelengths::N_WAVELENGTHS;

/// One voxel's colour as a spectrum: `scale · shape(λ)`, `shape` in [0, 1].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VoxelSpectrum {
    pub shape: SigmoidPolynomial,
    pub scale: f32,
}

impl VoxelSpectrum {
    /// The spectrum of a voxel's colour `c` as `kind` ([`crate::spectral::colour::interpolated`]:
    /// the table's unbounded form, or its reflectance, clamped to [0, 1], at scale 1). Cost:
    /// one table interpolation.
    pub fn of(c: Rgb, kind: SpectrumKind) -> VoxelSpectrum {
        let s = crate::spectral::colour::interpolated(c, kind);
        VoxelSpectrum { shape: s.shape, scale: s.scale }
    }
}

/// A voxel's shape values at the wavelengths and its scale, blended on their own.
#[derive(Clone, Copy, Debug)]
struct Blend {
    shape: Rgb,
    scale: f32,
}

impl std::ops::Add for Blend {
    type Output = Blend;
    #[inline]
    fn add(self, o: Blend) -> Blend {
        Blend { shape: self.shape + o.shape, scale: self.scale + o.scale }
    }
}

impl std::ops::Mul<f32> for Blend {
    type Output = Blend;
    #[inline]
    fn mul(self, w: f32) -> Blend {
        Blend { shape: self.shape * w, scale: self.scale * w }
    }
}

/// How one of a medium's volumes (extinction or albedo) becomes values at wavelengths.
#[derive(Clone, Debug, PartialEq)]
pub enum SpectralVolume {
    /// A constant: the same spectrum everywhere.
    Uniform(Spectrum),
    /// A one-channel grid: its value at every wavelength.
    Grey,
    /// A three-channel grid's voxels as spectra of `kind`, in the grid's voxel order.
    PerVoxel { voxels: Arc<[VoxelSpectrum]>, kind: SpectrumKind },
}

impl SpectralVolume {
    /// The three-channel grid `grid`'s voxels converted as `kind` ([`VoxelSpectrum::of`]).
    /// Cost: one table interpolation a voxel; 16 bytes a voxel.
    pub fn per_voxel(grid: &crate::medium::volume::VolumeGrid, kind: SpectrumKind) -> SpectralVolume {
        let voxels = (0..grid.voxel_count()).map(|i| VoxelSpectrum::of(grid.voxel_value(i), kind)).collect();
        SpectralVolume::PerVoxel { voxels, kind }
    }

    /// The values at `lambda` of `volume` (whose colours these are) at the world point `p`.
    #[inline]
    pub fn eval(&self, volume: &Volume, p: Vec3, lambda: &[f32; N_WAVELENGTHS]) -> Rgb {
        match (self, volume) {
            (SpectralVolume::Uniform(s), _) => s.at(lambda),
            (SpectralVolume::PerVoxel { voxels, .. }, Volume::Grid(g)) => {
                let zero = Blend { shape: Rgb::BLACK, scale: 0.0 };
                let b = g.grid.lookup_with(g.to_local.point(p), zero, |i| {
                    let v = &voxels[i];
                    Blend { shape: Rgb::from_array(lambda.map(|l| v.shape.eval(l))), scale: v.scale }
                });
                b.shape * b.scale
            }
            (_, volume) => volume.eval(p),
        }
    }

    /// The values at `lambda` of a constant volume whose colour is `rgb`.
    #[inline]
    pub fn at_constant(&self, rgb: Rgb, lambda: &[f32; N_WAVELENGTHS]) -> Rgb {
        match self {
            SpectralVolume::Uniform(s) => s.at(lambda),
            _ => rgb,
        }
    }

    /// A bound at `lambda` on `scale` times the values of this (extinction) volume wherever
    /// `scale` times its colour is bounded per channel by `rgb_majorant`, for delta tracking.
    #[inline]
    pub fn majorant(&self, rgb_majorant: Rgb, scale: f32, lambda: &[f32; N_WAVELENGTHS]) -> Rgb {
        match self {
            SpectralVolume::Uniform(s) => s.at(lambda) * scale,
            SpectralVolume::Grey => rgb_majorant,
            SpectralVolume::PerVoxel { kind: SpectrumKind::Unbounded, .. } => {
                Rgb::splat(2.0 * rgb_majorant.max_channel())
            }
            // shapes in [0, 1] at scale 1: the grid's own scale at most
            SpectralVolume::PerVoxel { kind: SpectrumKind::Reflectance, .. } => Rgb::splat(scale),
            // either of the two, voxel by voxel
            SpectralVolume::PerVoxel { kind: SpectrumKind::ReflectanceOrUnbounded, .. } => {
                Rgb::splat((2.0 * rgb_majorant.max_channel()).max(scale))
            }
        }
    }
}

/// A medium's extinction and albedo in spectral transport.
#[derive(Clone, Debug, PartialEq)]
pub struct MediumSpectra {
    pub sigma_t: SpectralVolume,
    pub albedo: SpectralVolume,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::medium::volume::{GridVolume, VolumeGrid};
    use crate::sampler::Pcg32;

    fn grid(res: [usize; 3], colours: &[Rgb]) -> Volume {
        let data = colours.iter().flat_map(|c| c.to_array()).collect();
        let g = Arc::new(VolumeGrid::from_values(res, 3, data));
        Volume::Grid(GridVolume::new(g, &crate::math::Transform::IDENTITY, false).unwrap())
    }

    /// A colour grid blends its voxels' shapes and scales on their own, as Mitsuba 3.9's
    /// `gridvolume` does: halfway between two voxels the value is the mean shape times the
    /// mean scale, at a voxel's centre that voxel's spectrum. Mitsuba's own values for this
    /// grid (its `scalar_spectral` variant, its own fitting table) are within a few per cent.
    #[test]
    fn colour_grids_blend_their_voxels_spectra_as_mitsuba_does() {
        let (a, b) = (Rgb::new(0.9, 0.1, 0.05), Rgb::new(0.05, 0.2, 0.8));
        let volume = grid([2, 1, 1], &[a, b]);
        let Volume::Grid(g) = &volume else { unreachable!() };
        let spectra = SpectralVolume::per_voxel(&g.grid, SpectrumKind::Unbounded);
        let lambda = [450.0, 550.0, 650.0];
        let at = |x: f32| spectra.eval(&volume, Vec3::new(x, 0.5, 0.5), &lambda);
        let (va, vb) = (VoxelSpectrum::of(a, SpectrumKind::Unbounded), VoxelSpectrum::of(b, SpectrumKind::Unbounded));
        let shape = |v: &VoxelSpectrum| Rgb::from_array(lambda.map(|l| v.shape.eval(l)));
        let expected = (shape(&va) + shape(&vb)) * 0.5 * ((va.scale + vb.scale) * 0.5);
        let mid = at(0.5);
        for k in 0..3 {
            assert!((mid[k] - expected[k]).abs() <= 1e-5, "{mid:?} vs {expected:?}");
        }
        let centre = at(0.25);
        for k in 0..3 {
            assert!((centre[k] - shape(&va)[k] * va.scale).abs() <= 1e-5);
        }
        // Mitsuba 3.9.1 at 450, 550, 650 nm: voxel a 0.0673, 0.1370, 1.4524; halfway 0.4360,
        // 0.1677, 0.7222
        for (v, m) in [(centre, [0.0673, 0.1370, 1.4524]), (mid, [0.4360, 0.1677, 0.7222])] {
            for k in 0..3 {
                assert!((v[k] - m[k]).abs() <= 0.03 + 0.05 * m[k], "{v:?} vs Mitsuba {m:?}");
            }
        }
    }

    /// The majorant of a three-channel grid bounds its values at every wavelength, for colours
    /// anywhere within the cell's bound (saturated ones included); a grey grid's majorant is
    /// its value; a constant's majorant is its own value times the scale.
    #[test]
    fn majorants_bound_the_values_at_every_wavelength() {
        let mut rng = Pcg32::new(3, 5);
        for _ in 0..300 {
            let bound = Rgb::new(rng.next_f32() * 4.0, rng.next_f32() * 4.0, rng.next_f32() * 4.0);
            // colours within the bound, one channel often near zero (the most saturated)
            let colours: Vec<Rgb> = (0..8)
                .map(|_| {
                    Rgb::new(
                        bound.r * rng.next_f32().powi(3),
                        bound.g * rng.next_f32().powi(3),
                        bound.b * rng.next_f32().powi(3),
                    )
                })
                .collect();
            let volume = grid([2, 2, 2], &colours);
            let Volume::Grid(g) = &volume else { unreachable!() };
            let spectra = SpectralVolume::per_voxel(&g.grid, SpectrumKind::Unbounded);
            for _ in 0..8 {
                let lambda =
                    [360.0 + 470.0 * rng.next_f32(), 360.0 + 470.0 * rng.next_f32(), 360.0 + 470.0 * rng.next_f32()];
                let p = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32());
                let v = spectra.eval(&volume, p, &lambda);
                let m = spectra.majorant(bound, 1.0, &lambda);
                for k in 0..3 {
                    assert!(v[k] >= 0.0 && v[k] <= m[k] * (1.0 + 1e-5), "{colours:?} at {lambda:?}: {v:?} over {m:?}");
                }
            }
        }
        // an albedo grid's voxels are reflectances: at most 1 (its majorant), even saturated
        let volume = grid([2, 1, 1], &[Rgb::new(1.0, 0.0, 0.0), Rgb::new(0.0, 0.0, 1.0)]);
        let Volume::Grid(g) = &volume else { unreachable!() };
        let albedo = SpectralVolume::per_voxel(&g.grid, SpectrumKind::Reflectance);
        for i in 0..=20 {
            let lambda = [360.0 + 23.5 * i as f32, 600.0, 450.0];
            let v = albedo.eval(&volume, Vec3::new(i as f32 / 20.0, 0.5, 0.5), &lambda);
            let m = albedo.majorant(Rgb::WHITE, 1.0, &lambda);
            assert!((0..3).all(|k| v[k] >= 0.0 && v[k] <= 1.0 && v[k] <= m[k]), "{v:?}");
        }
        let lambda = [400.0, 550.0, 700.0];
        assert_eq!(SpectralVolume::Grey.majorant(Rgb::splat(0.9), 1.0, &lambda), Rgb::splat(0.9));
        let constant = SpectralVolume::Uniform(Spectrum::Constant(2.0));
        assert_eq!(constant.majorant(Rgb::splat(123.0), 0.5, &lambda), Rgb::splat(1.0));
    }
}
