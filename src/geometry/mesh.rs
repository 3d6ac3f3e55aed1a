use rayon::prelude::*;
use std::sync::OnceLock;

use crate::math::{Aabb, AliasTable, Transform, Vec2, Vec3, warp};
use crate::resources::{huge_vec, into_huge};

use super::PositionSample;

/// A hit triangle as the accelerator hands it to shading: its vertex indices and its edges
/// `v1 − v0`, `v2 − v0`, both copied beside the triangle in the BVH's leaves, so that shading
/// a hit reads only the vertex attributes (normals, uvs), which a traversal can prefetch as
/// soon as the triangle becomes its candidate. [`HitTriangle::NONE`] (all zero) for hits of
/// other shapes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HitTriangle {
    pub vertices: [u32; 3],
    pub edges: [Vec3; 2],
}

impl HitTriangle {
    /// No triangle: shading reads the face from the mesh.
    pub const NONE: HitTriangle = HitTriangle { vertices: [0; 3], edges: [Vec3::ZERO; 2] };
}

/// An indexed triangle mesh in world space, with optional per-vertex shading normals and
/// texture coordinates. Memory: 12 bytes per position, 12 per normal, 8 per uv, 12 per face,
/// plus, once the mesh is sampled by area (an emitter), an 8-byte alias-table entry per face.
#[derive(Clone, Debug, Default)]
pub struct TriangleMesh {
    pub positions: Vec<Vec3>,
    /// Per-vertex unit normals; empty for face normals.
    pub normals: Vec<Vec3>,
    /// Per-vertex texture coordinates; empty when the mesh has none.
    pub uvs: Vec<Vec2>,
    pub indices: Vec<[u32; 3]>,
    /// Named per-vertex and per-face values from the file (for `mesh_attribute` textures).
    pub attributes: Vec<crate::texture::MeshAttribute>,
    /// Faces by area, built the first time a point is sampled.
    area_dist: OnceLock<AliasTable>,
    area: f32,
}

/// Why a mesh could not be built.
#[derive(Clone, Debug, PartialEq)]
pub enum MeshError {
    IndexOutOfRange { face: usize, index: u32, vertices: usize },
    NonFiniteVertex { vertex: usize },
    AttributeCount { what: &'static str, got: usize, expected: usize },
}

impl std::fmt::Display for MeshError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MeshError::IndexOutOfRange { face, index, vertices } => {
                write!(f, "face {face} refers to vertex {index}, but the mesh has only {vertices} vertices")
            }
            MeshError::NonFiniteVertex { vertex } => {
                write!(f, "vertex {vertex} has a NaN or infinite coordinate")
            }
            MeshError::AttributeCount { what, got, expected } => {
                write!(f, "the mesh has {got} {what} for {expected} vertices")
            }
        }
    }
}

impl TriangleMesh {
    /// Builds a mesh from object-space data and moves it to world space with `to_world`.
    /// When `normals` is empty and `face_normals` is false, smooth vertex normals are computed
    /// (angle-weighted), as Mitsuba does; `face_normals` discards any vertex normals.
    /// Cost: O(vertices + faces), and for smooth normals O(faces × threads) index reads.
    pub fn new(
        positions: Vec<Vec3>,
        normals: Vec<Vec3>,
        uvs: Vec<Vec2>,
        indices: Vec<[u32; 3]>,
        to_world: &Transform,
        face_normals: bool,
    ) -> Result<TriangleMesh, MeshError> {
        let nv = positions.len();
        if let Some(v) = positions.iter().position(|p| !p.is_finite()) {
            return Err(MeshError::NonFiniteVertex { vertex: v });
        }
        for (face, tri) in indices.iter().enumerate() {
            for &index in tri {
                if index as usize >= nv {
                    return Err(MeshError::IndexOutOfRange { face, index, vertices: nv });
                }
            }
        }
        if !normals.is_empty() && normals.len() != nv {
            return Err(MeshError::AttributeCount { what: "normals", got: normals.len(), expected: nv });
        }
        if !uvs.is_empty() && uvs.len() != nv {
            return Err(MeshError::AttributeCount { what: "texture coordinates", got: uvs.len(), expected: nv });
        }
        // positions move to world space in place (shading a BVH hit reads the edges it carries,
        // not them); what shading reads at random after a hit (vertex normals and uvs, by the
        // indices the hit carries) is backed by huge pages when large, whoever made the mesh (a
        // file loader, the Python API, a test)
        let mut world = positions;
        world.par_iter_mut().for_each(|p| *p = to_world.point(*p));
        let uvs = into_huge(uvs);
        let mut mesh = TriangleMesh { positions: world, normals: Vec::new(), uvs, indices, ..Default::default() };
        if !face_normals {
            if normals.is_empty() {
                mesh.normals = mesh.smooth_normals();
            } else {
                mesh.normals = huge_vec(normals.len());
                mesh.normals.par_extend(normals.into_par_iter().map(|n| {
                    let w = to_world.normal(n).normalize_or_zero();
                    if w.is_finite() { w } else { Vec3::ZERO }
                }));
            }
            // a zero normal (degenerate input) falls back to the face normal at shading time
        }
        if mesh.uvs.iter().any(|uv| !uv.is_finite()) {
            mesh.uvs.iter_mut().for_each(|uv| {
                if !uv.is_finite() {
                    *uv = Vec2::ZERO
                }
            });
        }
        mesh.update_area();
        Ok(mesh)
    }

    fn update_area(&mut self) {
        self.area = (0..self.indices.len()).map(|i| self.triangle_area(i) as f64).sum::<f64>() as f32;
    }

    /// Builds the area distribution ahead of sampling (otherwise the first sample builds it).
    /// Cost: O(faces), once.
    pub fn prepare_sampling(&self) {
        self.area_dist.get_or_init(|| AliasTable::new((0..self.indices.len()).map(|i| self.triangle_area(i) as f64)));
    }

    /// Angle-weighted vertex normals (zero where every adjacent face is degenerate). The
    /// vertices are split into one range per thread, and each range's task goes through all
    /// faces in order and adds the corners that fall in its range: every vertex's sum is taken
    /// in face order, so the result does not depend on the thread count, and no temporaries
    /// are needed. Cost: O(faces × threads) index reads plus O(faces) corner weights (a face
    /// whose vertices lie in several ranges is weighed by each).
    fn smooth_normals(&self) -> Vec<Vec3> {
        let corners = |tri: &[u32; 3]| -> [Vec3; 3] {
            let p = tri.map(|i| self.positions[i as usize]);
            let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
            if n == Vec3::ZERO {
                return [Vec3::ZERO; 3];
            }
            std::array::from_fn(|k| {
                let a = (p[(k + 1) % 3] - p[k]).normalize_or_zero();
                let b = (p[(k + 2) % 3] - p[k]).normalize_or_zero();
                n * a.dot(b).clamp(-1.0, 1.0).acos()
            })
        };
        let nv = self.positions.len();
        let mut normals = huge_vec(nv);
        normals.par_extend((0..nv).into_par_iter().map(|_| Vec3::ZERO));
        let span = nv.div_ceil(rayon::current_num_threads().max(1)).max(1);
        normals.par_chunks_mut(span).enumerate().for_each(|(range, out)| {
            let first = range * span;
            let len = out.len();
            let mine = |v: u32| (v as usize).wrapping_sub(first) < len;
            for tri in self.indices.iter().filter(|tri| tri.iter().any(|&v| mine(v))) {
                for (w, &v) in corners(tri).iter().zip(tri) {
                    if mine(v) {
                        out[v as usize - first] += *w;
                    }
                }
            }
            out.iter_mut().for_each(|n| *n = n.normalize_or_zero());
        });
        normals
    }

    /// The vertices of face `i`.
    #[inline]
    pub fn triangle(&self, i: usize) -> [Vec3; 3] {
        self.indices[i].map(|v| self.positions[v as usize])
    }

    /// Area of face `i`.
    pub fn triangle_area(&self, i: usize) -> f32 {
        let [a, b, c] = self.triangle(i);
        let area = 0.5 * (b - a).cross(c - a).length();
        if area.is_finite() { area } else { 0.0 }
    }

    /// Total surface area.
    pub fn area(&self) -> f32 {
        self.area
    }

    /// Bounding box of all vertices that faces use.
    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for p in &self.positions {
            b.grow(*p);
        }
        b
    }

    /// Unit geometric normal of face `i` by its winding (zero when degenerate).
    #[inline]
    pub fn face_normal(&self, i: usize) -> Vec3 {
        let [a, b, c] = self.triangle(i);
        (b - a).cross(c - a).normalize_or_zero()
    }

    /// Shading normal, texture coordinates and the tangents ∂p/∂u, ∂p/∂v at barycentrics
    /// `(b1, b2)` of face `i`. Without texture coordinates, as in Mitsuba 3, `uv` is `(b1, b2)`
    /// and the tangents are the triangle's edges from its first vertex.
    pub fn shading(&self, i: usize, b1: f32, b2: f32) -> (Vec3, Vec2, Vec3, Vec3) {
        let (_, ns, uv, dpdu, dpdv) = self.shading_of(&self.hit_triangle(i), b1, b2);
        (ns, uv, dpdu, dpdv)
    }

    /// Face `i` as a hit record carries it. Cost: reads its indices and positions.
    pub fn hit_triangle(&self, i: usize) -> HitTriangle {
        let [a, b, c] = self.triangle(i);
        HitTriangle { vertices: self.indices[i], edges: [b - a, c - a] }
    }

    /// The unit geometric normal (by the winding, zero when degenerate), then what
    /// [`TriangleMesh::shading`] gives, of the face `tri` describes (which must be one of this
    /// mesh's, as [`TriangleMesh::hit_triangle`] gives it): reads only its vertex normals and
    /// uvs, where the mesh has them.
    #[inline]
    pub fn shading_of(&self, tri: &HitTriangle, b1: f32, b2: f32) -> (Vec3, Vec3, Vec2, Vec3, Vec3) {
        let [dp1, dp2] = tri.edges;
        let b0 = 1.0 - b1 - b2;
        let ng = dp1.cross(dp2).normalize_or_zero();
        if self.normals.is_empty() && self.uvs.is_empty() {
            return (ng, ng, Vec2::new(b1, b2), dp1, dp2);
        }
        let idx = tri.vertices.map(|v| v as usize);
        let n = self.interpolated_normal(idx, [b0, b1, b2]).unwrap_or(ng);
        let (uv, dpdu, dpdv) = if self.uvs.is_empty() {
            (Vec2::new(b1, b2), dp1, dp2)
        } else {
            let t = idx.map(|v| self.uvs[v]);
            let uv = t[0] * b0 + t[1] * b1 + t[2] * b2;
            let (du1, du2) = (t[1] - t[0], t[2] - t[0]);
            let det = du1.x * du2.y - du1.y * du2.x;
            if det.abs() > 1e-12 {
                let (dpdu, dpdv) = ((dp1 * du2.y - dp2 * du1.y) / det, (dp2 * du1.x - dp1 * du2.x) / det);
                let ok = |v: Vec3| if v.is_finite() { v } else { Vec3::ZERO };
                (uv, ok(dpdu), ok(dpdv))
            } else {
                (uv, dp1, dp2)
            }
        };
        (ng, n, uv, dpdu, dpdv)
    }

    /// The unit interpolation of the vertex normals of the face with vertices `idx` at the
    /// barycentrics `b`; `None` for a mesh without normals or where they cancel.
    #[inline(always)]
    fn interpolated_normal(&self, idx: [usize; 3], b: [f32; 3]) -> Option<Vec3> {
        if self.normals.is_empty() {
            return None;
        }
        let s = self.normals[idx[0]] * b[0] + self.normals[idx[1]] * b[1] + self.normals[idx[2]] * b[2];
        let s = s.normalize_or_zero();
        (s != Vec3::ZERO).then_some(s)
    }

    /// Asks the caches for the vertex attributes that shading `tri` reads. Never faults.
    #[inline(always)]
    pub fn prefetch_attributes(&self, tri: &HitTriangle) {
        for &v in &tri.vertices {
            crate::resources::prefetch(self.normals.get(v as usize));
            crate::resources::prefetch(self.uvs.get(v as usize));
        }
    }

    /// Uniform point on the surface: one face by area (exactly, for any number of faces, from
    /// the 64-bit `u_face`), then a uniform point on it. Cost: O(1).
    pub fn sample_position(&self, u: Vec2, u_face: u64) -> PositionSample {
        self.sample_position_with(u, u_face, true)
    }

    /// [`TriangleMesh::sample_position`], with the point's texture coordinates only `with_uv`
    /// (zero otherwise): what a light sample of an untextured emitter needs. Cost: O(1), one
    /// read of the face's vertices (and normals), no tangents.
    pub fn sample_position_with(&self, u: Vec2, u_face: u64, with_uv: bool) -> PositionSample {
        self.prepare_sampling();
        let i = self.area_dist.get().map(|d| d.sample(u_face)).unwrap_or(0);
        let b = warp::square_to_uniform_triangle(u);
        let [a, bb, c] = self.triangle(i);
        let p = a * (1.0 - b.x - b.y) + bb * b.x + c * b.y;
        let tri = HitTriangle { vertices: self.indices[i], edges: [bb - a, c - a] };
        let (n, uv) = self.normal_and_uv(&tri, b.x, b.y, with_uv);
        PositionSample { p, n, uv, pdf: if self.area > 0.0 { 1.0 / self.area } else { 0.0 } }
    }

    /// The shading normal and (`with_uv`; zero otherwise) texture coordinates that
    /// [`TriangleMesh::shading_of`] gives, without its tangents.
    #[inline]
    fn normal_and_uv(&self, tri: &HitTriangle, b1: f32, b2: f32, with_uv: bool) -> (Vec3, Vec2) {
        let [dp1, dp2] = tri.edges;
        let b0 = 1.0 - b1 - b2;
        let idx = tri.vertices.map(|v| v as usize);
        let n = self.interpolated_normal(idx, [b0, b1, b2]).unwrap_or_else(|| dp1.cross(dp2).normalize_or_zero());
        let uv = match (with_uv, self.uvs.is_empty()) {
            (false, _) => Vec2::ZERO,
            (true, true) => Vec2::new(b1, b2),
            (true, false) => {
                let t = idx.map(|v| self.uvs[v]);
                t[0] * b0 + t[1] * b1 + t[2] * b2
            }
        };
        (n, uv)
    }

    /// A rectangle `[-1,1]²` in the plane z = 0 with normal +z (Mitsuba's `rectangle`).
    pub fn rectangle(to_world: &Transform) -> TriangleMesh {
        let p = vec![
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(-1.0, 1.0, 0.0),
        ];
        let uv = vec![Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(1.0, 1.0), Vec2::new(0.0, 1.0)];
        let n = vec![Vec3::Z; 4];
        let idx = oriented(vec![[0, 1, 2], [0, 2, 3]], to_world);
        TriangleMesh::new(p, n, uv, idx, to_world, false).expect("built-in rectangle is valid")
    }

    /// The cube `[-1,1]³` with one flat-shaded quad per face (Mitsuba's `cube`).
    pub fn cube(to_world: &Transform) -> TriangleMesh {
        // Mitsuba 3's cube vertex for vertex (as its `cube` plugin lists them), so that
        // textures land on the faces as they do there: per face four corners with their uvs
        // and the face's outward normal
        const FACES: [([[f32; 3]; 4], [f32; 3]); 6] = [
            ([[1., -1., -1.], [1., -1., 1.], [-1., -1., 1.], [-1., -1., -1.]], [0., -1., 0.]),
            ([[1., 1., -1.], [-1., 1., -1.], [-1., 1., 1.], [1., 1., 1.]], [0., 1., 0.]),
            ([[1., -1., -1.], [1., 1., -1.], [1., 1., 1.], [1., -1., 1.]], [1., 0., 0.]),
            ([[1., -1., 1.], [1., 1., 1.], [-1., 1., 1.], [-1., -1., 1.]], [0., 0., 1.]),
            ([[-1., -1., 1.], [-1., 1., 1.], [-1., 1., -1.], [-1., -1., -1.]], [-1., 0., 0.]),
            ([[1., 1., -1.], [1., -1., -1.], [-1., -1., -1.], [-1., 1., -1.]], [0., 0., -1.]),
        ];
        const UV: [[f32; 2]; 4] = [[0., 1.], [1., 1.], [1., 0.], [0., 0.]];
        let mut p = Vec::with_capacity(24);
        let mut n = Vec::with_capacity(24);
        let mut uv = Vec::with_capacity(24);
        let mut idx = Vec::with_capacity(12);
        for (corners, normal) in FACES {
            let base = p.len() as u32;
            for (c, t) in corners.iter().zip(UV) {
                p.push(Vec3::from_array(*c));
                n.push(Vec3::from_array(normal));
                uv.push(Vec2::from_array(t));
            }
            idx.push([base, base + 1, base + 2]);
            idx.push([base + 3, base, base + 2]);
        }
        let idx = oriented(idx, to_world);
        TriangleMesh::new(p, n, uv, idx, to_world, false).expect("built-in cube is valid")
    }
}

/// Reverses the winding when `to_world` mirrors, so that a built-in shape's winding normal keeps
/// agreeing with its transformed normal.
fn oriented(mut idx: Vec<[u32; 3]>, to_world: &Transform) -> Vec<[u32; 3]> {
    if to_world.det3() < 0.0 {
        for t in &mut idx {
            t.swap(1, 2);
        }
    }
    idx
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Mat4;

    #[test]
    fn rectangle_and_cube_match_mitsuba() {
        let t = Transform::new(Mat4::from_scale(Vec3::new(2.0, 3.0, 1.0))).unwrap();
        let r = TriangleMesh::rectangle(&t);
        assert!((r.area() - 24.0).abs() < 1e-4);
        assert!((r.face_normal(0) - Vec3::Z).length() < 1e-6);
        let c = TriangleMesh::cube(&Transform::IDENTITY);
        assert!((c.area() - 24.0).abs() < 1e-4);
        // every face's winding normal points outwards
        for i in 0..12 {
            let [a, b, cc] = c.triangle(i);
            let centre = (a + b + cc) / 3.0;
            assert!(c.face_normal(i).dot(centre) > 0.0, "face {i}");
        }
        // Mitsuba 3's layout: the −y face's first corner (1, −1, −1) has uv (0, 1), the +z
        // face's third corner (−1, 1, 1) has uv (1, 0)
        assert_eq!((c.positions[0], c.uvs[0]), (Vec3::new(1.0, -1.0, -1.0), Vec2::new(0.0, 1.0)));
        assert_eq!((c.positions[14], c.uvs[14]), (Vec3::new(-1.0, 1.0, 1.0), Vec2::new(1.0, 0.0)));
        let mirrored = Transform::new(Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0))).unwrap();
        let c = TriangleMesh::cube(&mirrored);
        for i in 0..12 {
            let [a, b, cc] = c.triangle(i);
            let centre = (a + b + cc) / 3.0;
            assert!(c.face_normal(i).dot(centre) > 0.0, "mirrored face {i}");
        }
    }

    /// Angle-weighted vertex normals summed one face after another, corner by corner: what
    /// [`TriangleMesh::smooth_normals`] must equal bit for bit.
    fn face_by_face_normals(positions: &[Vec3], indices: &[[u32; 3]]) -> Vec<Vec3> {
        let mut sums = vec![Vec3::ZERO; positions.len()];
        for tri in indices {
            let p = tri.map(|i| positions[i as usize]);
            let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
            if n == Vec3::ZERO {
                continue;
            }
            for k in 0..3 {
                let a = (p[(k + 1) % 3] - p[k]).normalize_or_zero();
                let b = (p[(k + 2) % 3] - p[k]).normalize_or_zero();
                sums[tri[k] as usize] += n * a.dot(b).clamp(-1.0, 1.0).acos();
            }
        }
        sums.iter().map(|n| n.normalize_or_zero()).collect()
    }

    /// Smooth normals of a UV sphere whose vertices are numbered in random order (so that
    /// faces straddle the per-thread vertex ranges): at every thread count, bit for bit the
    /// angle-weighted sums taken one face after another, and close to the sphere's normals.
    #[test]
    fn smooth_normals_are_angle_weighted_sums_at_any_thread_count() {
        let (cols, rows) = (24u32, 12u32);
        let mut order: Vec<u32> = (0..cols * (rows + 1)).collect();
        let mut rng = crate::sampler::Pcg32::new(5, 1);
        for i in (1..order.len()).rev() {
            order.swap(i, (rng.next_u32() as usize) % (i + 1));
        }
        let mut positions = vec![Vec3::ZERO; order.len()];
        for j in 0..=rows {
            for i in 0..cols {
                let (theta, phi) =
                    (std::f32::consts::PI * j as f32 / rows as f32, std::f32::consts::TAU * i as f32 / cols as f32);
                positions[order[(j * cols + i) as usize] as usize] =
                    Vec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin());
            }
        }
        let v = |j: u32, i: u32| order[(j * cols + i % cols) as usize];
        let mut indices = Vec::new();
        for j in 0..rows {
            for i in 0..cols {
                indices.push([v(j, i), v(j, i + 1), v(j + 1, i)]);
                indices.push([v(j, i + 1), v(j + 1, i + 1), v(j + 1, i)]);
            }
        }
        let mesh =
            TriangleMesh::new(positions.clone(), vec![], vec![], indices.clone(), &Transform::IDENTITY, false).unwrap();
        let expected = face_by_face_normals(&positions, &indices);
        for threads in [1, 2, 3, 7] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let normals = pool.install(|| mesh.smooth_normals());
            assert_eq!(normals, expected, "{threads} threads");
        }
        for (p, n) in positions.iter().zip(&mesh.normals) {
            // the poles' copies of one point each see a fan of slivers
            if p.y.abs() < 0.99 {
                assert!(n.dot(*p) > 0.995, "{p} {n}");
            }
        }
    }

    #[test]
    fn bad_indices_are_reported() {
        let e = TriangleMesh::new(vec![Vec3::ZERO; 3], vec![], vec![], vec![[0, 1, 3]], &Transform::IDENTITY, false);
        assert_eq!(e.unwrap_err(), MeshError::IndexOutOfRange { face: 0, index: 3, vertices: 3 });
        let e = TriangleMesh::new(
            vec![Vec3::ZERO, Vec3::X, Vec3::new(f32::NAN, 0.0, 0.0)],
            vec![],
            vec![],
            vec![[0, 1, 2]],
            &Transform::IDENTITY,
            false,
        );
        assert_eq!(e.unwrap_err(), MeshError::NonFiniteVertex { vertex: 2 });
    }

    /// Angle-weighted vertex normals of a bumpy grid of more faces than one parallel chunk
    /// equal, bit for bit, those summed one face at a time in face order.
    #[test]
    fn parallel_vertex_normals_equal_sequential_ones() {
        let n = 190u32;
        let mut p = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let (x, y) = (i as f32 / n as f32, j as f32 / n as f32);
                p.push(Vec3::new(x, y, 0.1 * (17.0 * x).sin() * (11.0 * y).cos()));
            }
        }
        let mut idx = Vec::new();
        for j in 0..n - 1 {
            for i in 0..n - 1 {
                let (a, b, c, d) = (j * n + i, j * n + i + 1, (j + 1) * n + i, (j + 1) * n + i + 1);
                idx.push([a, b, d]);
                idx.push([a, d, c]);
            }
        }
        // one degenerate face, which must add nothing
        idx.push([0, 0, 1]);
        let mesh = TriangleMesh::new(p.clone(), vec![], vec![], idx.clone(), &Transform::IDENTITY, false).unwrap();
        assert_eq!(mesh.normals, face_by_face_normals(&p, &idx));
    }
}
