//! Rays per second into the 4-million-triangle scene of `benches/large_mesh.py` (run that first:
//! it writes `target/large_mesh/scene.xml`), by kind of ray, each set in random order, so that
//! they are as incoherent as a path tracer's bounces. Run with
//! `cargo bench --bench large_mesh_rays [-- SCENE.xml]`.
//!
//! Ray sets (from 400 000 random camera rays): `camera`; `bounce`, cosine-distributed from the
//! camera rays' hits; `inside`, from hits on the glass mesh onward into it (they cross the
//! sphere from one side of its surface to the other); `shadow`, from the hits to the ceiling
//! light, any-hit. `bvh` is the traversal alone (distance of the nearest hit), `full` adds the
//! surface interaction (shading normals, frames), `paired` a bounce and a shadow ray traced
//! together as the path tracer traces them. Each figure is the best of 7 passes over its set.
//! First the BVH over the scene's shapes is built anew three times and the best time printed,
//! with the tree's surface-area cost (`Accel::sah_cost`).

use std::path::Path;
use std::time::Instant;

use caustica::math::{Vec2, Vec3, warp};
use caustica::sampler::Pcg32;
use caustica::scene::build::{LoadOptions, load_file};

fn main() {
    let file = std::env::args()
        .skip(1)
        .find(|a| a.ends_with(".xml"))
        .unwrap_or_else(|| concat!(env!("CARGO_MANIFEST_DIR"), "/target/large_mesh/scene.xml").into());
    let opts = LoadOptions { integrator: Some("path".into()), ..Default::default() };
    let t = Instant::now();
    let loaded = match load_file(Path::new(&file), &opts) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("{e}\n(run `python3 benches/large_mesh.py --no-mitsuba` to write the scene)");
            return;
        }
    };
    println!("{file}: loaded in {:.2} s", t.elapsed().as_secs_f64());
    let (scene, sensor) = (loaded.scene, loaded.sensor);
    let build = (0..3)
        .map(|_| {
            let t = Instant::now();
            let accel = caustica::accel::Accel::build(&scene.shapes);
            let dt = t.elapsed().as_secs_f64();
            drop(accel);
            dt
        })
        .fold(f64::INFINITY, f64::min);
    println!("BVH build (best of 3): {build:.3} s; surface-area cost {:.3}", scene.accel.sah_cost());
    let (w, h) = sensor.resolution();
    let mut rng = Pcg32::new(7, 7);
    let n = 400_000;
    let (mut camera, mut bounce, mut shadow, mut inside) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let last_shape = scene.shapes.len().saturating_sub(1) as u32;
    while camera.len() < n {
        let p = Vec2::new(rng.next_f32() * w as f32, rng.next_f32() * h as f32);
        let r = sensor.ray(p, Vec2::ZERO, 0.0);
        camera.push(r);
        if let Some(si) = scene.intersect(&r) {
            let d = si.sh.to_world(warp::square_to_cosine_hemisphere(rng.next_vec2()));
            bounce.push(si.spawn_ray(if d.dot(si.ng) < 0.0 { -d } else { d }));
            let light = Vec3::new(rng.next_f32() * 0.5 - 0.25, 1.98, rng.next_f32() * 0.5 - 0.25);
            shadow.push(si.spawn_ray_to(light));
            if si.shape == last_shape {
                inside.push(si.spawn_ray(r.d));
            }
        }
    }
    let best = |f: &dyn Fn() -> usize, rays: usize| {
        let mut rate = 0.0f64;
        let mut count = 0;
        for _ in 0..7 {
            let t = Instant::now();
            count = f();
            rate = rate.max(rays as f64 / t.elapsed().as_secs_f64() / 1e6);
        }
        (rate, count)
    };
    for (name, rays) in [("camera", &camera), ("bounce", &bounce), ("inside", &inside)] {
        let (r, hits) = best(&|| rays.iter().filter(|r| scene.hit_distance(r).is_some()).count(), rays.len());
        println!("{name:8} bvh     {r:6.2} Mrays/s ({} rays, {hits} hits)", rays.len());
        let (r, _) = best(&|| rays.iter().filter(|r| scene.intersect(r).is_some()).count(), rays.len());
        println!("{name:8} full    {r:6.2} Mrays/s");
    }
    let (r, blocked) = best(&|| shadow.iter().filter(|r| scene.occluded(r)).count(), shadow.len());
    println!("shadow   any     {r:6.2} Mrays/s ({} rays, {blocked} blocked)", shadow.len());
    let m = bounce.len().min(shadow.len());
    let (r, _) =
        best(&|| (0..m).filter(|&i| scene.intersect(&bounce[i]).is_some() ^ scene.occluded(&shadow[i])).count(), 2 * m);
    println!("bounce+shadow one by one {r:6.2} Mrays/s");
    let (r, _) = best(
        &|| {
            (0..m)
                .filter(|&i| {
                    let (hit, blocked) = scene.intersect_and_occluded(&bounce[i], &shadow[i]);
                    hit.is_some() ^ blocked
                })
                .count()
        },
        2 * m,
    );
    println!("bounce+shadow paired     {r:6.2} Mrays/s");
}
