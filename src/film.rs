//! Sample accumulation with reconstruction filters, in tiles that are merged in a fixed order
//! so that images are bit-identical at any thread count.
//!
//! Two kinds of contribution reach a film:
//!
//! * **pixel samples** (camera paths): each is spread with filter weight `w` over the pixels
//!   within the filter radius, and a pixel's value is `Σ w·L / Σ w` (Mitsuba 3's image block).
//!   Sample positions are uniform in their pixel.
//! * **splats** (light paths that reach the lens at arbitrary film positions): each adds
//!   `w·C / ∫w` to the pixels around it, and the developed image adds the splat sums times a
//!   scale the integrator sets (`W·H / light paths` for light tracing). Workers collect splats
//!   in their own [`SplatList`]s, which the integrator merges in a fixed order, so splatted
//!   images are thread-count independent too.

use crate::math::{Rgb, Vec2, floor_to_i32};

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

    /// `∫ w(x) dx` of the 1D weight over its support (the 2D filter's integral is its square).
    pub fn integral_1d(&self) -> f64 {
        let r = self.radius() as f64;
        let n = 4096;
        let h = 2.0 * r / n as f64;
        // Simpson's rule; the kinks of box and tent at their ends are resolved finely enough
        let mut sum = 0.0;
        for i in 0..=n {
            let x = -r + i as f64 * h;
            let c = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            sum += c * self.eval_1d(x as f32) as f64;
        }
        if *self == Filter::Box { 1.0 } else { sum * h / 3.0 }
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
                let (alpha, floor) = gaussian_terms(stddev);
                ((alpha * x * x).exp() - floor).max(0.0)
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

/// The truncated Gaussian's exponent factor `−1/(2σ²)` and its value at the radius `4σ`,
/// which the weight subtracts so that it reaches zero there.
#[inline]
fn gaussian_terms(stddev: f32) -> (f32, f32) {
    let alpha = -1.0 / (2.0 * stddev * stddev);
    let r = 4.0 * stddev;
    (alpha, (alpha * r * r).exp())
}

/// Pixels along one axis that a sample's filter weights are tabulated for at once
/// ([`Filter::weights_at`]); wider footprints are evaluated pixel by pixel.
const MAX_FOOTPRINT: usize = 16;

/// The most colour layers a [`FilmTile`] holds (the image and its AOVs).
pub const MAX_TILE_LAYERS: usize = 8;

impl Filter {
    /// The 1D weights `eval_1d(p − (i + 0.5))` of the pixel centres `i` in `a..a + out.len()`,
    /// written to `out`: what a sample at `p` gives each pixel of one row or column of its
    /// footprint, each the value `eval_1d` gives. Cost: one evaluation per pixel (one `exp`
    /// for the Gaussian, plus one for its constant term).
    #[inline]
    pub fn weights_at(&self, p: f32, a: i32, out: &mut [f32]) {
        self.weights_with(self.terms(), p, a, out);
    }

    /// What the weights of every sample share ([`gaussian_terms`] for the Gaussian, nothing
    /// for the others), for [`Filter::weights_with`].
    fn terms(&self) -> (f32, f32) {
        match *self {
            Filter::Gaussian { stddev } => gaussian_terms(stddev),
            _ => (0.0, 0.0),
        }
    }

    /// [`Filter::weights_at`] with the filter's [`Filter::terms`] given.
    #[inline]
    fn weights_with(&self, (alpha, floor): (f32, f32), p: f32, a: i32, out: &mut [f32]) {
        if let Filter::Gaussian { .. } = *self {
            for (i, w) in out.iter_mut().enumerate() {
                let x = (p - ((a + i as i32) as f32 + 0.5)).abs();
                *w = ((alpha * x * x).exp() - floor).max(0.0);
            }
            return;
        }
        for (i, w) in out.iter_mut().enumerate() {
            *w = self.eval_1d(p - ((a + i as i32) as f32 + 0.5));
        }
    }
}

/// Draws film offsets from a pixel centre with density proportional to `|w(x)·w(y)|`
/// (filter importance sampling), for integrators that estimate a pixel's filtered value as a
/// plain average of samples (SPPM's visible points). A sample's `weight` is the filter's sign
/// times `∫|w| / ∫w`, 1 for the non-negative filters. The 1D density is tabulated on 1024 bins
/// and sampled exactly within each bin's linear piece. Build: O(1024); sample: O(log 1024).
#[derive(Clone, Debug)]
pub struct FilterSampler {
    filter: Filter,
    radius: f32,
    /// `|w|` at the bin edges, and the CDF over bins of the trapezoid areas.
    values: Vec<f32>,
    cdf: Vec<f32>,
    /// `∫|w| / ∫w` in 1D.
    ratio: f32,
}

const FILTER_BINS: usize = 1024;

impl FilterSampler {
    /// A sampler for `filter`.
    pub fn new(filter: Filter) -> FilterSampler {
        let radius = filter.radius();
        let h = 2.0 * radius / FILTER_BINS as f32;
        let values: Vec<f32> = (0..=FILTER_BINS).map(|i| filter.eval_1d(-radius + i as f32 * h).abs()).collect();
        let mut cdf = Vec::with_capacity(FILTER_BINS + 1);
        cdf.push(0.0f32);
        let mut acc = 0.0f64;
        let mut signed = 0.0f64;
        for i in 0..FILTER_BINS {
            acc += 0.5 * (values[i] + values[i + 1]) as f64 * h as f64;
            let mid = filter.eval_1d(-radius + (i as f32 + 0.5) * h) as f64;
            signed += mid * h as f64;
            cdf.push(acc as f32);
        }
        let total = acc.max(1e-30) as f32;
        for c in &mut cdf {
            *c /= total;
        }
        let ratio = if signed.abs() > 1e-30 { (acc / signed) as f32 } else { 1.0 };
        FilterSampler { filter, radius, values, cdf, ratio }
    }

    fn sample_1d(&self, u: f32) -> (f32, f32) {
        if self.filter == Filter::Box {
            return (u - 0.5, 1.0);
        }
        let i = self.cdf.partition_point(|&c| c <= u).saturating_sub(1).min(FILTER_BINS - 1);
        let h = 2.0 * self.radius / FILTER_BINS as f32;
        let (a, b) = (self.values[i], self.values[i + 1]);
        // invert the linear density a + (b − a)·t on [0, 1] for the remaining mass
        let span = (self.cdf[i + 1] - self.cdf[i]).max(1e-30);
        let v = ((u - self.cdf[i]) / span).clamp(0.0, 1.0);
        let t = if (b - a).abs() < 1e-6 * (a + b).max(1e-30) {
            v
        } else {
            let disc = a * a + (b * b - a * a) * v;
            ((disc.max(0.0).sqrt() - a) / (b - a)).clamp(0.0, 1.0)
        };
        let x = -self.radius + (i as f32 + t) * h;
        let sign = if self.filter.eval_1d(x) < 0.0 { -1.0 } else { 1.0 };
        (x, sign * self.ratio)
    }

    /// An offset from the pixel centre (pixels) and its weight, for `u` uniform in `[0, 1)²`.
    #[inline]
    pub fn sample(&self, u: Vec2) -> (Vec2, f32) {
        let (x, wx) = self.sample_1d(u.x);
        let (y, wy) = self.sample_1d(u.y);
        (Vec2::new(x, y), wx * wy)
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
    /// The filter's [`Filter::terms`], computed once.
    terms: (f32, f32),
    data: Vec<f32>,
    /// Samples that were NaN or infinite and were replaced by black.
    pub nonfinite: u64,
}

impl FilmTile {
    /// A tile for the pixels `[x0, x1) × [y0, y1)`; the border is added here. Panics when
    /// `layers` is more than [`MAX_TILE_LAYERS`].
    pub fn new(x0: u32, y0: u32, x1: u32, y1: u32, layers: usize, filter: Filter) -> FilmTile {
        assert!(layers <= MAX_TILE_LAYERS, "a film tile holds at most {MAX_TILE_LAYERS} layers, not {layers}");
        let b = (filter.radius() - 0.5).ceil().max(0.0) as i32;
        let (x0, y0) = (x0 as i32 - b, y0 as i32 - b);
        let w = (x1 as i32 + b - x0) as usize;
        let h = (y1 as i32 + b - y0) as usize;
        let data = vec![0.0; w * h * (3 * layers + 1)];
        FilmTile { x0, y0, w, h, layers, filter, terms: filter.terms(), data, nonfinite: 0 }
    }

    /// A tile of `w × h` pixels from `(x0, y0)` holding `data` (`3·layers + 1` sums a pixel, as
    /// [`FilmTile::data`] gives them), e.g. one read back from another machine; `None` when
    /// `data` is not that long or `layers` is more than [`MAX_TILE_LAYERS`].
    #[allow(clippy::too_many_arguments)]
    pub fn from_parts(
        x0: i32,
        y0: i32,
        w: usize,
        h: usize,
        layers: usize,
        filter: Filter,
        data: Vec<f32>,
        nonfinite: u64,
    ) -> Option<FilmTile> {
        let n = w.checked_mul(h)?.checked_mul(3 * layers + 1)?;
        (layers <= MAX_TILE_LAYERS && n == data.len()).then_some(FilmTile {
            x0,
            y0,
            w,
            h,
            layers,
            filter,
            terms: filter.terms(),
            data,
            nonfinite,
        })
    }

    /// The tile's sums: per pixel, row-major, RGB of each layer and then the filter weight.
    pub fn data(&self) -> &[f32] {
        &self.data
    }

    /// Number of colour layers.
    pub fn layers(&self) -> usize {
        self.layers
    }

    /// Splats one sample at film position `pos` (pixels) with a value per layer (at most
    /// [`MAX_TILE_LAYERS`]; the tile's own count is what is read). Cost: one pass over the
    /// filter's footprint within the tile, `3·layers + 1` multiply-adds a pixel.
    #[inline]
    pub fn add_sample(&mut self, pos: Vec2, values: &[Rgb]) {
        debug_assert_eq!(values.len(), self.layers);
        if let (Filter::Box, 1, [v]) = (self.filter, self.layers, values) {
            return self.add_box_sample(pos, *v);
        }
        let stride = 3 * self.layers + 1;
        // what a pixel of weight 1 receives, laid out as its sums are: RGB per layer, then 1
        let mut sums = [0.0f32; 3 * MAX_TILE_LAYERS + 1];
        for (c, v) in sums.chunks_exact_mut(3).zip(&values[..values.len().min(self.layers)]) {
            let v = self.finite_or_counted(*v);
            c.copy_from_slice(&[v.r, v.g, v.b]);
        }
        sums[stride - 1] = 1.0;
        let sums = &sums[..stride];
        if self.filter == Filter::Box {
            if let Some(px) = self.box_pixel(pos) {
                for (d, s) in self.data[px * stride..(px + 1) * stride].iter_mut().zip(sums) {
                    *d += s;
                }
            }
            return;
        }
        let r = self.filter.radius();
        // the footprint's pixels within the tile: columns cx0..=cx1, rows cy0..=cy1
        let cx0 = ((pos.x - r - 0.5).ceil() as i32).max(self.x0);
        let cx1 = floor_to_i32(pos.x + r - 0.5).min(self.x0 + self.w as i32 - 1);
        let cy0 = ((pos.y - r - 0.5).ceil() as i32).max(self.y0);
        let cy1 = floor_to_i32(pos.y + r - 0.5).min(self.y0 + self.h as i32 - 1);
        if cx1 < cx0 || cy1 < cy0 {
            return;
        }
        let (cols, rows) = ((cx1 - cx0 + 1) as usize, (cy1 - cy0 + 1) as usize);
        if cols > MAX_FOOTPRINT || rows > MAX_FOOTPRINT {
            return self.add_wide_sample(pos, sums, (cx0, cx1), (cy0, cy1));
        }
        // the columns' and rows' weights once for the footprint (the filter is separable)
        let (mut wx, mut wy) = ([0.0; MAX_FOOTPRINT], [0.0; MAX_FOOTPRINT]);
        self.filter.weights_with(self.terms, pos.x, cx0, &mut wx[..cols]);
        self.filter.weights_with(self.terms, pos.y, cy0, &mut wy[..rows]);
        for (j, &wy) in wy[..rows].iter().enumerate() {
            if wy == 0.0 {
                continue;
            }
            let first = ((cy0 - self.y0) as usize + j) * self.w + (cx0 - self.x0) as usize;
            let row = &mut self.data[first * stride..(first + cols) * stride];
            for (px, &wx) in row.chunks_exact_mut(stride).zip(&wx[..cols]) {
                let w = wy * wx;
                if w != 0.0 {
                    add_scaled(px, sums, w);
                }
            }
        }
    }

    /// [`FilmTile::add_sample`] of one layer's value under the box filter, the common case of
    /// path tracing without guides: the pixel's four sums, without the general path's table.
    #[inline(always)]
    fn add_box_sample(&mut self, pos: Vec2, v: Rgb) {
        let v = self.finite_or_counted(v);
        let Some(px) = self.box_pixel(pos) else { return };
        if let Some(d) = self.data.get_mut(4 * px..4 * px + 4) {
            for (d, s) in d.iter_mut().zip([v.r, v.g, v.b, 1.0]) {
                *d += s;
            }
        }
    }

    /// `v`, or black if it is not finite (counted in the tile's non-finite samples).
    #[inline(always)]
    fn finite_or_counted(&mut self, v: Rgb) -> Rgb {
        if v.is_finite() {
            v
        } else {
            self.nonfinite += 1;
            Rgb::BLACK
        }
    }

    /// The tile's pixel (row-major index) that a box-filtered sample at `pos` falls in, `None`
    /// outside the tile.
    #[inline(always)]
    fn box_pixel(&self, pos: Vec2) -> Option<usize> {
        let (px, py) = (floor_to_i32(pos.x) - self.x0, floor_to_i32(pos.y) - self.y0);
        (px >= 0 && py >= 0 && (px as usize) < self.w && (py as usize) < self.h)
            .then(|| py as usize * self.w + px as usize)
    }

    /// [`FilmTile::add_sample`] of a sample whose footprint within the tile (columns `cx0..=cx1`,
    /// rows `cy0..=cy1`) is wider than [`MAX_FOOTPRINT`]: each weight evaluated on its own.
    fn add_wide_sample(&mut self, pos: Vec2, sums: &[f32], (cx0, cx1): (i32, i32), (cy0, cy1): (i32, i32)) {
        let stride = sums.len();
        for y in cy0..=cy1 {
            let wy = self.filter.eval_1d(pos.y - (y as f32 + 0.5));
            if wy == 0.0 {
                continue;
            }
            for x in cx0..=cx1 {
                let w = wy * self.filter.eval_1d(pos.x - (x as f32 + 0.5));
                if w != 0.0 {
                    let o = ((y - self.y0) as usize * self.w + (x - self.x0) as usize) * stride;
                    add_scaled(&mut self.data[o..o + stride], sums, w);
                }
            }
        }
    }
}

/// `px += w · sums`, element by element; one vector multiply-add where a pixel holds one layer
/// (four sums), the common case.
#[inline(always)]
fn add_scaled(px: &mut [f32], sums: &[f32], w: f32) {
    if let (Ok(px), Ok(sums)) = (<&mut [f32; 4]>::try_from(&mut *px), <&[f32; 4]>::try_from(sums)) {
        for k in 0..4 {
            px[k] += w * sums[k];
        }
    } else {
        for (d, s) in px.iter_mut().zip(sums) {
            *d += w * s;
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
    /// Splat sums of the image layer, RGB per pixel (empty until the first splat).
    splats: Vec<f64>,
    splat_scale: f64,
    nonfinite: u64,
}

/// Contributions at arbitrary film positions collected by one worker, for
/// [`Film::add_splats`]. Memory: 20 bytes a splat.
#[derive(Clone, Debug, Default)]
pub struct SplatList {
    splats: Vec<(Vec2, Rgb)>,
    nonfinite: u64,
}

impl SplatList {
    /// An empty list.
    pub fn new() -> SplatList {
        SplatList::default()
    }

    /// Adds a contribution `c` at film position `pos` (pixels). Non-finite values are counted
    /// and dropped.
    #[inline]
    pub fn add(&mut self, pos: Vec2, c: Rgb) {
        if !c.is_finite() || !pos.is_finite() {
            self.nonfinite += 1;
            return;
        }
        if !c.is_black() {
            self.splats.push((pos, c));
        }
    }

    /// Number of splats held.
    pub fn len(&self) -> usize {
        self.splats.len()
    }

    /// True when the list holds no splat.
    pub fn is_empty(&self) -> bool {
        self.splats.is_empty()
    }

    /// Forgets every splat (keeps the allocation).
    pub fn clear(&mut self) {
        self.splats.clear();
        self.nonfinite = 0;
    }

    /// Appends the list to `b` (little-endian: the count of dropped non-finite splats, the
    /// number of splats, then each as x, y, r, g, b in f32). Cost: 20 bytes a splat.
    pub(crate) fn encode(&self, b: &mut Vec<u8>) {
        crate::wire::put_u64(b, self.nonfinite);
        crate::wire::put_u64(b, self.splats.len() as u64);
        for (p, c) in &self.splats {
            for v in [p.x, p.y, c.r, c.g, c.b] {
                b.extend_from_slice(&v.to_le_bytes());
            }
        }
    }

    /// Reads a list [`SplatList::encode`] wrote; counts beyond the bytes left and non-finite
    /// values are errors.
    pub(crate) fn decode(r: &mut crate::wire::Reader) -> Result<SplatList, String> {
        let nonfinite = r.u64()?;
        let n = r.u64()?;
        let bytes = n.checked_mul(20).and_then(|b| usize::try_from(b).ok()).ok_or("splat count too large")?;
        let raw = r.take(bytes)?;
        let mut splats = Vec::with_capacity(n as usize);
        for s in raw.chunks_exact(20) {
            let f = |i: usize| f32::from_le_bytes([s[4 * i], s[4 * i + 1], s[4 * i + 2], s[4 * i + 3]]);
            let (p, c) = (Vec2::new(f(0), f(1)), Rgb::new(f(2), f(3), f(4)));
            if !p.is_finite() || !c.is_finite() {
                return Err("a splat is not finite".into());
            }
            splats.push((p, c));
        }
        Ok(SplatList { splats, nonfinite })
    }

    /// Bytes the list holds.
    pub fn bytes(&self) -> usize {
        self.splats.len() * std::mem::size_of::<(Vec2, Rgb)>()
    }
}

impl Film {
    /// Memory this film needs, in bytes (for the budget check before allocating).
    pub fn memory_estimate(width: u32, height: u32, layers: usize) -> u64 {
        width as u64 * height as u64 * (3 * layers as u64 + 1) * 8
    }

    /// An empty film with `layers` colour layers.
    pub fn new(width: u32, height: u32, layers: usize, filter: Filter) -> Film {
        let n = width as usize * height as usize * (3 * layers + 1);
        Film { width, height, filter, layers, data: vec![0.0; n], splats: Vec::new(), splat_scale: 1.0, nonfinite: 0 }
    }

    /// Adds a worker's splats (in the list's order; merge lists in a fixed order for
    /// reproducible images). Each splat `C` at `p` adds `w(p − c)·C / ∫w` to every pixel centre
    /// `c` within the filter's radius. Cost: O(splats · filter footprint).
    pub fn add_splats(&mut self, list: &SplatList) {
        self.nonfinite += list.nonfinite;
        if list.splats.is_empty() {
            return;
        }
        if self.splats.is_empty() {
            self.splats = vec![0.0; self.width as usize * self.height as usize * 3];
        }
        let (w, h) = (self.width as i32, self.height as i32);
        if self.filter == Filter::Box {
            for &(p, c) in &list.splats {
                let (x, y) = (floor_to_i32(p.x), floor_to_i32(p.y));
                if x < 0 || y < 0 || x >= w || y >= h {
                    continue;
                }
                let o = (y as usize * w as usize + x as usize) * 3;
                self.splats[o] += c.r as f64;
                self.splats[o + 1] += c.g as f64;
                self.splats[o + 2] += c.b as f64;
            }
            return;
        }
        let (norm_x, norm_y) = (self.splat_norms(self.width), self.splat_norms(self.height));
        let (r, terms) = (self.filter.radius(), self.filter.terms());
        for &(p, c) in &list.splats {
            let xa = ((p.x - r - 0.5).ceil() as i32).max(0);
            let xb = floor_to_i32(p.x + r - 0.5).min(w - 1);
            let ya = ((p.y - r - 0.5).ceil() as i32).max(0);
            let yb = floor_to_i32(p.y + r - 0.5).min(h - 1);
            if xb < xa || yb < ya {
                continue;
            }
            let (cols, rows) = ((xb - xa + 1) as usize, (yb - ya + 1) as usize);
            // the columns' and rows' weights once for the footprint where it is narrow enough
            let (mut wx, mut wy) = ([0.0; MAX_FOOTPRINT], [0.0; MAX_FOOTPRINT]);
            let tabled = cols <= MAX_FOOTPRINT && rows <= MAX_FOOTPRINT;
            if tabled {
                self.filter.weights_with(terms, p.x, xa, &mut wx[..cols]);
                self.filter.weights_with(terms, p.y, ya, &mut wy[..rows]);
            }
            let weight = |table: &[f32; MAX_FOOTPRINT], a: i32, i: i32, at: f32| {
                if tabled { table[(i - a) as usize] } else { self.filter.eval_1d(at - (i as f32 + 0.5)) }
            };
            for y in ya..=yb {
                let wy = weight(&wy, ya, y, p.y) as f64 * norm_y[y as usize];
                if wy == 0.0 {
                    continue;
                }
                for x in xa..=xb {
                    let wt = wy * weight(&wx, xa, x, p.x) as f64 * norm_x[x as usize];
                    if wt == 0.0 {
                        continue;
                    }
                    let o = (y as usize * w as usize + x as usize) * 3;
                    self.splats[o] += wt * c.r as f64;
                    self.splats[o + 1] += wt * c.g as f64;
                    self.splats[o + 2] += wt * c.b as f64;
                }
            }
        }
    }

    /// `1 / ∫ w(t − c) dt` over the image's extent `[0, n)` for every pixel centre `c` along one
    /// axis: a pixel near the border only sees the part of its filter inside the image, as the
    /// pixel-sample estimate `Σ w·L / Σ w` does, so splats are normalised the same way.
    fn splat_norms(&self, n: u32) -> Vec<f64> {
        let full = self.filter.integral_1d();
        let r = self.filter.radius() as f64;
        (0..n)
            .map(|i| {
                let c = i as f64 + 0.5;
                let (lo, hi) = ((c - r).max(0.0), (c + r).min(n as f64));
                if lo <= c - r && hi >= c + r {
                    return 1.0 / full;
                }
                let steps = 2048;
                let h = (hi - lo) / steps as f64;
                let inside: f64 =
                    (0..steps).map(|k| self.filter.eval_1d((lo + (k as f64 + 0.5) * h - c) as f32) as f64 * h).sum();
                if inside.abs() > 1e-12 { 1.0 / inside } else { 0.0 }
            })
            .collect()
    }

    /// The factor splat sums are multiplied by when the image is developed (for light tracing:
    /// pixels over light paths traced).
    pub fn set_splat_scale(&mut self, scale: f64) {
        self.splat_scale = scale;
    }

    /// True when some splat has been added.
    pub fn has_splats(&self) -> bool {
        !self.splats.is_empty()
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

    /// Appends the film's sums exactly (every f64's bits) for a render state
    /// ([`crate::resume`]). Size: 8 bytes per sum, `(3·layers + 1)` sums a pixel, plus 24
    /// bytes a pixel once splats exist.
    pub(crate) fn encode(&self, b: &mut Vec<u8>) {
        use crate::wire::{put_f64, put_u32, put_u64};
        for v in [self.width, self.height, self.layers as u32, !self.splats.is_empty() as u32] {
            put_u32(b, v);
        }
        put_u64(b, self.nonfinite);
        put_f64(b, self.splat_scale);
        for &v in self.data.iter().chain(&self.splats) {
            put_f64(b, v);
        }
    }

    /// Replaces this (empty) film's sums by those [`Film::encode`] wrote, refusing a film of
    /// another size or layer count.
    pub(crate) fn decode_into(&mut self, r: &mut crate::wire::Reader) -> Result<(), String> {
        let (w, h, layers, splats) = (r.u32()?, r.u32()?, r.u32()?, r.u32()?);
        if (w, h, layers as usize) != (self.width, self.height, self.layers) {
            return Err(format!(
                "the state holds a {w}×{h} film of {layers} layers, this render's is {}×{} with {}",
                self.width, self.height, self.layers
            ));
        }
        self.nonfinite = r.u64()?;
        self.splat_scale = r.f64()?;
        self.data = r.f64s(self.data.len())?;
        self.splats = if splats != 0 { r.f64s(w as usize * h as usize * 3)? } else { Vec::new() };
        // sums of finite samples, as films hold (weights may be negative: Mitchell's lobes)
        let finite = self.data.iter().chain(&self.splats).all(|v| v.is_finite());
        if !finite || !self.splat_scale.is_finite() {
            return Err("render state damaged (film sums)".into());
        }
        Ok(())
    }

    /// The developed image of `layer`: `Σ w·L / Σ w` per pixel (black where no weight), plus,
    /// for the image layer (0), the splats times their scale. Never NaN or infinite.
    pub fn develop(&self, layer: usize) -> Vec<Rgb> {
        let stride = 3 * self.layers + 1;
        let splats = layer == 0 && !self.splats.is_empty();
        self.data
            .chunks_exact(stride)
            .enumerate()
            .map(|(i, p)| {
                let w = p[stride - 1];
                let mut c =
                    if w == 0.0 { [0.0; 3] } else { [p[3 * layer] / w, p[3 * layer + 1] / w, p[3 * layer + 2] / w] };
                if splats {
                    for (k, v) in c.iter_mut().enumerate() {
                        *v += self.splats[3 * i + k] * self.splat_scale;
                    }
                }
                let c = Rgb::new(c[0] as f32, c[1] as f32, c[2] as f32);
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
    fn tabulated_weights_are_the_filters_own() {
        let filters = [
            Filter::Box,
            Filter::Tent { radius: 1.5 },
            Filter::Gaussian { stddev: 0.5 },
            Filter::Gaussian { stddev: 1.3 },
            Filter::Mitchell { b: 1.0 / 3.0, c: 1.0 / 3.0 },
            Filter::Lanczos { lobes: 3 },
        ];
        let mut rng = crate::sampler::Pcg32::new(5, 2);
        for f in filters {
            for _ in 0..200 {
                let p = rng.next_f32() * 40.0 - 5.0;
                let a = (p - f.radius() - 0.5).ceil() as i32;
                let mut w = [0.0f32; MAX_FOOTPRINT];
                f.weights_at(p, a, &mut w);
                for (i, &wi) in w.iter().enumerate() {
                    let x = p - ((a + i as i32) as f32 + 0.5);
                    assert_eq!(wi.to_bits(), f.eval_1d(x).to_bits(), "{f:?} at {x}");
                }
            }
        }
    }

    /// A sample's weight in every pixel of a tile is `w(dy)·w(dx)`, the footprint clipped to
    /// the tile (samples near and beyond its edges), through the tabulated weights and, for a
    /// footprint wider than [`MAX_FOOTPRINT`], pixel by pixel.
    #[test]
    fn a_samples_tile_weights_are_the_filters_product() {
        let mut rng = crate::sampler::Pcg32::new(9, 4);
        for f in [Filter::Tent { radius: 1.5 }, Filter::Gaussian { stddev: 0.5 }, Filter::Gaussian { stddev: 5.0 }] {
            let film = Film::new(48, 40, 1, f);
            for _ in 0..20 {
                let mut t = film.tile(8, 12, 24, 20);
                let p = Vec2::new(4.0 + 24.0 * rng.next_f32(), 8.0 + 16.0 * rng.next_f32());
                t.add_sample(p, &[Rgb::splat(1.0)]);
                for (i, px) in t.data().chunks_exact(4).enumerate() {
                    let x = (t.x0 + (i % t.w) as i32) as f32 + 0.5;
                    let y = (t.y0 + (i / t.w) as i32) as f32 + 0.5;
                    let w = f.eval_1d(p.y - y) * f.eval_1d(p.x - x);
                    assert_eq!(px[3].to_bits(), w.to_bits(), "{f:?}: sample {p:?}, pixel centre ({x}, {y})");
                }
            }
        }
    }

    #[test]
    fn splats_keep_their_mass_under_every_filter() {
        for f in
            [Filter::Box, Filter::Tent { radius: 1.0 }, Filter::Gaussian { stddev: 0.5 }, Filter::Lanczos { lobes: 2 }]
        {
            let mut film = Film::new(16, 16, 1, f);
            let mut list = SplatList::new();
            let mut rng = crate::sampler::Pcg32::new(1, 2);
            for _ in 0..1000 {
                // away from the border, so that no weight falls off the image
                list.add(Vec2::new(4.0 + 8.0 * rng.next_f32(), 4.0 + 8.0 * rng.next_f32()), Rgb::splat(1.0));
            }
            film.add_splats(&list);
            film.set_splat_scale(0.5);
            let total: f64 = film.develop(0).iter().map(|c| c.r as f64).sum();
            assert!((total - 500.0).abs() < 5.0, "{f:?}: {total}");
        }
    }

    #[test]
    fn filter_sampling_follows_the_filter() {
        // chi-square of sampled offsets against the filter's own 1D density on 20 bins
        for f in [
            Filter::Tent { radius: 1.0 },
            Filter::Gaussian { stddev: 0.5 },
            Filter::Mitchell { b: 1.0 / 3.0, c: 1.0 / 3.0 },
        ] {
            let fs = FilterSampler::new(f);
            let r = f.radius();
            let bins = 20;
            let n = 200_000;
            let mut counts = vec![0f64; bins];
            let mut rng = crate::sampler::Pcg32::new(9, 9);
            let mut mean_w = 0.0f64;
            for _ in 0..n {
                let (o, w) = fs.sample(rng.next_vec2());
                assert!(o.x.abs() <= r + 1e-4 && o.y.abs() <= r + 1e-4);
                let b = (((o.x + r) / (2.0 * r)) * bins as f32).clamp(0.0, bins as f32 - 1.0) as usize;
                counts[b] += 1.0;
                mean_w += w as f64 / n as f64;
            }
            // E[weight] over the |w| density is ∫w/∫|w| · ∫|w|/∫w = 1 (2D: the square of 1D)
            assert!((mean_w - 1.0).abs() < 0.02, "{f:?}: mean weight {mean_w}");
            let total_abs: f64 = (0..10_000)
                .map(|i| f.eval_1d(-r + (i as f32 + 0.5) * 2.0 * r / 10_000.0).abs() as f64 * 2.0 * r as f64 / 10_000.0)
                .sum();
            let mut chi2 = 0.0;
            for (b, &c) in counts.iter().enumerate() {
                let lo = -r + b as f32 * 2.0 * r / bins as f32;
                let mass: f64 = (0..500)
                    .map(|i| {
                        f.eval_1d(lo + (i as f32 + 0.5) * 2.0 * r / (bins as f32 * 500.0)).abs() as f64 * 2.0 * r as f64
                            / (bins as f64 * 500.0)
                    })
                    .sum::<f64>()
                    / total_abs;
                let e = mass * n as f64;
                if e > 5.0 {
                    chi2 += (c - e) * (c - e) / e;
                }
            }
            // 19 degrees of freedom: p = 1e-4 at about 50
            assert!(chi2 < 50.0, "{f:?}: chi² {chi2}");
        }
    }

    #[test]
    fn gaussian_matches_mitsuba_shape() {
        let f = Filter::Gaussian { stddev: 0.5 };
        assert_eq!(f.radius(), 2.0);
        assert!(f.eval_1d(2.0) == 0.0 && f.eval_1d(0.0) > 0.99);
    }
}
