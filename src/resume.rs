//! A render's state between two passes, so that a render stopped at any moment (even killed)
//! continues from its last checkpoint instead of from nothing: the film's sums bit for bit,
//! the pass planner's position, the counters, and what an integrator keeps across passes
//! besides the film (SPPM's per-pixel radii and flux). Every integrator's passes depend only
//! on the seed and the pass index, so a render resumed from a state ends with the image an
//! uninterrupted render of the same budget gives, bit for bit.
//!
//! Integrators offer a state after each pass when the caller's
//! [`RenderControl::checkpoint_due`] asks ([`offer`]) and start from one given in
//! [`crate::render::RenderJob::resume`] ([`RenderState::restore`]); the
//! [`crate::session::Session`] stamps each state with its [`StateKey`] (which scene, integrator
//! and seed) and refuses a state whose key is another's. States travel as bytes
//! ([`RenderState::to_bytes`]): about the film's size (8 bytes per sum) plus, for SPPM,
//! 100 bytes a pixel.

use std::time::{Duration, Instant};

use crate::film::Film;
use crate::render::{PassPlanner, RenderControl, RenderOutput};
use crate::wire::{Reader, put_f64, put_str, put_u32, put_u64};

/// What a state belongs to: a render resumed from it must have the same key.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct StateKey {
    /// Fingerprint of the scene: its XML text, the files it names (path, size, modification
    /// time), the `-D` values and the sensor as built (resolution, filter, sampler, camera).
    pub scene: u64,
    /// The integrator's plugin name.
    pub integrator: String,
    /// Fingerprint of the integrator's parameters as built (AOVs included).
    pub config: u64,
    /// The render's seed.
    pub seed: u64,
}

/// The pass planner's position (see [`PassPlanner`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlannerState {
    pub done: u32,
    pub passes: u32,
    pub nominal: u32,
    /// Seconds per unit measured so far, if any pass has been timed.
    pub per_unit: Option<f64>,
    pub timed_units: u32,
    pub timed_secs: f64,
    /// Time the render has run (a time budget counts it).
    pub elapsed: Duration,
}

/// Everything a render needs to continue after its last finished pass.
#[derive(Clone, Debug)]
pub struct RenderState {
    pub key: StateKey,
    pub planner: PlannerState,
    pub rays: u64,
    pub photons: u64,
    pub cut_paths: u64,
    /// The film after the last pass, every sum exact.
    pub film: Film,
    /// The integrator's own state beyond the film (empty for most).
    pub extra: Vec<u8>,
}

/// Builds the state after a pass and hands it to `control`, if it asks for one. `extra` is the
/// integrator's own state; it is only built when a state is due.
pub(crate) fn offer(
    control: &dyn RenderControl,
    planner: &PassPlanner,
    out: &RenderOutput,
    extra: impl FnOnce() -> Vec<u8>,
) {
    if control.checkpoint_due() {
        control.checkpoint(state_of(planner, out, extra()));
    }
}

/// Hands the state after the last finished pass of a stopped render to `control`, if it asks
/// for one ([`RenderControl::checkpoint_when_stopped`]).
pub(crate) fn offer_when_stopped(
    control: &dyn RenderControl,
    planner: &PassPlanner,
    out: &RenderOutput,
    extra: impl FnOnce() -> Vec<u8>,
) {
    if out.interrupted && control.checkpoint_when_stopped() {
        control.checkpoint(state_of(planner, out, extra()));
    }
}

fn state_of(planner: &PassPlanner, out: &RenderOutput, extra: Vec<u8>) -> RenderState {
    RenderState {
        key: StateKey::default(),
        planner: planner.state(),
        rays: out.rays,
        photons: out.photons,
        // the cuts of this run so far are still on the thread's count
        cut_paths: out.cut_paths + crate::transport::event_limit::peek_cuts(),
        film: out.film.clone(),
        extra,
    }
}

impl RenderState {
    /// Restores `out` and `planner` (both fresh) to this state; returns the integrator's own
    /// part.
    pub(crate) fn restore<'s>(&'s self, out: &mut RenderOutput, planner: &mut PassPlanner) -> &'s [u8] {
        out.film = self.film.clone();
        out.samples = self.planner.done;
        out.passes = self.planner.passes;
        out.rays = self.rays;
        out.photons = self.photons;
        out.cut_paths = self.cut_paths;
        planner.restore(&self.planner);
        &self.extra
    }

    /// The state as bytes (little-endian; versioned by its magic).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut b =
            Vec::with_capacity(128 + self.extra.len() + self.film.width as usize * self.film.height as usize * 40);
        b.extend_from_slice(MAGIC);
        let k = &self.key;
        put_u64(&mut b, k.scene);
        put_str(&mut b, &k.integrator);
        put_u64(&mut b, k.config);
        put_u64(&mut b, k.seed);
        let p = &self.planner;
        for v in [p.done, p.passes, p.nominal, p.per_unit.is_some() as u32, p.timed_units] {
            put_u32(&mut b, v);
        }
        for v in [p.per_unit.unwrap_or(0.0), p.timed_secs, p.elapsed.as_secs_f64()] {
            put_f64(&mut b, v);
        }
        for v in [self.rays, self.photons, self.cut_paths] {
            put_u64(&mut b, v);
        }
        self.film.encode(&mut b);
        put_u64(&mut b, self.extra.len() as u64);
        b.extend_from_slice(&self.extra);
        b
    }

    /// Reads a state [`RenderState::to_bytes`] wrote, into a copy of `film` (an empty film of
    /// the render's size, layers and filter). Damaged or foreign bytes are an error.
    pub fn from_bytes(bytes: &[u8], film: &Film) -> Result<RenderState, String> {
        let mut r = Reader::new(bytes, "render state");
        if r.take(MAGIC.len()).ok() != Some(&MAGIC[..]) {
            return Err("not a Caustica render state (bad magic)".into());
        }
        let key = StateKey { scene: r.u64()?, integrator: r.string()?, config: r.u64()?, seed: r.u64()? };
        let (done, passes, nominal, has_per_unit, timed_units) = (r.u32()?, r.u32()?, r.u32()?, r.u32()?, r.u32()?);
        let (per_unit, timed_secs, elapsed) = (r.f64()?, r.f64()?, r.f64()?);
        let elapsed = Duration::try_from_secs_f64(elapsed).map_err(|_| "render state damaged (elapsed time)")?;
        let planner = PlannerState {
            done,
            passes,
            nominal,
            per_unit: (has_per_unit != 0).then_some(per_unit),
            timed_units,
            timed_secs,
            elapsed,
        };
        // what a planner can reach: at most the largest budget, a unit per pass at least
        let sane = done <= crate::render::UNBOUNDED_SAMPLES
            && passes <= done
            && timed_units <= done
            && nominal >= 1
            && planner.per_unit.is_none_or(|p| p.is_finite() && p >= 0.0)
            && timed_secs.is_finite()
            && timed_secs >= 0.0;
        if !sane {
            return Err("render state damaged (its pass counts or timings)".into());
        }
        let (rays, photons, cut_paths) = (r.u64()?, r.u64()?, r.u64()?);
        let mut film = film.clone();
        film.decode_into(&mut r)?;
        let n = usize::try_from(r.u64()?).map_err(|_| "render state damaged (length)")?;
        let extra = r.take(n)?.to_vec();
        r.finish()?;
        Ok(RenderState { key, planner, rays, photons, cut_paths, film, extra })
    }
}

const MAGIC: &[u8; 8] = b"CAUSTAT1";

/// When a front end's checkpoints are due: at most once a `period`, counted from the end of
/// the previous write (so that slow disks are not hammered), and whenever a render stops.
#[derive(Debug)]
pub struct CheckpointSchedule {
    period: Duration,
    last: std::sync::Mutex<Instant>,
}

impl CheckpointSchedule {
    /// A schedule whose first checkpoint is due a `period` from now.
    pub fn new(period: Duration) -> CheckpointSchedule {
        CheckpointSchedule { period, last: std::sync::Mutex::new(Instant::now()) }
    }

    /// Whether a period has passed since the last checkpoint.
    pub fn due(&self) -> bool {
        self.last.lock().map(|l| l.elapsed() >= self.period).unwrap_or(false)
    }

    /// Records that a checkpoint was just written.
    pub fn written(&self) {
        if let Ok(mut l) = self.last.lock() {
            *l = Instant::now();
        }
    }
}

/// `start` moved back by `elapsed` (as far as the clock allows), so that a resumed render's
/// time budget counts the time its earlier runs took.
pub(crate) fn shifted_start(start: Instant, elapsed: Duration) -> Instant {
    start.checked_sub(elapsed).unwrap_or(start)
}

/// A 64-bit FNV-1a hash, for fingerprints (identification, not security).
#[derive(Clone, Copy, Debug)]
pub struct Fingerprint(u64);

impl Default for Fingerprint {
    fn default() -> Self {
        Fingerprint(0xcbf2_9ce4_8422_2325)
    }
}

impl Fingerprint {
    /// Adds `bytes` and a separator (so that ("ab", "c") and ("a", "bc") differ).
    pub fn add(&mut self, bytes: &[u8]) -> &mut Self {
        for &b in bytes.iter().chain(&(bytes.len() as u64).to_le_bytes()) {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
        self
    }

    /// The hash so far.
    pub fn value(&self) -> u64 {
        self.0
    }
}
