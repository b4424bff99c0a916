//! pathsweep core: a physically based renderer for key-framed animations.
//!
//! The crate knows nothing of Python or output file formats. Scenes come in through
//! [`scene`] (the only module that reads files), are turned into a render-ready
//! [`scene::Scene`], and integrators fill [`film::Film`] accumulators that merge by addition.
//!
//! Conventions (see `docs/conventions.md`): right-handed world, glTF units (metres, seconds),
//! RGB radiance in linear Rec.709, directions in BSDF code point away from the surface.

pub mod animation;
pub mod camera;
pub mod error;
pub mod film;
pub mod geometry;
pub mod integrator;
pub mod light;
pub mod material;
pub mod math;
pub mod path;
pub mod queries;
pub mod render;
pub mod rng;
pub mod sampling;
pub mod scene;
pub mod time;

pub use glam;
