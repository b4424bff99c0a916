//! Scattering many Lambertian vertices at once.
//!
//! The row renderer gathers the paths of a stage that stand on plain Lambertian surfaces (the
//! walls of most interiors) into arrays, one value per path, and runs the arithmetic of their
//! second half-vertex (random numbers, the light connection's BSDF value and MIS weight, the
//! cosine-weighted direction and Russian roulette) as loops over those arrays without branches,
//! which the compiler turns into 8- or 16-wide vector code. What depends on the scene's data
//! (choosing a light point, building rays) is still done path by path.
//!
//! Every lane computes exactly what `PathTracer::scatter` computes for its path: the loops call
//! the same functions, whose operations and their order are the same in vector registers, so the
//! images are bit for bit those of the scalar vertex (a test holds the two to that).

use super::path_tracer::{consistent_side, Connection, PathState, Vertex};
use super::PathTracer;
use crate::geometry::isa::Isa;
use crate::geometry::Offset;
use crate::light::area::seen_from;
use crate::light::{Chosen, LightSample};
use crate::material::{Bsdf, Lambert, TransportMode};
use crate::math::{is_black, max_component, Frame, Rgb, Vec2, Vec3};
use crate::rng::{dims, uniform_at};
use crate::sampling::{cosine_hemisphere, cosine_hemisphere_pdf, power_heuristic};
use crate::scene::Scene;

/// The most paths in one batch (a row's paths in flight).
pub const LANES: usize = 64;

// The lane loops.
const DRAW_NUMBERS: u8 = 0;
const LAMBERT_ARITHMETIC: u8 = 1;

/// Three coordinates of every lane.
#[derive(Clone, Copy)]
struct Lanes3 {
    x: [f32; LANES],
    y: [f32; LANES],
    z: [f32; LANES],
}

impl Lanes3 {
    const ZERO: Lanes3 = Lanes3 { x: [0.0; LANES], y: [0.0; LANES], z: [0.0; LANES] };

    #[inline(always)]
    fn get(&self, j: usize) -> Vec3 {
        Vec3::new(self.x[j], self.y[j], self.z[j])
    }

    #[inline(always)]
    fn set(&mut self, j: usize, v: Vec3) {
        (self.x[j], self.y[j], self.z[j]) = (v.x, v.y, v.z);
    }
}

/// The Lambertian vertices of one stage, one lane each.
pub struct DiffuseLanes {
    isa: Isa,
    len: usize,
    /// The row's lane each entry came from.
    lane: [usize; LANES],
    key: [u64; LANES],
    depth: [u32; LANES],
    time: [f64; LANES],
    p: Lanes3,
    offset: [Offset; LANES],
    frame_s: Lanes3,
    frame_t: Lanes3,
    frame_n: Lanes3,
    ng: Lanes3,
    wo: Lanes3,
    albedo: Lanes3,
    /// Throughput: before scattering, then after it.
    beta: Lanes3,
    eta_scale: [f32; LANES],
    // Random numbers of the vertex's dimensions.
    u_select: [f32; LANES],
    u_light: [Vec2; LANES],
    u_dir0: [f32; LANES],
    u_dir1: [f32; LANES],
    u_roulette: [f32; LANES],
    // The light point found for each lane: on an area light (seen from the vertex in the lane
    // loop), or a whole sample of another light (radiance and pdf zero where there is none).
    on_area: [bool; LANES],
    area_p: Lanes3,
    area_ng: Lanes3,
    area_two_sided: [bool; LANES],
    area_pdf: [f32; LANES],
    select_pmf: [f32; LANES],
    area_offset: [Offset; LANES],
    light: [Option<LightSample>; LANES],
    light_wi: Lanes3,
    light_radiance: Lanes3,
    light_pdf: [f32; LANES],
    light_delta: [bool; LANES],
    // What the arithmetic gives.
    contribution: Lanes3,
    connects: [bool; LANES],
    direction: Lanes3,
    bsdf_pdf: [f32; LANES],
    goes_on: [bool; LANES],
}

impl DiffuseLanes {
    pub fn new() -> Box<DiffuseLanes> {
        Self::with_isa(Isa::detect())
    }

    /// Lanes whose loops run on `isa` (one this machine has: `Isa` names no other).
    pub fn with_isa(isa: Isa) -> Box<DiffuseLanes> {
        Box::new(DiffuseLanes {
            isa,
            len: 0,
            lane: [0; LANES],
            key: [0; LANES],
            depth: [0; LANES],
            time: [0.0; LANES],
            p: Lanes3::ZERO,
            offset: [Offset::new(Vec3::ZERO, Vec3::ZERO, Vec3::Z); LANES],
            frame_s: Lanes3::ZERO,
            frame_t: Lanes3::ZERO,
            frame_n: Lanes3::ZERO,
            ng: Lanes3::ZERO,
            wo: Lanes3::ZERO,
            albedo: Lanes3::ZERO,
            beta: Lanes3::ZERO,
            eta_scale: [0.0; LANES],
            u_select: [0.0; LANES],
            u_light: [Vec2::ZERO; LANES],
            u_dir0: [0.0; LANES],
            u_dir1: [0.0; LANES],
            u_roulette: [0.0; LANES],
            on_area: [false; LANES],
            area_p: Lanes3::ZERO,
            area_ng: Lanes3::ZERO,
            area_two_sided: [false; LANES],
            area_pdf: [0.0; LANES],
            select_pmf: [0.0; LANES],
            area_offset: [Offset::new(Vec3::ZERO, Vec3::ZERO, Vec3::Z); LANES],
            light: [None; LANES],
            light_wi: Lanes3::ZERO,
            light_radiance: Lanes3::ZERO,
            light_pdf: [0.0; LANES],
            light_delta: [false; LANES],
            contribution: Lanes3::ZERO,
            connects: [false; LANES],
            direction: Lanes3::ZERO,
            bsdf_pdf: [0.0; LANES],
            goes_on: [false; LANES],
        })
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// The row lane of entry `j`.
    pub fn lane(&self, j: usize) -> usize {
        self.lane[j]
    }

    /// Adds the vertex of row lane `lane`, whose BSDF is `lambert` and whose random stream has
    /// hashed key `key`. At most `LANES` may be added between clears.
    #[inline(always)]
    pub fn push(&mut self, lane: usize, path: &PathState, key: u64, vertex: &Vertex, lambert: &Lambert) {
        let j = self.len;
        self.len += 1;
        self.lane[j] = lane;
        self.key[j] = key;
        self.depth[j] = path.depth;
        self.time[j] = path.time;
        self.p.set(j, vertex.sp.p);
        self.offset[j] = vertex.offset;
        self.frame_s.set(j, vertex.sp.frame.s);
        self.frame_t.set(j, vertex.sp.frame.t);
        self.frame_n.set(j, vertex.sp.frame.n);
        self.ng.set(j, vertex.sp.ng);
        self.wo.set(j, vertex.wo_l);
        self.albedo.set(j, lambert.albedo);
        self.beta.set(j, path.beta);
        self.eta_scale[j] = path.eta_scale;
    }

    /// Scatters every vertex added: next-event estimation (with `pt.nee`, which the caller
    /// checks), the cosine-weighted continuation and roulette. `apply` then hands each lane's
    /// result to its path.
    pub fn scatter(&mut self, pt: &PathTracer, scene: &Scene) {
        self.run::<DRAW_NUMBERS>(pt);
        let accel = &scene.accel;
        for j in 0..self.len {
            let chosen = scene.lights.choose(accel, &scene.textures, scene.environment.as_ref(), self.p.get(j), self.time[j], self.u_select[j], self.u_light[j]);
            self.on_area[j] = matches!(chosen, Chosen::Area { .. });
            self.light[j] = None;
            match chosen {
                Chosen::Area { point, pmf } => {
                    self.area_p.set(j, point.sp.p);
                    self.area_ng.set(j, point.sp.ng);
                    self.area_two_sided[j] = point.two_sided;
                    self.area_pdf[j] = point.pdf_area;
                    self.select_pmf[j] = pmf;
                    self.area_offset[j] = point.sp.offset();
                    self.light_radiance.set(j, point.radiance);
                    self.light_delta[j] = false;
                }
                Chosen::Whole(ls) => {
                    self.light[j] = Some(ls);
                    self.light_wi.set(j, ls.wi);
                    self.light_radiance.set(j, ls.radiance);
                    self.light_pdf[j] = ls.pdf;
                    self.light_delta[j] = ls.delta;
                }
                Chosen::Nothing => {
                    self.light_radiance.set(j, Rgb::ZERO);
                    self.light_pdf[j] = 0.0;
                    self.light_delta[j] = false;
                }
            }
        }
        self.run::<LAMBERT_ARITHMETIC>(pt);
    }

    /// Runs lane loop `STAGE` compiled for the widest vector set this machine has.
    #[inline(always)]
    fn run<const STAGE: u8>(&mut self, pt: &PathTracer) {
        #[cfg(target_arch = "x86_64")]
        {
            if self.isa.avx512() {
                // SAFETY: `Isa::detect` found these sets on this machine.
                return unsafe { run_avx512::<STAGE>(self, pt) };
            }
            if self.isa.avx2() {
                // SAFETY: as above.
                return unsafe { run_avx2::<STAGE>(self, pt) };
            }
        }
        self.stage::<STAGE>(pt)
    }

    #[inline(always)]
    fn stage<const STAGE: u8>(&mut self, pt: &PathTracer) {
        match STAGE {
            DRAW_NUMBERS => self.draw_numbers(),
            _ => self.lambert_arithmetic(pt),
        }
    }

    /// The vertex's random numbers (`scatter`'s draws; the lobe number is not drawn, as a
    /// Lambertian BSDF ignores it, and the streams are addressed, so skipping it changes nothing).
    #[inline(always)]
    fn draw_numbers(&mut self) {
        for j in 0..LANES {
            let (key, depth) = (self.key[j], self.depth[j]);
            self.u_select[j] = uniform_at(key, dims::bounce(depth, dims::LIGHT_SELECT));
            self.u_light[j] = Vec2::new(uniform_at(key, dims::bounce(depth, dims::LIGHT_POINT)), uniform_at(key, dims::bounce(depth, dims::LIGHT_POINT) + 1));
            self.u_dir0[j] = uniform_at(key, dims::bounce(depth, dims::BSDF_DIR));
            self.u_dir1[j] = uniform_at(key, dims::bounce(depth, dims::BSDF_DIR) + 1);
            self.u_roulette[j] = uniform_at(key, dims::bounce(depth, dims::ROULETTE));
        }
    }

    /// `scatter`'s arithmetic for a Lambertian BSDF. Every value is computed in every lane, the
    /// unused ones too, and then chosen: loops without branches, over a fixed number of lanes
    /// (which lets the compiler see that the arrays do not overlap), vectorize.
    #[inline(always)]
    fn lambert_arithmetic(&mut self, pt: &PathTracer) {
        const MODE: TransportMode = TransportMode::Radiance;
        // The light connection: BSDF value, MIS weight and contribution.
        for j in 0..LANES {
            let (frame, ng, wo, bsdf) = self.surface(j);
            // An area point is seen from the vertex here (`AreaLight::sample`'s second half).
            let seen = seen_from(self.area_p.get(j), self.area_ng.get(j), self.light_radiance.get(j), self.area_two_sided[j], self.area_pdf[j], self.p.get(j));
            let area_pdf = if seen.valid { seen.pdf * self.select_pmf[j] } else { 0.0 };
            let on_area = self.on_area[j];
            let wi = if on_area { seen.wi } else { self.light_wi.get(j) };
            let radiance = if on_area { seen.radiance } else { self.light_radiance.get(j) };
            let pdf = if on_area { area_pdf } else { self.light_pdf[j] };
            let wi_l = frame.to_local(wi);
            let f = bsdf.eval(wo, wi_l, MODE) * wi_l.z.abs();
            let mis = power_heuristic(pdf, bsdf.pdf(wo, wi_l, MODE));
            let w = if self.light_delta[j] { 1.0 } else { mis };
            self.connects[j] = !is_black(radiance) & (pdf > 0.0) & consistent_side(wi, ng, wi_l.z) & !is_black(f);
            self.contribution.set(j, self.beta.get(j) * f * radiance * (w / pdf));
        }
        // The continuation: `Lambert::sample`, the leak guard, then roulette.
        for j in 0..LANES {
            let (frame, ng, wo, bsdf) = self.surface(j);
            let local = cosine_hemisphere(Vec2::new(self.u_dir0[j], self.u_dir1[j]));
            let bsdf_pdf = cosine_hemisphere_pdf(local.z);
            let dir = frame.to_world(local);
            let sampled = (wo.z > 0.0) & (bsdf_pdf > 0.0) & consistent_side(dir, ng, local.z) & !is_black(bsdf.albedo);
            let beta = self.beta.get(j) * bsdf.albedo;
            let q = (max_component(beta) * self.eta_scale[j]).min(0.95);
            let roulette = self.depth[j] + 1 >= pt.rr_depth;
            let survives = !roulette | (self.u_roulette[j] < q);
            let beta_q = beta / q;
            self.goes_on[j] = sampled & survives;
            self.beta.set(j, if roulette { beta_q } else { beta });
            self.direction.set(j, dir);
            self.bsdf_pdf[j] = bsdf_pdf;
        }
    }

    /// Lane `j`'s shading frame, geometric normal, direction back along the path (local) and BSDF.
    #[inline(always)]
    fn surface(&self, j: usize) -> (Frame, Vec3, Vec3, Lambert) {
        let frame = Frame { s: self.frame_s.get(j), t: self.frame_t.get(j), n: self.frame_n.get(j) };
        (frame, self.ng.get(j), self.wo.get(j), Lambert { albedo: self.albedo.get(j) })
    }

    /// Hands entry `j`'s result to its path: the light connection to test, and the next ray.
    /// Returns whether the path goes on.
    #[inline(always)]
    pub fn apply(&self, j: usize, path: &mut PathState, connection: &mut Option<Connection>) -> bool {
        if self.connects[j] {
            let shadow = match &self.light[j] {
                _ if self.on_area[j] => Some(self.offset[j].segment_to_surface(&self.area_offset[j], self.time[j])),
                Some(ls) => Some(shadow_ray(&self.offset[j], ls, self.time[j])),
                None => None,
            };
            if let Some(shadow) = shadow {
                *connection = Some(Connection { shadow, contribution: self.contribution.get(j) });
            }
        }
        if !self.goes_on[j] {
            return false;
        }
        path.beta = self.beta.get(j);
        path.prev_delta = false;
        path.prev_pdf = self.bsdf_pdf[j];
        path.prev_p = self.p.get(j);
        path.ray = self.offset[j].ray(self.direction.get(j), self.time[j]);
        path.depth += 1;
        true
    }
}

/// The shadow ray from a vertex's offset origin to a light sample.
#[inline(always)]
pub(super) fn shadow_ray(offset: &Offset, ls: &LightSample, time: f64) -> crate::geometry::Ray {
    match &ls.surface {
        Some(lsp) => offset.segment_to_surface(&lsp.offset(), time),
        None if ls.delta => offset.segment_to(ls.p, time),
        None => {
            let mut r = offset.ray(ls.wi, time);
            r.t_max = f32::INFINITY;
            r
        }
    }
}

// Each stage compiled once per vector set: everything it calls is inlined into these.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn run_avx2<const STAGE: u8>(lanes: &mut DiffuseLanes, pt: &PathTracer) {
    lanes.stage::<STAGE>(pt)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,avx512f,avx512dq,avx512vl,avx512bw")]
unsafe fn run_avx512<const STAGE: u8>(lanes: &mut DiffuseLanes, pt: &PathTracer) {
    lanes.stage::<STAGE>(pt)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::isa::Isa;
    use crate::light::environment::Environment;
    use crate::material::SurfaceBsdf;
    use crate::rng::{IndependentSampler, Sampler, StreamKey};
    use crate::scene::gltf_import::load_gltf;

    /// Every lane scatters bit for bit what `PathTracer::scatter` gives its vertex (the next ray,
    /// throughput, pdf, whether the path goes on, the light connection), on every vector set this
    /// machine has: Lambertian vertices at all depths (roulette included) of the Cornell box and
    /// of the demo's moving scene, with area lights only and with point, spot and environment
    /// lights added (the lights sampled whole).
    #[test]
    fn lanes_scatter_what_the_scalar_vertex_scatters() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../");
        let with_other_lights = |mut desc: crate::scene::SceneDesc| {
            desc.punctual_lights = load_gltf(&format!("{dir}tests/data/gltf/lights.gltf")).unwrap().punctual_lights;
            desc.environment = Some(Environment::Constant(Rgb::new(0.3, 0.4, 0.5)));
            desc
        };
        let scenes = [
            load_gltf(&format!("{dir}scenes/cornell_static.gltf")).unwrap(),
            load_gltf(&format!("{dir}scenes/cornell.gltf")).unwrap(),
            with_other_lights(load_gltf(&format!("{dir}scenes/cornell_static.gltf")).unwrap()),
        ];
        for (s, desc) in scenes.into_iter().enumerate() {
            let scene = Scene::build(desc, None).unwrap();
            let camera = scene.camera.with_resolution(64, 64);
            let pt = PathTracer::default();
            for isa in Isa::available() {
                let (mut compared, mut deep, mut connected, mut whole) = (0, 0, 0, 0);
                let mut next_sample = 0u64;
                let mut camera_path = || {
                    next_sample += 1;
                    let mut sampler = IndependentSampler::new(StreamKey { seed: 5, iteration: 0, frame: 0, unit: next_sample, sample: 0 });
                    let film = Vec2::new(sampler.get(0) * 64.0, sampler.get(1) * 64.0);
                    (PathState::new(camera.generate_ray(film, 0.4 + 0.1 * sampler.get(4) as f64)), sampler)
                };
                let mut paths: Vec<_> = (0..LANES).map(|_| camera_path()).collect();
                for _ in 0..40 {
                    let mut lanes = DiffuseLanes::with_isa(isa);
                    let mut expected = Vec::new();
                    let mut goes_on = [false; LANES];
                    for (i, (path, sampler)) in paths.iter_mut().enumerate() {
                        let hit = scene.accel.intersect(&path.ray);
                        let Some(vertex) = pt.arrive(&scene, path, hit, None) else { continue };
                        match &*vertex.bsdf {
                            SurfaceBsdf::Lambert(lambert) => {
                                let (mut scalar_path, mut scalar_sampler, mut scalar_connection) = (*path, *sampler, None);
                                let scalar_goes_on = pt.scatter(&scene, &mut scalar_path, vertex.clone(), &mut scalar_sampler, &mut scalar_connection, None);
                                lanes.push(i, path, sampler.key(), &vertex, lambert);
                                expected.push((scalar_path, scalar_connection, scalar_goes_on));
                            }
                            _ => goes_on[i] = pt.scatter(&scene, path, vertex, sampler, &mut None, None),
                        }
                    }
                    lanes.scatter(&pt, &scene);
                    for (j, (scalar_path, scalar_connection, scalar_goes_on)) in expected.into_iter().enumerate() {
                        let i = lanes.lane(j);
                        let (depth, mut connection) = (paths[i].0.depth, None);
                        goes_on[i] = lanes.apply(j, &mut paths[i].0, &mut connection);
                        let at = format!("scene {s}, {isa:?}, depth {depth}");
                        assert_eq!(goes_on[i], scalar_goes_on, "{at}: goes on");
                        assert_eq!(format!("{connection:?}"), format!("{scalar_connection:?}"), "{at}: light connection");
                        if goes_on[i] {
                            assert_eq!(format!("{:?}", paths[i].0), format!("{scalar_path:?}"), "{at}: path");
                        }
                        compared += 1;
                        deep += (depth + 1 >= pt.rr_depth) as usize;
                        connected += connection.is_some() as usize;
                        whole += lanes.light[j].is_some() as usize;
                    }
                    for (i, path) in paths.iter_mut().enumerate() {
                        if !goes_on[i] {
                            *path = camera_path();
                        }
                    }
                }
                // Not a vacuous comparison: many vertices, roulette depths, connections made.
                assert!(compared > 1000 && deep > 50 && connected > 500, "scene {s}, {isa:?}: {compared} vertices, {deep} deep, {connected} connected");
                assert_eq!(whole > 100, s == 2, "scene {s}, {isa:?}: {whole} whole light samples");
            }
        }
    }
}
