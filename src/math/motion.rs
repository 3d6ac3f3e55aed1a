//! Keyframed rigid-and-stretch motion (Mitsuba's `<animation>` of `<transform time="…">`
//! keys): each key's affine matrix is split once into translation, rotation and stretch
//! (`M = T · R · S`, the polar decomposition, as in Shoemake and Duff), and a time between two
//! keys interpolates translation and stretch linearly and rotation along the great arc
//! (slerp). Interpolating the parts instead of the matrix entries keeps a rotating object
//! rigid: a matrix halfway between two rotations would shrink it.
//!
//! Before the first key the motion rests at the first key, after the last at the last. Memory:
//! 68 bytes a key. Cost of [`Motion::at`]: a binary search over the keys, one slerp and one 3×3
//! inverse.

use glam::{DMat3, DQuat};

use super::{Aabb, Mat3, Mat4, Quat, Transform, Vec3};

/// One decomposed key.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Keyframe {
    time: f32,
    translation: Vec3,
    rotation: Quat,
    stretch: Mat3,
}

/// An affine transform that changes with time, given by keys at increasing times.
#[derive(Clone, Debug, PartialEq)]
pub struct Motion {
    keys: Vec<Keyframe>,
}

/// Why a set of keys cannot be a [`Motion`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MotionError {
    /// No keys at all.
    Empty,
    /// Key times not strictly increasing (the index of the first key out of order).
    Unordered(usize),
    /// A key that is projective, singular or not finite (its index).
    Degenerate(usize),
    /// A key that mirrors where the first does not, or back (its index): no rigid motion
    /// passes between them, and the stretch would go through zero.
    Handedness(usize),
}

/// Rotation and stretch of a linear map, `m = r · s` with `r` a rotation and `s` symmetric, by
/// the averaging iteration `r ← (r + r⁻ᵀ) / 2`, which converges quadratically. A mirroring map
/// gives `−r` and `−s` so that `r` stays a proper rotation.
fn polar(m: DMat3) -> Option<(DQuat, DMat3)> {
    let mut r = m;
    for _ in 0..100 {
        let inv_t = r.inverse().transpose();
        let next = (r + inv_t) * 0.5;
        let diff = (next - r).to_cols_array().iter().fold(0.0f64, |a, x| a.max(x.abs()));
        r = next;
        if diff < 1e-12 {
            break;
        }
    }
    if r.determinant() < 0.0 {
        r = -r;
    }
    let s = r.transpose() * m;
    let q = DQuat::from_mat3(&r).normalize();
    (q.is_finite() && s.is_finite()).then_some((q, s))
}

impl Motion {
    /// The motion through `keys` (time, matrix), in order of strictly increasing time. Cost:
    /// one polar decomposition per key.
    pub fn new(keys: &[(f32, Mat4)]) -> Result<Motion, MotionError> {
        if keys.is_empty() {
            return Err(MotionError::Empty);
        }
        let mut out = Vec::with_capacity(keys.len());
        for (i, &(time, m)) in keys.iter().enumerate() {
            if i > 0 && !(time > keys[i - 1].0) {
                return Err(MotionError::Unordered(i));
            }
            if !time.is_finite() || Transform::new(m).is_none() || m.row(3) != glam::Vec4::new(0.0, 0.0, 0.0, 1.0) {
                return Err(MotionError::Degenerate(i));
            }
            let d = m.as_dmat4();
            if i > 0 && (DMat3::from_mat4(d).determinant() < 0.0) != (keys[0].1.determinant() < 0.0) {
                return Err(MotionError::Handedness(i));
            }
            let (rotation, stretch) = polar(DMat3::from_mat4(d)).ok_or(MotionError::Degenerate(i))?;
            out.push(Keyframe {
                time,
                translation: d.w_axis.truncate().as_vec3(),
                rotation: rotation.as_quat(),
                stretch: stretch.as_mat3(),
            });
        }
        let motion = Motion { keys: out };
        // every key must give back an invertible map (the decomposition is exact up to round-off)
        for (i, k) in motion.keys.iter().enumerate() {
            if Transform::new(motion.compose(k.translation, k.rotation, k.stretch)).is_none() {
                return Err(MotionError::Degenerate(i));
            }
        }
        Ok(motion)
    }

    /// True when the motion has one key (it does not move).
    pub fn is_static(&self) -> bool {
        self.keys.len() < 2
    }

    /// Times of the first and last keys.
    pub fn time_range(&self) -> (f32, f32) {
        (self.keys[0].time, self.keys[self.keys.len() - 1].time)
    }

    fn compose(&self, t: Vec3, r: Quat, s: Mat3) -> Mat4 {
        let l = Mat3::from_quat(r) * s;
        Mat4::from_cols(l.x_axis.extend(0.0), l.y_axis.extend(0.0), l.z_axis.extend(0.0), t.extend(1.0))
    }

    /// The parts at `time`: clamped to the first and last keys, interpolated between keys.
    fn parts(&self, time: f32) -> (Vec3, Quat, Mat3) {
        let k = &self.keys;
        let last = k.len() - 1;
        if !(time > k[0].time) {
            return (k[0].translation, k[0].rotation, k[0].stretch);
        }
        if time >= k[last].time {
            return (k[last].translation, k[last].rotation, k[last].stretch);
        }
        // the segment [k[i], k[i + 1]] that holds `time`
        let i = k.partition_point(|key| key.time <= time).saturating_sub(1).min(last - 1);
        let (a, b) = (&k[i], &k[i + 1]);
        let f = ((time - a.time) / (b.time - a.time)).clamp(0.0, 1.0);
        let lerp3 = |x: Mat3, y: Mat3| x * (1.0 - f) + y * f;
        (a.translation.lerp(b.translation, f), a.rotation.slerp(b.rotation, f), lerp3(a.stretch, b.stretch))
    }

    /// The transform at `time`, with its inverse built from the parts (`S⁻¹ · Rᵀ · T⁻¹`), so
    /// that it is exact however the matrix is conditioned.
    pub fn at(&self, time: f32) -> Transform {
        let (t, r, s) = self.parts(time);
        let m = self.compose(t, r, s);
        let s_inv = s.inverse();
        let l_inv = s_inv * Mat3::from_quat(r.conjugate());
        let inv = Mat4::from_cols(
            l_inv.x_axis.extend(0.0),
            l_inv.y_axis.extend(0.0),
            l_inv.z_axis.extend(0.0),
            (-(l_inv * t)).extend(1.0),
        );
        Transform { m, inv }
    }

    /// A box that holds `local` moved to every time of the motion: the union of the box at
    /// [`BOUND_STEPS`] times per segment, grown by the farthest a corner moves in one step (a
    /// corner's path bends less than that between two steps). Cost: 8 · (steps · segments + 1)
    /// point transforms.
    pub fn bounds(&self, local: &Aabb) -> Aabb {
        if local.is_empty() {
            return Aabb::EMPTY;
        }
        let corners: Vec<Vec3> = (0..8)
            .map(|i| {
                Vec3::new(
                    if i & 1 == 0 { local.min.x } else { local.max.x },
                    if i & 2 == 0 { local.min.y } else { local.max.y },
                    if i & 4 == 0 { local.min.z } else { local.max.z },
                )
            })
            .collect();
        let place = |time: f32| -> [Vec3; 8] {
            let t = self.at(time);
            std::array::from_fn(|i| t.point(corners[i]))
        };
        let mut out = Aabb::EMPTY;
        let mut step_max = 0.0f32;
        let mut prev = place(self.keys[0].time);
        prev.iter().for_each(|&c| out.grow(c));
        for w in self.keys.windows(2) {
            for j in 1..=BOUND_STEPS {
                let time = w[0].time + (w[1].time - w[0].time) * (j as f32 / BOUND_STEPS as f32);
                let now = place(time);
                for (a, b) in prev.iter().zip(&now) {
                    step_max = step_max.max((*a - *b).length());
                    out.grow(*b);
                }
                prev = now;
            }
        }
        let pad = Vec3::splat(step_max + 1e-6 * (1.0 + out.max.abs().max(out.min.abs()).max_element()));
        Aabb { min: out.min - pad, max: out.max + pad }
    }
}

/// Times per key segment at which [`Motion::bounds`] places the box.
pub const BOUND_STEPS: usize = 32;

#[cfg(test)]
mod tests {
    use super::*;

    fn trs(t: Vec3, axis: Vec3, deg: f32, s: Vec3) -> Mat4 {
        Mat4::from_translation(t) * Mat4::from_axis_angle(axis.normalize(), deg.to_radians()) * Mat4::from_scale(s)
    }

    #[test]
    fn keys_come_back_exactly() {
        let keys = [
            (0.0, trs(Vec3::new(1.0, 2.0, 3.0), Vec3::Y, 10.0, Vec3::new(0.7, 1.2, 0.7))),
            (0.5, trs(Vec3::new(-1.0, 0.0, 2.0), Vec3::new(1.0, 1.0, 0.0), 80.0, Vec3::splat(2.0))),
            // a sheared key: rotate after a non-uniform scale and rotate again
            (1.0, Mat4::from_rotation_z(0.4) * Mat4::from_scale(Vec3::new(1.0, 3.0, 1.0)) * Mat4::from_rotation_x(0.9)),
        ];
        let m = Motion::new(&keys).unwrap();
        for (t, k) in keys {
            let x = m.at(t);
            assert!(x.m.abs_diff_eq(k, 1e-5), "{t}: {:?} vs {k:?}", x.m);
            assert!((x.m * x.inv).abs_diff_eq(Mat4::IDENTITY, 1e-5));
        }
    }

    #[test]
    fn rotation_is_rigid_between_keys() {
        // a quarter turn: the matrix midpoint would shrink the object by cos 45°
        let m =
            Motion::new(&[(0.0, Mat4::IDENTITY), (1.0, Mat4::from_rotation_y(std::f32::consts::FRAC_PI_2))]).unwrap();
        let x = m.at(0.5);
        let p = x.point(Vec3::X);
        assert!((p.length() - 1.0).abs() < 1e-5);
        let expect = Mat4::from_rotation_y(std::f32::consts::FRAC_PI_4).transform_point3(Vec3::X);
        assert!((p - expect).length() < 1e-5, "{p:?}");
    }

    #[test]
    fn translation_and_stretch_are_linear_and_clamped() {
        let a = trs(Vec3::new(-2.0, 0.8, 0.0), Vec3::Y, 0.0, Vec3::ONE);
        let b = trs(Vec3::new(-2.0, 2.5, 0.0), Vec3::Y, 0.0, Vec3::new(1.5, 3.0, 1.5));
        let m = Motion::new(&[(0.0, a), (1.0, b)]).unwrap();
        let mid = m.at(0.25);
        let expect = trs(Vec3::new(-2.0, 0.8 + 0.25 * 1.7, 0.0), Vec3::Y, 0.0, Vec3::new(1.125, 1.5, 1.125));
        assert!(mid.m.abs_diff_eq(expect, 1e-5));
        assert!(m.at(-3.0).m.abs_diff_eq(a, 1e-6) && m.at(7.0).m.abs_diff_eq(b, 1e-6));
        assert!(m.at(f32::NAN).m.is_finite());
    }

    #[test]
    fn mirroring_keys_interpolate() {
        let mirror = Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0));
        let m = Motion::new(&[(0.0, mirror), (1.0, Mat4::from_translation(Vec3::X) * mirror)]).unwrap();
        assert!(m.at(0.5).m.abs_diff_eq(Mat4::from_translation(Vec3::X * 0.5) * mirror, 1e-5));
    }

    #[test]
    fn bad_keys_are_refused() {
        assert_eq!(Motion::new(&[]), Err(MotionError::Empty));
        assert_eq!(Motion::new(&[(1.0, Mat4::IDENTITY), (1.0, Mat4::IDENTITY)]), Err(MotionError::Unordered(1)));
        assert_eq!(Motion::new(&[(0.0, Mat4::IDENTITY), (0.5, Mat4::ZERO)]), Err(MotionError::Degenerate(1)));
        let mut p = Mat4::IDENTITY;
        p.x_axis.w = 0.5;
        assert_eq!(Motion::new(&[(0.0, p)]), Err(MotionError::Degenerate(0)));
        let mirror = Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0));
        assert_eq!(Motion::new(&[(0.0, Mat4::IDENTITY), (1.0, mirror)]), Err(MotionError::Handedness(1)));
    }

    /// Every point of the box, at any time, lies in the motion's bounds: checked at random
    /// times and points for a motion that rotates by a half turn between two keys.
    #[test]
    fn bounds_hold_the_box_at_every_time() {
        let keys = [
            (0.0, trs(Vec3::new(0.0, 0.0, 0.0), Vec3::Z, 0.0, Vec3::ONE)),
            (1.0, trs(Vec3::new(1.0, 0.0, 0.0), Vec3::Z, 179.0, Vec3::new(1.0, 2.0, 1.0))),
            (3.0, trs(Vec3::new(0.0, 4.0, 0.0), Vec3::X, 90.0, Vec3::ONE)),
        ];
        let m = Motion::new(&keys).unwrap();
        let local = Aabb { min: Vec3::new(1.0, -0.5, -0.5), max: Vec3::new(3.0, 0.5, 0.5) };
        let b = m.bounds(&local);
        let mut rng = crate::sampler::Pcg32::new(1, 2);
        for _ in 0..20_000 {
            let t = rng.next_f32() * 3.0;
            let u = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32());
            let p = m.at(t).point(local.min + (local.max - local.min) * u);
            assert!(b.contains(p), "{p:?} at {t} outside {b:?}");
        }
        // and not absurdly large: within the box of the path's extremes plus the arm length
        assert!((b.max - b.min).max_element() < 12.0, "{b:?}");
    }
}
