//! Fresnel equations for dielectric and conductor interfaces.

use crate::math::{Rgb, Vec3, safe_sqrt};

/// Unpolarised Fresnel reflectance of a dielectric interface with relative index `eta`
/// (interior over exterior) for a direction making cosine `cos_i` with the normal (negative:
/// arriving from inside). Returns `(R, cos_t, eta_it, eta_ti)`: reflectance, the signed cosine
/// of the refracted direction (opposite sign to `cos_i`), and the relative indices across the
/// interface in both directions. Total internal reflection gives `R = 1`, `cos_t = 0`.
#[inline]
pub fn fresnel_dielectric(cos_i: f32, eta: f32) -> (f32, f32, f32, f32) {
    let outside = cos_i >= 0.0;
    let (eta_it, eta_ti) = if outside { (eta, 1.0 / eta) } else { (1.0 / eta, eta) };
    let cos_t_sqr = 1.0 - eta_ti * eta_ti * (1.0 - cos_i * cos_i);
    if cos_t_sqr <= 0.0 {
        return (1.0, 0.0, eta_it, eta_ti);
    }
    let ci = cos_i.abs();
    let ct = cos_t_sqr.sqrt();
    if eta == 1.0 {
        return (0.0, -ct.copysign(cos_i), eta_it, eta_ti);
    }
    if ci == 0.0 {
        return (1.0, -ct.copysign(cos_i), eta_it, eta_ti);
    }
    let a_s = (eta_it * ct - ci) / (eta_it * ct + ci);
    let a_p = (eta_it * ci - ct) / (eta_it * ci + ct);
    let r = 0.5 * (a_s * a_s + a_p * a_p);
    (r.clamp(0.0, 1.0), -ct.copysign(cos_i), eta_it, eta_ti)
}

/// Reflectance of a conductor with complex index `eta + i·k` (per channel) at cosine `cos_i`
/// (exact unpolarised formula).
#[inline]
pub fn fresnel_conductor(cos_i: f32, eta: Rgb, k: Rgb) -> Rgb {
    let c = cos_i.abs().min(1.0);
    let f = |eta: f32, k: f32| -> f32 {
        let cos2 = c * c;
        let sin2 = 1.0 - cos2;
        let eta2 = eta * eta;
        let k2 = k * k;
        let t0 = eta2 - k2 - sin2;
        let a2b2 = safe_sqrt(t0 * t0 + 4.0 * eta2 * k2);
        let t1 = a2b2 + cos2;
        let a = safe_sqrt(0.5 * (a2b2 + t0));
        let t2 = 2.0 * c * a;
        let rs = (t1 - t2) / (t1 + t2);
        let t3 = cos2 * a2b2 + sin2 * sin2;
        let t4 = t2 * sin2;
        let rp = rs * (t3 - t4) / (t3 + t4);
        let r = 0.5 * (rp + rs);
        if r.is_finite() { r.clamp(0.0, 1.0) } else { 1.0 }
    };
    Rgb::new(f(eta.r, k.r), f(eta.g, k.g), f(eta.b, k.b))
}

/// Hemispherical average of the dielectric Fresnel reflectance, `2∫F(μ)μ dμ`, for relative
/// index `eta` (d'Eon and Irving's polynomial fits, as Mitsuba uses for `plastic`).
pub fn fresnel_diffuse_reflectance(eta: f32) -> f32 {
    if eta < 1.0 {
        // fit valid for eta in [0, 1]
        -1.4399 * eta * eta + 0.7099 * eta + 0.6681 + 0.0636 / eta
    } else {
        let inv = 1.0 / eta;
        let inv2 = inv * inv;
        let inv3 = inv2 * inv;
        let inv4 = inv2 * inv2;
        let inv5 = inv4 * inv;
        0.919317 - 3.4793 * inv + 6.75335 * inv2 - 7.80989 * inv3 + 4.98554 * inv4 - 1.36881 * inv5
    }
}

/// Mirror reflection about +z in the local frame.
#[inline]
pub fn reflect_local(w: Vec3) -> Vec3 {
    Vec3::new(-w.x, -w.y, w.z)
}

/// Reflection of `w` about the microfacet normal `m`.
#[inline]
pub fn reflect_about(w: Vec3, m: Vec3) -> Vec3 {
    2.0 * w.dot(m) * m - w
}

/// Refraction of `wi` through the interface with normal +z, given the cosine and index ratio
/// from [`fresnel_dielectric`].
#[inline]
pub fn refract_local(wi: Vec3, cos_t: f32, eta_ti: f32) -> Vec3 {
    Vec3::new(-eta_ti * wi.x, -eta_ti * wi.y, cos_t)
}

/// Refraction of `wi` through a microfacet with normal `m`.
#[inline]
pub fn refract_about(wi: Vec3, m: Vec3, cos_t: f32, eta_ti: f32) -> Vec3 {
    m * (wi.dot(m) * eta_ti + cos_t) - wi * eta_ti
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dielectric_limits() {
        // normal incidence: ((n-1)/(n+1))²
        let (r, ct, _, _) = fresnel_dielectric(1.0, 1.5);
        assert!((r - 0.04).abs() < 1e-6);
        assert!((ct + 1.0).abs() < 1e-6);
        // from inside beyond the critical angle: total internal reflection
        let (r, ..) = fresnel_dielectric(-0.3, 1.5);
        assert_eq!(r, 1.0);
        // reciprocity of the reflectance across the interface at matched angles
        let ci = 0.6f32;
        let (r1, ct, ..) = fresnel_dielectric(ci, 1.33);
        let (r2, ..) = fresnel_dielectric(ct, 1.33);
        assert!((r1 - r2).abs() < 1e-5);
    }

    #[test]
    fn conductor_matches_dielectric_without_absorption() {
        for c in [1.0f32, 0.7, 0.2] {
            let rc = fresnel_conductor(c, Rgb::splat(1.5), Rgb::BLACK).r;
            let (rd, ..) = fresnel_dielectric(c, 1.5);
            assert!((rc - rd).abs() < 1e-4, "{c}: {rc} vs {rd}");
        }
        // eta = 0, k = 1 is a perfect mirror
        assert!((fresnel_conductor(0.3, Rgb::BLACK, Rgb::WHITE).g - 1.0).abs() < 1e-5);
    }

    #[test]
    fn diffuse_reflectance_fit_matches_integral() {
        for eta in [1.2f32, 1.5, 1.0 / 1.5] {
            let n = 20000;
            let mut sum = 0.0f64;
            for i in 0..n {
                let mu = (i as f64 + 0.5) / n as f64;
                sum += fresnel_dielectric(mu as f32, eta).0 as f64 * mu * 2.0 / n as f64;
            }
            assert!((sum as f32 - fresnel_diffuse_reflectance(eta)).abs() < 0.01, "eta {eta}: {sum}");
        }
    }
}
