//! KHR_materials_diffuse_transmission: the glTF model whose diffuse base is shared between a
//! Lambertian reflection and a Lambertian transmission to the other side of a thin surface
//! (leaves, paper, lamp shades):
//!
//! ```text
//! dielectric = fresnel_mix(base = mix(diffuse_brdf(baseColor),
//!                                     diffuse_btdf(diffuseTransmissionColor),
//!                                     diffuseTransmission),
//!                          layer = specular_brdf(α))
//! ```
//!
//! so the transmission gets diffuseTransmission·(1 − metallic)·(1 − s·max F)·color/π and the
//! reflection the rest of the diffuse share; the specular lobe is unchanged. For a direction
//! through the surface the Fresnel term is evaluated at the half vector of `wo` and `wi`
//! mirrored to `wo`'s side (as the Khronos sample viewer does), which keeps the lobe
//! reciprocal. The surface is thin and the same from both sides: seen from below (`wo.z < 0`)
//! it is evaluated with both directions turned through the origin.

use super::bsdf::{reflect, Bsdf, BsdfSample, Component, TransportMode};
use super::metallic_roughness::MetallicRoughness;
use super::microfacet::{reflect_about, Ggx, Microfacet};
use crate::math::{luminance, Rgb, Vec2, Vec3};
use crate::sampling::{cosine_hemisphere, cosine_hemisphere_pdf};
use std::f32::consts::FRAC_1_PI;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Translucent {
    pub base: MetallicRoughness,
    /// diffuseTransmission: the share of the diffuse base that is transmitted.
    pub transmission: f32,
    /// diffuseTransmissionColor.
    pub color: Rgb,
}

/// The coefficients of the three lobes at one Fresnel angle.
struct Lobes {
    reflection: Rgb,
    transmission: Rgb,
    specular: Rgb,
}

impl Translucent {
    pub fn new(base: MetallicRoughness, transmission: f32, color: Rgb) -> Self {
        let transmission = if transmission.is_finite() { transmission.clamp(0.0, 1.0) } else { 0.0 };
        let color = if color.is_finite() { color.max(Rgb::ZERO) } else { Rgb::ONE };
        Translucent { base, transmission, color }
    }

    #[inline]
    fn lobes(&self, c: f32) -> Lobes {
        let (diffuse, specular) = self.base.diffuse_weight_and_specular(c);
        let diffuse = diffuse.max(0.0);
        Lobes {
            reflection: self.base.base_color * (diffuse * (1.0 - self.transmission)),
            transmission: self.color * (diffuse * self.transmission),
            specular,
        }
    }

    /// The Fresnel angle's cosine for `wi` (either side; `wo` above): the mirror lobe's and
    /// the diffuse lobes' of a delta base is cos θo.
    #[inline]
    fn fresnel_cos(&self, wo: Vec3, wi: Vec3) -> f32 {
        if self.base.is_delta() {
            return wo.z;
        }
        let mirrored = Vec3::new(wi.x, wi.y, wi.z.abs());
        wo.dot((wo + mirrored).normalize())
    }

    /// Lobe probabilities (reflection, transmission, specular) at `wo` (above): their albedo
    /// estimates at cos θo.
    #[inline]
    fn probs(&self, wo: Vec3) -> Option<[f32; 3]> {
        let l = self.lobes(wo.z);
        let w = [luminance(l.reflection).max(0.0), luminance(l.transmission).max(0.0), luminance(l.specular).max(0.0)];
        let t = w[0] + w[1] + w[2];
        if !(t > 0.0) {
            return None;
        }
        Some(w.map(|x| x / t))
    }

    fn ggx(&self) -> Ggx {
        Ggx::new(self.base.alpha)
    }
}

/// The frame seen from `wo`'s side: the sign that turns `wo` above the surface.
#[inline]
fn side(wo: Vec3) -> f32 {
    if wo.z < 0.0 {
        -1.0
    } else {
        1.0
    }
}

impl Bsdf for Translucent {
    fn eval(&self, wo: Vec3, wi: Vec3, _mode: TransportMode) -> Rgb {
        let s = side(wo);
        let (wo, wi) = (wo * s, wi * s);
        if wo.z == 0.0 || wi.z == 0.0 {
            return Rgb::ZERO;
        }
        let l = self.lobes(self.fresnel_cos(wo, wi));
        if wi.z < 0.0 {
            return l.transmission * FRAC_1_PI;
        }
        let diffuse = l.reflection * FRAC_1_PI;
        if self.base.is_delta() {
            return diffuse;
        }
        diffuse + l.specular * self.ggx().specular_brdf(wo, wi)
    }

    fn pdf(&self, wo: Vec3, wi: Vec3, _mode: TransportMode) -> f32 {
        let s = side(wo);
        let (wo, wi) = (wo * s, wi * s);
        if wo.z == 0.0 || wi.z == 0.0 {
            return 0.0;
        }
        let Some([pr, pt, ps]) = self.probs(wo) else { return 0.0 };
        if wi.z < 0.0 {
            return pt * cosine_hemisphere_pdf(-wi.z);
        }
        let mut p = pr * cosine_hemisphere_pdf(wi.z);
        if !self.base.is_delta() && ps > 0.0 {
            p += ps * self.ggx().reflection_pdf(wo, wi);
        }
        p
    }

    fn sample(&self, wo: Vec3, u_lobe: f32, u: Vec2, mode: TransportMode) -> Option<BsdfSample> {
        let s = side(wo);
        let wo_up = wo * s;
        if wo_up.z == 0.0 {
            return None;
        }
        let [pr, pt, ps] = self.probs(wo_up)?;
        let (wi_up, component) = if u_lobe < pr || (pt == 0.0 && ps == 0.0) {
            (cosine_hemisphere(u), Component::DiffuseReflection)
        } else if u_lobe < pr + pt || ps == 0.0 {
            let d = cosine_hemisphere(u);
            (Vec3::new(d.x, d.y, -d.z), Component::DiffuseTransmission)
        } else if self.base.is_delta() {
            let ks = self.lobes(wo_up.z).specular;
            return Some(BsdfSample { wi: reflect(wo_up) * s, weight: ks / ps, pdf: ps, component: Component::SpecularReflection, eta: 1.0 });
        } else {
            (reflect_about(wo_up, self.ggx().sample_visible(wo_up, u)), Component::GlossyReflection)
        };
        if wi_up.z == 0.0 || (component == Component::GlossyReflection && wi_up.z < 0.0) {
            return None;
        }
        let wi = wi_up * s;
        let pdf = self.pdf(wo, wi, mode);
        if !(pdf > 0.0) {
            return None;
        }
        let weight = self.eval(wo, wi, mode) * (wi.z.abs() / pdf);
        Some(BsdfSample { wi, weight, pdf, component, eta: 1.0 })
    }

    fn has_smooth(&self) -> bool {
        true
    }

    fn propagate_specular(&self, c: Component, wo: Vec3, _mode: TransportMode) -> Option<(Vec3, Rgb)> {
        let s = side(wo);
        let wo = wo * s;
        if c != Component::SpecularReflection || !self.base.is_delta() || wo.z == 0.0 {
            return None;
        }
        Some((reflect(wo) * s, self.lobes(wo.z).specular))
    }
}
