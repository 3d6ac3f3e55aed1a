//! Scenes: loading Mitsuba XML ([`xml`] → [`nodes`] → [`build`]) and the runtime [`Scene`]
//! that integrators query. Loading gives three separate things: the scene (geometry,
//! materials, emitters), the [`crate::sensor::Sensor`] and the [`IntegratorDesc`]; the scene
//! knows nothing of integrators.

pub mod build;
mod cie_data;
pub mod conductors;
pub mod error;
mod integrator_desc;
pub mod nodes;
pub mod props;
pub mod spectrum;
pub mod xml;

pub use error::{SceneError, SourceLocation};
pub use integrator_desc::{IntegratorDesc, from_command_line};

use crate::accel::{Accel, Hit};
use crate::bsdf::Bsdf;
use crate::geometry::{Shape, SurfaceInteraction};
use crate::light::{Emitter, SceneSphere};
use crate::math::{Aabb, Distribution1D, Frame, Ray};
use crate::medium::Medium;

/// What light interacts with: geometry with its BVH, materials and emitters.
pub struct Scene {
    pub shapes: Vec<Shape>,
    pub bsdfs: Vec<Bsdf>,
    pub emitters: Vec<Emitter>,
    pub accel: Accel,
    /// Emitter selection proportional to power.
    light_distribution: Distribution1D,
    /// Indices of environment emitters (seen by escaping rays).
    environment: Vec<u32>,
    bounds: Aabb,
    /// Participating media (see [`crate::medium`]); shapes name them as interior/exterior.
    pub media: Vec<Medium>,
    /// The medium around each emitter that is not on a shape (a point light in fog).
    pub emitter_media: Vec<Option<u32>>,
    /// Some shape's BSDF passes light straight through (`null`, `thindielectric`): shadow rays
    /// of volume integrators pass it.
    null_surfaces: bool,
}

impl Scene {
    /// Assembles a scene: builds the BVH, tells distant lights the scene's extent and builds
    /// the power-proportional light distribution. Cost: dominated by the BVH build.
    pub fn new(shapes: Vec<Shape>, bsdfs: Vec<Bsdf>, mut emitters: Vec<Emitter>) -> Scene {
        let accel = Accel::build(&shapes);
        // emitting meshes are sampled by area: build their tables now rather than in a render
        for s in shapes.iter().filter(|s| s.emitter.is_some()) {
            if let crate::geometry::ShapeGeometry::Mesh(m) = &s.geometry {
                m.prepare_sampling();
            }
        }
        let bounds = accel.bounds();
        let (center, radius) = bounds.bounding_sphere();
        for e in &mut emitters {
            e.set_scene_sphere(SceneSphere { center, radius });
        }
        let powers: Vec<f32> = emitters.iter().map(|e| e.power(&shapes).mean()).collect();
        let light_distribution = Distribution1D::new(&powers);
        let environment =
            emitters.iter().enumerate().filter(|(_, e)| e.is_environment()).map(|(i, _)| i as u32).collect();
        let emitter_media = vec![None; emitters.len()];
        let null_surfaces = shapes.iter().any(|s| bsdfs.get(s.bsdf as usize).is_some_and(|b| b.has_null_component()));
        Scene {
            shapes,
            bsdfs,
            emitters,
            accel,
            light_distribution,
            environment,
            bounds,
            media: Vec::new(),
            emitter_media,
            null_surfaces,
        }
    }

    /// Gives the scene its media and the medium around each emitter.
    pub fn set_media(&mut self, media: Vec<Medium>, emitter_media: Vec<Option<u32>>) {
        self.media = media;
        self.emitter_media = emitter_media;
    }

    /// True when some shape's BSDF has a null component (see [`Bsdf::null_transmission`]).
    pub fn has_null_surfaces(&self) -> bool {
        self.null_surfaces
    }

    /// True when some shape bounds a medium that scatters or absorbs (volume integrators then
    /// have work to do).
    pub fn has_media(&self) -> bool {
        self.media.iter().any(|m| !m.is_vacuum())
    }

    /// Bounds of all geometry.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// The nearest surface hit along `ray`.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<SurfaceInteraction> {
        let hit = self.accel.intersect(&self.shapes, ray)?;
        Some(self.interaction(ray, &hit))
    }

    /// Distance to the nearest surface along `ray`, without completing the hit. Cost: one ray.
    #[inline]
    pub fn hit_distance(&self, ray: &Ray) -> Option<f32> {
        self.accel.intersect(&self.shapes, ray).map(|h| h.t)
    }

    /// True when something blocks `ray`.
    #[inline]
    pub fn occluded(&self, ray: &Ray) -> bool {
        self.accel.occluded(&self.shapes, ray)
    }

    /// Completes a hit record into a surface interaction (normals, frame, uv).
    #[inline]
    pub fn interaction(&self, ray: &Ray, hit: &Hit) -> SurfaceInteraction {
        let shape = &self.shapes[hit.shape as usize];
        let p = ray.at(hit.t);
        let (mut ng, ns, uv, dpdu) = shape.shading(hit.index, hit.local, p);
        // keep the geometric normal on the shading normal's side (offsets and sidedness agree)
        if ng.dot(ns) < 0.0 {
            ng = -ng;
        }
        let ns = if ns.is_finite() && ns != crate::math::Vec3::ZERO { ns } else { ng };
        let sh = if dpdu != crate::math::Vec3::ZERO { Frame::from_normal_tangent(ns, dpdu) } else { Frame::from_z(ns) };
        SurfaceInteraction { p, t: hit.t, ng, sh, uv, wi: -ray.d, shape: hit.shape }
    }

    /// The BSDF of a hit.
    #[inline]
    pub fn bsdf(&self, si: &SurfaceInteraction) -> &Bsdf {
        &self.bsdfs[self.shapes[si.shape as usize].bsdf as usize]
    }

    /// The area emitter on the hit shape, if any.
    #[inline]
    pub fn area_emitter(&self, si: &SurfaceInteraction) -> Option<(u32, &crate::light::AreaLight)> {
        let e = self.shapes[si.shape as usize].emitter?;
        match &self.emitters[e as usize] {
            Emitter::Area(a) => Some((e, a)),
            _ => None,
        }
    }

    /// Picks an emitter proportionally to power: `(index, probability)`, and `u` remapped.
    #[inline]
    pub fn sample_emitter(&self, u: f32) -> Option<(usize, f32, f32)> {
        if self.emitters.is_empty() {
            return None;
        }
        Some(self.light_distribution.sample(u))
    }

    /// Probability that [`Scene::sample_emitter`] picks emitter `i`.
    #[inline]
    pub fn emitter_pmf(&self, i: usize) -> f32 {
        self.light_distribution.pmf(i)
    }

    /// Environment emitters.
    pub fn environment_emitters(&self) -> &[u32] {
        &self.environment
    }
}
