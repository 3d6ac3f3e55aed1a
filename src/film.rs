//! Sample accumulation with reconstruction filters, in tiles that are merged in a fixed order
//! so that images are bit-identical at any thread count.
//!
//! Each sample is splatted with filter weight `w` into every pixel within the filter radius;
//! a pixel's value is `Σ w·L / Σ w` (Mitsuba 3's image block). Sample positions are uniform in
//! their pixel.

use crate::math::{Rgb, Vec2};

/// A pixel reconstruction filter (Mitsuba's `rfilter` plugins, with their default sizes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Filter {
    Box,
    /// Triangle filter of the given radius (default 1 px).
    Tent {
        radius: f32,
    },
    /// Truncated Gaussian of standard deviation `stddev` (default 0.5 px), radius 4σ.
    Gaussian {
        stddev: f32,
    },
    /// Mitchell-Netravali with parameters `b`, `c` (radius 2 px); Catmull-Rom is b = 0, c = 0.5.
    Mitchell {
        b: f32,
        c: f32,
    },
    /// Windowed sinc with `lobes` lobes (radius = lobes px).
    Lanczos {
        lobes: u32,
    },
}

impl Filter {
    /// Support radius in pixels.
    pub fn radius(&self) -> f32 {
        match *self {
            Filter::Box => 0.5,
            Filter::Tent { radius } => radius,
            Filter::Gaussian { stddev } => 4.0 * stddev,
            Filter::Mitchell { .. } => 2.0,
            Filter::Lanczos { lobes } => lobes as f32,
        }
    }

    /// Separable 1D weight at offset `x` from a pixel centre.
    #[inline]
    pub fn eval_1d(&self, x: f32) -> f32 {
        let x = x.abs();
        match *self {
            Filter::Box => {
                if x <= 0.5 {
                    1.0
                } else {
                    0.0
                }
            }
            Filter::Tent { radius } => (1.0 - x / radius).max(0.0),
            Filter::Gaussian { stddev } => {
                let alpha = -1.0 / (2.0 * stddev * stddev);
                let r = 4.0 * stddev;
                ((alpha * x * x).exp() - (alpha * r * r).exp()).max(0.0)
            }
            Filter::Mitchell { b, c } => {
                if x < 1.0 {
                    ((12.0 - 9.0 * b - 6.0 * c) * x * x * x + (-18.0 + 12.0 * b + 6.0 * c) * x * x + (6.0 - 2.0 * b))
                        / 6.0
                } else if x < 2.0 {
                    ((-b - 6.0 * c) * x * x * x
                        + (6.0 * b + 30.0 * c) * x * x
                        + (-12.0 * b - 48.0 * c) * x
                        + (8.0 * b + 24.0 * c))
                        / 6.0
                } else {
                    0.0
                }
            }
            Filter::Lanczos { lobes } => {
                let l = lobes as f32;
                if x >= l {
                    0.0
                } else if x < 1e-5 {
                    1.0
                } else {
                    let px = std::f32::consts::PI * x;
                    (px.sin() / px) * ((px / l).sin() / (px / l))
                }
            }
        }
    }
}

/// Accumulated samples of a rectangle of pixels (a tile plus the filter's border), with any
/// number of colour layers (the image and its AOVs). Memory: `(3·layers + 1)` floats a pixel.
#[derive(Clone, Debug)]
pub struct FilmTile {
    /// Pixel rectangle covered, including the border: `[x0, x0 + w) × [y0, y0 + h)`.
    pub x0: i32,
    pub y0: i32,
    pub w: usize,
    pub h: usize,
    layers: usize,
    filter: Filter,
    data: Vec<f32>,
    /// Samples that were NaN or infinite and were replaced by black.
    pub nonfinite: u64,
}

impl FilmTile {
    /// A tile for the pixels `[x0, x1) × [y0, y1)`; the border is added here.
    pub fn new(x0: u32, y0: u32, x1: u32, y1: u32, layers: usize, filter: Filter) -> FilmTile {
        let b = (filter.radius() - 0.5).ceil().max(0.0) as i32;
        let (x0, y0) = (x0 as i32 - b, y0 as i32 - b);
        let w = (x1 as i32 + b - x0) as usize;
        let h = (y1 as i32 + b - y0) as usize;
        FilmTile { x0, y0, w, h, layers, filter, data: vec![0.0; w * h * (3 * layers + 1)], nonfinite: 0 }
    }

    /// Splats one sample at film position `pos` (pixels) with a value per layer.
    #[inline]
    pub fn add_sample(&mut self, pos: Vec2, values: &[Rgb]) {
        debug_assert_eq!(values.len(), self.layers);
        let stride = 3 * self.layers + 1;
        let mut clean = [Rgb::BLACK; 8];
        let n = values.len().min(8);
        for (c, v) in clean.iter_mut().zip(values) {
            *c = if v.is_finite() {
                *v
            } else {
                self.nonfinite += 1;
                Rgb::BLACK
            };
        }
        debug_assert!(values.iter().all(|v| v.is_finite()), "non-finite sample {values:?}");
        if self.filter == Filter::Box {
            let (px, py) = (pos.x.floor() as i32 - self.x0, pos.y.floor() as i32 - self.y0);
            if px < 0 || py < 0 || px as usize >= self.w || py as usize >= self.h {
                return;
            }
            let o = (py as usize * self.w + px as usize) * stride;
            for (l, v) in clean[..n].iter().enumerate() {
                self.data[o + 3 * l] += v.r;
                self.data[o + 3 * l + 1] += v.g;
                self.data[o + 3 * l + 2] += v.b;
            }
            self.data[o + stride - 1] += 1.0;
            return;
        }
        let r = self.filter.radius();
        let xa = (pos.x - r - 0.5).ceil() as i32;
        let xb = (pos.x + r - 0.5).floor() as i32;
        let ya = (pos.y - r - 0.5).ceil() as i32;
        let yb = (pos.y + r - 0.5).floor() as i32;
        for y in ya..=yb {
            let ty = y - self.y0;
            if ty < 0 || ty as usize >= self.h {
                continue;
            }
            let wy = self.filter.eval_1d(pos.y - (y as f32 + 0.5));
            if wy == 0.0 {
                continue;
            }
            for x in xa..=xb {
                let tx = x - self.x0;
                if tx < 0 || tx as usize >= self.w {
                    continue;
                }
                let w = wy * self.filter.eval_1d(pos.x - (x as f32 + 0.5));
                if w == 0.0 {
                    continue;
                }
                let o = (ty as usize * self.w + tx as usize) * stride;
                for (l, v) in clean[..n].iter().enumerate() {
                    self.data[o + 3 * l] += w * v.r;
                    self.data[o + 3 * l + 1] += w * v.g;
                    self.data[o + 3 * l + 2] += w * v.b;
                }
                self.data[o + stride - 1] += w;
            }
        }
    }
}

/// The image being rendered: weighted sums per pixel, in f64 so that long renders keep their
/// precision.
#[derive(Clone, Debug)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    pub filter: Filter,
    layers: usize,
    data: Vec<f64>,
    nonfinite: u64,
}

impl Film {
    /// Memory this film needs, in bytes (for the budget check before allocating).
    pub fn memory_estimate(width: u32, height: u32, layers: usize) -> u64 {
        width as u64 * height as u64 * (3 * layers as u64 + 1) * 8
    }

    /// An empty film with `layers` colour layers.
    pub fn new(width: u32, height: u32, layers: usize, filter: Filter) -> Film {
        let n = width as usize * height as usize * (3 * layers + 1);
        Film { width, height, filter, layers, data: vec![0.0; n], nonfinite: 0 }
    }

    /// Number of colour layers.
    pub fn layers(&self) -> usize {
        self.layers
    }

    /// A tile for pixels `[x0, x1) × [y0, y1)` matching this film's filter and layers.
    pub fn tile(&self, x0: u32, y0: u32, x1: u32, y1: u32) -> FilmTile {
        FilmTile::new(x0, y0, x1, y1, self.layers, self.filter)
    }

    /// Adds a tile's sums (the part inside the image). Merge tiles in a fixed order for
    /// reproducible results.
    pub fn merge(&mut self, tile: &FilmTile) {
        let stride = 3 * self.layers + 1;
        self.nonfinite += tile.nonfinite;
        for ty in 0..tile.h {
            let y = tile.y0 + ty as i32;
            if y < 0 || y >= self.height as i32 {
                continue;
            }
            for tx in 0..tile.w {
                let x = tile.x0 + tx as i32;
                if x < 0 || x >= self.width as i32 {
                    continue;
                }
                let src = (ty * tile.w + tx) * stride;
                let dst = (y as usize * self.width as usize + x as usize) * stride;
                for k in 0..stride {
                    self.data[dst + k] += tile.data[src + k] as f64;
                }
            }
        }
    }

    /// Samples that were replaced by black because they were NaN or infinite.
    pub fn nonfinite_samples(&self) -> u64 {
        self.nonfinite
    }

    /// The normalised image of `layer`: `Σ w·L / Σ w` per pixel (black where no weight).
    pub fn develop(&self, layer: usize) -> Vec<Rgb> {
        let stride = 3 * self.layers + 1;
        self.data
            .chunks_exact(stride)
            .map(|p| {
                let w = p[stride - 1];
                if w == 0.0 {
                    return Rgb::BLACK;
                }
                let c =
                    Rgb::new((p[3 * layer] / w) as f32, (p[3 * layer + 1] / w) as f32, (p[3 * layer + 2] / w) as f32);
                if c.is_finite() { c } else { Rgb::BLACK }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_filter_keeps_samples_in_their_pixel() {
        let mut film = Film::new(4, 4, 1, Filter::Box);
        let mut t = film.tile(0, 0, 4, 4);
        t.add_sample(Vec2::new(1.2, 2.9), &[Rgb::splat(2.0)]);
        t.add_sample(Vec2::new(1.8, 2.1), &[Rgb::splat(4.0)]);
        film.merge(&t);
        let img = film.develop(0);
        assert_eq!(img[2 * 4 + 1], Rgb::splat(3.0));
        assert_eq!(img[0], Rgb::BLACK);
    }

    #[test]
    fn wide_filters_reach_neighbours_across_tiles() {
        for f in [
            Filter::Tent { radius: 1.0 },
            Filter::Gaussian { stddev: 0.5 },
            Filter::Mitchell { b: 1.0 / 3.0, c: 1.0 / 3.0 },
        ] {
            let mut film = Film::new(8, 8, 1, f);
            // a constant image stays constant whatever the tiling
            for (x0, x1) in [(0, 3), (3, 8)] {
                let mut t = film.tile(x0, 0, x1, 8);
                for y in 0..8 {
                    for x in x0..x1 {
                        for s in 0..4 {
                            let p = Vec2::new(
                                x as f32 + 0.25 + 0.5 * (s % 2) as f32,
                                y as f32 + 0.25 + 0.5 * (s / 2) as f32,
                            );
                            t.add_sample(p, &[Rgb::splat(0.7)]);
                        }
                    }
                }
                film.merge(&t);
            }
            for c in film.develop(0) {
                assert!((c.r - 0.7).abs() < 1e-5, "{f:?}: {c:?}");
            }
        }
    }

    #[test]
    fn nan_samples_are_counted_not_kept() {
        let mut film = Film::new(2, 2, 1, Filter::Box);
        let mut t = film.tile(0, 0, 2, 2);
        t.add_sample(Vec2::new(0.5, 0.5), &[Rgb::splat(1.0)]);
        // in release builds a NaN sample becomes black and is counted
        if !cfg!(debug_assertions) {
            t.add_sample(Vec2::new(0.5, 0.5), &[Rgb::new(f32::NAN, 0.0, 0.0)]);
            assert_eq!(t.nonfinite, 1);
        }
        film.merge(&t);
        assert!(film.develop(0).iter().all(|c| c.is_finite()));
    }

    #[test]
    fn gaussian_matches_mitsuba_shape() {
        let f = Filter::Gaussian { stddev: 0.5 };
        assert_eq!(f.radius(), 2.0);
        assert!(f.eval_1d(2.0) == 0.0 && f.eval_1d(0.0) > 0.99);
    }
}
