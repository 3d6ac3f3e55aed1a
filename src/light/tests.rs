use super::*;
use crate::geometry::{ShapeGeometry, Sphere, TriangleMesh};
use crate::math::{Frame, Mat3, Mat4, Transform, Vec3};
use crate::sampler::Pcg32;
use crate::spectral::wavelengths::Wavelengths;
use crate::texture::{Bitmap, FilterType, Texture, WrapMode};
use std::sync::Arc;

fn shape(geometry: ShapeGeometry) -> Shape {
    Shape { geometry, bsdf: 0, emitter: Some(0), flip_normals: false, name: "light".into(), media: Default::default() }
}

/// Mean of `sample_le` weights estimates the power.
fn mc_power(e: &Emitter, shapes: &[Shape]) -> Rgb {
    let mut rng = Pcg32::new(1, 2);
    let n = 200_000;
    let mut sum = Rgb::BLACK;
    for _ in 0..n {
        if let Some(s) = e.sample_le(shapes, rng.next_vec2(), rng.next_vec2(), rng.next_u64(), Wavelengths::RGB) {
            sum += s.weight;
        }
    }
    sum / n as f32
}

#[test]
fn emission_sampling_carries_the_power() {
    let rect = shape(ShapeGeometry::Mesh(TriangleMesh::rectangle(
        &Transform::new(Mat4::from_scale(Vec3::splat(2.0))).unwrap(),
    )));
    let sphere = shape(ShapeGeometry::Sphere(Sphere { center: Vec3::ZERO, radius: 0.5, rotation: Mat3::IDENTITY }));
    let shapes = vec![rect, sphere];
    let mut lights = vec![
        Emitter::Area(AreaLight { shape: 0, radiance: Texture::Constant(Rgb::new(1.0, 2.0, 3.0)) }),
        Emitter::Area(AreaLight { shape: 1, radiance: Texture::Constant(Rgb::splat(5.0)) }),
        Emitter::Point(PointLight { position: Vec3::ZERO, intensity: Rgb::splat(2.0).into() }),
        Emitter::Spot(SpotLight::new(Vec3::ZERO, Frame::from_z(Vec3::Z), Rgb::splat(3.0).into(), 0.5, 0.3)),
        Emitter::Directional(DirectionalLight {
            direction: -Vec3::Z,
            irradiance: Rgb::splat(1.5).into(),
            scene: SceneSphere::default(),
        }),
        Emitter::Constant(ConstantLight { radiance: Rgb::splat(0.7).into(), scene: SceneSphere::default() }),
    ];
    let img =
        Bitmap::new(4, 2, (0..8).map(|i| Rgb::splat(1.0 + i as f32)).collect(), FilterType::Nearest, WrapMode::Repeat)
            .unwrap();
    let img = Arc::new(img);
    lights.push(Emitter::EnvMap(EnvMap::new(img.clone(), Transform::IDENTITY, 1.0)));
    lights.extend(textured_point_lights(img));
    for l in &mut lights {
        l.set_scene_sphere(SceneSphere { center: Vec3::ZERO, radius: 3.0 });
    }
    for l in &lights {
        let p = l.power(&shapes);
        let mc = mc_power(l, &shapes);
        for c in 0..3 {
            assert!((mc[c] / p[c] - 1.0).abs() < 0.02, "{}: power {p:?} vs sampled {mc:?}", l.kind_name());
        }
    }
}

#[test]
fn area_light_sampling_integrates_irradiance() {
    // irradiance at the centre of a unit sphere light's... from a square light above a point:
    // E = ∫ L cos dω, estimated by sample_li and by BSDF-style uniform sampling must agree.
    let rect = shape(ShapeGeometry::Mesh(TriangleMesh::rectangle(
        &Transform::new(Mat4::from_translation(Vec3::new(0.0, 0.0, 1.0)) * Mat4::from_rotation_x(std::f32::consts::PI))
            .unwrap(),
    )));
    let shapes = vec![rect];
    let light = Emitter::Area(AreaLight { shape: 0, radiance: Texture::Constant(Rgb::WHITE) });
    let mut rng = Pcg32::new(3, 3);
    let n = 200_000;
    let mut e = 0.0f64;
    for _ in 0..n {
        if let Some(s) = light.sample_li(&shapes, Vec3::ZERO, rng.next_vec2(), rng.next_u64(), Wavelengths::RGB) {
            e += (s.radiance.r * s.wi.z.max(0.0) / s.pdf) as f64;
        }
    }
    e /= n as f64;
    // analytic: irradiance from a 2×2 square at height 1 centred above the point
    // E = 4 · (per-quadrant formula for a 1×1 rectangle at distance 1)
    let quad = |a: f64, b: f64| {
        let h = 1.0;
        (a / (a * a + h * h).sqrt() * (b / (a * a + h * h).sqrt()).atan()
            + b / (b * b + h * h).sqrt() * (a / (b * b + h * h).sqrt()).atan())
            / (2.0 * std::f64::consts::PI)
            * std::f64::consts::PI
    };
    let exact = 4.0 * quad(1.0, 1.0);
    assert!((e / exact - 1.0).abs() < 0.01, "{e} vs {exact}");
}

#[test]
fn sphere_light_pdf_matches_sampling() {
    let s = shape(ShapeGeometry::Sphere(Sphere {
        center: Vec3::new(0.0, 0.0, 4.0),
        radius: 1.0,
        rotation: Mat3::IDENTITY,
    }));
    let shapes = vec![s];
    let light = Emitter::Area(AreaLight { shape: 0, radiance: Texture::Constant(Rgb::WHITE) });
    let mut rng = Pcg32::new(8, 8);
    for _ in 0..100 {
        let ls = light.sample_li(&shapes, Vec3::ZERO, rng.next_vec2(), rng.next_u64(), Wavelengths::RGB).unwrap();
        let n = (ls.p - Vec3::new(0.0, 0.0, 4.0)).normalize();
        let pdf = light.pdf_li(&shapes, Vec3::ZERO, ls.p, n);
        assert!((pdf - ls.pdf).abs() < 1e-3 * pdf);
    }
}

#[test]
fn envmap_pdf_matches_its_sampling() {
    let texels: Vec<Rgb> = (0..32 * 16).map(|i| Rgb::splat(0.1 + ((i * 7919) % 13) as f32)).collect();
    let img = Bitmap::new(32, 16, texels, FilterType::Nearest, WrapMode::Repeat).unwrap();
    let rot = Transform::new(Mat4::from_rotation_y(0.7)).unwrap();
    let env = EnvMap::new(Arc::new(img), rot, 1.0);
    let e = Emitter::EnvMap(env.clone());
    crate::stats::chi2::SphereChi2::new(
        |u| e.sample_li(&[], Vec3::ZERO, u, 0, Wavelengths::RGB).map(|s| s.wi),
        |d| e.pdf_env(d),
    )
    .run()
    .assert_ok();
    // a sample's radiance is the map's value in its direction
    let s = e.sample_li(&[], Vec3::ZERO, Vec2::new(0.3, 0.6), 0, Wavelengths::RGB).unwrap();
    assert_eq!(s.radiance, env.eval(s.wi, Wavelengths::RGB));
}

/// A spot light with a texture and a projector (tilted frames, a 2:1 texture).
fn textured_point_lights(img: Arc<Bitmap>) -> Vec<Emitter> {
    let tex = Texture::Bitmap { image: img, to_uv: Mat3::IDENTITY };
    let frame = Frame::from_normal_tangent(Vec3::new(0.3, 0.2, 0.9).normalize(), Vec3::X);
    vec![
        Emitter::Spot(SpotLight::new(Vec3::ZERO, frame, Rgb::splat(3.0).into(), 0.5, 0.3).with_texture(tex.clone())),
        Emitter::Projector(ProjectorLight::new(Vec3::ZERO, frame, tex, 1.5, 0.8, 2.0)),
    ]
}

/// The intensity that `sample_li` reports towards every direction integrates to the power
/// (so shading with it and emitting photons from `sample_le` agree).
#[test]
fn textured_point_lights_shade_with_their_power() {
    let img =
        Bitmap::new(4, 2, (0..8).map(|i| Rgb::splat(1.0 + i as f32)).collect(), FilterType::Nearest, WrapMode::Repeat)
            .unwrap();
    for l in textured_point_lights(Arc::new(img)) {
        let mut rng = Pcg32::new(6, 6);
        let n = 400_000;
        let mut sum = 0.0f64;
        for _ in 0..n {
            let d = crate::math::warp::square_to_uniform_sphere(rng.next_vec2());
            // a point at distance 2 along d
            if let Some(s) = l.sample_li(&[], d * 2.0, rng.next_vec2(), 0, Wavelengths::RGB) {
                sum += (s.radiance.r * s.dist * s.dist) as f64 * 4.0 * std::f64::consts::PI / n as f64;
            }
        }
        let p = l.power(&[]).r as f64;
        assert!((sum / p - 1.0).abs() < 0.02, "{}: ∫ I dω = {sum}, power {p}", l.kind_name());
    }
}

/// The direction densities `pdf_emission` reports are those `sample_le` samples with
/// (chi-square over the sphere, from a fixed origin), for every emitter whose emission
/// direction is not a delta; the densities of positions are the reciprocal area of what is
/// sampled. Bidirectional MIS relies on both.
#[test]
fn emission_densities_match_emission_sampling() {
    let rect = shape(ShapeGeometry::Mesh(TriangleMesh::rectangle(
        &Transform::new(Mat4::from_scale(Vec3::splat(2.0))).unwrap(),
    )));
    let shapes = vec![rect];
    let img =
        Bitmap::new(4, 2, (0..8).map(|i| Rgb::splat(1.0 + i as f32)).collect(), FilterType::Nearest, WrapMode::Repeat)
            .unwrap();
    let img = Arc::new(img);
    let mut lights = vec![
        Emitter::Area(AreaLight { shape: 0, radiance: Texture::Constant(Rgb::WHITE) }),
        Emitter::Point(PointLight { position: Vec3::ZERO, intensity: Rgb::splat(2.0).into() }),
        Emitter::Spot(SpotLight::new(
            Vec3::ZERO,
            Frame::from_z(Vec3::new(0.2, 0.1, 1.0).normalize()),
            Rgb::WHITE.into(),
            0.6,
            0.3,
        )),
        Emitter::Constant(ConstantLight { radiance: Rgb::splat(0.7).into(), scene: SceneSphere::default() }),
        Emitter::EnvMap(EnvMap::new(img.clone(), Transform::new(Mat4::from_rotation_y(0.4)).unwrap(), 1.0)),
    ];
    lights.extend(textured_point_lights(img));
    let sphere = SceneSphere { center: Vec3::ZERO, radius: 3.0 };
    for l in &mut lights {
        l.set_scene_sphere(sphere);
    }
    let u_pos = Vec2::new(0.3, 0.7);
    for l in &lights {
        let es = l.sample_le(&shapes, u_pos, Vec2::new(0.4, 0.4), 0, Wavelengths::RGB).unwrap();
        crate::stats::chi2::SphereChi2::new(
            |u| l.sample_le(&shapes, u_pos, u, 0, Wavelengths::RGB).map(|s| s.ray.d),
            |d| l.pdf_emission(&shapes, es.n, d).1,
        )
        .run()
        .assert_ok();
        let (pos, _) = l.pdf_emission(&shapes, es.n, es.ray.d);
        let expected = match l {
            Emitter::Area(_) => 1.0 / shapes[0].area(),
            e if e.is_at_infinity() => 1.0 / (crate::math::PI * 9.0),
            _ => 1.0,
        };
        assert!((pos - expected).abs() < 1e-5 * expected, "{}: {pos} vs {expected}", l.kind_name());
    }
    let mut d =
        Emitter::Directional(DirectionalLight { direction: -Vec3::Z, irradiance: Rgb::WHITE.into(), scene: sphere });
    d.set_scene_sphere(sphere);
    assert!(d.is_delta() && d.is_at_infinity() && !d.is_delta_position());
    assert_eq!(d.pdf_emission(&shapes, Vec3::ZERO, -Vec3::Z), (1.0 / (crate::math::PI * 9.0), 1.0));
}
