//! The one routine that continues every path, camera or light, by a BSDF sample: throughput,
//! Russian roulette and depth, so that every integrator (and photon tracing) makes the same
//! choices.
//!
//! * **Radiance** (camera paths): the throughput picks up `1/η²` at every refraction (the
//!   BSDF's radiance form), so Russian roulette compares `max(β)·η_scale²` with a random number
//!   (`η_scale` the product of the relative indices crossed), as pbrt-v4 and Mitsuba 3 do:
//!   without the factor, paths inside glass would be killed for a loss that is only a change
//!   of units and comes back on the way out.
//! * **Importance** (photons, light paths): the BSDF's adjoint form has no `1/η²`, so no
//!   correction is needed; instead shading normals make the adjoint BSDF non-symmetric, and the
//!   throughput is multiplied by Veach's correction `|ωi·ns| |ωo·ng| / (|ωi·ng| |ωo·ns|)`
//!   (Veach's thesis, §5.3). Samples for which the shading and geometric normals disagree on
//!   the side of `ωi` or `ωo` are dropped, as Mitsuba 3's particle tracer does, because they
//!   would let light leak through the surface.
//!
//! Depth follows Mitsuba's `max_depth`: the number of segments of the whole path (camera to
//! light), −1 for unlimited ([`DepthLimit`]).

use super::event_limit::{FREE_PHOTON_EVENTS, PHOTON_SURVIVAL};
use crate::bsdf::{Bsdf, BsdfSample, TransportMode};
use crate::geometry::SurfaceInteraction;
use crate::math::{Ray, Rgb, Vec3};
use crate::sampler::Sampler;

/// Mitsuba's `max_depth`: the most segments a path may have (negative: unlimited).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DepthLimit(pub i32);

impl DepthLimit {
    /// True when a path of `segments` segments is allowed.
    #[inline]
    pub fn allows(&self, segments: u32) -> bool {
        self.0 < 0 || segments <= self.0 as u32
    }

    /// The most segments allowed, `None` when unlimited.
    #[inline]
    pub fn max(&self) -> Option<u32> {
        (self.0 >= 0).then_some(self.0 as u32)
    }
}

/// When Russian roulette may end a path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Roulette {
    /// From `depth` segments on, survive with probability `min(max(β)·η_scale², 0.95)` (the
    /// η² factor in radiance transport only): Mitsuba's `rr_depth`.
    FromDepth(u32),
    /// At every bounce, survive with the sample's own albedo `min(max(weight), 1)`, so that a
    /// photon keeps its power: Jensen's rule for photon tracing, which carries colour bleeding
    /// without changing photon powers. Beyond [`FREE_PHOTON_EVENTS`] bounces survival is at most
    /// [`PHOTON_SURVIVAL`] (the power divided by it), so that no photon goes on for ever where
    /// nothing absorbs.
    Albedo,
    /// Never: the caller has already decided that this sample is taken (one of several
    /// splits of a path, weighted by their count).
    Never,
}

/// The state of a path being continued.
#[derive(Clone, Copy, Debug)]
pub struct PathState {
    /// Throughput: radiance weight (camera paths) or power (light paths).
    pub beta: Rgb,
    /// Product of the relative indices of refraction crossed (radiance transport).
    pub eta_scale: f32,
    /// Scattering events so far: a camera path's current vertex is `depth + 1` segments from
    /// the camera (Mitsuba's `depth`, which `rr_depth` is compared with).
    pub depth: u32,
    /// In spectral transport, each wavelength's density of the path so far over the hero
    /// wavelength's (channel 0), which sampled it: all ones until a dispersive interface makes
    /// them differ. Hero-wavelength MIS (Wilkie et al. 2014) weighs every wavelength's value
    /// by the balance heuristic over the wavelengths that could have been the hero:
    /// `β / mean(wavelength_pdfs)` ([`PathState::mis_beta`]).
    pub wavelength_pdfs: Rgb,
}

/// A successful continuation: the next ray and the sample it came from.
#[derive(Clone, Copy, Debug)]
pub struct Scattered {
    pub ray: Ray,
    /// The BSDF sample (local `wo`, weight, density, delta flag).
    pub sample: BsdfSample,
    /// `wo` in world space.
    pub wo: Vec3,
}

impl PathState {
    /// A path starting with throughput `beta` and no scattering yet.
    pub fn new(beta: Rgb) -> PathState {
        PathState { beta, eta_scale: 1.0, depth: 0, wavelength_pdfs: Rgb::WHITE }
    }

    /// The throughput weighted by hero-wavelength MIS: `β` itself until a dispersive
    /// interface, then `β / mean(wavelength_pdfs)` (a refraction there leaves the hero alone,
    /// counted three times). Contributions are this times what is found.
    #[inline]
    pub fn mis_beta(&self) -> Rgb {
        if self.wavelength_pdfs == Rgb::WHITE { self.beta } else { self.beta / self.wavelength_pdfs.mean() }
    }

    /// The mean of [`PathState::wavelength_pdfs`]: a BSDF sample's density times its change
    /// across a bounce is that bounce's density under hero-wavelength MIS, for weighing it
    /// against light sampling.
    #[inline]
    pub fn wavelength_pdf_mean(&self) -> f32 {
        self.wavelength_pdfs.mean()
    }

    /// Samples `bsdf` at `si` (one 1D and one 2D number), multiplies the throughput by the
    /// sample's weight (and, for importance, the shading-normal correction), counts the new
    /// segment and plays Russian roulette (one more number when it applies). `None` ends the
    /// path: absorbed, zero or non-finite throughput, a light leak, or lost at roulette.
    /// Cost: one BSDF sample.
    #[inline]
    pub fn scatter(
        &mut self,
        si: &SurfaceInteraction,
        bsdf: &Bsdf,
        sampler: &mut Sampler,
        mode: TransportMode,
        roulette: Roulette,
    ) -> Option<Scattered> {
        let wi = si.wi_local();
        let bs = bsdf.sample(si.uv, wi, sampler.next_1d(), sampler.next_2d(), mode)?;
        self.track_wavelengths(si, bsdf, &bs)?;
        self.continue_with(si, bs, sampler, mode, roulette)
    }

    /// Multiplies [`PathState::wavelength_pdfs`] by each wavelength's density of the sample
    /// `bs` of `bsdf` at `si` over the hero's (a dispersive interface in spectral transport;
    /// nothing elsewhere), for callers that draw the sample themselves and continue with
    /// [`PathState::continue_with`]. `None` where a ratio overflowed: the path ends. Cost: a
    /// match, a Fresnel term or density per wavelength at a dispersive interface.
    #[inline]
    pub fn track_wavelengths(&mut self, si: &SurfaceInteraction, bsdf: &Bsdf, bs: &BsdfSample) -> Option<()> {
        // (RGB transport, where nothing disperses, asks no more)
        if si.uv.wavelengths.get().is_none() {
            return Some(());
        }
        if let Some(r) = bsdf.wavelength_pdfs(si.uv, si.wi_local(), bs) {
            self.wavelength_pdfs *= r;
            // (ratios of densities near grazing can overflow; the hero's is always 1)
            if !self.wavelength_pdfs.is_finite() {
                return None;
            }
        }
        Some(())
    }

    /// Continues the path with a sample the caller drew (of one part of the BSDF, say, its
    /// weight divided by the probability of choosing that part): the same throughput update,
    /// shading-normal correction and roulette as [`PathState::scatter`].
    #[inline]
    pub fn continue_with(
        &mut self,
        si: &SurfaceInteraction,
        bs: BsdfSample,
        sampler: &mut Sampler,
        mode: TransportMode,
        roulette: Roulette,
    ) -> Option<Scattered> {
        let wo = si.sh.to_world(bs.wo);
        let weight = match mode {
            TransportMode::Radiance => bs.weight,
            TransportMode::Importance => bs.weight * shading_correction(si, si.wi_local(), bs.wo, wo)?,
        };
        self.survive(weight, bs.eta, sampler, mode, roulette)?;
        Some(Scattered { ray: si.spawn_ray(wo), sample: bs, wo })
    }

    /// Continues the path from a scattering event in a medium whose phase function was sampled
    /// exactly (weight one; the medium's `σ_s T / p` is already in the throughput): depth and
    /// Russian roulette as at a surface. False where the path ends.
    pub fn continue_in_medium(&mut self, sampler: &mut Sampler, mode: TransportMode, roulette: Roulette) -> bool {
        self.survive(Rgb::WHITE, 1.0, sampler, mode, roulette).is_some()
    }

    /// Counts a scattering event of throughput factor `weight` (relative index `eta`) and plays
    /// Russian roulette as `roulette` says. `None` where the path ends.
    fn survive(
        &mut self,
        weight: Rgb,
        eta: f32,
        sampler: &mut Sampler,
        mode: TransportMode,
        roulette: Roulette,
    ) -> Option<()> {
        self.depth += 1;
        match roulette {
            Roulette::Albedo => {
                let cap = if self.depth > FREE_PHOTON_EVENTS { PHOTON_SURVIVAL } else { 1.0 };
                let q = weight.max_channel().min(cap);
                if !(q > 0.0) || sampler.next_1d() >= q {
                    return None;
                }
                self.beta *= weight / q;
                if !self.beta.is_finite() {
                    return None;
                }
            }
            Roulette::FromDepth(_) | Roulette::Never => {
                self.beta *= weight;
                if mode == TransportMode::Radiance {
                    self.eta_scale *= eta;
                }
                let m = self.beta.max_channel();
                if !(m > 0.0) || !m.is_finite() {
                    return None;
                }
                if matches!(roulette, Roulette::FromDepth(d) if self.depth >= d) {
                    let q = (m * self.eta_scale * self.eta_scale).min(0.95);
                    if sampler.next_1d() >= q {
                        return None;
                    }
                    self.beta /= q;
                }
            }
        }
        Some(())
    }
}

/// Veach's correction of the adjoint BSDF for shading normals,
/// `|ωi·ns| |ωo·ng| / (|ωi·ng| |ωo·ns|)`, or `None` when the shading normal puts `ωi` or `ωo`
/// on the other side of the surface than the geometric normal does (a light leak).
/// `wi_local`/`wo_local` are in the shading frame, `wo` in world space.
#[inline]
pub fn shading_correction(si: &SurfaceInteraction, wi_local: Vec3, wo_local: Vec3, wo: Vec3) -> Option<f32> {
    let (wi_ng, wo_ng) = (si.wi.dot(si.ng), wo.dot(si.ng));
    if wi_ng * wi_local.z <= 0.0 || wo_ng * wo_local.z <= 0.0 {
        return None;
    }
    let c = (wi_local.z * wo_ng / (wo_local.z * wi_ng)).abs();
    c.is_finite().then_some(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Inside glass the radiance throughput carries 1/η², and roulette must not count that as
    /// a loss: a path that refracted in at η = 1.5 survives with 0.95, not 0.95/2.25.
    #[test]
    fn roulette_compensates_for_refraction() {
        use crate::bsdf::Dielectric;
        use crate::math::Frame;
        use crate::texture::Texture;
        let glass = Bsdf::Dielectric(Dielectric {
            eta: 1.5,
            specular_reflectance: Texture::Constant(Rgb::WHITE),
            specular_transmittance: Texture::Constant(Rgb::WHITE),
            dispersion: None,
        });
        let si = SurfaceInteraction {
            p: Vec3::ZERO,
            t: 1.0,
            ng: Vec3::Z,
            sh: Frame::from_z(Vec3::Z),
            uv: crate::texture::TexPoint::ZERO,
            wi: Vec3::Z,
            shape: 0,
            instance: crate::accel::NO_INSTANCE,
            time: 0.0,
        };
        let mut sampler = Sampler::new(crate::sampler::SamplerKind::Independent, 1);
        let (mut survived, mut refracted) = (0, 0);
        for i in 0..20_000 {
            sampler.start(i, 0);
            let mut path = PathState::new(Rgb::WHITE);
            if let Some(next) = path.scatter(&si, &glass, &mut sampler, TransportMode::Radiance, Roulette::FromDepth(0))
            {
                if next.sample.eta > 1.0 {
                    survived += 1;
                }
            }
            // the same draws, counting how often the refraction lobe is taken at all
            sampler.start(i, 0);
            let bs = glass.sample(
                crate::texture::TexPoint::ZERO,
                Vec3::Z,
                sampler.next_1d(),
                sampler.next_2d(),
                TransportMode::Radiance,
            );
            if bs.is_some_and(|b| b.eta > 1.0) {
                refracted += 1;
            }
        }
        let rate = survived as f64 / refracted as f64;
        assert!((rate - 0.95).abs() < 0.01, "survival inside glass {rate}");
    }

    #[test]
    fn depth_limit_counts_segments() {
        assert!(DepthLimit(-1).allows(1_000_000));
        assert!(DepthLimit(2).allows(2) && !DepthLimit(2).allows(3));
        assert_eq!(DepthLimit(3).max(), Some(3));
        assert_eq!(DepthLimit(-1).max(), None);
    }
}
