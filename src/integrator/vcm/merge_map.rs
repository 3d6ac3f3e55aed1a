//! An iteration's light vertices as merging reads them: one map of the vertices on surfaces
//! (merged over a disc, kernel `1/(π r²)`) and, in a scene with media, one of the vertices
//! in media (volume photons, merged over a ball, kernel `1/(4/3 π r_v³)`), so that a camera
//! vertex searches only the vertices of its own kind. Each map is a [`HashGrid`] over the
//! positions and the vertices' [`MergeRecord`]s in the grid's order. Memory: 40 bytes a
//! record plus the grid's 20 a vertex (and 8 a vertex while it is built); building costs O(n).
//! Beam merges along camera segments in media read the vertices in media through a kd-tree
//! instead ([`BeamMap`]), which finds the vertices near a segment of any length.

use super::grid::{HashGrid, NearQuery};
use super::{LightVertex, VertexTag};
use crate::math::{Rgb, Vec3};
use crate::photon::kdtree::KdTree;

/// What a merge reads of a light vertex, kept compact and in the grid's order so that the
/// vertices within the radius are read from contiguous memory (40 bytes).
#[derive(Clone, Copy, Debug)]
pub(crate) struct MergeRecord {
    /// Unit direction back along the light path.
    pub wi: Vec3,
    pub beta: Rgb,
    pub dvcm: f32,
    pub dvm: f32,
    pub tag: VertexTag,
}

impl MergeRecord {
    pub fn of(v: &LightVertex) -> MergeRecord {
        MergeRecord { wi: v.si.wi, beta: v.beta, dvcm: v.mis.dvcm, dvm: v.mis.dvm, tag: v.tag }
    }
}

/// Bytes a merge map holds per vertex at its peak, while it is built: the record, the grid's
/// position, slot and bucket offset, and the build's keys, fill counters and kept vertices.
pub(crate) const BYTES_PER_VERTEX: usize = std::mem::size_of::<MergeRecord>() + 12 + 4 + 4 + 4 + 4 + 8;

/// The light vertices of one kind (on surfaces, or in media) bucketed for fixed-radius
/// searches.
pub(crate) struct MergeMap {
    grid: HashGrid,
    /// What merges read of each vertex, in the grid's order.
    records: Vec<MergeRecord>,
    /// The kernel over the number of light paths: `1 / (π r² N)` or `1 / (4/3 π r_v³ N)`.
    normalisation: f32,
}

impl MergeMap {
    /// The vertices of `vertices` in a medium (`in_medium`) or on a surface, for searches of
    /// radius `radius`, their merges scaled by `normalisation`. Cost: O(n), two passes over
    /// the vertices.
    pub fn new<'v>(
        vertices: impl Iterator<Item = &'v LightVertex>,
        in_medium: bool,
        radius: f32,
        normalisation: f32,
    ) -> MergeMap {
        let kept: Vec<&LightVertex> = vertices.filter(|v| v.tag.is_in_medium() == in_medium).collect();
        let grid = HashGrid::new(kept.iter().map(|v| v.si.p), radius);
        let records = grid.order().iter().map(|&k| MergeRecord::of(kept[k as usize])).collect();
        MergeMap { grid, records, normalisation }
    }

    /// Starts the search for the vertices within the radius of `p` ([`HashGrid::query`]);
    /// `None` for an empty map.
    #[inline]
    pub fn query(&self, p: Vec3) -> Option<NearQuery<'_>> {
        self.grid.query(p)
    }

    /// Asks for the positions and merge records the search `nq` will read.
    #[inline]
    pub fn prefetch(&self, nq: &NearQuery<'_>) {
        self.grid.prefetch_points(nq, |slot| crate::resources::prefetch(self.records.get(slot)));
    }

    /// Sum of `merge(v)` over the vertices the search `nq` finds, times the map's
    /// normalisation. Cost: O(vertices in ≤ 8 buckets).
    #[inline]
    pub fn merge(&self, nq: &NearQuery<'_>, mut merge: impl FnMut(&MergeRecord) -> Rgb) -> Rgb {
        let mut sum = Rgb::BLACK;
        self.grid.for_each_in(nq, |slot, _| sum += merge(&self.records[slot]));
        sum * self.normalisation
    }
}

/// The light vertices in media for beam merges: a [`KdTree`] over their positions for
/// segment queries (the beam radiance estimate's, Jarosz, Zwicker & Jensen 2008), and their
/// [`MergeRecord`]s in the tree's order. Memory: 52 bytes a vertex (the record and the
/// tree's position) plus 8 a leaf; building costs O(n log n).
pub(crate) struct BeamMap {
    tree: KdTree,
    records: Vec<MergeRecord>,
    radius: f32,
    /// The kernel over the number of light paths: `1 / (π r_b² N)`.
    normalisation: f32,
}

/// Bytes a beam map holds per vertex at its peak, while it is built: the record and the
/// tree's position, and the build's kept vertex, position and permutation.
pub(crate) const BEAM_BYTES_PER_VERTEX: usize = std::mem::size_of::<MergeRecord>() + 12 + 8 + 12 + 4;

impl BeamMap {
    /// The vertices of `vertices` in media, for beam queries of radius `radius`, their merges
    /// scaled by `normalisation`. Cost: O(n log n).
    pub fn new<'v>(vertices: impl Iterator<Item = &'v LightVertex>, radius: f32, normalisation: f32) -> BeamMap {
        let kept: Vec<&LightVertex> = vertices.filter(|v| v.tag.is_in_medium()).collect();
        let points: Vec<Vec3> = kept.iter().map(|v| v.si.p).collect();
        let (tree, order) = KdTree::build(&points);
        let records = order.iter().map(|&k| MergeRecord::of(kept[k as usize])).collect();
        BeamMap { tree, records, radius, normalisation }
    }

    /// Sum of `merge(v, t)` over the vertices within the radius of the segment `o + t·d`, `t ∈
    /// [t0, t1]` (`d` unit) whose closest point on it lies within it (`t` that point's
    /// parameter), times the map's normalisation. Cost: one kd-tree segment query.
    #[inline]
    pub fn merge(&self, o: Vec3, d: Vec3, t0: f32, t1: f32, mut merge: impl FnMut(&MergeRecord, f32) -> Rgb) -> Rgb {
        let mut sum = Rgb::BLACK;
        self.tree.along_segment(o, d, t0, t1, self.radius, |i, t, _| sum += merge(&self.records[i], t));
        sum * self.normalisation
    }
}
