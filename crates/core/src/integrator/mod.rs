//! Integrators: estimators that fill film accumulators. They never write files.

pub mod diffuse_lanes;
pub mod light_tracer;
pub mod path_eval;
pub mod path_tracer;

pub use light_tracer::LightTracer;
pub use path_tracer::{PathTracer, SampleStats};
