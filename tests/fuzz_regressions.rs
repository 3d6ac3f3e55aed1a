//! Inputs the fuzzers once broke Caustica with (`tests/fuzz_regressions/<target>/`): each must
//! now give an answer — here, an error — quickly and without panicking.

use std::path::Path;

fn inputs(target: &str) -> Vec<Vec<u8>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_regressions").join(target);
    let Ok(entries) = std::fs::read_dir(&dir) else { return Vec::new() };
    entries.filter_map(|e| e.ok()).map(|e| std::fs::read(e.path()).unwrap()).collect()
}

#[test]
fn exr_inputs() {
    for data in inputs("exr") {
        let _ = caustica::image_io::decode_exr(&data);
    }
}

#[test]
fn pfm_inputs() {
    for data in inputs("pfm") {
        let _ = caustica::image_io::decode_pfm(&data);
    }
}

#[test]
fn obj_inputs() {
    for data in inputs("obj") {
        let _ = caustica::geometry::obj::parse_obj(&data, true);
    }
}

#[test]
fn ply_inputs() {
    for data in inputs("ply") {
        let _ = caustica::geometry::ply::parse_ply(&data);
    }
}

#[test]
fn scene_inputs() {
    for data in inputs("scene_xml") {
        if let Ok(text) = std::str::from_utf8(&data) {
            let _ = caustica::scene::build::load_str(text, Path::new("/nonexistent/fuzz.xml"), &Default::default());
        }
    }
}
