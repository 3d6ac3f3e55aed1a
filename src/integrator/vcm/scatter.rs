//! What scatters at a subpath vertex: a surface's BSDF, or a medium's phase
//! function (the scattering coefficient `σ_s` is in the throughput already: the distance
//! sampling that made the vertex weighs by `σ_s T / p`). A medium vertex is kept as a surface interaction
//! with no normal and the identity as its shading frame ([`medium_point`]), so that the
//! connection and weight code reads both kinds alike: directions "in the shading frame" are
//! world directions there, and its cosines ([`Scatter::cos`]) are one.

use crate::bsdf::{Bsdf, TransportMode};
use crate::geometry::SurfaceInteraction;
use crate::math::{Frame, Rgb, Vec2, Vec3};
use crate::medium::PhaseFunction;
use crate::scene::Scene;
use crate::spectral::wavelengths::Wavelengths;
use crate::texture::TexPoint;
use crate::transport::continuation::shading_correction;

/// The scattering function of a vertex.
#[derive(Clone, Copy, Debug)]
pub(super) enum Scatter<'a> {
    Surface(&'a Bsdf),
    /// In a medium: its phase function.
    Medium(PhaseFunction),
}

impl<'a> Scatter<'a> {
    /// A vertex in medium `medium` of `scene`.
    pub(super) fn in_medium(scene: &Scene, medium: u32) -> Scatter<'a> {
        Scatter::Medium(*scene.media[medium as usize].phase())
    }

    /// True for a medium vertex.
    #[inline]
    pub(super) fn is_medium(&self) -> bool {
        matches!(self, Scatter::Medium(_))
    }

    /// True where connections and merges can be made (a BSDF with a smooth lobe, any medium).
    #[inline]
    pub(super) fn is_smooth(&self) -> bool {
        match self {
            Scatter::Surface(b) => b.lobes().has_smooth(),
            Scatter::Medium(_) => true,
        }
    }

    /// The value for the directions `wi` (back along the path) and `wo` in the vertex's
    /// shading frame: the BSDF with its cosine, or the phase function. Cost: one BSDF
    /// evaluation.
    #[inline]
    pub(super) fn eval(&self, si: &SurfaceInteraction, wi: Vec3, wo: Vec3, mode: TransportMode) -> Rgb {
        match self {
            Scatter::Surface(b) => b.eval(si.uv, wi, wo, mode),
            Scatter::Medium(phase) => Rgb::splat(phase.eval(-wi, wo)),
        }
    }

    /// The solid-angle density of sampling `wo` from `wi` (shading frame).
    #[inline]
    pub(super) fn pdf(&self, si: &SurfaceInteraction, wi: Vec3, wo: Vec3) -> f32 {
        match self {
            Scatter::Surface(b) => b.pdf(si.uv, wi, wo),
            Scatter::Medium(phase) => phase.eval(-wi, wo),
        }
    }

    /// `|d · n_g|` for the world direction `d` at a surface, one in a medium.
    #[inline]
    pub(super) fn cos(&self, si: &SurfaceInteraction, d: Vec3) -> f32 {
        match self {
            Scatter::Surface(_) => d.dot(si.ng).abs(),
            Scatter::Medium(_) => 1.0,
        }
    }

    /// Whether the vertex refracts the path's wavelengths apart ([`Bsdf::splits_wavelengths`]).
    #[inline]
    pub(super) fn splits_wavelengths(&self, wi: Vec3, wo: Vec3) -> bool {
        match self {
            Scatter::Surface(b) => b.splits_wavelengths(wi, wo),
            Scatter::Medium(_) => false,
        }
    }

    /// Veach's shading-normal correction of a light vertex's adjoint BSDF towards the world
    /// direction `wo_world` (one in a medium), `None` where it leaks light.
    #[inline]
    pub(super) fn importance_correction(
        &self,
        si: &SurfaceInteraction,
        wi: Vec3,
        wo: Vec3,
        wo_world: Vec3,
    ) -> Option<f32> {
        match self {
            Scatter::Surface(_) => shading_correction(si, wi, wo, wo_world),
            Scatter::Medium(_) => Some(1.0),
        }
    }
}

/// A scattering point `p` in a medium, reached travelling along `d` (unit), as a vertex: `wi`
/// is `−d`, the shading frame the identity, no normal and no shape. Never to be looked up as a
/// surface (it has no BSDF).
pub(super) fn medium_point(p: Vec3, d: Vec3, time: f32, wl: Wavelengths) -> SurfaceInteraction {
    SurfaceInteraction {
        p,
        t: 0.0,
        ng: Vec3::ZERO,
        sh: Frame { x: Vec3::X, y: Vec3::Y, z: Vec3::Z },
        uv: TexPoint::at(Vec2::ZERO, wl),
        wi: -d,
        shape: u32::MAX,
        instance: u32::MAX,
        time,
    }
}
