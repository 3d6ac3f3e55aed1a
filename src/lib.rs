//! Caustica: a physically based photon-mapping renderer that reads Mitsuba scenes.
//!
//! The data flows one way: XML text → plain nodes ([`scene::xml`]) → a [`scene::Scene`] of
//! shapes, BSDFs, emitters and a camera → a BVH ([`accel`]) → (photon maps) → an
//! [`integrator::Integrator`] → a [`film::Film`] → an image file ([`image_io`]).
//!
//! The library does no terminal I/O: progress and cancellation go through
//! [`render::RenderControl`], errors are values.

pub mod accel;
pub mod bsdf;
pub mod geometry;
pub mod math;
pub mod sampler;
pub mod stats;
pub mod texture;
