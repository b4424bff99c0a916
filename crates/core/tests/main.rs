//! The core's integration tests, one module per topic, in one test binary: linked once
//! instead of once per file (25 binaries, each compiling `common` and linking the core, cost
//! about a minute of a fresh CI build). Run one topic with `cargo test --test integration
//! light_selection::`.

mod common;

mod animation_pointer;
mod blend;
mod clearcoat;
mod cutouts;
mod deformation;
mod diffuse_transmission;
mod directional_light;
mod emissive_texture;
mod fading;
mod frozen_shutters;
mod gltf_errors;
mod gltf_features;
mod gltf_samples;
mod iridescence;
mod light_selection;
mod light_tracer;
mod motion;
mod normal_maps;
mod offsets;
mod orthographic;
mod path_eval;
mod path_records;
mod path_tracer_analytic;
mod sheen;
mod visibility;
