//! SPPM's camera paths: through media and surfaces to their visible points (see the module
//! comment of [`super`]).

use super::SppmConfig;
use crate::bsdf::{Part, TransportMode};
use crate::geometry::SurfaceInteraction;
use crate::math::{Ray, Rgb, Vec3};
use crate::medium::PhaseFunction;
use crate::medium::tracking::{FreeFlight, exp_attenuation, weighted_delta_tracking};
use crate::sampler::Sampler;
use crate::scene::Scene;
use crate::spectral::wavelengths::Wavelengths;
use crate::transport::continuation::{DepthLimit, PathState, Roulette};
use crate::transport::event_limit::{EVENT_LIMIT, record_cut};
use crate::transport::lighting::{
    Sampled, emission_weight, emitter_centre, environment_radiance_at, sample_emitter_in_medium,
    sample_light_in_medium, sample_light_part_in_medium,
};
use crate::transport::media::{MediumContext, medium, next_medium};

/// A camera path's first segment through a homogeneous medium, for the beam estimate.
#[derive(Clone)]
pub(super) struct BeamPoint {
    pub o: Vec3,
    /// Unit direction.
    pub d: Vec3,
    /// Length of the segment (infinite when it leaves the scene inside the medium).
    pub length: f32,
    /// Segments from the camera to the segment's points.
    pub depth: u32,
    /// Where the segment starts and ends on a surface beyond which the medium's photons do not
    /// go (its boundary, or an object in it): that surface's normal, pointing into the segment's
    /// side. The beam estimate's discs near there reach past it.
    pub start_wall: Option<Vec3>,
    pub end_wall: Option<Vec3>,
    pub sigma_t: Rgb,
    /// Path weight at `o`.
    pub beta: Rgb,
    pub phase: PhaseFunction,
    /// Scene time of the camera path.
    pub time: f32,
}

/// Where a camera path scattered in a medium.
#[derive(Clone)]
pub(super) struct VolumePoint {
    pub p: Vec3,
    /// Travel direction of the camera path (unit).
    pub d: Vec3,
    /// Path weight divided by `σ_s` at `p` (the volume estimate's denominator).
    pub beta: Rgb,
    pub phase: PhaseFunction,
    /// Segments from the camera to `p`.
    pub depth: u32,
}

#[derive(Clone)]
pub(super) struct VisiblePoint {
    pub si: SurfaceInteraction,
    pub beta: Rgb,
    /// Segments from the camera.
    pub depth: u32,
}

/// What one camera path found: direct light along it, and its visible points.
pub(super) struct CameraPath {
    pub direct: Rgb,
    pub surface: Option<VisiblePoint>,
    pub volume: Option<VolumePoint>,
    pub beam: Option<BeamPoint>,
    pub rays: u64,
}

/// A camera path from `ray` (starting in medium `start`) to the first vertex with a diffuse part: the light it collects on the way
/// (emission, and light sampling at every non-specular vertex), the visible point, and the rays
/// traced. The visible point's photons give the light its diffuse part reflects; the rest of
/// its BSDF (a coating, a glossy lobe) is path-traced on from there, since gathering photons
/// through a sharp lobe would be all noise. In spectral transport the path carries the
/// wavelengths `wl` (its hero first) and what it finds is per wavelength, hero-wavelength MIS
/// included ([`PathState::mis_beta`]); [`Wavelengths::RGB`] otherwise.
pub(super) fn camera_path(
    scene: &Scene,
    cfg: &SppmConfig,
    mut ray: Ray,
    start: Option<u32>,
    wl: Wavelengths,
    sampler: &mut Sampler,
) -> CameraPath {
    let limit = DepthLimit(cfg.max_depth);
    let roulette = Roulette::FromDepth(cfg.rr_depth.max(0) as u32);
    let mut out = CameraPath { direct: Rgb::BLACK, surface: None, volume: None, beam: None, rays: 0 };
    let mut path = PathState::new(Rgb::WHITE);
    let mut prev = Sampled::Specular;
    let mut medium_id = start;
    // the surface the current ray left, when the medium's photons do not reach past it
    let mut wall: Option<Vec3> = None;
    let mut events = 0u32;
    // in scenes with media thin sheets are null components, as in Mitsuba's volpath
    let sheets_are_null = scene.has_media();
    loop {
        events += 1;
        if events > EVENT_LIMIT {
            record_cut();
            return out;
        }
        out.rays += 1;
        let mut hit = scene.intersect(&ray);
        SurfaceInteraction::set_wavelengths(&mut hit, wl);
        if let Some(m) = medium(scene, medium_id) {
            let t_max = hit.as_ref().map_or(f32::INFINITY, |h| h.t);
            let sigma_t = m.homogeneous_extinction(wl).filter(|_| out.beam.is_none());
            if let Some(sigma_t) = sigma_t {
                // the first homogeneous segment: in-scattering along all of it, by one light
                // sample at a distance drawn by transmittance and the beam estimate
                let d = ray.d.normalize();
                // infinite where the ray leaves the scene in the medium: the in-scattering
                // along all of it counts, in every channel
                let length = t_max * ray.d.length();
                if limit.allows(path.depth + 2) {
                    let end_wall =
                        hit.as_ref().and_then(|h| wall_of(scene, h, ray.d, medium_id, sheets_are_null)).map(|m| -m);
                    let beam = BeamPoint {
                        o: ray.o,
                        d,
                        length,
                        depth: path.depth + 1,
                        start_wall: wall,
                        end_wall,
                        sigma_t,
                        beta: path.mis_beta(),
                        phase: *m.phase(),
                        time: ray.time,
                    };
                    let ctx = MediumContext { medium: medium_id, sheets_are_null, wavelengths: wl };
                    let (ld, r) = single_scattering(scene, &beam, m, ctx, sampler);
                    out.direct += path.mis_beta() * ld;
                    out.rays += r;
                    out.beam = Some(beam);
                }
                // zero for every channel that attenuates, if the segment is infinite
                path.beta *= exp_attenuation(sigma_t, length);
                if path.beta.is_black() {
                    return out;
                }
            } else {
                match weighted_delta_tracking(m, &ray, t_max, wl, sampler) {
                    FreeFlight::Absorbed => return out,
                    FreeFlight::Passed { weight } => path.beta *= weight,
                    FreeFlight::Scattered { p, weight, .. } => {
                        path.beta *= weight;
                        if !limit.allows(path.depth + 2) || !path.beta.is_finite() {
                            return out;
                        }
                        let d = ray.d.normalize();
                        let phase = *m.phase();
                        let (ld, r) = sample_light_in_medium(
                            scene,
                            p,
                            ray.time,
                            d,
                            &phase,
                            MediumContext { medium: medium_id, sheets_are_null, wavelengths: wl },
                            sampler,
                        );
                        let beta = path.mis_beta();
                        out.direct += beta * ld;
                        out.rays += r;
                        let sigma_s = m.properties(p, wl).sigma_s;
                        let beta = Rgb::new(
                            per_sigma(beta.r, sigma_s.r),
                            per_sigma(beta.g, sigma_s.g),
                            per_sigma(beta.b, sigma_s.b),
                        );
                        out.volume = Some(VolumePoint { p, d, beta, phase, depth: path.depth + 1 });
                        return out;
                    }
                }
            }
        }
        let Some(si) = hit else {
            if !(path.depth == 0 && cfg.hide_emitters) {
                out.direct += path.mis_beta() * environment_radiance_at(scene, ray.d, prev, wl);
            }
            return out;
        };
        let bsdf = scene.bsdf(&si);
        if bsdf.is_null() {
            // an index-matched boundary: crossed without a bounce
            wall = wall_of(scene, &si, ray.d, medium_id, sheets_are_null);
            medium_id = next_medium(scene, &si, ray.d, medium_id);
            ray = si.spawn_ray(ray.d);
            continue;
        }
        let depth = path.depth + 1;
        if let Some((ei, area)) = scene.area_emitter(&si) {
            if !(depth == 1 && cfg.hide_emitters) {
                let le = area.eval(&si, wl);
                out.direct += path.mis_beta() * le * emission_weight(scene, prev, ei, si.p, si.sh.z);
            }
        }
        // a thin sheet's sample, drawn first to see whether it goes straight through
        let mut sheet_sample = None;
        if sheets_are_null && bsdf.has_null_component() {
            let wi = si.wi_local();
            let Some(bs) = bsdf.sample(si.uv, wi, sampler.next_1d(), sampler.next_2d(), TransportMode::Radiance) else {
                return out;
            };
            if bsdf.is_null_sample(wi, &bs) {
                // straight through: no bounce, and the light sampling weights stay as they are
                path.beta *= bs.weight;
                if path.beta.is_black() {
                    return out;
                }
                wall = wall_of(scene, &si, ray.d, medium_id, sheets_are_null);
                medium_id = next_medium(scene, &si, ray.d, medium_id);
                ray = si.spawn_ray(ray.d);
                continue;
            }
            // a reflection: an ordinary specular bounce, below
            sheet_sample = Some(bs);
        }
        if !limit.allows(depth + 1) {
            return out;
        }
        let ctx = MediumContext { medium: medium_id, sheets_are_null, wavelengths: wl };
        let lobes = bsdf.lobes();
        let wavelength_pdfs = path.wavelength_pdfs;
        let light = |sampler: &mut Sampler, n_bsdf: f32, part: Option<Part>| {
            sample_light_part_in_medium(scene, &si, ctx, sampler, 1.0, n_bsdf, part, wavelength_pdfs)
        };
        let beta = path.mis_beta();
        let next = if out.surface.is_none() && bsdf.has_part(Part::Diffuse) {
            let (d, r) = light(sampler, 0.0, Some(Part::Diffuse));
            out.direct += beta * d;
            out.rays += r;
            out.surface = Some(VisiblePoint { si, beta, depth });
            if !bsdf.has_part(Part::Rest) {
                return out;
            }
            if lobes.glossy {
                let (d, r) = light(sampler, 1.0, Some(Part::Rest));
                out.direct += beta * d;
                out.rays += r;
            }
            let Some(bs) = bsdf.sample_part(
                Part::Rest,
                si.uv,
                si.wi_local(),
                sampler.next_1d(),
                sampler.next_2d(),
                TransportMode::Radiance,
            ) else {
                return out;
            };
            let Some(next) = path.continue_with(&si, bs, sampler, TransportMode::Radiance, roulette) else {
                return out;
            };
            prev = if bs.delta { Sampled::Specular } else { Sampled::smooth(si.p, bs.pdf) };
            next
        } else {
            let smooth = lobes.has_smooth();
            if smooth {
                let (d, r) = light(sampler, 1.0, None);
                out.direct += beta * d;
                out.rays += r;
            }
            let pdf_mean = path.wavelength_pdf_mean();
            let next = match sheet_sample {
                Some(bs) => path.continue_with(&si, bs, sampler, TransportMode::Radiance, roulette),
                None => path.scatter(&si, bsdf, sampler, TransportMode::Radiance, roulette),
            };
            let Some(next) = next else { return out };
            // under hero-wavelength MIS the bounce's density is the hero's times the change in
            // the wavelengths' mean density (as the path tracer weighs it)
            let pdf = next.sample.pdf * (path.wavelength_pdf_mean() / pdf_mean);
            prev = if next.sample.delta || !smooth { Sampled::Specular } else { Sampled::smooth(si.p, pdf) };
            next
        };
        wall = wall_of(scene, &si, next.ray.d, medium_id, sheets_are_null);
        medium_id = next_medium(scene, &si, next.ray.d, medium_id);
        ray = next.ray;
    }
}

/// Whether the surface at `si` bounds the photons of the medium a ray along `d` arrives in or
/// leaves into (`medium` the one on the ray's incoming side): a surface photons pass (null, or
/// a thin sheet where sheets are null) with the same medium on both sides does not, any other
/// does. Its normal turned towards `d`'s side, if it does.
fn wall_of(
    scene: &Scene,
    si: &SurfaceInteraction,
    d: Vec3,
    medium: Option<u32>,
    sheets_are_null: bool,
) -> Option<Vec3> {
    let bsdf = scene.bsdf(si);
    let passes = bsdf.is_null() || (sheets_are_null && bsdf.has_null_component());
    // the media on the surface's two sides
    let (ahead, behind) = (next_medium(scene, si, d, medium), next_medium(scene, si, -d, medium));
    (!(passes && ahead == behind)).then(|| if si.ng.dot(d) >= 0.0 { si.ng } else { -si.ng })
}

impl BeamPoint {
    /// The fraction of the beam estimate's disc (radius `r`, across the segment at parameter
    /// `t`) on the segment's side of the surfaces it starts and ends at, each taken as its
    /// tangent plane: photons lie only there, so the estimate divides by this part of the disc
    /// where the disc reaches past a surface (near the segment's ends), as surface estimates do
    /// near edges. 1 along the rest of the segment.
    pub fn disc_inside(&self, t: f32, r: f32) -> f32 {
        let cut = |wall: Option<Vec3>, along: f32| -> f32 {
            let Some(m) = wall else { return 1.0 };
            let across = (m - self.d * self.d.dot(m)).length();
            // the disc's centre lies `along · |d·m|` from the plane, measured along its normal;
            // within the disc that is `… / |m across d|` to the line where the plane cuts it
            let h = along * self.d.dot(m).abs();
            // a disc parallel to the surface lies wholly on one side
            if across < 1e-6 { 1.0 } else { disc_on_side(h / (across * r)) }
        };
        let f0 = cut(self.start_wall, t);
        let f1 = if self.length.is_finite() { cut(self.end_wall, self.length - t) } else { 1.0 };
        // both cuts: what neither removes (where they overlap, near a short segment, at least
        // their product)
        (f0 + f1 - 1.0).max(f0 * f1)
    }

    /// Whether a photon at `x` lies on the far side of a surface the segment starts or ends at
    /// (behind a thin opaque sheet in the medium, say): the estimate counts only what its disc
    /// fraction ([`BeamPoint::disc_inside`]) measures.
    pub fn beyond_walls(&self, x: Vec3) -> bool {
        let behind = |wall: Option<Vec3>, at: Vec3| wall.is_some_and(|m| (x - at).dot(m) < 0.0);
        behind(self.start_wall, self.o)
            || (self.length.is_finite() && behind(self.end_wall, self.o + self.d * self.length))
    }
}

/// The fraction of a disc on the near side of a line at signed distance `u` radii from its
/// centre (1 beyond the rim, ½ through the centre, 0 behind the rim).
#[inline]
fn disc_on_side(u: f32) -> f32 {
    let u = u.clamp(-1.0, 1.0);
    1.0 - (u.acos() - u * (1.0 - u * u).max(0.0).sqrt()) / crate::math::PI
}

/// Most emitters whose single scattering along a beam is estimated one by one; with more,
/// one emitter is chosen by sampling weight per beam. Both are unbiased, so the image does not
/// change where the count crosses the limit (tested with 16 and 17 lights), only the cost and
/// the noise: one by one avoids choosing a dim but focused light, such as a spot, rarely and
/// with a large weight, at a light sample per emitter.
const EACH_EMITTER_UP_TO: usize = 16;

/// Single scattering of direct light along a beam (the segment `o + t·d`, `t ∈ [0, length]`, of
/// a homogeneous medium): per emitter (see [`EACH_EMITTER_UP_TO`]) one distance and one light
/// sample. The distance comes from a one-sample mixture of transmittance sampling and
/// equiangular sampling towards the emitter's centre (Kulla and Fajardo 2012), weighted by the
/// mixture's density (the balance heuristic), so that a narrow beam near a small light is
/// found as often as thin fog far from it. Returns the contribution and the rays traced.
fn single_scattering(
    scene: &Scene,
    beam: &BeamPoint,
    m: &crate::medium::Medium,
    ctx: MediumContext,
    sampler: &mut Sampler,
) -> (Rgb, u64) {
    let n = scene.emitters.len();
    if n <= EACH_EMITTER_UP_TO {
        let (mut l, mut rays) = (Rgb::BLACK, 0);
        for ei in 0..n {
            let (c, r) = scatter_from(scene, ei, 1.0, beam, m, ctx, sampler);
            l += c;
            rays += r;
        }
        return (l, rays);
    }
    let Some((ei, pmf, _)) = scene.sample_emitter(sampler.next_1d()) else { return (Rgb::BLACK, 0) };
    scatter_from(scene, ei, pmf, beam, m, ctx, sampler)
}

/// [`single_scattering`] of emitter `ei`, chosen with probability `pmf`.
fn scatter_from(
    scene: &Scene,
    ei: usize,
    pmf: f32,
    beam: &BeamPoint,
    m: &crate::medium::Medium,
    ctx: MediumContext,
    sampler: &mut Sampler,
) -> (Rgb, u64) {
    let BeamPoint { o, d, length, sigma_t, phase, time, .. } = *beam;
    let tr = TransmittanceMixture::new(sigma_t, length);
    let equi = emitter_centre(scene, ei, time).and_then(|c| Equiangular::new(o, d, length, c));
    let (u_strategy, u) = (sampler.next_1d(), sampler.next_1d());
    let t = match (&equi, &tr) {
        (Some(_), Some(tr)) if u_strategy >= 0.5 => tr.sample(2.0 * u_strategy - 1.0, u),
        (Some(e), _) => e.sample(u),
        (None, Some(tr)) => tr.sample(u_strategy, u),
        (None, None) => return (Rgb::BLACK, 0),
    };
    let pdf_tr = tr.as_ref().map_or(0.0, |tr| tr.pdf(t));
    let pdf = match &equi {
        Some(e) if tr.is_some() => 0.5 * pdf_tr + 0.5 * e.pdf(t),
        Some(e) => e.pdf(t),
        None => pdf_tr,
    };
    if !(pdf > 0.0 && (0.0..=length).contains(&t)) {
        return (Rgb::BLACK, 0);
    }
    let p = o + d * t;
    let (ld, r) = sample_emitter_in_medium(scene, ei, pmf, p, time, d, &phase, ctx, sampler);
    let sigma_s = m.properties(p, ctx.wavelengths).sigma_s;
    (exp_attenuation(sigma_t, t) * sigma_s * ld / pdf, r)
}

/// Distance sampling along a segment of length `length` (possibly infinite) by transmittance,
/// one channel's exponential chosen uniformly among the channels that attenuate (spectral MIS:
/// the density is the channels' average), so that a thin channel's in-scattering far along the
/// segment is sampled as often as a dense channel's near its start. A channel that does not
/// attenuate scatters nothing (`σ_s ≤ σ_t`) and takes no part.
pub(super) struct TransmittanceMixture {
    sigma: [f32; 3],
    /// `1 − e^{−σ L}` per channel in use.
    norm: [f32; 3],
    n: usize,
}

impl TransmittanceMixture {
    /// The mixture for a segment of `length` (possibly infinite) in a medium of extinction
    /// `sigma_t`; `None` when no channel attenuates.
    pub(super) fn new(sigma_t: Rgb, length: f32) -> Option<TransmittanceMixture> {
        let mut m = TransmittanceMixture { sigma: [0.0; 3], norm: [0.0; 3], n: 0 };
        for s in sigma_t.to_array() {
            let norm = -(-s * length).exp_m1();
            if s > 0.0 && norm > 0.0 {
                m.sigma[m.n] = s;
                m.norm[m.n] = norm;
                m.n += 1;
            }
        }
        (m.n > 0).then_some(m)
    }

    /// A distance from two uniform numbers (the first picks the channel).
    fn sample(&self, u_channel: f32, u: f32) -> f32 {
        let c = ((u_channel * self.n as f32) as usize).min(self.n - 1);
        -(-u * self.norm[c]).ln_1p() / self.sigma[c]
    }

    fn pdf(&self, t: f32) -> f32 {
        let sum: f32 = (0..self.n).map(|c| self.sigma[c] * (-self.sigma[c] * t).exp() / self.norm[c]).sum();
        sum / self.n as f32
    }

    /// The fraction of the density's mass before `t`.
    fn cdf(&self, t: f32) -> f32 {
        (0..self.n).map(|c| -(-self.sigma[c] * t).exp_m1() / self.norm[c]).sum::<f32>() / self.n as f32
    }

    /// The distance that halves the mass: where the light scattered into the segment comes
    /// from, as far as transmittance tells. Cost: 40 bisection steps.
    pub(super) fn median(&self) -> f32 {
        // within the densest channel's and the thinnest channel's medians
        let (mut lo, mut hi) = (0.0f32, 0.0f32);
        for c in 0..self.n {
            hi = hi.max(-(1.0 - 0.5 * self.norm[c]).ln() / self.sigma[c]);
        }
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if self.cdf(mid) < 0.5 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }
}

/// Equiangular distance sampling along a segment towards a point `c` (density proportional
/// to the inverse squared distance to `c`).
struct Equiangular {
    /// Parameter of the segment's point closest to `c`, and the distance from `c` to the line.
    delta: f32,
    dist: f32,
    theta_a: f32,
    theta_b: f32,
}

impl Equiangular {
    fn new(o: Vec3, d: Vec3, length: f32, c: Vec3) -> Option<Equiangular> {
        let delta = (c - o).dot(d);
        let dist = (c - (o + d * delta)).length().max(1e-4 * (1.0 + c.abs().max_element()));
        let theta_a = (-delta / dist).atan();
        let theta_b = ((length - delta) / dist).atan();
        (theta_b > theta_a && dist.is_finite()).then_some(Equiangular { delta, dist, theta_a, theta_b })
    }

    fn sample(&self, u: f32) -> f32 {
        self.delta + self.dist * (self.theta_a + u * (self.theta_b - self.theta_a)).tan()
    }

    fn pdf(&self, t: f32) -> f32 {
        let x = t - self.delta;
        self.dist / ((self.theta_b - self.theta_a) * (self.dist * self.dist + x * x))
    }
}

/// `beta / σ_s`, zero where nothing scatters.
#[inline]
fn per_sigma(beta: f32, sigma_s: f32) -> f32 {
    if sigma_s > 0.0 { beta / sigma_s } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::chi2::chi2_test_2d;

    /// Chi-square test of the chromatic transmittance mixture against its density, on a finite
    /// and an infinite segment of a medium whose channels differ by a factor of 100 (distances
    /// mapped to `x = 1 − e^{−t/20}`).
    #[test]
    fn transmittance_mixture_samples_its_density() {
        for length in [8.0f32, f32::INFINITY] {
            let m = TransmittanceMixture::new(Rgb::new(1.0, 0.01, 0.05), length).unwrap();
            let to_x = |t: f64| 1.0 - (-t / 20.0).exp();
            let to_t = |x: f64| if x >= 1.0 { f64::INFINITY } else { -20.0 * (1.0 - x).ln() };
            let cdf = |t: f64| -> f64 {
                let t = t.min(length as f64);
                (0..m.n).map(|c| -(-(m.sigma[c] as f64) * t).exp_m1() / m.norm[c] as f64).sum::<f64>() / m.n as f64
            };
            let r = chi2_test_2d(
                20,
                200_000,
                |u| {
                    let t = m.sample(u.x, u.y);
                    assert!(t >= 0.0 && t <= length && t.is_finite(), "{t}");
                    Some([to_x(t as f64) as f32, 0.5])
                },
                |x0, y0, x1, y1| if (y0..y1).contains(&0.5) { cdf(to_t(x1)) - cdf(to_t(x0)) } else { 0.0 },
            );
            r.assert_ok();
            // the density integrates to one over the segment
            let (n, end) = (200_000, if length.is_finite() { length as f64 } else { 3000.0 });
            let integral: f64 =
                (0..n).map(|i| m.pdf(((i as f64 + 0.5) * end / n as f64) as f32) as f64 * end / n as f64).sum();
            assert!((integral - 1.0).abs() < 2e-3, "{length}: {integral}");
        }
        assert!(TransmittanceMixture::new(Rgb::BLACK, 1.0).is_none());
    }

    /// The disc across a beam entering a medium through a plane: half of it lies past the
    /// plane where the beam crosses it, all of it once the disc's rim clears the plane, and for
    /// an oblique entry the cut follows the segment formula (checked against counting points).
    #[test]
    fn beam_discs_near_the_walls_keep_their_inside_part() {
        let d = Vec3::new(0.6, 0.0, 0.8);
        let beam = |start: Option<Vec3>, end: Option<Vec3>| BeamPoint {
            o: Vec3::ZERO,
            d,
            length: 10.0,
            depth: 1,
            start_wall: start,
            end_wall: end,
            sigma_t: Rgb::splat(1.0),
            beta: Rgb::WHITE,
            phase: PhaseFunction::Isotropic,
            time: 0.0,
        };
        let b = beam(Some(Vec3::Z), None);
        let r = 0.5;
        assert!((b.disc_inside(0.0, r) - 0.5).abs() < 1e-5);
        assert_eq!(b.disc_inside(5.0, r), 1.0);
        // count points of the disc at t on the plane's inside (z ≥ 0)
        let frame = crate::math::Frame::from_z(d);
        for t in [0.1f32, 0.25, 0.4] {
            let c = d * t;
            let (mut inside, mut all) = (0, 0);
            for i in -200..=200 {
                for j in -200..=200 {
                    let (x, y) = (i as f32 / 200.0 * r, j as f32 / 200.0 * r);
                    if x * x + y * y > r * r {
                        continue;
                    }
                    all += 1;
                    inside += ((c + frame.x * x + frame.y * y).z >= 0.0) as u32;
                }
            }
            let want = inside as f32 / all as f32;
            assert!((b.disc_inside(t, r) - want).abs() < 0.01, "t {t}: {} against {want}", b.disc_inside(t, r));
        }
        // the end wall likewise, from the other side; no walls, no cut
        let e = beam(None, Some(-Vec3::Z));
        assert!((e.disc_inside(10.0, r) - 0.5).abs() < 1e-5);
        assert_eq!(beam(None, None).disc_inside(0.0, r), 1.0);
    }

    #[test]
    fn transmittance_mixture_median_halves_the_mass() {
        for (sigma, length) in
            [(Rgb::splat(2.0), 1.0f32), (Rgb::new(1.0, 0.01, 0.05), f32::INFINITY), (Rgb::new(3.0, 0.0, 0.5), 4.0)]
        {
            let m = TransmittanceMixture::new(sigma, length).unwrap();
            let t = m.median();
            assert!(t > 0.0 && t < length, "{sigma:?}: {t}");
            assert!((m.cdf(t) - 0.5).abs() < 1e-4, "{sigma:?}: cdf {}", m.cdf(t));
        }
        // one channel: the exponential's median ln 2 / σ
        let m = TransmittanceMixture::new(Rgb::splat(2.0), f32::INFINITY).unwrap();
        assert!((m.median() - std::f32::consts::LN_2 / 2.0).abs() < 1e-4);
    }
}
