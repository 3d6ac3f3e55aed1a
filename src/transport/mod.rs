//! The transport layer every integrator and photon tracing builds on: how a path is continued
//! from a vertex ([`continuation`]: BSDF sampling, Russian roulette, the adjoint shading-normal
//! correction), the one limit on path length for pathological geometry ([`event_limit`]), which
//! medium a ray travels in and shadow rays through null boundaries and media ([`media`]), and
//! light sampling with its MIS weights ([`lighting`]), light-subpath vertices connected to
//! the lens ([`lens`]), and the segments of bidirectional subpaths through homogeneous media
//! with their distance densities ([`segment`]).
//!
//! Nothing here knows about films, passes or a particular estimator: `integrator/` and
//! `photon/` both import from it, and neither from the other.

pub mod continuation;
pub mod event_limit;
pub mod lens;
pub mod lighting;
pub mod media;
pub mod segment;
