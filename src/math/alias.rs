//! Walker's alias method (Vose's construction): picks one of `n` items with probability
//! proportional to its weight in O(1), exactly for any `n`, from one 64-bit uniform. Used to
//! pick a mesh's triangles by area, where a CDF of `f32`s (or a 24-bit random float) can no
//! longer tell millions of triangles apart. Build: O(n); memory: 8 bytes an item.

/// An alias table over weights.
#[derive(Clone, Debug, Default)]
pub struct AliasTable {
    /// Per slot: the probability (scaled by `n`) of keeping the slot rather than its alias.
    keep: Vec<f32>,
    alias: Vec<u32>,
    total: f64,
}

impl AliasTable {
    /// A table proportional to `weights` (negative or non-finite weights count as zero; all
    /// zero gives the uniform distribution).
    pub fn new(weights: impl ExactSizeIterator<Item = f64>) -> AliasTable {
        let n = weights.len();
        let mut scaled: Vec<f64> = weights.map(|w| if w.is_finite() && w > 0.0 { w } else { 0.0 }).collect();
        let total: f64 = scaled.iter().sum();
        if n == 0 {
            return AliasTable::default();
        }
        if total > 0.0 {
            let k = n as f64 / total;
            scaled.iter_mut().for_each(|w| *w *= k);
        } else {
            scaled.fill(1.0);
        }
        let mut keep = vec![1.0f32; n];
        let mut alias: Vec<u32> = (0..n as u32).collect();
        let (mut small, mut large): (Vec<u32>, Vec<u32>) = (Vec::new(), Vec::new());
        for (i, &w) in scaled.iter().enumerate() {
            if w < 1.0 { small.push(i as u32) } else { large.push(i as u32) }
        }
        while let (Some(&s), Some(&l)) = (small.last(), large.last()) {
            small.pop();
            keep[s as usize] = scaled[s as usize] as f32;
            alias[s as usize] = l;
            scaled[l as usize] -= 1.0 - scaled[s as usize];
            if scaled[l as usize] < 1.0 {
                large.pop();
                small.push(l);
            }
        }
        // what is left holds (up to rounding) exactly one slot's worth each
        for i in small.into_iter().chain(large) {
            keep[i as usize] = 1.0;
        }
        AliasTable { keep, alias, total }
    }

    /// Number of items.
    pub fn len(&self) -> usize {
        self.keep.len()
    }

    /// True when there are no items.
    pub fn is_empty(&self) -> bool {
        self.keep.is_empty()
    }

    /// Sum of the (cleaned) weights.
    pub fn total(&self) -> f64 {
        self.total
    }

    /// Picks an item with a 64-bit uniform: its high bits choose a slot (`⌊u·n / 2⁶⁴⌋`, exact
    /// to one part in 2⁶⁴/n), the rest decide between the slot and its alias.
    #[inline]
    pub fn sample(&self, u: u64) -> usize {
        let n = self.keep.len();
        debug_assert!(n > 0);
        let x = u as u128 * n as u128;
        let slot = ((x >> 64) as usize).min(n - 1);
        let coin = (x as u64 >> 40) as f32 * (1.0 / 16_777_216.0);
        if coin < self.keep[slot] { slot } else { self.alias[slot] as usize }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn probabilities_are_exact() {
        // the table's implied probabilities, summed over slots, are the weights'
        let w = [1.0, 0.0, 3.0, 4.0, 0.5, 7.5];
        let t = AliasTable::new(w.iter().copied());
        let n = w.len();
        let mut p = vec![0.0f64; n];
        for s in 0..n {
            p[s] += t.keep[s] as f64 / n as f64;
            p[t.alias[s] as usize] += (1.0 - t.keep[s] as f64) / n as f64;
        }
        let total: f64 = w.iter().sum();
        for i in 0..n {
            assert!((p[i] - w[i] / total).abs() < 1e-6, "{i}: {} vs {}", p[i], w[i] / total);
        }
    }

    #[test]
    fn millions_of_equal_items_are_picked_evenly() {
        // 3 000 001 equal weights: every slot must be reachable and evenly used; a 24-bit float
        // pick gives some items 5 values of 2²⁴ and others 6 (a 20 % difference)
        let n = 3_000_001usize;
        let t = AliasTable::new((0..n).map(|_| 1.0));
        let mut rng = crate::sampler::Pcg32::new(1, 1);
        let mut counts = vec![0u16; n];
        for _ in 0..n * 8 {
            let u = rng.next_u64();
            counts[t.sample(u)] += 1;
        }
        let mean = 8.0;
        let var = counts.iter().map(|&c| (c as f64 - mean).powi(2)).sum::<f64>() / n as f64;
        // Poisson counts: variance equals the mean
        assert!((var / mean - 1.0).abs() < 0.02, "variance/mean {}", var / mean);
    }

    #[test]
    fn zero_weights_are_never_picked() {
        let t = AliasTable::new([0.0, 2.0, 0.0, f64::NAN, 1.0].into_iter());
        let mut rng = crate::sampler::Pcg32::new(2, 2);
        for _ in 0..100_000 {
            let u = rng.next_u64();
            let i = t.sample(u);
            assert!(i == 1 || i == 4, "{i}");
        }
        let uniform = AliasTable::new([0.0, 0.0].into_iter());
        assert_eq!(uniform.sample(u64::MAX), 1);
    }
}
