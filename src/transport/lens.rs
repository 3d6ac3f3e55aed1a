//! Light-subpath vertices connected to the lens (the light-tracing technique, `t = 1`), shared
//! by the particle tracer and the bidirectional integrators.

use crate::bsdf::{Bsdf, TransportMode};
use crate::film::SplatList;
use crate::geometry::SurfaceInteraction;
use crate::math::{Rgb, Vec2, Vec3};
use crate::scene::Scene;
use crate::sensor::{Camera, LensConnection, Sensor};
use crate::transport::continuation::shading_correction;

/// Connects the light-subpath vertex `si` (BSDF `bsdf`, throughput `beta`) to the lens point
/// `u_lens` picks on `camera` (the camera at the path's instant `time`) and splats what it
/// carries, times `weight(connection, wi, wo)` (per channel: its MIS weight, and which
/// wavelengths carry on; white without one; `wi` and `wo` the directions back along the light
/// path and towards the lens in `si`'s shading frame), onto `splats` when
/// nothing blocks the way: the adjoint BSDF towards the lens, Veach's shading-normal
/// correction, the camera's importance and the sensor's exposure at the film position (in
/// spectral transport, where `si` carries the path's wavelengths, as the film's colour).
/// Returns the rays traced (the shadow ray, unless the contribution is zero). Cost: one BSDF
/// evaluation and one shadow ray.
#[allow(clippy::too_many_arguments)]
pub fn splat_lens_connection(
    scene: &Scene,
    sensor: &Sensor,
    camera: &Camera,
    si: &SurfaceInteraction,
    bsdf: &Bsdf,
    beta: Rgb,
    time: f32,
    u_lens: Vec2,
    splats: &mut SplatList,
    weight: impl FnOnce(&LensConnection, Vec3, Vec3) -> Rgb,
) -> u64 {
    let Some(c) = camera.sample_lens_connection(si.p, u_lens) else { return 0 };
    let (wi, wo) = (si.wi_local(), si.sh.to_local(c.wi));
    let f = bsdf.eval(si.uv, wi, wo, TransportMode::Importance);
    if f.is_black() {
        return 0;
    }
    let Some(corr) = shading_correction(si, wi, wo, c.wi) else { return 0 };
    let w = weight(&c, wi, wo);
    let contribution = beta * f * w * (corr * c.weight * sensor.exposure_weight(c.film, time));
    // a spectral light path's values at its wavelengths become the film's colour here
    let contribution = si.uv.wavelengths.film_rgb(contribution);
    if contribution.is_black() {
        return 0;
    }
    if !scene.occluded(&si.spawn_ray_to(c.lens)) {
        splats.add(c.film, contribution);
    }
    1
}
