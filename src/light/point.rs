use super::{EmissionSample, LightColour, LightSample, SceneSphere};
use crate::math::{Frame, INV_4PI, PI, Ray, Rgb, Vec2, Vec3, warp};
use crate::spectral::wavelengths::Wavelengths;
use crate::texture::{TexPoint, Texture};

/// The sample of a light at the point `position` seen from `p`: the direction towards it and
/// `intensity(ω)/d²`, `ω` the direction of emission in `frame`'s coordinates. `None` where the
/// points coincide or nothing is emitted towards `p`. Cost: O(1) plus `intensity`.
pub(super) fn sample_positional(
    position: Vec3,
    frame: &Frame,
    p: Vec3,
    intensity: impl Fn(Vec3) -> Rgb,
) -> Option<LightSample> {
    let d = position - p;
    let dist2 = d.length_squared();
    if !(dist2 > 0.0) {
        return None;
    }
    let dist = dist2.sqrt();
    let wi = d / dist;
    let i = intensity(frame.to_local(-wi));
    if i.is_black() {
        return None;
    }
    Some(LightSample { wi, p: position, dist, radiance: i / dist2, pdf: 1.0, delta: true, n: Vec3::ZERO })
}

/// An isotropic point light (Mitsuba's `point`).
#[derive(Clone, Debug)]
pub struct PointLight {
    pub position: Vec3,
    /// Radiant intensity (W/sr).
    pub intensity: LightColour,
}

impl PointLight {
    pub(super) fn sample_li(&self, p: Vec3, wl: Wavelengths) -> Option<LightSample> {
        let d = self.position - p;
        let dist2 = d.length_squared();
        if !(dist2 > 0.0) {
            return None;
        }
        let dist = dist2.sqrt();
        Some(LightSample {
            wi: d / dist,
            p: self.position,
            dist,
            radiance: self.intensity.at(wl) / dist2,
            pdf: 1.0,
            delta: true,
            n: Vec3::ZERO,
        })
    }

    pub(super) fn sample_le(&self, u: Vec2, wl: Wavelengths) -> Option<EmissionSample> {
        let d = warp::square_to_uniform_sphere(u);
        Some(EmissionSample { ray: Ray::new(self.position, d), n: Vec3::ZERO, weight: self.intensity.at(wl) / INV_4PI })
    }
}

/// A spot light (Mitsuba's `spot`): full intensity within `beam_width` of its axis, fading
/// linearly in angle to zero at `cutoff_angle`; an optional texture is projected over the cone
/// (Mitsuba's `texture`: `uv = ½ + ½·(x, y) / (z·tan cutoff)` in the light's frame).
#[derive(Clone, Debug)]
pub struct SpotLight {
    pub position: Vec3,
    /// Frame whose `z` is the beam axis (`x`, `y`: the texture's axes).
    pub frame: Frame,
    /// The projected texture, if any: a modulation of `intensity` (in a scene loaded for
    /// spectral transport a [`Texture::Spectral`], not as light: the intensity is).
    pub texture: Option<Texture>,
    /// `∫ falloff · texture dω` over the cone (the falloff integral without a texture).
    texture_integral: Rgb,
    pub intensity: LightColour,
    pub cutoff_angle: f32,
    pub beam_width: f32,
    cos_cutoff: f32,
    cos_beam: f32,
    /// ∫ falloff dω over the sphere.
    falloff_integral: f32,
}

impl SpotLight {
    /// A spot light; angles in radians, `beam_width ≤ cutoff_angle`.
    pub fn new(position: Vec3, frame: Frame, intensity: LightColour, cutoff_angle: f32, beam_width: f32) -> SpotLight {
        let cutoff_angle = cutoff_angle.clamp(1e-4, PI);
        let beam_width = beam_width.clamp(0.0, cutoff_angle);
        let mut s = SpotLight {
            position,
            frame,
            intensity,
            cutoff_angle,
            beam_width,
            cos_cutoff: cutoff_angle.cos(),
            cos_beam: beam_width.cos(),
            falloff_integral: 0.0,
            texture: None,
            texture_integral: Rgb::BLACK,
        };
        // ∫ falloff(θ) 2π sin θ dθ, by the midpoint rule on the transition band
        let n = 1024;
        let band = (cutoff_angle - beam_width) as f64;
        let mut integral = 2.0 * std::f64::consts::PI * (1.0 - beam_width.cos() as f64);
        for i in 0..n {
            let theta = beam_width as f64 + band * (i as f64 + 0.5) / n as f64;
            let f = s.falloff(theta.cos() as f32) as f64;
            integral += f * 2.0 * std::f64::consts::PI * theta.sin() * band / n as f64;
        }
        s.falloff_integral = integral as f32;
        s.texture_integral = Rgb::splat(s.falloff_integral);
        s
    }

    /// This light moved by `t`: its position mapped, its frame turned with `t`'s linear part
    /// (axis renormalised, `x` kept as the tangent, as the loader builds it). Cost: a clone.
    pub fn moved(&self, t: &crate::math::Transform) -> SpotLight {
        let z = t.vector(self.frame.z).normalize_or_zero();
        let frame = if z == Vec3::ZERO { self.frame } else { Frame::from_normal_tangent(z, t.vector(self.frame.x)) };
        SpotLight { position: t.point(self.position), frame, ..self.clone() }
    }

    /// This light with `texture` projected over its cone; the power integral is taken on a
    /// 256 × 256 grid over the cone (cost: 65 536 texture lookups, once).
    pub fn with_texture(mut self, texture: Texture) -> SpotLight {
        let n = 256;
        let mut sum = [0.0f64; 3];
        let dz = (1.0 - self.cos_cutoff as f64) / n as f64;
        let dphi = 2.0 * std::f64::consts::PI / n as f64;
        self.texture = Some(texture);
        for i in 0..n {
            let z = self.cos_cutoff as f64 + (i as f64 + 0.5) * dz;
            let r = (1.0 - z * z).max(0.0).sqrt();
            for j in 0..n {
                let phi = (j as f64 + 0.5) * dphi;
                let d = Vec3::new((r * phi.cos()) as f32, (r * phi.sin()) as f32, z as f32);
                let v = self.intensity_factor(d, Wavelengths::RGB);
                for (c, acc) in sum.iter_mut().enumerate() {
                    *acc += v[c] as f64 * dz * dphi;
                }
            }
        }
        self.texture_integral = Rgb::new(sum[0] as f32, sum[1] as f32, sum[2] as f32);
        self
    }

    /// Falloff times the texture (when spatially varying, as Mitsuba) at the wavelengths `wl`
    /// towards the local direction `d` (unit, in the light's frame). Cost: one texture lookup.
    #[inline]
    pub fn intensity_factor(&self, d: Vec3, wl: Wavelengths) -> Rgb {
        let f = self.falloff(d.z);
        if f <= 0.0 {
            return Rgb::BLACK;
        }
        match &self.texture {
            Some(t) if t.constant().is_none() => {
                let k = 0.5 / (d.z * self.cutoff_angle.tan());
                let uv = Vec2::new(0.5 + d.x * k, 0.5 + d.y * k);
                t.eval(TexPoint::at(uv, wl)) * f
            }
            _ => Rgb::splat(f),
        }
    }

    /// Relative intensity in the direction with cosine `cos_theta` to the axis.
    #[inline]
    pub fn falloff(&self, cos_theta: f32) -> f32 {
        if cos_theta >= self.cos_beam {
            1.0
        } else if cos_theta <= self.cos_cutoff {
            0.0
        } else {
            let angle = cos_theta.clamp(-1.0, 1.0).acos();
            ((self.cutoff_angle - angle) / (self.cutoff_angle - self.beam_width)).clamp(0.0, 1.0)
        }
    }

    /// Intensity at the wavelengths `wl` towards the local direction `d`. Cost: one texture
    /// lookup.
    #[inline]
    pub fn intensity(&self, d: Vec3, wl: Wavelengths) -> Rgb {
        let f = self.intensity_factor(d, wl);
        if f.is_black() { Rgb::BLACK } else { self.intensity.at(wl) * f }
    }

    pub(super) fn sample_li(&self, p: Vec3, wl: Wavelengths) -> Option<LightSample> {
        sample_positional(self.position, &self.frame, p, |local| self.intensity(local, wl))
    }

    pub(super) fn sample_le(&self, u: Vec2, wl: Wavelengths) -> Option<EmissionSample> {
        let local = warp::square_to_uniform_cone(u, self.cos_cutoff);
        let pdf = warp::uniform_cone_pdf(local, self.cos_cutoff);
        if !(pdf > 0.0) {
            return None;
        }
        let d = self.frame.to_world(local);
        let weight = self.intensity(local, wl) / pdf;
        Some(EmissionSample { ray: Ray::new(self.position, d), n: Vec3::ZERO, weight })
    }

    /// Density per unit solid angle of [`SpotLight::sample_le`] emitting along world `d`.
    pub(super) fn pdf_dir(&self, d: Vec3) -> f32 {
        warp::uniform_cone_pdf(self.frame.to_local(d), self.cos_cutoff)
    }

    pub(super) fn power(&self) -> Rgb {
        self.intensity.rgb * self.texture_integral
    }
}

/// A light at infinity shining along `direction` with `irradiance` on surfaces facing it
/// (Mitsuba's `directional`).
#[derive(Clone, Debug)]
pub struct DirectionalLight {
    /// Unit direction the light travels in.
    pub direction: Vec3,
    pub irradiance: LightColour,
    pub scene: SceneSphere,
}

impl DirectionalLight {
    pub(super) fn sample_li(&self, p: Vec3, wl: Wavelengths) -> Option<LightSample> {
        let wi = -self.direction;
        let far = 2.0 * self.scene.radius.max(1.0) + (p - self.scene.center).length();
        Some(LightSample {
            wi,
            p: p + wi * far,
            dist: f32::INFINITY,
            radiance: self.irradiance.at(wl),
            pdf: 1.0,
            delta: true,
            n: Vec3::ZERO,
        })
    }

    pub(super) fn sample_le(&self, u: Vec2, wl: Wavelengths) -> Option<EmissionSample> {
        // a disk covering the scene, perpendicular to the light, behind the scene
        let r = self.scene.disk_radius();
        let f = Frame::from_z(self.direction);
        let d = warp::square_to_disk_concentric(u) * r;
        let o = self.scene.center - self.direction * r + f.x * d.x + f.y * d.y;
        Some(EmissionSample {
            ray: Ray::new(o, self.direction),
            n: self.direction,
            weight: self.irradiance.at(wl) * self.scene.disk_area(),
        })
    }

    pub(super) fn power(&self) -> Rgb {
        self.irradiance.rgb * self.scene.disk_area()
    }
}
