//! Wavefront OBJ loading (through `tobj`), with Mitsuba's conventions: every object and group in
//! the file goes into one mesh, polygons are fan-triangulated, and `flip_tex_coords` turns `v`
//! into `1 − v`.

use crate::math::{Vec2, Vec3};

/// Raw object-space mesh data as read from a file.
#[derive(Clone, Debug, Default)]
pub struct MeshData {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub uvs: Vec<Vec2>,
    /// Per-vertex colours in `[0, 1]` (PLY `r g b` / `red green blue`); empty when absent.
    pub colors: Vec<[f32; 3]>,
    pub indices: Vec<[u32; 3]>,
    /// Further per-vertex and per-face values (PLY properties), named as Mitsuba 3 names them;
    /// face attributes hold one value per triangle.
    pub attributes: Vec<crate::texture::MeshAttribute>,
}

/// Largest face index magnitude accepted: meshes are indexed with `u32`.
const MAX_FACE_INDEX: u64 = u32::MAX as u64;

/// Refuses face indices that `tobj` would turn into out-of-range or wrapped-around offsets (it
/// multiplies them by 3 unchecked: a panic in debug builds, found by fuzzing): index 0, a
/// relative (negative) index reaching before the first vertex, texture coordinate or normal
/// declared so far, or one beyond [`MAX_FACE_INDEX`]. The message names the line. Malformed
/// tokens are left to `tobj`'s own errors. Cost: O(file size).
fn check_face_indices(bytes: &[u8]) -> Result<(), String> {
    const KINDS: [&str; 3] = ["vertex", "texture coordinate", "normal"];
    let mut declared = [0i64; 3]; // v, vt, vn lines so far
    for (n, line) in bytes.split(|&c| c == b'\n').enumerate() {
        let mut tokens = line.split(|c| c.is_ascii_whitespace()).filter(|t| !t.is_empty());
        match tokens.next() {
            Some(b"v") => declared[0] += 1,
            Some(b"vt") => declared[1] += 1,
            Some(b"vn") => declared[2] += 1,
            Some(b"f") => {
                for token in tokens {
                    for (k, part) in token.split(|&c| c == b'/').enumerate().take(3) {
                        let Some(v) = std::str::from_utf8(part).ok().and_then(|t| t.parse::<i64>().ok()) else {
                            continue;
                        };
                        let bad = v == 0 || v.unsigned_abs() > MAX_FACE_INDEX || (v < 0 && declared[k] + v < 0);
                        if bad {
                            return Err(format!(
                                "line {}: face {} index {v} is out of range ({} declared before it)",
                                n + 1,
                                KINDS[k],
                                declared[k]
                            ));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// Parses OBJ text. Cost: O(file size). Materials (`mtllib`) are ignored: BSDFs come from the
/// scene.
pub fn parse_obj(bytes: &[u8], flip_tex_coords: bool) -> Result<MeshData, String> {
    check_face_indices(bytes)?;
    let opts = tobj::LoadOptions { single_index: true, triangulate: true, ignore_points: true, ignore_lines: true };
    let mut reader = std::io::BufReader::new(bytes);
    let (models, _) = tobj::load_obj_buf(&mut reader, &opts, |_| Ok(Default::default()))
        .map_err(|e| format!("not a valid OBJ file: {e}"))?;
    let mut out = MeshData::default();
    let mut all_have_normals = true;
    let mut all_have_uvs = true;
    for m in &models {
        let mesh = &m.mesh;
        let nv = mesh.positions.len() / 3;
        all_have_normals &= mesh.normals.len() == nv * 3 && nv > 0;
        all_have_uvs &= mesh.texcoords.len() == nv * 2 && nv > 0;
    }
    for m in &models {
        let mesh = &m.mesh;
        let base = out.positions.len() as u64;
        let nv = mesh.positions.len() / 3;
        out.positions.extend(mesh.positions.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])));
        if all_have_normals {
            out.normals.extend(mesh.normals.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])));
        }
        if all_have_uvs {
            out.uvs.extend(
                mesh.texcoords
                    .chunks_exact(2)
                    .map(|c| Vec2::new(c[0], if flip_tex_coords { 1.0 - c[1] } else { c[1] })),
            );
        }
        for tri in mesh.indices.chunks_exact(3) {
            let mut t = [0u32; 3];
            for k in 0..3 {
                let i = tri[k] as u64;
                if i as usize >= nv {
                    return Err(format!("a face refers to vertex {} but the file has only {} vertices", i + 1, nv));
                }
                let g = base + i;
                if g > u32::MAX as u64 {
                    return Err("the mesh has more than 2³² vertices".into());
                }
                t[k] = g as u32;
            }
            out.indices.push(t);
        }
    }
    if out.indices.is_empty() {
        return Err("the OBJ file contains no faces".into());
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quads_are_triangulated_and_uvs_flipped() {
        let src = b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3 4/4\n";
        let m = parse_obj(src, true).unwrap();
        assert_eq!(m.indices.len(), 2);
        assert_eq!(m.positions.len(), 4);
        assert!(m.normals.is_empty());
        assert_eq!(m.uvs[0], Vec2::new(0.0, 1.0));
    }

    #[test]
    fn garbage_is_an_error() {
        assert!(parse_obj(b"f 1 2 3\n", true).is_err());
        assert!(parse_obj(b"", true).is_err());
    }
}
