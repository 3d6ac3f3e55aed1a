//! Random and quasi-random sample generators.
//!
//! A [`Sampler`] is restarted for every (pixel, sample index) or (photon index) pair, from a
//! hash of that pair and the render seed, so each sample's numbers never depend on which thread
//! drew it or in what order: the same seed gives the same image at any thread count.
//!
//! Two kinds exist: [`SamplerKind::Independent`] (PCG32 streams) and [`SamplerKind::Sobol`], a
//! padded 2D Sobol sequence with hash-based Owen scrambling (Burley, "Practical Hash-based Owen
//! Scrambling", JCGT 2020). Each `next_2d` call draws from its own, independently shuffled and
//! scrambled (0,2)-sequence, so every pair of dimensions is stratified for power-of-two counts.

use crate::math::Vec2;

/// PCG32 (O'Neill): 64-bit state, 32-bit output, selectable stream. Cost: one multiply-add.
#[derive(Clone, Debug)]
pub struct Pcg32 {
    state: u64,
    inc: u64,
}

impl Pcg32 {
    const MULT: u64 = 6364136223846793005;

    /// A generator for `seed` on stream `stream`.
    pub fn new(seed: u64, stream: u64) -> Pcg32 {
        let mut r = Pcg32 { state: 0, inc: (stream << 1) | 1 };
        r.next_u32();
        r.state = r.state.wrapping_add(seed);
        r.next_u32();
        r
    }

    /// Next 32 uniformly distributed bits.
    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old.wrapping_mul(Self::MULT).wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// 64 uniformly distributed bits (two draws).
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        ((self.next_u32() as u64) << 32) | self.next_u32() as u64
    }

    /// Uniform float in `[0, 1)`.
    #[inline]
    pub fn next_f32(&mut self) -> f32 {
        u32_to_unit(self.next_u32())
    }

    /// Uniform point in `[0, 1)²`.
    #[inline]
    pub fn next_vec2(&mut self) -> Vec2 {
        let x = self.next_f32();
        Vec2::new(x, self.next_f32())
    }
}

/// Maps 32 random bits to a float in `[0, 1)` (the top 24 bits, so 1.0 is never produced).
#[inline]
pub fn u32_to_unit(x: u32) -> f32 {
    (x >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// A 64-bit finaliser (MurmurHash3's fmix64): a cheap, well-mixed hash.
#[inline]
pub fn mix64(mut k: u64) -> u64 {
    k ^= k >> 33;
    k = k.wrapping_mul(0xff51afd7ed558ccd);
    k ^= k >> 33;
    k = k.wrapping_mul(0xc4ceb9fe1a85ec53);
    k ^= k >> 33;
    k
}

/// Hashes several words into one.
#[inline]
pub fn hash_words(words: &[u64]) -> u64 {
    let mut h = 0x243f6a8885a308d3u64;
    for &w in words {
        h = mix64(h ^ w.wrapping_add(0x9e3779b97f4a7c15).wrapping_add(h << 6).wrapping_add(h >> 2));
    }
    h
}

/// Which sequence a [`Sampler`] draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SamplerKind {
    /// Independent uniform numbers (Mitsuba's `independent`).
    Independent,
    /// Owen-scrambled Sobol points (for `ldsampler`, `stratified`, `multijitter`, `orthogonal`).
    Sobol,
}

/// A sample generator restarted per (stream, sample index). Cost per number: a few integer
/// operations (Sobol: one 32-step XOR loop over set bits plus two hashes).
#[derive(Clone, Debug)]
pub struct Sampler {
    kind: SamplerKind,
    seed: u64,
    stream_hash: u64,
    index: u32,
    dimension: u32,
    rng: Pcg32,
}

impl Sampler {
    /// A sampler for render seed `seed`; call [`Sampler::start`] before drawing.
    pub fn new(kind: SamplerKind, seed: u64) -> Sampler {
        Sampler { kind, seed, stream_hash: 0, index: 0, dimension: 0, rng: Pcg32::new(seed, 0) }
    }

    /// The sequence this sampler draws.
    pub fn kind(&self) -> SamplerKind {
        self.kind
    }

    /// Restarts at sample `index` of stream `stream` (a pixel's linear index, or a photon pass).
    #[inline]
    pub fn start(&mut self, stream: u64, index: u32) {
        self.stream_hash = hash_words(&[self.seed, stream]);
        self.index = index;
        self.dimension = 0;
        if self.kind == SamplerKind::Independent {
            self.rng = Pcg32::new(hash_words(&[self.stream_hash, index as u64]), self.stream_hash);
        }
    }

    /// A random key of the current stream (a pixel, for a render seed), the same for every
    /// sample index: for choices made once per pixel over a whole render. A hash of the seed
    /// and the stream, independent of the numbers the samples draw.
    #[inline]
    pub fn stream_key(&self) -> u64 {
        mix64(self.stream_hash ^ 0x94d0_49bb_1331_11eb)
    }

    /// Next uniform number in `[0, 1)`.
    #[inline]
    pub fn next_1d(&mut self) -> f32 {
        match self.kind {
            SamplerKind::Independent => self.rng.next_f32(),
            SamplerKind::Sobol => {
                let dim_seed = self.dimension_seed();
                let i = nested_uniform_scramble(self.index, dim_seed as u32);
                u32_to_unit(nested_uniform_scramble(sobol_bits(i, 0), (dim_seed >> 32) as u32))
            }
        }
    }

    /// Next uniform point in `[0, 1)²`. The independent sampler's two draws are made in line,
    /// the Sobol point in a call (its scrambling is too long to inline at every use).
    #[inline(always)]
    pub fn next_2d(&mut self) -> Vec2 {
        match self.kind {
            SamplerKind::Independent => self.rng.next_vec2(),
            SamplerKind::Sobol => self.next_2d_sobol(),
        }
    }

    #[inline(never)]
    fn next_2d_sobol(&mut self) -> Vec2 {
        let dim_seed = self.dimension_seed();
        let i = nested_uniform_scramble(self.index, dim_seed as u32);
        let s = mix64(dim_seed);
        let x = nested_uniform_scramble(sobol_bits(i, 0), s as u32);
        let y = nested_uniform_scramble(sobol_bits(i, 1), (s >> 32) as u32);
        Vec2::new(u32_to_unit(x), u32_to_unit(y))
    }

    /// Next uniform 64-bit integer, for discrete choices among more items than a 24-bit float
    /// resolves (a mesh's triangles). The Sobol sampler's high 32 bits are a scrambled Sobol
    /// coordinate (stratified like [`Sampler::next_1d`]), the low 32 bits a hash.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        match self.kind {
            SamplerKind::Independent => self.rng.next_u64(),
            SamplerKind::Sobol => {
                let dim_seed = self.dimension_seed();
                let i = nested_uniform_scramble(self.index, dim_seed as u32);
                let hi = nested_uniform_scramble(sobol_bits(i, 0), (dim_seed >> 32) as u32);
                let lo = mix64(dim_seed ^ self.index as u64) as u32;
                ((hi as u64) << 32) | lo as u64
            }
        }
    }

    #[inline]
    fn dimension_seed(&mut self) -> u64 {
        let d = self.dimension;
        self.dimension += 1;
        mix64(self.stream_hash ^ (d as u64).wrapping_mul(0x9e3779b97f4a7c15))
    }
}

/// Direction numbers of the first two Sobol dimensions (van der Corput, then x^2+x+1 with
/// m = 1). Further dimensions are not needed: the sampler pads pairs by scrambling.
const SOBOL_DIRECTIONS: [[u32; 32]; 2] = sobol_directions();

const fn sobol_directions() -> [[u32; 32]; 2] {
    let mut dirs = [[0u32; 32]; 2];
    let mut k = 0;
    while k < 32 {
        dirs[0][k] = 1u32 << (31 - k);
        k += 1;
    }
    // Dimension 2 of Joe & Kuo: degree s = 1, a = 0, m_1 = 1: v_k = v_{k-1} ^ (v_{k-1} >> 1).
    dirs[1][0] = 1u32 << 31;
    let mut k = 1;
    while k < 32 {
        dirs[1][k] = dirs[1][k - 1] ^ (dirs[1][k - 1] >> 1);
        k += 1;
    }
    dirs
}

/// XORs of dimension 1's direction numbers for every byte value of each of the index's four
/// bytes: a coordinate is four table lookups instead of a loop over 32 bits.
const SOBOL_DIM1_BYTES: [[u32; 256]; 4] = sobol_byte_tables();

const fn sobol_byte_tables() -> [[u32; 256]; 4] {
    let mut t = [[0u32; 256]; 4];
    let mut b = 0;
    while b < 4 {
        let mut v = 0;
        while v < 256 {
            let mut x = 0u32;
            let mut k = 0;
            while k < 8 {
                if (v >> k) & 1 != 0 {
                    x ^= SOBOL_DIRECTIONS[1][8 * b + k];
                }
                k += 1;
            }
            t[b][v] = x;
            v += 1;
        }
        b += 1;
    }
    t
}

/// The `index`-th Sobol point's coordinate in dimension `dim` (0 or 1), as 32 fixed-point bits.
/// Dimension 0 is the van der Corput sequence: the index with its bits reversed.
#[inline]
fn sobol_bits(index: u32, dim: usize) -> u32 {
    if dim == 0 {
        return index.reverse_bits();
    }
    let t = &SOBOL_DIM1_BYTES;
    t[0][(index & 0xff) as usize]
        ^ t[1][((index >> 8) & 0xff) as usize]
        ^ t[2][((index >> 16) & 0xff) as usize]
        ^ t[3][(index >> 24) as usize]
}

/// An Owen scramble by hashing: a Laine-Karras style permutation on reversed bits, with the
/// constants of Vegdahl's improved hash.
#[inline]
fn nested_uniform_scramble(x: u32, seed: u32) -> u32 {
    let mut v = x.reverse_bits();
    v = v.wrapping_add(seed);
    v ^= v.wrapping_mul(0x6c50b47c);
    v ^= v.wrapping_mul(0xb82f1e52);
    v ^= v.wrapping_mul(0xc7afe638);
    v ^= v.wrapping_mul(0x8d22f6e6);
    v.reverse_bits()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pcg_is_deterministic_and_uniform() {
        let mut a = Pcg32::new(42, 54);
        let mut b = Pcg32::new(42, 54);
        let mut sum = 0.0f64;
        for _ in 0..100_000 {
            let x = a.next_f32();
            assert_eq!(x, b.next_f32());
            assert!((0.0..1.0).contains(&x));
            sum += x as f64;
        }
        assert!((sum / 100_000.0 - 0.5).abs() < 0.005);
    }

    #[test]
    fn sobol_2d_is_stratified() {
        // 256 points of one scrambled (0,2)-sequence fall one per cell of a 16×16 grid and one
        // per cell of every elementary interval shape (here 256×1 and 1×256).
        let mut s = Sampler::new(SamplerKind::Sobol, 3);
        let mut grid = [0u32; 256];
        let mut cols = [0u32; 256];
        for i in 0..256 {
            s.start(17, i);
            let p = s.next_2d();
            grid[(p.y * 16.0) as usize * 16 + (p.x * 16.0) as usize] += 1;
            cols[(p.x * 256.0) as usize] += 1;
        }
        assert!(grid.iter().all(|&c| c == 1), "{grid:?}");
        assert!(cols.iter().all(|&c| c == 1));
    }

    #[test]
    fn fast_sobol_matches_the_definition() {
        for i in [0u32, 1, 2, 3, 255, 256, 12345, 1 << 20, u32::MAX] {
            for (dim, dirs) in SOBOL_DIRECTIONS.iter().enumerate() {
                let x = dirs.iter().enumerate().filter(|(k, _)| (i >> k) & 1 != 0).fold(0u32, |x, (_, d)| x ^ d);
                assert_eq!(sobol_bits(i, dim), x, "index {i} dim {dim}");
            }
        }
    }

    #[test]
    fn sobol_dimensions_are_decorrelated() {
        // Consecutive 2D draws of the same sample must not repeat each other.
        let mut s = Sampler::new(SamplerKind::Sobol, 9);
        let mut same = 0;
        for i in 0..64 {
            s.start(5, i);
            let a = s.next_2d();
            let b = s.next_2d();
            if (a - b).length() < 1e-6 {
                same += 1;
            }
        }
        assert_eq!(same, 0);
    }

    #[test]
    fn streams_differ_and_repeat() {
        for kind in [SamplerKind::Independent, SamplerKind::Sobol] {
            let mut s = Sampler::new(kind, 1);
            s.start(10, 3);
            let a = (s.next_1d(), s.next_2d());
            s.start(11, 3);
            let b = (s.next_1d(), s.next_2d());
            s.start(10, 3);
            let c = (s.next_1d(), s.next_2d());
            assert_ne!(a, b);
            assert_eq!(a, c);
        }
    }
}
