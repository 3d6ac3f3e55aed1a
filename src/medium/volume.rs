//! Volume data: values over space that media read their coefficients from (Mitsuba's
//! `constvolume` and `gridvolume`).
//!
//! A grid is Mitsuba's binary `.vol` file: the bytes `VOL`, version 3, an `i32` encoding (1:
//! `f32`), the resolution `x y z` (`i32`), the channel count (1 or 3), a bounding box (six
//! `f32`), then `x·y·z·channels` values with `x` varying fastest. The grid fills the unit cube
//! of its local space (`to_world` places it; with `use_grid_bbox`, the file's box instead),
//! voxel `i` centred at `(i + ½)/res`, values interpolated trilinearly and clamped to the
//! edge voxels outside the cube, as Mitsuba 3 does.
//!
//! Cost: a lookup reads 8 voxels; memory is 4 bytes per value.

use std::sync::Arc;

use crate::math::{Aabb, Rgb, Transform, Vec3};

/// A 3D grid of 1- or 3-channel values in its local unit cube.
#[derive(Clone, Debug)]
pub struct VolumeGrid {
    pub res: [usize; 3],
    pub channels: usize,
    data: Vec<f32>,
    /// The bounding box stored in the file.
    pub file_bbox: Aabb,
}

impl VolumeGrid {
    /// Parses a `.vol` file's bytes. Errors say what is wrong with the file.
    pub fn parse(bytes: &[u8]) -> Result<VolumeGrid, String> {
        if bytes.len() < 48 || &bytes[..3] != b"VOL" {
            return Err("not a Mitsuba volume file (it must start with 'VOL' and a 48-byte header)".into());
        }
        if bytes[3] != 3 {
            return Err(format!("volume file version {} is not supported (only version 3)", bytes[3]));
        }
        let i32_at = |o: usize| i32::from_le_bytes(bytes[o..o + 4].try_into().unwrap());
        let f32_at = |o: usize| f32::from_le_bytes(bytes[o..o + 4].try_into().unwrap());
        let encoding = i32_at(4);
        if encoding != 1 {
            return Err(format!("volume encoding {encoding} is not supported (only 1: 32-bit floats)"));
        }
        let (x, y, z, c) = (i32_at(8), i32_at(12), i32_at(16), i32_at(20));
        if x <= 0 || y <= 0 || z <= 0 {
            return Err(format!("volume resolution {x}×{y}×{z} is not positive"));
        }
        if c != 1 && c != 3 {
            return Err(format!("volumes with {c} channels are not supported (1 or 3)"));
        }
        // (2³¹)³ cells overflow even u64: a size that large is refused, not wrapped
        let need = (x as u64)
            .checked_mul(y as u64)
            .and_then(|n| n.checked_mul(z as u64))
            .and_then(|n| n.checked_mul(c as u64))
            .and_then(|n| n.checked_mul(4))
            .and_then(|n| n.checked_add(48))
            .unwrap_or(u64::MAX);
        if (bytes.len() as u64) < need {
            return Err(format!(
                "the file holds {} bytes, but a {x}×{y}×{z} grid of {c} channel(s) needs {need}",
                bytes.len()
            ));
        }
        let bmin = Vec3::new(f32_at(24), f32_at(28), f32_at(32));
        let bmax = Vec3::new(f32_at(36), f32_at(40), f32_at(44));
        let data: Vec<f32> = bytes[48..need as usize]
            .chunks_exact(4)
            .map(|b| {
                let v = f32::from_le_bytes(b.try_into().unwrap());
                if v.is_finite() { v } else { 0.0 }
            })
            .collect();
        Ok(VolumeGrid {
            res: [x as usize, y as usize, z as usize],
            channels: c as usize,
            data,
            file_bbox: Aabb::new(bmin.min(bmax), bmin.max(bmax)),
        })
    }

    /// A grid from values (`x` fastest, `channels` per voxel).
    pub fn from_values(res: [usize; 3], channels: usize, data: Vec<f32>) -> VolumeGrid {
        assert_eq!(data.len(), res[0] * res[1] * res[2] * channels);
        VolumeGrid { res, channels, data, file_bbox: Aabb::new(Vec3::ZERO, Vec3::ONE) }
    }

    /// The grid as a Mitsuba `.vol` file's bytes, which [`VolumeGrid::parse`] reads back.
    /// Cost: O(voxels).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut b = b"VOL".to_vec();
        b.push(3);
        let header = [1, self.res[0] as i32, self.res[1] as i32, self.res[2] as i32, self.channels as i32];
        for v in header {
            b.extend_from_slice(&v.to_le_bytes());
        }
        for v in self.file_bbox.min.to_array().into_iter().chain(self.file_bbox.max.to_array()) {
            b.extend_from_slice(&v.to_le_bytes());
        }
        for v in &self.data {
            b.extend_from_slice(&v.to_le_bytes());
        }
        b
    }

    /// The index of voxel `(x, y, z)` (clamped to the grid), `x` fastest.
    #[inline]
    pub(super) fn voxel_index(&self, x: isize, y: isize, z: isize) -> usize {
        let cx = x.clamp(0, self.res[0] as isize - 1) as usize;
        let cy = y.clamp(0, self.res[1] as isize - 1) as usize;
        let cz = z.clamp(0, self.res[2] as isize - 1) as usize;
        (cz * self.res[1] + cy) * self.res[0] + cx
    }

    /// Number of voxels.
    pub fn voxel_count(&self) -> usize {
        self.res[0] * self.res[1] * self.res[2]
    }

    /// The value of voxel `i` (an index of [`VolumeGrid::voxel_index`]'s order).
    #[inline]
    pub fn voxel_value(&self, i: usize) -> Rgb {
        let i = i * self.channels;
        if self.channels == 1 {
            Rgb::splat(self.data[i])
        } else {
            Rgb::new(self.data[i], self.data[i + 1], self.data[i + 2])
        }
    }

    /// The value of voxel `(x, y, z)` (clamped to the grid).
    #[inline]
    fn voxel(&self, x: isize, y: isize, z: isize) -> Rgb {
        self.voxel_value(self.voxel_index(x, y, z))
    }

    /// Trilinear value at `p` in the unit cube (clamped outside).
    #[inline]
    pub fn lookup(&self, p: Vec3) -> Rgb {
        self.lookup_with(p, Rgb::BLACK, |i| self.voxel_value(i))
    }

    /// The trilinear combination at `p` (unit cube, clamped outside) of `value(i)` over the
    /// eight voxels `i` it reads; `fallback` where `p` is not finite. [`VolumeGrid::lookup`]
    /// is this with the voxels' values; spectral transport converts each voxel first, as
    /// Mitsuba 3 does. Cost: eight calls of `value`.
    #[inline]
    pub fn lookup_with<T>(&self, p: Vec3, fallback: T, value: impl Fn(usize) -> T) -> T
    where
        T: Copy + std::ops::Add<Output = T> + std::ops::Mul<f32, Output = T>,
    {
        let c = [p.x * self.res[0] as f32 - 0.5, p.y * self.res[1] as f32 - 0.5, p.z * self.res[2] as f32 - 0.5];
        if !(c[0].is_finite() && c[1].is_finite() && c[2].is_finite()) {
            return fallback;
        }
        let f = [c[0].floor(), c[1].floor(), c[2].floor()];
        let (x, y, z) = (f[0] as isize, f[1] as isize, f[2] as isize);
        let (tx, ty, tz) = (c[0] - f[0], c[1] - f[1], c[2] - f[2]);
        let lerp = |a: T, b: T, t: f32| a * (1.0 - t) + b * t;
        let v = |dx: isize, dy: isize, dz: isize| value(self.voxel_index(x + dx, y + dy, z + dz));
        let x00 = lerp(v(0, 0, 0), v(1, 0, 0), tx);
        let x10 = lerp(v(0, 1, 0), v(1, 1, 0), tx);
        let x01 = lerp(v(0, 0, 1), v(1, 0, 1), tx);
        let x11 = lerp(v(0, 1, 1), v(1, 1, 1), tx);
        lerp(lerp(x00, x10, ty), lerp(x01, x11, ty), tz)
    }

    /// The largest value per channel of the voxels whose interpolation can reach the box
    /// `[lo, hi]` of the unit cube (clamped to the grid).
    pub fn max_in(&self, lo: Vec3, hi: Vec3) -> Rgb {
        let range = |l: f32, h: f32, n: usize| {
            let a = ((l * n as f32 - 0.5).floor() as isize).clamp(0, n as isize - 1);
            let b = ((h * n as f32 - 0.5).floor() as isize + 1).clamp(0, n as isize - 1);
            (a, b)
        };
        let (x0, x1) = range(lo.x, hi.x, self.res[0]);
        let (y0, y1) = range(lo.y, hi.y, self.res[1]);
        let (z0, z1) = range(lo.z, hi.z, self.res[2]);
        let mut m = Rgb::BLACK;
        for z in z0..=z1 {
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let v = self.voxel(x, y, z);
                    m = Rgb::new(m.r.max(v.r), m.g.max(v.g), m.b.max(v.b));
                }
            }
        }
        m
    }

    /// The largest value per channel.
    pub fn max(&self) -> Rgb {
        self.max_in(Vec3::ZERO, Vec3::ONE)
    }

    /// Bytes held.
    pub fn memory(&self) -> usize {
        self.data.len() * 4
    }
}

/// A grid placed in the world.
#[derive(Clone, Debug)]
pub struct GridVolume {
    pub grid: Arc<VolumeGrid>,
    /// World → the grid's unit cube.
    pub to_local: Transform,
}

impl GridVolume {
    /// Places `grid` by `to_world` (of its unit cube, or with `use_grid_bbox` of the box in its
    /// file).
    pub fn new(grid: Arc<VolumeGrid>, to_world: &Transform, use_grid_bbox: bool) -> Option<GridVolume> {
        let mut to_local = to_world.inverse();
        if use_grid_bbox {
            let b = grid.file_bbox;
            let e = b.extent();
            if !(e.x > 0.0 && e.y > 0.0 && e.z > 0.0) {
                return None;
            }
            let m = crate::math::Mat4::from_scale(Vec3::ONE / e) * crate::math::Mat4::from_translation(-b.min);
            to_local = Transform::new(m * to_local.m)?;
        }
        Some(GridVolume { grid, to_local })
    }
}

/// Values over space.
#[derive(Clone, Debug)]
pub enum Volume {
    Constant(Rgb),
    Grid(GridVolume),
}

impl Volume {
    /// The value at world point `p`.
    #[inline]
    pub fn eval(&self, p: Vec3) -> Rgb {
        match self {
            Volume::Constant(v) => *v,
            Volume::Grid(g) => g.grid.lookup(g.to_local.point(p)),
        }
    }

    /// The largest value per channel anywhere.
    pub fn max(&self) -> Rgb {
        match self {
            Volume::Constant(v) => *v,
            Volume::Grid(g) => g.grid.max(),
        }
    }

    /// True when the value is the same everywhere.
    pub fn is_constant(&self) -> bool {
        matches!(self, Volume::Constant(_))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(res: [i32; 3], channels: i32) -> Vec<u8> {
        let mut b = b"VOL".to_vec();
        b.push(3);
        for v in [1, res[0], res[1], res[2], channels] {
            b.extend_from_slice(&v.to_le_bytes());
        }
        for v in [0.0f32, 0.0, 0.0, 1.0, 1.0, 1.0] {
            b.extend_from_slice(&v.to_le_bytes());
        }
        b
    }

    /// The layout Mitsuba 3 writes (checked against `mi.VolumeGrid(...).write` and its
    /// `gridvolume` lookups): x fastest, voxel centres at (i + ½)/res, clamped outside.
    #[test]
    fn grid_reads_x_fastest_and_interpolates_between_voxel_centres() {
        let mut b = header([4, 4, 4], 1);
        for z in 0..4 {
            for y in 0..4 {
                for x in 0..4 {
                    b.extend_from_slice(&((x + 10 * y + 100 * z) as f32).to_le_bytes());
                }
            }
        }
        let g = VolumeGrid::parse(&b).unwrap();
        let at = |x: f32, y: f32, z: f32| g.lookup(Vec3::new(x, y, z)).r;
        assert_eq!(at(0.125, 0.125, 0.125), 0.0);
        assert_eq!(at(0.375, 0.125, 0.125), 1.0);
        assert!((at(0.25, 0.125, 0.125) - 0.5).abs() < 1e-6);
        assert_eq!(at(-0.5, 0.125, 0.125), 0.0);
        assert_eq!(at(1.5, 0.125, 0.125), 3.0);
        assert_eq!(at(0.125, 0.375, 0.125), 10.0);
        assert_eq!(at(0.125, 0.125, 0.375), 100.0);
        assert_eq!(g.max().r, 333.0);
        // a box's maximum covers every value interpolated inside it
        let m = g.max_in(Vec3::new(0.1, 0.1, 0.1), Vec3::new(0.3, 0.3, 0.3)).r;
        assert!(m >= at(0.3, 0.3, 0.3) && m >= 111.0);
    }

    /// Writing a grid and parsing it back gives the same grid, voxel for voxel.
    #[test]
    fn written_grids_read_back() {
        let data: Vec<f32> = (0..2 * 3 * 4 * 3).map(|i| i as f32 * 0.25).collect();
        let g = VolumeGrid::from_values([2, 3, 4], 3, data);
        let back = VolumeGrid::parse(&g.to_bytes()).unwrap();
        assert_eq!((back.res, back.channels), (g.res, g.channels));
        assert_eq!(back.data, g.data);
        assert_eq!((back.file_bbox.min, back.file_bbox.max), (g.file_bbox.min, g.file_bbox.max));
    }

    #[test]
    fn bad_volume_files_are_refused_with_a_reason() {
        assert!(VolumeGrid::parse(b"VOX").unwrap_err().contains("not a Mitsuba volume"));
        let mut short = header([2, 2, 2], 1);
        short.extend_from_slice(&[0u8; 8]);
        assert!(VolumeGrid::parse(&short).unwrap_err().contains("needs"));
        let mut v2 = header([1, 1, 1], 1);
        v2[3] = 2;
        assert!(VolumeGrid::parse(&v2).unwrap_err().contains("version 2"));
        let two = header([1, 1, 1], 2);
        assert!(VolumeGrid::parse(&two).unwrap_err().contains("2 channels"));
        let neg = header([-1, 1, 1], 1);
        assert!(VolumeGrid::parse(&neg).unwrap_err().contains("not positive"));
        let huge = header([i32::MAX, i32::MAX, i32::MAX], 3);
        assert!(VolumeGrid::parse(&huge).is_err());
    }
}
