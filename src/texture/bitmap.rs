use crate::math::{Rgb, Vec2};

/// How lookups between texels are reconstructed (Mitsuba's `filter_type`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FilterType {
    Nearest,
    Bilinear,
}

/// What lookups outside `[0,1]²` see (Mitsuba's `wrap_mode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WrapMode {
    Repeat,
    Mirror,
    Clamp,
}

/// A linear-RGB image for texturing. Texel `(0, 0)` is the top-left of the file; `v = 0` is
/// the top row as in Mitsuba (after the OBJ loader's `flip_tex_coords`). Memory: 12 bytes per
/// texel.
#[derive(Clone, Debug)]
pub struct Bitmap {
    pub width: usize,
    pub height: usize,
    pub texels: Vec<Rgb>,
    pub filter: FilterType,
    pub wrap: WrapMode,
    mean: Rgb,
    max: f32,
}

impl Bitmap {
    /// Wraps texel data (row-major, `width × height`); `None` if the sizes disagree or are zero.
    pub fn new(width: usize, height: usize, texels: Vec<Rgb>, filter: FilterType, wrap: WrapMode) -> Option<Bitmap> {
        if width == 0 || height == 0 || texels.len() != width * height {
            return None;
        }
        let texels: Vec<Rgb> =
            texels.into_iter().map(|c| if c.is_finite() { c.max(0.0) } else { Rgb::BLACK }).collect();
        let sum = texels.iter().fold([0.0f64; 3], |a, c| [a[0] + c.r as f64, a[1] + c.g as f64, a[2] + c.b as f64]);
        let n = texels.len() as f64;
        let mean = Rgb::new((sum[0] / n) as f32, (sum[1] / n) as f32, (sum[2] / n) as f32);
        let max = texels.iter().map(|c| c.max_channel()).fold(0.0, f32::max);
        Some(Bitmap { width, height, texels, filter, wrap, mean, max })
    }

    /// Average texel.
    pub fn mean(&self) -> Rgb {
        self.mean
    }

    /// Largest channel value.
    pub fn max_value(&self) -> f32 {
        self.max
    }

    #[inline]
    fn wrap_index(&self, i: i64, n: usize) -> usize {
        let n = n as i64;
        let r = match self.wrap {
            WrapMode::Clamp => i.clamp(0, n - 1),
            WrapMode::Repeat => i.rem_euclid(n),
            WrapMode::Mirror => {
                let m = i.rem_euclid(2 * n);
                if m < n { m } else { 2 * n - 1 - m }
            }
        };
        r as usize
    }

    #[inline]
    fn texel_index(&self, x: i64, y: i64) -> usize {
        self.wrap_index(y, self.height) * self.width + self.wrap_index(x, self.width)
    }

    #[inline]
    fn texel(&self, x: i64, y: i64) -> Rgb {
        self.texels[self.texel_index(x, y)]
    }

    /// Gradient of the luminance of [`Bitmap::eval`] with respect to `uv` (zero for nearest
    /// filtering, which is piecewise constant). Cost: four texel reads.
    pub fn eval_1_grad(&self, uv: Vec2) -> Vec2 {
        if !uv.is_finite() || self.filter == FilterType::Nearest {
            return Vec2::ZERO;
        }
        let u = uv.x.clamp(-1e6, 1e6) as f64;
        let v = uv.y.clamp(-1e6, 1e6) as f64;
        let x = u * self.width as f64 - 0.5;
        let y = v * self.height as f64 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = ((x - x0) as f32, (y - y0) as f32);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let l = |dx: i64, dy: i64| self.texel(x0 + dx, y0 + dy).luminance();
        let (f00, f10, f01, f11) = (l(0, 0), l(1, 0), l(0, 1), l(1, 1));
        let dfdx = (f10 - f00) * (1.0 - fy) + (f11 - f01) * fy;
        let dfdy = (f01 - f00) * (1.0 - fx) + (f11 - f10) * fx;
        Vec2::new(dfdx * self.width as f32, dfdy * self.height as f32)
    }

    /// The filtered value at texture coordinates `uv`. Cost: one to four texel reads.
    #[inline]
    pub fn eval(&self, uv: Vec2) -> Rgb {
        self.filter_with(uv, || self.mean, |i| self.texels[i])
    }

    /// The filter's combination at `uv` of `value(i)` over the texels `i` it reads (row-major
    /// indices into [`Bitmap::texels`]): the nearest texel's, or the bilinear blend of four;
    /// `fallback()` at coordinates that are not finite. [`Bitmap::eval`] is this with the texels
    /// themselves; spectral transport converts each texel to a spectrum first, as Mitsuba 3
    /// does. Cost: one or four calls of `value`.
    #[inline]
    pub fn filter_with<T>(&self, uv: Vec2, fallback: impl FnOnce() -> T, value: impl Fn(usize) -> T) -> T
    where
        T: Copy + std::ops::Add<Output = T> + std::ops::Mul<f32, Output = T>,
    {
        if !uv.is_finite() {
            return fallback();
        }
        // bound the coordinates so that texel indices stay far from i64 overflow
        let u = uv.x.clamp(-1e6, 1e6) as f64;
        let v = uv.y.clamp(-1e6, 1e6) as f64;
        let x = u * self.width as f64 - 0.5;
        let y = v * self.height as f64 - 0.5;
        match self.filter {
            FilterType::Nearest => value(self.texel_index((x + 0.5).floor() as i64, (y + 0.5).floor() as i64)),
            FilterType::Bilinear => {
                let (x0, y0) = (x.floor(), y.floor());
                let (fx, fy) = ((x - x0) as f32, (y - y0) as f32);
                let (x0, y0) = (x0 as i64, y0 as i64);
                let at = |dx: i64, dy: i64| value(self.texel_index(x0 + dx, y0 + dy));
                let a = at(0, 0) * (1.0 - fx) + at(1, 0) * fx;
                let b = at(0, 1) * (1.0 - fx) + at(1, 1) * fx;
                a * (1.0 - fy) + b * fy
            }
        }
    }
}
