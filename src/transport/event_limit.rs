//! The one limit on the length of a path, for pathological geometry only.
//!
//! Every path loop (camera paths of every integrator, gather rays, light paths, photons,
//! shadow rays crossing null boundaries) ends by Russian roulette or `max_depth`. Roulette
//! survives with at most 0.95 per bounce on camera paths (from `rr_depth`) and, for photons,
//! with the sample's albedo and at most [`PHOTON_SURVIVAL`] per surface bounce and
//! [`PHOTON_SURVIVAL_IN_MEDIA`] per scattering event in a medium from [`FREE_PHOTON_EVENTS`]
//! on, so the chance that a path has [`EVENT_LIMIT`] events is below `0.999^65504 ≈ 3·10⁻²⁹`. Only a path that roulette never sees can get there: a ray that
//! crosses null boundaries or thin sheets without end, because degenerate geometry returns it
//! to the same surface. Such a path is cut at the limit and counted ([`record_cut`]); the
//! count reaches the render's output and its notes, so the answer never changes silently.
//!
//! The count is kept per thread. Each unit of parallel work (a tile, a photon batch, a row)
//! runs inside [`counting_cuts`], and the parallel section hands the sum of its units' counts
//! to the thread that waits for it ([`deposit`]), so a render's count rises to the thread that
//! started it, and concurrent renders on a shared pool (whose threads may run each other's
//! units while they wait) keep their own counts. Cost: one thread-local add per cut path.

use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

/// Most events (bounces, scattering in media, null-boundary and thin-sheet crossings, shadow
/// ray crossings) one path loop may take: a camera path, each of its gather rays or splits, a
/// light path, a photon, a shadow ray.
pub const EVENT_LIMIT: u32 = 1 << 16;

/// Photon events before which roulette uses the sample's albedo alone (so ordinary photons keep
/// Jensen's constant power).
pub const FREE_PHOTON_EVENTS: u32 = 32;

/// Most a photon survives roulette with per surface bounce from [`FREE_PHOTON_EVENTS`] on: a
/// closed box of mirrors or white walls would otherwise trace one photon for ever. A hundred
/// more bounces on average: light that needs more than 32 bounces between surfaces is a hall of
/// mirrors, rare and dim.
pub const PHOTON_SURVIVAL: f32 = 0.99;

/// Most a photon survives roulette with per scattering event in a medium from
/// [`FREE_PHOTON_EVENTS`] on: a medium of albedo 1 would otherwise keep one photon for ever.
/// Closer to one than at surfaces, because media that barely absorb (whole milk's albedo is
/// 0.9996, a cloud's more) carry their light by photons that scatter thousands of times, which
/// must keep weights near one: a lower cap would leave that light to a few photons of large
/// weight.
pub const PHOTON_SURVIVAL_IN_MEDIA: f32 = 0.999;

thread_local! {
    static CUTS: Cell<u64> = const { Cell::new(0) };
}

/// Counts a path cut at [`EVENT_LIMIT`] on this thread.
#[inline]
pub fn record_cut() {
    CUTS.with(|c| c.set(c.get() + 1));
}

/// This thread's paths cut since the last call, resetting the count.
#[inline]
pub fn take_cuts() -> u64 {
    CUTS.with(|c| c.replace(0))
}

/// This thread's paths cut since the last [`take_cuts`], leaving the count as it is (for a
/// render state taken in the middle of a render).
#[inline]
pub fn peek_cuts() -> u64 {
    CUTS.with(|c| c.get())
}

/// Adds `cuts` counted elsewhere (by the units of a parallel section) to this thread's count.
#[inline]
pub fn deposit(cuts: u64) {
    CUTS.with(|c| c.set(c.get() + cuts));
}

/// Runs `work` and returns its result with the paths it cut (on this thread, or deposited on
/// it), leaving the thread's count as it was before.
#[inline]
pub fn counting_cuts<T>(work: impl FnOnce() -> T) -> (T, u64) {
    let before = take_cuts();
    let out = work();
    let cuts = take_cuts();
    CUTS.with(|c| c.set(before));
    (out, cuts)
}

/// The cuts of a parallel section's units of work, handed to the thread that waits for the
/// section when it ends.
#[derive(Debug, Default)]
pub struct SectionCuts(AtomicU64);

impl SectionCuts {
    /// A section that has cut nothing yet.
    pub fn new() -> SectionCuts {
        SectionCuts(AtomicU64::new(0))
    }

    /// Runs one unit of the section (on any thread), counting the paths it cuts.
    #[inline]
    pub fn unit<T>(&self, work: impl FnOnce() -> T) -> T {
        let (out, cuts) = counting_cuts(work);
        if cuts > 0 {
            self.0.fetch_add(cuts, Ordering::Relaxed);
        }
        out
    }

    /// Ends the section: its cuts join the count of this thread (the one that waited for it).
    pub fn finish(self) {
        deposit(self.0.into_inner());
    }
}

/// The note a render with `cuts` cut paths carries, or `None` when none were.
pub fn note(cuts: u64) -> Option<String> {
    (cuts > 0).then(|| {
        format!(
            "{cuts} paths reached the safety limit of {EVENT_LIMIT} events and were cut there (degenerate geometry, such \
             as a ray caught between coincident null surfaces, or an rr_depth beyond the limit): their light beyond it is \
             missing from the image"
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cuts_are_counted_per_work_unit() {
        record_cut();
        let ((), inner) = counting_cuts(|| {
            record_cut();
            record_cut();
        });
        assert_eq!(inner, 2);
        // the count from before the unit is kept
        assert_eq!(take_cuts(), 1);
        assert_eq!(take_cuts(), 0);
        assert_eq!(note(0), None);
        assert!(note(3).unwrap().starts_with("3 paths"));
    }

    #[test]
    fn roulette_makes_the_limit_unreachable() {
        let p = (PHOTON_SURVIVAL.max(PHOTON_SURVIVAL_IN_MEDIA) as f64).powi((EVENT_LIMIT - FREE_PHOTON_EVENTS) as i32);
        assert!(p < 1e-28, "{p}");
    }
}
