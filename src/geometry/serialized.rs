//! Mitsuba's `serialized` mesh format (Mitsuba 0.4 to 3): one or more meshes, each a 2-byte
//! magic `0x041C`, a 2-byte version (3 or 4) and a zlib stream holding flags, (version 4) a
//! name, vertex and face counts, then positions, optional normals, texture coordinates and
//! colours in single or double precision, and the faces' vertex indices. A file with several
//! meshes ends with a table of their byte offsets (64-bit in version 4, 32-bit in version 3)
//! and their count (32-bit).

use std::io::Read;

use super::obj::MeshData;
use crate::math::{Vec2, Vec3};

const MAGIC: u16 = 0x041C;
const HAS_NORMALS: u32 = 0x0001;
const HAS_TEXCOORDS: u32 = 0x0002;
const HAS_COLORS: u32 = 0x0008;
/// The mesh asks for face normals.
pub const FACE_NORMALS: u32 = 0x0010;
const SINGLE: u32 = 0x1000;
const DOUBLE: u32 = 0x2000;

/// A mesh read from a serialized file, and whether the file asks for face normals.
#[derive(Debug)]
pub struct SerializedMesh {
    pub data: MeshData,
    pub face_normals: bool,
    pub name: String,
}

/// Number of meshes in the file.
pub fn mesh_count(bytes: &[u8]) -> Result<usize, String> {
    Ok(offsets(bytes)?.len())
}

/// Byte offsets of the meshes in the file.
fn offsets(bytes: &[u8]) -> Result<Vec<u64>, String> {
    if bytes.len() < 4 {
        return Err("the file is too short to be a serialized mesh".into());
    }
    let magic = u16::from_le_bytes([bytes[0], bytes[1]]);
    let version = u16::from_le_bytes([bytes[2], bytes[3]]);
    if magic != MAGIC {
        return Err(format!("not a serialized mesh (magic 0x{magic:04X}, expected 0x041C)"));
    }
    if !(version == 3 || version == 4) {
        return Err(format!("serialized format version {version} is not supported (3 or 4)"));
    }
    // the trailing table, when it is consistent; otherwise the file holds one mesh
    let n = bytes.len();
    let count = u32::from_le_bytes(bytes[n - 4..].try_into().expect("4 bytes")) as u64;
    let entry = if version == 4 { 8 } else { 4 };
    if count >= 1 && count.saturating_mul(entry) + 4 <= n as u64 {
        let start = n - 4 - (count * entry) as usize;
        let table: Vec<u64> = (0..count as usize)
            .map(|i| {
                let at = start + i * entry as usize;
                if entry == 8 {
                    u64::from_le_bytes(bytes[at..at + 8].try_into().expect("8 bytes"))
                } else {
                    u32::from_le_bytes(bytes[at..at + 4].try_into().expect("4 bytes")) as u64
                }
            })
            .collect();
        let ok = table[0] == 0
            && table.windows(2).all(|w| w[0] < w[1])
            && table.iter().all(|&o| o + 4 <= start as u64 && bytes[o as usize..o as usize + 2] == MAGIC.to_le_bytes());
        if ok {
            return Ok(table);
        }
    }
    Ok(vec![0])
}

struct Stream<R: Read> {
    r: R,
}

impl<R: Read> Stream<R> {
    fn bytes<const N: usize>(&mut self) -> Result<[u8; N], String> {
        let mut b = [0u8; N];
        self.r.read_exact(&mut b).map_err(|e| format!("the compressed mesh data ends early or is corrupt ({e})"))?;
        Ok(b)
    }
    fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.bytes()?))
    }
    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.bytes()?))
    }
    fn real(&mut self, double: bool) -> Result<f32, String> {
        Ok(if double { f64::from_le_bytes(self.bytes()?) as f32 } else { f32::from_le_bytes(self.bytes()?) })
    }
    fn vec3(&mut self, double: bool) -> Result<Vec3, String> {
        Ok(Vec3::new(self.real(double)?, self.real(double)?, self.real(double)?))
    }
}

/// Reads mesh number `index` of a serialized file. `max_elements` bounds the vertex and face
/// counts a header may claim (the decompressed data must also be there to fill them).
pub fn parse_serialized(bytes: &[u8], index: usize) -> Result<SerializedMesh, String> {
    let table = offsets(bytes)?;
    let Some(&start) = table.get(index) else {
        return Err(format!("shape_index {index} is out of range: the file holds {} mesh(es)", table.len()));
    };
    let start = start as usize;
    let version = u16::from_le_bytes([bytes[start + 2], bytes[start + 3]]);
    let end = table.get(index + 1).map(|&e| e as usize).unwrap_or(bytes.len());
    let mut s = Stream { r: flate2::read::ZlibDecoder::new(&bytes[start + 4..end]) };
    let flags = s.u32()?;
    let double = match (flags & SINGLE != 0, flags & DOUBLE != 0) {
        (true, false) => false,
        (false, true) => true,
        _ => return Err(format!("mesh flags 0x{flags:04X} name neither single nor double precision")),
    };
    let mut name = Vec::new();
    if version == 4 {
        loop {
            let [c] = s.bytes::<1>()?;
            if c == 0 {
                break;
            }
            if name.len() > 4096 {
                return Err("the mesh name is not terminated".into());
            }
            name.push(c);
        }
    }
    let nv = s.u64()?;
    let nf = s.u64()?;
    // a compressed stream inflates by at most ~1032×: refuse counts the file cannot hold
    let limit = (bytes.len() as u64).saturating_mul(1100) / 12 + 16;
    if nv > limit || nf > limit || nv > u32::MAX as u64 {
        return Err(format!("the mesh claims {nv} vertices and {nf} faces, more than the file can hold"));
    }
    let (nv, nf) = (nv as usize, nf as usize);
    let mut data = MeshData::default();
    data.positions.reserve(nv.min(1 << 20));
    for _ in 0..nv {
        data.positions.push(s.vec3(double)?);
    }
    if flags & HAS_NORMALS != 0 {
        data.normals.reserve(nv.min(1 << 20));
        for _ in 0..nv {
            data.normals.push(s.vec3(double)?);
        }
    }
    if flags & HAS_TEXCOORDS != 0 {
        data.uvs.reserve(nv.min(1 << 20));
        for _ in 0..nv {
            data.uvs.push(Vec2::new(s.real(double)?, s.real(double)?));
        }
    }
    if flags & HAS_COLORS != 0 {
        data.colors.reserve(nv.min(1 << 20));
        for _ in 0..nv {
            let c = s.vec3(double)?;
            data.colors.push([c.x, c.y, c.z]);
        }
        // Mitsuba 3 offers a serialized mesh's colours as the `vertex_color` attribute
        data.attributes.push(crate::texture::MeshAttribute {
            name: "vertex_color".into(),
            per_face: false,
            channels: 3,
            values: data.colors.iter().flatten().copied().collect(),
        });
    }
    data.indices.reserve(nf.min(1 << 20));
    for f in 0..nf {
        let tri = [s.u32()?, s.u32()?, s.u32()?];
        if let Some(&i) = tri.iter().find(|&&i| i as usize >= nv) {
            return Err(format!("face {f} refers to vertex {i}, but the mesh has only {nv} vertices"));
        }
        data.indices.push(tri);
    }
    Ok(SerializedMesh {
        data,
        face_normals: flags & FACE_NORMALS != 0,
        name: String::from_utf8_lossy(&name).into_owned(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    /// Positions, faces and optional texture coordinates of one mesh.
    type TestMesh<'a> = (&'a [[f32; 3]], &'a [[u32; 3]], Option<&'a [[f32; 2]]>);

    /// A file in the format, written as Mitsuba writes it.
    fn write(meshes: &[TestMesh], version: u16) -> Vec<u8> {
        let mut out = Vec::new();
        let mut offsets = Vec::new();
        for (pos, faces, uvs) in meshes {
            offsets.push(out.len() as u64);
            out.extend_from_slice(&MAGIC.to_le_bytes());
            out.extend_from_slice(&version.to_le_bytes());
            let mut raw = Vec::new();
            let flags = SINGLE | if uvs.is_some() { HAS_TEXCOORDS } else { 0 };
            raw.extend_from_slice(&flags.to_le_bytes());
            if version == 4 {
                raw.extend_from_slice(b"mesh\0");
            }
            raw.extend_from_slice(&(pos.len() as u64).to_le_bytes());
            raw.extend_from_slice(&(faces.len() as u64).to_le_bytes());
            for p in pos.iter() {
                p.iter().for_each(|c| raw.extend_from_slice(&c.to_le_bytes()));
            }
            if let Some(uvs) = uvs {
                for t in uvs.iter() {
                    t.iter().for_each(|c| raw.extend_from_slice(&c.to_le_bytes()));
                }
            }
            for f in faces.iter() {
                f.iter().for_each(|i| raw.extend_from_slice(&i.to_le_bytes()));
            }
            let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
            z.write_all(&raw).unwrap();
            out.extend(z.finish().unwrap());
        }
        for o in &offsets {
            if version == 4 {
                out.extend_from_slice(&o.to_le_bytes());
            } else {
                out.extend_from_slice(&(*o as u32).to_le_bytes());
            }
        }
        out.extend_from_slice(&(meshes.len() as u32).to_le_bytes());
        out
    }

    #[test]
    fn reads_meshes_by_index_in_both_versions() {
        let tri: &[[f32; 3]] = &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let quad: &[[f32; 3]] = &[[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 1.0], [0.0, 1.0, 1.0]];
        let uv: &[[f32; 2]] = &[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        for version in [3, 4] {
            let f = write(&[(tri, &[[0, 1, 2]], None), (quad, &[[0, 1, 2], [0, 2, 3]], Some(uv))], version);
            assert_eq!(mesh_count(&f).unwrap(), 2);
            let a = parse_serialized(&f, 0).unwrap();
            assert_eq!((a.data.positions.len(), a.data.indices.len(), a.data.uvs.len()), (3, 1, 0));
            let b = parse_serialized(&f, 1).unwrap();
            assert_eq!((b.data.positions.len(), b.data.indices.len()), (4, 2));
            assert_eq!(b.data.uvs[2], Vec2::new(1.0, 1.0));
            assert_eq!(b.data.positions[3], Vec3::new(0.0, 1.0, 1.0));
            assert!(parse_serialized(&f, 2).unwrap_err().contains("out of range"));
        }
    }

    #[test]
    fn refuses_broken_files() {
        let tri: &[[f32; 3]] = &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let f = write(&[(tri, &[[0, 1, 7]], None)], 4);
        assert!(parse_serialized(&f, 0).unwrap_err().contains("refers to vertex 7"));
        let mut g = write(&[(tri, &[[0, 1, 2]], None)], 4);
        g.truncate(20);
        assert!(parse_serialized(&g, 0).is_err());
        assert!(parse_serialized(b"ply\n", 0).unwrap_err().contains("not a serialized mesh"));
        assert!(parse_serialized(&[0x1C, 0x04], 0).is_err());
    }
}
