//! Light tracing (particle tracing): paths start on the lights and every smooth vertex is
//! connected to the camera, which deposits at the film position it projects to.
//!
//! It estimates the same pixels as the path tracer (the camera importance is normalised so that
//! a pixel of area 1 integrates to 1, notes §1.3): an image of N light paths is the sum of their
//! deposits divided by N. Caustics seen on diffuse surfaces (L S+ D E) are what it finds far
//! better than the path tracer; what it cannot find are paths whose eye end is a delta vertex
//! (mirrors and glass seen directly) and the environment seen directly, both of which need a
//! camera ray.
//!
//! Depth is counted as the path tracer counts it: a path of at most `max_depth` segments, the
//! connection to the camera included. Shading normals follow Veach's adjoint rule: a light
//! path's throughput takes |ns·ωin|·|ng·ωout| / (|ng·ωin|·|ns·ωout|) at each vertex, so that the
//! paths are weighted as the path tracer weights them.

use super::path_tracer::{consistent_side, shade};
use super::SampleStats;
use crate::camera::Camera;
use crate::geometry::Ray;
use crate::material::{Bsdf, TransportMode};
use crate::math::{is_black, max_component, Rgb, Vec2};
use crate::rng::{dims, Sampler};
use crate::scene::Scene;

#[derive(Clone, Copy, Debug)]
pub struct LightTracer {
    pub max_depth: u32,
    pub rr_depth: u32,
}

impl Default for LightTracer {
    fn default() -> Self {
        LightTracer { max_depth: 8, rr_depth: 5 }
    }
}

impl LightTracer {
    /// Traces one light path at time `time` and hands each camera connection to `deposit`
    /// (film position, value) once its shadow ray is clear.
    pub fn trace(&self, scene: &Scene, camera: &Camera, time: f64, sampler: &mut impl Sampler, stats: &mut SampleStats, deposit: &mut impl FnMut(Vec2, Rgb)) {
        if self.max_depth == 0 {
            return;
        }
        let accel = &scene.accel;
        let u_select = sampler.get(dims::EMIT_SELECT);
        let (p0, p1) = sampler.get2(dims::EMIT_POINT);
        let (d0, d1) = sampler.get2(dims::EMIT_DIR);
        let Some(em) = scene.lights.sample_emission(accel, &scene.textures, scene.environment.as_ref(), time, u_select, Vec2::new(p0, p1), Vec2::new(d0, d1)) else { return };

        // The light point seen by the camera (one segment).
        let mut ray = match &em.surface {
            Some(lp) => {
                if let Some(proj) = camera.project(lp.p, time) {
                    let seen = if em.two_sided || (-proj.dir).dot(lp.ng) > 0.0 { em.radiance } else { Rgb::ZERO };
                    if !is_black(seen) {
                        stats.rays += 1;
                        if !scene.occluded(&lp.offset().segment_to(proj.origin, time)) {
                            deposit(proj.film, seen * (camera.area_density(&proj, lp.ng) / em.pdf_area));
                        }
                    }
                }
                lp.offset().ray(em.dir, time)
            }
            None => Ray::new(em.p, em.dir, time),
        };
        let mut beta = em.weight;
        let start = max_component(beta);
        if !(start > 0.0) || !start.is_finite() {
            return;
        }
        let mut medium: Option<Rgb> = None;
        // Surface vertices so far; the k-th connects with k + 1 segments.
        let mut k = 0;
        while k + 1 < self.max_depth {
            k += 1;
            stats.rays += 1;
            let Some(hit) = scene.intersect(&ray) else { return };
            let mut sp = scene.pose_hit(&hit, time);
            if let Some(sigma) = medium {
                let d = hit.t * ray.d.length();
                beta *= Rgb::new((-sigma.x * d).exp(), (-sigma.y * d).exp(), (-sigma.z * d).exp());
            }
            let wo = -ray.d.normalize();
            let Some((bsdf, wo_l)) = shade(scene, &mut sp, wo) else { return };
            let cos_g_in = wo.dot(sp.ng).abs();
            if cos_g_in == 0.0 {
                return;
            }
            // Arriving: the shading cosine replaces the geometric one of the area measure.
            beta *= wo_l.z.abs() / cos_g_in;

            if bsdf.has_smooth() {
                if let Some(proj) = camera.project(sp.p, time) {
                    let wc = -proj.dir;
                    let wc_l = sp.frame.to_local(wc);
                    if consistent_side(wc, sp.ng, wc_l.z) {
                        let f = bsdf.eval(wo_l, wc_l, TransportMode::Importance);
                        if !is_black(f) {
                            stats.rays += 1;
                            if !scene.occluded(&sp.offset().segment_to(proj.origin, time)) {
                                deposit(proj.film, beta * f * camera.area_density(&proj, sp.ng));
                            }
                        }
                    }
                }
            }
            if k + 1 >= self.max_depth {
                return;
            }

            let depth = k - 1;
            let u_lobe = sampler.get(dims::bounce(depth, dims::BSDF_LOBE));
            let (u0, u1) = sampler.get2(dims::bounce(depth, dims::BSDF_DIR));
            let Some(bs) = bsdf.sample(wo_l, u_lobe, Vec2::new(u0, u1), TransportMode::Importance) else { return };
            let wi = sp.frame.to_world(bs.wi);
            if !consistent_side(wi, sp.ng, bs.wi.z) || is_black(bs.weight) || bs.wi.z == 0.0 {
                return;
            }
            // Leaving: the geometric cosine replaces the shading one the sample's weight has.
            beta *= bs.weight * (wi.dot(sp.ng).abs() / bs.wi.z.abs());
            let mat = &scene.materials[sp.material as usize];
            if bs.component.is_transmission() && mat.has_volume() {
                medium = if wi.dot(sp.ng) < 0.0 { Some(mat.extinction()) } else { None };
            }
            ray = sp.offset().ray(wi, time);
            if k >= self.rr_depth {
                let q = (max_component(beta) / start).min(0.95);
                if sampler.get(dims::bounce(depth, dims::ROULETTE)) >= q {
                    return;
                }
                beta /= q;
            }
        }
    }
}
