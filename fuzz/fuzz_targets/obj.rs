//! The OBJ loader (and mesh construction) on arbitrary bytes.
#![no_main]
use caustica::geometry::{TriangleMesh, obj::parse_obj};
use caustica::math::Transform;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(m) = parse_obj(data, true) {
        let _ = TriangleMesh::new(m.positions, m.normals, m.uvs, m.indices, &Transform::IDENTITY, false);
    }
});
