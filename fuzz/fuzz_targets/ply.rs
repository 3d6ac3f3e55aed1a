//! The PLY loader (ASCII and binary) on arbitrary bytes.
#![no_main]
use caustica::geometry::{TriangleMesh, ply::parse_ply};
use caustica::math::Transform;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(m) = parse_ply(data) {
        let _ = TriangleMesh::new(m.positions, m.normals, m.uvs, m.indices, &Transform::IDENTITY, false);
    }
});
