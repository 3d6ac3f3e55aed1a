//! What travels between machines or rests on disk as bytes — render states, pass batches, the
//! photon mapper's shared preparation — read back after random damage (bytes changed, cut,
//! lengths inflated): every read is an answer, an error or a render, never a panic or a hang.

use std::path::Path;
use std::sync::Mutex;

use caustica::film::Film;
use caustica::render::{Budget, PassStatus, RenderControl, Silent};
use caustica::resume::RenderState;
use caustica::sampler::Pcg32;
use caustica::scene::build::LoadOptions;
use caustica::session::{RenderSettings, Session};

fn session(integrator: &str, params: &[(&str, &str)]) -> Session {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/builtin-cornell.xml");
    let opts = LoadOptions { params: vec![("res".into(), "8".into())], ..Default::default() };
    let mut s = Session::load_file(&path, &opts).unwrap();
    s.set_integrator(integrator).unwrap();
    for (k, v) in params {
        s.set_param(k, v).unwrap();
    }
    s
}

/// `bytes` damaged in one of several ways, chosen by `rng`.
fn damaged(bytes: &[u8], rng: &mut Pcg32) -> Vec<u8> {
    let mut b = bytes.to_vec();
    let at = |rng: &mut Pcg32, n: usize| (rng.next_u32() as usize) % n.max(1);
    match rng.next_u32() % 4 {
        0 => {
            for _ in 0..1 + rng.next_u32() % 8 {
                let i = at(rng, b.len());
                b[i] = rng.next_u32() as u8;
            }
        }
        1 => b.truncate(at(rng, b.len())),
        2 => {
            // a length or count made huge
            let i = at(rng, b.len().saturating_sub(8));
            b[i..i + 8].copy_from_slice(&(u64::MAX >> (rng.next_u32() % 40)).to_le_bytes());
        }
        _ => {
            // a float made NaN, infinite or huge
            let i = at(rng, b.len().saturating_sub(4)) & !3;
            let v = [f32::NAN, f32::INFINITY, -1e30, 0.0][(rng.next_u32() % 4) as usize];
            b[i..i + 4].copy_from_slice(&v.to_le_bytes());
        }
    }
    b
}

struct TakeState(Mutex<Option<RenderState>>, Mutex<u32>);

impl RenderControl for TakeState {
    fn pass_finished(&self, _: &Film, status: &PassStatus) {
        *self.1.lock().unwrap() = status.passes;
    }
    fn checkpoint_due(&self) -> bool {
        *self.1.lock().unwrap() == 2
    }
    fn checkpoint(&self, state: RenderState) {
        *self.0.lock().unwrap() = Some(state);
    }
}

#[test]
fn damaged_render_states_are_errors_or_renders() {
    let settings = RenderSettings { budget: Budget::samples(4), seed: Some(1), threads: Some(1) };
    for (integrator, params) in [("path", &[][..]), ("sppm", &[("photon_count", "500")][..])] {
        let s = session(integrator, params);
        let control = TakeState(Mutex::new(None), Mutex::new(0));
        s.render(&settings, &control);
        let good = control.0.lock().unwrap().take().unwrap().to_bytes();
        let mut rng = Pcg32::new(7, 3);
        for _ in 0..300 {
            let bad = damaged(&good, &mut rng);
            if let Ok(state) = s.state_from_bytes(&bad) {
                // a state that still reads renders (its statistics may be garbage) or is refused
                let _ = s.resume(&settings, state, &Silent);
            }
        }
    }
}

#[test]
fn damaged_batches_and_preparations_are_errors_or_renders() {
    let settings = RenderSettings { budget: Budget::samples(4), seed: Some(1), threads: Some(1) };
    let cases: [(&str, &[(&str, &str)]); 2] = [
        ("photonmapper", &[("spp_per_pass", "1"), ("photons_per_pass", "500"), ("caustic_photons_per_pass", "500")]),
        ("photonmapper", &[("progressive", "false"), ("global_photons", "500"), ("caustic_photons", "500")]),
    ];
    // a batch with light splats (vertex connection and merging)
    let s = session("vcm", &[]);
    let good = s.render_passes(Some(4), 0..2, &settings, &Silent).unwrap().unwrap();
    assert!(good.passes.iter().any(|p| !p.splats.is_empty()));
    let good = good.to_bytes();
    let mut rng = Pcg32::new(13, 5);
    for _ in 0..300 {
        if let Ok(b) = s.pass_batch_from_bytes(&damaged(&good, &mut rng)) {
            let _ = s.merge_passes(&[b]);
        }
    }
    for (integrator, params) in cases {
        let s = session(integrator, params);
        let prepared = s.prepare_passes(Some(4), &settings, &Silent).unwrap().unwrap();
        let batch = s.render_prepared_passes(Some(4), 0..1, &settings, Some(&prepared), &Silent).unwrap().unwrap();
        let batch = batch.to_bytes();
        let mut rng = Pcg32::new(11, 5);
        for _ in 0..200 {
            let bad = damaged(&prepared, &mut rng);
            let _ = s.render_prepared_passes(Some(4), 0..1, &settings, Some(&bad), &Silent);
            let bad = damaged(&batch, &mut rng);
            if let Ok(b) = s.pass_batch_from_bytes(&bad) {
                let _ = s.merge_passes(&[b]);
            }
        }
    }
}
