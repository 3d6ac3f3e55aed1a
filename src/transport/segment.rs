//! Segments of bidirectional subpaths through homogeneous media: the distance sampling that
//! ends a segment in a medium or on the next surface, the transmittance of a connection, and
//! the distance densities that multiple importance sampling compares between techniques.
//!
//! A straight segment crosses index-matched (`null`) boundaries, which change the medium but
//! make no vertex; between them it is a list of *pieces*, each in one medium. In a piece of
//! extinction `σ_t` (per channel) a path picks a channel uniformly and draws a distance from
//! its exponential, so the density of scattering at distance `t` is the mean over channels of
//! `σ_t T(t)` and the probability of passing the whole piece the mean of `T`. A segment's
//! density of reaching its end is the product over its pieces: passing each but the last, and
//! scattering in (or passing) the last. Sampled the other way, from its end, the same segment
//! has the same pieces in reverse order, so its reverse density is passing each piece but the
//! first and scattering in (or passing) the first: [`Passage`] keeps what both need.
//!
//! In grid media the extinction varies along a piece, so the channel's distance is drawn by
//! inverting the piece's optical depth (exact for trilinear grids, [`crate::medium::optical`])
//! and the densities at the segment's ends read the extinction at those points; everything
//! else is as in a homogeneous piece, and beam estimates along segments ([`Pieces`]) walk
//! the grid to each point they read.

use super::event_limit::{EVENT_LIMIT, record_cut};
use super::media::{medium, next_medium, ray_past};
use crate::geometry::SurfaceInteraction;
use crate::math::{Ray, Rgb, Vec3};
use crate::medium::DepthSearch;
use crate::medium::tracking::exp_attenuation;
use crate::sampler::Sampler;
use crate::scene::Scene;
use crate::spectral::wavelengths::{Wavelengths, hero_channel};

/// The transmittance of a straight segment's pieces and the distance densities of sampling
/// one end from the other. Memory: 72 bytes. Cost of a density: O(1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Passage {
    /// Transmittance of the whole segment, per channel.
    pub transmittance: Rgb,
    /// Transmittance of the first piece (at the start) and of the last (at the end).
    first: Rgb,
    last: Rgb,
    /// Extinction of the first and last pieces' media (zero in a vacuum).
    sigma_first: Rgb,
    sigma_last: Rgb,
    /// Products of the pieces' mean transmittance: all but the first, all but the last.
    after_first: f32,
    before_last: f32,
    pieces: u32,
}

impl Passage {
    /// A segment with no pieces yet (transmittance one).
    pub const EMPTY: Passage = Passage {
        transmittance: Rgb::WHITE,
        first: Rgb::WHITE,
        last: Rgb::WHITE,
        sigma_first: Rgb::BLACK,
        sigma_last: Rgb::BLACK,
        after_first: 1.0,
        before_last: 1.0,
        pieces: 0,
    };

    /// Appends a piece of transmittance `t` in a medium of extinction `sigma_t`.
    #[inline]
    fn push(&mut self, t: Rgb, sigma_t: Rgb) {
        self.push_piece(t, sigma_t, sigma_t);
    }

    /// Appends a piece of transmittance `t` whose medium's extinction is `sigma_start` where
    /// it starts and `sigma_end` where it ends (the same in a homogeneous medium): the
    /// densities of scattering at the segment's two ends read them.
    #[inline]
    fn push_piece(&mut self, t: Rgb, sigma_start: Rgb, sigma_end: Rgb) {
        if self.pieces == 0 {
            self.first = t;
            self.sigma_first = sigma_start;
        } else {
            self.after_first *= t.mean();
            self.before_last *= self.last.mean();
        }
        self.last = t;
        self.sigma_last = sigma_end;
        self.transmittance *= t;
        self.pieces += 1;
    }

    /// The density factor of a path sampled from the start reaching the end: passing every
    /// piece before the last, then scattering in the last (`scatters`, a medium vertex) or
    /// passing it (a surface). One for a segment through a vacuum to a surface.
    #[inline]
    pub fn forward(&self, scatters: bool) -> f32 {
        self.before_last * end_density(self.last, self.sigma_last, scatters)
    }

    /// The density factor of a path sampled from the end reaching the start, which scatters
    /// there when `scatters`.
    #[inline]
    pub fn reverse(&self, scatters: bool) -> f32 {
        self.after_first * end_density(self.first, self.sigma_first, scatters)
    }

    /// The density with which a beam from the start covers the end (the probability that a
    /// path sampled from the start passes it), where the segment has at most
    /// [`BEAM_PIECES`] pieces; `None` beyond (no beam technique there). Cost: O(1).
    #[inline]
    pub fn beam_forward(&self) -> Option<f32> {
        (self.pieces as usize <= BEAM_PIECES).then(|| self.forward(false))
    }

    /// The same for a beam from the end covering the start.
    #[inline]
    pub fn beam_reverse(&self) -> Option<f32> {
        (self.pieces as usize <= BEAM_PIECES).then(|| self.reverse(false))
    }
}

/// Pieces a beam estimate follows along a segment, and so the most pieces a passage may have
/// for a beam technique to make it ([`Passage::beam_forward`]).
pub const BEAM_PIECES: usize = 4;

/// The first [`BEAM_PIECES`] pieces of a sampled segment as a beam estimate along it reads
/// them: each piece's medium, extinction (a grid medium's: where the piece starts, and the
/// piece marked in `grids`) and where it ends (distance from the segment's start). Memory: 72
/// bytes.
#[derive(Clone, Copy, Debug)]
pub struct Pieces {
    sigma_t: [Rgb; BEAM_PIECES],
    end: [f32; BEAM_PIECES],
    medium: [u32; BEAM_PIECES],
    count: u32,
    /// Bit `i` set: piece `i` lies in a grid medium.
    grids: u32,
}

impl Pieces {
    /// No pieces (a segment through a scene without media).
    pub const EMPTY: Pieces = Pieces {
        sigma_t: [Rgb::BLACK; BEAM_PIECES],
        end: [0.0; BEAM_PIECES],
        medium: [0; BEAM_PIECES],
        count: 0,
        grids: 0,
    };

    #[inline]
    fn push(&mut self, medium: Option<u32>, sigma_t: Rgb, end: f32, grid: bool) {
        let i = self.count as usize;
        if i < BEAM_PIECES {
            (self.sigma_t[i], self.end[i], self.medium[i]) = (sigma_t, end, medium.unwrap_or(u32::MAX));
            self.grids |= (grid as u32) << i;
            self.count += 1;
        }
    }

    /// The pieces of a segment of length `end` within medium `medium` of extinction `sigma_t`
    /// (for a grid medium, `grid`: its extinction where the segment starts).
    pub fn within(medium: u32, sigma_t: Rgb, end: f32, grid: bool) -> Pieces {
        let mut p = Pieces::EMPTY;
        p.push(Some(medium), sigma_t, end, grid);
        p
    }

    #[inline]
    fn is_grid(&self, i: usize) -> bool {
        self.grids >> i & 1 != 0
    }

    /// Whether piece `i` lies in a medium that scatters or absorbs.
    #[inline]
    fn in_medium(&self, i: usize) -> bool {
        self.medium[i] != u32::MAX && (self.is_grid(i) || self.sigma_t[i].max_channel() > 0.0)
    }

    /// The distances from the segment's start where each piece in a medium starts and ends.
    #[inline]
    pub fn in_media(&self) -> impl Iterator<Item = (f32, f32)> + '_ {
        (0..self.count as usize)
            .filter(|&i| self.in_medium(i))
            .map(|i| (if i == 0 { 0.0 } else { self.end[i - 1] }, self.end[i]))
    }

    /// The passage of the segment's first `t` (world units) along `ray` (the segment's start
    /// and unit direction) and the medium at `t`, where `t` lies in one of the pieces in a
    /// medium; `None` elsewhere. Cost: one exponential per channel and homogeneous piece up to
    /// `t`; a grid walk ([`crate::medium::optical`]) per grid piece.
    #[inline]
    pub fn passage_to(&self, t: f32, ray: &Ray, scene: &Scene, wl: Wavelengths) -> Option<(Passage, u32)> {
        let mut passage = Passage::EMPTY;
        let mut start = 0.0;
        for i in 0..self.count as usize {
            let (sigma_t, end) = (self.sigma_t[i], self.end[i]);
            let here = t <= end;
            if here && !self.in_medium(i) {
                return None;
            }
            let until = if here { t } else { end };
            match scene.media.get(self.medium[i] as usize).filter(|_| self.is_grid(i)) {
                Some(m) => {
                    let tau = m.optical_depth(ray.at(start), ray.d, until - start, wl);
                    passage.push_piece(depth_attenuation(tau), sigma_t, m.properties(ray.at(until), wl).sigma_t());
                }
                None => passage.push(exp_attenuation(sigma_t, until - start), sigma_t),
            }
            if here {
                return Some((passage, self.medium[i]));
            }
            start = end;
        }
        None
    }
}

/// The transmittance of optical depth `tau`, per channel: [`exp_attenuation`] over a unit
/// length (the same arithmetic).
#[inline]
fn depth_attenuation(tau: Rgb) -> Rgb {
    exp_attenuation(tau, 1.0)
}

/// The density of ending a piece of transmittance `t` and extinction `sigma_t`: scattering at
/// its end (`mean(σ_t T)`) or passing it (`mean(T)`).
#[inline]
fn end_density(t: Rgb, sigma_t: Rgb, scatters: bool) -> f32 {
    if scatters { (sigma_t * t).mean() } else { t.mean() }
}

/// Where a sampled segment ends.
#[derive(Clone, Copy, Debug)]
pub enum SegmentEnd {
    /// On a surface that is not an index-matched boundary (or is an emitter).
    Surface(SurfaceInteraction),
    /// Scattering in a medium at this point.
    Medium(Vec3),
    /// Leaving the scene.
    Escaped,
}

/// A sampled segment: where it ends, the medium there (a surface's: the side the segment
/// arrives from), the throughput factor `T/p` or `σ_s T/p` per channel, its passage and its
/// length (world units) from the start.
#[derive(Clone, Copy, Debug)]
pub struct Segment {
    pub end: SegmentEnd,
    pub medium: Option<u32>,
    pub weight: Rgb,
    pub passage: Passage,
    pub length: f32,
    /// Its first pieces, for beam estimates along it.
    pub pieces: Pieces,
    /// Rays cast.
    pub rays: u64,
}

/// Samples the segment that starts as `ray` (unit direction) in medium `medium`: in each
/// homogeneous medium it crosses, a distance drawn for a channel chosen at random (two
/// numbers); through index-matched boundaries that are not emitters without a vertex. `None`
/// where the segment cannot go on: absorbed for good (no channel passes), or crossing more
/// than [`EVENT_LIMIT`] boundaries. The scene's media must be homogeneous. Cost: one ray cast
/// per surface reached.
pub fn sample_segment(
    scene: &Scene,
    mut ray: Ray,
    mut medium_id: Option<u32>,
    wl: Wavelengths,
    sampler: &mut Sampler,
) -> Option<Segment> {
    let mut seg = Segment {
        end: SegmentEnd::Escaped,
        medium: medium_id,
        weight: Rgb::WHITE,
        passage: Passage::EMPTY,
        length: 0.0,
        pieces: Pieces::EMPTY,
        rays: 0,
    };
    let origin = ray.o;
    for _ in 0..EVENT_LIMIT {
        seg.rays += 1;
        let hit = scene.intersect(&ray);
        let t_hit = hit.as_ref().map_or(f32::INFINITY, |h| h.t);
        // the piece's medium and extinction, where the path passes it
        let (piece_medium, piece_sigma, piece_grid) =
            match medium(scene, medium_id).map(|m| (m, m.homogeneous_extinction(wl))) {
                Some((m, None)) => {
                    let c = hero_channel(sampler.next_1d());
                    let target = -(1.0 - sampler.next_1d()).ln();
                    let sigma_start = m.properties(ray.o, wl).sigma_t();
                    match m.search_depth(ray.o, ray.d, t_hit, wl, c, target) {
                        DepthSearch::Reached { t: s, tau } => {
                            let p = ray.at(s);
                            let t = depth_attenuation(tau);
                            let here = m.properties(p, wl);
                            let pdf = (here.sigma_t() * t).mean();
                            seg.weight *= here.sigma_s * t / pdf;
                            seg.passage.push_piece(t, sigma_start, here.sigma_t());
                            seg.end = SegmentEnd::Medium(p);
                            seg.length = (p - origin).length();
                            seg.pieces.push(medium_id, sigma_start, seg.length, true);
                            return (seg.weight.is_finite() && pdf > 0.0).then_some(seg);
                        }
                        DepthSearch::Passed { tau } => {
                            let t = depth_attenuation(tau);
                            let pass = t.mean();
                            if !(pass > 0.0) {
                                return None;
                            }
                            seg.weight *= t / pass;
                            let sigma_end = m.properties(ray.at(t_hit), wl).sigma_t();
                            seg.passage.push_piece(t, sigma_start, sigma_end);
                            (medium_id, sigma_start, true)
                        }
                    }
                }
                Some((m, Some(sigma_t))) => {
                    let c = hero_channel(sampler.next_1d());
                    let s = -(1.0 - sampler.next_1d()).ln() / sigma_t.to_array()[c];
                    if s < t_hit {
                        let p = ray.at(s);
                        let t = exp_attenuation(sigma_t, s);
                        let pdf = (sigma_t * t).mean();
                        let sigma_s = m.properties(p, wl).sigma_s;
                        seg.weight *= sigma_s * t / pdf;
                        seg.passage.push(t, sigma_t);
                        seg.end = SegmentEnd::Medium(p);
                        seg.length = (p - origin).length();
                        seg.pieces.push(medium_id, sigma_t, seg.length, false);
                        return seg.weight.is_finite().then_some(seg);
                    }
                    let t = exp_attenuation(sigma_t, t_hit);
                    let pass = t.mean();
                    if !(pass > 0.0) {
                        return None;
                    }
                    seg.weight *= t / pass;
                    seg.passage.push(t, sigma_t);
                    (medium_id, sigma_t, false)
                }
                None => {
                    seg.passage.push(Rgb::WHITE, Rgb::BLACK);
                    (None, Rgb::BLACK, false)
                }
            };
        // where the piece ends, from the segment's start
        let piece_end = hit.as_ref().map_or(f32::INFINITY, |h| (h.p - origin).length());
        seg.pieces.push(piece_medium, piece_sigma, piece_end, piece_grid);
        let Some(h) = hit else { return Some(seg) };
        if !scene.bsdf(&h).is_null() || scene.shapes[h.shape as usize].emitter.is_some() {
            seg.length = piece_end;
            seg.end = SegmentEnd::Surface(h);
            seg.medium = medium_id;
            return Some(seg);
        }
        medium_id = next_medium(scene, &h, ray.d, medium_id);
        seg.medium = medium_id;
        ray = ray_past(&h, &ray, None)?;
    }
    record_cut();
    None
}

/// The passage of the straight segment from `from` (in medium `medium_id`) to `to` (infinitely
/// far in direction `to - from` when `to_infinity`), crossing index-matched boundaries that
/// carry no emitter (as [`sample_segment`] does); `None` where another surface blocks it. Both ends should be offset from their surfaces already.
/// Cost: one ray cast per surface crossed.
pub fn passage_between(
    scene: &Scene,
    from: Vec3,
    to: Vec3,
    to_infinity: bool,
    mut medium_id: Option<u32>,
    time: f32,
    wl: Wavelengths,
) -> Option<Passage> {
    let d = to - from;
    let dist = d.length();
    if !(dist > 0.0) {
        return None;
    }
    let dir = d / dist;
    let mut ray =
        if to_infinity { Ray::new(from, dir) } else { Ray::bounded(from, dir, 0.0, dist * (1.0 - 1e-4)) }.at_time(time);
    let mut passage = Passage::EMPTY;
    for _ in 0..EVENT_LIMIT {
        let hit = scene.intersect(&ray);
        if let Some(h) = &hit {
            // an emitter on an index-matched shape is a vertex for sampled segments, so it
            // blocks connections too: every technique sees the same paths
            if !scene.bsdf(h).is_null() || scene.shapes[h.shape as usize].emitter.is_some() {
                return None;
            }
        }
        let t_end = hit.as_ref().map_or(ray.t_max, |h| h.t);
        // the piece's transmittance and the extinction where it starts and ends
        let piece = medium(scene, medium_id).map(|m| match m.homogeneous_extinction(wl) {
            Some(sigma_t) => (exp_attenuation(sigma_t, t_end), sigma_t, sigma_t),
            None => (
                depth_attenuation(m.optical_depth(ray.o, ray.d, t_end, wl)),
                m.properties(ray.o, wl).sigma_t(),
                m.properties(ray.at(t_end), wl).sigma_t(),
            ),
        });
        match piece {
            Some((t, sigma_start, sigma_end)) => {
                if t.max_channel() < 1e-30 {
                    return None;
                }
                passage.push_piece(t, sigma_start, sigma_end);
            }
            None => passage.push(Rgb::WHITE, Rgb::BLACK),
        }
        let Some(h) = hit else { return Some(passage) };
        medium_id = next_medium(scene, &h, ray.d, medium_id);
        let Some(next) = ray_past(&h, &ray, (!to_infinity).then_some(to)) else { return Some(passage) };
        ray = next;
    }
    record_cut();
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A segment of two pieces: the forward density passes the first and ends in the second,
    /// the reverse density passes the second and ends in the first.
    #[test]
    fn densities_pass_every_piece_but_the_end_one() {
        let mut p = Passage::EMPTY;
        let (t0, s0) = (Rgb::new(0.5, 0.25, 1.0), Rgb::new(1.0, 2.0, 0.0));
        let (t1, s1) = (Rgb::new(0.8, 0.8, 0.4), Rgb::new(0.5, 0.5, 3.0));
        p.push(t0, s0);
        assert_eq!(p.forward(true), (s0 * t0).mean());
        assert_eq!(p.reverse(false), t0.mean());
        p.push(t1, s1);
        let close = |a: f32, b: f32| assert!((a - b).abs() < 1e-6, "{a} vs {b}");
        close(p.forward(true), t0.mean() * (s1 * t1).mean());
        close(p.forward(false), t0.mean() * t1.mean());
        close(p.reverse(true), t1.mean() * (s0 * t0).mean());
        close(p.reverse(false), t1.mean() * t0.mean());
        assert_eq!(p.transmittance, t0 * t1);
    }

    /// A beam's passage to a point along a segment of pieces (a vacuum, then a fog, then
    /// another medium) is the passage of the whole pieces before it and the part of its own:
    /// what `passage_between` would give for the shorter segment. Points in the vacuum or past
    /// the pieces have none; a passage of more than [`BEAM_PIECES`] pieces has no beam.
    #[test]
    fn beam_passages_follow_the_pieces() {
        // homogeneous pieces read no medium of the scene's
        let session = crate::session::Session::load_str(
            r#"<scene version="3.0.0"><sensor type="perspective"/><emitter type="constant"/></scene>"#,
            std::path::Path::new("pieces.xml"),
            &Default::default(),
        )
        .unwrap();
        let (scene, ray, rgb) = (session.scene(), Ray::new(Vec3::ZERO, Vec3::X), Wavelengths::RGB);
        let (s1, s2) = (Rgb::new(0.5, 1.0, 2.0), Rgb::new(3.0, 0.2, 1.0));
        let mut pieces = Pieces::EMPTY;
        pieces.push(None, Rgb::BLACK, 1.0, false);
        pieces.push(Some(4), s1, 1.5, false);
        pieces.push(Some(7), s2, 3.0, false);
        assert!(pieces.passage_to(0.5, &ray, scene, rgb).is_none(), "in the vacuum");
        assert!(pieces.passage_to(3.5, &ray, scene, rgb).is_none(), "past the pieces");
        assert_eq!(pieces.in_media().collect::<Vec<_>>(), vec![(1.0, 1.5), (1.5, 3.0)]);
        let (p, m) = pieces.passage_to(2.0, &ray, scene, rgb).unwrap();
        assert_eq!(m, 7);
        let mut want = Passage::EMPTY;
        want.push(Rgb::WHITE, Rgb::BLACK);
        want.push(exp_attenuation(s1, 0.5), s1);
        want.push(exp_attenuation(s2, 0.5), s2);
        let close = |a: f32, b: f32| assert!((a - b).abs() < 1e-6 * b.max(1.0), "{a} vs {b}");
        for scatters in [false, true] {
            close(p.forward(scatters), want.forward(scatters));
            close(p.reverse(scatters), want.reverse(scatters));
        }
        close(p.beam_forward().unwrap(), want.forward(false));
        close(p.beam_reverse().unwrap(), want.reverse(false));
        for _ in 0..BEAM_PIECES - 3 {
            want.push(Rgb::WHITE, Rgb::BLACK);
        }
        assert!(want.beam_forward().is_some());
        want.push(Rgb::WHITE, Rgb::BLACK);
        assert!(want.beam_forward().is_none() && want.beam_reverse().is_none());
    }
}
