//! The perspective camera with Mitsuba's conventions (`perspective` and `thinlens`): camera
//! rays for a film position, and the camera's importance for light paths that end on its lens.
//!
//! In camera space the camera looks along +z with +y up; image x grows towards camera −x (so
//! that `lookat` cameras are not mirrored). Film positions are in pixels with (0, 0) the
//! top-left corner.
//!
//! **Importance.** A pixel's value is the mean radiance over camera rays whose film position is
//! uniform in the pixel and whose lens point is uniform on the lens. Written as an integral over
//! lens points `x` and scene points `y`, that is `∫∫ We(x, ω) L(y → x) G(x, y) dA(x) dA(y)` with
//! `We = 1 / (A · A_lens · cos⁴θ)` per unit of film (pbrt's normalisation: `∫ We cosθ dω = 1`
//! over the frustum for a pinhole), `A = 4·tan(fov_x/2)·tan(fov_y/2)` the image area on the
//! plane at distance 1, `θ` the angle to the optical axis and `A_lens = π r²` (1 for a
//! pinhole). A light path splats its connection `C` to the film position it projects to, and
//! the pixel is `W·H/N · Σ C` over `N` light paths ([`Camera::sample_lens_connection`]). The
//! transform to world space is assumed to be a similarity (rotation, translation, uniform
//! scale, mirroring), which keeps angles.

use std::borrow::Cow;
use std::sync::Arc;

use super::shutter::Shutter;
use crate::math::{Motion, Ray, Transform, Vec2, Vec3, warp};

/// Which image axis the field of view is measured along (Mitsuba's `fov_axis`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FovAxis {
    X,
    Y,
    Diagonal,
    Smaller,
    Larger,
}

/// A pinhole or thin-lens perspective camera, or an orthographic one.
///
/// **Orthographic** (Mitsuba 3's `orthographic`): rays are parallel to camera +z and start on the
/// plane z = 0 at camera-space x in [−1, 1] and y in [−h/w, h/w], so `to_world`'s scale sets
/// the view's extent. Its importance is `1 / A` with `A` the view rectangle's world-space area
/// (a light-path vertex connects to the film along −z only); directions from infinitely far
/// away land on no pixel.
///
/// **Crop window** (films' `crop_offset_x/y`, `crop_width/height`): `width × height` is the
/// crop window (the image produced), inside a full frame of `full_size` whose projection the
/// camera keeps; film positions are relative to the window's top-left corner.
///
/// **Motion** (Mitsuba's `<animation name="to_world">`): a moving camera's rays and lens
/// connections use its placement at their time ([`Camera::at_time`]); `to_world` is then the
/// first key.
#[derive(Clone, Debug)]
pub struct Camera {
    pub to_world: Transform,
    /// Keyframed motion of `to_world`, if the camera moves.
    pub motion: Option<Arc<Motion>>,
    /// When the camera sees (see [`Shutter`]).
    pub shutter: Shutter,
    /// Size of the image produced: the crop window.
    pub width: u32,
    pub height: u32,
    /// The full frame the projection is defined over, and the crop window's offset in it.
    pub full_size: (u32, u32),
    pub crop_offset: (u32, u32),
    /// Perspective: tan of half the horizontal and vertical fields of view. Orthographic: half
    /// the view's camera-space width and height (1 and h/w).
    pub tan_half: Vec2,
    /// Parallel projection (Mitsuba's `orthographic`).
    pub orthographic: bool,
    pub near_clip: f32,
    pub far_clip: f32,
    /// Lens radius (0 for a pinhole) and the distance of the plane in focus.
    pub aperture_radius: f32,
    pub focus_distance: f32,
}

impl Camera {
    /// A pinhole camera with field of view `fov_deg` along `axis`.
    pub fn new(
        fov_deg: f32,
        axis: FovAxis,
        width: u32,
        height: u32,
        to_world: Transform,
        near_clip: f32,
        far_clip: f32,
    ) -> Camera {
        let (w, h) = (width as f32, height as f32);
        let t = (fov_deg.to_radians() * 0.5).tan();
        let axis = match axis {
            FovAxis::Smaller => {
                if w <= h {
                    FovAxis::X
                } else {
                    FovAxis::Y
                }
            }
            FovAxis::Larger => {
                if w >= h {
                    FovAxis::X
                } else {
                    FovAxis::Y
                }
            }
            a => a,
        };
        let tan_half = match axis {
            FovAxis::X => Vec2::new(t, t * h / w),
            FovAxis::Y => Vec2::new(t * w / h, t),
            _ => {
                let d = (w * w + h * h).sqrt();
                Vec2::new(t * w / d, t * h / d)
            }
        };
        Camera {
            to_world,
            motion: None,
            shutter: Shutter::default(),
            width,
            height,
            full_size: (width, height),
            crop_offset: (0, 0),
            tan_half,
            orthographic: false,
            near_clip,
            far_clip,
            aperture_radius: 0.0,
            focus_distance: 1.0,
        }
    }

    /// Mitsuba 3's orthographic camera: a view 2 wide (camera space) before `to_world`.
    pub fn orthographic(width: u32, height: u32, to_world: Transform, near_clip: f32, far_clip: f32) -> Camera {
        let mut c = Camera::new(90.0, FovAxis::X, width, height, to_world, near_clip, far_clip);
        c.orthographic = true;
        c.tan_half = Vec2::new(1.0, height as f32 / width as f32);
        c
    }

    /// Restricts the image to the crop window of `size` at `offset` within the current frame
    /// (which must contain it), keeping the projection.
    pub fn crop(&mut self, offset: (u32, u32), size: (u32, u32)) {
        debug_assert!(offset.0 + size.0 <= self.full_size.0 && offset.1 + size.1 <= self.full_size.1);
        self.crop_offset = offset;
        self.width = size.0;
        self.height = size.1;
    }

    /// The camera as placed at scene time `time`: itself when it does not move. Cost: a clone
    /// and [`Motion::at`] for a moving camera.
    #[inline]
    pub fn at_time(&self, time: f32) -> Cow<'_, Camera> {
        match &self.motion {
            None => Cow::Borrowed(self),
            Some(m) => Cow::Owned(Camera { to_world: m.at(time), motion: None, ..self.clone() }),
        }
    }

    /// Film position in the crop window → position in the full frame (pixels).
    #[inline]
    fn full_frame(&self, film: Vec2) -> Vec2 {
        film + Vec2::new(self.crop_offset.0 as f32, self.crop_offset.1 as f32)
    }

    /// A time in the exposure window of film position `film` from the uniform `u` (see
    /// [`Shutter::sample_time`]).
    #[inline]
    pub fn sample_time(&self, film: Vec2, u: f32) -> f32 {
        self.shutter.sample_time(self.full_frame(film), self.full_size, u)
    }

    /// The factor for a light path of time `time` (uniform over the shutter interval) that
    /// lands on film position `film` (see [`Shutter::exposure_weight`]).
    #[inline]
    pub fn exposure_weight(&self, film: Vec2, time: f32) -> f32 {
        self.shutter.exposure_weight(self.full_frame(film), self.full_size, time)
    }

    /// The camera ray through film position `film` at scene time `time`, from the camera as
    /// placed then ([`Camera::generate_ray`] otherwise).
    #[inline]
    pub fn generate_ray_at(&self, film: Vec2, u_lens: Vec2, time: f32) -> Ray {
        self.at_time(time).generate_ray(film, u_lens).at_time(time)
    }

    /// The crop window's share of the full frame's area.
    #[inline]
    fn crop_fraction(&self) -> f32 {
        (self.width as f32 * self.height as f32) / (self.full_size.0 as f32 * self.full_size.1 as f32)
    }

    /// Film position (in the crop window) → `(sx, sy)` in [−1, 1] over the full frame.
    #[inline]
    fn screen(&self, film: Vec2) -> (f32, f32) {
        let fx = film.x + self.crop_offset.0 as f32;
        let fy = film.y + self.crop_offset.1 as f32;
        (1.0 - 2.0 * fx / self.full_size.0 as f32, 1.0 - 2.0 * fy / self.full_size.1 as f32)
    }

    /// The camera ray through film position `film` (in pixels); `u_lens` picks a point on the
    /// lens for a thin-lens camera. Cost: two matrix-vector products.
    #[inline]
    pub fn generate_ray(&self, film: Vec2, u_lens: Vec2) -> Ray {
        let (sx, sy) = self.screen(film);
        if self.orthographic {
            let o = self.to_world.point(Vec3::new(sx * self.tan_half.x, sy * self.tan_half.y, 0.0));
            let d = self.to_world.vector(Vec3::Z);
            let scale = d.length();
            return Ray::bounded(o, d / scale, self.near_clip * scale, self.far_clip * scale);
        }
        let d_cam = Vec3::new(sx * self.tan_half.x, sy * self.tan_half.y, 1.0);
        let (o_cam, d_cam) = if self.aperture_radius > 0.0 {
            let lens = warp::square_to_disk_concentric(u_lens) * self.aperture_radius;
            let focus = d_cam * self.focus_distance;
            let o = Vec3::new(lens.x, lens.y, 0.0);
            (o, focus - o)
        } else {
            (Vec3::ZERO, d_cam)
        };
        let d_unit = d_cam.normalize();
        let o = self.to_world.point(o_cam);
        let d = self.to_world.vector(d_unit);
        let scale = d.length();
        let d = d / scale;
        // Mitsuba clips against planes perpendicular to the view axis
        let inv_z = 1.0 / d_unit.z;
        Ray::bounded(o, d, self.near_clip * inv_z * scale, self.far_clip * inv_z * scale)
    }

    /// Camera position in world space.
    pub fn position(&self) -> Vec3 {
        self.to_world.point(Vec3::ZERO)
    }

    /// Viewing direction in world space.
    pub fn forward(&self) -> Vec3 {
        self.to_world.vector(Vec3::Z).normalize()
    }

    /// Area of the image (the crop window) on the plane at distance 1 in front of the pinhole:
    /// `A` of the importance `We = 1 / (A · A_lens · cos⁴θ)`. Orthographic: the window's
    /// world-space area.
    #[inline]
    pub fn image_plane_area(&self) -> f32 {
        let full = if self.orthographic {
            let x = self.to_world.vector(Vec3::X) * (2.0 * self.tan_half.x);
            let y = self.to_world.vector(Vec3::Y) * (2.0 * self.tan_half.y);
            x.cross(y).length()
        } else {
            4.0 * self.tan_half.x * self.tan_half.y
        };
        full * self.crop_fraction()
    }

    /// The film position (pixels) that a camera-space ray from lens point `o` (on z = 0) in
    /// direction `d` comes from, or `None` when it leaves the frustum. Inverts
    /// [`Camera::generate_ray`]: the film position is where the ray meets the plane in focus,
    /// projected through the lens centre.
    #[inline]
    fn film_position(&self, o: Vec3, d: Vec3) -> Option<Vec2> {
        if !(d.z > 0.0) {
            return None;
        }
        // on the plane z = focus_distance (pinhole: o = 0, any plane will do)
        let f = if self.aperture_radius > 0.0 { self.focus_distance } else { 1.0 };
        let q = o + d * (f / d.z);
        let (sx, sy) = (q.x / (f * self.tan_half.x), q.y / (f * self.tan_half.y));
        let film = Vec2::new(
            (1.0 - sx) * 0.5 * self.full_size.0 as f32 - self.crop_offset.0 as f32,
            (1.0 - sy) * 0.5 * self.full_size.1 as f32 - self.crop_offset.1 as f32,
        );
        let inside = film.x >= 0.0 && film.y >= 0.0 && film.x < self.width as f32 && film.y < self.height as f32;
        (inside && film.is_finite()).then_some(film)
    }

    /// Connects the world point `p` to the lens: samples a lens point with `u_lens` (ignored by
    /// a pinhole) and returns where on the film the connection lands, with the factor
    /// `We · cosθ / (d² · pdf_lens) = 1 / (A · cos³θ · d²)` that turns a light-path throughput
    /// at `p` (times the BSDF towards the lens) into its splat. `None` when `p` is outside the
    /// frustum or the clip range. Cost: two matrix-vector products.
    pub fn sample_lens_connection(&self, p: Vec3, u_lens: Vec2) -> Option<LensConnection> {
        let inv = self.to_world.inverse();
        let q = inv.point(p);
        if self.orthographic {
            // the only ray through p runs along the view axis, from the point of z = 0 below it
            if !(q.z >= self.near_clip && q.z <= self.far_clip) {
                return None;
            }
            let o = Vec3::new(q.x, q.y, 0.0);
            let film = self.film_position(o, Vec3::Z)?;
            let lens = self.to_world.point(o);
            let to_lens = lens - p;
            let dist = to_lens.length();
            if !(dist > 0.0) || !dist.is_finite() {
                return None;
            }
            let weight = 1.0 / self.image_plane_area();
            return weight.is_finite().then_some(LensConnection { lens, wi: to_lens / dist, dist, film, weight });
        }
        let o = if self.aperture_radius > 0.0 {
            let l = warp::square_to_disk_concentric(u_lens) * self.aperture_radius;
            Vec3::new(l.x, l.y, 0.0)
        } else {
            Vec3::ZERO
        };
        if !(q.z >= self.near_clip && q.z <= self.far_clip) {
            return None;
        }
        let v = q - o;
        let len_cam = v.length();
        let d = v / len_cam;
        let film = self.film_position(o, d)?;
        let lens = self.to_world.point(o);
        let to_lens = lens - p;
        let dist = to_lens.length();
        if !(dist > 0.0) || !dist.is_finite() {
            return None;
        }
        let cos = d.z;
        let weight = 1.0 / (self.image_plane_area() * cos * cos * cos * dist * dist);
        weight.is_finite().then_some(LensConnection { lens, wi: to_lens / dist, dist, film, weight })
    }

    /// Density per unit area at a surface point with which one camera sample of one pixel
    /// reaches it along the world direction `d` (from the lens, unit) at distance `dist`, the
    /// surface's normal making cosine `cos_surface` with `d`: `W·H / (A·cos³θ) · |cos| / d²`
    /// for perspective cameras (the lens point's own density cancels against the lens's in
    /// the importance), `W·H / A · |cos|` for orthographic ones. Bidirectional MIS compares it
    /// with light tracing's density; [`Camera::connection_density`] is the same for a lens
    /// connection. Cost: one matrix-vector product.
    pub fn hit_density(&self, d: Vec3, dist: f32, cos_surface: f32) -> f32 {
        let pixels = self.width as f32 * self.height as f32;
        let area = self.image_plane_area();
        if self.orthographic {
            return pixels / area * cos_surface.abs();
        }
        let cos = self.to_world.inverse().vector(d).normalize_or_zero().z;
        if !(cos > 0.0) {
            return 0.0;
        }
        pixels / (area * cos * cos * cos) * cos_surface.abs() / (dist * dist)
    }

    /// [`Camera::hit_density`] of the vertex a lens connection `c` starts from, its surface's
    /// normal making cosine `cos_surface` with the connection: `c.weight · W·H · |cos|`.
    /// Cost: O(1).
    #[inline]
    pub fn connection_density(&self, c: &LensConnection, cos_surface: f32) -> f32 {
        c.weight * (self.width as f32 * self.height as f32) * cos_surface.abs()
    }

    /// The film position seen along the world direction `d` from the lens point picked by
    /// `u_lens`, for light arriving from infinitely far away (an environment seen directly),
    /// with the ray's origin and the factor `We · cosθ / pdf_lens = 1 / (A · cos³θ)` per unit
    /// solid angle. `None` outside the frustum.
    pub fn sample_lens_direction(&self, d: Vec3, u_lens: Vec2) -> Option<(Vec3, Vec2, f32)> {
        if self.orthographic {
            // one direction of zero measure reaches the film
            return None;
        }
        let inv = self.to_world.inverse();
        let dc = inv.vector(d).normalize_or_zero();
        let o = if self.aperture_radius > 0.0 {
            let l = warp::square_to_disk_concentric(u_lens) * self.aperture_radius;
            Vec3::new(l.x, l.y, 0.0)
        } else {
            Vec3::ZERO
        };
        let film = self.film_position(o, dc)?;
        let cos = dc.z;
        let weight = 1.0 / (self.image_plane_area() * cos * cos * cos);
        weight.is_finite().then_some((self.to_world.point(o), film, weight))
    }
}

/// A light-path vertex connected to the lens ([`Camera::sample_lens_connection`]).
#[derive(Clone, Copy, Debug)]
pub struct LensConnection {
    /// The lens point, in world space.
    pub lens: Vec3,
    /// Unit direction from the vertex towards the lens point.
    pub wi: Vec3,
    /// Distance from the vertex to the lens point.
    pub dist: f32,
    /// Film position (pixels) the connection lands on.
    pub film: Vec2,
    /// `We · cosθ / (d² · pdf_lens)`: multiply by the throughput and the BSDF towards the lens.
    pub weight: f32,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Mat4;

    /// The density with which a camera sample reaches a point, seen from the camera path
    /// ([`Camera::hit_density`]) and from a lens connection ([`Camera::connection_density`]),
    /// is the same, and integrates to one sample per pixel over the image: a plane facing a
    /// pinhole, thin-lens and orthographic camera is covered with `W·H` samples in all.
    #[test]
    fn hit_and_connection_densities_agree_and_count_one_sample_per_pixel() {
        let to_world =
            Transform::new(Mat4::from_rotation_y(0.3) * Mat4::from_translation(Vec3::new(0.1, 0.2, 0.0))).unwrap();
        let mut thin = Camera::new(50.0, FovAxis::X, 40, 30, to_world, 0.01, 1e4);
        thin.aperture_radius = 0.1;
        thin.focus_distance = 3.0;
        let cameras = [
            Camera::new(50.0, FovAxis::X, 40, 30, to_world, 0.01, 1e4),
            thin,
            Camera::orthographic(40, 30, to_world, 0.01, 1e4),
        ];
        for cam in &cameras {
            // the plane z = 4 in camera space, facing the camera
            let inv = cam.to_world.inverse();
            let n = cam.to_world.vector(-Vec3::Z).normalize();
            for j in 0..30 {
                for i in 0..40 {
                    let film = Vec2::new(i as f32 + 0.37, j as f32 + 0.61);
                    let ray = cam.generate_ray(film, Vec2::new(0.5, 0.5));
                    let t = (4.0 - inv.point(ray.o).z) / inv.vector(ray.d).z;
                    let p = ray.o + ray.d * t;
                    let d = cam.hit_density(ray.d, t, ray.d.dot(n));
                    let c = cam.sample_lens_connection(p, Vec2::new(0.5, 0.5)).unwrap();
                    let dc = cam.connection_density(&c, c.wi.dot(n));
                    assert!((d - dc).abs() <= 2e-3 * d, "{d} vs {dc}");
                }
            }
            // ∫ density dA over the plane counts every pixel's one sample: W·H
            let (m, half) = (600, 4.0f32);
            let cell = (2.0 * half / m as f32).powi(2);
            let mut sum = 0.0f64;
            for j in 0..m {
                for i in 0..m {
                    let q = Vec3::new(
                        -half + (i as f32 + 0.5) * 2.0 * half / m as f32,
                        -half + (j as f32 + 0.5) * 2.0 * half / m as f32,
                        4.0,
                    );
                    let p = cam.to_world.point(q);
                    if let Some(c) = cam.sample_lens_connection(p, Vec2::new(0.5, 0.5)) {
                        sum += (cam.connection_density(&c, c.wi.dot(n)) * cell) as f64;
                    }
                }
            }
            assert!((sum / 1200.0 - 1.0).abs() < 0.01, "{sum}");
        }
    }

    #[test]
    fn fov_axes_follow_mitsuba() {
        let c = Camera::new(90.0, FovAxis::X, 200, 100, Transform::IDENTITY, 0.01, 1e4);
        assert!((c.tan_half.x - 1.0).abs() < 1e-6 && (c.tan_half.y - 0.5).abs() < 1e-6);
        let c = Camera::new(90.0, FovAxis::Smaller, 200, 100, Transform::IDENTITY, 0.01, 1e4);
        assert!((c.tan_half.y - 1.0).abs() < 1e-6 && (c.tan_half.x - 2.0).abs() < 1e-6);
        let c = Camera::new(90.0, FovAxis::Larger, 200, 100, Transform::IDENTITY, 0.01, 1e4);
        assert!((c.tan_half.x - 1.0).abs() < 1e-6);
        let c = Camera::new(90.0, FovAxis::Diagonal, 300, 400, Transform::IDENTITY, 0.01, 1e4);
        assert!(((c.tan_half.x.powi(2) + c.tan_half.y.powi(2)).sqrt() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn image_left_is_camera_left() {
        // Mitsuba's lookat puts camera +x to the left of the view; the image's left edge must
        // see world points on that side.
        let c = Camera::new(60.0, FovAxis::X, 100, 100, Transform::IDENTITY, 0.01, 1e4);
        let r = c.generate_ray(Vec2::new(0.0, 50.0), Vec2::ZERO);
        assert!(r.d.x > 0.0);
        let r = c.generate_ray(Vec2::new(50.0, 0.0), Vec2::ZERO);
        assert!(r.d.y > 0.0, "top of the image looks up");
        let r = c.generate_ray(Vec2::new(50.0, 50.0), Vec2::ZERO);
        assert!((r.d - Vec3::Z).length() < 1e-6);
        assert!((r.t_min - 0.01).abs() < 1e-7);
    }

    /// Camera rays and lens connections are inverses: a point on a camera ray connects back to
    /// the ray's lens point and film position.
    #[test]
    fn lens_connections_invert_camera_rays() {
        let rot = glam::Quat::from_rotation_y(0.7) * glam::Quat::from_rotation_x(-0.3);
        let t = Transform::new(Mat4::from_rotation_translation(rot, Vec3::new(1.0, 2.0, 3.0))).unwrap();
        for aperture in [0.0, 0.2] {
            let mut c = Camera::new(50.0, FovAxis::X, 64, 48, t, 0.01, 1e4);
            c.aperture_radius = aperture;
            c.focus_distance = 3.0;
            let mut rng = crate::sampler::Pcg32::new(3, 7);
            for _ in 0..200 {
                let film = Vec2::new(rng.next_f32() * 64.0, rng.next_f32() * 48.0);
                let u_lens = rng.next_vec2();
                let r = c.generate_ray(film, u_lens);
                let p = r.at(1.0 + 4.0 * rng.next_f32());
                let conn = c.sample_lens_connection(p, u_lens).unwrap();
                assert!((conn.film - film).length() < 2e-2, "{:?} vs {film:?}", conn.film);
                assert!((conn.lens - r.o).length() < 1e-4);
                assert!((conn.wi + r.d).length() < 1e-3);
                let (o, f2, _) = c.sample_lens_direction(r.d, u_lens).unwrap();
                assert!((f2 - film).length() < 2e-2 && (o - r.o).length() < 1e-4);
            }
        }
    }

    #[test]
    fn importance_integrates_to_one_over_the_frustum() {
        // ∫ We·cosθ dω over the frustum = ∫ 1/(A cos³θ) dω = 1
        let c = Camera::new(60.0, FovAxis::X, 30, 20, Transform::IDENTITY, 0.01, 1e4);
        let mut rng = crate::sampler::Pcg32::new(11, 1);
        let n = 400_000;
        let mut sum = 0.0f64;
        for _ in 0..n {
            let d = warp::square_to_uniform_sphere(rng.next_vec2());
            if let Some((_, _, w)) = c.sample_lens_direction(d, Vec2::ZERO) {
                sum += w as f64 * 4.0 * std::f64::consts::PI;
            }
        }
        let mean = sum / n as f64;
        assert!((mean - 1.0).abs() < 0.02, "{mean}");
    }

    /// Orthographic rays are parallel, start on the scaled view rectangle, and connect back.
    #[test]
    fn orthographic_rays_and_connections() {
        let m = Mat4::from_translation(Vec3::new(0.0, 0.0, -5.0)) * Mat4::from_scale(Vec3::new(1.5, 1.5, 1.0));
        let t = Transform::new(m).unwrap();
        let c = Camera::orthographic(200, 100, t, 1.0, 100.0);
        let r = c.generate_ray(Vec2::new(0.0, 0.0), Vec2::ZERO);
        // top-left corner: camera +x (left) and +y, scaled by 1.5; the view is 2 × 1 before that
        assert!((r.o - Vec3::new(1.5, 0.75, -5.0)).length() < 1e-5, "{:?}", r.o);
        assert!((r.d - Vec3::Z).length() < 1e-6 && (r.t_min - 1.0).abs() < 1e-6);
        assert!((c.image_plane_area() - 3.0 * 1.5).abs() < 1e-4);
        let mut rng = crate::sampler::Pcg32::new(5, 9);
        for _ in 0..100 {
            let film = Vec2::new(rng.next_f32() * 200.0, rng.next_f32() * 100.0);
            let r = c.generate_ray(film, Vec2::ZERO);
            let p = r.at(2.0 + 50.0 * rng.next_f32());
            let conn = c.sample_lens_connection(p, Vec2::ZERO).unwrap();
            assert!((conn.film - film).length() < 1e-2 && (conn.wi + Vec3::Z).length() < 1e-5);
            assert!((conn.weight - 1.0 / 4.5).abs() < 1e-5);
        }
        assert!(c.sample_lens_direction(-Vec3::Z, Vec2::ZERO).is_none());
        // behind the near plane: no connection
        assert!(c.sample_lens_connection(Vec3::new(0.0, 0.0, -4.5), Vec2::ZERO).is_none());
    }

    /// A crop window sees what the same pixels of the full frame see, and its importance is
    /// normalised over the window.
    #[test]
    fn crop_window_keeps_the_projection() {
        let full = Camera::new(50.0, FovAxis::X, 64, 48, Transform::IDENTITY, 0.01, 1e4);
        let mut crop = full.clone();
        crop.crop((10, 20), (16, 8));
        let a = full.generate_ray(Vec2::new(13.5, 25.25), Vec2::ZERO);
        let b = crop.generate_ray(Vec2::new(3.5, 5.25), Vec2::ZERO);
        assert!((a.d - b.d).length() < 1e-6);
        let conn = crop.sample_lens_connection(b.at(3.0), Vec2::ZERO).unwrap();
        assert!((conn.film - Vec2::new(3.5, 5.25)).length() < 1e-3);
        assert!(crop.sample_lens_connection(a.at(3.0) + Vec3::new(5.0, 0.0, 0.0), Vec2::ZERO).is_none());
        let ratio = crop.image_plane_area() / full.image_plane_area();
        assert!((ratio - (16.0 * 8.0) / (64.0 * 48.0)).abs() < 1e-6);
    }

    #[test]
    fn near_clip_is_planar_and_scales() {
        let t = Transform::new(Mat4::from_scale(Vec3::splat(2.0))).unwrap();
        let c = Camera::new(90.0, FovAxis::X, 100, 100, t, 1.0, 10.0);
        let r = c.generate_ray(Vec2::new(0.0, 50.0), Vec2::ZERO);
        // at the image edge the near plane is sqrt(2) away along the ray, doubled by the scale
        assert!((r.t_min - 2.0 * 2f32.sqrt()).abs() < 1e-4);
    }
}
