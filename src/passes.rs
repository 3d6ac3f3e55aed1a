//! Renders split into independent passes, for rendering across machines: any machine renders a
//! range of a render's passes ([`crate::session::Session::render_passes`]) into a
//! [`PassBatch`], which travels as bytes ([`PassBatch::to_bytes`]); the batches are merged
//! ([`crate::session::Session::merge_passes`]) in pass order.
//!
//! A render of `n` samples per pixel has the passes of a sample budget of `n` on one machine
//! ([`PassPlanner`]: 1, 1, 2, 4, … samples). Every pass depends only on the render's seed and
//! its index: its samples are `(seed, pixel, sample index)`, and the progressive photon
//! mapper's pass `i` traces the photons of index `i` with the radii of pass `i`. A batch holds
//! each pass's tiles as they were before the film took them, and merging adds them to the film
//! in the order one machine does, so the merged image equals one machine's bit for bit,
//! whichever machines rendered which passes.
//!
//! Integrators whose passes depend on each other (SPPM's per-pixel statistics) or that splat
//! onto the whole film (light tracing) cannot be split, nor can a render the integrator refuses
//! (the photon mapper and participating media); asking for them is an error.

use std::ops::Range;
use std::time::Instant;

use crate::film::{Film, FilmTile, SplatList};
use crate::integrator::driver::PixelEstimator;
use crate::integrator::photonmapper::progressive::{PassMappers, spp_per_pass};
use crate::integrator::{Integrator, PhotonMapper, driver};
use crate::render::{Budget, PassPlanner, RenderControl, RenderOutput, Stage};
use crate::scene::Scene;
use crate::sensor::Sensor;
use crate::transport::event_limit::counting_cuts;
use crate::wire::{Reader, put_u32, put_u64};

/// One rendered pass: its index, its samples per pixel and its tiles in merge order.
#[derive(Clone, Debug)]
pub struct Pass {
    /// The pass's index in the render (from 0).
    pub index: u32,
    /// Samples per pixel it holds.
    pub samples: u32,
    /// Its tiles, in the order the film takes them.
    pub tiles: Vec<FilmTile>,
    /// Its light paths' splats onto the whole film (bidirectional integrators), in order.
    pub splats: Vec<SplatList>,
}

/// A range of one render's passes, rendered on one machine.
#[derive(Clone, Debug)]
pub struct PassBatch {
    /// What render the passes belong to (merging refuses batches of another).
    pub key: RenderKey,
    /// The passes, in index order.
    pub passes: Vec<Pass>,
    /// Rays traced.
    pub rays: u64,
    /// Photons emitted.
    pub photons: u64,
    /// Paths cut at the safety limit on events.
    pub cut_paths: u64,
    /// Seconds the batch took.
    pub seconds: f64,
}

/// What identifies a split render: integrator, image size and layers, seed and sample count.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RenderKey {
    /// The integrator's plugin name.
    pub integrator: String,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Colour layers (the image and its AOVs).
    pub layers: u32,
    /// The render's seed.
    pub seed: u64,
    /// Samples per pixel of the whole render.
    pub samples: u32,
}

/// The pass sizes (samples per pixel) of a render of `samples` with passes of at most
/// `max_pass`: those of a sample budget on one machine.
pub fn plan(samples: u32, max_pass: u32) -> Vec<u32> {
    let mut p = PassPlanner::new(Budget::samples(samples), Instant::now(), max_pass);
    let mut sizes = Vec::new();
    while let Some(n) = p.next_pass() {
        sizes.push(n);
        p.finished(n, 0.0);
    }
    sizes
}

/// The largest pass `integrator` renders in `scene` seen by `sensor`, or why it cannot be
/// split.
pub fn max_pass(integrator: &Integrator, scene: &Scene, sensor: &Sensor) -> Result<u32, String> {
    match integrator {
        Integrator::Path(_) | Integrator::Direct(_) | Integrator::VolPath(_) | Integrator::Moment(_) => {
            Ok(driver::MAX_PASS)
        }
        Integrator::PhotonMapper(c) => match crate::integrator::photonmapper::unsupported(c, scene, sensor) {
            Some(why) => Err(why),
            None if c.progressive => Ok(spp_per_pass(c)),
            None => Ok(driver::MAX_PASS),
        },
        Integrator::Sppm(_) => Err("sppm's iterations depend on each other (per-pixel radii and counts), so its \
                                    passes cannot be rendered apart; use photonmapper or path"
            .into()),
        Integrator::ParticleTracer(_) => {
            Err("ptracer splats light paths over the whole film; its passes cannot be rendered apart".into())
        }
        Integrator::Vcm(c) => Ok(c.samples_per_pass.unwrap_or(crate::integrator::vcm::SAMPLES_PER_PASS).max(1)),
    }
}

/// What every machine's passes of a render of `samples` per pixel with `seed` share and one
/// machine can make for all, as bytes for [`render_passes`]: the progressive photon mapper's
/// starting radii from its pilot photons (16 bytes a radius-field cell), the one-shot photon
/// mapper's maps with their trees and precomputed irradiance (38 bytes a photon); empty for
/// integrators that need none. `Ok(None)` when cancelled.
pub fn prepare(
    integrator: &Integrator,
    scene: &Scene,
    sensor: &Sensor,
    seed: u64,
    samples: u32,
    control: &dyn RenderControl,
) -> Result<Option<Vec<u8>>, String> {
    max_pass(integrator, scene, sensor)?;
    match integrator {
        Integrator::PhotonMapper(c) => {
            let sensor = crate::integrator::photonmapper::sampling_sensor(c, sensor);
            if c.progressive {
                Ok(PassMappers::new(c, scene, &sensor, seed).prepared(control))
            } else {
                let pm = PhotonMapper::prepare_one_shot(c, scene, &sensor, seed, samples.max(1), control);
                Ok(pm.and_then(|pm| pm.one_shot_bytes()))
            }
        }
        _ => Ok(Some(Vec::new())),
    }
}

/// Renders passes `range` of a render of `samples` per pixel with `seed` (see the module's
/// description), with the render's preparation from [`prepare`] if one machine made it for
/// all (else each call makes its own). `Ok(None)` when `control` cancels; an error when the
/// integrator cannot be split or the range is not within the render's passes.
#[allow(clippy::too_many_arguments)]
pub fn render_passes(
    integrator: &Integrator,
    scene: &Scene,
    sensor: &Sensor,
    seed: u64,
    samples: u32,
    range: Range<u32>,
    prepared: Option<&[u8]>,
    control: &dyn RenderControl,
) -> Result<Option<PassBatch>, String> {
    let start = Instant::now();
    let samples = samples.max(1);
    // the photon mapper samples through its own sampler choice, on every machine alike
    let pm_sensor;
    let sensor = match integrator {
        Integrator::PhotonMapper(c) => {
            pm_sensor = crate::integrator::photonmapper::sampling_sensor(c, sensor);
            &*pm_sensor
        }
        _ => sensor,
    };
    let sizes = plan(samples, max_pass(integrator, scene, sensor)?);
    if range.start >= range.end || range.end as usize > sizes.len() {
        return Err(format!(
            "passes {}..{} are not within the render's {} passes ({samples} samples per pixel)",
            range.start,
            range.end,
            sizes.len()
        ));
    }
    let film = sensor.film(integrator.layer_names().len());
    let (w, h) = sensor.resolution();
    let key = RenderKey {
        integrator: integrator.name().to_string(),
        width: w,
        height: h,
        layers: film.layers() as u32,
        seed,
        samples,
    };
    let mut run = Run {
        scene,
        sensor,
        film: &film,
        seed,
        sizes: &sizes,
        control,
        done: 0,
        total: sizes[range.start as usize..range.end as usize].iter().map(|&n| n as u64 * w as u64 * h as u64).sum(),
        batch: PassBatch { key, passes: Vec::new(), rays: 0, photons: 0, cut_paths: 0, seconds: 0.0 },
        instant: None,
    };
    let (finished, cuts) = counting_cuts(|| match integrator {
        Integrator::Path(p) => Ok(run.passes(p, range)),
        Integrator::Direct(p) => Ok(run.passes(p, range)),
        Integrator::VolPath(p) => Ok(run.passes(p, range)),
        Integrator::Moment(inner) => match inner.as_ref() {
            Integrator::Path(p) => Ok(run.passes(&crate::integrator::moment::Moment(p), range)),
            Integrator::Direct(p) => Ok(run.passes(&crate::integrator::moment::Moment(p), range)),
            Integrator::VolPath(p) => Ok(run.passes(&crate::integrator::moment::Moment(p), range)),
            _ => Err("moment wraps path, direct or volpath only".to_string()),
        },
        Integrator::PhotonMapper(c) if c.progressive => {
            // pass i's photons, radii and instant depend on i only (the pilot set is traced
            // here too)
            let mut mappers = PassMappers::new(c, scene, sensor, seed);
            if let Some(bytes) = prepared.filter(|b| !b.is_empty()) {
                mappers.use_prepared(bytes)?;
            }
            Ok(range.clone().all(|pass| {
                let time = sensor.pass_time(seed, pass);
                run.instant = sensor.motion_blur.then_some(time);
                match mappers.mapper(pass, time, control) {
                    Some((pm, emitted)) => {
                        run.batch.photons += emitted;
                        run.passes(&pm, pass..pass + 1)
                    }
                    None => false,
                }
            }))
        }
        Integrator::PhotonMapper(c) => {
            // one-shot: every machine traces the same maps (they depend only on the seed and
            // the whole render's sample count)
            let prepared = match prepared.filter(|b| !b.is_empty()) {
                Some(bytes) => Some(PhotonMapper::from_one_shot_bytes(c, scene, samples, bytes)?),
                None => PhotonMapper::prepare_one_shot(c, scene, sensor, seed, samples, control),
            };
            Ok(match prepared {
                Some(pm) => {
                    run.batch.photons = pm.maps.global_emitted + pm.maps.caustic_emitted;
                    run.passes(&pm, range)
                }
                None => false,
            })
        }
        Integrator::Vcm(c) => {
            let r0 = crate::integrator::vcm::start_radius(c, scene, sensor);
            Ok(range.clone().all(|pass| {
                let first: u32 = sizes[..pass as usize].iter().sum();
                let n = sizes[pass as usize];
                let iterations = first..first + n;
                let Some(p) = crate::integrator::vcm::render_pass(
                    c,
                    scene,
                    sensor,
                    run.film,
                    seed,
                    iterations,
                    r0,
                    |_| {},
                    control,
                ) else {
                    return false;
                };
                run.batch.rays += p.rays;
                run.batch.passes.push(Pass { index: pass, samples: n, tiles: p.tiles, splats: p.splats });
                true
            }))
        }
        // refused by `max_pass` above
        Integrator::Sppm(_) | Integrator::ParticleTracer(_) => {
            Err(format!("{}'s passes cannot be rendered apart", integrator.name()))
        }
    });
    let finished = finished?;
    let mut batch = run.batch;
    batch.cut_paths = cuts;
    batch.seconds = start.elapsed().as_secs_f64();
    Ok(finished.then_some(batch))
}

/// The state of one [`render_passes`] call.
struct Run<'a> {
    scene: &'a Scene,
    sensor: &'a Sensor,
    film: &'a Film,
    seed: u64,
    sizes: &'a [u32],
    control: &'a dyn RenderControl,
    /// Pixel samples done (for progress).
    done: u64,
    total: u64,
    batch: PassBatch,
    /// The instant the passes show, for integrators that pin each pass to one.
    instant: Option<f32>,
}

impl Run<'_> {
    /// Renders `passes` with a per-sample estimator; false when cancelled.
    fn passes<E: PixelEstimator>(&mut self, estimator: &E, passes: Range<u32>) -> bool {
        let (w, h) = self.sensor.resolution();
        for pass in passes {
            let first: u32 = self.sizes[..pass as usize].iter().sum();
            let n = self.sizes[pass as usize];
            let (base, total, control) = (self.done, self.total, self.control);
            let progress = |d: u64| control.progress(Stage::Render, base + d, total);
            let pinned = self.instant.map(|t| self.sensor.pinned(t));
            let (s, sensor, film) = (self.scene, pinned.as_ref().unwrap_or(self.sensor), self.film);
            let Some((tiles, rays)) =
                driver::pass_tiles(estimator, s, sensor, film, first, n, self.seed, progress, control)
            else {
                return false;
            };
            self.batch.rays += rays;
            self.batch.passes.push(Pass { index: pass, samples: n, tiles, splats: Vec::new() });
            self.done += n as u64 * w as u64 * h as u64;
        }
        true
    }
}

/// Merges batches of one render into `film` (empty, of the render's size and layers) in pass
/// order, as one machine would have, and returns the output. The batches must hold every pass
/// of the render exactly once.
pub fn merge(
    film: Film,
    layer_names: Vec<&'static str>,
    unit: &'static str,
    batches: &[PassBatch],
) -> Result<RenderOutput, String> {
    let mut m = Merger::new(film, layer_names, unit);
    for b in batches {
        m.add(b.clone())?;
    }
    m.finish()
}

/// Merges a render's batches as they arrive, in any order: each pass goes into the film as
/// soon as every pass before it has, so that only passes that arrived early are held. Memory:
/// the film plus those passes' tiles ([`Merger::held_bytes`]).
pub struct Merger {
    film: Film,
    layer_names: Vec<&'static str>,
    unit: &'static str,
    key: Option<RenderKey>,
    /// The index of the next pass to merge.
    next: u32,
    /// Samples per pixel merged so far.
    samples: u64,
    /// Passes that arrived before the next one, by index.
    early: std::collections::BTreeMap<u32, Pass>,
    held: usize,
    peak_held: usize,
    rays: u64,
    photons: u64,
    cut_paths: u64,
}

impl Merger {
    /// A merger into `film` (empty, of the render's size and layers).
    pub fn new(film: Film, layer_names: Vec<&'static str>, unit: &'static str) -> Merger {
        Merger {
            film,
            layer_names,
            unit,
            key: None,
            next: 0,
            samples: 0,
            early: Default::default(),
            held: 0,
            peak_held: 0,
            rays: 0,
            photons: 0,
            cut_paths: 0,
        }
    }

    /// Takes a batch: merges what follows the passes merged so far, holds the rest. Errors for
    /// a batch of another render or a pass seen before.
    pub fn add(&mut self, batch: PassBatch) -> Result<(), String> {
        let film = &self.film;
        let key = self.key.get_or_insert_with(|| batch.key.clone());
        if key.width != film.width || key.height != film.height || key.layers as usize != film.layers() {
            return Err(format!(
                "the batches hold {}×{} images of {} layers, but this render is {}×{} with {}",
                key.width,
                key.height,
                key.layers,
                film.width,
                film.height,
                film.layers()
            ));
        }
        if &batch.key != key {
            return Err(format!("the batches belong to different renders ({:?} and {:?})", key, batch.key));
        }
        for p in &batch.passes {
            if p.index < self.next || self.early.contains_key(&p.index) {
                return Err(format!("pass {} is in more than one batch", p.index));
            }
            if let Some(t) = p.tiles.iter().find(|t| t.layers() != film.layers()) {
                return Err(format!("pass {} has a tile of {} layers, not {}", p.index, t.layers(), film.layers()));
            }
        }
        self.rays += batch.rays;
        self.photons += batch.photons;
        self.cut_paths += batch.cut_paths;
        for p in batch.passes {
            self.held += pass_bytes(&p);
            self.early.insert(p.index, p);
        }
        while let Some(p) = self.early.remove(&self.next) {
            for t in &p.tiles {
                self.film.merge(t);
            }
            for l in &p.splats {
                self.film.add_splats(l);
            }
            self.held -= pass_bytes(&p);
            self.samples += p.samples as u64;
            self.next += 1;
        }
        // what stays held is what arrived early (a pass merged on arrival never waited)
        self.peak_held = self.peak_held.max(self.held);
        Ok(())
    }

    /// Passes merged into the film so far.
    pub fn merged(&self) -> u32 {
        self.next
    }

    /// Bytes of tiles held now for passes that arrived early.
    pub fn held_bytes(&self) -> usize {
        self.held
    }

    /// The most bytes of early passes held at once.
    pub fn peak_held_bytes(&self) -> usize {
        self.peak_held
    }

    /// The film so far (the passes merged).
    pub fn film(&self) -> &Film {
        &self.film
    }

    /// The output, once every pass of the render has been merged.
    pub fn finish(self) -> Result<RenderOutput, String> {
        let Some(key) = self.key else { return Err("no pass batches to merge".into()) };
        if let Some((&i, _)) = self.early.iter().next() {
            return Err(format!("pass {} is missing (pass {i} arrived)", self.next));
        }
        if self.samples != key.samples as u64 {
            return Err(format!(
                "the batches hold {} of the render's {} samples per pixel ({} passes)",
                self.samples, key.samples, self.next
            ));
        }
        let mut film = self.film;
        // splats are light paths' estimates over the whole film: one light path per pixel and
        // sample (light tracing, vertex connection and merging)
        film.set_splat_scale(1.0 / key.samples.max(1) as f64);
        let mut out = RenderOutput::empty(film, self.layer_names, self.unit);
        out.samples = key.samples;
        out.passes = self.next;
        out.rays = self.rays;
        out.photons = self.photons;
        out.cut_paths = self.cut_paths;
        out.notes.extend(crate::transport::event_limit::note(out.cut_paths));
        Ok(out)
    }
}

/// Bytes a pass's tiles hold.
fn pass_bytes(p: &Pass) -> usize {
    p.tiles.iter().map(|t| t.data().len() * 4).sum::<usize>()
        + p.splats.iter().map(SplatList::bytes).sum::<usize>()
        + std::mem::size_of::<Pass>()
}

const MAGIC: &[u8; 8] = b"CAUSPAS3";

/// Most pixels a tile reaches beyond the image (the widest filter's border is 4).
const MAX_BORDER: i64 = 64;

impl PassBatch {
    /// The batch as bytes (little-endian; for sending to another machine).
    pub fn to_bytes(&self) -> Vec<u8> {
        let floats: usize = self.passes.iter().flat_map(|p| &p.tiles).map(|t| t.data().len()).sum();
        let mut b = Vec::with_capacity(64 + floats * 4 + self.passes.len() * 64);
        b.extend_from_slice(MAGIC);
        let k = &self.key;
        put_u32(&mut b, k.integrator.len() as u32);
        b.extend_from_slice(k.integrator.as_bytes());
        for v in [k.width, k.height, k.layers, k.samples] {
            put_u32(&mut b, v);
        }
        for v in [k.seed, self.rays, self.photons, self.cut_paths, self.seconds.to_bits()] {
            put_u64(&mut b, v);
        }
        put_u32(&mut b, self.passes.len() as u32);
        for p in &self.passes {
            put_u32(&mut b, p.index);
            put_u32(&mut b, p.samples);
            put_u32(&mut b, p.tiles.len() as u32);
            for t in &p.tiles {
                put_u32(&mut b, t.x0 as u32);
                put_u32(&mut b, t.y0 as u32);
                put_u32(&mut b, t.w as u32);
                put_u32(&mut b, t.h as u32);
                put_u64(&mut b, t.nonfinite);
                for v in t.data() {
                    b.extend_from_slice(&v.to_le_bytes());
                }
            }
            put_u32(&mut b, p.splats.len() as u32);
            for l in &p.splats {
                l.encode(&mut b);
            }
        }
        b
    }

    /// Reads a batch written by [`PassBatch::to_bytes`]; tiles get `film`'s filter. Every
    /// length is checked against the bytes left, so damaged input is an error, never a panic
    /// or a huge allocation.
    pub fn from_bytes(bytes: &[u8], film: &Film) -> Result<PassBatch, String> {
        let mut r = Reader::new(bytes, "pass batch");
        if r.take(8)? != MAGIC {
            return Err("not a Caustica pass batch (bad magic)".into());
        }
        let n = r.u32()? as usize;
        let integrator = String::from_utf8(r.take(n)?.to_vec()).map_err(|_| "bad integrator name".to_string())?;
        let (width, height, layers, samples) = (r.u32()?, r.u32()?, r.u32()?, r.u32()?);
        let (seed, rays, photons, cut_paths) = (r.u64()?, r.u64()?, r.u64()?, r.u64()?);
        let seconds = f64::from_bits(r.u64()?);
        if layers as usize != film.layers() {
            return Err(format!("the batch has {layers} layers, this render {}", film.layers()));
        }
        let stride = 3 * layers as usize + 1;
        let n_passes = r.u32()?;
        let mut passes = Vec::new();
        for _ in 0..n_passes {
            let (index, psamples, n_tiles) = (r.u32()?, r.u32()?, r.u32()?);
            let mut tiles = Vec::new();
            for _ in 0..n_tiles {
                let (x0, y0, w, h) = (r.u32()? as i32, r.u32()? as i32, r.u32()? as usize, r.u32()? as usize);
                let nonfinite = r.u64()?;
                // a tile covers its pixels and the filter's border, never more
                let (fw, fh) = (film.width as i64, film.height as i64);
                let inside = |a: i32, n: usize, size: i64| {
                    (a as i64) >= -MAX_BORDER && (a as i64) + n as i64 <= size + MAX_BORDER
                };
                if !inside(x0, w, fw) || !inside(y0, h, fh) {
                    return Err(format!("a tile at ({x0}, {y0}) of {w}×{h} lies outside the {fw}×{fh} image"));
                }
                let count = w.checked_mul(h).and_then(|n| n.checked_mul(stride)).ok_or("tile too large")?;
                let raw = r.take(count.checked_mul(4).ok_or("tile too large")?)?;
                let data = raw.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
                let tile = FilmTile::from_parts(x0, y0, w, h, layers as usize, film.filter, data, nonfinite)
                    .ok_or("tile of the wrong size")?;
                tiles.push(tile);
            }
            let n_lists = r.u32()?;
            let mut splats = Vec::new();
            for _ in 0..n_lists {
                splats.push(SplatList::decode(&mut r)?);
            }
            passes.push(Pass { index, samples: psamples, tiles, splats });
        }
        r.finish()?;
        Ok(PassBatch {
            key: RenderKey { integrator, width, height, layers, seed, samples },
            passes,
            rays,
            photons,
            cut_paths,
            seconds,
        })
    }
}
