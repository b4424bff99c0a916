//! Lambertian reflection with cosine-weighted sampling.

use super::bsdf::{abs_cos_theta, Bsdf, BsdfSample, Component, TransportMode};
use crate::math::{Rgb, Vec2, Vec3};
use crate::sampling::{cosine_hemisphere, cosine_hemisphere_pdf};
use std::f32::consts::FRAC_1_PI;

#[derive(Clone, Copy, Debug)]
pub struct Lambert {
    pub albedo: Rgb,
}

impl Bsdf for Lambert {
    #[inline]
    fn eval(&self, wo: Vec3, wi: Vec3, _mode: TransportMode) -> Rgb {
        // Selects, not early returns: loops over many vertices vectorize them.
        let f = self.albedo * FRAC_1_PI;
        if (wo.z <= 0.0) | (wi.z <= 0.0) {
            Rgb::ZERO
        } else {
            f
        }
    }
    #[inline]
    fn pdf(&self, wo: Vec3, wi: Vec3, _mode: TransportMode) -> f32 {
        let pdf = cosine_hemisphere_pdf(abs_cos_theta(wi));
        if (wo.z <= 0.0) | (wi.z <= 0.0) {
            0.0
        } else {
            pdf
        }
    }
    #[inline(always)]
    fn sample(&self, wo: Vec3, _u_lobe: f32, u: Vec2, _mode: TransportMode) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let wi = cosine_hemisphere(u);
        let pdf = cosine_hemisphere_pdf(wi.z);
        if pdf <= 0.0 {
            return None;
        }
        Some(BsdfSample { wi, weight: self.albedo, pdf, component: Component::DiffuseReflection, eta: 1.0 })
    }
    fn has_smooth(&self) -> bool {
        true
    }
    fn propagate_specular(&self, _c: Component, _wo: Vec3, _m: TransportMode) -> Option<(Vec3, Rgb)> {
        None
    }
}
