//! The sensor: a camera, the film it exposes (size and pixel filter) and how it is sampled.
//! Loading a scene gives one of these beside the [`crate::scene::Scene`]; integrators take both.

pub mod camera;
pub mod shutter;

pub use camera::{Camera, FovAxis, LensConnection};
pub use shutter::{RollingShutter, Shutter};

use crate::film::{Film, Filter};
use crate::image_io::PixelFormat;
use crate::math::{Ray, Vec2};
use crate::sampler::SamplerKind;

/// A camera with its film and sampler settings.
#[derive(Clone, Debug)]
pub struct Sensor {
    pub camera: Camera,
    /// Pixel reconstruction filter.
    pub filter: Filter,
    /// The scene's sample count (samples per pixel).
    pub spp: u32,
    pub sampler: SamplerKind,
    /// The scene's sampler seed.
    pub seed: u64,
    /// The medium the camera sits in (index into the scene's media).
    pub medium: Option<u32>,
    /// The shutter is open for a while and something in the scene (or the camera) moves:
    /// every camera and light path then draws a time. Set by the loader; when false, paths
    /// draw no time and run at `shutter.open`, so a static scene's images do not change.
    pub motion_blur: bool,
    /// Every camera path runs at this one time (set by [`Sensor::pinned`] for integrators
    /// whose passes each show one instant).
    pub instant: Option<f32>,
    /// What the written image's channels hold (the film's `pixel_format`).
    pub pixel_format: PixelFormat,
}

impl Sensor {
    /// Image size in pixels.
    #[inline]
    pub fn resolution(&self) -> (u32, u32) {
        (self.camera.width, self.camera.height)
    }

    /// The camera ray through film position `film` (pixels) at scene time `time`; `u_lens`
    /// picks a lens point.
    #[inline]
    pub fn ray(&self, film: Vec2, u_lens: Vec2, time: f32) -> Ray {
        self.camera.generate_ray_at(film, u_lens, time)
    }

    /// The time of a camera path through film position `film` and the factor its estimate
    /// takes: drawn with `next_1d` in the pixel's exposure window under
    /// [`Sensor::motion_blur`] (factor 1); [`Sensor::instant`] when pinned, with the factor
    /// of a rolling shutter's line for that instant ([`Camera::exposure_weight`], mean 1 over
    /// the shutter); else the shutter's opening, without drawing. Cost: O(1).
    #[inline]
    pub fn camera_time(&self, film: Vec2, next_1d: impl FnOnce() -> f32) -> (f32, f32) {
        match self.instant {
            Some(t) => (t, self.exposure_weight(film, t)),
            None if self.motion_blur => (self.camera.sample_time(film, next_1d()), 1.0),
            None => (self.camera.shutter.open, 1.0),
        }
    }

    /// The factor of a light path (or a pass's instant) at `time` landing on film position
    /// `film`: the rolling shutter's [`Camera::exposure_weight`] under
    /// [`Sensor::motion_blur`], 1 otherwise (no time was drawn, so every line sees it).
    #[inline]
    pub fn exposure_weight(&self, film: Vec2, time: f32) -> f32 {
        if self.motion_blur { self.camera.exposure_weight(film, time) } else { 1.0 }
    }

    /// This sensor with every camera path at time `time` (see [`Sensor::instant`]).
    pub fn pinned(&self, time: f32) -> Sensor {
        Sensor { instant: Some(time), ..self.clone() }
    }

    /// The time of pass (or iteration) `pass` of a render with `seed`, for integrators whose
    /// passes each show one instant: uniform over the shutter under [`Sensor::motion_blur`],
    /// the same at any thread count; the shutter's opening otherwise.
    pub fn pass_time(&self, seed: u64, pass: u32) -> f32 {
        self.light_time(|| crate::sampler::Pcg32::new(seed ^ 0x6a09_e667_f3bc_c909, pass as u64).next_f32())
    }

    /// The time of a light path: uniform over the shutter interval under
    /// [`Sensor::motion_blur`] (drawn with `next_1d`), the shutter's opening otherwise.
    #[inline]
    pub fn light_time(&self, next_1d: impl FnOnce() -> f32) -> f32 {
        if self.motion_blur { self.camera.shutter.sample_interval(next_1d()) } else { self.camera.shutter.open }
    }

    /// An empty film of this sensor's size and filter with `layers` colour layers.
    pub fn film(&self, layers: usize) -> Film {
        let (w, h) = self.resolution();
        Film::new(w, h, layers, self.filter)
    }
}
