//! Image comparison with the figures `../shared/tools/compare.py` prints: RMSE, relative MSE
//! `mean((a−b)²/(b²+0.01))`, MAE, means and their ratio, over the RGB channels, with
//! non-finite pixels counted and excluded.

use crate::image_io::Image;
use crate::math::Rgb;

/// Error figures of a test image against a reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Comparison {
    pub rmse: f64,
    pub relmse: f64,
    pub mae: f64,
    pub mean_test: f64,
    pub mean_ref: f64,
    /// `mean_test / mean_ref`.
    pub ratio: f64,
    /// Pixels compared (finite in both).
    pub pixels: usize,
    /// Pixels left out because either image is NaN or infinite there.
    pub nonfinite: usize,
}

impl std::fmt::Display for Comparison {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "rmse={:.6} relmse={:.6} mae={:.6} mean_a={:.6} mean_b={:.6} ratio={:.6} pixels={} nonfinite={}",
            self.rmse, self.relmse, self.mae, self.mean_test, self.mean_ref, self.ratio, self.pixels, self.nonfinite
        )
    }
}

/// Averages `n × n` blocks (a partial last row or column of blocks is dropped).
pub fn block_average(img: &Image, n: u32) -> Image {
    let n = n.max(1);
    let (w, h) = (img.width / n, img.height / n);
    let mut pixels = Vec::with_capacity((w * h) as usize);
    for by in 0..h {
        for bx in 0..w {
            let mut s = [0.0f64; 3];
            for y in by * n..(by + 1) * n {
                for x in bx * n..(bx + 1) * n {
                    let c = img.pixels[(y * img.width + x) as usize];
                    s[0] += c.r as f64;
                    s[1] += c.g as f64;
                    s[2] += c.b as f64;
                }
            }
            let k = (n * n) as f64;
            pixels.push(Rgb::new((s[0] / k) as f32, (s[1] / k) as f32, (s[2] / k) as f32));
        }
    }
    Image { width: w, height: h, pixels }
}

/// Cuts out `[x0, x1) × [y0, y1)`.
pub fn crop(img: &Image, (x0, y0, x1, y1): (u32, u32, u32, u32)) -> Result<Image, String> {
    if x1 > img.width || y1 > img.height || x0 >= x1 || y0 >= y1 {
        return Err(format!("crop {x0},{y0},{x1},{y1} is outside the {}×{} image", img.width, img.height));
    }
    let mut pixels = Vec::with_capacity(((x1 - x0) * (y1 - y0)) as usize);
    for y in y0..y1 {
        for x in x0..x1 {
            pixels.push(img.pixels[(y * img.width + x) as usize]);
        }
    }
    Ok(Image { width: x1 - x0, height: y1 - y0, pixels })
}

/// Brings two images to the same size: when one is an integer multiple of the other, the
/// larger is block-averaged down (a 1024² reference against a 256² render).
pub fn match_sizes(a: Image, b: Image) -> Result<(Image, Image), String> {
    if (a.width, a.height) == (b.width, b.height) {
        return Ok((a, b));
    }
    let fits = |big: &Image, small: &Image| {
        big.width % small.width == 0
            && big.height % small.height == 0
            && big.width / small.width == big.height / small.height
    };
    if a.width >= b.width && fits(&a, &b) {
        let n = a.width / b.width;
        return Ok((block_average(&a, n), b));
    }
    if b.width >= a.width && fits(&b, &a) {
        let n = b.width / a.width;
        return Ok((a, block_average(&b, n)));
    }
    Err(format!("size mismatch: {}×{} against {}×{}", a.width, a.height, b.width, b.height))
}

/// Compares equally sized images.
pub fn compare(test: &Image, reference: &Image) -> Result<Comparison, String> {
    if (test.width, test.height) != (reference.width, reference.height) {
        return Err(format!(
            "size mismatch: {}×{} against {}×{}",
            test.width, test.height, reference.width, reference.height
        ));
    }
    let (mut se, mut rel, mut ae, mut sa, mut sb) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut n = 0usize;
    let mut nonfinite = 0usize;
    for (a, b) in test.pixels.iter().zip(&reference.pixels) {
        if !a.is_finite() || !b.is_finite() {
            nonfinite += 1;
            continue;
        }
        n += 1;
        for c in 0..3 {
            let (x, y) = (a[c] as f64, b[c] as f64);
            let d = x - y;
            se += d * d;
            rel += d * d / (y * y + 0.01);
            ae += d.abs();
            sa += x;
            sb += y;
        }
    }
    let k = (3 * n.max(1)) as f64;
    Ok(Comparison {
        rmse: (se / k).sqrt(),
        relmse: rel / k,
        mae: ae / k,
        mean_test: sa / k,
        mean_ref: sb / k,
        ratio: if sb != 0.0 { sa / sb } else { f64::NAN },
        pixels: n,
        nonfinite,
    })
}

/// A false-colour image of the per-pixel relative squared error on a log scale: black
/// below 1e-5, through blue, green and yellow, to red at 1 and above. Non-finite pixels are
/// magenta.
pub fn error_heatmap(test: &Image, reference: &Image) -> Result<Image, String> {
    if (test.width, test.height) != (reference.width, reference.height) {
        return Err("size mismatch".into());
    }
    let pixels = test
        .pixels
        .iter()
        .zip(&reference.pixels)
        .map(|(a, b)| {
            if !a.is_finite() || !b.is_finite() {
                return Rgb::new(1.0, 0.0, 1.0);
            }
            let e: f64 =
                (0..3).map(|c| ((a[c] - b[c]) as f64).powi(2) / ((b[c] as f64).powi(2) + 0.01)).sum::<f64>() / 3.0;
            let t = ((e.max(1e-12).log10() + 5.0) / 5.0).clamp(0.0, 1.0) as f32;
            false_colour(t)
        })
        .collect();
    Ok(Image { width: test.width, height: test.height, pixels })
}

/// Maps `t ∈ [0,1]` to black → blue → green → yellow → red (linear RGB).
fn false_colour(t: f32) -> Rgb {
    let stops = [
        (0.0, Rgb::new(0.0, 0.0, 0.0)),
        (0.25, Rgb::new(0.0, 0.05, 0.6)),
        (0.5, Rgb::new(0.0, 0.5, 0.1)),
        (0.75, Rgb::new(0.9, 0.8, 0.0)),
        (1.0, Rgb::new(1.0, 0.0, 0.0)),
    ];
    for w in stops.windows(2) {
        let ((t0, c0), (t1, c1)) = (w[0], w[1]);
        if t <= t1 {
            let f = (t - t0) / (t1 - t0);
            return c0 * (1.0 - f) + c1 * f;
        }
    }
    stops[4].1
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(w: u32, h: u32, f: impl Fn(u32, u32) -> f32) -> Image {
        Image {
            width: w,
            height: h,
            pixels: (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).map(|(x, y)| Rgb::splat(f(x, y))).collect(),
        }
    }

    #[test]
    fn figures_match_their_definitions() {
        let a = img(2, 1, |x, _| if x == 0 { 1.0 } else { 0.5 });
        let b = img(2, 1, |_, _| 0.5);
        let c = compare(&a, &b).unwrap();
        assert!((c.rmse - (0.125f64).sqrt()).abs() < 1e-9);
        assert!((c.relmse - 0.5 * 0.25 / 0.26).abs() < 1e-9);
        assert!((c.ratio - 1.5).abs() < 1e-9);
        assert_eq!(c.pixels, 2);
    }

    #[test]
    fn sizes_are_matched_by_block_averaging() {
        let big = img(4, 4, |x, y| (x / 2 + y / 2) as f32);
        let small = img(2, 2, |x, y| (x + y) as f32);
        let (a, b) = match_sizes(big, small).unwrap();
        assert_eq!(a, b);
        let mut nan = img(2, 2, |_, _| 1.0);
        nan.pixels[0] = Rgb::new(f32::NAN, 0.0, 0.0);
        let c = compare(&nan, &img(2, 2, |_, _| 1.0)).unwrap();
        assert_eq!((c.pixels, c.nonfinite), (3, 1));
    }
}
