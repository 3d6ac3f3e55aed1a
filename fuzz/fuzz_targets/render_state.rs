//! Render states (`--resume`) and pass batches (Ray) read from arbitrary bytes, and resumed or
//! merged when they read.
#![no_main]
use std::sync::OnceLock;

use caustica::render::{Budget, Silent};
use caustica::scene::build::LoadOptions;
use caustica::session::{RenderSettings, Session};
use libfuzzer_sys::fuzz_target;

fn session() -> &'static Session {
    static S: OnceLock<Session> = OnceLock::new();
    S.get_or_init(|| {
        let opts = LoadOptions { params: vec![("res".into(), "4".into())], ..Default::default() };
        let path = std::path::Path::new("builtin.xml");
        Session::load_str(caustica::BUILTIN_SCENE, path, &opts).expect("the built-in scene loads")
    })
}

fuzz_target!(|data: &[u8]| {
    let s = session();
    let settings = RenderSettings { budget: Budget::samples(2), seed: Some(1), threads: Some(1) };
    if let Ok(state) = s.state_from_bytes(data) {
        let _ = s.resume(&settings, state, &Silent);
    }
    if let Ok(batch) = s.pass_batch_from_bytes(data) {
        let _ = s.merge_passes(&[batch]);
    }
});
