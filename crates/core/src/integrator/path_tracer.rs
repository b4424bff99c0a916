//! Unidirectional path tracing with next-event estimation and multiple importance sampling.
//!
//! Depth is counted as Mitsuba counts it: `max_depth` is the largest number of path segments
//! from the camera, the light-sampling segment included. max_depth 1 sees emitters only,
//! max_depth 2 adds direct lighting. Russian roulette starts after `rr_depth` interactions with
//! q = min(max(β)·η², 0.95), as Mitsuba does.

use crate::camera::Camera;
use crate::geometry::{GeometricPoint, Hit, Offset, Ray, SurfacePoint};
use crate::light::{Light, LightSample};
use crate::material::{Bsdf, MaterialDesc, SurfaceBsdf, TransportMode};
use crate::math::{is_black, max_component, Rgb, Vec2, Vec3};
use crate::path::{PathRecord, PathVertex, SurfaceAddress, VertexKind};
use crate::rng::{dims, Sampler};
use crate::sampling::power_heuristic;
use crate::scene::Scene;
use std::borrow::Cow;

#[derive(Clone, Copy, Debug)]
pub struct PathTracer {
    pub max_depth: u32,
    /// Next-event estimation with MIS; without it, only BSDF sampling finds lights.
    pub nee: bool,
    pub rr_depth: u32,
}

impl Default for PathTracer {
    fn default() -> Self {
        PathTracer { max_depth: 8, nee: true, rr_depth: 5 }
    }
}

#[derive(Clone, Copy, Debug, Default)]
pub struct SampleStats {
    pub rays: u64,
    /// Estimates dropped because they were not finite.
    pub invalid: u64,
}

/// Turns `sp` to the side of the surface the path is on (frame and ng flipped together, so
/// BSDFs see `wo.z > 0`). Flipping in place instead of copying the frame saves a copy at every
/// hit; only one-sided opaque back faces flip, so the outward `ng` that transmissive BSDFs and
/// the medium test need is kept. `false` means the ray hit the black back face of a one-sided
/// opaque material: it blocks the path and contributes nothing. An `anisotropic` material's
/// frame turns s too, so that the anisotropy direction, (cos, sin) in (s, t), stays the same
/// line on the surface seen from behind (the frame is then left-handed, which BSDFs allow).
fn face_path_side(sp: &mut SurfacePoint, wo: Vec3, two_sided: bool, transmissive: bool, anisotropic: bool) -> bool {
    let front = wo.dot(sp.ng) > 0.0;
    if front || transmissive {
        // Transmissive BSDFs see the inside as wo.z < 0 in the outward frame.
        return true;
    }
    if !two_sided {
        return false;
    }
    if anisotropic {
        sp.frame.s = -sp.frame.s;
    }
    sp.frame.t = -sp.frame.t;
    sp.frame.n = -sp.frame.n;
    sp.ng = -sp.ng;
    true
}

/// Turns the posed point `sp` to the side of the surface `wo` (unit, world, leaving the surface)
/// is on, and gives its BSDF and `wo` in its shading frame; None where a path ends there (the
/// black back face of a one-sided opaque material, or `wo` in the shading plane). The path
/// tracer and path evaluation (`path_eval`) both go through here, so they share one
/// inside/outside rule.
#[inline(always)]
pub(crate) fn shade<'s>(scene: &'s Scene, sp: &mut SurfacePoint, wo: Vec3) -> Option<(Cow<'s, SurfaceBsdf>, Vec3)> {
    let mat = &scene.materials[sp.material as usize];
    if !face_path_side(sp, wo, mat.is_two_sided(), mat.is_transmissive(), mat.has_anisotropy()) {
        return None;
    }
    let bsdf = scene.bsdf_at(sp);
    let wo_l = sp.frame.to_local(wo);
    if wo_l.z == 0.0 {
        return None;
    }
    Some((bsdf, wo_l))
}

/// The leak guard used wherever a direction leaves a surface: the side of the geometric surface
/// must agree with the side of the shading normal.
#[inline]
pub fn consistent_side(w_world: Vec3, ng: Vec3, w_local_z: f32) -> bool {
    w_world.dot(ng) * w_local_z > 0.0
}

/// The shadow ray from a vertex's offset origin to a light sample.
#[inline(always)]
pub(super) fn shadow_ray(offset: &Offset, ls: &LightSample, time: f64) -> Ray {
    match &ls.surface {
        Some(lsp) => offset.segment_to_surface(&lsp.offset(), time),
        // A point or spot light; directional lights, like the environment, are at infinity.
        None if ls.delta && ls.dist.is_finite() => offset.segment_to(ls.p, time),
        None => {
            let mut r = offset.ray(ls.wi, time);
            r.t_max = f32::INFINITY;
            r
        }
    }
}

fn surface_vertex(sp: &SurfacePoint) -> PathVertex {
    PathVertex { kind: VertexKind::Diffuse, ns: sp.frame.n, ..light_vertex(&sp.geometric()) }
}

/// Emission is defined by the geometric normal, and light points sampled for NEE have no
/// shading normal: light vertices carry ng as their normal, hit or sampled.
fn light_vertex(lp: &GeometricPoint) -> PathVertex {
    PathVertex {
        kind: VertexKind::Light,
        surface: Some(SurfaceAddress { instance: lp.instance, prim: lp.prim, b1: lp.b1, b2: lp.b2 }),
        p: lp.p,
        ng: lp.ng,
        ns: lp.ng,
        material: lp.material,
        light: None,
        component: None,
        lobe_probability: 1.0,
        pdf_fwd: 0.0,
        pdf_rev: 0.0,
    }
}

/// The light vertex of the environment (`light`) seen in direction `dir`.
fn environment_vertex(dir: Vec3, light: Option<u32>, pdf_fwd: f32, pdf_rev: f32) -> PathVertex {
    let d = dir.normalize();
    PathVertex { kind: VertexKind::Light, surface: None, p: d, ng: -d, ns: -d, material: u32::MAX, light, component: None, lobe_probability: 1.0, pdf_fwd, pdf_rev }
}

/// Where sampled paths go besides the pixel estimate (for energy redistribution seeds).
pub trait PathSink {
    fn push(&mut self, record: PathRecord);
}

impl PathSink for Vec<PathRecord> {
    fn push(&mut self, record: PathRecord) {
        Vec::push(self, record)
    }
}

/// A path between two vertices: what the next vertex needs to know of the ones before it.
#[derive(Clone, Copy, Debug)]
pub struct PathState {
    /// The ray to the next vertex.
    pub ray: Ray,
    /// Radiance gathered so far.
    pub l: Rgb,
    pub(super) beta: Rgb,
    pub(super) eta_scale: f32,
    pub(super) prev_delta: bool,
    pub(super) prev_pdf: f32,
    pub(super) prev_p: Vec3,
    /// Extinction of the solid the ray travels in.
    pub(super) medium: Option<Rgb>,
    /// Vertices so far, the camera's not counted.
    pub(super) depth: u32,
    pub(super) time: f64,
}

impl PathState {
    pub fn new(primary: Ray) -> PathState {
        PathState {
            ray: primary,
            l: Rgb::ZERO,
            beta: Rgb::ONE,
            eta_scale: 1.0,
            prev_delta: true,
            prev_pdf: 0.0,
            prev_p: primary.o,
            medium: None,
            depth: 0,
            time: primary.time,
        }
    }
}

/// A light connection from a vertex, waiting for its shadow ray: the path gains `contribution`
/// unless something blocks `shadow`.
#[derive(Clone, Copy, Debug)]
pub struct Connection {
    pub shadow: Ray,
    pub contribution: Rgb,
}

/// A surface vertex between arriving and scattering: the posed point turned to the path's side,
/// the direction back along the path in its shading frame, where rays leave from, and the BSDF.
#[derive(Clone)]
pub struct Vertex<'s> {
    pub sp: SurfacePoint,
    pub wo_l: Vec3,
    pub offset: Offset,
    pub bsdf: Cow<'s, SurfaceBsdf>,
    mat: &'s MaterialDesc,
    /// The vertex as recorded (only when recording).
    here: Option<PathVertex>,
}

/// The vertices of a path being traced and where its contributing paths go (energy
/// redistribution seeds).
pub struct Recorder<'a> {
    sink: &'a mut dyn PathSink,
    /// The camera the primary ray left (at the film's resolution), for the first vertex's density.
    camera: &'a Camera,
    film: Vec2,
    frame: u32,
    tau: f64,
    vertices: Vec<PathVertex>,
    /// The product of the Russian roulette survival probabilities so far.
    roulette: f32,
    /// A light connection's record until its shadow ray is answered: the vertices before it,
    /// its last two vertices, its MIS weight and the roulette product it was made with.
    pending: Option<(usize, [PathVertex; 2], f32, f32)>,
}

impl<'a> Recorder<'a> {
    /// `tau` is the path's time within its frame's shutter.
    pub fn new(sink: &'a mut dyn PathSink, camera: &'a Camera, film: Vec2, frame: u32, tau: f64, primary: &Ray) -> Recorder<'a> {
        let eye = PathVertex {
            kind: VertexKind::Eye,
            surface: None,
            p: primary.o,
            ng: primary.d,
            ns: primary.d,
            material: u32::MAX,
            light: None,
            component: None,
            lobe_probability: 1.0,
            pdf_fwd: 1.0,
            pdf_rev: 0.0,
        };
        Recorder { sink, camera, film, frame, tau, vertices: vec![eye], roulette: 1.0, pending: None }
    }

    /// Records the path made of the first `prefix` vertices and `tail` (ending on the light).
    fn emit(&mut self, prefix: usize, tail: &[PathVertex], estimate: Rgb, mis_weight: f32, roulette: f32) {
        let vertices = [&self.vertices[..prefix], tail].concat();
        self.sink.push(PathRecord { vertices, estimate, mis_weight, roulette, film: self.film, frame: self.frame, tau: self.tau });
    }

    /// `pdf_fwd` of the surface point `gp` that `path.ray` reached.
    fn arrival_pdf(&self, path: &PathState, gp: &GeometricPoint) -> f32 {
        if path.depth == 0 {
            return self.camera.project(gp.p, path.time).map_or(0.0, |proj| self.camera.area_density(&proj, gp.ng));
        }
        if path.prev_delta {
            return path.prev_pdf;
        }
        let d = gp.p - path.prev_p;
        let dist2 = d.length_squared();
        path.prev_pdf * d.dot(gp.ng).abs() / (dist2 * dist2.sqrt())
    }

    /// `pdf_fwd` of the direction `dir` in which `path.ray` left the scene.
    fn escape_pdf(&self, path: &PathState, dir: Vec3) -> f32 {
        if path.depth == 0 {
            return self.camera.project_direction(dir, path.time).map_or(0.0, |proj| self.camera.solid_angle_density(&proj));
        }
        path.prev_pdf
    }
}

impl PathTracer {
    /// Radiance estimate along a primary ray. When `recorder` is given, every contributing path
    /// (each light connection and each emitter hit) is also recorded with its vertices.
    pub fn radiance(&self, scene: &Scene, primary: Ray, sampler: &mut impl Sampler, stats: &mut SampleStats, mut recorder: Option<&mut Recorder>) -> Rgb {
        let mut path = PathState::new(primary);
        while path.depth < self.max_depth {
            stats.rays += 1;
            let hit = scene.intersect(&path.ray);
            let mut connection = None;
            let goes_on = self.bounce(scene, &mut path, hit, sampler, &mut connection, recorder.as_deref_mut());
            if let Some(c) = connection {
                stats.rays += 1;
                let visible = !scene.occluded(&c.shadow);
                self.connect(&mut path, c, visible, recorder.as_deref_mut());
            }
            if !goes_on {
                break;
            }
        }
        path.l
    }

    /// Adds a light connection's contribution once its shadow ray is answered.
    #[inline(always)]
    pub fn connect(&self, path: &mut PathState, c: Connection, visible: bool, recorder: Option<&mut Recorder>) {
        let pending = recorder.and_then(|r| r.pending.take().map(|p| (r, p)));
        if visible {
            path.l += c.contribution;
            if let Some((r, (prefix, tail, w, roulette))) = pending {
                r.emit(prefix, &tail, c.contribution, w, roulette);
            }
        }
    }

    /// One vertex: the path meets `hit` (the closest hit of `path.ray`, or nothing). Adds the
    /// emission found there, leaves a light connection to test in `connection`, samples the
    /// BSDF for the next ray and returns whether the path goes on along `path.ray`.
    ///
    /// The shadow ray is left to the caller so that many paths' shadow rays can be traced
    /// together; its contribution must be added (`connect`) before the next call.
    #[inline(always)]
    pub fn bounce(
        &self,
        scene: &Scene,
        path: &mut PathState,
        hit: Option<Hit>,
        sampler: &mut impl Sampler,
        connection: &mut Option<Connection>,
        mut recorder: Option<&mut Recorder>,
    ) -> bool {
        match self.arrive(scene, path, hit, recorder.as_deref_mut()) {
            Some(vertex) => self.scatter(scene, path, vertex, sampler, connection, recorder),
            None => false,
        }
    }

    /// The first half of a vertex: the path meets `hit`, gathers the emission found there, and
    /// comes back with the vertex to scatter from, or `None` where it ends (no hit, the depth
    /// limit, a black back face).
    #[inline(always)]
    pub fn arrive<'s>(&self, scene: &'s Scene, path: &mut PathState, hit: Option<Hit>, mut recorder: Option<&mut Recorder>) -> Option<Vertex<'s>> {
        let accel = &scene.accel;
        let ray = path.ray;
        let Some(hit) = hit else {
            if let Some(env) = &scene.environment {
                let le = env.radiance(ray.d);
                if !is_black(le) {
                    let w = if path.prev_delta || !self.nee { 1.0 } else { power_heuristic(path.prev_pdf, scene.lights.pdf_environment(env, ray.d, path.time)) };
                    let c = path.beta * le * w;
                    path.l += c;
                    if let Some(r) = recorder {
                        let lv = environment_vertex(ray.d, scene.lights.environment_light(), r.escape_pdf(path, ray.d), scene.lights.pdf_environment(env, ray.d, path.time));
                        r.emit(r.vertices.len(), &[lv], c, w, r.roulette);
                    }
                }
            }
            return None;
        };
        let mut sp = scene.pose_hit(&hit, path.time);
        if let Some(sigma) = path.medium {
            let d = hit.t * ray.d.length();
            path.beta *= Rgb::new((-sigma.x * d).exp(), (-sigma.y * d).exp(), (-sigma.z * d).exp());
        }
        let wo = -ray.d.normalize();
        let mat = &scene.materials[sp.material as usize];

        // Emission found by the BSDF-sampled ray (or the camera ray): the instances that are
        // area lights are those of emissive materials (asked of the light table, since an
        // animated emission's `is_emissive` goes through all of its keys).
        if let Some(li) = scene.lights.area_light_of(sp.instance) {
            if let Light::Area(area) = &scene.lights.lights[li as usize] {
                let le = area.emitted(&sp, wo, &scene.textures);
                if !is_black(le) {
                    let w = if path.prev_delta || !self.nee { 1.0 } else { power_heuristic(path.prev_pdf, scene.lights.pdf_area_hit(accel, path.prev_p, &sp.geometric(), path.time)) };
                    let c = path.beta * le * w;
                    path.l += c;
                    if let Some(r) = recorder.as_deref_mut() {
                        let gp = sp.geometric();
                        let lv = PathVertex { light: Some(li), pdf_fwd: r.arrival_pdf(path, &gp), pdf_rev: scene.lights.pdf_light_point(accel, &gp, path.time), ..light_vertex(&gp) };
                        r.emit(r.vertices.len(), &[lv], c, w, r.roulette);
                    }
                }
            }
        }
        if path.depth + 1 >= self.max_depth {
            return None;
        }
        // Recorded as posed, before the frame is turned to the path's side.
        let here = recorder.as_ref().map(|r| PathVertex { pdf_fwd: r.arrival_pdf(path, &sp.geometric()), ..surface_vertex(&sp) });
        let (bsdf, wo_l) = shade(scene, &mut sp, wo)?;
        // The shadow ray and the continuation ray leave from here.
        let offset = sp.offset();
        Some(Vertex { sp, wo_l, offset, bsdf, mat, here })
    }

    /// The second half of a vertex: next-event estimation, then sampling the BSDF for the next
    /// ray and Russian roulette. Returns whether the path goes on along `path.ray`.
    #[inline(always)]
    pub fn scatter(
        &self,
        scene: &Scene,
        path: &mut PathState,
        vertex: Vertex,
        sampler: &mut impl Sampler,
        connection: &mut Option<Connection>,
        mut recorder: Option<&mut Recorder>,
    ) -> bool {
        let accel = &scene.accel;
        let (depth, time) = (path.depth, path.time);
        let Vertex { sp, wo_l, offset, bsdf, mat, mut here } = vertex;
        let bsdf = &*bsdf;

        // Next-event estimation: one light point, MIS-weighted against BSDF sampling.
        if self.nee && bsdf.has_smooth() {
            let u_sel = sampler.get(dims::bounce(depth, dims::LIGHT_SELECT));
            let (u0, u1) = sampler.get2(dims::bounce(depth, dims::LIGHT_POINT));
            if let Some(ls) = scene.lights.sample(accel, &scene.textures, scene.environment.as_ref(), sp.p, time, u_sel, Vec2::new(u0, u1)) {
                let wi_l = sp.frame.to_local(ls.wi);
                if !is_black(ls.radiance) && ls.pdf > 0.0 && consistent_side(ls.wi, sp.ng, wi_l.z) {
                    let f = bsdf.eval(wo_l, wi_l, TransportMode::Radiance) * wi_l.z.abs();
                    if !is_black(f) {
                        let shadow = shadow_ray(&offset, &ls, sp.time);
                        let w = if ls.delta { 1.0 } else { power_heuristic(ls.pdf, bsdf.pdf(wo_l, wi_l, TransportMode::Radiance)) };
                        *connection = Some(Connection { shadow, contribution: path.beta * f * ls.radiance * (w / ls.pdf) });
                        if let (Some(r), Some(h)) = (recorder.as_deref_mut(), here) {
                            let lv = match &ls.surface {
                                Some(lsp) => {
                                    let pdf = scene.lights.pdf_light_point(accel, lsp, time);
                                    PathVertex { light: Some(ls.light), pdf_fwd: pdf, pdf_rev: pdf, ..light_vertex(lsp) }
                                }
                                // A point or spot light.
                                None if ls.delta && ls.dist.is_finite() => {
                                    PathVertex { kind: VertexKind::Light, surface: None, p: ls.p, ng: -ls.wi, ns: -ls.wi, material: u32::MAX, light: Some(ls.light), component: None, lobe_probability: 1.0, pdf_fwd: ls.pdf, pdf_rev: ls.pdf }
                                }
                                // The environment or a directional light.
                                None => environment_vertex(ls.wi, Some(ls.light), ls.pdf, ls.pdf),
                            };
                            r.pending = Some((r.vertices.len(), [h, lv], w, r.roulette));
                        }
                    }
                }
            }
        }

        // Continue the path by sampling the BSDF.
        let u_lobe = sampler.get(dims::bounce(depth, dims::BSDF_LOBE));
        let (u0, u1) = sampler.get2(dims::bounce(depth, dims::BSDF_DIR));
        let Some(bs) = bsdf.sample(wo_l, u_lobe, Vec2::new(u0, u1), TransportMode::Radiance) else { return false };
        let wi = sp.frame.to_world(bs.wi);
        if !consistent_side(wi, sp.ng, bs.wi.z) || is_black(bs.weight) {
            return false;
        }
        path.beta *= bs.weight;
        if bs.component.is_transmission() {
            path.eta_scale *= bs.eta * bs.eta;
            if mat.has_volume() {
                // Entering the solid when leaving through the back of its outward face.
                path.medium = if wi.dot(sp.ng) < 0.0 { Some(mat.extinction()) } else { None };
            }
        }
        path.prev_delta = bs.is_delta();
        path.prev_pdf = bs.pdf;
        path.prev_p = sp.p;
        if let (Some(r), Some(v)) = (recorder.as_deref_mut(), here.as_mut()) {
            v.kind = if bs.is_delta() { VertexKind::Specular } else { VertexKind::Diffuse };
            v.component = Some(bs.component);
            v.lobe_probability = if bs.is_delta() { bs.pdf } else { 1.0 };
            r.vertices.push(*v);
        }
        path.ray = offset.ray(wi, sp.time);

        if depth + 1 >= self.rr_depth {
            let q = (max_component(path.beta) * path.eta_scale).min(0.95);
            if sampler.get(dims::bounce(depth, dims::ROULETTE)) >= q {
                return false;
            }
            path.beta /= q;
            if let Some(r) = recorder {
                r.roulette *= q;
            }
        }
        path.depth += 1;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Frame, Vec2};

    /// Seen from behind, a doubleSided surface's frame turns to the path's side; for an
    /// anisotropic material the anisotropy direction stays the same line on the surface.
    #[test]
    fn a_back_face_keeps_the_anisotropy_line() {
        let frame = Frame::from_normal_tangent(Vec3::Z, Vec3::X, 1.0);
        let sp = SurfacePoint {
            p: Vec3::ZERO,
            p_error: Vec3::ZERO,
            ng: Vec3::Z,
            frame,
            uv: Vec2::ZERO,
            instance: 0,
            prim: 0,
            b1: 0.0,
            b2: 0.0,
            time: 0.0,
            material: 0,
            triangle_area: 1.0,
        };
        let wo = Vec3::new(0.3, 0.2, -1.0).normalize();
        let direction = Vec2::from_angle(0.6);
        let line = |f: &Frame| f.to_world(direction.extend(0.0));
        for anisotropic in [false, true] {
            let mut back = sp;
            assert!(face_path_side(&mut back, wo, true, false, anisotropic));
            assert!(back.frame.to_local(wo).z > 0.0 && back.ng == -sp.ng);
            let turned = line(&back.frame);
            let same_line = turned.cross(line(&sp.frame)).length() < 1e-6;
            assert_eq!(same_line, anisotropic, "anisotropic {anisotropic}: {turned} vs {}", line(&sp.frame));
        }
        let mut one_sided = sp;
        assert!(!face_path_side(&mut one_sided, wo, false, false, true));
    }
}
