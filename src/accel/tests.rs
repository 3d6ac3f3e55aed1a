use super::*;
use crate::geometry::{Disk, Shape, ShapeGeometry, Sphere, TriangleMesh};
use crate::math::{Mat3, Mat4, Transform, Vec3};
use crate::sampler::Pcg32;

/// A shape of the test scenes: BSDF 0, no emitter, no media.
fn shape(geometry: ShapeGeometry, name: &str) -> Shape {
    Shape { geometry, bsdf: 0, emitter: None, flip_normals: false, name: name.into(), media: Default::default() }
}

fn random_scene(rng: &mut Pcg32) -> Vec<Shape> {
    let mut positions = Vec::new();
    let mut indices = Vec::new();
    for i in 0..300u32 {
        let c = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 10.0 - 5.0;
        for _ in 0..3 {
            positions.push(c + Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 0.5);
        }
        indices.push([3 * i, 3 * i + 1, 3 * i + 2]);
    }
    let mesh = TriangleMesh::new(positions, vec![], vec![], indices, &Transform::IDENTITY, true).unwrap();
    let mut shapes = vec![shape(ShapeGeometry::Mesh(mesh), "m")];
    for _ in 0..20 {
        let c = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 10.0 - 5.0;
        shapes.push(shape(
            ShapeGeometry::Sphere(Sphere { center: c, radius: 0.2 + rng.next_f32(), rotation: Mat3::IDENTITY }),
            "s",
        ));
    }
    for _ in 0..10 {
        let c = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 10.0 - 5.0;
        let m = Mat4::from_translation(c)
            * Mat4::from_rotation_x(rng.next_f32() * 3.0)
            * Mat4::from_scale(Vec3::new(0.5 + rng.next_f32(), 0.5 + rng.next_f32(), 1.0));
        shapes.push(shape(ShapeGeometry::Disk(Disk::new(Transform::new(m).unwrap()).unwrap()), "d"));
    }
    shapes
}

/// The BVH's nearest hit along `ray` agrees with testing every primitive (in distance, and in
/// the triangle data a hit carries when both found the same primitive), and its any-hit test
/// with whether there is a hit. Returns the two hits, BVH first, when there is one.
fn agrees_with_brute_force(accel: &Accel, shapes: &[Shape], ray: &Ray) -> Option<(Hit, Hit)> {
    let (a, b) = (accel.intersect(shapes, ray), accel.intersect_brute_force(shapes, ray));
    assert_eq!(accel.occluded(shapes, ray), b.is_some(), "any-hit for {ray:?}");
    match (a, b) {
        (Some(a), Some(b)) => {
            assert!((a.t - b.t).abs() <= 1e-4 * a.t.max(1.0), "{a:?} vs {b:?}");
            if (a.shape, a.index) == (b.shape, b.index) {
                // the leaf block's copy of the triangle is the mesh's
                assert_eq!(a.triangle, b.triangle);
            }
            Some((a, b))
        }
        (None, None) => None,
        _ => panic!("bvh {a:?} vs brute force {b:?} for {ray:?}"),
    }
}

#[test]
fn bvh_matches_brute_force() {
    let mut rng = Pcg32::new(11, 5);
    let shapes = random_scene(&mut rng);
    let accel = Accel::build(&shapes);
    assert_eq!(accel.primitive_count(), 330);
    let mut hits = 0;
    for _ in 0..20_000 {
        let o = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 14.0 - 7.0;
        let d = crate::math::warp::square_to_uniform_sphere(rng.next_vec2());
        let ray = Ray::new(o, d);
        if let Some((_, b)) = agrees_with_brute_force(&accel, &shapes, &ray) {
            hits += 1;
            // a shadow ray stopping short of the nearest hit is not occluded
            let short = Ray::bounded(o, d, 0.0, b.t * 0.999);
            assert_eq!(accel.occluded(&shapes, &short), accel.intersect_brute_force(&shapes, &short).is_some());
        }
        paired_traversal_agrees(&accel, &shapes, &ray, &mut rng);
    }
    assert!(hits > 2000, "too few hits ({hits}) to be a meaningful test");
}

/// `intersect_and_occluded` gives what `intersect` and `occluded` give, for `ray` beside a
/// shadow segment of random origin and length (some blocked, some not).
fn paired_traversal_agrees(accel: &Accel, shapes: &[Shape], ray: &Ray, rng: &mut Pcg32) {
    let o = ray.o + Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 4.0 - 2.0;
    let d = crate::math::warp::square_to_uniform_sphere(rng.next_vec2());
    let shadow = Ray::bounded(o, d, 0.0, rng.next_f32() * 12.0);
    let (hit, blocked) = accel.intersect_and_occluded(shapes, ray, &shadow);
    assert_eq!(hit, accel.intersect(shapes, ray));
    assert_eq!(blocked, accel.occluded(shapes, &shadow));
}

#[test]
fn empty_and_single_primitive_scenes() {
    let accel = Accel::build(&[]);
    assert!(accel.intersect(&[], &Ray::new(Vec3::ZERO, Vec3::Z)).is_none());
    assert!(!accel.occluded(&[], &Ray::new(Vec3::ZERO, Vec3::Z)));
    let s = shape(
        ShapeGeometry::Sphere(Sphere { center: Vec3::new(0.0, 0.0, 5.0), radius: 1.0, rotation: Mat3::IDENTITY }),
        "s",
    );
    let shapes = [s];
    let accel = Accel::build(&shapes);
    let h = accel.intersect(&shapes, &Ray::new(Vec3::ZERO, Vec3::Z)).unwrap();
    assert!((h.t - 4.0).abs() < 1e-5);
    // from inside, the far side
    let h = accel.intersect(&shapes, &Ray::new(Vec3::new(0.0, 0.0, 5.0), Vec3::Z)).unwrap();
    assert!((h.t - 1.0).abs() < 1e-5);
    // non-finite rays hit nothing rather than misbehave
    assert!(accel.intersect(&shapes, &Ray::new(Vec3::new(f32::NAN, 0.0, 0.0), Vec3::Z)).is_none());
}

#[test]
fn degenerate_triangles_are_skipped() {
    let p = vec![Vec3::ZERO, Vec3::X, Vec3::X * 2.0, Vec3::ZERO, Vec3::X, Vec3::Y];
    let mesh = TriangleMesh::new(p, vec![], vec![], vec![[0, 1, 2], [3, 4, 5]], &Transform::IDENTITY, true).unwrap();
    let s = shape(ShapeGeometry::Mesh(mesh), "m");
    let shapes = [s];
    let accel = Accel::build(&shapes);
    assert_eq!(accel.primitive_count(), 1);
    let h = accel.intersect(&shapes, &Ray::new(Vec3::new(0.2, 0.2, 1.0), -Vec3::Z)).unwrap();
    assert_eq!(h.index, 1);
}

#[test]
fn flat_axis_aligned_geometry() {
    for n in [1usize, 2, 5, 40] {
        let mut p = Vec::new();
        let mut idx = Vec::new();
        for i in 0..n {
            let x = i as f32 * 2.0;
            p.extend([Vec3::new(x, 0.0, 0.0), Vec3::new(x + 1.0, 0.0, 0.0), Vec3::new(x, 1.0, 0.0)]);
            idx.push([3 * i as u32, 3 * i as u32 + 1, 3 * i as u32 + 2]);
        }
        let mesh = TriangleMesh::new(p, vec![], vec![], idx, &Transform::IDENTITY, true).unwrap();
        let s = shape(ShapeGeometry::Mesh(mesh), "m");
        let shapes = [s];
        let accel = Accel::build(&shapes);
        for i in 0..n {
            let r = Ray::new(Vec3::new(i as f32 * 2.0 + 0.2, 0.2, 1.0), -Vec3::Z);
            assert!(accel.intersect(&shapes, &r).is_some(), "n = {n}, triangle {i}");
        }
    }
}

/// Inputs that defeat the SAH: many coincident triangles (no split separates them) and
/// exponentially spaced ones (each SAH split peels off one), which must still give a correct
/// tree of bounded depth.
#[test]
fn pathological_inputs_stay_correct() {
    let mut p = Vec::new();
    let mut idx = Vec::new();
    for i in 0..2000u32 {
        p.extend([Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0)]);
        idx.push([3 * i, 3 * i + 1, 3 * i + 2]);
    }
    for i in 0..120u32 {
        let x = 1.3f32.powi(i as i32 - 40);
        let b = p.len() as u32;
        p.extend([Vec3::new(x, 2.0, 0.0), Vec3::new(x * 1.01, 2.0, 0.0), Vec3::new(x, 2.0 + x * 0.01, 0.0)]);
        idx.push([b, b + 1, b + 2]);
    }
    let mesh = TriangleMesh::new(p, vec![], vec![], idx, &Transform::IDENTITY, true).unwrap();
    let shapes = [shape(ShapeGeometry::Mesh(mesh), "m")];
    let accel = Accel::build(&shapes);
    assert_eq!(accel.primitive_count(), 2120);
    let mut rng = Pcg32::new(3, 3);
    for _ in 0..2000 {
        let o = Vec3::new(rng.next_f32() * 4.0 - 1.0, rng.next_f32() * 4.0 - 1.0, 2.0);
        let target = Vec3::new(rng.next_f32() * 2.0, rng.next_f32() * 3.0, 0.0);
        let ray = Ray::new(o, (target - o).normalize());
        let (a, b) = (accel.intersect(&shapes, &ray), accel.intersect_brute_force(&shapes, &ray));
        assert_eq!(a.map(|h| h.t), b.map(|h| h.t));
        assert_eq!(accel.occluded(&shapes, &ray), b.is_some());
    }
}

/// The random scene as one group placed by five transforms (rotations, non-uniform scales,
/// a shear) beside one shape of the top level: the two-level BVH agrees with testing every
/// primitive, and a hit's `t` is the world ray's (the group-space ray is not renormalised).
#[test]
fn instanced_bvh_matches_brute_force_and_world_distances() {
    let mut rng = Pcg32::new(7, 2);
    let mut shapes = random_scene(&mut rng);
    let n = shapes.len() as u32;
    shapes.push(shape(
        ShapeGeometry::Sphere(Sphere { center: Vec3::new(0.0, 30.0, 0.0), radius: 2.0, rotation: Mat3::IDENTITY }),
        "top",
    ));
    let placements: Vec<Mat4> = (0..5)
        .map(|i| {
            let shear = Mat4::from_cols_array(&[
                1.0, 0.0, 0.0, 0.0, 0.3, 1.0, 0.0, 0.0, 0.0, 0.2, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
            ]);
            Mat4::from_translation(Vec3::new(i as f32 * 25.0 - 50.0, 0.0, 0.0))
                * Mat4::from_rotation_y(i as f32)
                * shear
                * Mat4::from_scale(Vec3::new(1.0 + 0.3 * i as f32, 0.7, 1.2))
        })
        .collect();
    let inst = Instancing {
        groups: vec![(0..n).collect()],
        instances: placements
            .iter()
            .map(|m| Instance { to_world: Transform::new(*m).unwrap(), motion: None, group: 0 })
            .collect(),
    };
    let accel = Accel::build_instanced(&shapes, &inst);
    let group = Accel::build(&shapes[..n as usize]);
    // the top level: one sphere and five instances
    assert_eq!(accel.primitive_count(), 6);
    assert_eq!(accel.group_primitive_count(), 330);
    let mut hits = 0;
    for _ in 0..20_000 {
        let o = Vec3::new(rng.next_f32() * 140.0 - 70.0, rng.next_f32() * 40.0 - 10.0, rng.next_f32() * 20.0 - 10.0);
        let d = crate::math::warp::square_to_uniform_sphere(rng.next_vec2());
        let ray = Ray::new(o, d);
        if let Some((a, _)) = agrees_with_brute_force(&accel, &shapes, &ray) {
            // the ray mapped into group space meets the group's own BVH at the same t
            if let Some(i) = accel.instances().get(a.instance as usize) {
                let h = group.intersect(&shapes, &i.ray_to_local(&ray)).unwrap();
                assert!((h.t - a.t).abs() <= 1e-4 * a.t.max(1.0) && h.shape == a.shape, "{h:?} vs {a:?}");
            } else {
                assert_eq!(a.shape, n);
            }
            hits += 1;
        }
        paired_traversal_agrees(&accel, &shapes, &ray, &mut rng);
        if hits > 400 {
            break;
        }
    }
    assert!(hits > 400, "too few hits ({hits})");
}

/// A soup of triangles large enough for every path of the build (subtrees built in parallel and
/// joined, binning spread over threads, both partition schemes): the BVH agrees with testing
/// every triangle, closest-hit and any-hit.
#[test]
fn large_build_matches_brute_force() {
    let mut rng = Pcg32::new(5, 3);
    let count = 300_000u32;
    let mut positions = Vec::with_capacity(3 * count as usize);
    for _ in 0..count {
        let c = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 40.0 - 20.0;
        for _ in 0..3 {
            positions.push(c + (Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 0.5) * 0.6);
        }
    }
    let indices = (0..count).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect();
    let mesh = TriangleMesh::new(positions, vec![], vec![], indices, &Transform::IDENTITY, true).unwrap();
    let shapes = vec![shape(ShapeGeometry::Mesh(mesh), "soup")];
    let accel = Accel::build(&shapes);
    assert_eq!(accel.primitive_count(), count as usize);
    let mut hits = 0;
    for _ in 0..150 {
        let o = Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 60.0 - 30.0;
        let d = crate::math::warp::square_to_uniform_sphere(rng.next_vec2());
        let ray = Ray::new(o, d);
        hits += agrees_with_brute_force(&accel, &shapes, &ray).is_some() as u32;
    }
    assert!(hits > 50, "too few hits ({hits})");
}

/// A closed mesh: an octahedron whose faces are cut into `n²` triangles each, pushed out to
/// a bumpy sphere around `centre` (radius about `radius`), vertices shared between faces.
fn closed_mesh(n: u32, centre: Vec3, radius: f32, rng: &mut Pcg32) -> TriangleMesh {
    let corners = [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z];
    let faces = [[0, 1, 2], [1, 3, 2], [3, 4, 2], [4, 0, 2], [1, 0, 5], [3, 1, 5], [4, 3, 5], [0, 4, 5]];
    let mut positions: Vec<Vec3> = Vec::new();
    let mut index_of = std::collections::HashMap::new();
    let mut indices = Vec::new();
    // a vertex by its exact lattice position on the octahedron, so that faces share them
    let mut vertex = |p: Vec3, positions: &mut Vec<Vec3>| -> u32 {
        let key = ((p.x * n as f32).round() as i32, (p.y * n as f32).round() as i32, (p.z * n as f32).round() as i32);
        *index_of.entry(key).or_insert_with(|| {
            positions.push(centre + p.normalize() * radius * (1.0 + 0.2 * (rng.next_f32() - 0.5)));
            positions.len() as u32 - 1
        })
    };
    for [a, b, c] in faces {
        let (a, b, c) = (corners[a], corners[b], corners[c]);
        let at = |i: u32, j: u32| a + (b - a) * (i as f32 / n as f32) + (c - a) * (j as f32 / n as f32);
        for i in 0..n {
            for j in 0..n - i {
                let (p, q, r) = (at(i, j), at(i + 1, j), at(i, j + 1));
                let t = [vertex(p, &mut positions), vertex(q, &mut positions), vertex(r, &mut positions)];
                indices.push(t);
                if i + j + 1 < n {
                    let s = at(i + 1, j + 1);
                    indices.push([t[1], vertex(s, &mut positions), t[2]]);
                }
            }
        }
    }
    TriangleMesh::new(positions, vec![], vec![], indices, &Transform::IDENTITY, true).unwrap()
}

/// Watertightness: rays from inside a closed mesh aimed exactly at its vertices and at points
/// of its edges (where two or more triangles meet and each one's test alone may reject the
/// ray by rounding) always hit it, by the BVH's nearest-hit and any-hit tests and by brute
/// force.
#[test]
fn rays_through_shared_edges_and_vertices_never_miss() {
    let mut rng = Pcg32::new(17, 3);
    let mut misses = 0;
    let mut rays = 0;
    for (n, centre, radius) in
        [(6, Vec3::ZERO, 1.0), (9, Vec3::new(3.1, -7.3, 12.9), 0.37), (4, Vec3::splat(1e3), 50.0)]
    {
        let mesh = closed_mesh(n, centre, radius, &mut rng);
        let targets: Vec<Vec3> = {
            let mut t: Vec<Vec3> = mesh.positions.clone();
            for tri in mesh.indices.iter() {
                for k in 0..3 {
                    let (a, b) = (mesh.positions[tri[k] as usize], mesh.positions[tri[(k + 1) % 3] as usize]);
                    for _ in 0..4 {
                        t.push(a + (b - a) * rng.next_f32());
                    }
                }
            }
            t
        };
        let shapes = [shape(ShapeGeometry::Mesh(mesh), "closed")];
        let accel = Accel::build(&shapes);
        for target in targets {
            for _ in 0..2 {
                let o = centre + (Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 0.5) * (0.5 * radius);
                let ray = Ray::new(o, (target - o).normalize());
                rays += 1;
                let hit = accel.intersect(&shapes, &ray);
                let brute = accel.intersect_brute_force(&shapes, &ray);
                let any = accel.occluded(&shapes, &ray);
                if hit.is_none() || brute.is_none() || !any {
                    misses += 1;
                }
            }
        }
    }
    assert_eq!(misses, 0, "{misses} of {rays} rays through edges and vertices missed a closed mesh");
}
