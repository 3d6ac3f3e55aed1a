//! How an iteration's subpaths advance and how its connections see through: plain rays in a
//! scene without media (the surfaces-only estimator, unchanged), and in one with media the
//! segments of [`crate::transport::segment`], which scatter in media, pass
//! index-matched boundaries and carry the distance densities that the MIS weights compare.

use super::Iteration;
use super::scatter::Scatter;
use crate::geometry::SurfaceInteraction;
use crate::math::{Ray, Rgb, Vec3, offset_ray_origin};
use crate::sampler::Sampler;
use crate::transport::media::next_medium;
use crate::transport::segment::{Passage, Pieces, Segment, SegmentEnd, passage_between, sample_segment};

/// Where a subpath stands: its vertex, what scatters there, and the medium it is in (for a
/// surface vertex, the medium on the side the path arrived from).
#[derive(Clone, Copy)]
pub(super) struct Place<'v, 's> {
    pub si: &'v SurfaceInteraction,
    pub scatter: Scatter<'s>,
    pub medium: Option<u32>,
}

impl Place<'_, '_> {
    /// The point a ray towards `d` leaves from, and the medium it travels in.
    #[inline]
    fn departure(&self, it: &Iteration, d: Vec3) -> (Vec3, Option<u32>) {
        match self.scatter {
            Scatter::Medium(_) => (self.si.p, self.medium),
            Scatter::Surface(_) => {
                (offset_ray_origin(self.si.p, self.si.ng, d), next_medium(it.scene, self.si, d, self.medium))
            }
        }
    }

    /// The point a ray arriving from direction `-d` (travelling along `d`) ends at.
    #[inline]
    fn arrival(&self, d: Vec3) -> Vec3 {
        match self.scatter {
            Scatter::Medium(_) => self.si.p,
            Scatter::Surface(_) => offset_ray_origin(self.si.p, self.si.ng, -d),
        }
    }
}

impl Iteration<'_> {
    /// The next segment of a subpath along `ray` (unit direction), which starts in `medium`:
    /// to the next surface, or in a scene with media also to a scattering point, with its
    /// throughput factor and distance densities. `None` where the path cannot go on. Cost: one
    /// ray cast (per surface reached, in media).
    #[inline]
    pub(super) fn advance(&self, ray: &Ray, medium: Option<u32>, sampler: &mut Sampler) -> Option<Segment> {
        if self.media {
            return sample_segment(self.scene, *ray, medium, self.wavelengths, sampler);
        }
        let hit = self.scene.intersect(ray);
        Some(Segment {
            end: hit.map_or(SegmentEnd::Escaped, SegmentEnd::Surface),
            medium: None,
            weight: Rgb::WHITE,
            passage: Passage::EMPTY,
            length: hit.map_or(f32::INFINITY, |h| h.t * ray.d.length()),
            pieces: Pieces::EMPTY,
            rays: 1,
        })
    }

    /// What lies between `a` and `b`: `None` where a surface blocks the way (in media, one that
    /// is not an index-matched boundary); else the passage from `a` to `b` (transmittance one
    /// and densities one without media). Cost: one ray cast (per surface crossed, in media).
    pub(super) fn passage(&self, a: &Place, b: &Place) -> Option<Passage> {
        let d = (b.si.p - a.si.p).normalize_or_zero();
        if !self.media {
            let target = offset_ray_origin(b.si.p, b.si.ng, -d);
            return (!self.scene.occluded(&a.si.spawn_ray_to(target))).then_some(Passage::EMPTY);
        }
        let (from, medium) = a.departure(self, d);
        passage_between(self.scene, from, b.arrival(d), false, medium, self.time, self.wavelengths)
    }

    /// What lies between `a` and the point `q` on a light (far along `d` for a light at
    /// infinity, `q` unused then), as [`Iteration::passage`].
    pub(super) fn passage_to_light(&self, a: &Place, q: Vec3, d: Vec3, at_infinity: bool) -> Option<Passage> {
        if !self.media {
            let shadow = if at_infinity { a.si.spawn_ray(d) } else { a.si.spawn_ray_to(q) };
            return (!self.scene.occluded(&shadow)).then_some(Passage::EMPTY);
        }
        let (from, medium) = a.departure(self, d);
        let to = if at_infinity { from + d } else { q };
        passage_between(self.scene, from, to, at_infinity, medium, self.time, self.wavelengths)
    }

    /// What lies between `a` and the lens point `lens`, as [`Iteration::passage`].
    pub(super) fn passage_to_lens(&self, a: &Place, lens: Vec3) -> Option<Passage> {
        if !self.media {
            return (!self.scene.occluded(&a.si.spawn_ray_to(lens))).then_some(Passage::EMPTY);
        }
        let (from, medium) = a.departure(self, (lens - a.si.p).normalize_or_zero());
        passage_between(self.scene, from, lens, false, medium, self.time, self.wavelengths)
    }
}
