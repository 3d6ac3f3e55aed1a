//! Every phase of a render reports its progress with a known length, so that callers can show
//! an ETA: photon tracing, kd-tree builds, irradiance precomputation, render passes.

use std::path::Path;
use std::sync::Mutex;

use caustica::render::{Budget, RenderControl, Stage};
use caustica::scene::build::LoadOptions;
use caustica::session::{RenderSettings, Session};

#[derive(Default)]
struct Record(Mutex<Vec<(Stage, u64, u64)>>);

impl RenderControl for Record {
    fn progress(&self, stage: Stage, done: u64, total: u64) {
        self.0.lock().unwrap().push((stage, done, total));
    }
}

fn stages(integrator: &str, params: &[(&str, &str)]) -> Vec<(Stage, u64, u64)> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/builtin-cornell.xml");
    let opts = LoadOptions { params: vec![("res".into(), "16".into())], ..Default::default() };
    let mut s = Session::load_file(&path, &opts).unwrap();
    s.set_integrator(integrator).unwrap();
    for (k, v) in params {
        s.set_param(k, v).unwrap();
    }
    let rec = Record::default();
    let settings = RenderSettings { budget: Budget::samples(4), seed: Some(1), threads: Some(2) };
    s.render(&settings, &rec);
    rec.0.into_inner().unwrap()
}

/// Each of `want` is reported, with a known total, and reaches it.
fn check(events: &[(Stage, u64, u64)], want: &[Stage]) {
    for stage in want {
        let mine: Vec<_> = events.iter().filter(|e| e.0 == *stage).collect();
        assert!(!mine.is_empty(), "{stage:?} never reported: {events:?}");
        assert!(mine.iter().all(|e| e.2 > 0 && e.1 <= e.2), "{stage:?}: {mine:?}");
        assert!(mine.iter().any(|e| e.1 == e.2), "{stage:?} never finished: {mine:?}");
    }
}

#[test]
fn one_shot_photon_mapping_reports_photons_trees_irradiance_and_passes() {
    let events =
        stages("photonmapper", &[("progressive", "false"), ("global_photons", "20000"), ("caustic_photons", "20000")]);
    check(&events, &[Stage::Photons, Stage::PhotonTree, Stage::Irradiance, Stage::Render]);
    // in that order
    let first = |s: Stage| events.iter().position(|e| e.0 == s).unwrap();
    assert!(first(Stage::Photons) < first(Stage::PhotonTree));
    assert!(first(Stage::PhotonTree) < first(Stage::Irradiance));
    assert!(first(Stage::Irradiance) < first(Stage::Render));
}

#[test]
fn progressive_photon_mapping_and_path_tracing_report_their_phases() {
    let events = stages("photonmapper", &[("photons_per_pass", "5000"), ("caustic_photons_per_pass", "5000")]);
    check(&events, &[Stage::Photons, Stage::PhotonTree, Stage::Render]);
    check(&stages("path", &[]), &[Stage::Render]);
    check(&stages("sppm", &[("photon_count", "5000")]), &[Stage::Render]);
}
