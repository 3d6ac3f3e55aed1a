//! Emitters: a closed set with light sampling for next-event estimation (`sample_li`,
//! `pdf_li`), emission evaluation, and emission sampling for photon tracing (`sample_le`).
//!
//! Every emitter reports its total power, which drives photon emission (shadow rays pick
//! emitters by their `sampling_weight`, see [`crate::scene::Scene::sample_emitter`]).

mod area;
mod colour;
mod environment;
mod point;
mod projector;

pub use area::AreaLight;
pub use colour::LightColour;
pub use environment::{ConstantLight, EnvMap};
pub use point::{DirectionalLight, PointLight, SpotLight};
pub use projector::ProjectorLight;

use crate::geometry::Shape;
use crate::math::{Ray, Rgb, Vec2, Vec3};
use crate::spectral::wavelengths::Wavelengths;

/// A light sample for a shading point.
#[derive(Clone, Copy, Debug)]
pub struct LightSample {
    /// Unit direction from the shading point towards the light.
    pub wi: Vec3,
    /// The point on the light (for infinitely distant lights: far along `wi`).
    pub p: Vec3,
    /// Distance to `p` (infinite for distant lights).
    pub dist: f32,
    /// Radiance (or, for delta lights, intensity / dist²) arriving along `-wi`, at the
    /// wavelengths the light was sampled at.
    pub radiance: Rgb,
    /// Solid-angle density of the sample (1 for delta lights).
    pub pdf: f32,
    /// True for point-like or directional lights that BSDF sampling can never hit.
    pub delta: bool,
    /// Unit normal of an area light at `p` (zero for other lights).
    pub n: Vec3,
}

impl LightSample {
    /// The shadow ray from `p` (a point in a medium, which needs no offset from a surface)
    /// towards the sample, stopping just short of the light.
    #[inline]
    pub fn shadow_ray_from(&self, p: Vec3) -> Ray {
        if self.dist.is_finite() {
            Ray::bounded(p, self.wi, 0.0, self.dist * (1.0 - 1e-4))
        } else {
            Ray::new(p, self.wi)
        }
    }
}

/// An emitted photon (or light path start).
#[derive(Clone, Copy, Debug)]
pub struct EmissionSample {
    pub ray: Ray,
    /// Unit normal at the origin (zero for point lights).
    pub n: Vec3,
    /// `Le · |cos| / (pdf_pos · pdf_dir)`: the power this single sample carries, at the
    /// wavelengths the light was sampled at.
    pub weight: Rgb,
}

/// A light source (Mitsuba's emitter plugins of the same names).
#[derive(Clone, Debug)]
pub enum Emitter {
    Area(AreaLight),
    Point(PointLight),
    Spot(SpotLight),
    Projector(ProjectorLight),
    Directional(DirectionalLight),
    Constant(ConstantLight),
    EnvMap(EnvMap),
}

/// Centre and radius of the scene's bounding sphere, which distant lights need.
#[derive(Clone, Copy, Debug, Default)]
pub struct SceneSphere {
    pub center: Vec3,
    pub radius: f32,
}

impl SceneSphere {
    /// Radius of the disk covering the scene that light paths from lights at infinity start
    /// on (at least 10⁻³, for an empty scene).
    #[inline]
    pub fn disk_radius(&self) -> f32 {
        self.radius.max(1e-3)
    }

    /// Area of that disk.
    #[inline]
    pub fn disk_area(&self) -> f32 {
        let r = self.disk_radius();
        crate::math::PI * r * r
    }
}

impl Emitter {
    /// Samples incident light at `p`, its radiance at the wavelengths `wl` (textures
    /// converted texel by texel in spectral transport). `u` picks the position/direction,
    /// `u_pick` a triangle. Cost: O(1), O(log n) for environment maps.
    #[inline]
    pub fn sample_li(&self, shapes: &[Shape], p: Vec3, u: Vec2, u_pick: u64, wl: Wavelengths) -> Option<LightSample> {
        let s = match self {
            Emitter::Area(a) => a.sample_li(shapes, p, u, u_pick, wl),
            Emitter::Point(l) => l.sample_li(p, wl),
            Emitter::Spot(l) => l.sample_li(p, wl),
            Emitter::Projector(l) => l.sample_li(p, wl),
            Emitter::Directional(l) => l.sample_li(p, wl),
            Emitter::Constant(l) => l.sample_li(p, u, wl),
            Emitter::EnvMap(l) => l.sample_li(p, u, wl),
        }?;
        (s.pdf > 0.0 && s.pdf.is_finite() && s.radiance.is_finite() && !s.radiance.is_black()).then_some(s)
    }

    /// Density with which [`Emitter::sample_li`] at `p` picks the point `q` with normal `n` on
    /// an area light. Zero for delta lights.
    pub fn pdf_li(&self, shapes: &[Shape], p: Vec3, q: Vec3, n: Vec3) -> f32 {
        match self {
            Emitter::Area(a) => shapes[a.shape as usize].pdf_direction(p, q, n),
            _ => 0.0,
        }
    }

    /// Density of sampling the direction `d` from anywhere for an environment light.
    pub fn pdf_env(&self, d: Vec3) -> f32 {
        match self {
            Emitter::Constant(l) => l.pdf(d),
            Emitter::EnvMap(l) => l.pdf(d),
            _ => 0.0,
        }
    }

    /// Radiance at the wavelengths `wl` arriving along a ray that escapes the scene in
    /// direction `d`. Cost: O(1), four texel lookups at most.
    pub fn eval_env(&self, d: Vec3, wl: Wavelengths) -> Rgb {
        match self {
            Emitter::Constant(l) => l.radiance.at(wl),
            Emitter::EnvMap(l) => l.eval(d, wl),
            _ => Rgb::BLACK,
        }
    }

    /// True for lights at infinity (environment lights), which rays that escape see.
    pub fn is_environment(&self) -> bool {
        matches!(self, Emitter::Constant(_) | Emitter::EnvMap(_))
    }

    /// Samples an emitted ray for photon tracing, its weight at the wavelengths `wl`: `u_pos`
    /// places the origin, `u_dir` the direction, `u_pick` a triangle. Cost: as
    /// [`Emitter::sample_li`].
    pub fn sample_le(
        &self,
        shapes: &[Shape],
        u_pos: Vec2,
        u_dir: Vec2,
        u_pick: u64,
        wl: Wavelengths,
    ) -> Option<EmissionSample> {
        let s = match self {
            Emitter::Area(a) => a.sample_le(shapes, u_pos, u_dir, u_pick, wl),
            Emitter::Point(l) => l.sample_le(u_dir, wl),
            Emitter::Spot(l) => l.sample_le(u_dir, wl),
            Emitter::Projector(l) => l.sample_le(u_dir, wl),
            Emitter::Directional(l) => l.sample_le(u_pos, wl),
            Emitter::Constant(l) => l.sample_le(u_pos, u_dir, wl),
            Emitter::EnvMap(l) => l.sample_le(u_pos, u_dir, wl),
        }?;
        (s.weight.is_finite() && !s.weight.is_black() && s.ray.d.is_finite()).then_some(s)
    }

    /// Densities with which [`Emitter::sample_le`] emits from `q` (normal `n`, for area
    /// lights) in the unit direction `d`: `(pdf_pos, pdf_dir)`, the position's per unit area
    /// (for lights at infinity: per unit area of the disk rays start on; 1 for a point) and
    /// the direction's per unit solid angle (1 for a directional light). Bidirectional MIS
    /// compares them with the densities of other techniques. Cost: O(1), O(1) texel lookups
    /// for environment maps.
    pub fn pdf_emission(&self, shapes: &[Shape], n: Vec3, d: Vec3) -> (f32, f32) {
        let disk = |s: &SceneSphere| 1.0 / s.disk_area();
        match self {
            Emitter::Area(a) => {
                let area = shapes[a.shape as usize].area();
                let pos = if area > 0.0 { 1.0 / area } else { 0.0 };
                (pos, n.dot(d).max(0.0) * crate::math::INV_PI)
            }
            Emitter::Point(_) => (1.0, crate::math::INV_4PI),
            Emitter::Spot(l) => (1.0, l.pdf_dir(d)),
            Emitter::Projector(l) => (1.0, l.pdf_dir(d)),
            Emitter::Directional(l) => (disk(&l.scene), 1.0),
            Emitter::Constant(l) => (disk(&l.scene), crate::math::INV_4PI),
            Emitter::EnvMap(l) => (disk(&l.scene), l.pdf(-d)),
        }
    }

    /// True for lights at a single point (point, spot, projector), which no ray can hit.
    pub fn is_delta_position(&self) -> bool {
        matches!(self, Emitter::Point(_) | Emitter::Spot(_) | Emitter::Projector(_))
    }

    /// True for lights no ray can hit: at a point, or shining in a single direction.
    pub fn is_delta(&self) -> bool {
        self.is_delta_position() || matches!(self, Emitter::Directional(_))
    }

    /// True for lights at infinity (directional and environment lights), whose light paths
    /// start on a disk covering the scene.
    pub fn is_at_infinity(&self) -> bool {
        matches!(self, Emitter::Directional(_) | Emitter::Constant(_) | Emitter::EnvMap(_))
    }

    /// Total emitted power in watts (per RGB channel). Cost: O(1), except a one-off integral
    /// for spot lights made at construction.
    pub fn power(&self, shapes: &[Shape]) -> Rgb {
        match self {
            Emitter::Area(a) => a.power(shapes),
            Emitter::Point(l) => l.intensity.rgb * (4.0 * crate::math::PI),
            Emitter::Spot(l) => l.power(),
            Emitter::Projector(l) => l.power(),
            Emitter::Directional(l) => l.power(),
            Emitter::Constant(l) => l.power(),
            Emitter::EnvMap(l) => l.power(),
        }
    }

    /// This emitter moved by the rigid map `t` (for keyframed point and spot lights; other
    /// emitters do not move and come back unchanged). Cost: a clone.
    pub fn moved(&self, t: &crate::math::Transform) -> Emitter {
        match self {
            Emitter::Point(l) => Emitter::Point(PointLight { position: t.point(l.position), ..l.clone() }),
            Emitter::Spot(l) => Emitter::Spot(l.moved(t)),
            other => other.clone(),
        }
    }

    /// Tells distant lights the scene's extent (needed before `power` or `sample_le`).
    pub fn set_scene_sphere(&mut self, s: SceneSphere) {
        match self {
            Emitter::Directional(l) => l.scene = s,
            Emitter::Constant(l) => l.scene = s,
            Emitter::EnvMap(l) => l.scene = s,
            _ => {}
        }
    }

    /// Plugin name, for messages.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Emitter::Area(_) => "area",
            Emitter::Point(_) => "point",
            Emitter::Spot(_) => "spot",
            Emitter::Projector(_) => "projector",
            Emitter::Directional(_) => "directional",
            Emitter::Constant(_) => "constant",
            Emitter::EnvMap(_) => "envmap",
        }
    }
}

#[cfg(test)]
mod tests;
