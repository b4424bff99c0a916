//! The contribution of a given path: its vertex chain evaluated at a time.
//!
//! What the path tracer adds to a pixel and what a Markov chain's target is must be one
//! function, or the two drift apart: `eval_path` re-poses every surface vertex from its address
//! at the given time, shades it with the path tracer's own rules (`path_tracer::shade`, the
//! same side and leak guards), tests every edge's visibility and multiplies the factors of
//! notes §1.3 in the measure of `PathVertex::pdf_fwd`, so that a recorded path's estimate is
//! `mis_weight · f / PathRecord::pdf()`.
//!
//! Conventions (camera order: v₀ the eye, v_m the light):
//! - the camera edge contributes the camera's `area_density` (W·G for film area 1 per pixel);
//! - a smooth vertex contributes f_s(wo, wi)·|cos θ_i| with the shading cosine (radiance
//!   transport), and the edge it leaves by |cos θ| / d² at its far end (1 for a direction);
//! - a delta vertex contributes its coefficient F and its traced edge nothing (notes §2.3, R1);
//! - the light contributes its emitted radiance (the part of the surface that is there),
//!   a point light I·falloff / d², a directional light its irradiance;
//! - a segment inside a solid glass object is attenuated by Beer's law.

use super::path_tracer::{consistent_side, shade};
use crate::camera::{Camera, Projection};
use crate::geometry::{Ray, SurfacePoint};
use crate::light::area::AreaLight;
use crate::light::environment::Environment;
use crate::light::punctual::{DirectionalLight, PunctualLight};
use crate::light::Light;
use crate::material::{Bsdf, TransportMode};
use crate::math::{Rgb, Vec2, Vec3};
use crate::path::{PathVertex, VertexKind};
use crate::scene::Scene;

/// What a path is worth where it lands.
#[derive(Clone, Copy, Debug)]
pub struct PathContribution {
    /// f(x̄) in the measure of `PathVertex::pdf_fwd`.
    pub f: Rgb,
    /// Where its camera edge meets the film (continuous pixels).
    pub film: Vec2,
}

/// Why a vertex chain carries no light at a time (what a Markov chain's proposal is rejected for).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NoPath {
    /// Labels, addresses or light indices that do not make a path of this scene.
    Malformed,
    /// The camera edge misses the film (or the camera cannot see a direction).
    OffFilm,
    /// A vertex is the black back face of a one-sided surface, or a direction lies in its
    /// shading plane or on the other side of the geometric surface than of the shading normal.
    WrongSide,
    /// A delta vertex's continuation no longer reaches the next vertex, or its component is gone.
    Specular,
    /// Something blocks an edge.
    Hidden,
    /// A vertex's surface is not there at this time (its node is hidden, KHR_node_visibility,
    /// or the point is cut out by an animated alpha).
    Absent,
}

/// A delta vertex's stored continuation may differ from the propagated direction by the
/// rounding of the vertices' positions, no more.
const DELTA_DIRECTION_COS: f32 = 1.0 - 1e-5;

/// The light end of a path, posed at the path's time.
enum LightEnd<'s> {
    Surface { sp: SurfacePoint, light: &'s AreaLight },
    /// A point or spot light at its position `p`.
    Point { light: &'s PunctualLight, p: Vec3 },
    /// The environment, seen in direction `dir` (from the scene towards it).
    Environment { env: &'s Environment, dir: Vec3 },
    /// A directional light, whose light arrives from direction `dir`.
    Directional { light: &'s DirectionalLight, dir: Vec3 },
}

impl LightEnd<'_> {
    /// Where the light is, for lights with a position.
    fn position(&self) -> Option<Vec3> {
        match self {
            LightEnd::Surface { sp, .. } => Some(sp.p),
            LightEnd::Point { p, .. } => Some(*p),
            LightEnd::Environment { .. } | LightEnd::Directional { .. } => None,
        }
    }

    /// The direction towards the light, for lights at infinity.
    fn direction(&self) -> Option<Vec3> {
        match self {
            LightEnd::Environment { dir, .. } | LightEnd::Directional { dir, .. } => Some(*dir),
            LightEnd::Surface { .. } | LightEnd::Point { .. } => None,
        }
    }

    /// The geometric normal of an area light's point (what the edge to it is measured by).
    fn normal(&self) -> Vec3 {
        match self {
            LightEnd::Surface { sp, .. } => sp.ng,
            _ => Vec3::ZERO,
        }
    }

    /// Point, spot and directional lights: a traced ray never meets them.
    fn is_delta(&self) -> bool {
        matches!(self, LightEnd::Point { .. } | LightEnd::Directional { .. })
    }
}

/// The contribution of the path `vertices` (camera first, light last, as the path tracer
/// records them) at time `time`, seen through `camera` (at the film's resolution), or why the
/// vertices make no path that carries light at that time. A path that is one but carries
/// nothing (a light facing away, a black surface) has f = 0. Surfaces with alphaMode BLEND that a
/// segment crosses are crossed by the same per-ray choice as a shadow ray's.
pub fn eval_path(scene: &Scene, camera: &Camera, vertices: &[PathVertex], time: f64) -> Result<PathContribution, NoPath> {
    use NoPath::*;
    let m = vertices.len().checked_sub(1).ok_or(Malformed)?;
    if m == 0 || vertices[0].kind != VertexKind::Eye || vertices[m].kind != VertexKind::Light {
        return Err(Malformed);
    }
    let light = light_end(scene, &vertices[m], time)?;
    // No camera ray meets a delta light.
    let delta_light = light.is_delta();
    if m == 1 && delta_light {
        return Err(Malformed);
    }
    // Interior vertices posed at `time` (world positions are derived, never the stored ones).
    let mut points = Vec::with_capacity(m);
    for v in &vertices[1..m] {
        let (true, Some(a)) = (matches!(v.kind, VertexKind::Diffuse | VertexKind::Specular), v.surface) else { return Err(Malformed) };
        points.push(pose_checked(scene, a.instance, a.prim, a.b1, a.b2, time)?);
    }
    let light_p = light.position();

    // The camera edge.
    let first_p = points.first().map(|sp| sp.p).or(light_p);
    let (proj, mut f) = match (first_p, light.direction()) {
        (Some(p), _) => {
            let proj = camera.project(p, time).ok_or(OffFilm)?;
            let ng = next_normal(&points, 0, &light);
            let density = camera.area_density(&proj, ng);
            (proj, Rgb::splat(density))
        }
        (None, Some(dir)) => {
            let proj = camera.project_direction(dir, time).ok_or(OffFilm)?;
            (proj, Rgb::splat(camera.solid_angle_density(&proj)))
        }
        (None, None) => return Err(Malformed),
    };
    if !camera_edge_visible(scene, &proj, points.first(), &light, time) {
        return Err(Hidden);
    }

    // Scattering vertices, each with the edge it leaves by.
    let mut prev = proj.origin;
    let mut medium: Option<Rgb> = None;
    for (i, v) in vertices[1..m].iter().enumerate() {
        let mut sp = points[i];
        let here = sp.p;
        let wo = (prev - here).normalize();
        let next_p = points.get(i + 1).map(|n| n.p).or(light_p);
        let wi = match (next_p, light.direction()) {
            (Some(p), _) => (p - here).normalize(),
            (None, Some(dir)) => dir,
            (None, None) => return Err(Malformed),
        };
        let (bsdf, wo_l) = shade(scene, &mut sp, wo).ok_or(WrongSide)?;
        let wi_l = sp.frame.to_local(wi);
        if !consistent_side(wi, sp.ng, wi_l.z) {
            return Err(WrongSide);
        }
        let next_is_light = i + 1 == m - 1;
        match v.kind {
            VertexKind::Specular => {
                let component = v.component.ok_or(Malformed)?;
                // A delta lobe reaches only the direction it fixes, and never a delta light.
                let (dir_l, coefficient) = bsdf.propagate_specular(component, wo_l, TransportMode::Radiance).ok_or(Specular)?;
                if dir_l.dot(wi_l) < DELTA_DIRECTION_COS || (next_is_light && delta_light) {
                    return Err(Specular);
                }
                f *= coefficient;
            }
            _ => {
                f *= bsdf.eval(wo_l, wi_l, TransportMode::Radiance) * wi_l.z.abs();
                // To a point light the 1/d² is in its intensity term below; a direction has none.
                if let (Some(p), false) = (next_p, next_is_light && delta_light) {
                    f *= wi.dot(next_normal(&points, i + 1, &light)).abs() / (p - here).length_squared();
                }
            }
        }
        // The segment to the next vertex runs inside a solid from a transmission into it on.
        let mat = &scene.materials[sp.material as usize];
        // (A light connection's vertex names no component: the whole smooth part connects.)
        if v.component.is_some_and(|c| c.is_transmission()) && mat.has_volume() {
            medium = if wi.dot(sp.ng) < 0.0 { Some(mat.extinction()) } else { None };
        }
        if let (Some(sigma), Some(p)) = (medium, next_p) {
            let d = (p - here).length();
            f *= Rgb::new((-sigma.x * d).exp(), (-sigma.y * d).exp(), (-sigma.z * d).exp());
        }
        if !edge_visible(scene, &sp, points.get(i + 1), &light, wi, time) {
            return Err(Hidden);
        }
        prev = here;
    }

    // The light.
    let towards_eye = match light_p {
        Some(p) => (prev - p).normalize(),
        None => Vec3::ZERO,
    };
    let emitted = match &light {
        LightEnd::Surface { sp, light } => light.emitted_there(sp, towards_eye, &scene.textures),
        LightEnd::Point { light, .. } => light.sample(prev, time).map_or(Rgb::ZERO, |s| s.radiance),
        LightEnd::Environment { env, dir } => env.radiance(*dir),
        LightEnd::Directional { light, .. } => light.sample(prev, time).map_or(Rgb::ZERO, |s| s.radiance),
    };
    f *= emitted;
    Ok(PathContribution { f, film: proj.film })
}

/// The surface at an address at `time`: `Malformed` where the address is not one of the
/// scene's, `Absent` where its instance is hidden then or the point is cut out then (an
/// animated alpha).
fn pose_checked(scene: &Scene, instance: u32, prim: u32, b1: f32, b2: f32, time: f64) -> Result<SurfacePoint, NoPath> {
    let inst = scene.accel.instances.get(instance as usize).ok_or(NoPath::Malformed)?;
    if prim as usize >= scene.accel.meshes[inst.mesh].triangle_count() || !(b1 >= 0.0 && b2 >= 0.0 && b1 + b2 <= 1.0 + 1e-6) {
        return Err(NoPath::Malformed);
    }
    if !inst.shown_at(time) {
        return Err(NoPath::Absent);
    }
    let sp = scene.pose(instance, prim, b1, b2, time);
    if !scene.is_there(&sp) {
        return Err(NoPath::Absent);
    }
    Ok(sp)
}

fn light_end<'s>(scene: &'s Scene, v: &PathVertex, time: f64) -> Result<LightEnd<'s>, NoPath> {
    if let Some(a) = v.surface {
        let index = scene.lights.area_light_of(a.instance).ok_or(NoPath::Malformed)?;
        let Light::Area(light) = &scene.lights.lights[index as usize] else { return Err(NoPath::Malformed) };
        return Ok(LightEnd::Surface { sp: pose_checked(scene, a.instance, a.prim, a.b1, a.b2, time)?, light });
    }
    let light = v.light.and_then(|i| scene.lights.lights.get(i as usize)).ok_or(NoPath::Malformed)?;
    match light {
        Light::Punctual(light) => Ok(LightEnd::Point { light, p: light.position(time) }),
        Light::Environment => scene.environment.as_ref().map(|env| LightEnd::Environment { env, dir: v.p.normalize() }).ok_or(NoPath::Malformed),
        Light::Directional(light) => Ok(LightEnd::Directional { light, dir: -light.direction(time) }),
        Light::Area(_) => Err(NoPath::Malformed),
    }
}

/// The geometric normal of interior vertex `j` (0-based among `points`), or of the light.
fn next_normal(points: &[SurfacePoint], j: usize, light: &LightEnd) -> Vec3 {
    points.get(j).map_or_else(|| light.normal(), |sp| sp.ng)
}

fn camera_edge_visible(scene: &Scene, proj: &Projection, first: Option<&SurfacePoint>, light: &LightEnd, time: f64) -> bool {
    let ray = match (first, light) {
        (Some(sp), _) => sp.offset().segment_to(proj.origin, time),
        (None, LightEnd::Surface { sp, .. }) => sp.offset().segment_to(proj.origin, time),
        (None, _) => {
            let mut r = Ray::new(proj.origin, proj.dir, time);
            r.t_max = f32::INFINITY;
            r
        }
    };
    !scene.occluded(&ray)
}

/// Whether the segment leaving `sp` (turned to the path's side) towards the next interior
/// vertex, or else the light, is free.
fn edge_visible(scene: &Scene, sp: &SurfacePoint, next: Option<&SurfacePoint>, light: &LightEnd, wi: Vec3, time: f64) -> bool {
    let offset = sp.offset();
    let ray = match (next, light) {
        (Some(n), _) => offset.segment_to_surface(&n.offset(), time),
        (None, LightEnd::Surface { sp: l, .. }) => offset.segment_to_surface(&l.offset(), time),
        (None, LightEnd::Point { p, .. }) => offset.segment_to(*p, time),
        (None, LightEnd::Environment { .. } | LightEnd::Directional { .. }) => {
            let mut r = offset.ray(wi, time);
            r.t_max = f32::INFINITY;
            r
        }
    };
    !scene.occluded(&ray)
}
