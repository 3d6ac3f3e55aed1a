//! Shapes: triangle meshes (also Mitsuba's `rectangle` and `cube`), analytic spheres, disks and
//! cylinders,
//! and the OBJ and PLY loaders.

mod cylinder;
mod disk;
mod interaction;
mod mesh;
pub mod obj;
pub mod ply;
pub mod serialized;
mod sphere;

pub use cylinder::Cylinder;
pub use disk::Disk;
pub use interaction::{PositionSample, SurfaceInteraction};
pub use mesh::{HitTriangle, MeshError, TriangleMesh};
pub use sphere::Sphere;

use crate::math::{Aabb, Vec2, Vec3};

/// The geometry of one shape.
#[derive(Clone, Debug)]
pub enum ShapeGeometry {
    Mesh(TriangleMesh),
    Sphere(Sphere),
    Disk(Disk),
    Cylinder(Cylinder),
}

/// The local geometry at a hit: normals, texture coordinates and the surface's tangents.
#[derive(Clone, Copy, Debug)]
pub struct ShadingGeometry {
    /// Geometric normal (after `flip_normals`).
    pub ng: Vec3,
    /// Shading normal (after `flip_normals`).
    pub ns: Vec3,
    pub uv: Vec2,
    /// ∂p/∂u (zero where the parameterisation has none).
    pub dpdu: Vec3,
    /// ∂p/∂v.
    pub dpdv: Vec3,
}

/// A shape of the scene: geometry plus the BSDF and (optionally) area emitter attached to it.
#[derive(Clone, Debug)]
pub struct Shape {
    pub geometry: ShapeGeometry,
    /// Index into [`crate::scene::Scene::bsdfs`].
    pub bsdf: u32,
    /// Index into [`crate::scene::Scene::emitters`] of the area emitter on this shape.
    pub emitter: Option<u32>,
    /// Mitsuba's `flip_normals`: turns the normals (and so the emitting side) around.
    pub flip_normals: bool,
    /// The shape's `id` or, without one, its plugin name: for messages.
    pub name: String,
    /// The media inside and outside the shape.
    pub media: crate::medium::MediumInterface,
}

impl Shape {
    /// Surface area. Cost: O(1).
    pub fn area(&self) -> f32 {
        match &self.geometry {
            ShapeGeometry::Mesh(m) => m.area(),
            ShapeGeometry::Sphere(s) => s.area(),
            ShapeGeometry::Disk(d) => d.area(),
            ShapeGeometry::Cylinder(c) => c.area(),
        }
    }

    /// Bounding box. Cost: O(vertices) for meshes.
    pub fn bounds(&self) -> Aabb {
        match &self.geometry {
            ShapeGeometry::Mesh(m) => m.bounds(),
            ShapeGeometry::Sphere(s) => s.bounds(),
            ShapeGeometry::Disk(d) => d.bounds(),
            ShapeGeometry::Cylinder(c) => c.bounds(),
        }
    }

    /// Number of primitives the acceleration structure holds for this shape.
    pub fn primitive_count(&self) -> usize {
        match &self.geometry {
            ShapeGeometry::Mesh(m) => m.indices.len(),
            _ => 1,
        }
    }

    /// Asks the memory system for what [`Shape::shading`] of the hit triangle `tri` reads
    /// (its vertex normals and uvs), so that a ray tracer can start the loads as soon as it has
    /// a candidate hit. A hint: no effect on results.
    #[inline(always)]
    pub fn prefetch_shading(&self, tri: &HitTriangle) {
        if let ShapeGeometry::Mesh(m) = &self.geometry {
            m.prefetch_attributes(tri);
        }
    }

    #[inline]
    fn flip(&self, n: Vec3) -> Vec3 {
        if self.flip_normals { -n } else { n }
    }

    /// A point uniform in area. `u_pick` chooses the triangle of a mesh.
    pub fn sample_position(&self, u: Vec2, u_pick: u64) -> PositionSample {
        self.sample_position_with(u, u_pick, true)
    }

    /// [`Shape::sample_position`], with the point's `uv` only `with_uv` for meshes (zero
    /// otherwise; the analytic shapes' cost nothing to skip).
    #[inline]
    fn sample_position_with(&self, u: Vec2, u_pick: u64, with_uv: bool) -> PositionSample {
        let mut ps = match &self.geometry {
            ShapeGeometry::Mesh(m) => m.sample_position_with(u, u_pick, with_uv),
            ShapeGeometry::Sphere(s) => s.sample_position(u),
            ShapeGeometry::Disk(d) => d.sample_position(u),
            ShapeGeometry::Cylinder(c) => c.sample_position(u),
        };
        ps.n = self.flip(ps.n);
        ps
    }

    /// A point on the shape for lighting the reference point `r`, and its density per unit solid
    /// angle at `r`. Spheres sample the visible cone, other shapes area; spheres and meshes give
    /// the point's `uv` only `with_uv` (zero otherwise).
    #[inline]
    pub fn sample_direction(&self, r: Vec3, u: Vec2, u_pick: u64, with_uv: bool) -> Option<(PositionSample, f32)> {
        match &self.geometry {
            ShapeGeometry::Sphere(s) if !self.flip_normals => s.sample_direction(r, u, with_uv),
            _ => {
                let ps = self.sample_position_with(u, u_pick, with_uv);
                let pdf = area_to_solid_angle(ps.pdf, r, ps.p, ps.n)?;
                Some((ps, pdf))
            }
        }
    }

    /// Density of [`Shape::sample_direction`] from `r` for the surface point `p` with normal `n`.
    pub fn pdf_direction(&self, r: Vec3, p: Vec3, n: Vec3) -> f32 {
        match &self.geometry {
            ShapeGeometry::Sphere(s) if !self.flip_normals => s.pdf_direction(r, p, n),
            _ => {
                let a = self.area();
                if a <= 0.0 {
                    return 0.0;
                }
                area_to_solid_angle(1.0 / a, r, p, n).unwrap_or(0.0)
            }
        }
    }

    /// Geometric and shading normals, texture coordinates and the tangents ∂p/∂u, ∂p/∂v of a
    /// hit given the accelerator's hit record (`index` is the triangle; `b` the barycentrics or
    /// the disk's local point; `tri` the triangle as the hit record carries it, or
    /// [`HitTriangle::NONE`] to have it read from the mesh).
    #[inline]
    pub fn shading(&self, index: u32, b: Vec2, p: Vec3, tri: &HitTriangle) -> ShadingGeometry {
        let (ng, ns, uv, dpdu, dpdv) = match &self.geometry {
            ShapeGeometry::Mesh(m) => {
                let read;
                let tri = if *tri == HitTriangle::NONE {
                    read = m.hit_triangle(index as usize);
                    &read
                } else {
                    tri
                };
                m.shading_of(tri, b.x, b.y)
            }
            ShapeGeometry::Sphere(s) => {
                let (n, uv, dpdu, dpdv) = s.shading(p);
                (n, n, uv, dpdu, dpdv)
            }
            ShapeGeometry::Disk(d) => {
                let (n, uv, dpdu, dpdv) = d.shading(b);
                (n, n, uv, dpdu, dpdv)
            }
            ShapeGeometry::Cylinder(c) => {
                let (n, uv, dpdu, dpdv) = c.shading(p);
                (n, n, uv, dpdu, dpdv)
            }
        };
        ShadingGeometry { ng: self.flip(ng), ns: self.flip(ns), uv, dpdu, dpdv }
    }
}

/// Converts an area density at `p` (normal `n`) to a solid-angle density seen from `r`:
/// `pdf · d² / |cos θ|`. `None` when the point is edge-on or coincides with `r`.
#[inline]
pub fn area_to_solid_angle(pdf_area: f32, r: Vec3, p: Vec3, n: Vec3) -> Option<f32> {
    let d = p - r;
    let dist2 = d.length_squared();
    if dist2 <= 0.0 || !dist2.is_finite() {
        return None;
    }
    let cos = (n.dot(d) / dist2.sqrt()).abs();
    if cos <= 1e-7 {
        return None;
    }
    let pdf = pdf_area * dist2 / cos;
    pdf.is_finite().then_some(pdf)
}
