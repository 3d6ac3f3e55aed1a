//! Mitsuba's `moment` wrapper: renders its nested integrator and adds, for each of its layers,
//! the per-pixel second moment of the samples (the mean of the squared sample values), from
//! which the variance of a pixel is `E[x²] − E[x]²`. Only integrators that estimate one pixel
//! sample at a time can be wrapped: their samples are what the moment is taken over. In
//! spectral transport the image's moment is that of the samples' colours.
//!
//! Cost: the nested integrator's, plus one layer per nested layer.

use super::driver::{MAX_LAYERS, PixelEstimator, SampleContext};
use crate::math::{Ray, Rgb};
use crate::scene::Scene;
use crate::sensor::Sensor;

/// Layer names of the second moments (layer `i` of the nested integrator gets
/// `MOMENT_NAMES[i]`).
const MOMENT_NAMES: [&str; 2] = ["m2", "m2_aov"];

/// A per-sample integrator with second-moment layers.
pub struct Moment<'a, E: PixelEstimator>(pub &'a E);

impl<E: PixelEstimator> PixelEstimator for Moment<'_, E> {
    fn layer_names(&self) -> Vec<&'static str> {
        let mut names = self.0.layer_names();
        let n = names.len().min(MOMENT_NAMES.len()).min(MAX_LAYERS / 2);
        names.truncate(n);
        names.extend_from_slice(&MOMENT_NAMES[..n]);
        names
    }

    #[inline]
    fn estimate(&self, scene: &Scene, sensor: &Sensor, ray: &Ray, ctx: &mut SampleContext, out: &mut [Rgb]) {
        let n = out.len() / 2;
        let mut inner = [Rgb::BLACK; MAX_LAYERS];
        let m = self.0.layer_names().len();
        self.0.estimate(scene, sensor, ray, ctx, &mut inner[..m]);
        for i in 0..n {
            out[i] = inner[i];
            out[n + i] = inner[i] * inner[i];
        }
        // in spectral transport the image layer holds values at the sample's wavelengths,
        // which the render loop turns into a colour: the moment is the colour's
        if let (Some(wl), true) = (ctx.spectrum, n > 0) {
            let c = wl.to_rgb(inner[0]);
            out[n] = c * c;
        }
    }
}
