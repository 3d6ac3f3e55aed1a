//! Participating media: fog, smoke, murky water. A medium fills the inside (or outside) of the
//! shapes that name it as their `interior` (`exterior`); rays carry the medium they travel in,
//! and it changes where they cross such a shape.
//!
//! Every estimator here uses the null-scattering formulation (Woodcock's delta tracking, as in
//! pbrt-v4): along a ray the medium is bounded by a *majorant* `σ_maj ≥ σ_t`, piecewise
//! constant over [`segments`](Medium::for_each_segment) of the ray; tentative collisions are
//! drawn at the majorant's rate, and at each the caller decides between absorption, real
//! scattering and a null collision (which changes nothing). Homogeneous media have one segment
//! with `σ_maj = σ_t`, so every tentative collision is real; grid media have a coarse grid of
//! majorants ([`majorant`]), so thin regions are not sampled at the densest voxel's rate.
//!
//! Colour: `σ_t` may differ per channel. Distances are drawn with one channel's majorant (the
//! path's *hero* channel, chosen at random per path) and the estimators carry the other
//! channels' densities along as ratios (spectral MIS, pbrt-v4's `r_u`/`r_l`), so that strongly
//! coloured media do not turn into colour noise. In spectral transport the channels are the
//! path's wavelengths and the coefficients their values there ([`spectral`]); every estimator
//! runs unchanged on them.

mod majorant;
pub mod optical;
pub mod phase;
pub mod spectral;
pub mod tracking;
pub mod volume;

pub use majorant::MajorantGrid;
pub use optical::DepthSearch;
pub use phase::PhaseFunction;
pub use spectral::{MediumSpectra, SpectralVolume};
pub use volume::{GridVolume, Volume, VolumeGrid};

use crate::math::{Ray, Rgb, Transform, Vec3};
use crate::spectral::wavelengths::Wavelengths;

/// Scattering and absorption coefficients at a point (per unit length).
#[derive(Clone, Copy, Debug, Default)]
pub struct MediumProperties {
    pub sigma_a: Rgb,
    pub sigma_s: Rgb,
}

impl MediumProperties {
    /// Extinction `σ_a + σ_s`.
    #[inline]
    pub fn sigma_t(&self) -> Rgb {
        self.sigma_a + self.sigma_s
    }
}

/// A medium with the same coefficients everywhere.
#[derive(Clone, Debug)]
pub struct Homogeneous {
    pub sigma_t: Rgb,
    pub albedo: Rgb,
    pub phase: PhaseFunction,
    /// In a scene loaded for spectral transport, `sigma_t` and `albedo` as spectra (uniform).
    pub spectra: Option<Box<MediumSpectra>>,
}

/// A medium whose extinction (and albedo) vary over space.
#[derive(Clone, Debug)]
pub struct Heterogeneous {
    /// Extinction before `scale`.
    pub sigma_t: Volume,
    pub albedo: Volume,
    pub scale: f32,
    pub phase: PhaseFunction,
    /// Majorants of `scale · sigma_t`.
    pub majorants: MajorantGrid,
    /// In a scene loaded for spectral transport, how `sigma_t` (before `scale`) and `albedo`
    /// become values at wavelengths.
    pub spectra: Option<MediumSpectra>,
}

/// A participating medium (closed set: Mitsuba's `homogeneous` and `heterogeneous`).
#[derive(Clone, Debug)]
pub enum Medium {
    Homogeneous(Homogeneous),
    Heterogeneous(Box<Heterogeneous>),
}

impl Medium {
    /// A homogeneous medium.
    pub fn homogeneous(sigma_t: Rgb, albedo: Rgb, phase: PhaseFunction) -> Medium {
        Medium::Homogeneous(Homogeneous { sigma_t: sigma_t.max(0.0), albedo: clamp01(albedo), phase, spectra: None })
    }

    /// A heterogeneous medium of extinction `scale · sigma_t(x)` and albedo `albedo(x)`, filling
    /// the box that `extent` (world → unit cube) maps onto `[0,1]³`, or all space for `None`.
    /// As in Mitsuba, the box is the extinction volume's, and outside it the medium is a
    /// vacuum. Cost: builds the majorant grid (one pass over the extinction grid).
    pub fn heterogeneous(
        sigma_t: Volume,
        albedo: Volume,
        scale: f32,
        phase: PhaseFunction,
        extent: Option<Transform>,
    ) -> Medium {
        let majorants = MajorantGrid::new(&sigma_t, scale, extent);
        Medium::Heterogeneous(Box::new(Heterogeneous { sigma_t, albedo, scale, phase, majorants, spectra: None }))
    }

    /// This medium with its coefficients in spectral transport given by `spectra` (for a
    /// homogeneous medium, uniform spectra of `sigma_t` as built, scale included; `None` in a
    /// scene loaded for RGB transport). Paths that carry wavelengths then see their values;
    /// paths that do not see the colours.
    pub fn with_spectra(self, spectra: Option<MediumSpectra>) -> Medium {
        match self {
            Medium::Homogeneous(h) => Medium::Homogeneous(Homogeneous { spectra: spectra.map(Box::new), ..h }),
            Medium::Heterogeneous(mut h) => {
                h.spectra = spectra;
                Medium::Heterogeneous(h)
            }
        }
    }

    /// The phase function.
    #[inline]
    pub fn phase(&self) -> &PhaseFunction {
        match self {
            Medium::Homogeneous(h) => &h.phase,
            Medium::Heterogeneous(h) => &h.phase,
        }
    }

    /// Coefficients at `p`, at the wavelengths `wl` in spectral transport (the colours' for
    /// [`Wavelengths::RGB`]). Cost: O(1), a trilinear lookup or two for grids, and in spectral
    /// transport a sigmoid per wavelength and coefficient ([`spectral`]).
    #[inline]
    pub fn properties(&self, p: Vec3, wl: Wavelengths) -> MediumProperties {
        match self {
            Medium::Homogeneous(h) => {
                let sigma_t = h.extinction(wl);
                let albedo = match (wl.get(), &h.spectra) {
                    (Some(lambda), Some(s)) => clamp01(s.albedo.at_constant(h.albedo, lambda)),
                    _ => h.albedo,
                };
                let sigma_s = sigma_t * albedo;
                MediumProperties { sigma_a: (sigma_t - sigma_s).max(0.0), sigma_s }
            }
            Medium::Heterogeneous(h) => {
                if !h.majorants.contains(p) {
                    return MediumProperties::default();
                }
                let (t, a) = match (wl.get(), &h.spectra) {
                    (Some(lambda), Some(s)) => {
                        (s.sigma_t.eval(&h.sigma_t, p, lambda), s.albedo.eval(&h.albedo, p, lambda))
                    }
                    _ => (h.sigma_t.eval(p), h.albedo.eval(p)),
                };
                let sigma_t = (t * h.scale).max(0.0);
                let sigma_s = sigma_t * clamp01(a);
                MediumProperties { sigma_a: (sigma_t - sigma_s).max(0.0), sigma_s }
            }
        }
    }

    /// `σ_t` at the wavelengths `wl` when it is the same everywhere (homogeneous media), for
    /// exact transmittance.
    #[inline]
    pub fn homogeneous_extinction(&self, wl: Wavelengths) -> Option<Rgb> {
        match self {
            Medium::Homogeneous(h) => Some(h.extinction(wl)),
            Medium::Heterogeneous(_) => None,
        }
    }

    /// True when the medium neither absorbs nor scatters anywhere (a vacuum).
    pub fn is_vacuum(&self) -> bool {
        match self {
            Medium::Homogeneous(h) => h.sigma_t.max_channel() <= 0.0,
            Medium::Heterogeneous(h) => h.majorants.global().max_channel() <= 0.0,
        }
    }

    /// Calls `f(t0, t1, σ_maj)` for consecutive pieces of the ray's span `[0, t_max]` (the
    /// ray's direction need not be unit: `t` is the ray's parameter, `σ_maj` per unit of it),
    /// in order, until `f` returns false; `σ_maj` bounds `σ_t` at the wavelengths `wl`.
    /// Returns false when `f` stopped the walk. Cost: one piece for homogeneous media; a 3D
    /// DDA over the majorant grid otherwise.
    #[inline]
    pub fn for_each_segment(
        &self,
        ray: &Ray,
        t_max: f32,
        wl: Wavelengths,
        mut f: impl FnMut(f32, f32, Rgb) -> bool,
    ) -> bool {
        let scale = ray.d.length();
        match self {
            Medium::Homogeneous(h) => f(0.0, t_max, h.extinction(wl) * scale),
            Medium::Heterogeneous(h) => match (wl.get(), &h.spectra) {
                (Some(lambda), Some(s)) => h
                    .majorants
                    .walk(ray, t_max, scale, |t0, t1, m| f(t0, t1, s.sigma_t.majorant(m, h.scale * scale, lambda))),
                _ => h.majorants.walk(ray, t_max, scale, f),
            },
        }
    }
}

impl Homogeneous {
    /// `σ_t` at the wavelengths `wl` (the colour's for [`Wavelengths::RGB`]).
    #[inline]
    fn extinction(&self, wl: Wavelengths) -> Rgb {
        match (wl.get(), &self.spectra) {
            (Some(lambda), Some(s)) => s.sigma_t.at_constant(self.sigma_t, lambda).max(0.0),
            _ => self.sigma_t,
        }
    }
}

#[inline]
fn clamp01(c: Rgb) -> Rgb {
    c.map(|v| if v.is_finite() { v.clamp(0.0, 1.0) } else { 0.0 })
}

/// Which media lie on either side of a shape's surface (indices into the scene's media;
/// `None`: vacuum), Mitsuba's `interior` and `exterior`. The exterior is the side the shape's
/// normal points to.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MediumInterface {
    pub interior: Option<u32>,
    pub exterior: Option<u32>,
    /// True when the shape names a medium on either side: crossing it changes the medium.
    pub is_transition: bool,
}

impl MediumInterface {
    /// The medium a ray in direction `d` enters when it leaves the surface, whose (geometric)
    /// normal is `n`; `current` when the shape is no medium transition.
    #[inline]
    pub fn target(&self, d: Vec3, n: Vec3, current: Option<u32>) -> Option<u32> {
        if !self.is_transition {
            return current;
        }
        if d.dot(n) > 0.0 { self.exterior } else { self.interior }
    }
}

#[cfg(test)]
mod tests;
