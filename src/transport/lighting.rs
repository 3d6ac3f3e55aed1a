//! Light sampling and the MIS weights shared by every integrator.

use super::media::{MediumContext, ShadowRays, next_medium, shadow_transmittance};
use crate::bsdf::{Part, TransportMode};
use crate::geometry::SurfaceInteraction;
use crate::light::{Emitter, LightSample};
use crate::math::{Ray, Rgb, Vec3};
use crate::medium::PhaseFunction;
use crate::sampler::Sampler;
use crate::scene::Scene;
use crate::spectral::wavelengths::{Wavelengths, hero_channel};

/// How a path's current direction was chosen, for weighting emitters found along it against
/// the light sampling done where it was chosen.
#[derive(Clone, Copy, Debug)]
pub enum Sampled {
    /// By the camera or a delta lobe (or with no light sampling there): emission counts fully.
    Specular,
    /// By a smooth lobe at `p` with density `pdf`, `n_bsdf` such samples (on average) taken
    /// there against `n_light` light samples (multi-sample MIS, power heuristic).
    Smooth { p: Vec3, pdf: f32, n_bsdf: f32, n_light: f32 },
}

impl Sampled {
    /// A smooth single-sample vertex (one BSDF sample, one light sample).
    pub fn smooth(p: Vec3, pdf: f32) -> Sampled {
        Sampled::Smooth { p, pdf, n_bsdf: 1.0, n_light: 1.0 }
    }
}

/// Weight of emission from area emitter `emitter` at `q` (normal `n`) reached along `sampled`.
#[inline]
pub fn emission_weight(scene: &Scene, sampled: Sampled, emitter: u32, q: Vec3, n: Vec3) -> f32 {
    match sampled {
        Sampled::Specular => 1.0,
        Sampled::Smooth { p, pdf, n_bsdf, n_light } => {
            let e = &scene.emitters[emitter as usize];
            let pdf_light = scene.emitter_pmf(emitter as usize) * e.pdf_li(&scene.shapes, p, q, n);
            mis_power(n_bsdf * pdf, n_light * pdf_light)
        }
    }
}

/// Radiance of the environment emitters along an escaping direction `d`, each weighted
/// against its own light sampling.
pub fn environment_radiance(scene: &Scene, d: Vec3, sampled: Sampled) -> Rgb {
    environment_radiance_at(scene, d, sampled, Wavelengths::RGB)
}

/// [`environment_radiance`] at the wavelengths `wl`.
pub fn environment_radiance_at(scene: &Scene, d: Vec3, sampled: Sampled, wl: Wavelengths) -> Rgb {
    let mut l = Rgb::BLACK;
    for &i in scene.environment_emitters() {
        let e = &scene.emitters[i as usize];
        let le = e.eval_env(d, wl);
        if le.is_black() {
            continue;
        }
        let w = match sampled {
            Sampled::Specular => 1.0,
            Sampled::Smooth { pdf, n_bsdf, n_light, .. } => {
                mis_power(n_bsdf * pdf, n_light * scene.emitter_pmf(i as usize) * e.pdf_env(d))
            }
        };
        l += le * w;
    }
    l
}

/// One light sample at `si` (emitter by sampling weight, then a point on it), with its shadow ray,
/// weighted for `n_light` light samples against `n_bsdf` BSDF samples at the vertex
/// (`n_bsdf = 0`: no MIS). The caller divides by the number of light samples it takes.
/// Returns the contribution and the rays traced.
pub fn sample_light(
    scene: &Scene,
    si: &SurfaceInteraction,
    sampler: &mut Sampler,
    n_light: f32,
    n_bsdf: f32,
) -> (Rgb, u64) {
    sample_light_part(scene, si, sampler, n_light, n_bsdf, None, Rgb::WHITE)
}

/// [`sample_light`] for one part of the BSDF (`None`: all of it): the part's value, and MIS
/// against sampling that part. `wavelength_pdfs` as for [`sample_light_unshadowed`].
pub fn sample_light_part(
    scene: &Scene,
    si: &SurfaceInteraction,
    sampler: &mut Sampler,
    n_light: f32,
    n_bsdf: f32,
    part: Option<Part>,
    wavelength_pdfs: Rgb,
) -> (Rgb, u64) {
    light_part(scene, si, sampler, n_light, n_bsdf, part, None, wavelength_pdfs)
}

/// [`sample_light_part`] for a photon-mapping path travelling in `medium.medium`: the shadow
/// ray is attenuated by the media it crosses and passes `null` boundaries, and thin
/// dielectric sheets as [`MediumContext::sheets_are_null`] says. `wavelength_pdfs` as for
/// [`sample_light_unshadowed`]. Cost: one ray cast per boundary crossed, plus the tracking.
#[allow(clippy::too_many_arguments)]
pub fn sample_light_part_in_medium(
    scene: &Scene,
    si: &SurfaceInteraction,
    medium: MediumContext,
    sampler: &mut Sampler,
    n_light: f32,
    n_bsdf: f32,
    part: Option<Part>,
    wavelength_pdfs: Rgb,
) -> (Rgb, u64) {
    light_part(scene, si, sampler, n_light, n_bsdf, part, Some(medium), wavelength_pdfs)
}

/// Light sampling at `si`; `medium` is `Some(m)` when shadow rays go through media.
#[allow(clippy::too_many_arguments)]
fn light_part(
    scene: &Scene,
    si: &SurfaceInteraction,
    sampler: &mut Sampler,
    n_light: f32,
    n_bsdf: f32,
    part: Option<Part>,
    medium: Option<MediumContext>,
    wavelength_pdfs: Rgb,
) -> (Rgb, u64) {
    let Some(s) = unshadowed_light(scene, si, sampler, n_light, n_bsdf, part, wavelength_pdfs) else {
        return (Rgb::BLACK, 0);
    };
    let transmittance = match medium {
        None => {
            if scene.occluded(&s.shadow) {
                return (Rgb::BLACK, 1);
            }
            Rgb::WHITE
        }
        Some(m) => {
            let from = next_medium(scene, si, s.wi, m.medium);
            let hero = hero_channel(sampler.next_1d());
            let mode = ShadowRays::PhotonMapping { sheets_are_null: m.sheets_are_null };
            match shadow_transmittance(scene, s.shadow, from, si.uv.wavelengths, sampler, hero, mode) {
                Some(w) => w.t_ray,
                None => return (Rgb::BLACK, 1),
            }
        }
    };
    (s.value(transmittance), 1)
}

/// A light sample at a surface point whose shadow ray is still to be traced.
#[derive(Clone, Copy, Debug)]
pub struct UnshadowedLight {
    /// BSDF value times emitted radiance.
    f_le: Rgb,
    /// MIS weight over the sample's density.
    scale: f32,
    /// Direction to the light.
    wi: Vec3,
    /// The ray that must be unblocked for the light to count.
    pub shadow: Ray,
}

impl UnshadowedLight {
    /// The contribution when the shadow ray passes with `transmittance`.
    #[inline]
    pub fn value(&self, transmittance: Rgb) -> Rgb {
        self.f_le * transmittance * self.scale
    }
}

/// [`sample_light`] without its shadow ray: the sample and the ray to trace (the caller adds
/// [`UnshadowedLight::value`] when nothing blocks it), for callers that trace the shadow ray
/// together with another. `None` where [`sample_light`] would trace no ray.
///
/// `wavelength_pdfs` is a spectral path's [`super::continuation::PathState::wavelength_pdfs`]
/// (all ones in RGB transport): at a rough dispersive interface the BSDF's density that light
/// sampling is weighed against is then the wavelengths' mixture of their own densities.
pub fn sample_light_unshadowed(
    scene: &Scene,
    si: &SurfaceInteraction,
    sampler: &mut Sampler,
    n_light: f32,
    n_bsdf: f32,
    wavelength_pdfs: Rgb,
) -> Option<UnshadowedLight> {
    unshadowed_light(scene, si, sampler, n_light, n_bsdf, None, wavelength_pdfs)
}

/// A light sample for the point `p` at scene time `time`: an emitter chosen by the scene's
/// light-selection weights ([`Scene::sample_emitter`]), then a point or direction on it, its
/// radiance at the wavelengths `wl`. Draws a 1D, a 2D and a 64-bit number, in that order,
/// whatever happens. Returns the emitter, the probability it was chosen with, and the sample;
/// `None` where there is no emitter or the emitter gives no sample towards `p`. Cost: the
/// emitter's `sample_li`.
#[inline]
pub fn sample_emitter_from(
    scene: &Scene,
    p: Vec3,
    time: f32,
    wl: Wavelengths,
    sampler: &mut Sampler,
) -> Option<(usize, f32, LightSample)> {
    let (u_light, u_pos, u_pick) = (sampler.next_1d(), sampler.next_2d(), sampler.next_u64());
    let (ei, pmf, _) = scene.sample_emitter(u_light)?;
    let ls = scene.with_emitter_at(ei, time, |e| e.sample_li(&scene.shapes, p, u_pos, u_pick, wl))?;
    Some((ei, pmf, ls))
}

fn unshadowed_light(
    scene: &Scene,
    si: &SurfaceInteraction,
    sampler: &mut Sampler,
    n_light: f32,
    n_bsdf: f32,
    part: Option<Part>,
    wavelength_pdfs: Rgb,
) -> Option<UnshadowedLight> {
    let (_, pmf, ls) = sample_emitter_from(scene, si.p, si.time, si.uv.wavelengths, sampler)?;
    let bsdf = scene.bsdf(si);
    let (wi, wo) = (si.wi_local(), si.sh.to_local(ls.wi));
    let f = match part {
        None => bsdf.eval(si.uv, wi, wo, TransportMode::Radiance),
        Some(p) => bsdf.eval_part(p, si.uv, wi, wo, TransportMode::Radiance),
    };
    if f.is_black() {
        return None;
    }
    let shadow = if ls.dist.is_finite() { si.spawn_ray_to(ls.p) } else { si.spawn_ray(ls.wi) };
    let pl = pmf * ls.pdf;
    let w = if ls.delta || n_bsdf <= 0.0 {
        1.0
    } else {
        let pdf_bsdf = match (part, bsdf.pdfs(si.uv, wi, wo)) {
            (None, Some(pdfs)) => (pdfs * wavelength_pdfs).mean() / wavelength_pdfs.mean(),
            (None, None) => bsdf.pdf(si.uv, wi, wo),
            (Some(p), _) => bsdf.pdf_part(p, si.uv, wi, wo),
        };
        mis_power(n_light * pl, n_bsdf * pdf_bsdf)
    };
    Some(UnshadowedLight { f_le: f * ls.radiance, scale: w / pl, wi: ls.wi, shadow })
}

/// Light sampled from a scattering point `p` in medium `medium` for a path travelling along
/// `d` (unit) at scene time `time`: phase function times attenuated emission over the light's
/// density, without MIS (for vertices where the path ends). Returns the contribution and the
/// rays traced.
#[allow(clippy::too_many_arguments)]
pub fn sample_light_in_medium(
    scene: &Scene,
    p: Vec3,
    time: f32,
    d: Vec3,
    phase: &PhaseFunction,
    medium: MediumContext,
    sampler: &mut Sampler,
) -> (Rgb, u64) {
    let Some((ei, pmf, _)) = scene.sample_emitter(sampler.next_1d()) else { return (Rgb::BLACK, 0) };
    sample_emitter_in_medium(scene, ei, pmf, p, time, d, phase, medium, sampler)
}

/// [`sample_light_in_medium`] with the emitter already chosen (`ei`, with probability `pmf`).
#[allow(clippy::too_many_arguments)]
pub fn sample_emitter_in_medium(
    scene: &Scene,
    ei: usize,
    pmf: f32,
    p: Vec3,
    time: f32,
    d: Vec3,
    phase: &PhaseFunction,
    medium: MediumContext,
    sampler: &mut Sampler,
) -> (Rgb, u64) {
    let (u_pos, u_pick) = (sampler.next_2d(), sampler.next_u64());
    let wl = medium.wavelengths;
    let Some(ls) = scene.emitter_at(ei, time).sample_li(&scene.shapes, p, u_pos, u_pick, wl) else {
        return (Rgb::BLACK, 0);
    };
    let f = phase.eval(d, ls.wi);
    let pl = pmf * ls.pdf;
    if !(f > 0.0) || !(pl > 0.0) {
        return (Rgb::BLACK, 0);
    }
    let shadow = ls.shadow_ray_from(p).at_time(time);
    let hero = hero_channel(sampler.next_1d());
    let mode = ShadowRays::PhotonMapping { sheets_are_null: medium.sheets_are_null };
    match shadow_transmittance(scene, shadow, medium.medium, wl, sampler, hero, mode) {
        Some(w) => (w.t_ray * ls.radiance * (f / pl), 1),
        None => (Rgb::BLACK, 1),
    }
}

/// A point that stands for emitter `ei`'s position at scene time `time`, for sampling
/// distances along a ray towards it (equiangular sampling): a point, spot or projector light's
/// position, the centre of an area light's shape; `None` for lights at infinity.
pub fn emitter_centre(scene: &Scene, ei: usize, time: f32) -> Option<Vec3> {
    match &*scene.emitter_at(ei, time) {
        Emitter::Point(l) => Some(l.position),
        Emitter::Spot(l) => Some(l.position),
        Emitter::Projector(l) => Some(l.position),
        Emitter::Area(a) => Some(scene.shapes[a.shape as usize].bounds().center()),
        Emitter::Directional(_) | Emitter::Constant(_) | Emitter::EnvMap(_) => None,
    }
}

/// Balance of two sampling densities by the power heuristic (β = 2).
#[inline]
pub fn mis_power(a: f32, b: f32) -> f32 {
    let (a2, b2) = (a * a, b * b);
    if a2 + b2 > 0.0 && (a2 + b2).is_finite() {
        a2 / (a2 + b2)
    } else if a > b {
        1.0
    } else {
        0.0
    }
}
