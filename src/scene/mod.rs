//! Scenes: loading Mitsuba XML ([`xml`] → [`nodes`] → [`build`]) and the runtime [`Scene`]
//! that integrators query. Loading gives three separate things: the scene (geometry,
//! materials, emitters), the [`crate::sensor::Sensor`] and the [`IntegratorDesc`]; the scene
//! knows nothing of integrators.

pub mod build;
mod cie_data;
pub mod conductor_spectra;
pub mod conductors;
pub mod dispersion;
pub mod error;
mod integrator_desc;
pub mod nodes;
pub mod props;
pub mod spectrum;
pub mod xml;

pub use error::{SceneError, SourceLocation};
pub use integrator_desc::{IntegratorDesc, from_command_line};

use crate::accel::{Accel, Hit, Instancing};
use crate::bsdf::Bsdf;
use crate::geometry::{Shape, SurfaceInteraction};
use crate::light::{Emitter, SceneSphere};
use std::borrow::Cow;
use std::sync::Arc;

use crate::math::{Aabb, Distribution1D, Frame, Motion, Ray, Transform, Vec3};
use crate::medium::Medium;

/// What light interacts with: geometry with its BVH, materials and emitters.
pub struct Scene {
    pub shapes: Vec<Shape>,
    pub bsdfs: Vec<Bsdf>,
    pub emitters: Vec<Emitter>,
    pub accel: Accel,
    /// Emitter selection for light sampling at shading points and for light paths: in
    /// proportion to each emitter's `sampling_weight` (1 by default: uniform), as Mitsuba 3.
    light_distribution: Distribution1D,
    /// Emitter selection for photon emission: in proportion to power, so that every photon
    /// carries about the same power.
    power_distribution: Distribution1D,
    /// Indices of environment emitters (seen by escaping rays).
    environment: Vec<u32>,
    bounds: Aabb,
    /// Participating media (see [`crate::medium`]); shapes name them as interior/exterior.
    pub media: Vec<Medium>,
    /// The medium around each emitter that is not on a shape (a point light in fog).
    pub emitter_media: Vec<Option<u32>>,
    /// Per emitter, its keyframed motion if it moves, with the inverse of its first key:
    /// `emitters` holds it at that key.
    emitter_motion: Vec<Option<(Arc<Motion>, Transform)>>,
    /// Some shape's BSDF passes light straight through (`null`, `thindielectric`): shadow rays
    /// of volume integrators pass it.
    null_surfaces: bool,
    /// Per BSDF: it has a `mask` (hits on it may be passed through).
    masked: Vec<bool>,
    /// Per BSDF: it has a `bumpmap` ([`Bsdf::has_bump`], a walk of nested BSDFs asked once
    /// here rather than at every hit).
    bumped: Vec<bool>,
    /// Some shape's BSDF has a `mask`.
    any_mask: bool,
    /// The shape groups (shape indices); their instances are the BVH's
    /// ([`Accel::instances`]).
    groups: Instancing,
    /// Loaded for spectral transport: colours are [`crate::texture::SpectralTexture`]s,
    /// dispersive indices keep their dispersion, and integrators carry wavelengths.
    pub spectral: bool,
}

/// Most masked surfaces one ray passes before it gives up (and counts as unblocked).
const MAX_MASK_CROSSINGS: u32 = 256;

/// A uniform number in `[0, 1)` from a masked hit's position and direction: the decision to
/// pass it is a deterministic function of the ray, independent between rays. Cost: a few
/// multiplications.
#[inline]
fn mask_uniform(p: Vec3, d: Vec3) -> f32 {
    let mut h: u64 = 0x9E37_79B9_7F4A_7C15;
    for v in [p.x, p.y, p.z, d.x, d.y, d.z] {
        h = (h ^ v.to_bits() as u64).wrapping_mul(0xff51_afd7_ed55_8ccd);
        h ^= h >> 33;
    }
    h = h.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
    h ^= h >> 33;
    (h >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
}

impl Scene {
    /// Assembles a scene: builds the BVH, tells distant lights the scene's extent and builds
    /// the power-proportional light distribution. Cost: dominated by the BVH build.
    pub fn new(shapes: Vec<Shape>, bsdfs: Vec<Bsdf>, emitters: Vec<Emitter>) -> Scene {
        Self::with_instancing(shapes, bsdfs, emitters, &Instancing::default())
    }

    /// As [`Scene::new`], with shape groups and their instances: the shapes of a group are
    /// seen only through its instances (two-level BVH, see [`crate::accel`]). Shapes in groups
    /// must not carry emitters (the loader refuses them, as Mitsuba does). Cost: the BVH builds
    /// of the groups (once each) and of the top level.
    pub fn with_instancing(
        shapes: Vec<Shape>,
        bsdfs: Vec<Bsdf>,
        mut emitters: Vec<Emitter>,
        instancing: &Instancing,
    ) -> Scene {
        let accel = Accel::build_instanced(&shapes, instancing);
        // emitting meshes are sampled by area: build their tables now rather than in a render
        for s in shapes.iter().filter(|s| s.emitter.is_some()) {
            if let crate::geometry::ShapeGeometry::Mesh(m) = &s.geometry {
                m.prepare_sampling();
            }
        }
        let bounds = accel.bounds();
        let (center, radius) = bounds.bounding_sphere();
        for e in &mut emitters {
            e.set_scene_sphere(SceneSphere { center, radius });
        }
        let powers: Vec<f32> = emitters.iter().map(|e| e.power(&shapes).mean()).collect();
        let power_distribution = Distribution1D::new(&powers);
        let light_distribution = Distribution1D::new(&vec![1.0; emitters.len()]);
        let environment =
            emitters.iter().enumerate().filter(|(_, e)| e.is_environment()).map(|(i, _)| i as u32).collect();
        let emitter_media = vec![None; emitters.len()];
        let null_surfaces = shapes.iter().any(|s| bsdfs.get(s.bsdf as usize).is_some_and(|b| b.has_null_component()));
        let masked: Vec<bool> = bsdfs.iter().map(|b| b.has_mask()).collect();
        let bumped = bsdfs.iter().map(|b| b.has_bump()).collect();
        let any_mask = shapes.iter().any(|s| masked.get(s.bsdf as usize).copied().unwrap_or(false));
        Scene {
            shapes,
            bsdfs,
            emitters,
            accel,
            light_distribution,
            power_distribution,
            environment,
            bounds,
            media: Vec::new(),
            emitter_media,
            emitter_motion: Vec::new(),
            null_surfaces,
            masked,
            bumped,
            any_mask,
            groups: Instancing { groups: instancing.groups.clone(), instances: Vec::new() },
            spectral: false,
        }
    }

    /// Marks the scene as loaded for spectral transport (its emitters' and materials' colours
    /// built as spectra).
    pub fn set_spectral(&mut self, spectral: bool) {
        self.spectral = spectral;
    }

    /// Gives the scene its media and the medium around each emitter.
    pub fn set_media(&mut self, media: Vec<Medium>, emitter_media: Vec<Option<u32>>) {
        self.media = media;
        self.emitter_media = emitter_media;
    }

    /// Gives moving emitters their keyframed motion (one entry per emitter, `None` for those
    /// that stay put). Only point and spot lights move; others are left where they are.
    pub fn set_emitter_motion(&mut self, motion: Vec<Option<Arc<Motion>>>) {
        self.emitter_motion =
            motion.into_iter().map(|m| m.map(|m| (m.clone(), m.at(f32::NEG_INFINITY).inverse()))).collect();
    }

    /// True when an instance or an emitter moves with time.
    pub fn has_motion(&self) -> bool {
        self.accel.instances().iter().any(|i| i.motion.is_some()) || self.emitter_motion.iter().any(Option::is_some)
    }

    /// Emitter `i` as placed at scene time `time`: the emitter itself unless it moves, else
    /// moved from its first key to `time`. Cost: O(1) for a static emitter; a clone and one
    /// [`Motion::at`] for a moving one.
    #[inline]
    pub fn emitter_at(&self, i: usize, time: f32) -> Cow<'_, Emitter> {
        match self.moved_emitter(i, time) {
            Some(e) => Cow::Owned(e),
            None => Cow::Borrowed(&self.emitters[i]),
        }
    }

    /// [`Scene::emitter_at`] for callers that use the emitter once: `f` of the emitter itself,
    /// or of its moved copy (so that a static emitter, the common case, costs no `Cow` and no
    /// call to drop one).
    #[inline(always)]
    pub fn with_emitter_at<R>(&self, i: usize, time: f32, f: impl FnOnce(&Emitter) -> R) -> R {
        match self.moved_emitter(i, time) {
            Some(e) => f(&e),
            None => f(&self.emitters[i]),
        }
    }

    /// Emitter `i` moved to `time`, `None` for an emitter that does not move.
    #[inline(always)]
    fn moved_emitter(&self, i: usize, time: f32) -> Option<Emitter> {
        match self.emitter_motion.get(i) {
            Some(Some((m, first_inv))) => Some(self.emitters[i].moved(&m.at(time).then_after(first_inv))),
            _ => None,
        }
    }

    /// True when some shape's BSDF has a null component (see [`Bsdf::null_transmission`]).
    pub fn has_null_surfaces(&self) -> bool {
        self.null_surfaces
    }

    /// True when some shape bounds a medium that scatters or absorbs (volume integrators then
    /// have work to do).
    pub fn has_media(&self) -> bool {
        self.media.iter().any(|m| !m.is_vacuum())
    }

    /// Bounds of all geometry.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// The nearest surface hit along `ray` that the ray does not pass: a hit on a `mask` is
    /// passed with probability `1 − opacity` (by [`mask_uniform`]), without a bounce. Cost: one
    /// ray, plus one per masked surface passed.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<SurfaceInteraction> {
        if !self.any_mask {
            let hit = self.accel.intersect(&self.shapes, ray)?;
            return Some(self.interaction(ray, &hit));
        }
        let mut r = *ray;
        for _ in 0..MAX_MASK_CROSSINGS {
            let hit = self.accel.intersect(&self.shapes, &r)?;
            let si = self.interaction(&r, &hit);
            if !self.passes_mask(&si) {
                return Some(si);
            }
            // on along the same ray, just beyond this hit
            r.t_min = hit.t + hit.t.abs() * 2e-5 + 1e-6;
            if !(r.t_min < r.t_max) {
                return None;
            }
        }
        None
    }

    /// True when the ray passes the masked hit `si` (false for unmasked surfaces).
    #[inline]
    fn passes_mask(&self, si: &SurfaceInteraction) -> bool {
        let b = self.shapes[si.shape as usize].bsdf as usize;
        if !self.masked.get(b).copied().unwrap_or(false) {
            return false;
        }
        match self.bsdfs[b].opacity(si.uv, si.wi_local()) {
            Some(o) => o < 1.0 && mask_uniform(si.p, si.wi) >= o,
            None => false,
        }
    }

    /// Distance to the nearest surface along `ray` (masks as in [`Scene::intersect`]). Cost:
    /// one ray.
    #[inline]
    pub fn hit_distance(&self, ray: &Ray) -> Option<f32> {
        if self.any_mask {
            return self.intersect(ray).map(|si| si.t);
        }
        self.accel.intersect(&self.shapes, ray).map(|h| h.t)
    }

    /// [`Scene::intersect`] of `ray` and [`Scene::occluded`] of `shadow` at once: without masks
    /// the two traversals are interleaved, so that each one's waits for memory overlap the
    /// other's. Same results as the two calls: the nearest hit into `hit` (written in place: a
    /// surface interaction is 136 bytes, and returning it in a tuple cost a copy or two), the
    /// shadow ray's answer returned. Cost: two rays.
    #[inline]
    pub fn intersect_and_occluded(&self, ray: &Ray, shadow: &Ray, hit: &mut Option<SurfaceInteraction>) -> bool {
        if self.any_mask {
            *hit = self.intersect(ray);
            return self.occluded(shadow);
        }
        let (h, blocked) = self.accel.intersect_and_occluded(&self.shapes, ray, shadow);
        *hit = h.map(|h| self.interaction(ray, &h));
        blocked
    }

    /// True when something blocks `ray` (masks as in [`Scene::intersect`]). Cost: one any-hit
    /// ray without masks; nearest-hit rays through each masked surface with them.
    #[inline]
    pub fn occluded(&self, ray: &Ray) -> bool {
        if self.any_mask {
            return self.intersect(ray).is_some();
        }
        self.accel.occluded(&self.shapes, ray)
    }

    /// Completes a hit record into a surface interaction (normals, frame, uv). A hit inside an
    /// instance is shaded in the group's space and its normals (by the inverse transpose) and
    /// tangent brought to world space. Cost: a few normalisations, two matrix products more
    /// for an instance.
    #[inline]
    pub fn interaction(&self, ray: &Ray, hit: &Hit) -> SurfaceInteraction {
        let shape = &self.shapes[hit.shape as usize];
        let p = ray.at(hit.t);
        let g = match self.accel.instances().get(hit.instance as usize) {
            None => shape.shading(hit.index, hit.local, p, &hit.triangle),
            Some(inst) => {
                let t = &inst.to_world_at(ray.time);
                let p_local = t.inv.transform_point3(p);
                let g = shape.shading(hit.index, hit.local, p_local, &hit.triangle);
                crate::geometry::ShadingGeometry {
                    ng: t.normal(g.ng).normalize_or_zero(),
                    ns: t.normal(g.ns).normalize_or_zero(),
                    uv: g.uv,
                    dpdu: t.vector(g.dpdu),
                    dpdv: t.vector(g.dpdv),
                }
            }
        };
        let (ng, ns, uv, dpdu) = (g.ng, g.ns, g.uv, g.dpdu);
        let mut ng = ng;
        // keep the geometric normal on the shading normal's side (offsets and sidedness agree)
        if ng.dot(ns) < 0.0 {
            ng = -ng;
        }
        let ns = if ns.is_finite() && ns != crate::math::Vec3::ZERO { ns } else { ng };
        let sh = if dpdu != crate::math::Vec3::ZERO { Frame::from_normal_tangent(ns, dpdu) } else { Frame::from_z(ns) };
        let mut uv = crate::texture::TexPoint {
            st: uv,
            shape: hit.shape,
            prim: hit.index,
            bary: hit.local,
            ..crate::texture::TexPoint::ZERO
        };
        if self.bumped.get(shape.bsdf as usize).copied().unwrap_or(false) {
            if let Some((height, scale)) = self.bsdfs[shape.bsdf as usize].bump(sh.to_local(-ray.d)) {
                uv.normal = bump_normal(height, scale, &uv, &sh, ng, dpdu, g.dpdv);
            }
        }
        SurfaceInteraction {
            p,
            t: hit.t,
            ng,
            sh,
            uv,
            wi: -ray.d,
            shape: hit.shape,
            instance: hit.instance,
            time: ray.time,
        }
    }

    /// The BSDF of a hit.
    #[inline]
    pub fn bsdf(&self, si: &SurfaceInteraction) -> &Bsdf {
        &self.bsdfs[self.shapes[si.shape as usize].bsdf as usize]
    }

    /// The area emitter on the hit shape, if any.
    #[inline]
    pub fn area_emitter(&self, si: &SurfaceInteraction) -> Option<(u32, &crate::light::AreaLight)> {
        let e = self.shapes[si.shape as usize].emitter?;
        match &self.emitters[e as usize] {
            Emitter::Area(a) => Some((e, a)),
            _ => None,
        }
    }

    /// Picks an emitter for light sampling or a light path, in proportion to the emitters'
    /// sampling weights: `(index, probability)`, and `u` remapped. Cost: O(log emitters).
    #[inline]
    pub fn sample_emitter(&self, u: f32) -> Option<(usize, f32, f32)> {
        if self.emitters.is_empty() {
            return None;
        }
        Some(self.light_distribution.sample(u))
    }

    /// Probability that [`Scene::sample_emitter`] picks emitter `i`.
    #[inline]
    pub fn emitter_pmf(&self, i: usize) -> f32 {
        self.light_distribution.pmf(i)
    }

    /// Picks an emitter for a photon, in proportion to power: `(index, probability)`, and `u`
    /// remapped. Cost: O(log emitters).
    #[inline]
    pub fn sample_emitter_by_power(&self, u: f32) -> Option<(usize, f32, f32)> {
        if self.emitters.is_empty() {
            return None;
        }
        Some(self.power_distribution.sample(u))
    }

    /// Probability that [`Scene::sample_emitter_by_power`] picks emitter `i`.
    #[inline]
    pub fn emitter_power_pmf(&self, i: usize) -> f32 {
        self.power_distribution.pmf(i)
    }

    /// Sets the emitters' sampling weights (Mitsuba's `sampling_weight`, one per emitter,
    /// non-negative; all zero reads as all equal) for [`Scene::sample_emitter`].
    pub fn set_emitter_sampling_weights(&mut self, weights: &[f32]) {
        let mut w = weights.to_vec();
        w.resize(self.emitters.len(), 1.0);
        self.light_distribution = Distribution1D::new(&w);
    }

    /// Every shape as rendered, with its world-space bounds: the shapes in no group, then each
    /// instance's shapes (a shape of a group once per instance). Cost: O(shapes + instances ×
    /// group size) boxes, each group shape's bounds computed once.
    pub fn placed_shapes(&self) -> Vec<(u32, Aabb)> {
        let grouped = self.groups.grouped(self.shapes.len());
        let local: Vec<Aabb> = self.shapes.iter().map(Shape::bounds).collect();
        let mut out: Vec<(u32, Aabb)> =
            (0..self.shapes.len()).filter(|&i| !grouped[i]).map(|i| (i as u32, local[i])).collect();
        for inst in self.accel.instances() {
            for &s in self.groups.groups.get(inst.group as usize).into_iter().flatten() {
                out.push((s, inst.bounds(&local[s as usize])));
            }
        }
        out
    }

    /// Environment emitters.
    pub fn environment_emitters(&self) -> &[u32] {
        &self.environment
    }
}

/// The normal that a bump map perturbs the shading frame `sh` to, in `sh`'s coordinates
/// (Mitsuba 3's `bumpmap`): the tangents are displaced along the shading normal by the height
/// texture's gradient times `scale`, their cross product is turned to the geometric normal's
/// side. Cost: one texture gradient (four texel reads for a bilinear bitmap).
fn bump_normal(
    height: &crate::texture::Texture,
    scale: f32,
    at: &crate::texture::TexPoint,
    sh: &Frame,
    ng: Vec3,
    dpdu: Vec3,
    dpdv: Vec3,
) -> Vec3 {
    let grad = height.eval_1_grad(*at) * scale;
    let n = sh.z;
    let du = dpdu + n * (grad.x - n.dot(dpdu));
    let dv = dpdv + n * (grad.y - n.dot(dpdv));
    let b = du.cross(dv).normalize_or_zero();
    if b == Vec3::ZERO || !b.is_finite() {
        return Vec3::Z;
    }
    sh.to_local(if b.dot(ng) < 0.0 { -b } else { b })
}

#[cfg(test)]
mod bump_tests {
    use super::*;
    use crate::math::{Mat3, Rgb, Vec2};
    use crate::texture::{Bitmap, FilterType, TexPoint, Texture, WrapMode};

    /// A bitmap whose texels vary smoothly in both directions.
    fn wavy() -> Texture {
        let (w, h) = (32, 16);
        let texels = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32, (i / w) as f32);
                Rgb::splat(0.5 + 0.3 * (x * 0.4).sin() * (y * 0.3).cos())
            })
            .collect();
        let image = Bitmap::new(w, h, texels, FilterType::Bilinear, WrapMode::Repeat).unwrap();
        // a to_uv with scale and shear, so that the chain rule is exercised
        let to_uv = Mat3::from_cols(Vec3::new(2.0, 0.3, 0.0), Vec3::new(0.0, 1.5, 0.0), Vec3::new(0.1, 0.2, 1.0));
        Texture::Bitmap { image: std::sync::Arc::new(image), to_uv }
    }

    /// The analytic gradient agrees with central differences of the lookup (away from texel
    /// edges, where the bilinear lookup has kinks: nearly all random points).
    #[test]
    fn texture_gradient_matches_finite_differences() {
        let t = wavy();
        let mut rng = crate::sampler::Pcg32::new(3, 9);
        let mut close = 0;
        for _ in 0..400 {
            let st = rng.next_vec2();
            let g = t.eval_1_grad(st.into());
            let e = 1e-4;
            let diff = |d: Vec2| (t.eval_1((st + d).into()) - t.eval_1((st - d).into())) / (2.0 * e);
            let fd = Vec2::new(diff(Vec2::new(e, 0.0)), diff(Vec2::new(0.0, e)));
            close += ((g - fd).length() <= 0.02 * fd.length().max(1.0)) as usize;
        }
        assert!(close > 360, "{close} of 400 within 2 %");
        assert_eq!(Texture::Constant(Rgb::WHITE).eval_1_grad(TexPoint::ZERO), Vec2::ZERO);
    }

    /// A height rising linearly from 0 to 1 along u (64 texels, bilinear).
    fn ramp() -> Texture {
        let texels = (0..64).map(|i| Rgb::splat(i as f32 / 64.0)).collect();
        let image = Bitmap::new(64, 1, texels, FilterType::Bilinear, WrapMode::Clamp).unwrap();
        Texture::Bitmap { image: std::sync::Arc::new(image), to_uv: Mat3::IDENTITY }
    }

    /// A height ramp tilts a flat surface's normal against the slope: `n ∝ (−g·s, 0, 1)`.
    #[test]
    fn bump_normal_tilts_against_the_slope() {
        let ramp = ramp();
        let sh = Frame { x: Vec3::X, y: Vec3::Y, z: Vec3::Z };
        let at: TexPoint = Vec2::new(0.5, 0.5).into();
        let scale = 0.5;
        let n = bump_normal(&ramp, scale, &at, &sh, Vec3::Z, Vec3::X, Vec3::Y);
        let expect = Vec3::new(-scale, 0.0, 1.0).normalize();
        assert!((n - expect).length() < 1e-3, "{n:?} vs {expect:?}");
        // a flat texture leaves the normal alone
        let flat = Texture::Constant(Rgb::splat(0.3));
        assert_eq!(bump_normal(&flat, 1.0, &at, &sh, Vec3::Z, Vec3::X, Vec3::Y), Vec3::Z);
    }

    /// A hit on a bump-mapped surface carries the perturbed normal, one on the same surface
    /// without the bump map `+z`, also with the bump map nested in `twosided`.
    #[test]
    fn hits_on_bump_mapped_surfaces_carry_the_perturbed_normal() {
        use crate::bsdf::{Diffuse, NormalMap, Perturbation};
        use crate::geometry::{ShapeGeometry, TriangleMesh};
        let ramp = ramp();
        let diffuse = Bsdf::Diffuse(Diffuse { reflectance: Texture::Constant(Rgb::splat(0.5)) });
        let bumped = Bsdf::NormalMap(NormalMap {
            normals: Perturbation::Bump { height: ramp, scale: 0.5 },
            nested: Box::new(diffuse.clone()),
            flip_invalid_normals: true,
            use_shadowing_function: false,
        });
        let two_sided = Bsdf::TwoSided(Box::new(bumped.clone()), Box::new(bumped.clone()));
        for (bsdf, tilted) in [(diffuse, false), (bumped, true), (two_sided, true)] {
            let quad = TriangleMesh::rectangle(&Transform::IDENTITY);
            let shape = Shape {
                geometry: ShapeGeometry::Mesh(quad),
                bsdf: 0,
                emitter: None,
                flip_normals: false,
                name: "quad".into(),
                media: Default::default(),
            };
            let scene = Scene::new(vec![shape], vec![bsdf], Vec::new());
            let si = scene.intersect(&Ray::new(Vec3::new(0.2, 0.1, 1.0), -Vec3::Z)).expect("the quad is hit");
            assert_eq!(si.uv.normal != Vec3::Z, tilted, "{:?}", si.uv.normal);
        }
    }
}
