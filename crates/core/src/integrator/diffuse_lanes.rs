//! Many Lambertian vertices at once.
//!
//! The row renderer gathers the paths of a stage that stand on untextured Lambertian surfaces
//! (the walls of most interiors) into arrays, one value per path, and runs their vertices as
//! loops over those arrays without branches, which the compiler turns into 16-wide (AVX-512) or
//! 8-wide (AVX2) vector code, chosen at run time: posing hits on the world triangles of static,
//! flat-shaded surfaces, the turn to the path's side, the random numbers, posing the light point
//! on a static light's triangle and seeing it from the vertex, the BSDF value and MIS weight of
//! the connection, the cosine-weighted direction, Russian roulette, and the origins of the
//! continuation and shadow rays. What reads the scene by index (choosing the light and its
//! triangle, gathering triangles) is done path by path around those loops. Lambertian vertices
//! the lanes cannot pose (moving, smooth or vertex-coloured surfaces) come posed by
//! `PathTracer::arrive`; every other vertex runs the scalar path tracer.
//!
//! Every lane computes exactly what `PathTracer::arrive` and `PathTracer::scatter` compute for
//! its path: the loops call the same functions (or, for posing, the same operations), whose
//! results are the same in vector registers, so the images are bit for bit those of the scalar
//! vertex (a test holds the two to that on every vector set the machine has). Loops run over
//! all `LANES` lanes, used or not: a fixed count lets the compiler see that the arrays do not
//! overlap, and choosing values rather than storing conditionally keeps them branch-free.

use super::path_tracer::{consistent_side, shadow_ray, Connection, PathState, Vertex};
use super::PathTracer;
use crate::geometry::isa::Isa;
use crate::geometry::offset::SEGMENT_END;
use crate::geometry::{triangle_point, Hit, Offset, Ray, WorldTriangle};
use crate::light::area::seen_from;
use crate::light::{Chosen, LightSample};
use crate::material::{Bsdf, Lambert, SurfaceBsdf, TransportMode};
use crate::math::{is_black, max_component, Frame, Rgb, Vec2, Vec3};
use crate::rng::{dims, uniform_at};
use crate::sampling::{cosine_hemisphere, cosine_hemisphere_pdf, power_heuristic};
use crate::scene::Scene;

/// The most paths in one batch (a row's paths in flight).
pub const LANES: usize = 64;

// The lane loops.
const ARRIVE: u8 = 0;
const DRAW_NUMBERS: u8 = 1;
const LAMBERT_ARITHMETIC: u8 = 2;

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

/// A posed vertex in every lane, and whether the path scatters from it (not a black back face).
#[derive(Clone, Copy)]
struct PoseLanes {
    p: Lanes3,
    p_error: Lanes3,
    ng: Lanes3,
    frame_s: Lanes3,
    frame_t: Lanes3,
    frame_n: Lanes3,
    /// The direction back along the path, in the shading frame.
    wo: Lanes3,
    arrived: [bool; LANES],
}

impl PoseLanes {
    const ZERO: PoseLanes = PoseLanes {
        p: Lanes3::ZERO,
        p_error: Lanes3::ZERO,
        ng: Lanes3::ZERO,
        frame_s: Lanes3::ZERO,
        frame_t: Lanes3::ZERO,
        frame_n: Lanes3::ZERO,
        wo: Lanes3::ZERO,
        arrived: [false; LANES],
    };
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
    /// Whether the lane came posed (`push`) rather than as a hit to pose (`take_hit`).
    posed: [bool; LANES],
    // A hit to pose: the ray's direction, the barycentrics and the world triangle's corner,
    // edges, error constant and front face.
    ray_d: Lanes3,
    b1: [f32; LANES],
    b2: [f32; LANES],
    tri_p0: Lanes3,
    tri_e1: Lanes3,
    tri_e2: Lanes3,
    tri_error: Lanes3,
    tri_face: Lanes3,
    two_sided: [bool; LANES],
    /// The vertices of the lanes that came posed.
    given: PoseLanes,
    /// Every lane's vertex, once posed (`arrive`).
    pose: PoseLanes,
    offset: [Offset; LANES],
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
    // The light point found for each lane: on a light triangle to pose (`Chosen::OnTriangle`),
    // a posed area point (`Chosen::Area`), both seen from the vertex in the lane loop, or a
    // whole sample of another light (radiance and pdf zero where there is none).
    on_triangle: [bool; LANES],
    light_tri_p0: Lanes3,
    light_tri_e1: Lanes3,
    light_tri_e2: Lanes3,
    light_tri_error: Lanes3,
    light_tri_area2: [f32; LANES],
    light_b1: [f32; LANES],
    light_b2: [f32; LANES],
    light_tri_pmf: [f32; LANES],
    /// Area density of every area point (triangle or posed).
    light_pdf_area: [f32; LANES],
    /// The posed point on a light triangle (for the shadow ray's far end).
    light_p: Lanes3,
    light_p_error: Lanes3,
    on_area: [bool; LANES],
    area_p: Lanes3,
    light_ng: Lanes3,
    light_two_sided: [bool; LANES],
    area_pdf: [f32; LANES],
    select_pmf: [f32; LANES],
    area_offset: [Offset; LANES],
    light: [Option<LightSample>; LANES],
    light_wi: Lanes3,
    light_radiance: Lanes3,
    light_pdf: [f32; LANES],
    light_delta: [bool; LANES],
    // What the arithmetic gives: the light point as the vertex sees it, the connection.
    seen_wi: Lanes3,
    seen_radiance: Lanes3,
    seen_pdf: [f32; LANES],
    contribution: Lanes3,
    connects: [bool; LANES],
    direction: Lanes3,
    /// Where the continuation ray leaves from, and the shadow ray to a point on a light
    /// triangle (`Offset::ray`, `Offset::segment_to_surface`).
    next_o: Lanes3,
    shadow_o: Lanes3,
    shadow_d: Lanes3,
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
            posed: [false; LANES],
            ray_d: Lanes3::ZERO,
            b1: [0.0; LANES],
            b2: [0.0; LANES],
            tri_p0: Lanes3::ZERO,
            tri_e1: Lanes3::ZERO,
            tri_e2: Lanes3::ZERO,
            tri_error: Lanes3::ZERO,
            tri_face: Lanes3::ZERO,
            two_sided: [false; LANES],
            given: PoseLanes::ZERO,
            pose: PoseLanes::ZERO,
            offset: [Offset::new(Vec3::ZERO, Vec3::ZERO, Vec3::Z); LANES],
            albedo: Lanes3::ZERO,
            beta: Lanes3::ZERO,
            eta_scale: [0.0; LANES],
            u_select: [0.0; LANES],
            u_light: [Vec2::ZERO; LANES],
            u_dir0: [0.0; LANES],
            u_dir1: [0.0; LANES],
            u_roulette: [0.0; LANES],
            on_triangle: [false; LANES],
            light_tri_p0: Lanes3::ZERO,
            light_tri_e1: Lanes3::ZERO,
            light_tri_e2: Lanes3::ZERO,
            light_tri_error: Lanes3::ZERO,
            light_tri_area2: [0.0; LANES],
            light_b1: [0.0; LANES],
            light_b2: [0.0; LANES],
            light_tri_pmf: [0.0; LANES],
            light_pdf_area: [0.0; LANES],
            light_p: Lanes3::ZERO,
            light_p_error: Lanes3::ZERO,
            on_area: [false; LANES],
            area_p: Lanes3::ZERO,
            light_ng: Lanes3::ZERO,
            light_two_sided: [false; LANES],
            area_pdf: [0.0; LANES],
            select_pmf: [0.0; LANES],
            area_offset: [Offset::new(Vec3::ZERO, Vec3::ZERO, Vec3::Z); LANES],
            light: [None; LANES],
            light_wi: Lanes3::ZERO,
            light_radiance: Lanes3::ZERO,
            light_pdf: [0.0; LANES],
            light_delta: [false; LANES],
            seen_wi: Lanes3::ZERO,
            seen_radiance: Lanes3::ZERO,
            seen_pdf: [0.0; LANES],
            contribution: Lanes3::ZERO,
            connects: [false; LANES],
            direction: Lanes3::ZERO,
            next_o: Lanes3::ZERO,
            shadow_o: Lanes3::ZERO,
            shadow_d: Lanes3::ZERO,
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
        self.posed[j] = true;
        let given = &mut self.given;
        given.arrived[j] = true;
        given.p.set(j, vertex.sp.p);
        given.p_error.set(j, vertex.sp.p_error);
        given.frame_s.set(j, vertex.sp.frame.s);
        given.frame_t.set(j, vertex.sp.frame.t);
        given.frame_n.set(j, vertex.sp.frame.n);
        given.ng.set(j, vertex.sp.ng);
        given.wo.set(j, vertex.wo_l);
        self.albedo.set(j, lambert.albedo);
        self.beta.set(j, path.beta);
        self.eta_scale[j] = path.eta_scale;
    }

    /// Adds the hit of row lane `lane` on a plain Lambertian surface (`PlainSurfaces`), to be
    /// posed in the lanes, if the path is one the lanes can take from its hit (not inside a
    /// solid, next-event estimation on); returns whether it did. A path at its last vertex ends
    /// there, as on a surface that does not emit nothing more happens to it.
    #[inline(always)]
    pub fn take_hit(&mut self, lane: usize, path: &PathState, key: u64, hit: &Hit, plain: &PlainSurfaces, pt: &PathTracer) -> bool {
        let Some((surface, triangles)) = plain.get(hit.instance) else { return false };
        if path.medium.is_some() || !pt.nee {
            return false;
        }
        if path.depth + 1 >= pt.max_depth {
            return true;
        }
        let tri = &triangles[hit.prim as usize];
        let j = self.len;
        self.len += 1;
        self.lane[j] = lane;
        self.key[j] = key;
        self.depth[j] = path.depth;
        self.time[j] = path.time;
        self.posed[j] = false;
        self.ray_d.set(j, path.ray.d);
        (self.b1[j], self.b2[j]) = (hit.b1, hit.b2);
        self.tri_p0.set(j, tri.p0.truncate());
        self.tri_e1.set(j, tri.e1.truncate());
        self.tri_e2.set(j, tri.e2.truncate());
        self.tri_error.set(j, Vec3::new(tri.p0.w, tri.e1.w, tri.e2.w));
        self.tri_face.set(j, tri.face.truncate());
        self.two_sided[j] = surface.two_sided;
        self.albedo.set(j, surface.albedo);
        self.beta.set(j, path.beta);
        self.eta_scale[j] = path.eta_scale;
        true
    }

    /// Runs every vertex added: posing the hits to pose, then next-event estimation (with
    /// `pt.nee`, which the adders check), the cosine-weighted continuation and roulette.
    /// `apply` then hands each lane's result to its path.
    pub fn scatter(&mut self, pt: &PathTracer, scene: &Scene) {
        self.run::<ARRIVE>(pt);
        self.take_given();
        self.run::<DRAW_NUMBERS>(pt);
        self.choose_lights(scene);
        self.run::<LAMBERT_ARITHMETIC>(pt);
    }

    /// Each lane's light and its point (`LightSampler::choose`), path by path: the choice reads
    /// the scene by index.
    fn choose_lights(&mut self, scene: &Scene) {
        let accel = &scene.accel;
        for j in 0..self.len {
            self.on_triangle[j] = false;
            self.on_area[j] = false;
            self.light[j] = None;
            if !self.pose.arrived[j] {
                continue;
            }
            match scene.lights.choose(accel, &scene.textures, scene.environment.as_ref(), self.pose.p.get(j), self.time[j], self.u_select[j], self.u_light[j]) {
                Chosen::OnTriangle { triangle, b1, b2, tri_pmf, pmf, radiance, two_sided } => {
                    self.on_triangle[j] = true;
                    self.light_tri_p0.set(j, triangle.p0.truncate());
                    self.light_tri_e1.set(j, triangle.e1.truncate());
                    self.light_tri_e2.set(j, triangle.e2.truncate());
                    self.light_tri_error.set(j, Vec3::new(triangle.p0.w, triangle.e1.w, triangle.e2.w));
                    self.light_ng.set(j, triangle.face.truncate());
                    self.light_tri_area2[j] = triangle.face.w;
                    (self.light_b1[j], self.light_b2[j]) = (b1, b2);
                    self.light_tri_pmf[j] = tri_pmf;
                    self.select_pmf[j] = pmf;
                    self.light_radiance.set(j, radiance);
                    self.light_two_sided[j] = two_sided;
                    self.light_delta[j] = false;
                }
                Chosen::Area { point, pmf } => {
                    self.on_area[j] = true;
                    self.area_p.set(j, point.sp.p);
                    self.light_ng.set(j, point.sp.ng);
                    self.light_two_sided[j] = point.two_sided;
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
            ARRIVE => self.arrive(),
            DRAW_NUMBERS => self.draw_numbers(),
            _ => self.lambert_arithmetic(pt),
        }
    }

    /// `PathTracer::arrive` for the hits to pose: the point on its world triangle
    /// (`WorldTriangle::point`), the flat shading frame (`Accel::pose`), the frame turned to the
    /// path's side, and the direction back along the path in it.
    #[inline(always)]
    fn arrive(&mut self) {
        for j in 0..LANES {
            let (p, p_error) = triangle_point(self.tri_p0.get(j), self.tri_e1.get(j), self.tri_e2.get(j), self.tri_error.get(j), self.b1[j], self.b2[j]);
            let ng = self.tri_face.get(j);
            let frame = Frame::from_normal(ng);
            let wo = -self.ray_d.get(j).normalize();
            // `face_path_side`: a back face is black unless two-sided, where t, n and ng turn.
            let front = wo.dot(ng) > 0.0;
            let (t, n, ng) = if front { (frame.t, frame.n, ng) } else { (-frame.t, -frame.n, -ng) };
            let frame = Frame { s: frame.s, t, n };
            let wo_l = frame.to_local(wo);
            let arrived = (front | self.two_sided[j]) & (wo_l.z != 0.0);
            let pose = &mut self.pose;
            pose.p.set(j, p);
            pose.p_error.set(j, p_error);
            pose.ng.set(j, ng);
            pose.frame_s.set(j, frame.s);
            pose.frame_t.set(j, frame.t);
            pose.frame_n.set(j, frame.n);
            pose.wo.set(j, wo_l);
            pose.arrived[j] = arrived;
        }
    }

    /// Lanes that came posed take their given vertex (after `arrive`, which poses every lane:
    /// choosing there would make its loop branch).
    fn take_given(&mut self) {
        for j in 0..self.len {
            if self.posed[j] {
                let (given, pose) = (&self.given, &mut self.pose);
                for (to, from) in [
                    (&mut pose.p, &given.p),
                    (&mut pose.p_error, &given.p_error),
                    (&mut pose.ng, &given.ng),
                    (&mut pose.frame_s, &given.frame_s),
                    (&mut pose.frame_t, &given.frame_t),
                    (&mut pose.frame_n, &given.frame_n),
                    (&mut pose.wo, &given.wo),
                ] {
                    to.set(j, from.get(j));
                }
                pose.arrived[j] = given.arrived[j];
            }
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

    /// `scatter`'s arithmetic for a Lambertian BSDF.
    #[inline(always)]
    fn lambert_arithmetic(&mut self, pt: &PathTracer) {
        const MODE: TransportMode = TransportMode::Radiance;
        // Points on light triangles, posed as `Accel::pose_geometric` poses them, with the
        // density `AreaLight::choose` gives them (where the triangle has an area: tested above).
        for j in 0..LANES {
            let (p, p_error) = triangle_point(
                self.light_tri_p0.get(j),
                self.light_tri_e1.get(j),
                self.light_tri_e2.get(j),
                self.light_tri_error.get(j),
                self.light_b1[j],
                self.light_b2[j],
            );
            let on_triangle = self.on_triangle[j];
            // Posed area points (`Chosen::Area`) are taken as they came.
            self.light_p.set(j, if on_triangle { p } else { self.area_p.get(j) });
            self.light_p_error.set(j, p_error);
            let pdf_area = self.light_tri_pmf[j] / (0.5 * self.light_tri_area2[j]);
            self.light_pdf_area[j] = if on_triangle { pdf_area } else { self.area_pdf[j] };
        }
        // Area points seen from the vertex (`AreaLight::sample`'s second half); other lights'
        // samples as they came.
        for j in 0..LANES {
            let on_triangle = self.on_triangle[j];
            let seen = seen_from(self.light_p.get(j), self.light_ng.get(j), self.light_radiance.get(j), self.light_two_sided[j], self.light_pdf_area[j], self.pose.p.get(j));
            let valid = seen.valid & (!on_triangle | (self.light_tri_area2[j] > 0.0));
            let area_pdf = if valid { seen.pdf * self.select_pmf[j] } else { 0.0 };
            let on_area = self.on_area[j] | on_triangle;
            self.seen_wi.set(j, if on_area { seen.wi } else { self.light_wi.get(j) });
            self.seen_radiance.set(j, if on_area { seen.radiance } else { self.light_radiance.get(j) });
            self.seen_pdf[j] = if on_area { area_pdf } else { self.light_pdf[j] };
        }
        // The light connection: BSDF value, MIS weight and contribution.
        for j in 0..LANES {
            let (frame, ng, wo, bsdf) = self.surface(j);
            let (wi, radiance, pdf) = (self.seen_wi.get(j), self.seen_radiance.get(j), self.seen_pdf[j]);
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
        // The rays leaving the vertex (their time is the path's, added in `apply`).
        for j in 0..LANES {
            let offset = Offset::new(self.pose.p.get(j), self.pose.p_error.get(j), self.pose.ng.get(j));
            self.offset[j] = offset;
            self.next_o.set(j, offset.origin(self.direction.get(j)));
            let far = Offset::new(self.light_p.get(j), self.light_p_error.get(j), self.light_ng.get(j));
            let shadow = offset.segment_to_surface(&far, 0.0);
            self.shadow_o.set(j, shadow.o);
            self.shadow_d.set(j, shadow.d);
        }
    }

    /// Lane `j`'s shading frame, geometric normal, direction back along the path (local) and BSDF.
    #[inline(always)]
    fn surface(&self, j: usize) -> (Frame, Vec3, Vec3, Lambert) {
        let frame = Frame { s: self.pose.frame_s.get(j), t: self.pose.frame_t.get(j), n: self.pose.frame_n.get(j) };
        (frame, self.pose.ng.get(j), self.pose.wo.get(j), Lambert { albedo: self.albedo.get(j) })
    }

    /// Hands entry `j`'s result to its path: the light connection to test, and the next ray.
    /// Returns whether the path goes on.
    #[inline(always)]
    pub fn apply(&self, j: usize, path: &mut PathState, connection: &mut Option<Connection>) -> bool {
        if !self.pose.arrived[j] {
            return false;
        }
        if self.connects[j] {
            let shadow = match &self.light[j] {
                _ if self.on_triangle[j] => Some(Ray::segment(self.shadow_o.get(j), self.shadow_d.get(j), SEGMENT_END, self.time[j])),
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
        path.prev_p = self.pose.p.get(j);
        path.ray = Ray::new(self.next_o.get(j), self.direction.get(j), self.time[j]);
        path.depth += 1;
        true
    }
}

/// The instances whose hits the lanes pose themselves: untextured, non-emitting Lambertian
/// surfaces posed by interpolating world triangles alone (`Accel::plain_world_triangles`).
pub struct PlainSurfaces<'s> {
    by_instance: Vec<Option<(PlainSurface, &'s [WorldTriangle])>>,
}

#[derive(Clone, Copy, Debug)]
pub struct PlainSurface {
    albedo: Rgb,
    two_sided: bool,
}

impl<'s> PlainSurfaces<'s> {
    pub fn of(scene: &'s Scene) -> PlainSurfaces<'s> {
        let accel = &scene.accel;
        let by_instance = (0..accel.instances.len())
            .map(|i| {
                let material = accel.instances[i].material;
                let desc = &scene.materials[material];
                let tinted = accel.meshes[accel.instances[i].mesh].colors.is_some();
                match (scene.uniform_bsdf(material as u32), accel.plain_world_triangles(i)) {
                    (Some(SurfaceBsdf::Lambert(l)), Some(triangles)) if !desc.is_emissive() && !tinted => {
                        Some((PlainSurface { albedo: l.albedo, two_sided: desc.is_two_sided() }, triangles))
                    }
                    _ => None,
                }
            })
            .collect();
        PlainSurfaces { by_instance }
    }

    #[inline(always)]
    fn get(&self, instance: u32) -> Option<&(PlainSurface, &'s [WorldTriangle])> {
        self.by_instance[instance as usize].as_ref()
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
    use crate::animation::{Interpolation, KeyedColor, Track};
    use crate::geometry::isa::Isa;
    use crate::light::environment::Environment;
    use crate::material::texture::Wrap;
    use crate::material::{SurfaceBsdf, Texture, TextureRef};
    use crate::math::Vec4;
    use crate::rng::{IndependentSampler, Sampler, StreamKey};
    use crate::scene::gltf_import::load_gltf;

    /// Every lane gives bit for bit what `PathTracer::arrive` and `PathTracer::scatter` give
    /// its path (the next ray, throughput, pdf, whether the path goes on, the light connection),
    /// on every vector set this machine has, for hits the lanes pose themselves and for vertices
    /// that came posed: Lambertian vertices at all depths (roulette included) of the Cornell box,
    /// the demo's moving scene and the chess scene (moving, smooth-shaded pieces), with area
    /// lights only (points on their triangles, or posed where the light is textured), with
    /// point, spot and environment lights added (sampled whole), and with two-sided surfaces
    /// seen from behind.
    #[test]
    fn lanes_give_what_the_scalar_vertex_gives() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../");
        let load = |file: &str| load_gltf(&format!("{dir}{file}")).unwrap();
        let mut with_other_lights = load("scenes/cornell_static.gltf");
        with_other_lights.punctual_lights = load("tests/data/gltf/lights.gltf").punctual_lights;
        with_other_lights.environment = Some(Environment::Constant(Rgb::new(0.3, 0.4, 0.5)));
        // Seen from behind: every surface but the light turned around (winding reversed) and
        // two-sided, so paths meet back faces and turn their frames.
        let mut turned = load("scenes/cornell_static.gltf");
        for inst in &turned.instances {
            if !turned.materials[inst.material].is_emissive() {
                turned.materials[inst.material].double_sided = true;
                turned.meshes[inst.mesh].indices.iter_mut().for_each(|t| t.swap(1, 2));
            }
        }
        // A light with an emissive texture: its points are posed by `AreaLight::choose`.
        let mut textured = load("scenes/cornell_static.gltf");
        textured.textures.push(Texture {
            name: "ramp".into(),
            width: 2,
            height: 2,
            texels: vec![Vec4::new(1.0, 0.5, 0.25, 1.0), Vec4::ONE, Vec4::splat(0.5), Vec4::new(0.2, 0.9, 0.4, 1.0)],
            wrap_s: Wrap::Repeat,
            wrap_t: Wrap::Repeat,
        });
        for m in textured.materials.iter_mut().filter(|m| m.is_emissive()) {
            m.emissive_texture = Some(TextureRef::new(textured.textures.len() - 1));
        }
        // A light whose emission is animated (KHR_animation_pointer): posed by
        // `AreaLight::choose`, which takes the emission at the path's time.
        let mut fading = load("scenes/cornell_static.gltf");
        for m in fading.materials.iter_mut().filter(|m| m.is_emissive()) {
            let ramp = Track { interpolation: Interpolation::Linear, times: vec![0.4, 0.5], values: vec![0.2, 1.7] };
            m.emission_keys = Some(Box::new(KeyedColor { color: m.emission, scale: 1.0, color_keys: None, scale_keys: Some(ramp), shown: None }));
        }
        let scenes = [load("scenes/cornell_static.gltf"), load("scenes/cornell.gltf"), load("scenes/chess.gltf"), with_other_lights, turned, textured, fading];
        for (s, desc) in scenes.into_iter().enumerate() {
            let scene = Scene::build(desc, None).unwrap();
            let camera = scene.camera.with_resolution(64, 64);
            let pt = PathTracer::default();
            for (isa, pose_hits) in Isa::available().into_iter().flat_map(|isa| [(isa, true), (isa, false)]) {
                let plain = if pose_hits { PlainSurfaces::of(&scene) } else { PlainSurfaces { by_instance: vec![None; scene.accel.instances.len()] } };
                let (mut hits, mut given, mut deep, mut connected, mut whole, mut posed_points) = (0, 0, 0, 0, 0, 0);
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
                        let (mut scalar_path, mut scalar_sampler, mut scalar_connection) = (*path, *sampler, None);
                        let scalar_goes_on = pt.bounce(&scene, &mut scalar_path, hit, &mut scalar_sampler, &mut scalar_connection, None);
                        let before = lanes.len();
                        if hit.is_some_and(|h| lanes.take_hit(i, path, sampler.key(), &h, &plain, &pt)) {
                            if lanes.len() == before {
                                // The path's last vertex: nothing more happens to it.
                                assert!(!scalar_goes_on && scalar_connection.is_none() && scalar_path.l == path.l, "scene {s}: a last vertex");
                                continue;
                            }
                            hits += 1;
                        } else {
                            let Some(vertex) = pt.arrive(&scene, path, hit, None) else { continue };
                            let SurfaceBsdf::Lambert(lambert) = &*vertex.bsdf else {
                                goes_on[i] = pt.scatter(&scene, path, vertex, sampler, &mut None, None);
                                continue;
                            };
                            lanes.push(i, path, sampler.key(), &vertex, lambert);
                            given += 1;
                        }
                        expected.push((scalar_path, scalar_connection, scalar_goes_on));
                    }
                    lanes.scatter(&pt, &scene);
                    for (j, (scalar_path, scalar_connection, scalar_goes_on)) in expected.into_iter().enumerate() {
                        let i = lanes.lane(j);
                        let (depth, mut connection) = (paths[i].0.depth, None);
                        goes_on[i] = lanes.apply(j, &mut paths[i].0, &mut connection);
                        let at = format!("scene {s}, {isa:?}, posing hits {pose_hits}, depth {depth}");
                        assert_eq!(goes_on[i], scalar_goes_on, "{at}: goes on");
                        assert_eq!(format!("{connection:?}"), format!("{scalar_connection:?}"), "{at}: light connection");
                        if goes_on[i] {
                            assert_eq!(format!("{:?}", paths[i].0), format!("{scalar_path:?}"), "{at}: path");
                        }
                        deep += (depth + 1 >= pt.rr_depth) as usize;
                        connected += connection.is_some() as usize;
                        whole += lanes.light[j].is_some() as usize;
                        posed_points += lanes.on_area[j] as usize;
                    }
                    for (i, path) in paths.iter_mut().enumerate() {
                        if !goes_on[i] {
                            *path = camera_path();
                        }
                    }
                }
                // Not a vacuous comparison: both routes, roulette depths, connections made.
                let at = format!("scene {s}, {isa:?}, posing hits {pose_hits}");
                assert!(hits + given > 1000 && deep > 50 && connected > 500, "{at}: {hits} + {given} vertices, {deep} deep, {connected} connected");
                assert!(if pose_hits { hits > 500 } else { hits == 0 }, "{at}: {hits} hits posed in the lanes");
                assert_eq!(whole > 100, s == 3, "{at}: {whole} whole light samples");
                // Textured and animated lights are posed by `AreaLight::choose`, the others in the lanes.
                assert_eq!(posed_points > 100, s == 5 || s == 6, "{at}: {posed_points} points posed on a light");
            }
        }
    }
}
