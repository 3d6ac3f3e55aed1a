//! A photon map: photon records in kd-tree order, and the radiance estimate
//! `L ≈ Σ f_r · ΔΦ · w / (π r²)` over the nearest photons, with kernel filters and the
//! normal-agreement test that keeps photons of other surfaces out of corners and edges.

use super::record::NORMAL_TOLERANCE;
use super::{KdTree, KnnResult, Photon};
use crate::math::{Frame, PI, Rgb, Vec3};

/// Weighting of photons by their distance within the search radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum KernelFilter {
    /// Every photon counts fully (the plain estimate).
    None,
    /// Jensen's cone filter `w = 1 − d/(k·r)`, normalised by `1 − 2/(3k)`.
    Cone { k: f32 },
    /// Jensen's Gaussian filter with α = 0.918, β = 1.953 (normalised over the disk).
    Gaussian,
    /// The Epanechnikov kernel `w = 2 (1 − d²/r²)`.
    Epanechnikov,
}

impl KernelFilter {
    /// `∫₀ᵘ w(t) t dt` for the normalised kernel on the unit disc (`1/2` at `u = 1`): a disc
    /// cut at radius `u·r` keeps `2·F(u)` of the kernel's mass.
    #[inline]
    pub fn partial_mass(&self, u: f32) -> f32 {
        let u = u.clamp(0.0, 1.0);
        match *self {
            KernelFilter::None => 0.5 * u * u,
            KernelFilter::Cone { k } => (0.5 * u * u - u * u * u / (3.0 * k)) / (1.0 - 2.0 / (3.0 * k)),
            KernelFilter::Gaussian => {
                const ALPHA: f32 = 0.918;
                const BETA: f32 = 1.953;
                const MEAN: f32 = 0.531_155;
                let e = 1.0 - (-BETA).exp();
                // ∫ t (1 − (1 − exp(−β t²/2))/e) dt = t²/2 − (t²/2 − (1 − exp(−β t²/2))/β)/e
                let g = 0.5 * u * u - (0.5 * u * u - (1.0 - (-BETA * u * u / 2.0).exp()) / BETA) / e;
                ALPHA * g / MEAN
            }
            KernelFilter::Epanechnikov => 2.0 * (0.5 * u * u - 0.25 * u * u * u * u),
        }
    }

    /// Weight of a photon at squared distance `d2` in a search of squared radius `r2`, such
    /// that `Σ w · ΔΦ / (π r²)` estimates flux density.
    #[inline]
    pub fn weight(&self, d2: f32, r2: f32) -> f32 {
        match *self {
            KernelFilter::None => 1.0,
            KernelFilter::Cone { k } => (1.0 - (d2 / r2).sqrt() / k).max(0.0) / (1.0 - 2.0 / (3.0 * k)),
            KernelFilter::Gaussian => {
                // Jensen's form with Pavicic's α and β; as printed its mean over the disk is
                // α·(1 − (1 − (2/β)(1 − e^(−β/2)))/(1 − e^(−β))) ≈ 0.531, so divide by that to
                // keep Σ w ΔΦ / (π r²) an unbiased flux density
                const ALPHA: f32 = 0.918;
                const BETA: f32 = 1.953;
                const MEAN: f32 = 0.531_155;
                ALPHA * (1.0 - (1.0 - (-BETA * d2 / (2.0 * r2)).exp()) / (1.0 - (-BETA).exp())) / MEAN
            }
            KernelFilter::Epanechnikov => 2.0 * (1.0 - d2 / r2).max(0.0),
        }
    }
}

/// What a radiance-estimate lookup may use.
#[derive(Clone, Copy, Debug)]
pub struct Lookup {
    /// Photons wanted.
    pub k: usize,
    /// Largest search radius.
    pub r_max: f32,
    pub filter: KernelFilter,
    /// Photons of other shapes whose surface normal makes a cosine below this with the query
    /// normal are ignored (they lie on another surface: the far wall of a corner), as are
    /// photons that arrived from behind the query surface. Photons of the query's own shape
    /// need only face the same side: a curved surface turns its normals within the disc (on a
    /// sphere of radius R the ball of radius r ≤ 2R holds exactly π r² of it, Archimedes'
    /// theorem, all of which must count). −1 turns both tests off.
    pub normal_threshold: f32,
    /// Only photons of light-path depth in `min_depth..=max_depth` count.
    pub min_depth: u32,
    pub max_depth: u32,
    /// The query point's shape (`u32::MAX`: unknown, the normal test applies to every photon).
    pub shape: u32,
}

impl Lookup {
    /// True when photons of other surfaces are excluded (and discs cut by edges corrected).
    #[inline]
    pub fn excludes(&self) -> bool {
        self.normal_threshold > -1.0
    }

    /// Whether photon `ph` counts for a query with unit normal `n` (facing the viewer): its
    /// depth is allowed, and (unless exclusion is off) it arrived from `n`'s side and lies on
    /// the query's shape facing the same side, or on a surface whose normal agrees with `n`.
    #[inline]
    pub fn accepts(&self, ph: &Photon, n: Vec3) -> bool {
        let d = ph.depth();
        if d < self.min_depth || d > self.max_depth {
            return false;
        }
        if !self.excludes() {
            return true;
        }
        if ph.direction_unnormalised().dot(n) <= 0.0 {
            return false;
        }
        self.same_surface(ph.normal_unnormalised(), ph.shape(), n)
    }

    /// Whether a point of surface `shape` with normal `m` (not necessarily unit, facing the
    /// side its light came from) belongs with a query of unit normal `n`: of the query's own
    /// surface and facing the same side, or of a surface whose normal agrees with `n` within
    /// the threshold (always, when exclusion is off). The photons of the surfaces it refuses
    /// are the ones that mark an edge in the disc.
    #[inline]
    pub fn same_surface(&self, m: Vec3, shape: u32, n: Vec3) -> bool {
        if !self.excludes() {
            return true;
        }
        let c = m.dot(n);
        if self.shape != u32::MAX && shape == self.shape {
            // facing the same side, by more than a stored normal's error: a box is one shape
            // whose faces meet at right angles
            return c > NORMAL_TOLERANCE * m.length();
        }
        // cos(normal, n) ≥ t without normalising: compare c and c² against t·|m|
        let t = self.normal_threshold;
        if t >= 0.0 {
            c >= 0.0 && c * c >= t * t * m.length_squared()
        } else {
            c >= 0.0 || c * c <= t * t * m.length_squared()
        }
    }
}

/// Most sectors of the disc examined for truncation by an edge.
const SECTORS: usize = 16;
/// Odds of taking an uncut sector for a cut one.
const FALSE_CUT_ODDS: f64 = 1e-3;

/// Photons in kd-tree order.
#[derive(Clone, Debug, Default)]
pub struct PhotonMap {
    tree: KdTree,
    photons: Vec<Photon>,
}

impl PhotonMap {
    /// Builds the map (and its kd-tree) from photons in any order. Cost: O(n log n).
    pub fn new(photons: Vec<Photon>) -> PhotonMap {
        let positions: Vec<Vec3> = photons.iter().map(|p| p.position()).collect();
        let (tree, perm) = KdTree::build(&positions);
        let photons = perm.iter().map(|&i| photons[i as usize]).collect();
        PhotonMap { tree, photons }
    }

    /// Number of photons.
    pub fn len(&self) -> usize {
        self.photons.len()
    }

    /// Appends the map exactly, tree included (38 bytes a photon), so that another machine
    /// has it without tracing or building it.
    pub(crate) fn encode(&self, b: &mut Vec<u8>) {
        self.tree.encode(b);
        for p in &self.photons {
            p.encode(b);
        }
    }

    /// Reads a map [`PhotonMap::encode`] wrote.
    pub(crate) fn decode(r: &mut crate::wire::Reader) -> Result<PhotonMap, String> {
        let tree = KdTree::decode(r)?;
        if tree.len() > r.left() / Photon::ENCODED {
            return Err("photon map cut short".into());
        }
        let photons = (0..tree.len()).map(|_| Photon::decode(r)).collect::<Result<_, _>>()?;
        Ok(PhotonMap { tree, photons })
    }

    /// True when the map holds no photon.
    pub fn is_empty(&self) -> bool {
        self.photons.is_empty()
    }

    /// The photons, in tree order.
    pub fn photons(&self) -> &[Photon] {
        &self.photons
    }

    /// The kd-tree over the photon positions.
    pub fn tree(&self) -> &KdTree {
        &self.tree
    }

    /// Bytes used: 28-byte records plus the tree (12 bytes of positions per photon, stored
    /// structure-of-arrays for vectorised leaf scans, and the split planes).
    pub fn memory(&self) -> usize {
        self.photons.len() * std::mem::size_of::<Photon>() + self.tree.memory()
    }

    /// Finds the photons for an estimate at `p` with unit normal `n` (on the viewer's side):
    /// the `k` nearest within `r_max` whose normal agrees with `n`, that arrived from `n`'s
    /// side, and whose depth is allowed. Returns the squared radius of the estimate.
    ///
    /// When `k` photons are found, the radius is the distance of the farthest, which the
    /// estimates then leave out: the other `k − 1` are uniform in the disc, which makes
    /// `Σ/(π r²)` unbiased for a uniform density (counting the boundary photon too, as Jensen
    /// does, overestimates by `k/(k − 1)`).
    #[inline]
    pub fn gather(&self, p: Vec3, n: Vec3, lookup: &Lookup, buf: &mut KnnResult) -> f32 {
        let photons = &self.photons;
        self.tree.knn_filtered(p, lookup.k, lookup.r_max, buf, |i| lookup.accepts(&photons[i], n));
        buf.radius2
    }

    /// The kernel's mass over the part of the search disc (radius² `r2`, in the tangent plane
    /// of `n`) that lies on the surface: `π r²` for an interior point. A disc that reaches over
    /// an edge of the surface holds photons only on the surface's side; in each of
    /// [`SECTORS`] angular sectors, the farthest photon tells how far the surface extends
    /// (corrected for the expected gap of `n` uniform points), and a sector clearly shorter than
    /// the radius is cut where the geometry says so: "clearly" meaning that `n` uniform points of
    /// an uncut sector would all lie that close with odds below [`FALSE_CUT_ODDS`] (`m^(2n)`),
    /// and the geometry being `edge(direction, r)`, the distance along the tangent direction to
    /// a surface that blocks the disc (a wall meeting a floor), or `None`. Photon statistics
    /// alone would mistake a caustic's focus or a shadow's boundary for an edge. Small lookups
    /// use fewer sectors (16 from 96 photons, 8 from 40, none below). Only when photons of
    /// other surfaces are excluded; the plain estimate keeps `π r²`.
    pub(crate) fn estimate_area(
        &self,
        p: Vec3,
        n: Vec3,
        lookup: &Lookup,
        buf: &KnnResult,
        r2: f32,
        edge: &EdgeProbe,
    ) -> f32 {
        let sectors = if lookup.k >= 96 {
            16
        } else if lookup.k >= 40 {
            8
        } else {
            0
        };
        if !lookup.excludes() || sectors == 0 {
            return PI * r2;
        }
        let shift = if sectors == 16 { 0 } else { 1 };
        let frame = Frame::from_z(n);
        let mut extent2 = [0.0f32; SECTORS];
        let mut count = [0u32; SECTORS];
        for (i, _) in buf.iter() {
            let v = self.photons[i].position() - p;
            let (x, y) = (v.dot(frame.x), v.dot(frame.y));
            // 22.5° sectors: the octant from the signs and the larger of |x|, |y|, then which
            // half of the octant (tan 22.5° ≈ 0.4142)
            let (ax, ay) = (x.abs(), y.abs());
            let (lo, hi) = if ax < ay { (ax, ay) } else { (ay, ax) };
            let s = ((usize::from(x < 0.0) << 3)
                | (usize::from(y < 0.0) << 2)
                | (usize::from(ax < ay) << 1)
                | usize::from(lo > 0.414_213_57 * hi))
                >> shift;
            extent2[s] = extent2[s].max(x * x + y * y);
            count[s] += 1;
        }
        let r = r2.sqrt();
        let mut mass = 0.0;
        for s in 0..sectors {
            let m = if count[s] == 0 { 0.0 } else { extent2[s].sqrt() / r };
            let cut_below = if count[s] == 0 { 1.0 } else { FALSE_CUT_ODDS.powf(1.0 / (2.0 * count[s] as f64)) as f32 };
            let u = if m >= cut_below {
                1.0
            } else {
                match edge(sector_direction(&frame, s, sectors), r) {
                    Some(d) => (d / r).clamp(0.0, 1.0),
                    None => 1.0,
                }
            };
            mass += lookup.filter.partial_mass(u);
        }
        // each sector spans 2π/sectors; a full disc gives sectors · ½ · 2π/sectors · r² = π r²
        (2.0 * PI / sectors as f32) * r2 * mass
    }

    /// Reflected radiance at `p` (unit normal `n` facing the viewer) towards the viewer:
    /// `Σ f(ωp) · ΔΦp · w / A`, with `f(ωp)` the BSDF (without cosine) for the photon's
    /// incoming direction and `A` the kernel's mass over the disc's part on the surface
    /// (`π r²` away from edges; `edge` answers where surfaces meet).
    #[inline]
    pub fn radiance(
        &self,
        p: Vec3,
        n: Vec3,
        lookup: &Lookup,
        buf: &mut KnnResult,
        edge: &EdgeProbe,
        f: impl Fn(Vec3) -> Rgb,
    ) -> Rgb {
        let r2 = self.gather(p, n, lookup, buf);
        if buf.is_empty() || !(r2 > 0.0) {
            return Rgb::BLACK;
        }
        let skip = boundary_photon(buf, lookup.k);
        let mut sum = Rgb::BLACK;
        for (j, (i, d2)) in buf.iter().enumerate() {
            if Some(j) == skip {
                continue;
            }
            let ph = &self.photons[i];
            sum += f(ph.direction()) * ph.power() * lookup.filter.weight(d2, r2);
        }
        let area = self.estimate_area(p, n, lookup, buf, r2, edge);
        if area > 0.0 { sum / area } else { Rgb::BLACK }
    }

    /// The fixed-radius radiance estimate of progressive photon mapping at `p` (unit normal
    /// `n` facing the viewer): `Σ f(ωp) · ΔΦp · w(d², r²) / A` over the photons within `r`
    /// that `lookup` accepts (normal agreement, arrival side, depth; `k` and `r_max` are not
    /// used), with `A = π r²`. Where photons of another surface lie in the disc, a sign that it
    /// reaches over an edge, `edge(direction, r)` (see [`super::edges::surface_extent`]) says
    /// where the surface ends, and the sum runs over the photons on the disc's plane with `A` the
    /// share of the kernel's mass of its part on the surface ([`super::edges::DiscRegion`]),
    /// so that bands along edges are not darkened. Cost: one radius query; near edges sixteen
    /// short rays; allocates nothing.
    #[inline]
    pub fn radiance_within(
        &self,
        p: Vec3,
        n: Vec3,
        r: f32,
        lookup: &Lookup,
        edge: &EdgeProbe,
        f: impl Fn(Vec3) -> Rgb,
    ) -> Rgb {
        if self.photons.is_empty() || !(r > 0.0) {
            return Rgb::BLACK;
        }
        let photons = &self.photons;
        let r2 = r * r;
        // all accepted photons, and those of them off the disc's plane
        let (mut sum, mut off_plane) = (Rgb::BLACK, Rgb::BLACK);
        let mut other_surface = false;
        self.tree.within(p, r, |i, d2| {
            let ph = &photons[i];
            if lookup.accepts(ph, n) {
                let c = f(ph.direction()) * ph.power() * lookup.filter.weight(d2, r2);
                sum += c;
                if !super::edges::on_plane(ph.position() - p, n, d2) {
                    off_plane += c;
                }
            } else if !other_surface && ph.direction_unnormalised().dot(n) > 0.0 {
                other_surface = !lookup.same_surface(ph.normal_unnormalised(), ph.shape(), n);
            }
        });
        if !(other_surface && lookup.excludes()) {
            return sum / (PI * r2);
        }
        // the disc reaches over an edge: count the photons on its plane, and divide by the mass
        // of its part on the surface
        let region = super::edges::DiscRegion::probe(n, r, super::edges::rotation_of(p), edge);
        let fraction = region.fraction(lookup.filter);
        if fraction > 0.0 { (sum - off_plane) / (PI * r2 * fraction) } else { Rgb::BLACK }
    }

    /// Irradiance at `p`: `Σ ΔΦp · w / A` (the radiance estimate with `f = 1`).
    #[inline]
    pub fn irradiance(&self, p: Vec3, n: Vec3, lookup: &Lookup, buf: &mut KnnResult, edge: &EdgeProbe) -> Rgb {
        self.radiance(p, n, lookup, buf, edge, |_| Rgb::WHITE)
    }
}

/// The geometry's answer to "how far along this tangent direction does the surface reach
/// within this radius?": the distance to a blocking surface, or `None`.
pub type EdgeProbe<'a> = dyn Fn(Vec3, f32) -> Option<f32> + 'a;

/// No geometry: every disc is taken to lie wholly on the surface.
pub fn no_edges(_: Vec3, _: f32) -> Option<f32> {
    None
}

/// The world direction through the middle of sector `s` of [`PhotonMap::estimate_area`]'s
/// numbering (`sectors` = 16 or 8). The numbering is by bits (x < 0, y < 0, |x| < |y|, and for
/// 16 sectors which half of the octant), so the direction is rebuilt from the same bits.
fn sector_direction(frame: &Frame, s: usize, sectors: usize) -> Vec3 {
    let bits = if sectors == 16 { s } else { s << 1 };
    // angle within the canonical octant 0°..45° (x ≥ y ≥ 0)
    let theta: f32 = if sectors == 16 { if bits & 1 == 1 { 33.75f32 } else { 11.25 } } else { 22.5 };
    let (sn, cs) = theta.to_radians().sin_cos();
    let (mut x, mut y) = (cs, sn);
    if bits & 2 != 0 {
        std::mem::swap(&mut x, &mut y);
    }
    if bits & 8 != 0 {
        x = -x;
    }
    if bits & 4 != 0 {
        y = -y;
    }
    frame.x * x + frame.y * y
}

/// Position in the result of the photon that set the radius (the heap's top when `k` were
/// found), which estimates leave out; `None` when fewer were found and the radius is `r_max`.
#[inline]
pub fn boundary_photon(buf: &KnnResult, k: usize) -> Option<usize> {
    (buf.len() == k && k > 1).then_some(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn filters_are_normalised() {
        // ∫ w(d) 2π d dd over the unit disk must equal π for each filter
        for f in [KernelFilter::None, KernelFilter::Cone { k: 1.1 }, KernelFilter::Gaussian, KernelFilter::Epanechnikov]
        {
            let n = 100_000;
            let mut s = 0.0f64;
            for i in 0..n {
                let d = (i as f64 + 0.5) / n as f64;
                s += f.weight((d * d) as f32, 1.0) as f64 * 2.0 * std::f64::consts::PI * d / n as f64;
            }
            assert!((s / std::f64::consts::PI - 1.0).abs() < 1e-3, "{f:?}: {}", s / std::f64::consts::PI);
        }
    }

    #[test]
    fn partial_mass_integrates_the_kernel() {
        for f in [KernelFilter::None, KernelFilter::Cone { k: 1.1 }, KernelFilter::Gaussian, KernelFilter::Epanechnikov]
        {
            assert!((f.partial_mass(1.0) - 0.5).abs() < 1e-3, "{f:?}");
            let n = 10_000;
            let u = 0.6f64;
            let num: f64 = (0..n)
                .map(|i| {
                    let t = u * (i as f64 + 0.5) / n as f64;
                    f.weight((t * t) as f32, 1.0) as f64 * t * u / n as f64
                })
                .sum();
            assert!((num - f.partial_mass(0.6) as f64).abs() < 1e-3, "{f:?}: {num} vs {}", f.partial_mass(0.6));
        }
    }

    /// A photon of another surface is told from one of the query's own surface whatever the
    /// scene's count of surfaces: surfaces 70 000 and 4 464 (70 000 − 2¹⁶) are two.
    #[test]
    fn the_normal_test_tells_every_surface_apart() {
        let lookup = Lookup {
            k: 1,
            r_max: 1.0,
            filter: KernelFilter::None,
            normal_threshold: 0.9,
            min_depth: 1,
            max_depth: 10,
            shape: 4_464,
        };
        // a wall at 60° to the query's surface, lit from the query's side
        let n = Vec3::new(0.0, 0.866, 0.5);
        let other = Photon::new(Vec3::ZERO, Rgb::WHITE, Vec3::Z, n, 2, 70_000);
        assert!(!lookup.accepts(&other, Vec3::Z), "a photon of surface 70 000 passed for one of 4 464");
        let own = Photon::new(Vec3::ZERO, Rgb::WHITE, Vec3::Z, n, 2, 4_464);
        assert!(lookup.accepts(&own, Vec3::Z), "the query's own curved surface counts");
    }

    #[test]
    fn estimate_at_an_edge_is_not_darkened() {
        // photons on the half plane x ≥ 0 only, a wall standing at x = 0: at the wall the disc
        // is half empty
        let photons: Vec<Photon> = (0..200 * 100)
            .map(|i| {
                Photon::new(
                    Vec3::new((i % 100) as f32 / 200.0, (i / 100) as f32 / 200.0 - 0.5, 0.0),
                    Rgb::WHITE,
                    Vec3::Z,
                    Vec3::Z,
                    1,
                    0,
                )
            })
            .collect();
        // density 40 000 per m²
        let map = PhotonMap::new(photons);
        let mut buf = KnnResult::new();
        let lookup = Lookup {
            k: 200,
            r_max: 1.0,
            filter: KernelFilter::Cone { k: 1.1 },
            normal_threshold: 0.9,
            min_depth: 1,
            max_depth: 15,
            shape: u32::MAX,
        };
        let q = Vec3::new(0.0, 0.0, 0.0);
        let wall = |d: Vec3, r: f32| (d.x < -1e-3).then(|| (q.x / -d.x).min(r));
        let e = map.irradiance(q, Vec3::Z, &lookup, &mut buf, &wall);
        assert!((e.r / 40_000.0 - 1.0).abs() < 0.1, "edge estimate {e:?}");
        // without a wall the missing photons are an illumination edge, not a geometric one
        let e = map.irradiance(q, Vec3::Z, &lookup, &mut buf, &no_edges);
        assert!((e.r / 40_000.0 - 0.5).abs() < 0.06, "a shadow edge is the average: {e:?}");
        let plain = Lookup { normal_threshold: -1.0, ..lookup };
        let e = map.irradiance(q, Vec3::Z, &plain, &mut buf, &wall);
        assert!(e.r < 0.6 * 40_000.0, "the plain estimate halves at the edge: {e:?}");
    }

    #[test]
    fn uniform_photons_give_their_density() {
        // photons of power 1 on a jittered 100 × 100 grid over 1 m²: irradiance 10 000 (the power
        // decodes 0.4 % high: 1.0 is the bottom of an RGBE interval)
        let mut rng = crate::sampler::Pcg32::new(5, 5);
        let photons: Vec<Photon> = (0..10_000)
            .map(|i| {
                let p = Vec3::new(
                    ((i % 100) as f32 + rng.next_f32()) / 100.0,
                    ((i / 100) as f32 + rng.next_f32()) / 100.0,
                    0.0,
                );
                Photon::new(p, Rgb::WHITE, Vec3::Z, Vec3::Z, 1, 0)
            })
            .collect();
        let map = PhotonMap::new(photons);
        let mut buf = KnnResult::new();
        for filter in
            [KernelFilter::None, KernelFilter::Cone { k: 1.1 }, KernelFilter::Gaussian, KernelFilter::Epanechnikov]
        {
            let lookup = Lookup {
                k: 400,
                r_max: 1.0,
                filter,
                normal_threshold: 0.9,
                min_depth: 1,
                max_depth: 15,
                shape: u32::MAX,
            };
            let e = map.irradiance(Vec3::new(0.5, 0.5, 0.0), Vec3::Z, &lookup, &mut buf, &no_edges);
            assert!((e.r / 10_000.0 - 1.0).abs() < 0.02, "{filter:?}: {e:?}");
            // the back side sees nothing
            assert_eq!(map.irradiance(Vec3::new(0.5, 0.5, 0.0), -Vec3::Z, &lookup, &mut buf, &no_edges), Rgb::BLACK);
        }
    }
}
