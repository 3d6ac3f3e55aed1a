use super::*;
use proptest::prelude::*;

fn brute_knn(points: &[Vec3], q: Vec3, k: usize, r: f32) -> Vec<f32> {
    let mut d: Vec<f32> = points.iter().map(|p| (*p - q).length_squared()).filter(|&d| d <= r * r).collect();
    d.sort_by(f32::total_cmp);
    d.truncate(k);
    d
}

fn tree_knn(tree: &KdTree, q: Vec3, k: usize, r: f32) -> Vec<f32> {
    let mut out = KnnResult::new();
    tree.knn(q, k, r, &mut out);
    let mut d: Vec<f32> = out.iter().map(|(_, d)| d).collect();
    d.sort_by(f32::total_cmp);
    d
}

fn check(points: &[Vec3], queries: &[Vec3], k: usize, r: f32) {
    let (tree, perm) = KdTree::build(points);
    assert_eq!(tree.len(), points.len());
    // the permutation is a permutation and positions follow it
    let mut seen = vec![false; points.len()];
    for (i, &p) in perm.iter().enumerate() {
        assert!(!seen[p as usize]);
        seen[p as usize] = true;
        assert_eq!(tree.point(i), points[p as usize]);
    }
    for &q in queries {
        assert_eq!(tree_knn(&tree, q, k, r), brute_knn(points, q, k, r), "knn k={k} r={r} q={q:?}");
        let mut within = Vec::new();
        tree.within(q, r, |i, d| {
            assert!((tree.point(i) - q).length_squared() == d);
            within.push(d)
        });
        within.sort_by(f32::total_cmp);
        assert_eq!(within, brute_knn(points, q, usize::MAX, r));
        let nearest = tree.nearest_filtered(q, r, |_| true).map(|(_, d)| d);
        assert_eq!(nearest, brute_knn(points, q, 1, r).first().copied());
    }
}

fn vec3() -> impl Strategy<Value = Vec3> {
    (-10.0f32..10.0, -10.0f32..10.0, -10.0f32..10.0).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn matches_brute_force(points in prop::collection::vec(vec3(), 0..600), queries in prop::collection::vec(vec3(), 1..8), k in 1usize..40, r in 0.1f32..30.0) {
        check(&points, &queries, k, r);
    }

    #[test]
    fn clustered_points(centers in prop::collection::vec(vec3(), 1..5), n in 1usize..2000, k in 1usize..100) {
        // photons cluster on surfaces: points on a few planes through random centres
        let mut rng = crate::sampler::Pcg32::new(n as u64, 1);
        let points: Vec<Vec3> = (0..n).map(|i| {
            let c = centers[i % centers.len()];
            let axis = i % 3;
            let mut p = c + Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - 1.0;
            p[axis] = c[axis];
            p
        }).collect();
        let queries: Vec<Vec3> = centers.iter().map(|c| *c + Vec3::splat(0.1)).collect();
        check(&points, &queries, k, 1.5);
    }
}

#[test]
fn degenerate_inputs() {
    // n = 0, 1, 2
    check(&[], &[Vec3::ZERO], 5, 1.0);
    check(&[Vec3::ONE], &[Vec3::ZERO, Vec3::ONE], 5, 2.0);
    check(&[Vec3::ONE, -Vec3::ONE], &[Vec3::ZERO, Vec3::ONE], 1, 5.0);
    // all duplicates
    let dup = vec![Vec3::new(1.0, 2.0, 3.0); 1000];
    check(&dup, &[Vec3::new(1.0, 2.0, 3.0), Vec3::ZERO], 50, 5.0);
    // all on one plane, and on one line
    let plane: Vec<Vec3> = (0..3000).map(|i| Vec3::new((i % 61) as f32 * 0.1, 0.0, (i / 61) as f32 * 0.1)).collect();
    check(&plane, &[Vec3::new(1.0, 0.0, 1.0), Vec3::new(3.0, 0.5, 2.0)], 37, 1.0);
    let line: Vec<Vec3> = (0..500).map(|i| Vec3::new(i as f32 * 0.01, 0.0, 0.0)).collect();
    check(&line, &[Vec3::new(2.5, 0.0, 0.0)], 20, 0.5);
}

#[test]
fn filters_apply_during_search() {
    let points: Vec<Vec3> = (0..1000).map(|i| Vec3::new(i as f32 * 0.01, 0.0, 0.0)).collect();
    let (tree, perm) = KdTree::build(&points);
    let mut out = KnnResult::new();
    // only even input indices are acceptable: still finds k of them
    tree.knn_filtered(Vec3::new(5.0, 0.0, 0.0), 10, 10.0, &mut out, |i| perm[i] % 2 == 0);
    assert_eq!(out.len(), 10);
    assert!(out.iter().all(|(i, _)| perm[i] % 2 == 0));
    assert!(out.radius2 < 0.2 * 0.2 + 1e-6);
}

#[test]
fn nan_points_are_never_found() {
    let mut points: Vec<Vec3> = (0..100).map(|i| Vec3::new(i as f32, 0.0, 0.0)).collect();
    points.push(Vec3::new(f32::NAN, 0.0, 0.0));
    let (tree, _) = KdTree::build(&points);
    let mut out = KnnResult::new();
    tree.knn(Vec3::new(50.0, 0.0, 0.0), 200, 1e6, &mut out);
    assert_eq!(out.len(), 100);
}

/// The segment query finds exactly the points a brute-force scan finds, for segments in
/// every direction (axis-parallel ones included), short and long.
#[test]
fn along_segment_matches_brute_force() {
    let mut s = crate::sampler::Sampler::new(crate::sampler::SamplerKind::Independent, 17);
    s.start(0, 0);
    let pts: Vec<Vec3> = (0..5000).map(|_| Vec3::new(s.next_1d(), s.next_1d() * 2.0, s.next_1d()) * 3.0).collect();
    let (tree, perm) = KdTree::build(&pts);
    for q in 0..200 {
        let o = Vec3::new(s.next_1d(), s.next_1d(), s.next_1d()) * 4.0 - Vec3::splat(0.5);
        let d = if q % 10 == 0 {
            Vec3::X
        } else {
            let v = Vec3::new(s.next_1d() - 0.5, s.next_1d() - 0.5, s.next_1d() - 0.5);
            v.normalize()
        };
        let (t0, t1, r) = (s.next_1d() * 0.5, 0.5 + s.next_1d() * 4.0, 0.05 + 0.3 * s.next_1d());
        let mut found: Vec<u32> = Vec::new();
        tree.along_segment(o, d, t0, t1, r, |i, t, d2| {
            assert!(t >= t0 && t <= t1 && d2 <= r * r);
            found.push(perm[i]);
        });
        found.sort_unstable();
        let mut want: Vec<u32> = (0..pts.len() as u32)
            .filter(|&i| {
                let v = pts[i as usize] - o;
                let t = v.dot(d);
                t >= t0 && t <= t1 && (v - d * t).length_squared() <= r * r
            })
            .collect();
        want.sort_unstable();
        assert_eq!(found, want, "segment {q}");
    }
}
