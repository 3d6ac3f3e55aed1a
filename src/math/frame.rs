use super::Vec3;

/// An orthonormal frame `(x, y, z)`; `z` is usually the shading normal. Converting a direction
/// costs three dot products.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    pub x: Vec3,
    pub y: Vec3,
    pub z: Vec3,
}

impl Frame {
    /// A frame around the unit vector `n`, built without branches on the sign of `n.z`
    /// (Duff et al., "Building an Orthonormal Basis, Revisited", JCGT 2017).
    #[inline]
    pub fn from_z(n: Vec3) -> Frame {
        let sign = 1.0f32.copysign(n.z);
        let a = -1.0 / (sign + n.z);
        let b = n.x * n.y * a;
        let x = Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
        let y = Vec3::new(b, sign + n.y * n.y * a, -n.y);
        Frame { x, y, z: n }
    }

    /// A frame with normal `n` whose `x` axis follows the tangent `t` as closely as possible
    /// (Gram-Schmidt); falls back to [`Frame::from_z`] for a degenerate tangent.
    #[inline]
    pub fn from_normal_tangent(n: Vec3, t: Vec3) -> Frame {
        let x = t - n * n.dot(t);
        let len2 = x.length_squared();
        if !(len2 > 1e-12) || !len2.is_finite() {
            return Frame::from_z(n);
        }
        let x = x / len2.sqrt();
        Frame { x, y: n.cross(x), z: n }
    }

    /// World direction to local coordinates.
    #[inline]
    pub fn to_local(&self, v: Vec3) -> Vec3 {
        Vec3::new(v.dot(self.x), v.dot(self.y), v.dot(self.z))
    }

    /// Local direction to world coordinates.
    #[inline]
    pub fn to_world(&self, v: Vec3) -> Vec3 {
        self.x * v.x + self.y * v.y + self.z * v.z
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_are_orthonormal() {
        for n in [
            Vec3::Z,
            -Vec3::Z,
            Vec3::X,
            Vec3::new(0.3, -0.4, 0.866).normalize(),
            Vec3::new(0.0, 0.0, -0.99999).normalize(),
        ] {
            let f = Frame::from_z(n);
            assert!((f.x.length() - 1.0).abs() < 1e-5);
            assert!((f.y.length() - 1.0).abs() < 1e-5);
            assert!(f.x.dot(f.y).abs() < 1e-5 && f.x.dot(f.z).abs() < 1e-5 && f.y.dot(f.z).abs() < 1e-5);
            assert!((f.x.cross(f.y) - f.z).length() < 1e-4);
            let v = Vec3::new(0.2, 0.5, -0.3);
            assert!((f.to_world(f.to_local(v)) - v).length() < 1e-5);
        }
    }
}
