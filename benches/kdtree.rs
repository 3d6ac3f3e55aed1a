//! The photon kd-tree against kiddo's `ImmutableKdTree`, in one run: build time and k-nearest
//! queries within a radius, on photon maps traced from a shared scene (clustered on surfaces,
//! not uniform random), for k = 50, 100, 500 and 10⁵ to 10⁷ photons.
//!
//! `cargo bench --bench kdtree` (set `KD_SIZES=100000,1000000` to choose sizes).

use std::num::NonZero;
use std::path::Path;

use caustica::math::{Vec2, Vec3};
use caustica::photon::{KdTree, KnnResult, TraceSettings, trace_photons};
use caustica::render::Silent;
use caustica::sampler::{Pcg32, SamplerKind};
use caustica::scene::Scene;
use caustica::scene::build::{LoadOptions, load_file, load_str};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use std::hint::black_box;

const QUERIES: usize = 20_000;

fn scene() -> (String, Scene) {
    let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scenes/cornell-box/scene.xml");
    let opts = LoadOptions { integrator: Some("path".into()), ..Default::default() };
    if let Ok(l) = load_file(&shared, &opts) {
        return ("cornell-box".into(), l.scene);
    }
    let builtin = include_str!("../assets/builtin-cornell.xml");
    ("built-in Cornell box".into(), load_str(builtin, Path::new("builtin.xml"), &opts).unwrap().scene)
}

/// Positions of `n` photons traced in the scene.
fn photon_positions(scene: &Scene, n: usize) -> Vec<Vec3> {
    let s = TraceSettings {
        global_photons: n,
        caustic_photons: 0,
        max_segments: None,
        seed: 1,
        sampler: SamplerKind::Independent,
        max_emit_factor: 64,
        sheets_are_null: false,
        time: 0.0,
        wavelengths: caustica::spectral::wavelengths::Wavelengths::RGB,
    };
    let maps = trace_photons(scene, &s, &Silent).unwrap();
    maps.global.photons().iter().map(|p| p.position()).collect()
}

fn sizes() -> Vec<usize> {
    std::env::var("KD_SIZES")
        .ok()
        .map(|s| s.split(',').filter_map(|t| t.trim().parse().ok()).collect())
        .unwrap_or_else(|| vec![100_000, 1_000_000, 10_000_000])
}

fn benches(c: &mut Criterion) {
    let (name, scene) = scene();
    let (_, radius) = scene.bounds().bounding_sphere();
    let r_max = 0.05 * radius;
    for n in sizes() {
        let points = photon_positions(&scene, n);
        let arr: Vec<[f32; 3]> = points.iter().map(|p| p.to_array()).collect();
        // queries where renders make them: at photon positions, slightly off the surface
        let mut rng = Pcg32::new(3, 3);
        let queries: Vec<Vec3> = (0..QUERIES)
            .map(|_| {
                points[(rng.next_u32() as usize) % points.len()]
                    + Vec3::from((rng.next_vec2() - Vec2::splat(0.5), 0.0)) * 1e-3 * radius
            })
            .collect();

        let mut g = c.benchmark_group(format!("kd-tree build ({name}, {n} photons)"));
        g.sample_size(10);
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function("caustica", |b| b.iter(|| KdTree::build(black_box(&points)).0.len()));
        g.bench_function("kiddo ImmutableKdTree", |b| {
            b.iter(|| ImmutableKdTree::<f32, 3>::new_from_slice(black_box(&arr)).unwrap().size())
        });
        g.finish();

        let (ours, _) = KdTree::build(&points);
        let theirs = ImmutableKdTree::<f32, 3>::new_from_slice(&arr).unwrap();
        let mut g = c.benchmark_group(format!("kd-tree k-nearest within r ({name}, {n} photons)"));
        g.sample_size(10);
        g.throughput(Throughput::Elements(QUERIES as u64));
        for k in [50usize, 100, 500] {
            g.bench_with_input(BenchmarkId::new("caustica", k), &k, |b, &k| {
                let mut buf = KnnResult::new();
                b.iter(|| {
                    let mut found = 0;
                    for q in &queries {
                        ours.knn(*q, k, r_max, &mut buf);
                        found += buf.len();
                    }
                    found
                })
            });
            g.bench_with_input(BenchmarkId::new("kiddo", k), &k, |b, &k| {
                let kk = NonZero::new(k).unwrap();
                b.iter(|| {
                    let mut found = 0;
                    for q in &queries {
                        let r = theirs
                            .query(&q.to_array())
                            .nearest_n::<SquaredEuclidean<f32>>(kk)
                            .within(r_max * r_max)
                            .execute();
                        found += r.len();
                    }
                    found
                })
            });
        }
        g.finish();
    }
}

criterion_group!(kdtree, benches);
criterion_main!(kdtree);
