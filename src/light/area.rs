use super::{EmissionSample, LightSample};
use crate::geometry::{Shape, SurfaceInteraction};
use crate::math::{Frame, PI, Ray, Rgb, Vec2, Vec3, offset_ray_origin, warp};
use crate::spectral::wavelengths::Wavelengths;
use crate::texture::{TexPoint, Texture};

/// A diffuse area light on a shape, emitting `radiance` from the side its normals face
/// (Mitsuba's `area`).
#[derive(Clone, Debug)]
pub struct AreaLight {
    /// Index of the shape in the scene.
    pub shape: u32,
    /// The radiance; in a scene loaded for spectral transport a [`Texture::Spectral`] as light.
    pub radiance: Texture,
}

impl AreaLight {
    /// Radiance at the wavelengths `wl` leaving the hit surface towards the ray's origin.
    /// Cost: one texture lookup.
    #[inline]
    pub fn eval(&self, si: &SurfaceInteraction, wl: Wavelengths) -> Rgb {
        if si.wi.dot(si.sh.z) <= 0.0 {
            return Rgb::BLACK;
        }
        match self.radiance.constant() {
            Some(c) => c,
            None => self.radiance.eval(TexPoint { wavelengths: wl, ..si.uv }),
        }
    }

    /// Radiance at the wavelengths `wl` at texture coordinates `uv` of the light's shape.
    /// Cost: one texture lookup (none for a constant radiance).
    #[inline]
    pub fn radiance_at(&self, uv: Vec2, wl: Wavelengths) -> Rgb {
        match self.radiance.constant() {
            Some(c) => c,
            None => self.radiance.eval(TexPoint::at(uv, wl)),
        }
    }

    #[inline]
    pub(super) fn sample_li(
        &self,
        shapes: &[Shape],
        p: Vec3,
        u: Vec2,
        u_pick: u64,
        wl: Wavelengths,
    ) -> Option<LightSample> {
        let shape = &shapes[self.shape as usize];
        let (ps, pdf) = shape.sample_direction(p, u, u_pick, self.radiance.constant().is_none())?;
        let d = ps.p - p;
        let dist = d.length();
        if !(dist > 0.0) {
            return None;
        }
        let wi = d / dist;
        if ps.n.dot(-wi) <= 0.0 {
            return None;
        }
        Some(LightSample { wi, p: ps.p, dist, radiance: self.radiance_at(ps.uv, wl), pdf, delta: false, n: ps.n })
    }

    pub(super) fn sample_le(
        &self,
        shapes: &[Shape],
        u_pos: Vec2,
        u_dir: Vec2,
        u_pick: u64,
        wl: Wavelengths,
    ) -> Option<EmissionSample> {
        let shape = &shapes[self.shape as usize];
        let ps = shape.sample_position(u_pos, u_pick);
        if !(ps.pdf > 0.0) {
            return None;
        }
        let local = warp::square_to_cosine_hemisphere(u_dir);
        let d = Frame::from_z(ps.n).to_world(local);
        let o = offset_ray_origin(ps.p, ps.n, d);
        // Le·cos / (pdf_A · cos/π)
        let weight = self.radiance_at(ps.uv, wl) * (PI / ps.pdf);
        Some(EmissionSample { ray: Ray::new(o, d), n: ps.n, weight })
    }

    pub(super) fn power(&self, shapes: &[Shape]) -> Rgb {
        self.radiance.mean() * (PI * shapes[self.shape as usize].area())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{ShapeGeometry, Sphere};
    use crate::math::Mat3;

    fn sphere_light(radiance: Texture) -> (Vec<Shape>, AreaLight) {
        let rotation = Mat3::from_rotation_x(0.7);
        let shape = Shape {
            geometry: ShapeGeometry::Sphere(Sphere { center: Vec3::new(0.2, -0.1, 4.0), radius: 1.5, rotation }),
            bsdf: 0,
            emitter: Some(0),
            flip_normals: false,
            name: "light".into(),
            media: Default::default(),
        };
        (vec![shape], AreaLight { shape: 0, radiance })
    }

    /// A textured sphere light's samples carry the radiance at their points' own texture
    /// coordinates (those a ray hitting the point would read); an untextured light's samples,
    /// which skip the coordinates, land on the same points with the same densities.
    #[test]
    fn sphere_light_samples_read_the_texture_where_they_land() {
        let checker = Texture::Checkerboard {
            color0: Rgb::splat(1.0),
            color1: Rgb::splat(5.0),
            to_uv: Mat3::from_scale(glam::Vec2::splat(6.0)),
        };
        let (shapes, textured) = sphere_light(checker);
        let (_, plain) = sphere_light(Texture::Constant(Rgb::splat(2.0)));
        let ShapeGeometry::Sphere(sphere) = &shapes[0].geometry else { unreachable!() };
        let mut rng = crate::sampler::Pcg32::new(4, 2);
        let mut bright = 0;
        for _ in 0..2000 {
            let (u, pick) = (rng.next_vec2(), rng.next_u64());
            let Some(a) = textured.sample_li(&shapes, Vec3::ZERO, u, pick, Wavelengths::RGB) else { continue };
            let (_, uv, ..) = sphere.shading(a.p);
            assert_eq!(a.radiance, textured.radiance_at(uv, Wavelengths::RGB));
            bright += (a.radiance.r > 2.0) as u32;
            let b = plain.sample_li(&shapes, Vec3::ZERO, u, pick, Wavelengths::RGB).unwrap();
            assert_eq!((a.p, a.n, a.pdf), (b.p, b.n, b.pdf));
        }
        assert!((500..1500).contains(&bright), "both squares are sampled: {bright} of 2000 bright");
    }

    /// The same for a mesh light (a rectangle facing the origin): a textured one's samples read
    /// the texture at their points' coordinates, an untextured one's (which skip them) land on
    /// the same points with the same densities.
    #[test]
    fn mesh_light_samples_read_the_texture_where_they_land() {
        use crate::geometry::TriangleMesh;
        use crate::math::{Mat4, Transform};
        let to_world = Transform::new(
            Mat4::from_translation(glam::Vec3::new(0.3, 0.0, 4.0)) * Mat4::from_rotation_x(std::f32::consts::PI),
        )
        .unwrap();
        let mesh = TriangleMesh::rectangle(&to_world);
        let shape = Shape {
            geometry: ShapeGeometry::Mesh(mesh),
            bsdf: 0,
            emitter: Some(0),
            flip_normals: false,
            name: "light".into(),
            media: Default::default(),
        };
        let checker = Texture::Checkerboard {
            color0: Rgb::splat(1.0),
            color1: Rgb::splat(5.0),
            to_uv: Mat3::from_scale(glam::Vec2::splat(4.0)),
        };
        let shapes = vec![shape];
        let textured = AreaLight { shape: 0, radiance: checker };
        let plain = AreaLight { shape: 0, radiance: Texture::Constant(Rgb::splat(2.0)) };
        let ShapeGeometry::Mesh(m) = &shapes[0].geometry else { unreachable!() };
        let mut rng = crate::sampler::Pcg32::new(5, 3);
        let mut bright = 0;
        for _ in 0..2000 {
            let (u, pick) = (rng.next_vec2(), rng.next_u64());
            let a =
                textured.sample_li(&shapes, Vec3::ZERO, u, pick, Wavelengths::RGB).expect("the light faces the origin");
            let full = m.sample_position(u, pick);
            assert_eq!(a.p, full.p);
            assert_eq!(a.radiance, textured.radiance_at(full.uv, Wavelengths::RGB));
            bright += (a.radiance.r > 2.0) as u32;
            let b = plain.sample_li(&shapes, Vec3::ZERO, u, pick, Wavelengths::RGB).unwrap();
            assert_eq!((a.p, a.n, a.pdf), (b.p, b.n, b.pdf));
        }
        assert!((500..1500).contains(&bright), "both squares are sampled: {bright} of 2000 bright");
    }
}
