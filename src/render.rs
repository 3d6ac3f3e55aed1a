//! What every integrator's render loop shares: the caller's [`RenderControl`] (progress,
//! cancellation, a look at the image between passes), the [`Budget`] a render fills (samples,
//! seconds, or both), the [`PassPlanner`] that turns a budget into passes, and the
//! [`RenderOutput`]. Nothing here knows a particular integrator; the integrators own their loops
//! ([`crate::integrator`]).

use std::time::{Duration, Instant};

use crate::film::Film;
use crate::resume::{PlannerState, RenderState};

/// How the caller follows and steers a render. `progress` and `cancelled` are called from
/// worker threads; `pass_finished` from the thread that called the render, between passes.
pub trait RenderControl: Sync {
    /// Work done so far in the current stage (`done` of `total` units; `total` 0 when the
    /// stage's length is not known, as in a render with only a time budget).
    fn progress(&self, _stage: Stage, _done: u64, _total: u64) {}
    /// Polled between units of work; returning true stops the render, which keeps the passes
    /// it finished.
    fn cancelled(&self) -> bool {
        false
    }
    /// A pass has been merged into `film`; `status` says what the image holds so far.
    fn pass_finished(&self, _film: &Film, _status: &PassStatus) {}
    /// Asked after each pass (after `pass_finished`): whether to build the render's state for
    /// [`RenderControl::checkpoint`] (which copies the film and the integrator's per-pixel
    /// state, so the default is no).
    fn checkpoint_due(&self) -> bool {
        false
    }
    /// The render's state after the pass just finished, when `checkpoint_due` asked for it (or
    /// after the last finished pass of a render that was stopped, when
    /// `checkpoint_when_stopped` does): a render given it in [`RenderJob::resume`] continues
    /// from here.
    fn checkpoint(&self, _state: RenderState) {}
    /// Whether a render that is stopped ([`RenderControl::cancelled`]) hands its state after
    /// its last finished pass to [`RenderControl::checkpoint`] before it returns.
    fn checkpoint_when_stopped(&self) -> bool {
        false
    }
}

/// Stages reported to [`RenderControl::progress`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// Tracing photons (units: photons stored, or emitted for progressive passes).
    Photons,
    /// Building photon kd-trees (units: trees).
    PhotonTree,
    /// Precomputing irradiance at photon positions (units: points).
    Irradiance,
    /// Rendering the image (units: pixel samples, light paths or iterations, see
    /// [`PassStatus::unit`]).
    Render,
}

impl Stage {
    /// A short label for progress displays.
    pub fn label(&self) -> &'static str {
        match self {
            Stage::Photons => "photons",
            Stage::PhotonTree => "kd-tree",
            Stage::Irradiance => "irradiance",
            Stage::Render => "render",
        }
    }
}

/// What a film holds after a pass.
#[derive(Clone, Debug)]
pub struct PassStatus {
    /// Passes merged so far.
    pub passes: u32,
    /// Samples per pixel (or iterations, or light paths per pixel) the image holds.
    pub samples: u32,
    /// What `samples` counts: "spp", "iterations" or "light paths per pixel".
    pub unit: &'static str,
    /// Photons traced so far (0 for integrators without photons).
    pub photons: u64,
    /// Time since the render started.
    pub elapsed: Duration,
}

/// A control that reports nothing and never cancels.
pub struct Silent;
impl RenderControl for Silent {}

/// How much a render may do: samples per pixel (iterations, for progressive integrators),
/// seconds, or both (whichever is reached first ends it). With neither, the scene's sample
/// count applies (see [`Budget::or_samples`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Budget {
    pub samples: Option<u32>,
    pub time: Option<Duration>,
}

impl Budget {
    /// A budget of `n` samples per pixel.
    pub fn samples(n: u32) -> Budget {
        Budget { samples: Some(n.max(1)), time: None }
    }

    /// A budget of `seconds`.
    pub fn seconds(seconds: f64) -> Budget {
        Budget { samples: None, time: Some(Duration::from_secs_f64(seconds.max(0.0))) }
    }

    /// This budget, with `n` samples when it sets neither samples nor time.
    pub fn or_samples(self, n: u32) -> Budget {
        if self.samples.is_none() && self.time.is_none() { Budget::samples(n) } else { self }
    }
}

/// Settings of one render: its budget, seed and worker threads, and the state of an earlier
/// run to continue from.
#[derive(Clone, Debug)]
pub struct RenderJob {
    pub budget: Budget,
    pub seed: u64,
    /// Worker threads; `None` uses every core.
    pub threads: Option<usize>,
    /// Continue this render from the state a checkpoint took (its key was checked by the
    /// caller: same scene, integrator and seed). The budget is the whole render's, the earlier
    /// runs' samples and time included.
    pub resume: Option<std::sync::Arc<RenderState>>,
}

impl RenderJob {
    /// A render of `spp` samples per pixel with `seed` on every core.
    pub fn samples(spp: u32, seed: u64) -> RenderJob {
        RenderJob { budget: Budget::samples(spp), seed, threads: None, resume: None }
    }
}

/// The most samples a render with only a time budget takes (its passes stop at the deadline
/// long before this).
pub const UNBOUNDED_SAMPLES: u32 = 1 << 24;

/// Turns a [`Budget`] into passes. With a sample budget the pass sizes are a fixed function of
/// the count (1, 1, 2, 4, … doubling up to `max_pass`, then `max_pass` at a time), so an image
/// does not depend on timing. With a time budget each pass is sized from the measured cost of
/// the previous ones so that the render ends close to the deadline, and none starts that would
/// end more than half a pass after it. A pass shortened to meet the deadline is the last, so a
/// time-budgeted render has the passes of a sample budget of the count it reached (and, with
/// the same seed, the same image).
#[derive(Clone, Debug)]
pub struct PassPlanner {
    start: Instant,
    budget: Budget,
    max_pass: u32,
    nominal: u32,
    done: u32,
    passes: u32,
    /// Seconds per unit measured over the finished passes (after the first).
    per_unit: Option<f64>,
    timed_units: u32,
    timed_secs: f64,
    /// The pass handed out last was shortened to meet the deadline.
    shortened: bool,
}

impl PassPlanner {
    /// A planner for `budget`, counting time from `start`, with passes of at most `max_pass`
    /// units.
    pub fn new(budget: Budget, start: Instant, max_pass: u32) -> PassPlanner {
        PassPlanner {
            start,
            budget,
            max_pass: max_pass.max(1),
            nominal: 1,
            done: 0,
            passes: 0,
            per_unit: None,
            timed_units: 0,
            timed_secs: 0.0,
            shortened: false,
        }
    }

    /// The most units this budget can take.
    pub fn limit(&self) -> u32 {
        self.budget.samples.unwrap_or(UNBOUNDED_SAMPLES)
    }

    /// Units finished so far.
    pub fn done(&self) -> u32 {
        self.done
    }

    /// Passes finished so far.
    pub fn passes(&self) -> u32 {
        self.passes
    }

    /// Size of the next pass, or `None` when the budget is spent. The first pass always runs.
    pub fn next_pass(&mut self) -> Option<u32> {
        let left = self.limit().saturating_sub(self.done);
        if left == 0 || self.shortened {
            return None;
        }
        let full = self.nominal.min(left).min(self.max_pass);
        let mut n = full;
        if let Some(limit) = self.budget.time {
            if self.done > 0 {
                let remaining = limit.as_secs_f64() - self.start.elapsed().as_secs_f64();
                let per = self.per_unit.unwrap_or(f64::INFINITY);
                if remaining <= 0.0 || remaining < 0.5 * per {
                    return None;
                }
                if per.is_finite() && per > 0.0 {
                    n = n.min(((remaining / per).floor() as u32).max(1));
                }
            }
        }
        self.shortened = n < full;
        Some(n.max(1))
    }

    /// Records a finished pass of `units` that took `secs`.
    pub fn finished(&mut self, units: u32, secs: f64) {
        self.done = self.done.saturating_add(units);
        self.passes = self.passes.saturating_add(1);
        if self.passes == 1 {
            self.per_unit = Some(secs / units.max(1) as f64);
        } else {
            // the first pass carries warm-up costs (caches, page faults): time the others
            self.timed_units = self.timed_units.saturating_add(units);
            self.timed_secs += secs;
            self.per_unit = Some(self.timed_secs / self.timed_units.max(1) as f64);
            self.nominal = self.nominal.saturating_mul(2).min(self.max_pass);
        }
    }

    /// Time since the render started.
    pub fn elapsed(&self) -> Duration {
        self.start.elapsed()
    }

    /// The planner's position, for a render state.
    pub fn state(&self) -> PlannerState {
        PlannerState {
            done: self.done,
            passes: self.passes,
            nominal: self.nominal,
            per_unit: self.per_unit,
            timed_units: self.timed_units,
            timed_secs: self.timed_secs,
            elapsed: self.start.elapsed(),
        }
    }

    /// Moves this fresh planner to `state`'s position: the passes it plans next are those the
    /// interrupted render would have planned, and a time budget counts the earlier runs' time.
    /// A pass the earlier run shortened for its deadline does not end this one, whose budget
    /// may be larger.
    pub fn restore(&mut self, state: &PlannerState) {
        self.start = crate::resume::shifted_start(self.start, state.elapsed);
        self.done = state.done;
        self.passes = state.passes;
        self.nominal = state.nominal.clamp(1, self.max_pass);
        self.per_unit = state.per_unit;
        self.timed_units = state.timed_units;
        self.timed_secs = state.timed_secs;
        self.shortened = false;
    }
}

/// What a render produced.
pub struct RenderOutput {
    pub film: Film,
    /// Names of the film's layers (the image first).
    pub layer_names: Vec<&'static str>,
    /// Samples per pixel (iterations, light paths per pixel) the image holds.
    pub samples: u32,
    /// What `samples` counts ("spp", "iterations", "light paths per pixel").
    pub unit: &'static str,
    /// Passes merged.
    pub passes: u32,
    /// Photons traced (0 when the integrator traces none).
    pub photons: u64,
    /// True when cancelled before the budget was spent.
    pub interrupted: bool,
    /// Paths cut at the safety limit on events
    /// ([`crate::transport::event_limit::EVENT_LIMIT`]; degenerate geometry only).
    pub cut_paths: u64,
    /// Rays traced.
    pub rays: u64,
    /// Wall-clock time of the render.
    pub elapsed: Duration,
    /// Time spent before the first pass (tracing photon maps).
    pub prepare_time: Duration,
    /// One-line summaries of what the integrator built (photon maps and their sizes).
    pub notes: Vec<String>,
}

impl RenderOutput {
    /// An output holding `film` and nothing rendered yet.
    pub fn empty(film: Film, layer_names: Vec<&'static str>, unit: &'static str) -> RenderOutput {
        RenderOutput {
            film,
            layer_names,
            samples: 0,
            unit,
            passes: 0,
            photons: 0,
            interrupted: false,
            cut_paths: 0,
            rays: 0,
            elapsed: Duration::ZERO,
            prepare_time: Duration::ZERO,
            notes: Vec::new(),
        }
    }

    /// The status to report after a pass.
    pub fn status(&self, start: Instant) -> PassStatus {
        PassStatus {
            passes: self.passes,
            samples: self.samples,
            unit: self.unit,
            photons: self.photons,
            elapsed: start.elapsed(),
        }
    }
}

/// Runs `f` on a pool of `threads` workers (or the global pool).
pub fn with_threads<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> T {
    match threads {
        Some(n) => match rayon::ThreadPoolBuilder::new().num_threads(n.max(1)).build() {
            Ok(pool) => pool.install(f),
            Err(_) => f(),
        },
        None => f(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sizes(spp: u32, max_pass: u32) -> Vec<u32> {
        let mut p = PassPlanner::new(Budget::samples(spp), Instant::now(), max_pass);
        let mut v = Vec::new();
        while let Some(n) = p.next_pass() {
            v.push(n);
            p.finished(n, 0.0);
        }
        v
    }

    #[test]
    fn sample_budgets_give_fixed_passes() {
        for spp in [1u32, 2, 7, 64, 1000] {
            let s = sizes(spp, 16);
            assert_eq!(s.iter().sum::<u32>(), spp);
            assert!(s.iter().all(|p| (1..=16).contains(p)));
        }
        assert_eq!(sizes(8, 16), vec![1, 1, 2, 4]);
        assert_eq!(sizes(40, 16), vec![1, 1, 2, 4, 8, 16, 8]);
    }

    #[test]
    fn time_budgets_end_near_the_deadline() {
        // simulated passes of 10 ms per unit against a 1 s budget: the planner's clock is the
        // real one, so simulate by starting it in the past
        let budget = Budget { samples: None, time: Some(Duration::from_secs(1)) };
        let start = Instant::now() - Duration::from_millis(900);
        let mut p = PassPlanner::new(budget, start, 16);
        p.finished(1, 0.01);
        p.finished(1, 0.01);
        // 100 ms left at 10 ms a unit: at most 10 units
        let n = p.next_pass().unwrap();
        assert!((1..=10).contains(&n), "{n}");
        let late = Instant::now() - Duration::from_millis(1001);
        let mut p = PassPlanner::new(budget, late, 16);
        p.finished(1, 0.01);
        assert_eq!(p.next_pass(), None);
    }

    #[test]
    fn a_pass_shortened_for_the_deadline_is_the_last() {
        // four passes of 10 ms a unit (1, 1, 2, 4: the next would be 8), and 50 ms left
        let budget = Budget { samples: None, time: Some(Duration::from_secs(1)) };
        let mut p = PassPlanner::new(budget, Instant::now() - Duration::from_millis(950), 16);
        for n in [1, 1, 2, 4] {
            p.finished(n, 0.01 * n as f64);
        }
        let n = p.next_pass().unwrap();
        assert!(n < 8, "{n}");
        p.finished(n, 0.0);
        // a sample budget of 8 + n would give 1, 1, 2, 4, n: so must this one
        assert_eq!(p.next_pass(), None);
        assert_eq!(sizes(8 + n, 16), vec![1, 1, 2, 4, n]);
    }
}
