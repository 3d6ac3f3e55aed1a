//! Sampling warps: map uniform points of `[0,1)²` to distributions on disks, spheres, cones
//! and triangles, each with its density. All are O(1) and branch-light; each is checked by a
//! chi-square test below.

use super::{INV_2PI, INV_4PI, INV_PI, PI, Vec2, Vec3, safe_sqrt};

/// Uniform point on the unit disk by Shirley and Chiu's concentric map (keeps strata compact).
#[inline]
pub fn square_to_disk_concentric(u: Vec2) -> Vec2 {
    let a = 2.0 * u - Vec2::ONE;
    if a.x == 0.0 && a.y == 0.0 {
        return Vec2::ZERO;
    }
    let (r, theta) = if a.x.abs() > a.y.abs() {
        (a.x, (PI / 4.0) * (a.y / a.x))
    } else {
        (a.y, PI / 2.0 - (PI / 4.0) * (a.x / a.y))
    };
    let (s, c) = theta.sin_cos();
    Vec2::new(r * c, r * s)
}

/// Density of [`square_to_disk_concentric`] per unit area.
#[inline]
pub fn disk_pdf(p: Vec2) -> f32 {
    if p.length_squared() <= 1.0 { INV_PI } else { 0.0 }
}

/// Cosine-weighted direction on the hemisphere around +z (Malley's method).
#[inline]
pub fn square_to_cosine_hemisphere(u: Vec2) -> Vec3 {
    let d = square_to_disk_concentric(u);
    let z = safe_sqrt(1.0 - d.length_squared());
    Vec3::new(d.x, d.y, z)
}

/// Density of [`square_to_cosine_hemisphere`] per unit solid angle.
#[inline]
pub fn cosine_hemisphere_pdf(v: Vec3) -> f32 {
    if v.z > 0.0 { v.z * INV_PI } else { 0.0 }
}

/// Uniform direction on the unit sphere.
#[inline]
pub fn square_to_uniform_sphere(u: Vec2) -> Vec3 {
    let z = 1.0 - 2.0 * u.y;
    let r = safe_sqrt(1.0 - z * z);
    let (s, c) = (2.0 * PI * u.x).sin_cos();
    Vec3::new(r * c, r * s, z)
}

/// Density of [`square_to_uniform_sphere`] per unit solid angle.
#[inline]
pub fn uniform_sphere_pdf() -> f32 {
    INV_4PI
}

/// Uniform direction on the hemisphere around +z.
#[inline]
pub fn square_to_uniform_hemisphere(u: Vec2) -> Vec3 {
    let z = u.y;
    let r = safe_sqrt(1.0 - z * z);
    let (s, c) = (2.0 * PI * u.x).sin_cos();
    Vec3::new(r * c, r * s, z)
}

/// Density of [`square_to_uniform_hemisphere`] per unit solid angle.
#[inline]
pub fn uniform_hemisphere_pdf(v: Vec3) -> f32 {
    if v.z >= 0.0 { INV_2PI } else { 0.0 }
}

/// Uniform direction inside the cone around +z whose half-angle has cosine `cos_max`.
#[inline]
pub fn square_to_uniform_cone(u: Vec2, cos_max: f32) -> Vec3 {
    let cos_t = (1.0 - u.y) + u.y * cos_max;
    let sin_t = safe_sqrt(1.0 - cos_t * cos_t);
    let (s, c) = (2.0 * PI * u.x).sin_cos();
    Vec3::new(sin_t * c, sin_t * s, cos_t)
}

/// Density of [`square_to_uniform_cone`] per unit solid angle.
#[inline]
pub fn uniform_cone_pdf(v: Vec3, cos_max: f32) -> f32 {
    if v.z >= cos_max && cos_max < 1.0 { 1.0 / (2.0 * PI * (1.0 - cos_max)) } else { 0.0 }
}

/// Uniform barycentric coordinates `(b1, b2)` on a triangle (Heitz's low-distortion map keeps
/// strata compact). The point is `(1-b1-b2)·p0 + b1·p1 + b2·p2`.
#[inline]
pub fn square_to_uniform_triangle(u: Vec2) -> Vec2 {
    if u.y > u.x {
        let b0 = u.x / 2.0;
        let b1 = u.y - b0;
        Vec2::new(b0, b1)
    } else {
        let b1 = u.y / 2.0;
        let b0 = u.x - b1;
        Vec2::new(b0, b1)
    }
}

/// Standard normal pair by Box-Muller.
#[inline]
pub fn square_to_std_normal(u: Vec2) -> Vec2 {
    let r = safe_sqrt(-2.0 * (1.0 - u.x).max(1e-30).ln());
    let (s, c) = (2.0 * PI * u.y).sin_cos();
    Vec2::new(r * c, r * s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::chi2::{SphereChi2, chi2_test_2d};

    #[test]
    fn cosine_hemisphere_chi2() {
        let t = SphereChi2::new(|u| Some(square_to_cosine_hemisphere(u)), cosine_hemisphere_pdf);
        t.run().assert_ok();
    }

    #[test]
    fn uniform_sphere_chi2() {
        SphereChi2::new(|u| Some(square_to_uniform_sphere(u)), |_| uniform_sphere_pdf()).run().assert_ok();
    }

    #[test]
    fn uniform_hemisphere_chi2() {
        SphereChi2::new(|u| Some(square_to_uniform_hemisphere(u)), uniform_hemisphere_pdf).run().assert_ok();
    }

    #[test]
    fn uniform_cone_chi2() {
        // cone rims on bin boundaries (cos θ bins are 0.2 wide): a step inside a bin cannot be
        // integrated exactly; the sphere tests cover rims cutting through bins
        for cos_max in [0.8f32, 0.2, -0.6] {
            SphereChi2::new(move |u| Some(square_to_uniform_cone(u, cos_max)), move |v| uniform_cone_pdf(v, cos_max))
                .run()
                .assert_ok();
        }
    }

    #[test]
    fn disk_chi2() {
        // Bin the disk on its bounding square; expected mass per cell is its covered area / π.
        let res = 24;
        let r = chi2_test_2d(
            res,
            200_000,
            |u| {
                let p = square_to_disk_concentric(u);
                Some(((p + Vec2::ONE) * 0.5).to_array())
            },
            |x0, y0, x1, y1| {
                // numerical integration of the disk indicator over the cell
                let n = 16;
                let mut inside = 0;
                for i in 0..n {
                    for j in 0..n {
                        let x = (x0 + (x1 - x0) * (i as f64 + 0.5) / n as f64) * 2.0 - 1.0;
                        let y = (y0 + (y1 - y0) * (j as f64 + 0.5) / n as f64) * 2.0 - 1.0;
                        if x * x + y * y <= 1.0 {
                            inside += 1;
                        }
                    }
                }
                (inside as f64 / (n * n) as f64) * (x1 - x0) * (y1 - y0) * 4.0 / std::f64::consts::PI
            },
        );
        r.assert_ok();
    }

    #[test]
    fn triangle_chi2() {
        // Uniform over the triangle (0,0),(1,0),(0,1) in (b1,b2): density 2 on the half square.
        let r = chi2_test_2d(
            20,
            200_000,
            |u| Some(square_to_uniform_triangle(u).to_array()),
            |x0, y0, x1, y1| {
                let n = 16;
                let mut inside = 0;
                for i in 0..n {
                    for j in 0..n {
                        let x = x0 + (x1 - x0) * (i as f64 + 0.5) / n as f64;
                        let y = y0 + (y1 - y0) * (j as f64 + 0.5) / n as f64;
                        if x + y <= 1.0 {
                            inside += 1;
                        }
                    }
                }
                2.0 * (inside as f64 / (n * n) as f64) * (x1 - x0) * (y1 - y0)
            },
        );
        r.assert_ok();
    }

    #[test]
    fn std_normal_moments() {
        let mut rng = crate::sampler::Pcg32::new(7, 3);
        let n = 100_000;
        let (mut s1, mut s2) = (0.0f64, 0.0f64);
        for _ in 0..n {
            let v = square_to_std_normal(rng.next_vec2());
            s1 += v.x as f64;
            s2 += (v.x * v.x) as f64;
        }
        assert!((s1 / n as f64).abs() < 0.02);
        assert!((s2 / n as f64 - 1.0).abs() < 0.03);
    }
}
