//! Georgiev's recursive MIS quantities for vertex connection and merging (Georgiev,
//! Křivánek, Davidovič & Slusallek 2012, and the technical report "Implementing vertex
//! connection and merging"): three numbers per subpath vertex from which the weight of every
//! technique that could have made a full path is found in O(1) at each connection or merge,
//! without walking the path.
//!
//! For a subpath ending at vertex `i`, `dvcm` carries the density ratio of the techniques that
//! would have sampled vertex `i` from the other side by a connection, `dvc` the sum over the
//! connections further back, `dvm` the same for merges. Densities of area-measure
//! conversions use the geometric normal; every technique computes the same quantities for the
//! same path, so the weights of a path sum to one. Russian roulette stays out of the
//! densities: the weights are then still a partition of unity, and each technique divides by
//! its own survival probability.

/// The MIS heuristic: the balance heuristic (Georgiev's default) or the power heuristic with
/// exponent 2 (Mitsuba 0.6's bidirectional path tracer).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Heuristic {
    Balance,
    Power,
}

impl Heuristic {
    /// The heuristic's transform of a density (or density ratio). Cost: O(1).
    #[inline]
    pub fn apply(self, x: f32) -> f32 {
        match self {
            Heuristic::Balance => x,
            Heuristic::Power => x * x,
        }
    }
}

/// The factors an iteration's radius sets: merging against connection, in the heuristic's
/// units (zero where the technique is off). Merges on surfaces and in media (volume photons
/// at medium vertices, Křivánek et al. 2014's point–point estimator) have kernels of
/// different measure, `π r²` and `4/3 π r³`: the recursive quantities count every merge
/// relative to a surface merge, a merge at a medium vertex weighing
/// [`MisFactors::volume_merge`] of one ([`MisFactors::merge_scale`]).
#[derive(Clone, Copy, Debug)]
pub struct MisFactors {
    pub heuristic: Heuristic,
    /// `h(η)`, `η = π r² · light paths`: a surface merge relative to a connection (0 without
    /// merging).
    pub vm_weight: f32,
    /// `h(1/η)`: a connection relative to a surface merge (0 without connections).
    pub vc_weight: f32,
    /// `h(η_v / η)`, `η_v = 4/3 π r_v³ · light paths`: a merge at a medium vertex relative to
    /// one on a surface (0 where media are not merged).
    pub volume_merge: f32,
    /// `π r²`, for the correlation of merges at the first camera vertex (0: not corrected).
    pub merge_area: f32,
    /// `4/3 π r_v³`, likewise for a first camera vertex in a medium.
    pub merge_volume: f32,
    /// `h(η_b / η)`, `η_b = π r_b² · light paths`: a beam merge (the beam radiance estimate
    /// along a camera segment in a medium, Křivánek et al. 2014's point–beam estimator)
    /// relative to a surface merge, before its distance density ([`MisFactors::beam_scale`]);
    /// 0 where beams are not merged.
    pub beam_merge: f32,
    /// `π r_b²`, for the correlation of beam merges along the camera's first segment (0: not
    /// corrected).
    pub merge_beam_area: f32,
}

impl MisFactors {
    /// How a merge at a vertex counts relative to a surface merge (in the heuristic's units):
    /// 1 on a surface, [`MisFactors::volume_merge`] in a medium. Cost: O(1).
    #[inline]
    pub fn merge_scale(&self, in_medium: bool) -> f32 {
        if in_medium { self.volume_merge } else { 1.0 }
    }

    /// How a merge at a first camera vertex counts (in the heuristic's units, relative to an
    /// uncorrected surface merge), where one camera sample of a pixel reaches it with density
    /// `density` (per unit area, or per unit volume `in_medium`): [`MisFactors::merge_scale`]
    /// times the pixel's footprint `1/density` over the merging disc (ball), at most 1
    /// (Grittmann, Pérard-Gayot, Slusallek & Křivánek 2021). Where the disc is wider than a
    /// pixel's footprint the camera paths of neighbouring pixels merge the same light
    /// vertices, so their errors are correlated and add up instead of averaging out; the
    /// density model of MIS does not see that, and without the factor gives merges too much
    /// weight on diffuse surfaces seen directly. Every technique uses the same factor for the
    /// same path, so the weights still sum to one. Cost: O(1).
    #[inline]
    pub fn first_vertex_merge_scale(&self, density: f32, in_medium: bool) -> f32 {
        let kernel = if in_medium { self.merge_volume } else { self.merge_area };
        let scale = self.merge_scale(in_medium);
        if !(kernel > 0.0) {
            return scale;
        }
        let c = (1.0 / (density * kernel)).min(1.0);
        if c.is_finite() && c > 0.0 { scale * self.heuristic.apply(c) } else { scale }
    }

    /// How a beam merge at a medium vertex counts relative to a surface merge (in the
    /// heuristic's units): the vertex's camera-side segment reaches it by distance sampling
    /// with density `collision`, and a beam along it covers it with density `beam` (the
    /// probability of passing it: [`crate::transport::segment::Passage::beam_forward`]), which
    /// a beam estimate samples the vertex by in place of the collision; 0 where there is no
    /// beam (`None`: too many pieces) or beams are not merged. Cost: O(1).
    #[inline]
    pub fn beam_scale(&self, collision: f32, beam: Option<f32>) -> f32 {
        match beam {
            Some(b) if self.beam_merge > 0.0 && collision > 0.0 => {
                self.beam_merge * self.heuristic.apply(b / collision)
            }
            _ => 0.0,
        }
    }

    /// [`MisFactors::beam_scale`] at a first camera vertex, which one camera sample of a pixel
    /// reaches along its ray with density `area_density` per unit area across the ray: times
    /// the pixel's footprint `1/area_density` over the beam's disc `π r_b²`, at most one, as
    /// [`MisFactors::first_vertex_merge_scale`] for point merges (neighbouring pixels' beams
    /// gather the same light vertices where the disc is wider). Cost: O(1).
    #[inline]
    pub fn first_vertex_beam_scale(&self, area_density: f32, collision: f32, beam: Option<f32>) -> f32 {
        let scale = self.beam_scale(collision, beam);
        if !(scale > 0.0 && self.merge_beam_area > 0.0) {
            return scale;
        }
        let c = (1.0 / (area_density * self.merge_beam_area)).min(1.0);
        if c.is_finite() && c > 0.0 { scale * self.heuristic.apply(c) } else { scale }
    }
}

/// How merges count at a vertex relative to a surface merge (in the heuristic's units): at its
/// point (a disc on a surface, a ball in a medium) and, at a medium vertex, along the camera's
/// beam that reaches it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MergeScales {
    pub point: f32,
    pub beam: f32,
}

impl MergeScales {
    /// Every merge at the vertex.
    #[inline]
    pub fn total(&self) -> f32 {
        self.point + self.beam
    }
}

impl MisFactors {
    /// [`MergeScales`] of a vertex (`in_medium` or on a surface) whose camera-side segment
    /// reaches it with distance density `collision` and covers it with density `beam`
    /// ([`MisFactors::beam_scale`]). Cost: O(1).
    #[inline]
    pub fn scales(&self, in_medium: bool, collision: f32, beam: Option<f32>) -> MergeScales {
        let beam = if in_medium { self.beam_scale(collision, beam) } else { 0.0 };
        MergeScales { point: self.merge_scale(in_medium), beam }
    }

    /// [`MergeScales`] of a first camera vertex, which one camera sample of a pixel reaches
    /// with density `area_density` per unit area (times `collision` in a medium), with the
    /// correlation factors ([`MisFactors::first_vertex_merge_scale`],
    /// [`MisFactors::first_vertex_beam_scale`]). Cost: O(1).
    #[inline]
    pub fn first_vertex_scales(
        &self,
        area_density: f32,
        collision: f32,
        in_medium: bool,
        beam: Option<f32>,
    ) -> MergeScales {
        let point = self.first_vertex_merge_scale(area_density * collision, in_medium);
        let beam = if in_medium { self.first_vertex_beam_scale(area_density, collision, beam) } else { 0.0 };
        MergeScales { point, beam }
    }
}

/// The recursive quantities of one subpath at its current vertex.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MisState {
    pub dvcm: f32,
    pub dvc: f32,
    pub dvm: f32,
}

impl MisState {
    /// The path reaches a new vertex over a segment of squared length `dist2` (`None` for a
    /// segment from a light at infinity, whose "area" is solid angle), arriving at cosine
    /// `cos_in` with the geometric normal (one in a medium). In media, `forward` is the
    /// segment's distance density of reaching the new vertex and `reverse` that of reaching
    /// the previous one from it ([`crate::transport::segment::Passage`]; both one without
    /// media): the first belongs to the new vertex's density, the second to the previous
    /// vertex's reverse density, which every technique in `dvc` and `dvm` samples that vertex
    /// by. Cost: O(1).
    #[inline]
    pub fn arrive(&mut self, h: Heuristic, dist2: Option<f32>, cos_in: f32, forward: f32, reverse: f32) {
        if let Some(d2) = dist2 {
            self.dvcm *= h.apply(d2);
        }
        let c = h.apply(cos_in.abs() * forward);
        let r = h.apply(reverse);
        self.dvcm /= c;
        self.dvc = self.dvc * r / c;
        self.dvm = self.dvm * r / c;
    }

    /// The path leaves its vertex by a BSDF sample: direction density `pdf_dir`, the density
    /// of the reverse direction `pdf_rev`, cosine `cos_out` of the new direction with the
    /// geometric normal; `delta` for a specular lobe (whose densities cancel). `merge_scale`
    /// weighs merging at the vertex left ([`MisFactors::merge_scale`], or at a first camera
    /// vertex [`MisFactors::first_vertex_merge_scale`]). Returns `h(cos_out / pdf_dir)` (0
    /// for a delta lobe), for a merge at the vertex left that only the next segment weighs
    /// ([`MisState::merge_left`]). Cost: O(1).
    #[inline]
    pub fn scatter(
        &mut self,
        f: &MisFactors,
        delta: bool,
        cos_out: f32,
        pdf_dir: f32,
        pdf_rev: f32,
        merge_scale: f32,
    ) -> f32 {
        let h = f.heuristic;
        if delta {
            self.dvcm = 0.0;
            self.dvc *= h.apply(cos_out.abs());
            self.dvm *= h.apply(cos_out.abs());
            return 0.0;
        }
        let k = h.apply(cos_out.abs() / pdf_dir);
        let dvc = k * (self.dvc * h.apply(pdf_rev) + self.dvcm + f.vm_weight * merge_scale);
        let dvm = k * (self.dvm * h.apply(pdf_rev) + self.dvcm * f.vc_weight + merge_scale);
        *self = MisState { dvcm: h.apply(1.0 / pdf_dir), dvc, dvm };
        k
    }

    /// After [`MisState::arrive`]: counts a merge at the vertex the subpath left whose weight
    /// [`MisState::scatter`] could not know, since it depends on the segment that followed (a
    /// beam merge at a light vertex in a medium: the beam is that segment, sampled from the
    /// camera's side). `k` is what `scatter` returned, `scale` the merge's weight relative to a
    /// surface merge, `cos_in`, `forward` and `reverse` what `arrive` was given. Cost: O(1).
    #[inline]
    pub fn merge_left(&mut self, f: &MisFactors, k: f32, scale: f32, cos_in: f32, forward: f32, reverse: f32) {
        let h = f.heuristic;
        let x = k * scale * h.apply(reverse) / h.apply(cos_in.abs() * forward);
        if x.is_finite() {
            self.dvc += f.vm_weight * x;
            self.dvm += x;
        }
    }
}

/// `1 / (1 + others)`: the weight of a technique whose competitors sum to `others` relative
/// to it; 0 where the sum overflowed or is not a number (a path no technique samples well).
#[inline]
pub fn weight(others: f32) -> f32 {
    let w = 1.0 / (1.0 + others);
    if w.is_finite() && w >= 0.0 { w } else { 0.0 }
}
