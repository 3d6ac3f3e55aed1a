//! Stanford PLY loading (ASCII and binary, through `ply-rs-bw`). Reads `x y z`, optional
//! `nx ny nz` and `u v` (or `s t`, `texture_u texture_v`), and polygon faces from
//! `vertex_indices` / `vertex_index`, fan-triangulated.

use ply_rs_bw::parser::{Parser, Reader};
use ply_rs_bw::ply::{DefaultElement, Property, PropertyAccess, PropertyAccessResult};

use super::obj::MeshData;
use crate::math::{Vec2, Vec3};

#[derive(Default)]
struct PlyVertex {
    p: [f32; 3],
    n: [f32; 3],
    uv: [f32; 2],
}

impl PropertyAccess for PlyVertex {
    fn new() -> Self {
        Self::default()
    }
    fn set_property(&mut self, name: &str, prop: Property) -> PropertyAccessResult {
        let Some(v) = prop.to_f32_lossy() else {
            return PropertyAccessResult::Ignored;
        };
        let slot = match name {
            "x" => &mut self.p[0],
            "y" => &mut self.p[1],
            "z" => &mut self.p[2],
            "nx" => &mut self.n[0],
            "ny" => &mut self.n[1],
            "nz" => &mut self.n[2],
            "u" | "s" | "texture_u" | "texture_s" => &mut self.uv[0],
            "v" | "t" | "texture_v" | "texture_t" => &mut self.uv[1],
            _ => return PropertyAccessResult::Ignored,
        };
        *slot = v;
        PropertyAccessResult::Set
    }
}

#[derive(Default)]
struct PlyFace {
    indices: Vec<i64>,
    bad: bool,
}

impl PropertyAccess for PlyFace {
    fn new() -> Self {
        Self::default()
    }
    fn set_property(&mut self, name: &str, prop: Property) -> PropertyAccessResult {
        if name != "vertex_indices" && name != "vertex_index" {
            return PropertyAccessResult::Ignored;
        }
        self.indices = match prop {
            Property::ListChar(v) => v.into_iter().map(i64::from).collect(),
            Property::ListUChar(v) => v.into_iter().map(i64::from).collect(),
            Property::ListShort(v) => v.into_iter().map(i64::from).collect(),
            Property::ListUShort(v) => v.into_iter().map(i64::from).collect(),
            Property::ListInt(v) => v.into_iter().map(i64::from).collect(),
            Property::ListUInt(v) => v.into_iter().map(i64::from).collect(),
            _ => {
                self.bad = true;
                Vec::new()
            }
        };
        PropertyAccessResult::Set
    }
}

/// Parses a PLY file. Cost: O(file size).
pub fn parse_ply(bytes: &[u8]) -> Result<MeshData, String> {
    let mut reader = Reader::new(std::io::BufReader::new(bytes));
    let vparser = Parser::<PlyVertex>::new();
    let header = vparser.read_header(&mut reader).map_err(|e| format!("not a valid PLY file: {e}"))?;
    let mut verts: Vec<PlyVertex> = Vec::new();
    let mut faces: Vec<PlyFace> = Vec::new();
    let mut has = (false, false);
    for (name, def) in &header.elements {
        match name.as_str() {
            "vertex" => {
                let props: Vec<&str> = def.properties.keys().map(|k| k.as_str()).collect();
                has.0 = ["nx", "ny", "nz"].iter().all(|k| props.contains(k));
                has.1 = props.iter().any(|k| ["u", "s", "texture_u", "texture_s"].contains(k));
                verts = vparser
                    .read_payload_for_element(&mut reader, def, &header)
                    .map_err(|e| format!("PLY vertex data is malformed: {e}"))?;
            }
            "face" => {
                faces = Parser::<PlyFace>::new()
                    .read_payload_for_element(&mut reader, def, &header)
                    .map_err(|e| format!("PLY face data is malformed: {e}"))?;
            }
            _ => {
                Parser::<DefaultElement>::new()
                    .read_payload_for_element(&mut reader, def, &header)
                    .map_err(|e| format!("PLY element '{name}' is malformed: {e}"))?;
            }
        }
    }
    if verts.is_empty() {
        return Err("the PLY file has no 'vertex' element".into());
    }
    if faces.is_empty() {
        return Err("the PLY file has no faces".into());
    }
    let nv = verts.len() as i64;
    let mut out = MeshData {
        positions: verts.iter().map(|v| Vec3::from_array(v.p)).collect(),
        normals: if has.0 { verts.iter().map(|v| Vec3::from_array(v.n)).collect() } else { Vec::new() },
        uvs: if has.1 { verts.iter().map(|v| Vec2::from_array(v.uv)).collect() } else { Vec::new() },
        indices: Vec::with_capacity(faces.len()),
    };
    for (fi, f) in faces.iter().enumerate() {
        if f.bad {
            return Err(format!("face {fi}: vertex indices must be an integer list"));
        }
        if let Some(&i) = f.indices.iter().find(|&&i| i < 0 || i >= nv) {
            return Err(format!("face {fi} refers to vertex {i}, but the file has only {nv} vertices"));
        }
        for k in 2..f.indices.len() {
            out.indices.push([f.indices[0] as u32, f.indices[k - 1] as u32, f.indices[k] as u32]);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ascii_quad() {
        let src = b"ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0 0 0 1\n1 0 0 0 0 1\n1 1 0 0 0 1\n0 1 0 0 0 1\n4 0 1 2 3\n";
        let m = parse_ply(src).unwrap();
        assert_eq!(m.indices, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(m.normals.len(), 4);
        assert!(m.uvs.is_empty());
    }

    #[test]
    fn binary_triangle() {
        let mut src = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar uint vertex_indices\nend_header\n".to_vec();
        for v in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
            for c in v {
                src.extend(c.to_le_bytes());
            }
        }
        src.push(3);
        for i in [0u32, 1, 2] {
            src.extend(i.to_le_bytes());
        }
        let m = parse_ply(&src).unwrap();
        assert_eq!(m.indices, vec![[0, 1, 2]]);
        assert_eq!(m.positions[1], Vec3::X);
    }

    #[test]
    fn bad_index_is_an_error() {
        let src = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n";
        let e = parse_ply(src).unwrap_err();
        assert!(e.contains("vertex 7"), "{e}");
        assert!(parse_ply(b"ply\nformat ascii 1.0\nend").is_err());
    }
}
