//! The perspective camera with Mitsuba's conventions (`perspective` and `thinlens`).
//!
//! In camera space the camera looks along +z with +y up; image x grows towards camera −x (so
//! that `lookat` cameras are not mirrored). Film positions are in pixels with (0, 0) the
//! top-left corner.

use crate::math::{Ray, Transform, Vec2, Vec3, warp};

/// Which image axis the field of view is measured along (Mitsuba's `fov_axis`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FovAxis {
    X,
    Y,
    Diagonal,
    Smaller,
    Larger,
}

/// A pinhole or thin-lens perspective camera.
#[derive(Clone, Debug)]
pub struct Camera {
    pub to_world: Transform,
    pub width: u32,
    pub height: u32,
    /// tan of half the horizontal and vertical fields of view.
    pub tan_half: Vec2,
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
        Camera { to_world, width, height, tan_half, near_clip, far_clip, aperture_radius: 0.0, focus_distance: 1.0 }
    }

    /// The camera ray through film position `film` (in pixels); `u_lens` picks a point on the
    /// lens for a thin-lens camera. Cost: two matrix-vector products.
    #[inline]
    pub fn generate_ray(&self, film: Vec2, u_lens: Vec2) -> Ray {
        let sx = 1.0 - 2.0 * film.x / self.width as f32;
        let sy = 1.0 - 2.0 * film.y / self.height as f32;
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Mat4;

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

    #[test]
    fn near_clip_is_planar_and_scales() {
        let t = Transform::new(Mat4::from_scale(Vec3::splat(2.0))).unwrap();
        let c = Camera::new(90.0, FovAxis::X, 100, 100, t, 1.0, 10.0);
        let r = c.generate_ray(Vec2::new(0.0, 50.0), Vec2::ZERO);
        // at the image edge the near plane is sqrt(2) away along the ray, doubled by the scale
        assert!((r.t_min - 2.0 * 2f32.sqrt()).abs() < 1e-4);
    }
}
