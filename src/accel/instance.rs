//! Two-level acceleration for Mitsuba's `shapegroup` and `instance`: each group's shapes get one
//! BVH, built once; the top-level BVH holds one primitive per instance (beside the ordinary
//! shapes), so an instance costs the same memory whatever its group holds.
//!
//! A ray entering an instance is mapped into the group's space by the inverse transform without
//! renormalising its direction, so the ray parameter `t` of a hit there is the world ray's `t`
//! (an affine map keeps ratios along a line) and needs no rescaling.

use std::sync::Arc;

use crate::math::{Aabb, Mat4, Motion, Ray, Transform, Vec3};

/// One placement of a shape group. Memory: 144 bytes (the transform and its inverse, the
/// motion's pointer, the group index), independent of the group's size.
#[derive(Clone, Debug, PartialEq)]
pub struct Instance {
    /// Group space → world space (affine); the first key of a moving instance.
    pub to_world: Transform,
    /// Keyframed motion (Mitsuba's `<animation name="animation">`), which replaces `to_world`
    /// at each ray's time.
    pub motion: Option<Arc<Motion>>,
    /// Index into [`Instancing::groups`].
    pub group: u32,
}

/// Shape groups and their instances, as the loader describes them. A shape listed in a group is
/// not rendered on its own, only through the instances of its group.
#[derive(Clone, Debug, Default)]
pub struct Instancing {
    /// Per group, the indices of its shapes in the scene's shape list.
    pub groups: Vec<Vec<u32>>,
    /// The placements, in the order the scene declares them.
    pub instances: Vec<Instance>,
}

impl Instancing {
    /// Per shape of a list of `shape_count`, whether it belongs to some group. Cost: O(shapes).
    pub fn grouped(&self, shape_count: usize) -> Vec<bool> {
        let mut g = vec![false; shape_count];
        for &s in self.groups.iter().flatten() {
            if let Some(x) = g.get_mut(s as usize) {
                *x = true;
            }
        }
        g
    }
}

/// The instance field of a hit or surface interaction that is not inside an instance.
pub const NO_INSTANCE: u32 = u32::MAX;

impl Instance {
    /// Group space → world space at scene time `time`. Cost: nothing for a static instance,
    /// [`Motion::at`] for a moving one.
    #[inline]
    pub fn to_world_at(&self, time: f32) -> Transform {
        match &self.motion {
            None => self.to_world,
            Some(m) => m.at(time),
        }
    }

    /// The world ray in group space at the ray's time: origin and direction mapped by the
    /// inverse transform, the direction not renormalised so that `t` means the same on both
    /// sides. Cost: two matrix–vector products, plus [`Motion::at`] when the instance moves.
    #[inline]
    pub fn ray_to_local(&self, ray: &Ray) -> Ray {
        let t = self.to_world_at(ray.time);
        Ray { o: t.inv.transform_point3(ray.o), d: t.inv.transform_vector3(ray.d), ..*ray }
    }

    /// Bounds in world space of a group-space box, over the whole motion of a moving instance.
    /// Cost: eight point transforms, [`Motion::bounds`] when it moves.
    pub fn bounds(&self, local: &Aabb) -> Aabb {
        match &self.motion {
            None => transform_bounds(&self.to_world.m, local),
            Some(m) => m.bounds(local),
        }
    }
}

/// The box around the eight transformed corners of `b` (empty stays empty).
pub fn transform_bounds(m: &Mat4, b: &Aabb) -> Aabb {
    if b.is_empty() {
        return Aabb::EMPTY;
    }
    let mut out = Aabb::EMPTY;
    for i in 0..8 {
        let c = Vec3::new(
            if i & 1 == 0 { b.min.x } else { b.max.x },
            if i & 2 == 0 { b.min.y } else { b.max.y },
            if i & 4 == 0 { b.min.z } else { b.max.z },
        );
        out.grow(m.transform_point3(c));
    }
    out
}

/// True when `m` is affine (its last row is `0 0 0 1`): only then does a ray map to a ray with
/// the same parameter, which instancing relies on.
pub fn is_affine(m: &Mat4) -> bool {
    m.row(3) == glam::Vec4::new(0.0, 0.0, 0.0, 1.0)
}
