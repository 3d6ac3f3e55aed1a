//! Stanford PLY loading: ASCII and binary (either byte order), read straight into the mesh's
//! arrays (no per-vertex or per-face allocation, so a mesh of millions of faces needs little
//! more than its own size). Reads `x y z`, optional `nx ny nz`, texture coordinates (`u v`,
//! `s t`, `texture_u texture_v`, `texture_s texture_t`) and vertex colours (`r g b` or
//! `red green blue`; integers are normalised by their type's maximum), and polygon faces from
//! `vertex_indices` / `vertex_index`, fan-triangulated. Other elements and properties are
//! skipped. Counts in the header are checked against the file's size before anything is
//! allocated. Cost: O(file size).

use rayon::prelude::*;

use super::obj::MeshData;
use crate::math::{Vec2, Vec3};

#[derive(Clone, Copy, Debug, PartialEq)]
enum Ty {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Ty {
    fn parse(s: &str) -> Option<Ty> {
        Some(match s {
            "char" | "int8" => Ty::I8,
            "uchar" | "uint8" => Ty::U8,
            "short" | "int16" => Ty::I16,
            "ushort" | "uint16" => Ty::U16,
            "int" | "int32" => Ty::I32,
            "uint" | "uint32" => Ty::U32,
            "float" | "float32" => Ty::F32,
            "double" | "float64" => Ty::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Ty::I8 | Ty::U8 => 1,
            Ty::I16 | Ty::U16 => 2,
            Ty::I32 | Ty::U32 | Ty::F32 => 4,
            Ty::F64 => 8,
        }
    }

    /// The value a colour channel of this type has at full intensity.
    fn full_scale(self) -> f64 {
        match self {
            Ty::I8 => 127.0,
            Ty::U8 => 255.0,
            Ty::I16 => 32767.0,
            Ty::U16 => 65535.0,
            Ty::I32 => i32::MAX as f64,
            Ty::U32 => u32::MAX as f64,
            Ty::F32 | Ty::F64 => 1.0,
        }
    }
}

#[derive(Clone, Debug)]
enum Prop {
    Scalar { name: String, ty: Ty },
    List { name: String, count: Ty, item: Ty },
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: usize,
    props: Vec<Prop>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Format {
    Ascii,
    Little,
    Big,
}

/// Where each vertex attribute comes from: the index of its property.
#[derive(Default)]
struct VertexLayout {
    pos: [Option<usize>; 3],
    normal: [Option<usize>; 3],
    uv: [Option<usize>; 2],
    color: [Option<usize>; 3],
}

fn header(bytes: &[u8]) -> Result<(Format, Vec<Element>, usize), String> {
    let end = bytes.windows(10).position(|w| w == b"end_header").ok_or("not a valid PLY file: no 'end_header' line")?;
    let mut data_start = end + 10;
    // the header ends at the newline after end_header (\n or \r\n)
    while data_start < bytes.len() && (bytes[data_start] == b'\r' || bytes[data_start] == b' ') {
        data_start += 1;
    }
    if data_start < bytes.len() && bytes[data_start] == b'\n' {
        data_start += 1;
    }
    let text = std::str::from_utf8(&bytes[..end]).map_err(|_| "not a valid PLY file: the header is not text")?;
    let mut lines = text.lines();
    if lines.next().map(str::trim) != Some("ply") {
        return Err("not a valid PLY file: it does not start with 'ply'".into());
    }
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    for (n, line) in lines.enumerate() {
        let t: Vec<&str> = line.split_whitespace().collect();
        let bad = || format!("not a valid PLY file: header line {}: '{}'", n + 2, line.trim());
        match t.first().copied() {
            None | Some("comment") | Some("obj_info") => {}
            Some("format") => {
                format = Some(match t.get(1).copied() {
                    Some("ascii") => Format::Ascii,
                    Some("binary_little_endian") => Format::Little,
                    Some("binary_big_endian") => Format::Big,
                    _ => return Err(bad()),
                });
            }
            Some("element") => {
                let (Some(name), Some(count)) = (t.get(1), t.get(2).and_then(|c| c.parse::<usize>().ok())) else {
                    return Err(bad());
                };
                elements.push(Element { name: name.to_string(), count, props: Vec::new() });
            }
            Some("property") => {
                let el = elements.last_mut().ok_or_else(bad)?;
                let prop = if t.get(1) == Some(&"list") {
                    match (t.get(2).and_then(|s| Ty::parse(s)), t.get(3).and_then(|s| Ty::parse(s)), t.get(4)) {
                        (Some(count), Some(item), Some(name)) => Prop::List { name: name.to_string(), count, item },
                        _ => return Err(bad()),
                    }
                } else {
                    match (t.get(1).and_then(|s| Ty::parse(s)), t.get(2)) {
                        (Some(ty), Some(name)) => Prop::Scalar { name: name.to_string(), ty },
                        _ => return Err(bad()),
                    }
                };
                el.props.push(prop);
            }
            Some(_) => return Err(bad()),
        }
    }
    let format = format.ok_or("not a valid PLY file: no 'format' line")?;
    Ok((format, elements, data_start))
}

/// Reads numbers one after the other from the data section.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
    format: Format,
}

/// Decodes a binary value of type `ty` from the front of `raw` (which holds at least its size).
#[inline(always)]
fn decode(raw: &[u8], ty: Ty, big: bool) -> f64 {
    let n = ty.size();
    let mut a = [0u8; 8];
    a[..n].copy_from_slice(&raw[..n]);
    if big {
        a[..n].reverse();
    }
    match ty {
        Ty::I8 => a[0] as i8 as f64,
        Ty::U8 => a[0] as f64,
        Ty::I16 => i16::from_le_bytes([a[0], a[1]]) as f64,
        Ty::U16 => u16::from_le_bytes([a[0], a[1]]) as f64,
        Ty::I32 => i32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
        Ty::U32 => u32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
        Ty::F32 => f32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
        Ty::F64 => f64::from_le_bytes(a),
    }
}

impl Reader<'_> {
    fn truncated(&self) -> String {
        "PLY data is malformed: the file ends before its elements do".into()
    }

    /// The next value, as a float (ASCII: the next token).
    #[inline]
    fn value(&mut self, ty: Ty) -> Result<f64, String> {
        if self.format == Format::Ascii {
            let b = self.bytes;
            while self.at < b.len() && b[self.at].is_ascii_whitespace() {
                self.at += 1;
            }
            let start = self.at;
            while self.at < b.len() && !b[self.at].is_ascii_whitespace() {
                self.at += 1;
            }
            if start == self.at {
                return Err(self.truncated());
            }
            let tok = std::str::from_utf8(&b[start..self.at]).unwrap_or("?");
            return tok.parse::<f64>().map_err(|_| format!("PLY data is malformed: '{tok}' is not a number"));
        }
        let n = ty.size();
        let Some(raw) = self.bytes.get(self.at..self.at + n) else { return Err(self.truncated()) };
        self.at += n;
        Ok(decode(raw, ty, self.format == Format::Big))
    }

    /// The least number of bytes one item of `el` takes.
    fn min_item_bytes(&self, el: &Element) -> usize {
        let per: usize = el
            .props
            .iter()
            .map(|p| match p {
                Prop::Scalar { ty, .. } => ty.size(),
                Prop::List { count, .. } => count.size(),
            })
            .sum();
        if self.format == Format::Ascii { 2 * el.props.len() } else { per }.max(1)
    }
}

/// Parses a PLY file. Cost: O(file size); memory: the mesh's arrays.
pub fn parse_ply(bytes: &[u8]) -> Result<MeshData, String> {
    let (format, elements, data_start) = header(bytes)?;
    let mut r = Reader { bytes, at: data_start, format };
    let mut out = MeshData::default();
    let mut vertices = None;
    for el in &elements {
        // no allocation larger than the file could fill
        let left = bytes.len().saturating_sub(r.at);
        if el.count > left / r.min_item_bytes(el) {
            return Err(format!(
                "PLY data is malformed: the header declares {} '{}' elements, more than the file's {} remaining bytes hold",
                el.count, el.name, left
            ));
        }
        match el.name.as_str() {
            "vertex" => {
                read_vertices(&mut r, el, &mut out)?;
                vertices = Some(el.count);
            }
            "face" => read_faces(&mut r, el, vertices.unwrap_or(0), &mut out)?,
            _ => skip(&mut r, el)?,
        }
    }
    let nv = vertices.ok_or("the PLY file has no 'vertex' element")?;
    if out.indices.is_empty() {
        return Err("the PLY file has no faces".into());
    }
    // faces may come before vertices in a file; check indices against the final count
    if let Some((fi, &i)) =
        out.indices.iter().enumerate().find_map(|(fi, t)| t.iter().find(|&&i| i as usize >= nv).map(|i| (fi, i)))
    {
        return Err(format!("face {fi} refers to vertex {i}, but the file has only {nv} vertices"));
    }
    Ok(out)
}

/// The attributes that an element's other scalar properties form, as Mitsuba 3 groups them:
/// `<p>_x`, `_y`, `_z`, `_w` (or `_0` … `_3`) make the attribute `<element>_<p>`; `<p>_r`, `_g`,
/// `_b`, `_a` make `<element>_<p>_color`; bare `r g b` (`red green blue`) make
/// `<element>_color`. Properties without such a postfix are not attributes (as in Mitsuba).
/// Returns, per attribute, its name and `(property index, channel)` pairs.
fn attribute_groups(el: &Element, taken: &[&str]) -> Vec<(String, Vec<(usize, usize)>)> {
    let mut groups: Vec<(String, Vec<(usize, usize)>)> = Vec::new();
    for (i, p) in el.props.iter().enumerate() {
        let Prop::Scalar { name, .. } = p else { continue };
        if taken.contains(&name.as_str()) {
            continue;
        }
        let colour = |c: &str| match c {
            "r" | "red" => Some(0),
            "g" | "green" => Some(1),
            "b" | "blue" => Some(2),
            "a" | "alpha" => Some(3),
            _ => None,
        };
        let (group, channel) = if let Some(c) = colour(name) {
            ("color".to_string(), c)
        } else if let Some((prefix, post)) = name.rsplit_once('_') {
            let axis = match post {
                "x" | "0" => Some(0),
                "y" | "1" => Some(1),
                "z" | "2" => Some(2),
                "w" | "3" => Some(3),
                _ => None,
            };
            match (axis, colour(post)) {
                (Some(a), _) if !prefix.is_empty() => (prefix.to_string(), a),
                (None, Some(c)) if post.len() == 1 && !prefix.is_empty() => (format!("{prefix}_color"), c),
                _ => continue,
            }
        } else {
            continue;
        };
        let full = format!("{}_{group}", el.name);
        match groups.iter_mut().find(|(n, _)| *n == full) {
            Some((_, members)) => members.push((i, channel)),
            None => groups.push((full, vec![(i, channel)])),
        }
    }
    groups
}

/// Appends one record's values to the attributes of `groups`.
fn push_attributes(groups: &[(String, Vec<(usize, usize)>)], vals: &[f64], out: &mut [crate::texture::MeshAttribute]) {
    for ((_, members), a) in groups.iter().zip(out.iter_mut()) {
        let base = a.values.len();
        a.values.extend(std::iter::repeat_n(0.0, a.channels));
        for &(i, c) in members {
            a.values[base + c] = vals[i] as f32;
        }
    }
}

fn new_attributes(groups: &[(String, Vec<(usize, usize)>)], per_face: bool) -> Vec<crate::texture::MeshAttribute> {
    groups
        .iter()
        .map(|(name, m)| crate::texture::MeshAttribute {
            name: name.clone(),
            per_face,
            channels: m.iter().map(|&(_, c)| c + 1).max().unwrap_or(1),
            values: Vec::new(),
        })
        .collect()
}

const VERTEX_PROPS: &[&str] =
    &["x", "y", "z", "nx", "ny", "nz", "u", "v", "s", "t", "texture_u", "texture_v", "texture_s", "texture_t"];

fn read_vertices(r: &mut Reader, el: &Element, out: &mut MeshData) -> Result<(), String> {
    let groups = attribute_groups(el, VERTEX_PROPS);
    let mut attributes = new_attributes(&groups, false);
    let mut lay = VertexLayout::default();
    let mut color_scale = [1.0f64; 3];
    for (i, p) in el.props.iter().enumerate() {
        let Prop::Scalar { name, ty } = p else { continue };
        match name.as_str() {
            "x" => lay.pos[0] = Some(i),
            "y" => lay.pos[1] = Some(i),
            "z" => lay.pos[2] = Some(i),
            "nx" => lay.normal[0] = Some(i),
            "ny" => lay.normal[1] = Some(i),
            "nz" => lay.normal[2] = Some(i),
            "u" | "s" | "texture_u" | "texture_s" => lay.uv[0] = Some(i),
            "v" | "t" | "texture_v" | "texture_t" => lay.uv[1] = Some(i),
            "r" | "red" => (lay.color[0], color_scale[0]) = (Some(i), ty.full_scale()),
            "g" | "green" => (lay.color[1], color_scale[1]) = (Some(i), ty.full_scale()),
            "b" | "blue" => (lay.color[2], color_scale[2]) = (Some(i), ty.full_scale()),
            _ => {}
        }
    }
    if lay.pos.iter().any(|p| p.is_none()) {
        return Err("the PLY file's vertices have no x, y and z".into());
    }
    let has_n = lay.normal.iter().all(|p| p.is_some());
    let has_uv = lay.uv.iter().all(|p| p.is_some());
    let has_c = lay.color.iter().all(|p| p.is_some());
    if out.positions.is_empty() {
        // large arrays, written once here: huge pages fault them in hundreds of faults, not
        // tens of thousands
        out.positions = crate::resources::huge_vec(el.count);
    }
    out.positions.reserve_exact(el.count);
    if has_n {
        out.normals.reserve_exact(el.count);
    }
    if has_uv {
        out.uvs.reserve_exact(el.count);
    }
    if has_c {
        out.colors.reserve_exact(el.count);
    }
    let mut vals = vec![0f64; el.props.len()];
    // binary vertices of scalars only: fixed records, decoded in place
    let scalars: Option<Vec<(usize, Ty)>> = el
        .props
        .iter()
        .scan(0usize, |off, p| match p {
            Prop::Scalar { ty, .. } => {
                let o = *off;
                *off += ty.size();
                Some(Some((o, *ty)))
            }
            Prop::List { .. } => Some(None),
        })
        .collect();
    let fixed = r.format != Format::Ascii && scalars.is_some();
    let layout = scalars.unwrap_or_default();
    let stride: usize = layout.iter().map(|(_, t)| t.size()).sum();
    let big = r.format == Format::Big;
    // fixed records and no attributes (vertex colours are one): every output decoded in parallel
    let whole = el.count.checked_mul(stride).and_then(|len| r.bytes.get(r.at..r.at + len));
    if let (true, true, Some(data)) = (fixed, groups.is_empty(), whole) {
        let recs = || data.par_chunks_exact(stride.max(1));
        let val = |rec: &[u8], i: Option<usize>| i.map_or(0.0, |i| decode(&rec[layout[i].0..], layout[i].1, big));
        let vec3 = |rec: &[u8], i: [Option<usize>; 3]| {
            Vec3::new(val(rec, i[0]) as f32, val(rec, i[1]) as f32, val(rec, i[2]) as f32)
        };
        out.positions.par_extend(recs().map(|rec| vec3(rec, lay.pos)));
        if has_n {
            out.normals.par_extend(recs().map(|rec| vec3(rec, lay.normal)));
        }
        if has_uv {
            out.uvs.par_extend(recs().map(|rec| Vec2::new(val(rec, lay.uv[0]) as f32, val(rec, lay.uv[1]) as f32)));
        }
        r.at += data.len();
        return Ok(());
    }
    for _ in 0..el.count {
        if fixed {
            let Some(rec) = r.bytes.get(r.at..r.at + stride) else { return Err(r.truncated()) };
            r.at += stride;
            for (k, &(o, ty)) in layout.iter().enumerate() {
                vals[k] = decode(&rec[o..], ty, big);
            }
        } else {
            read_record(r, el, &mut vals)?;
        }
        let get = |i: Option<usize>| i.map(|i| vals[i] as f32).unwrap_or(0.0);
        out.positions.push(Vec3::new(get(lay.pos[0]), get(lay.pos[1]), get(lay.pos[2])));
        if has_n {
            out.normals.push(Vec3::new(get(lay.normal[0]), get(lay.normal[1]), get(lay.normal[2])));
        }
        if has_uv {
            out.uvs.push(Vec2::new(get(lay.uv[0]), get(lay.uv[1])));
        }
        if has_c {
            let c = |k: usize| (lay.color[k].map(|i| vals[i]).unwrap_or(0.0) / color_scale[k]) as f32;
            out.colors.push([c(0), c(1), c(2)]);
        }
        push_attributes(&groups, &vals, &mut attributes);
    }
    out.attributes.extend(attributes);
    Ok(())
}

/// Reads one record of `el` value by value (lists are skipped: their value is 0).
fn read_record(r: &mut Reader, el: &Element, vals: &mut [f64]) -> Result<(), String> {
    {
        for (k, p) in el.props.iter().enumerate() {
            vals[k] = match p {
                Prop::Scalar { ty, .. } => r.value(*ty)?,
                Prop::List { count, item, .. } => {
                    let n = r.value(*count)?;
                    for _ in 0..list_len(n)? {
                        r.value(*item)?;
                    }
                    0.0
                }
            };
        }
    }
    Ok(())
}

/// A list's length from its count value.
fn list_len(n: f64) -> Result<usize, String> {
    if !(n >= 0.0) || n.fract() != 0.0 || n > 1e6 {
        return Err(format!("PLY data is malformed: a list length of {n}"));
    }
    Ok(n as usize)
}

/// Binary faces that are all triangles (13-byte records: the count 3, then three indices),
/// decoded in parallel; false, with nothing read, when some face is not a triangle or the file
/// ends before the last record would (the face-by-face decoding then reports where). Errors
/// are the face-by-face decoding's (the first negative index).
fn read_triangles_in_parallel(
    r: &mut Reader,
    count: usize,
    big: bool,
    signed: bool,
    out: &mut MeshData,
) -> Result<bool, String> {
    const RECORD: usize = 13;
    let Some(data) = count.checked_mul(RECORD).and_then(|len| r.bytes.get(r.at..r.at + len)) else {
        return Ok(false);
    };
    if !data.par_chunks_exact(RECORD).all(|rec| rec[0] == 3) {
        return Ok(false);
    }
    let word = |b: &[u8]| {
        let b = [b[0], b[1], b[2], b[3]];
        if big { u32::from_be_bytes(b) } else { u32::from_le_bytes(b) }
    };
    let start = out.indices.len();
    // a negative index is looked for only when some face has one
    let negative = std::sync::atomic::AtomicBool::new(false);
    out.indices.par_extend(data.par_chunks_exact(RECORD).map(|rec| {
        let t = [word(&rec[1..]), word(&rec[5..]), word(&rec[9..])];
        if signed && (t[0] | t[1] | t[2]) >> 31 != 0 {
            negative.store(true, std::sync::atomic::Ordering::Relaxed);
        }
        t
    }));
    if negative.into_inner() {
        let bad = out.indices[start..]
            .iter()
            .enumerate()
            .find_map(|(fi, t)| t.iter().find(|&&v| (v as i32) < 0).map(|&v| (fi, v)));
        if let Some((fi, v)) = bad {
            return Err(format!("face {fi} refers to vertex {}, which cannot exist", v as i32));
        }
    }
    r.at += data.len();
    Ok(true)
}

fn read_faces(r: &mut Reader, el: &Element, vertices_so_far: usize, out: &mut MeshData) -> Result<(), String> {
    let list = el
        .props
        .iter()
        .position(|p| matches!(p, Prop::List { name, .. } if name == "vertex_indices" || name == "vertex_index"));
    let Some(list) = list else {
        return Err("the PLY file's faces have no 'vertex_indices' list".into());
    };
    if let Prop::List { item: Ty::F32 | Ty::F64, .. } = el.props[list] {
        return Err("face 0: vertex indices must be an integer list".into());
    }
    let _ = vertices_so_far;
    if out.indices.is_empty() {
        out.indices = crate::resources::huge_vec(el.count);
    }
    out.indices.reserve(el.count);
    // the common binary face, a byte count then integer indices and nothing else
    if let [Prop::List { count: Ty::U8 | Ty::I8, item: item @ (Ty::I32 | Ty::U32), .. }] = el.props.as_slice() {
        if r.format != Format::Ascii {
            let big = r.format == Format::Big;
            let signed = *item == Ty::I32;
            if read_triangles_in_parallel(r, el.count, big, signed, out)? {
                return Ok(());
            }
            for fi in 0..el.count {
                let Some(&n) = r.bytes.get(r.at) else { return Err(r.truncated()) };
                let n = n as usize;
                let Some(raw) = r.bytes.get(r.at + 1..r.at + 1 + 4 * n) else { return Err(r.truncated()) };
                r.at += 1 + 4 * n;
                let idx = |j: usize| -> Result<u32, String> {
                    let b = [raw[4 * j], raw[4 * j + 1], raw[4 * j + 2], raw[4 * j + 3]];
                    let v = if big { u32::from_be_bytes(b) } else { u32::from_le_bytes(b) };
                    if signed && (v as i32) < 0 {
                        return Err(format!("face {fi} refers to vertex {}, which cannot exist", v as i32));
                    }
                    Ok(v)
                };
                if n >= 3 {
                    let first = idx(0)?;
                    let mut prev = idx(1)?;
                    for j in 2..n {
                        let cur = idx(j)?;
                        out.indices.push([first, prev, cur]);
                        prev = cur;
                    }
                }
            }
            return Ok(());
        }
    }
    let groups = attribute_groups(el, &[]);
    let mut attributes = new_attributes(&groups, true);
    let mut vals = vec![0f64; el.props.len()];
    let mut poly: Vec<u32> = Vec::with_capacity(8);
    for fi in 0..el.count {
        let before = out.indices.len();
        for (k, p) in el.props.iter().enumerate() {
            match p {
                Prop::Scalar { ty, .. } => {
                    vals[k] = r.value(*ty)?;
                }
                Prop::List { count, item, .. } => {
                    let n = list_len(r.value(*count)?)?;
                    poly.clear();
                    for _ in 0..n {
                        let v = r.value(*item)?;
                        if k == list {
                            if !(v >= 0.0) || v.fract() != 0.0 || v > u32::MAX as f64 {
                                return Err(format!("face {fi} refers to vertex {v}, which cannot exist"));
                            }
                            poly.push(v as u32);
                        }
                    }
                    if k == list {
                        for j in 2..poly.len() {
                            out.indices.push([poly[0], poly[j - 1], poly[j]]);
                        }
                    }
                }
            }
        }
        // a face attribute holds one value per triangle the face became
        for _ in before..out.indices.len() {
            push_attributes(&groups, &vals, &mut attributes);
        }
    }
    out.attributes.extend(attributes);
    Ok(())
}

fn skip(r: &mut Reader, el: &Element) -> Result<(), String> {
    for _ in 0..el.count {
        for p in &el.props {
            match p {
                Prop::Scalar { ty, .. } => {
                    r.value(*ty)?;
                }
                Prop::List { count, item, .. } => {
                    for _ in 0..list_len(r.value(*count)?)? {
                        r.value(*item)?;
                    }
                }
            }
        }
    }
    Ok(())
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

    /// Extra properties become attributes under Mitsuba 3's names; a face's value goes to each
    /// triangle it is split into; properties without a postfix are not attributes.
    #[test]
    fn properties_become_mitsuba_named_attributes() {
        let src = b"ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nproperty float foo_r\nproperty float foo_g\nproperty float foo_b\nproperty float weight\nelement face 2\nproperty list uchar int vertex_indices\nproperty float weight_x\nend_header\n0 0 0 255 0 0 .1 .2 .3 9\n1 0 0 0 255 0 .1 .2 .3 9\n1 1 0 0 0 255 .1 .2 .3 9\n0 1 0 1 2 3 .1 .2 .3 9\n4 0 1 2 3 0.25\n3 0 1 2 0.75\n";
        let m = parse_ply(src).unwrap();
        let names: Vec<_> = m.attributes.iter().map(|a| (a.name.as_str(), a.per_face, a.channels)).collect();
        assert_eq!(names, [("vertex_color", false, 3), ("vertex_foo_color", false, 3), ("face_weight", true, 1)]);
        // integers are kept as they are, as Mitsuba 3 reads them
        assert_eq!(&m.attributes[0].values[..6], &[255.0, 0.0, 0.0, 0.0, 255.0, 0.0]);
        assert_eq!(m.indices.len(), 3);
        assert_eq!(m.attributes[2].values, vec![0.25, 0.25, 0.75]);
    }

    #[test]
    fn binary_triangle_in_both_byte_orders() {
        for big in [false, true] {
            let fmt = if big { "binary_big_endian" } else { "binary_little_endian" };
            let mut src = format!("ply\nformat {fmt} 1.0\ncomment made by hand\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nelement face 1\nproperty list uchar uint vertex_indices\nproperty int flags\nend_header\n").into_bytes();
            for v in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
                for c in v {
                    src.extend(if big { c.to_be_bytes() } else { c.to_le_bytes() });
                }
                src.extend([255u8, 0, 51]);
            }
            src.push(3);
            for i in [0u32, 1, 2] {
                src.extend(if big { i.to_be_bytes() } else { i.to_le_bytes() });
            }
            src.extend(7i32.to_le_bytes());
            let m = parse_ply(&src).unwrap();
            assert_eq!(m.indices, vec![[0, 1, 2]]);
            assert_eq!(m.positions[1], Vec3::X);
            assert_eq!(m.colors[2], [1.0, 0.0, 0.2]);
        }
    }

    /// A binary PLY of `faces` (lists of `int` indices) over a strip of vertices.
    fn binary_faces(faces: &[Vec<i32>], big: bool) -> Vec<u8> {
        let fmt = if big { "binary_big_endian" } else { "binary_little_endian" };
        let nv = faces.iter().flatten().map(|&v| v.max(0) as usize + 1).max().unwrap_or(0);
        let mut src = format!("ply\nformat {fmt} 1.0\nelement vertex {nv}\nproperty float x\nproperty float y\nproperty float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n", faces.len()).into_bytes();
        for i in 0..nv {
            for c in [i as f32, (i % 2) as f32, 0.0] {
                src.extend(if big { c.to_be_bytes() } else { c.to_le_bytes() });
            }
        }
        for f in faces {
            src.push(f.len() as u8);
            for &i in f {
                src.extend(if big { i.to_be_bytes() } else { i.to_le_bytes() });
            }
        }
        src
    }

    /// Files of triangles only (decoded in parallel) give what the face-by-face decoding of the
    /// same faces gives when one quad makes it decode them one by one, in both byte orders; a
    /// negative index is reported at its face either way, and a cut record as truncation.
    #[test]
    fn triangle_files_decode_in_parallel_as_face_by_face() {
        let tris: Vec<Vec<i32>> = (0..5000).map(|i| vec![i, i + 1, i + 2]).collect();
        for big in [false, true] {
            let all = parse_ply(&binary_faces(&tris, big)).unwrap();
            let mut with_quad = tris.clone();
            with_quad.push(vec![0, 1, 2, 3]);
            let one_by_one = parse_ply(&binary_faces(&with_quad, big)).unwrap();
            assert_eq!(all.indices.len(), 5000);
            assert_eq!(all.indices[..], one_by_one.indices[..5000]);
            assert_eq!(one_by_one.indices[5000..], [[0, 1, 2], [0, 2, 3]]);
            for faces in [&tris, &with_quad] {
                let mut bad = faces.clone();
                bad[1234][1] = -5;
                bad[4000][0] = -6;
                let e = parse_ply(&binary_faces(&bad, big)).unwrap_err();
                assert!(e.contains("face 1234 refers to vertex -5"), "{e}");
            }
            let mut cut = binary_faces(&tris, big);
            cut.pop();
            assert!(parse_ply(&cut).is_err());
        }
    }

    /// Vertices of fixed records (decoded in parallel) give what the one-by-one decoding gives
    /// when an extra attribute sends the same records through it, in both byte orders.
    #[test]
    fn fixed_vertices_decode_in_parallel_as_one_by_one() {
        for big in [false, true] {
            let file = |extra: bool| {
                let fmt = if big { "binary_big_endian" } else { "binary_little_endian" };
                let props =
                    ["x", "y", "z", "nx", "ny", "nz", "u", "v"].map(|p| format!("property float {p}\n")).concat();
                let more = if extra { "property ushort extra_x\n" } else { "" };
                let mut src = format!("ply\nformat {fmt} 1.0\nelement vertex 3000\n{props}{more}element face 1\nproperty list uchar int vertex_indices\nend_header\n").into_bytes();
                for i in 0..3000 {
                    for k in 0..8 {
                        let x = (i * 8 + k) as f32 * 0.37 - 10.0;
                        src.extend(if big { x.to_be_bytes() } else { x.to_le_bytes() });
                    }
                    if extra {
                        src.extend(if big { 5u16.to_be_bytes() } else { 5u16.to_le_bytes() });
                    }
                }
                src.push(3);
                for i in [0i32, 1, 2] {
                    src.extend(if big { i.to_be_bytes() } else { i.to_le_bytes() });
                }
                parse_ply(&src).unwrap()
            };
            let (fast, slow) = (file(false), file(true));
            assert_eq!(fast.positions.len(), 3000);
            assert_eq!(fast.positions, slow.positions);
            assert_eq!(fast.normals, slow.normals);
            assert_eq!(fast.uvs, slow.uvs);
            assert_eq!(fast.positions[1], Vec3::new(-10.0 + 8.0 * 0.37, -10.0 + 9.0 * 0.37, -10.0 + 10.0 * 0.37));
            assert_eq!(fast.uvs[2], Vec2::new(-10.0 + 22.0 * 0.37, -10.0 + 23.0 * 0.37));
            assert!(fast.attributes.is_empty());
            assert_eq!(slow.attributes.len(), 1);
        }
    }

    #[test]
    fn bad_input_is_an_error() {
        let src = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n";
        let e = parse_ply(src).unwrap_err();
        assert!(e.contains("vertex 7"), "{e}");
        assert!(parse_ply(b"ply\nformat ascii 1.0\nend").is_err());
        // a header that claims far more vertices than the file holds is refused up front
        let huge = b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n\0\0\0\0";
        assert!(parse_ply(huge).unwrap_err().contains("more than the file"));
        // truncated data
        let cut = b"ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\0\0\0\0\0\0";
        assert!(parse_ply(cut).is_err());
    }
}
