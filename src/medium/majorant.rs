//! A coarse grid of extinction majorants over a grid medium (pbrt-v4's 16³ majorant grid): a
//! ray is walked through its cells by a 3D DDA, each cell giving the largest extinction any
//! point inside it can have, so thin regions are crossed with few tentative collisions.
//! The medium fills the box of its extinction volume (as in Mitsuba); walks cover only the
//! part of a ray inside it, and a medium without a box has its global majorant everywhere.
//!
//! Cost: building reads every voxel once per cell it touches (about 8× the grid); a walk
//! visits O(cells crossed) cells.

use super::volume::{GridVolume, Volume};
use crate::math::{Ray, Rgb, Transform, Vec3};

/// Cells per axis (at most; fewer for smaller grids).
const MAJORANT_RES: usize = 16;

/// Majorants of `scale · σ_t(x)`.
#[derive(Clone, Debug)]
pub struct MajorantGrid {
    global: Rgb,
    /// Per-cell majorants, `x` fastest; empty for constant volumes.
    cells: Vec<Rgb>,
    res: [usize; 3],
    /// World → the unit cube the medium fills (`None`: all space).
    to_local: Option<Transform>,
}

impl MajorantGrid {
    /// The majorants of `scale · sigma_t` over the unit cube of `extent` (a grid volume's own
    /// placement wins), or over all space.
    pub fn new(sigma_t: &Volume, scale: f32, extent: Option<Transform>) -> MajorantGrid {
        let scale = scale.max(0.0);
        match sigma_t {
            Volume::Constant(v) => {
                MajorantGrid { global: (*v * scale).max(0.0), cells: Vec::new(), res: [0; 3], to_local: extent }
            }
            Volume::Grid(GridVolume { grid, to_local }) => {
                let res = [grid.res[0].min(MAJORANT_RES), grid.res[1].min(MAJORANT_RES), grid.res[2].min(MAJORANT_RES)];
                let mut cells = Vec::with_capacity(res[0] * res[1] * res[2]);
                for z in 0..res[2] {
                    for y in 0..res[1] {
                        for x in 0..res[0] {
                            let lo =
                                Vec3::new(x as f32 / res[0] as f32, y as f32 / res[1] as f32, z as f32 / res[2] as f32);
                            let hi = Vec3::new(
                                (x + 1) as f32 / res[0] as f32,
                                (y + 1) as f32 / res[1] as f32,
                                (z + 1) as f32 / res[2] as f32,
                            );
                            cells.push((grid.max_in(lo, hi) * scale).max(0.0));
                        }
                    }
                }
                MajorantGrid { global: (grid.max() * scale).max(0.0), cells, res, to_local: Some(*to_local) }
            }
        }
    }

    /// The largest extinction anywhere.
    pub fn global(&self) -> Rgb {
        self.global
    }

    /// Calls `f(t0, t1, σ_maj)` for consecutive pieces of `[0, t_max]` along `ray`, `σ_maj` per
    /// unit of `t` (`scale` = the length of the ray's direction), until `f` returns false.
    pub fn walk(&self, ray: &Ray, t_max: f32, scale: f32, mut f: impl FnMut(f32, f32, Rgb) -> bool) -> bool {
        let Some(to_local) = &self.to_local else {
            return f(0.0, t_max, self.global * scale);
        };
        let o = to_local.point(ray.o);
        let d = to_local.vector(ray.d);
        let global = self.global * scale;
        let Some((ta, tb)) = unit_cube_span(o, d, t_max) else { return true };
        if self.cells.is_empty() {
            return f(ta, tb, global);
        }
        // DDA through the cells from ta to tb
        let p = o + d * ta;
        let mut cell = [0isize; 3];
        let mut next = [f32::INFINITY; 3];
        let mut delta = [f32::INFINITY; 3];
        let mut step = [0isize; 3];
        for a in 0..3 {
            let n = self.res[a] as isize;
            cell[a] = ((p[a] * n as f32) as isize).clamp(0, n - 1);
            if d[a] > 0.0 {
                step[a] = 1;
                next[a] = ta + ((cell[a] + 1) as f32 / n as f32 - p[a]) / d[a];
                delta[a] = 1.0 / (n as f32 * d[a]);
            } else if d[a] < 0.0 {
                step[a] = -1;
                next[a] = ta + (cell[a] as f32 / n as f32 - p[a]) / d[a];
                delta[a] = -1.0 / (n as f32 * d[a]);
            }
        }
        let mut t = ta;
        loop {
            let a = if next[0] < next[1] {
                if next[0] < next[2] { 0 } else { 2 }
            } else if next[1] < next[2] {
                1
            } else {
                2
            };
            let t1 = next[a].min(tb).max(t);
            let i = ((cell[2] as usize * self.res[1]) + cell[1] as usize) * self.res[0] + cell[0] as usize;
            if !f(t, t1, self.cells[i] * scale) {
                return false;
            }
            if t1 >= tb {
                break;
            }
            t = t1;
            cell[a] += step[a];
            if cell[a] < 0 || cell[a] >= self.res[a] as isize {
                // rounding left the cube early: the rest of it under the global bound
                if t < tb && !f(t, tb, global) {
                    return false;
                }
                break;
            }
            next[a] += delta[a];
        }
        true
    }

    /// The part `[ta, tb]` of `[0, t_max]` along `o + t d` (world space) inside the medium's
    /// box (all of it without one); `None` where the ray misses the box.
    pub(super) fn box_span(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<(f32, f32)> {
        match &self.to_local {
            None => (0.0 < t_max).then_some((0.0, t_max)),
            Some(to_local) => unit_cube_span(to_local.point(o), to_local.vector(d), t_max),
        }
    }

    /// True when world point `p` lies in the medium's box. Cost: one point transform.
    #[inline]
    pub fn contains(&self, p: Vec3) -> bool {
        let Some(to_local) = &self.to_local else { return true };
        let q = to_local.point(p);
        (0..3).all(|a| (0.0..=1.0).contains(&q[a]))
    }
}

/// The part `[ta, tb]` of `[0, t_max]` along `o + t d` inside the unit cube; `None` where the
/// ray misses it.
fn unit_cube_span(o: Vec3, d: Vec3, t_max: f32) -> Option<(f32, f32)> {
    let (mut ta, mut tb) = (0.0f32, t_max);
    for a in 0..3 {
        if d[a] == 0.0 {
            if o[a] < 0.0 || o[a] > 1.0 {
                return None;
            }
            continue;
        }
        let (t0, t1) = ((0.0 - o[a]) / d[a], (1.0 - o[a]) / d[a]);
        ta = ta.max(t0.min(t1));
        tb = tb.min(t0.max(t1));
    }
    (ta < tb).then_some((ta, tb))
}
