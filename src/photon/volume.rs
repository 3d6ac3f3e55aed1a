//! The volume photon map: photons stored where light scattered inside a participating medium
//! (Jensen & Christensen 1998), and the in-scattered radiance they estimate.
//!
//! The record is 20 bytes: position (three `f32`), power (RGBE, dithered as in
//! [`super::record`]), the incoming direction (octahedral, 8 + 8 bits) and the light-path depth
//! (segments from the light, as surface photons keep it, so that estimates honour `max_depth`);
//! no normal, since a point in a medium has none. The map is a kd-tree over the positions
//! ([`KdTree`]), queried with a fixed radius.
//!
//! **Estimate.** A photon tracer that stores each real scattering event's power (after the
//! event's `σ_s/avg(σ_s)` weight, see [`crate::medium::tracking::weighted_delta_tracking`])
//! stores, per unit volume and solid angle, `σ_s(x)·L(x, ω)`. The radiance scattered at `x`
//! towards `ω_o` is therefore `L_s(x, ω_o) ≈ Σ p(ω_i → ω_o) Φ_i / (σ_s(x) · 4/3 π r³)` over the
//! photons within `r`; its bias vanishes as `r` shrinks.
//!
//! Cost: building is O(n log n); a lookup is O(log n + photons found).

use super::kdtree::KdTree;
use super::record::{dither_of, oct_decode, oct_encode, rgbe_decode, rgbe_encode_dithered};
use crate::math::{Rgb, Vec3};
use crate::medium::PhaseFunction;

/// A photon stored in a medium.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct VolumePhoton {
    pub pos: [f32; 3],
    power: [u8; 4],
    dir: u16,
    depth: u16,
}

impl VolumePhoton {
    /// Packs a photon scattered at `pos`, arriving from direction `wi` (unit, pointing back
    /// along its path), with `power`, after `depth` segments from the light.
    pub fn new(pos: Vec3, power: Rgb, wi: Vec3, depth: u32) -> VolumePhoton {
        let (dx, dy) = oct_encode(wi, 8);
        VolumePhoton {
            pos: pos.to_array(),
            power: rgbe_encode_dithered(power, dither_of(pos)),
            dir: (dx << 8) | dy,
            depth: depth.clamp(1, super::record::MAX_RECORDED_DEPTH) as u16,
        }
    }

    /// Segments from the light to where the photon scattered.
    #[inline]
    pub fn depth(&self) -> u32 {
        self.depth as u32
    }

    /// Position.
    #[inline]
    pub fn position(&self) -> Vec3 {
        Vec3::from_array(self.pos)
    }

    /// Power carried.
    #[inline]
    pub fn power(&self) -> Rgb {
        rgbe_decode(self.power)
    }

    /// Unit direction towards where the photon came from.
    #[inline]
    pub fn direction(&self) -> Vec3 {
        oct_decode((self.dir >> 8) & 0xff, self.dir & 0xff, 8)
    }
}

/// Volume photons in a kd-tree.
#[derive(Clone, Debug, Default)]
pub struct VolumeMap {
    tree: Option<KdTree>,
    photons: Vec<VolumePhoton>,
}

impl VolumeMap {
    /// Builds the map. Cost: O(n log n).
    pub fn new(photons: Vec<VolumePhoton>) -> VolumeMap {
        if photons.is_empty() {
            return VolumeMap::default();
        }
        let positions: Vec<Vec3> = photons.iter().map(|p| p.position()).collect();
        let (tree, perm) = KdTree::build(&positions);
        let photons = perm.iter().map(|&i| photons[i as usize]).collect();
        VolumeMap { tree: Some(tree), photons }
    }

    /// Photons stored.
    pub fn len(&self) -> usize {
        self.photons.len()
    }

    /// True when nothing is stored.
    pub fn is_empty(&self) -> bool {
        self.photons.is_empty()
    }

    /// Bytes held.
    pub fn memory(&self) -> usize {
        self.photons.len() * std::mem::size_of::<VolumePhoton>() + self.tree.as_ref().map_or(0, |t| t.memory())
    }

    /// The distance from `x` to its `k`-th nearest photon if that is below `r_max`, else
    /// `r_max`. Cost: one k-nearest query.
    pub fn local_radius(&self, x: Vec3, k: usize, r_max: f32) -> f32 {
        let Some(tree) = &self.tree else { return r_max };
        let mut knn = super::kdtree::KnnResult::new();
        tree.knn(x, k, r_max, &mut knn);
        if knn.len() >= k { knn.radius2.sqrt().min(r_max) } else { r_max }
    }

    /// `Σ p(ω_i → ω_o) Φ_i` over the photons within `r` of `x` at most `max_depth` segments
    /// from the light, for a ray travelling along `d` (so `ω_o = −d`), and how many there were.
    /// Divide by `σ_s(x) · 4/3 π r³` for the in-scattered radiance. Cost: one fixed-radius
    /// kd-tree query.
    pub fn gather(&self, x: Vec3, d: Vec3, r: f32, max_depth: u32, phase: &PhaseFunction) -> (Rgb, u32) {
        let Some(tree) = &self.tree else { return (Rgb::BLACK, 0) };
        let mut sum = Rgb::BLACK;
        let mut n = 0;
        tree.within(x, r, |i, _| {
            let ph = &self.photons[i];
            if ph.depth() > max_depth {
                return;
            }
            sum += ph.power() * phase.eval(d, ph.direction());
            n += 1;
        });
        (sum, n)
    }
}

impl VolumeMap {
    /// The beam radiance estimate's sum (Jarosz, Zwicker & Jensen 2008) for a ray `o + t·d`
    /// (`d` unit), `t ∈ [0, t1]` (`t1` may be infinite), through a homogeneous medium of
    /// extinction `sigma_t`: `Σ e^{−σ_t t_i} p(ω_i → −d) Φ_i / inside(t_i)` over the photons
    /// within `r` of the segment (`t_i` the parameter of a photon's closest point) at most
    /// `max_depth` segments from the light, and their count; `inside(t, x)` is, for a photon at
    /// `x`, the fraction of the disc across the segment at `t` where photons can lie (1 but near
    /// a surface), or 0 for a photon on the far side of a surface the estimate stops at. Divided by
    /// `π r²` it is the radiance scattered into the ray along the segment. Cost: one kd-tree
    /// segment query.
    #[allow(clippy::too_many_arguments)]
    pub fn gather_beam(
        &self,
        o: Vec3,
        d: Vec3,
        t1: f32,
        r: f32,
        max_depth: u32,
        sigma_t: Rgb,
        phase: &PhaseFunction,
        inside: impl Fn(f32, Vec3) -> f32,
    ) -> (Rgb, u32) {
        let Some(tree) = &self.tree else { return (Rgb::BLACK, 0) };
        let mut sum = Rgb::BLACK;
        let mut n = 0;
        tree.along_segment(o, d, 0.0, t1, r, |i, t, _| {
            let ph = &self.photons[i];
            if ph.depth() > max_depth {
                return;
            }
            let f = inside(t, ph.position());
            if !(f > 0.0) {
                return;
            }
            sum +=
                ph.power() * crate::medium::tracking::exp_attenuation(sigma_t, t) * (phase.eval(d, ph.direction()) / f);
            n += 1;
        });
        (sum, n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn record_round_trips_and_is_small() {
        assert_eq!(std::mem::size_of::<VolumePhoton>(), 20);
        let wi = Vec3::new(0.3, -0.5, 0.8).normalize();
        let p = VolumePhoton::new(Vec3::new(1.0, 2.0, 3.0), Rgb::new(0.5, 0.25, 0.125), wi, 7);
        assert_eq!(p.position(), Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(p.depth(), 7);
        assert!((p.direction() - wi).length() < 0.02);
        let c = p.power();
        assert!((c.r - 0.5).abs() < 0.01 && (c.g - 0.25).abs() < 0.01 && (c.b - 0.125).abs() < 0.01);
    }

    /// Photons spread uniformly through a unit cube with total power Φ and isotropic phase:
    /// the estimate at the centre is `Φ · 1/(4π)` per unit volume, found with any radius.
    #[test]
    fn gather_estimates_the_density_of_a_uniform_cloud() {
        let n = 200_000;
        let mut photons = Vec::with_capacity(n);
        let mut s = crate::sampler::Sampler::new(crate::sampler::SamplerKind::Independent, 3);
        s.start(0, 0);
        for _ in 0..n {
            let p = Vec3::new(s.next_1d(), s.next_1d(), s.next_1d());
            photons.push(VolumePhoton::new(p, Rgb::splat(1.0 / n as f32), Vec3::Z, 2));
        }
        let map = VolumeMap::new(photons);
        for r in [0.05f32, 0.1, 0.2] {
            let (sum, found) = map.gather(Vec3::splat(0.5), Vec3::X, r, u32::MAX, &PhaseFunction::Isotropic);
            // photons deeper than the limit do not count
            assert_eq!(map.gather(Vec3::splat(0.5), Vec3::X, r, 1, &PhaseFunction::Isotropic).1, 0);
            let v = 4.0 / 3.0 * std::f32::consts::PI * r * r * r;
            let est = sum.r / v;
            let want = 1.0 / (4.0 * std::f32::consts::PI);
            let rel_se = 1.0 / (found as f32).sqrt();
            assert!((est / want - 1.0).abs() < 4.0 * rel_se + 0.01, "r {r}: {est} vs {want} ({found} photons)");
        }
    }
}
