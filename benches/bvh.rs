//! Rays per second of Caustica's own BVH (`caustica::accel`) on the shared scenes: camera rays and
//! incoherent diffuse bounce rays, closest-hit and any-hit. Run with `cargo bench --bench bvh`.
//!
//! Scenes come from `../shared/scenes` when present; a generated triangle soup is always
//! measured too, so the benchmark runs anywhere. Each scene's BVH surface-area cost
//! (`Accel::sah_cost`) is printed before its rays are measured.

use std::path::Path;

use caustica::accel::Accel;
use caustica::geometry::{Shape, ShapeGeometry, TriangleMesh};
use caustica::math::{Ray, Transform, Vec2, Vec3, warp};
use caustica::sampler::Pcg32;
use caustica::scene::Scene;
use caustica::scene::build::{LoadOptions, load_file};
use caustica::sensor::Sensor;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

const RAYS: usize = 65_536;

fn shared_scenes() -> Vec<(&'static str, Scene, Sensor)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scenes");
    let list = [
        ("cornell-box", "cornell-box/scene.xml"),
        ("cbox", "cbox/cbox.xml"),
        ("cbox-glass-mirror", "cbox-glass-mirror/docs/scenes/scene_v3.xml"),
        ("veach-mis", "veach-mis/scene.xml"),
    ];
    let opts = LoadOptions { integrator: Some("path".into()), resolution: Some((256, None)), ..Default::default() };
    list.iter()
        .filter_map(|(name, file)| load_file(&root.join(file), &opts).ok().map(|l| (*name, l.scene, l.sensor)))
        .collect()
}

/// Camera rays through a jittered grid, and bounce rays: cosine-distributed from the first
/// hits (incoherent, as path tracing and photon tracing produce).
fn ray_sets(scene: &Scene, sensor: &Sensor) -> (Vec<Ray>, Vec<Ray>) {
    let (w, h) = sensor.resolution();
    let mut rng = Pcg32::new(7, 7);
    let mut camera = Vec::with_capacity(RAYS);
    let mut bounce = Vec::with_capacity(RAYS);
    while camera.len() < RAYS {
        let p = Vec2::new(rng.next_f32() * w as f32, rng.next_f32() * h as f32);
        let r = sensor.ray(p, Vec2::ZERO, 0.0);
        camera.push(r);
        if let Some(si) = scene.intersect(&r) {
            let d = si.sh.to_world(warp::square_to_cosine_hemisphere(rng.next_vec2()));
            bounce.push(si.spawn_ray(if d.dot(si.ng) < 0.0 { -d } else { d }));
        }
    }
    if bounce.is_empty() {
        bounce = camera.clone();
    }
    (camera, bounce)
}

fn triangle_soup() -> (Scene, Sensor) {
    let mut rng = Pcg32::new(1, 1);
    let mut p = Vec::new();
    let mut idx = Vec::new();
    for i in 0..200_000u32 {
        let c = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 20.0 - 10.0;
        for _ in 0..3 {
            p.push(c + (Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 0.5) * 0.3);
        }
        idx.push([3 * i, 3 * i + 1, 3 * i + 2]);
    }
    let mesh = TriangleMesh::new(p, vec![], vec![], idx, &Transform::IDENTITY, true).unwrap();
    let shapes = vec![Shape {
        geometry: ShapeGeometry::Mesh(mesh),
        bsdf: 0,
        emitter: None,
        flip_normals: false,
        name: "soup".into(),
        media: Default::default(),
    }];
    let xml = r#"<scene version="3.0.0"><sensor type="perspective"><float name="fov" value="60"/>
        <transform name="to_world"><lookat origin="0, 0, -30" target="0, 0, 0" up="0, 1, 0"/></transform></sensor>
        <emitter type="point"/></scene>"#;
    let base = caustica::scene::build::load_str(xml, Path::new("soup.xml"), &LoadOptions::default()).unwrap();
    (Scene::new(shapes, vec![caustica::bsdf::Bsdf::Null], vec![]), base.sensor)
}

fn bench_accel(c: &mut Criterion, name: &str, scene: &Scene, sensor: &Sensor) {
    let (camera, bounce) = ray_sets(scene, sensor);
    let accel: &Accel = &scene.accel;
    println!("{name}: BVH surface-area cost {:.3}", accel.sah_cost());
    let mut g = c.benchmark_group(format!("bvh/{name} ({} prims)", accel.primitive_count()));
    g.throughput(Throughput::Elements(RAYS as u64));
    g.sample_size(20);
    g.bench_function("camera closest-hit", |b| {
        b.iter(|| camera.iter().filter(|r| accel.intersect(&scene.shapes, r).is_some()).count())
    });
    g.bench_function("bounce closest-hit", |b| {
        b.iter(|| bounce.iter().filter(|r| accel.intersect(&scene.shapes, r).is_some()).count())
    });
    g.bench_function("bounce any-hit", |b| {
        b.iter(|| bounce.iter().filter(|r| accel.occluded(&scene.shapes, r)).count())
    });
    g.finish();
}

fn benches(c: &mut Criterion) {
    for (name, scene, sensor) in shared_scenes() {
        bench_accel(c, name, &scene, &sensor);
    }
    let (soup, sensor) = triangle_soup();
    bench_accel(c, "triangle-soup", &soup, &sensor);
    let mut g = c.benchmark_group("bvh build");
    g.sample_size(10);
    g.bench_function("triangle soup, 200k", |b| b.iter(|| Accel::build(&soup.shapes).primitive_count()));
    g.finish();
}

criterion_group!(bvh, benches);
criterion_main!(bvh);
