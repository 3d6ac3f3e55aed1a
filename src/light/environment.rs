use std::sync::Arc;

use super::{EmissionSample, LightColour, LightSample, SceneSphere};
use crate::math::{Distribution2D, Frame, INV_4PI, PI, Ray, Rgb, Transform, Vec2, Vec3, warp};
use crate::spectral::colour;
use crate::spectral::wavelengths::Wavelengths;
use crate::texture::Bitmap;

/// Uniform radiance from every direction (Mitsuba's `constant`).
#[derive(Clone, Debug)]
pub struct ConstantLight {
    pub radiance: LightColour,
    pub scene: SceneSphere,
}

/// Photons from a distant light start on a disk covering the scene, perpendicular to their
/// direction `d` (pointing into the scene).
fn distant_ray(scene: &SceneSphere, d: Vec3, u: Vec2) -> (Ray, f32) {
    let r = scene.disk_radius();
    let f = Frame::from_z(d);
    let q = warp::square_to_disk_concentric(u) * r;
    let o = scene.center - d * r + f.x * q.x + f.y * q.y;
    (Ray::new(o, d), scene.disk_area())
}

impl ConstantLight {
    pub(super) fn sample_li(&self, p: Vec3, u: Vec2, wl: Wavelengths) -> Option<LightSample> {
        let wi = warp::square_to_uniform_sphere(u);
        let far = 2.0 * self.scene.radius.max(1.0) + (p - self.scene.center).length();
        Some(LightSample {
            wi,
            p: p + wi * far,
            dist: f32::INFINITY,
            radiance: self.radiance.at(wl),
            pdf: INV_4PI,
            delta: false,
            n: Vec3::ZERO,
        })
    }

    pub(super) fn pdf(&self, _d: Vec3) -> f32 {
        INV_4PI
    }

    pub(super) fn sample_le(&self, u_pos: Vec2, u_dir: Vec2, wl: Wavelengths) -> Option<EmissionSample> {
        let d = warp::square_to_uniform_sphere(u_dir);
        let (ray, disk_area) = distant_ray(&self.scene, d, u_pos);
        Some(EmissionSample { ray, n: d, weight: self.radiance.at(wl) * (disk_area / INV_4PI) })
    }

    pub(super) fn power(&self) -> Rgb {
        let r = self.scene.radius.max(1e-3);
        self.radiance.rgb * (4.0 * PI * PI * r * r)
    }
}

/// An environment map in equirectangular layout (Mitsuba's `envmap`): `u = atan2(x, −z)/2π`,
/// `v = acos(y)/π` in the light's frame, importance-sampled by luminance × sin θ. In spectral
/// transport each texel is light of its own colour ([`colour::emission`]) and the filter
/// blends the texels' values, as Mitsuba 3's spectral `envmap` does.
#[derive(Clone, Debug)]
pub struct EnvMap {
    pub image: Arc<Bitmap>,
    pub to_world: Transform,
    pub scale: f32,
    pub scene: SceneSphere,
    distribution: Arc<Distribution2D>,
}

impl EnvMap {
    /// Builds the sampling distribution. Cost: O(texels).
    pub fn new(image: Arc<Bitmap>, to_world: Transform, scale: f32) -> EnvMap {
        let (w, h) = (image.width, image.height);
        let mut weights = vec![0.0f32; w * h];
        for y in 0..h {
            let sin_theta = (PI * (y as f32 + 0.5) / h as f32).sin();
            for x in 0..w {
                weights[y * w + x] = image.texels[y * w + x].luminance().max(0.0) * sin_theta;
            }
        }
        let distribution = Arc::new(Distribution2D::new(&weights, w, h));
        EnvMap { image, to_world, scale, scene: SceneSphere::default(), distribution }
    }

    fn direction_to_uv(&self, d: Vec3) -> Option<(Vec2, f32)> {
        let v = self.to_world.inverse().vector(d).normalize_or_zero();
        if v == Vec3::ZERO {
            return None;
        }
        let mut u = v.x.atan2(-v.z) * (0.5 / PI);
        if u < 0.0 {
            u += 1.0;
        }
        let theta = v.y.clamp(-1.0, 1.0).acos();
        Some((Vec2::new(u.min(1.0), theta / PI), theta.sin()))
    }

    fn uv_to_direction(&self, uv: Vec2) -> (Vec3, f32) {
        let phi = uv.x * 2.0 * PI;
        let theta = uv.y * PI;
        let (st, ct) = theta.sin_cos();
        let (sp, cp) = phi.sin_cos();
        let local = Vec3::new(st * sp, ct, -st * cp);
        (self.to_world.vector(local).normalize(), st)
    }

    /// Radiance at the wavelengths `wl` arriving from direction `d` (pointing away from the
    /// scene). Cost: one to four texel lookups (and as many table interpolations in spectral
    /// transport).
    pub fn eval(&self, d: Vec3, wl: Wavelengths) -> Rgb {
        match self.direction_to_uv(d) {
            Some((uv, _)) => self.radiance_at(uv, wl),
            None => Rgb::BLACK,
        }
    }

    /// The radiance at the wavelengths `wl` at texture coordinates `uv`.
    #[inline]
    fn radiance_at(&self, uv: Vec2, wl: Wavelengths) -> Rgb {
        let image = &*self.image;
        let v = match wl.get() {
            None => image.eval(uv),
            Some(_) => {
                image.filter_with(uv, || colour::emission(image.mean(), wl), |i| colour::emission(image.texels[i], wl))
            }
        };
        v * self.scale
    }

    pub(super) fn pdf(&self, d: Vec3) -> f32 {
        match self.direction_to_uv(d) {
            Some((uv, sin_theta)) if sin_theta > 0.0 => self.distribution.pdf(uv) / (2.0 * PI * PI * sin_theta),
            _ => 0.0,
        }
    }

    fn sample_direction(&self, u: Vec2, wl: Wavelengths) -> Option<(Vec3, f32, Rgb)> {
        let (uv, pdf_uv) = self.distribution.sample(u);
        let (d, sin_theta) = self.uv_to_direction(uv);
        if !(sin_theta > 0.0 && pdf_uv > 0.0) {
            return None;
        }
        Some((d, pdf_uv / (2.0 * PI * PI * sin_theta), self.radiance_at(uv, wl)))
    }

    pub(super) fn sample_li(&self, p: Vec3, u: Vec2, wl: Wavelengths) -> Option<LightSample> {
        let (wi, pdf, radiance) = self.sample_direction(u, wl)?;
        let far = 2.0 * self.scene.radius.max(1.0) + (p - self.scene.center).length();
        Some(LightSample { wi, p: p + wi * far, dist: f32::INFINITY, radiance, pdf, delta: false, n: Vec3::ZERO })
    }

    pub(super) fn sample_le(&self, u_pos: Vec2, u_dir: Vec2, wl: Wavelengths) -> Option<EmissionSample> {
        let (wi, pdf, radiance) = self.sample_direction(u_dir, wl)?;
        let (ray, disk_area) = distant_ray(&self.scene, -wi, u_pos);
        Some(EmissionSample { ray, n: -wi, weight: radiance * (disk_area / pdf) })
    }

    pub(super) fn power(&self) -> Rgb {
        // ∫ L dω over the sphere (texels weighted by their solid angle) times the disk area
        let (w, h) = (self.image.width, self.image.height);
        let mut sum = [0.0f64; 3];
        for y in 0..h {
            // exact solid angle of a texel of this row
            let theta0 = std::f64::consts::PI * y as f64 / h as f64;
            let theta1 = std::f64::consts::PI * (y + 1) as f64 / h as f64;
            let d_omega = (theta0.cos() - theta1.cos()) * (2.0 * std::f64::consts::PI / w as f64);
            for x in 0..w {
                let c = self.image.texels[y * w + x];
                sum[0] += c.r as f64 * d_omega;
                sum[1] += c.g as f64 * d_omega;
                sum[2] += c.b as f64 * d_omega;
            }
        }
        let r = self.scene.radius.max(1e-3);
        Rgb::new(sum[0] as f32, sum[1] as f32, sum[2] as f32) * (self.scale * PI * r * r)
    }
}
