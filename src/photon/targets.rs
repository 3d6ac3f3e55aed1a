//! Emission aimed at specular objects for the caustic pass (Jensen's projection maps, with
//! bounding spheres as the projections).
//!
//! Only photons whose first segment hits a specular surface (a delta lobe, or near-specular
//! glossy: [`Bsdf::focuses_caustics`](crate::bsdf::Bsdf::focuses_caustics)) can become caustic
//! photons, and every such segment points into the cone a specular shape's bounding sphere
//! subtends from the light. Directions are drawn from a mixture of those cones (weighted by
//! solid angle) and each photon carries `Le·cos / (pdf_pos · pdf_mix)`: unbiased, with far
//! fewer photons wasted on diffuse surfaces. Point, spot and area lights are aimed; distant
//! lights fall back to ordinary emission.

use crate::geometry::Shape;
use crate::light::{EmissionSample, Emitter};
use crate::math::{Frame, PI, Ray, Vec2, Vec3, offset_ray_origin, warp};
use crate::scene::Scene;
use crate::spectral::wavelengths::Wavelengths;

/// More specular shapes than this, and the caustic pass aims at their common bounding sphere.
const MAX_TARGETS: usize = 32;

/// Bounding spheres of the scene's specular shapes.
pub struct CausticTargets {
    spheres: Vec<(Vec3, f32)>,
}

/// The cone a sphere subtends from `p`: axis and cos of the half-angle; `None` when `p` is
/// inside the sphere (every direction may hit it).
#[inline]
fn cone(p: Vec3, center: Vec3, radius: f32) -> Option<(Vec3, f32)> {
    let d = center - p;
    let dist2 = d.length_squared();
    if dist2 <= radius * radius * 1.0001 {
        return None;
    }
    let dist = dist2.sqrt();
    let cos_max = (1.0 - radius * radius / dist2).max(0.0).sqrt();
    Some((d / dist, cos_max.min(1.0 - 1e-6)))
}

impl CausticTargets {
    /// Collects the specular shapes of `scene`; `None` when aiming would not help (no specular
    /// shape).
    pub fn new(scene: &Scene) -> Option<CausticTargets> {
        let specular = |s: &Shape| scene.bsdfs[s.bsdf as usize].focuses_caustics();
        // shapes as placed: a group's shape once per instance, in world space
        let mut spheres: Vec<(Vec3, f32)> = scene
            .placed_shapes()
            .into_iter()
            .filter(|(s, _)| specular(&scene.shapes[*s as usize]))
            .map(|(_, b)| {
                let (c, r) = b.bounding_sphere();
                (c, r * 1.001 + 1e-6)
            })
            .filter(|(c, r)| c.is_finite() && r.is_finite())
            .collect();
        if spheres.is_empty() {
            return None;
        }
        if spheres.len() > MAX_TARGETS {
            let mut b = crate::math::Aabb::EMPTY;
            for (c, r) in &spheres {
                b.grow(*c - Vec3::splat(*r));
                b.grow(*c + Vec3::splat(*r));
            }
            let (c, r) = b.bounding_sphere();
            spheres = vec![(c, r)];
        }
        Some(CausticTargets { spheres })
    }

    /// A direction from `p` aimed at the targets, and the mixture density of that direction;
    /// `None` when `p` is inside a target (the caller then emits normally).
    fn sample_direction(&self, p: Vec3, u_cone: f32, u: Vec2) -> Option<(Vec3, f32)> {
        let mut cones = [(Vec3::ZERO, 0.0f32, 0.0f32); MAX_TARGETS];
        let mut total = 0.0;
        for (k, &(c, r)) in self.spheres.iter().enumerate() {
            let (axis, cos_max) = cone(p, c, r)?;
            let solid = 2.0 * PI * (1.0 - cos_max);
            cones[k] = (axis, cos_max, solid);
            total += solid;
        }
        let n = self.spheres.len();
        let mut pick = u_cone * total;
        let mut chosen = n - 1;
        for (k, cone) in cones[..n].iter().enumerate() {
            if pick < cone.2 {
                chosen = k;
                break;
            }
            pick -= cone.2;
        }
        let (axis, cos_max, _) = cones[chosen];
        let d = Frame::from_z(axis).to_world(warp::square_to_uniform_cone(u, cos_max));
        // mixture density: each cone's share (solid/total) times its uniform density (1/solid)
        let inside = cones[..n].iter().filter(|(a, c, _)| d.dot(*a) >= *c).count();
        Some((d, inside as f32 / total))
    }

    /// An emitted photon aimed at the specular shapes, its weight at the wavelengths `wl`, or
    /// `None` for lights that cannot be aimed (the caller emits those normally). `u_pick`
    /// chooses a light's triangle, `u_cone` the target.
    #[allow(clippy::too_many_arguments)]
    pub fn sample_emission(
        &self,
        scene: &Scene,
        emitter: &Emitter,
        u_pos: Vec2,
        u_dir: Vec2,
        u_pick: u64,
        u_cone: f32,
        wl: Wavelengths,
    ) -> Option<Option<EmissionSample>> {
        match emitter {
            Emitter::Area(a) => {
                let shape = &scene.shapes[a.shape as usize];
                let ps = shape.sample_position(u_pos, u_pick);
                if !(ps.pdf > 0.0) {
                    return Some(None);
                }
                let (d, pdf) = self.sample_direction(ps.p, u_cone, u_dir)?;
                let cos = d.dot(ps.n);
                if cos <= 0.0 || !(pdf > 0.0) {
                    return Some(None);
                }
                let weight = a.radiance_at(ps.uv, wl) * (cos / (ps.pdf * pdf));
                Some(Some(EmissionSample { ray: Ray::new(offset_ray_origin(ps.p, ps.n, d), d), n: ps.n, weight }))
            }
            Emitter::Point(l) => {
                let (d, pdf) = self.sample_direction(l.position, u_cone, u_dir)?;
                Some((pdf > 0.0).then(|| EmissionSample {
                    ray: Ray::new(l.position, d),
                    n: Vec3::ZERO,
                    weight: l.intensity.at(wl) / pdf,
                }))
            }
            Emitter::Spot(l) => {
                let (d, pdf) = self.sample_direction(l.position, u_cone, u_dir)?;
                let i = l.intensity(l.frame.to_local(d), wl);
                Some((pdf > 0.0 && !i.is_black()).then(|| EmissionSample {
                    ray: Ray::new(l.position, d),
                    n: Vec3::ZERO,
                    weight: i / pdf,
                }))
            }
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mixture_density_is_normalised() {
        // two overlapping cones: ∫ pdf dω over the sphere must be 1
        let t = CausticTargets { spheres: vec![(Vec3::new(0.0, 0.0, 3.0), 1.0), (Vec3::new(0.8, 0.0, 3.0), 1.2)] };
        let p = Vec3::ZERO;
        // Monte Carlo over uniform directions: E[pdf · 4π] = 1
        let mut rng = crate::sampler::Pcg32::new(8, 1);
        let n = 2_000_000;
        let mut sum = 0.0f64;
        for _ in 0..n {
            let d = warp::square_to_uniform_sphere(rng.next_vec2());
            let mut total = 0.0;
            let mut inside = 0;
            for &(c, rad) in &t.spheres {
                let (a, cm) = cone(p, c, rad).unwrap();
                total += 2.0 * PI * (1.0 - cm);
                if d.dot(a) >= cm {
                    inside += 1;
                }
            }
            sum += (inside as f32 / total) as f64 * 4.0 * std::f64::consts::PI / n as f64;
        }
        assert!((sum - 1.0).abs() < 0.01, "{sum}");
        // and sampled directions report that density
        let mut rng = crate::sampler::Pcg32::new(4, 4);
        for _ in 0..100 {
            let (d, pdf) = t.sample_direction(p, rng.next_f32(), rng.next_vec2()).unwrap();
            assert!(pdf > 0.0 && (d.length() - 1.0).abs() < 1e-4);
        }
    }
}

#[cfg(test)]
mod aiming_tests {
    use super::*;
    use crate::scene::build::{LoadOptions, load_str};

    /// Aimed photons must carry, into each target, the flux that plain emission carries there:
    /// with one random number choosing both the light's triangle and the target, each target
    /// was fed from part of the light only, at the weight of all of it.
    #[test]
    fn aimed_photons_carry_each_targets_flux() {
        let xml = r#"<scene version="3.0.0">
            <sensor type="perspective"><transform name="to_world"><lookat origin="0, 0, -5" target="0, 0, 0" up="0, 1, 0"/></transform></sensor>
            <shape type="sphere"><point name="center" x="-1.5" y="0" z="0.5"/><float name="radius" value="0.4"/><bsdf type="dielectric"/></shape>
            <shape type="sphere"><point name="center" x="1.2" y="0.5" z="-0.3"/><float name="radius" value="0.3"/><bsdf type="dielectric"/></shape>
            <shape type="rectangle"><transform name="to_world"><rotate x="1" angle="90"/><translate y="3"/></transform>
                <emitter type="area"><rgb name="radiance" value="1"/></emitter></shape>
        </scene>"#;
        let scene = load_str(xml, std::path::Path::new("targets.xml"), &LoadOptions::default()).unwrap().scene;
        let targets = CausticTargets::new(&scene).unwrap();
        let light = scene.emitters.iter().find(|e| matches!(e, Emitter::Area(_))).unwrap();
        let spheres = [(Vec3::new(-1.5, 0.0, 0.5), 0.4f32), (Vec3::new(1.2, 0.5, -0.3), 0.3)];
        let into = |o: Vec3, d: Vec3, k: usize| cone(o, spheres[k].0, spheres[k].1).is_some_and(|(a, c)| d.dot(a) >= c);
        let n = 400_000;
        let (mut aimed, mut plain) = ([0.0f64; 2], [0.0f64; 2]);
        let (mut aimed2, mut plain2) = ([0.0f64; 2], [0.0f64; 2]);
        let mut rng = crate::sampler::Pcg32::new(3, 5);
        for _ in 0..n {
            let (u_pos, u_dir, u_tri, u_cone) = (rng.next_vec2(), rng.next_vec2(), rng.next_u64(), rng.next_f32());
            if let Some(Some(es)) =
                targets.sample_emission(&scene, light, u_pos, u_dir, u_tri, u_cone, Wavelengths::RGB)
            {
                for k in 0..2 {
                    if into(es.ray.o, es.ray.d, k) {
                        let w = es.weight.r as f64 / n as f64;
                        aimed[k] += w;
                        aimed2[k] += w * w * n as f64;
                    }
                }
            }
            if let Some(es) = light.sample_le(&scene.shapes, u_pos, u_dir, u_tri, Wavelengths::RGB) {
                for k in 0..2 {
                    if into(es.ray.o, es.ray.d, k) {
                        let w = es.weight.r as f64 / n as f64;
                        plain[k] += w;
                        plain2[k] += w * w * n as f64;
                    }
                }
            }
        }
        for k in 0..2 {
            // standard errors of the two means
            let se =
                ((aimed2[k] - aimed[k] * aimed[k]) / n as f64 + (plain2[k] - plain[k] * plain[k]) / n as f64).sqrt();
            assert!(
                (aimed[k] - plain[k]).abs() < 4.0 * se,
                "target {k}: aimed {:.5} vs plain {:.5} (± {se:.5})",
                aimed[k],
                plain[k]
            );
        }
    }

    /// The aimed directions follow the mixture density the photons are weighted by.
    #[test]
    fn aimed_directions_pass_chi2() {
        let t = CausticTargets { spheres: vec![(Vec3::new(0.0, 0.0, 3.0), 1.0), (Vec3::new(0.8, 0.5, 2.0), 0.7)] };
        let mut rng = crate::sampler::Pcg32::new(2, 9);
        let mut test = crate::stats::chi2::SphereChi2::new(
            |u| t.sample_direction(Vec3::ZERO, rng.next_f32(), u).map(|(d, _)| d),
            |d| {
                let mut total = 0.0;
                let mut inside = 0;
                for &(c, r) in &t.spheres {
                    let (a, cm) = cone(Vec3::ZERO, c, r).unwrap();
                    total += 2.0 * PI * (1.0 - cm);
                    if d.dot(a) >= cm {
                        inside += 1;
                    }
                }
                inside as f32 / total
            },
        );
        test.theta_res = 40;
        test.phi_res = 80;
        test.run().assert_ok();
    }
}
