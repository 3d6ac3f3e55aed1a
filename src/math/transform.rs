use super::{Mat3, Mat4, Vec3};

/// An affine (or projective) transform with its inverse kept alongside, so that normals and
/// inverse mappings cost one matrix product.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    pub m: Mat4,
    pub inv: Mat4,
}

impl Default for Transform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Transform {
    pub const IDENTITY: Transform = Transform { m: Mat4::IDENTITY, inv: Mat4::IDENTITY };

    /// Wraps a matrix; `None` when it is singular or not finite.
    pub fn new(m: Mat4) -> Option<Transform> {
        let det = m.determinant();
        if !det.is_finite() || det.abs() < 1e-30 || !m.is_finite() {
            return None;
        }
        let inv = m.inverse();
        inv.is_finite().then_some(Transform { m, inv })
    }

    /// `self ∘ other`: applies `other` first.
    pub fn then_after(&self, other: &Transform) -> Transform {
        Transform { m: self.m * other.m, inv: other.inv * self.inv }
    }

    /// Transforms a point.
    #[inline]
    pub fn point(&self, p: Vec3) -> Vec3 {
        self.m.project_point3(p)
    }

    /// Transforms a direction (ignores translation).
    #[inline]
    pub fn vector(&self, v: Vec3) -> Vec3 {
        self.m.transform_vector3(v)
    }

    /// Transforms a surface normal by the inverse transpose; the result is not normalised.
    #[inline]
    pub fn normal(&self, n: Vec3) -> Vec3 {
        Mat3::from_mat4(self.inv).transpose() * n
    }

    /// The inverse transform.
    pub fn inverse(&self) -> Transform {
        Transform { m: self.inv, inv: self.m }
    }

    /// Determinant of the linear part: negative for a mirroring transform.
    pub fn det3(&self) -> f32 {
        Mat3::from_mat4(self.m).determinant()
    }

    /// Translation part.
    pub fn translation(&self) -> Vec3 {
        self.m.w_axis.truncate()
    }
}
