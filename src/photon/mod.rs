//! Photon mapping: the compact photon record, the kd-tree, photon tracing and radiance
//! estimation.

pub mod edges;
pub mod irradiance;
pub mod kdtree;
pub mod radius;
pub mod record;
pub mod targets;

pub use irradiance::IrradianceCache;
pub use kdtree::{KdTree, KnnResult};
pub use radius::RadiusField;
pub use record::Photon;
pub mod map;
pub mod trace;
pub mod volume;

pub use map::{EdgeProbe, KernelFilter, Lookup, PhotonMap, no_edges};
pub use trace::{
    PhotonMaps, TraceSettings, trace_indirect_photons, trace_indirect_photons_in_media, trace_pass, trace_photons,
};
pub use volume::{VolumeMap, VolumePhoton};
