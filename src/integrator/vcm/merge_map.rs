//! An iteration's light vertices as merging reads them: one map of the vertices on surfaces
//! (merged over a disc, kernel `1/(π r²)`) and, in a scene with media, one of the vertices
//! in media (volume photons, merged over a ball, kernel `1/(4/3 π r_v³)`), so that a camera
//! vertex searches only the vertices of its own kind. Each map is a [`HashGrid`] over the
//! positions and the vertices' [`MergeRecord`]s in the grid's order. Memory: 40 bytes a
//! record plus the grid's 20 a vertex (and 8 a vertex while it is built); building costs O(n).

use super::grid::{HashGrid, NearQuery};
use super::{LightVertex, VertexTag};
use crate::math::{Rgb, Vec3};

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
