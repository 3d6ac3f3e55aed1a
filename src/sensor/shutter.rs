//! When a camera sees: the shutter interval (Mitsuba's `shutter_open`, `shutter_close`) over
//! which a pixel averages the scene, and a rolling shutter that exposes the image line by line.
//!
//! A pixel's value is the mean over its exposure window of what it sees. With a global shutter
//! that window is `[open, close]` for every pixel. A rolling shutter (`rolling_shutter_type`)
//! exposes each line for `rolling_shutter_duration` (in `(0, close − open]`; the loader refuses
//! 0, which light paths could never meet), the first line
//! from `open`, the last up to `close`, the lines between evenly in between; the position
//! across the lines is continuous in the film position, so a pixel's rows of samples differ
//! slightly in time, as the lines of a real sensor do. Camera paths draw a time in the window
//! ([`Shutter::sample_time`]); light paths draw one over the whole interval and weigh what
//! they splat by [`Shutter::exposure_weight`], which keeps both estimators of the same pixel
//! value.

use crate::math::Vec2;

/// The order in which a rolling shutter exposes the image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RollingShutter {
    /// Every pixel sees the whole interval.
    Global,
    /// Lines from the top of the image to the bottom.
    Top,
    /// Lines from the bottom to the top.
    Bottom,
    /// Columns from the left to the right.
    Left,
    /// Columns from the right to the left.
    Right,
}

impl RollingShutter {
    /// The names `rolling_shutter_type` takes.
    pub const NAMES: [&'static str; 5] = ["none", "top", "bottom", "left", "right"];

    /// The kind named `name` (one of [`RollingShutter::NAMES`]).
    pub fn from_name(name: &str) -> Option<RollingShutter> {
        Some(match name {
            "none" => RollingShutter::Global,
            "top" => RollingShutter::Top,
            "bottom" => RollingShutter::Bottom,
            "left" => RollingShutter::Left,
            "right" => RollingShutter::Right,
            _ => return None,
        })
    }
}

/// The camera's shutter. `Copy`, 16 bytes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shutter {
    pub open: f32,
    pub close: f32,
    pub rolling: RollingShutter,
    /// How long each line is exposed with a rolling shutter (in `[0, close − open]`).
    pub line_exposure: f32,
}

impl Default for Shutter {
    fn default() -> Self {
        Shutter { open: 0.0, close: 0.0, rolling: RollingShutter::Global, line_exposure: 0.0 }
    }
}

impl Shutter {
    /// Length of the interval.
    #[inline]
    pub fn interval(&self) -> f32 {
        (self.close - self.open).max(0.0)
    }

    /// Where the line of film position `film` (pixels of a `full` frame) comes in the rolling
    /// order, in `[0, 1]`.
    #[inline]
    fn line(&self, film: Vec2, full: (u32, u32)) -> f32 {
        let fx = (film.x / full.0 as f32).clamp(0.0, 1.0);
        let fy = (film.y / full.1 as f32).clamp(0.0, 1.0);
        match self.rolling {
            RollingShutter::Global => 0.0,
            RollingShutter::Top => fy,
            RollingShutter::Bottom => 1.0 - fy,
            RollingShutter::Left => fx,
            RollingShutter::Right => 1.0 - fx,
        }
    }

    /// Start and length of the exposure window of film position `film`.
    #[inline]
    fn window(&self, film: Vec2, full: (u32, u32)) -> (f32, f32) {
        let total = self.interval();
        if self.rolling == RollingShutter::Global {
            return (self.open, total);
        }
        let d = self.line_exposure.clamp(0.0, total);
        (self.open + (total - d) * self.line(film, full), d)
    }

    /// A time uniform in the exposure window of film position `film` (in the full frame's
    /// pixels), from the uniform number `u`. Cost: O(1).
    #[inline]
    pub fn sample_time(&self, film: Vec2, full: (u32, u32), u: f32) -> f32 {
        let (start, len) = self.window(film, full);
        start + u * len
    }

    /// The factor for a light path whose time was drawn uniformly over the whole interval and
    /// that lands at film position `film`: interval / window when `time` is in the window, 0
    /// otherwise (1 for a global shutter). Cost: O(1).
    #[inline]
    pub fn exposure_weight(&self, film: Vec2, full: (u32, u32), time: f32) -> f32 {
        if self.rolling == RollingShutter::Global {
            return 1.0;
        }
        let (start, len) = self.window(film, full);
        if !(len > 0.0) {
            // instantaneous lines: a light path hits one with probability zero
            return 0.0;
        }
        if time >= start && time <= start + len { self.interval() / len } else { 0.0 }
    }

    /// A time uniform over the whole interval, for light paths. Cost: O(1).
    #[inline]
    pub fn sample_interval(&self, u: f32) -> f32 {
        self.open + u * self.interval()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Light paths (uniform over the interval, weighted) and camera paths (uniform in the
    /// window) give one pixel the same mean of any function of time.
    #[test]
    fn light_and_camera_times_agree() {
        let full = (48, 48);
        for rolling in [RollingShutter::Global, RollingShutter::Top, RollingShutter::Right] {
            let s = Shutter { open: 0.5, close: 2.5, rolling, line_exposure: 0.7 };
            let f = |t: f32| (3.0 * t).sin() + t * t;
            for film in [Vec2::new(3.0, 5.0), Vec2::new(40.0, 30.0)] {
                let n = 200_000;
                let (mut cam, mut light) = (0.0f64, 0.0f64);
                for i in 0..n {
                    let u = (i as f32 + 0.5) / n as f32;
                    cam += f(s.sample_time(film, full, u)) as f64;
                    let t = s.sample_interval(u);
                    light += (f(t) * s.exposure_weight(film, full, t)) as f64;
                }
                let (cam, light) = (cam / n as f64, light / n as f64);
                assert!((cam - light).abs() < 1e-3 * cam.abs().max(1.0), "{rolling:?} {film:?}: {cam} vs {light}");
            }
        }
    }

    #[test]
    fn windows_roll_over_the_interval() {
        let full = (10, 100);
        let s = Shutter { open: 0.0, close: 1.0, rolling: RollingShutter::Top, line_exposure: 0.5 };
        assert_eq!(s.sample_time(Vec2::new(5.0, 0.0), full, 0.0), 0.0);
        assert!((s.sample_time(Vec2::new(5.0, 100.0), full, 1.0) - 1.0).abs() < 1e-6);
        assert!((s.sample_time(Vec2::new(5.0, 50.0), full, 0.0) - 0.25).abs() < 1e-6);
        let b = Shutter { rolling: RollingShutter::Bottom, ..s };
        assert!((b.sample_time(Vec2::new(5.0, 100.0), full, 0.0)).abs() < 1e-6);
        let g = Shutter { rolling: RollingShutter::Global, ..s };
        assert_eq!(g.sample_time(Vec2::new(5.0, 70.0), full, 0.25), 0.25);
        assert_eq!(g.exposure_weight(Vec2::ZERO, full, 0.9), 1.0);
        assert_eq!(s.exposure_weight(Vec2::new(5.0, 0.0), full, 0.9), 0.0);
        assert_eq!(s.exposure_weight(Vec2::new(5.0, 0.0), full, 0.2), 2.0);
    }
}
