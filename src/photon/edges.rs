//! How much of a photon search disc lies on the query's surface, for estimates near edges.
//!
//! A density estimate divides the photons' power by the kernel's mass over its disc. Where the
//! disc reaches over an edge of the surface — a wall meeting the floor (concave), the edge of a
//! box's top (convex) — photons lie only on the surface's side (those of the other surface are
//! excluded by the normal test), and dividing by the whole disc's mass darkens a band as wide
//! as the radius along every edge: an O(1) bias over a band of width O(r), which decays far
//! slower than the O(r²) bias elsewhere. Dividing by the mass of the disc's part on the surface
//! removes it to first order.
//!
//! The part on the surface is found by the geometry along [`DIRECTIONS`] tangent directions
//! (rotated by a number per query, so that over queries every direction is sampled alike): a
//! ray just above the surface finds a surface that rises from it (a concave edge), and a ray
//! just below it, from the disc's rim back towards its centre, finds the face a convex edge
//! turns into. Only surfaces whose photons the estimate would refuse count as an edge
//! (`is_other`), so that a curved surface's own photons, which the estimate keeps, are not
//! mistaken for a cut. The estimate then counts only the photons on the disc's plane, so that a
//! parallel surface's photons (a step) are not counted against the part the probes measure.
//! For a star-shaped part of the disc, the sectors' extents give its mass
//! exactly as the directions grow; for a straight edge, eight give it exactly on average over
//! the rotation and within one sector's share for any one rotation.
//!
//! Cost: two short rays per direction, so sixteen per query; callers query only where photons
//! of another surface lie in the disc (the sign that an edge is near).

use crate::geometry::SurfaceInteraction;
use crate::math::{Frame, Ray, Vec3, offset_ray_origin};
use crate::scene::Scene;

use super::KernelFilter;

/// Tangent directions probed per query.
pub const DIRECTIONS: usize = 8;

/// Where the surface through `p` (unit normal `n` facing the viewer) ends along the tangent
/// direction `d` within `r`, at scene time `time`: the distance to an edge, or `None` when the
/// surface reaches `r`. `is_other(normal, hit)` says whether a surface hit (its normal facing
/// the probe) is one whose photons the estimate refuses. Cost: two rays of length `r`.
pub fn surface_extent(
    scene: &Scene,
    p: Vec3,
    n: Vec3,
    d: Vec3,
    r: f32,
    time: f32,
    is_other: &dyn Fn(Vec3, &SurfaceInteraction) -> bool,
) -> Option<f32> {
    let lift = 1e-3 * r;
    let facing = |h: &SurfaceInteraction| if h.wi.dot(h.sh.z) >= 0.0 { h.sh.z } else { -h.sh.z };
    // a surface rising from this one within the disc (a wall meeting the floor)
    let above = offset_ray_origin(p, n, n) + n * lift;
    let concave =
        scene.intersect(&Ray::bounded(above, d, 0.0, r).at_time(time)).filter(|h| is_other(facing(h), h)).map(|h| h.t);
    // the face this one turns into at a convex edge: from below the rim, back to the centre
    let rim = p + d * r;
    let below = offset_ray_origin(rim, n, -n) - n * lift;
    let convex = scene
        .intersect(&Ray::bounded(below, -d, 0.0, r).at_time(time))
        .filter(|h| is_other(facing(h), h))
        .map(|h| (r - h.t).max(0.0));
    match (concave, convex) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

/// The part of a search disc that lies on the surface: per sector (one of [`DIRECTIONS`], each
/// about its direction), how far the surface reaches from the centre. The estimate divides by
/// the kernel's mass over it ([`DiscRegion::fraction`]), which is the true part's on average over
/// the rotation, and counts the photons that lie on the disc's plane ([`on_plane`]).
#[derive(Clone, Copy, Debug)]
pub struct DiscRegion {
    r: f32,
    /// How far the surface reaches along each direction (at most `r`).
    reach: [f32; DIRECTIONS],
}

impl DiscRegion {
    /// The region of the disc of radius `r` in the tangent plane of the unit normal `n`, from
    /// the surface's extent along [`DIRECTIONS`] directions starting at angle
    /// `2π·rotation / DIRECTIONS` (`extent(direction, r)` as [`surface_extent`] gives it).
    /// Cost: [`DIRECTIONS`] calls of `extent`.
    pub fn probe(n: Vec3, r: f32, rotation: f32, extent: &dyn Fn(Vec3, f32) -> Option<f32>) -> DiscRegion {
        let frame = Frame::from_z(n);
        let mut reach = [r; DIRECTIONS];
        for (k, reach) in reach.iter_mut().enumerate() {
            let phi = std::f32::consts::TAU * (k as f32 + rotation) / DIRECTIONS as f32;
            let (s, c) = phi.sin_cos();
            if let Some(t) = extent(frame.x * c + frame.y * s, r) {
                *reach = t.clamp(0.0, r);
            }
        }
        DiscRegion { r, reach }
    }

    /// The fraction of `filter`'s mass over the disc that lies in the region: 1 for a disc
    /// wholly on the surface, about ½ at a straight edge, ¼ in a room's corner.
    pub fn fraction(&self, filter: KernelFilter) -> f32 {
        // partial_mass(1) = ½: a full sector counts one
        let mass: f32 = self.reach.iter().map(|&t| 2.0 * filter.partial_mass(t / self.r)).sum();
        mass / DIRECTIONS as f32
    }
}

/// Whether a point at offset `v` (squared length `d2`) from a disc's centre lies on the disc's
/// plane (unit normal `n`): within about 6° of it as seen from the centre (a parallel surface at
/// a height `h` lies off it within `10 h` of the centre; a surface curving away with radius `R`
/// stays on it out to `R/5`). Photons off the plane are not counted where the disc's part on the
/// surface is measured ([`DiscRegion`]): the top of a step lower than the radius, whose normal
/// the test accepts, is no part of what the probes measure.
#[inline]
pub fn on_plane(v: Vec3, n: Vec3, d2: f32) -> bool {
    let z = v.dot(n);
    // z² ≤ 0.01 (d² − z²)
    1.01 * z * z <= 0.01 * d2
}

/// A number in `[0, 1)` from a position, to rotate a query's directions (deterministic, and
/// uncorrelated between nearby points).
#[inline]
pub fn rotation_of(p: Vec3) -> f32 {
    let h = crate::sampler::hash_words(&[p.x.to_bits() as u64 | ((p.y.to_bits() as u64) << 32), p.z.to_bits() as u64]);
    (h >> 40) as f32 / (1u64 << 24) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A straight edge at distance `h` from the centre: the fraction of a uniform disc on the
    /// near side is `1 − (acos u − u√(1 − u²))/π`, `u = h/r`; eight rotated directions give it
    /// exactly on average over rotations, and each rotation within one sector's share.
    #[test]
    fn a_straight_edge_keeps_the_disc_segment_on_its_side() {
        let n = Vec3::Z;
        for u in [0.0f32, 0.3, 0.7, 1.2] {
            let wall = |d: Vec3, r: f32| (d.x > 1e-6).then(|| (u * r / d.x).min(r));
            let exact =
                if u >= 1.0 { 1.0 } else { 1.0 - ((u.acos() - u * (1.0 - u * u).sqrt()) / std::f32::consts::PI) };
            let k = 1000;
            let fraction = |rot: f32| DiscRegion::probe(n, 1.0, rot, &wall).fraction(KernelFilter::None);
            let mean: f32 = (0..k).map(|i| fraction((i as f32 + 0.5) / k as f32)).sum::<f32>() / k as f32;
            assert!((mean - exact).abs() < 3e-3, "u {u}: {mean} against {exact}");
            for rot in [0.0f32, 0.37, 0.81] {
                let f = fraction(rot);
                assert!(
                    (f - exact).abs() <= 1.0 / DIRECTIONS as f32 + 1e-4,
                    "u {u}, rotation {rot}: {f} against {exact}"
                );
            }
        }
        // no edge: the whole disc, for every kernel
        for filter in [KernelFilter::None, KernelFilter::Cone { k: 1.1 }, KernelFilter::Epanechnikov] {
            assert!((DiscRegion::probe(n, 1.0, 0.3, &|_, _| None).fraction(filter) - 1.0).abs() < 1e-5);
        }
    }

    /// Points of the disc's plane count, those of a parallel surface above or below do not,
    /// and a gently curved surface stays on the plane near the centre.
    #[test]
    fn photons_of_a_parallel_surface_are_off_the_plane() {
        let on = |v: Vec3| on_plane(v, Vec3::Z, v.length_squared());
        assert!(on(Vec3::new(0.5, 0.2, 0.0)));
        assert!(!on(Vec3::new(0.5, 0.2, 0.08)));
        assert!(!on(Vec3::new(0.1, 0.0, -0.05)));
        // a sphere of radius 10 through the centre, 0.8 away: 0.032 below the plane
        assert!(on(Vec3::new(0.8, 0.0, -0.032)));
    }
}
