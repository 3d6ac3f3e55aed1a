use crate::math::{Frame, Ray, Vec2, Vec3, offset_ray_origin};

/// What the renderer knows about a ray's hit on a surface. Built once per hit by
/// [`crate::scene::Scene::interaction`]; cost: a few normalisations.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceInteraction {
    /// Hit point, in world space.
    pub p: Vec3,
    /// Ray parameter of the hit.
    pub t: f32,
    /// Unit geometric normal, turned to the same side as the shading normal.
    pub ng: Vec3,
    /// Shading frame; `sh.z` is the (interpolated) shading normal, after `flip_normals`.
    pub sh: Frame,
    /// Where textures are looked up: the surface parameterisation (`uv.st`) and, on meshes,
    /// the triangle and barycentrics.
    pub uv: crate::texture::TexPoint,
    /// Unit direction back along the incoming ray, in world space.
    pub wi: Vec3,
    /// Index of the shape that was hit, in [`crate::scene::Scene::shapes`] (inside an
    /// instance: the shape of the group).
    pub shape: u32,
    /// The instance the shape was hit through, in [`crate::accel::Accel::instances`]
    /// ([`crate::accel::NO_INSTANCE`] for a shape of the top level).
    pub instance: u32,
    /// Scene time of the ray that found the hit; rays spawned here carry it on.
    pub time: f32,
}

impl SurfaceInteraction {
    /// This hit with its colours looked up at `wl` (a spectral path's wavelengths). Cost: a
    /// copy.
    #[inline]
    pub fn at_wavelengths(mut self, wl: crate::spectral::wavelengths::Wavelengths) -> SurfaceInteraction {
        self.uv.wavelengths = wl;
        self
    }

    /// Sets the wavelengths of `hit`, if any, in place (see [`SurfaceInteraction::at_wavelengths`]).
    #[inline]
    pub fn set_wavelengths(hit: &mut Option<SurfaceInteraction>, wl: crate::spectral::wavelengths::Wavelengths) {
        if let Some(si) = hit {
            si.uv.wavelengths = wl;
        }
    }

    /// A ray leaving the surface in direction `d`, offset to avoid re-hitting it.
    #[inline]
    pub fn spawn_ray(&self, d: Vec3) -> Ray {
        Ray::new(offset_ray_origin(self.p, self.ng, d), d).at_time(self.time)
    }

    /// A ray from the surface towards the point `target`, ending just short of it.
    #[inline]
    pub fn spawn_ray_to(&self, target: Vec3) -> Ray {
        let d = target - self.p;
        let o = offset_ray_origin(self.p, self.ng, d);
        let dist = (target - o).length();
        let d = (target - o) / dist;
        Ray::bounded(o, d, 0.0, dist * (1.0 - 1e-4)).at_time(self.time)
    }

    /// An id of the surface as placed: the shape for a shape of the top level, and one that
    /// differs between instances of the same group shape otherwise (photon gathers treat
    /// photons on the query's own surface specially). Never `u32::MAX`. Cost: O(1).
    #[inline]
    pub fn surface_id(&self) -> u32 {
        if self.instance == crate::accel::NO_INSTANCE {
            return self.shape;
        }
        let id = self.shape.wrapping_add(self.instance.wrapping_add(1).wrapping_mul(0x9E37_79B1));
        if id == u32::MAX { 0 } else { id }
    }

    /// `wi` in the local shading frame.
    #[inline]
    pub fn wi_local(&self) -> Vec3 {
        self.sh.to_local(self.wi)
    }
}

/// A point sampled on a shape's surface.
#[derive(Clone, Copy, Debug)]
pub struct PositionSample {
    /// The point.
    pub p: Vec3,
    /// Unit (shading) normal at the point, after `flip_normals`.
    pub n: Vec3,
    /// Texture coordinates at the point (zero from [`crate::geometry::Shape::sample_direction`]
    /// on a sphere when not asked for).
    pub uv: Vec2,
    /// Density per unit area.
    pub pdf: f32,
}
