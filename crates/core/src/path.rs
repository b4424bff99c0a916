//! Explicit light-path records: what the path tracer samples and what MCMC integrators mutate.
//!
//! Vertices are stored from the camera outwards as the path tracer builds them; the MCMC notes
//! index paths from the light (x_0) to the eye (x_n), so [`PathRecord::vertex_from_light`]
//! gives that view. A surface vertex is addressed by (instance, primitive, barycentrics) so it
//! can be re-posed at another time; its world position is a cache of the pose at the path's time.

use crate::material::Component;
use crate::math::{Rgb, Vec2, Vec3};

/// Heckbert label of a vertex (notes §1.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VertexKind {
    /// On the camera (the pinhole).
    Eye,
    /// On an emitter (area light point, punctual light position or environment direction).
    Light,
    /// A non-delta ("connectable") scattering vertex.
    Diffuse,
    /// A delta scattering vertex.
    Specular,
}

#[derive(Clone, Copy, Debug)]
pub struct SurfaceAddress {
    pub instance: u32,
    pub prim: u32,
    pub b1: f32,
    pub b2: f32,
}

#[derive(Clone, Copy, Debug)]
pub struct PathVertex {
    pub kind: VertexKind,
    /// None for the pinhole, punctual lights and the environment.
    pub surface: Option<SurfaceAddress>,
    /// The world position at the path's time; for the environment and directional lights, the
    /// unit direction from the scene towards the light.
    pub p: Vec3,
    pub ng: Vec3,
    /// The shading normal; `ng` on light vertices (emission is defined by the geometric normal).
    pub ns: Vec3,
    pub material: u32,
    /// On light vertices, the light's index in `Scene::lights`.
    pub light: Option<u32>,
    /// The BSDF component sampled to leave this vertex (for S vertices, the delta component id).
    pub component: Option<Component>,
    /// Probability of the chosen lobe (delta vertices) or 1.
    pub lobe_probability: f32,
    /// Density with which the path tracer produced this vertex from the previous one, in area
    /// measure at the vertex: a BSDF's solid-angle density times |cos θ| / d² there; after a
    /// delta vertex that vertex's lobe probability (notes §2.3, R1); for the first vertex the
    /// camera's `area_density`; for a light point found by light sampling the selection
    /// probability times its area density. Directions (the environment) are in solid angle,
    /// delta lights carry their selection probability. The eye vertex has 1.
    pub pdf_fwd: f32,
    /// On the light vertex, the density of choosing it as a light path's origin (selection
    /// probability times the area density, in `pdf_fwd`'s measure), which is also what light
    /// sampling gives it; 0 where not known.
    pub pdf_rev: f32,
}

/// One sampled path with its estimate: the seed of energy redistribution.
#[derive(Clone, Debug)]
pub struct PathRecord {
    /// Camera first, then the scattering vertices, then the light vertex.
    pub vertices: Vec<PathVertex>,
    /// Contribution of this path to its pixel, already divided by its pdf and MIS-weighted: what
    /// the path tracer adds to the film. It is `mis_weight · f / pdf()`, with f what
    /// `integrator::path_eval::eval_path` gives for the vertices at the path's time.
    pub estimate: Rgb,
    pub mis_weight: f32,
    /// The product of the Russian roulette survival probabilities the path passed.
    pub roulette: f32,
    /// Continuous film position (pixels) and the time state.
    pub film: Vec2,
    pub frame: u32,
    pub tau: f64,
}

impl PathRecord {
    /// The density with which the path tracer sampled this path, in the measure of
    /// `PathVertex::pdf_fwd` (film positions drawn with density 1 per pixel), Russian roulette
    /// included.
    pub fn pdf(&self) -> f64 {
        self.vertices.iter().skip(1).map(|v| v.pdf_fwd as f64).product::<f64>() * self.roulette as f64
    }

    /// Vertex i in the light-to-eye indexing of the notes (x_0 on the light).
    pub fn vertex_from_light(&self, i: usize) -> &PathVertex {
        &self.vertices[self.vertices.len() - 1 - i]
    }

    /// The signature string, light to eye, e.g. "LDSE".
    pub fn signature(&self) -> String {
        self.vertices
            .iter()
            .rev()
            .map(|v| match v.kind {
                VertexKind::Eye => 'E',
                VertexKind::Light => 'L',
                VertexKind::Diffuse => 'D',
                VertexKind::Specular => 'S',
            })
            .collect()
    }
}
