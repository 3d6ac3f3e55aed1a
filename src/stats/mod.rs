//! Statistical checks of sampling routines: Pearson's chi-square goodness-of-fit test.
//!
//! Every warp and BSDF sampler in the crate is tested with these, as pbrt-v4 and Mitsuba 3 do:
//! draw many samples, histogram them, and compare the counts with the integral of the
//! sampler's claimed density over each bin.

pub mod chi2;
