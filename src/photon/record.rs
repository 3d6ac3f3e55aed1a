//! The compact photon record: 28 bytes (Jensen's 20, plus an exact light-path depth and the
//! surface it landed on).
//!
//! | field | bytes | encoding |
//! |---|---|---|
//! | position | 12 | three `f32` |
//! | power | 4 | Ward's RGBE (8-bit mantissas, shared exponent), dithered so that it is unbiased |
//! | incoming direction | 2 | octahedral map, 8 + 8 bits (≈ 0.7° error) |
//! | surface normal | 2 | octahedral map, 8 + 8 bits |
//! | depth | 2 | segments from the light, up to 65 535 |
//! | (padding) | 2 | |
//! | surface | 4 | the surface the photon landed on ([`crate::geometry::SurfaceInteraction::surface_id`]), in full: a tag of fewer bits would let two surfaces of a large scene pass for one in the normal test |
//!
//! The depth lets lookups honour `max_depth` exactly: photon tracing stops paths at
//! `max_depth − 1` segments, and unbounded paths end by roulette (at most 65 536 events, see
//! [`crate::transport::event_limit`]), so a depth past the record's limit only occurs where
//! `max_depth` is unlimited or beyond it.

use crate::math::{Rgb, Vec2, Vec3};

/// A photon as stored in a photon map.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct Photon {
    pub pos: [f32; 3],
    power: [u8; 4],
    dir: u16,
    normal: u16,
    depth: u16,
    shape: u32,
}

/// Bound on the cosine error of a stored direction or normal against the true one's
/// perpendiculars (the 8-bit octahedral codes' angular error is below 0.7°, sin 0.7° ≈ 0.012):
/// a sign test of a stored normal against a direction at right angles to the true normal
/// (a wall against the floor it meets) must allow this much, or quantisation decides it.
pub const NORMAL_TOLERANCE: f32 = 0.02;

/// The greatest depth a record holds; deeper photons read as this (photon tracing never goes
/// that deep).
pub const MAX_RECORDED_DEPTH: u32 = u16::MAX as u32;

impl Photon {
    /// Packs a photon arriving at `pos` from direction `wi` (unit, pointing back along the
    /// photon's path) on shape `shape`'s surface with unit normal `n`, carrying `power`, after
    /// `depth` segments from the light.
    pub fn new(pos: Vec3, power: Rgb, wi: Vec3, n: Vec3, depth: u32, shape: u32) -> Photon {
        let (nx, ny) = oct_encode(n, 8);
        let (dx, dy) = oct_encode(wi, 8);
        Photon {
            pos: pos.to_array(),
            power: rgbe_encode_dithered(power, dither_of(pos)),
            dir: (dx << 8) | dy,
            normal: (nx << 8) | ny,
            depth: depth.clamp(1, MAX_RECORDED_DEPTH) as u16,
            shape,
        }
    }

    /// Bytes [`Photon::encode`] writes.
    pub(crate) const ENCODED: usize = 26;

    /// Appends the record exactly (26 bytes), for sending photon maps to other machines.
    pub(crate) fn encode(&self, b: &mut Vec<u8>) {
        for v in self.pos {
            b.extend_from_slice(&v.to_le_bytes());
        }
        b.extend_from_slice(&self.power);
        for v in [self.dir, self.normal, self.depth] {
            b.extend_from_slice(&v.to_le_bytes());
        }
        b.extend_from_slice(&self.shape.to_le_bytes());
    }

    /// Reads a record [`Photon::encode`] wrote.
    pub(crate) fn decode(r: &mut crate::wire::Reader) -> Result<Photon, String> {
        let s = r.take(Self::ENCODED)?;
        let f = |i: usize| f32::from_le_bytes([s[i], s[i + 1], s[i + 2], s[i + 3]]);
        let h = |i: usize| u16::from_le_bytes([s[i], s[i + 1]]);
        Ok(Photon {
            pos: [f(0), f(4), f(8)],
            power: [s[12], s[13], s[14], s[15]],
            dir: h(16),
            normal: h(18),
            depth: h(20),
            shape: u32::from_le_bytes([s[22], s[23], s[24], s[25]]),
        })
    }

    /// Position.
    #[inline]
    pub fn position(&self) -> Vec3 {
        Vec3::from_array(self.pos)
    }

    /// Power (flux) carried.
    #[inline]
    pub fn power(&self) -> Rgb {
        rgbe_decode(self.power)
    }

    /// Unit direction towards where the photon came from.
    #[inline]
    pub fn direction(&self) -> Vec3 {
        oct_decode((self.dir >> 8) & 0xff, self.dir & 0xff, 8)
    }

    /// Unit surface normal on the side the photon arrived from.
    #[inline]
    pub fn normal(&self) -> Vec3 {
        self.normal_unnormalised().normalize_or_zero()
    }

    /// The normal's direction, not normalised (cheaper, for sign and angle tests).
    #[inline]
    pub fn normal_unnormalised(&self) -> Vec3 {
        oct_point((self.normal >> 8) & 0xff, self.normal & 0xff, 8)
    }

    /// The incoming direction, not normalised (for sign tests).
    #[inline]
    pub fn direction_unnormalised(&self) -> Vec3 {
        oct_point((self.dir >> 8) & 0xff, self.dir & 0xff, 8)
    }

    /// Segments travelled from the light (1: direct), saturating at [`MAX_RECORDED_DEPTH`].
    #[inline]
    pub fn depth(&self) -> u32 {
        self.depth as u32
    }

    /// The surface the photon landed on (estimates relax the normal test for photons of the
    /// query's own surface).
    #[inline]
    pub fn shape(&self) -> u32 {
        self.shape
    }

    /// A copy with the power replaced (used to scale by the emitted photon count).
    pub fn with_power(&self, power: Rgb) -> Photon {
        Photon { power: rgbe_encode_dithered(power, dither_of(self.position())), ..*self }
    }
}

/// Three dither offsets in [0, 1) from a hash of the position (deterministic, and uncorrelated
/// between photons).
pub(super) fn dither_of(pos: Vec3) -> [f32; 3] {
    let h = crate::sampler::hash_words(&[
        pos.x.to_bits() as u64 | ((pos.y.to_bits() as u64) << 32),
        pos.z.to_bits() as u64,
    ]);
    [
        (h & 0xfffff) as f32 / 1_048_576.0,
        ((h >> 20) & 0xfffff) as f32 / 1_048_576.0,
        ((h >> 40) & 0xfffff) as f32 / 1_048_576.0,
    ]
}

/// Ward's RGBE: three 8-bit mantissas and a shared 8-bit exponent, each mantissa rounded down
/// after adding its dither offset, so that the decoded value's expectation over the dither is
/// the input. (Photons from one light share a power: undithered rounding would bias them all
/// the same way.) Negative or non-finite channels encode as zero.
pub fn rgbe_encode_dithered(c: Rgb, dither: [f32; 3]) -> [u8; 4] {
    let c = c.map(|v| if v.is_finite() && v > 0.0 { v } else { 0.0 });
    let v = c.max_channel();
    if v < 1e-32 {
        return [0; 4];
    }
    let e = v.log2().floor() as i32 + 1; // v = m · 2^e with m ∈ [0.5, 1)
    let e = e.clamp(-127, 127);
    let scale = 256.0 / 2f32.powi(e);
    let q = |x: f32, u: f32| (x * scale + u).floor().clamp(0.0, 255.0) as u8;
    [q(c.r, dither[0]), q(c.g, dither[1]), q(c.b, dither[2]), (e + 128) as u8]
}

/// RGBE with the dither at the middle of the interval (round to nearest).
pub fn rgbe_encode(c: Rgb) -> [u8; 4] {
    rgbe_encode_dithered(c, [0.5; 3])
}

/// Decodes RGBE.
pub fn rgbe_decode(b: [u8; 4]) -> Rgb {
    if b[3] == 0 {
        return Rgb::BLACK;
    }
    let f = 2f32.powi(b[3] as i32 - 128 - 8);
    Rgb::new(b[0] as f32 * f, b[1] as f32 * f, b[2] as f32 * f)
}

/// Octahedral map of a unit vector to two `bits`-bit integers.
pub fn oct_encode(v: Vec3, bits: u32) -> (u16, u16) {
    let l1 = v.x.abs() + v.y.abs() + v.z.abs();
    let mut p = if l1 > 0.0 && l1.is_finite() { Vec2::new(v.x, v.y) / l1 } else { Vec2::ZERO };
    if v.z < 0.0 {
        p = Vec2::new((1.0 - p.y.abs()) * p.x.signum(), (1.0 - p.x.abs()) * p.y.signum());
    }
    let max = ((1u32 << bits) - 1) as f32;
    let q = |x: f32| (((x.clamp(-1.0, 1.0) + 1.0) * 0.5 * max).round()) as u16;
    (q(p.x), q(p.y))
}

/// Inverse of [`oct_encode`].
pub fn oct_decode(x: u16, y: u16, bits: u32) -> Vec3 {
    oct_point(x, y, bits).normalize_or_zero()
}

/// The point on the octahedron `|x| + |y| + |z| = 1` for an octahedral code: the decoded
/// direction before normalisation.
#[inline]
pub fn oct_point(x: u16, y: u16, bits: u32) -> Vec3 {
    let scale = 2.0 / ((1u32 << bits) - 1) as f32;
    let p = Vec2::new(x as f32 * scale - 1.0, y as f32 * scale - 1.0);
    let z = 1.0 - p.x.abs() - p.y.abs();
    let t = (-z).max(0.0);
    Vec3::new(p.x - t * p.x.signum(), p.y - t * p.y.signum(), z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::Pcg32;

    /// Decoded directions stay within [`NORMAL_TOLERANCE`] of the true ones in cosine against
    /// any perpendicular (checked on axis-aligned normals, which walls and floors have, and on
    /// random ones).
    #[test]
    fn direction_error_is_within_the_tolerance() {
        let mut rng = Pcg32::new(8, 1);
        let mut dirs: Vec<Vec3> = [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z].to_vec();
        dirs.extend((0..100_000).map(|_| crate::math::warp::square_to_uniform_sphere(rng.next_vec2())));
        for v in dirs {
            let (x, y) = oct_encode(v, 8);
            let back = oct_point(x, y, 8);
            // the decoded direction's component off v, relative to its length
            let off = (back - v * back.dot(v)).length() / back.length();
            assert!(off < NORMAL_TOLERANCE, "{v:?} decodes to {back:?} ({off})");
        }
    }

    #[test]
    fn record_is_twenty_eight_bytes() {
        assert_eq!(std::mem::size_of::<Photon>(), 28);
    }

    #[test]
    fn fields_round_trip() {
        let mut rng = Pcg32::new(3, 9);
        for _ in 0..10_000 {
            let wi = crate::math::warp::square_to_uniform_sphere(rng.next_vec2());
            let n = crate::math::warp::square_to_uniform_sphere(rng.next_vec2());
            let power = Rgb::new(rng.next_f32(), rng.next_f32() * 0.1, rng.next_f32() * 3.0) * 1e-4;
            let depth = 1 + (rng.next_u32() % 300);
            let surface = rng.next_u32();
            let p = Photon::new(Vec3::new(1.0, -2.0, 3.5), power, wi, n, depth, surface);
            assert_eq!(p.shape(), surface, "surfaces are kept in full");
            assert_eq!(p.position(), Vec3::new(1.0, -2.0, 3.5));
            assert!(p.direction().dot(wi) > 0.9997, "direction error too large");
            assert!(p.normal().dot(n) > 0.9997, "normal error too large");
            assert_eq!(p.depth(), depth, "depths beyond 15 are kept");
            let back = p.power();
            let m = power.max_channel();
            for c in 0..3 {
                assert!((back[c] - power[c]).abs() <= m / 100.0, "{power:?} → {back:?}");
            }
        }
    }

    #[test]
    fn dithered_rgbe_is_unbiased_for_a_repeated_value() {
        // many photons of the same power, as from one light, at different positions
        let mut rng = Pcg32::new(1, 2);
        let v = Rgb::new(0.7133, 0.2517, 0.01234);
        let mut sum = [0.0f64; 3];
        let n = 200_000;
        for _ in 0..n {
            let p = Photon::new(Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()), v, Vec3::Z, Vec3::Z, 1, 0);
            let d = p.power();
            for c in 0..3 {
                sum[c] += d[c] as f64 / n as f64;
            }
        }
        for c in 0..3 {
            assert!(
                (sum[c] / v[c] as f64 - 1.0).abs() < 2e-4 + 0.002 * (v.max_channel() / v[c]) as f64 / 256.0,
                "channel {c}: {} vs {}",
                sum[c],
                v[c]
            );
        }
        assert_eq!(rgbe_decode(rgbe_encode(Rgb::BLACK)), Rgb::BLACK);
        assert_eq!(rgbe_decode(rgbe_encode(Rgb::new(f32::NAN, -1.0, 0.0))), Rgb::BLACK);
    }
}
