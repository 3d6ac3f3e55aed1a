//! Mitsuba 3's `mesh_attribute` texture: a per-vertex or per-face value stored with a mesh
//! (PLY properties such as `vertex_color` or `face_weight`), looked up at a hit by its triangle
//! and barycentrics.
//!
//! The texture is created when the scene file names it, before the shapes it will be used on
//! are loaded, so it holds a table that the scene builder fills once every shape exists:
//! per shape index, the attribute's values laid out per face (vertex attributes expanded to
//! the face's three corners, so a lookup needs no index buffer). Cost: a lookup is O(1); the
//! table holds `3 · channels` floats a face for a vertex attribute, `channels` for a face
//! attribute, only for meshes that have the attribute.

use std::sync::OnceLock;

use super::TexPoint;
use crate::math::Rgb;

/// A named attribute as a mesh file gives it.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshAttribute {
    /// Mitsuba's name: `vertex_` or `face_` and the property's name (`vertex_color`).
    pub name: String,
    /// One value per face rather than per vertex.
    pub per_face: bool,
    /// Channels per value (1 to 4).
    pub channels: usize,
    /// `channels` floats per vertex (or face), as stored in the file: integers are not scaled
    /// to `[0, 1]`, as Mitsuba 3.9.1 reads them (checked: a `uchar` 128 reads 128).
    pub values: Vec<f32>,
}

/// An attribute's values bound to one shape, `channels` floats per face corner (vertex
/// attributes) or per face.
#[derive(Clone, Debug)]
pub struct BoundAttribute {
    pub per_face: bool,
    pub channels: usize,
    pub values: Vec<f32>,
}

impl BoundAttribute {
    /// The attribute of a mesh with faces `indices`, laid out per face.
    pub fn bind(a: &MeshAttribute, indices: &[[u32; 3]]) -> BoundAttribute {
        let ch = a.channels;
        if a.per_face {
            return BoundAttribute { per_face: true, channels: ch, values: a.values.clone() };
        }
        let mut values = Vec::with_capacity(indices.len() * 3 * ch);
        for t in indices {
            for &v in t {
                let at = v as usize * ch;
                match a.values.get(at..at + ch) {
                    Some(x) => values.extend_from_slice(x),
                    None => values.extend(std::iter::repeat_n(0.0, ch)),
                }
            }
        }
        BoundAttribute { per_face: false, channels: ch, values }
    }

    /// The value at face `prim`, barycentrics `(b1, b2)`; up to three channels.
    #[inline]
    fn eval(&self, p: &TexPoint) -> [f32; 3] {
        let ch = self.channels;
        let mut out = [0.0; 3];
        let n = ch.min(3);
        if self.per_face {
            if let Some(v) = self.values.get(p.prim as usize * ch..(p.prim as usize + 1) * ch) {
                out[..n].copy_from_slice(&v[..n]);
            }
        } else {
            let at = p.prim as usize * 3 * ch;
            let Some(v) = self.values.get(at..at + 3 * ch) else { return out };
            let w = [1.0 - p.bary.x - p.bary.y, p.bary.x, p.bary.y];
            for (c, o) in out.iter_mut().enumerate().take(n) {
                *o = w[0] * v[c] + w[1] * v[ch + c] + w[2] * v[2 * ch + c];
            }
        }
        out
    }
}

/// The `mesh_attribute` texture (see the module).
#[derive(Debug)]
pub struct AttributeTexture {
    pub name: String,
    /// Factor on the values (Mitsuba's `scale`).
    pub scale: f32,
    table: OnceLock<Vec<Option<BoundAttribute>>>,
}

impl AttributeTexture {
    pub fn new(name: String, scale: f32) -> AttributeTexture {
        AttributeTexture { name, scale, table: OnceLock::new() }
    }

    /// Sets the per-shape values (once; later calls are ignored).
    pub fn bind(&self, per_shape: Vec<Option<BoundAttribute>>) {
        let _ = self.table.set(per_shape);
    }

    /// The value at `p` as a colour (a one-channel attribute on every channel); black where
    /// the shape has no such attribute or the point is not on a mesh.
    #[inline]
    pub fn eval(&self, p: &TexPoint) -> Rgb {
        let Some(a) = self.table.get().and_then(|t| t.get(p.shape as usize)).and_then(|a| a.as_ref()) else {
            return Rgb::BLACK;
        };
        let v = a.eval(p);
        let c = if a.channels == 1 { Rgb::splat(v[0]) } else { Rgb::new(v[0], v[1], v[2]) };
        c * self.scale
    }

    /// The value as a scalar: a one-channel attribute's value, else the luminance.
    #[inline]
    pub fn eval_1(&self, p: &TexPoint) -> f32 {
        self.eval(p).luminance()
    }

    /// Mean over the bound values (for sampling weights).
    pub fn mean(&self) -> Rgb {
        let mut sum = Rgb::BLACK;
        let mut n = 0usize;
        for a in self.table.get().into_iter().flatten().flatten() {
            for v in a.values.chunks_exact(a.channels) {
                let c = |i: usize| v.get(i).copied().unwrap_or(0.0);
                sum += if a.channels == 1 { Rgb::splat(v[0]) } else { Rgb::new(c(0), c(1), c(2)) };
                n += 1;
            }
        }
        if n == 0 { Rgb::BLACK } else { sum / n as f32 * self.scale }
    }

    /// Largest value of any channel.
    pub fn max_value(&self) -> f32 {
        let m = self
            .table
            .get()
            .into_iter()
            .flatten()
            .flatten()
            // the channels that lookups return (at most three)
            .flat_map(|a| a.values.chunks_exact(a.channels).flat_map(|v| v.iter().take(3).copied()))
            .fold(0.0f32, f32::max);
        m * self.scale.abs()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec2;

    #[test]
    fn vertex_attributes_interpolate_and_face_attributes_are_constant() {
        let indices = [[0, 1, 2], [2, 1, 3]];
        let vertex = MeshAttribute {
            name: "vertex_color".into(),
            per_face: false,
            channels: 3,
            values: vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0],
        };
        let face = MeshAttribute { name: "face_weight".into(), per_face: true, channels: 1, values: vec![0.25, 0.75] };
        let tv = AttributeTexture::new("vertex_color".into(), 1.0);
        tv.bind(vec![None, Some(BoundAttribute::bind(&vertex, &indices))]);
        let tf = AttributeTexture::new("face_weight".into(), 2.0);
        tf.bind(vec![None, Some(BoundAttribute::bind(&face, &indices))]);
        let at = |prim, b1, b2| TexPoint { st: Vec2::ZERO, shape: 1, prim, bary: Vec2::new(b1, b2), ..TexPoint::ZERO };
        // barycentrics (b1, b2) weight the triangle's second and third corners
        assert_eq!(tv.eval(&at(0, 0.0, 0.0)), Rgb::new(1.0, 0.0, 0.0));
        assert_eq!(tv.eval(&at(0, 0.5, 0.5)), Rgb::new(0.0, 0.5, 0.5));
        assert_eq!(tv.eval(&at(1, 0.0, 1.0)), Rgb::WHITE);
        assert_eq!(tf.eval_1(&at(1, 0.3, 0.3)), 1.5);
        // other shapes and points off any shape read black
        assert_eq!(tv.eval(&TexPoint { shape: 0, ..at(0, 0.0, 0.0) }), Rgb::BLACK);
        assert_eq!(tv.eval(&TexPoint::ZERO), Rgb::BLACK);
    }

    /// Two- and four-channel attributes (`p_x p_y`, `r g b a`) read their first three channels.
    #[test]
    fn any_channel_count_reads_and_averages() {
        for ch in [2usize, 4] {
            let a = MeshAttribute { name: "vertex_p".into(), per_face: true, channels: ch, values: vec![0.5; 2 * ch] };
            let t = AttributeTexture::new("vertex_p".into(), 1.0);
            t.bind(vec![Some(BoundAttribute::bind(&a, &[[0, 1, 2], [0, 2, 3]]))]);
            let at = TexPoint { shape: 0, prim: 1, ..TexPoint::ZERO };
            let expect = Rgb::new(0.5, 0.5, if ch == 2 { 0.0 } else { 0.5 });
            assert_eq!(t.eval(&at), expect);
            assert_eq!(t.mean(), expect);
            assert_eq!(t.max_value(), 0.5);
        }
    }
}
