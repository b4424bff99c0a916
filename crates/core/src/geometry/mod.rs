//! Rays, triangle meshes (rigid, or deformed over time), per-mesh BVHs in object space, and the
//! time-aware top level.

pub mod accel;
pub mod bvh;
pub mod deform;
pub mod isa;
pub mod mesh;
pub mod offset;
pub mod placement;
pub mod ray;
pub mod surface;
pub mod tangents;
pub mod tri4;
mod world_mesh;

pub use accel::{Accel, Hit};
pub use mesh::TriangleMesh;
pub use offset::Offset;
pub use ray::Ray;
pub use surface::{GeometricPoint, SurfacePoint};
pub(crate) use world_mesh::{triangle_point, WorldTriangle};
