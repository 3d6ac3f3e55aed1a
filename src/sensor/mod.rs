//! The sensor: a camera, the film it exposes (size and pixel filter) and how it is sampled.
//! Loading a scene gives one of these beside the [`crate::scene::Scene`]; integrators take both.

pub mod camera;

pub use camera::{Camera, FovAxis, LensConnection};

use crate::film::{Film, Filter};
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
}

impl Sensor {
    /// Image size in pixels.
    #[inline]
    pub fn resolution(&self) -> (u32, u32) {
        (self.camera.width, self.camera.height)
    }

    /// The camera ray through film position `film` (pixels); `u_lens` picks a lens point.
    #[inline]
    pub fn ray(&self, film: Vec2, u_lens: Vec2) -> Ray {
        self.camera.generate_ray(film, u_lens)
    }

    /// An empty film of this sensor's size and filter with `layers` colour layers.
    pub fn film(&self, layers: usize) -> Film {
        let (w, h) = self.resolution();
        Film::new(w, h, layers, self.filter)
    }
}
