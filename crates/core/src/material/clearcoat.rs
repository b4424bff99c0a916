//! KHR_materials_clearcoat over the opaque glTF model (or over a sheen on it, `Coated<Sheened>`): a smooth or GGX-rough dielectric coat
//! (ior 1.5, so F0 = 0.04) layered with the extension's `fresnel_coat`:
//!
//! ```text
//! coated = mix(base, coat_brdf, clearcoat · Schlick(0.04, NdotV))
//! coat_brdf = specular_brdf(α = clearcoatRoughness²)        (D·G2 / (4 |NdotL| |NdotV|))
//! ```
//!
//! V is `wo`, the direction the path came from. The blend weight depends on `wo` only, as the
//! extension defines it, so the coated BRDF is not reciprocal (neither is the glTF base it
//! wraps; see `metallic_roughness.rs`). clearcoatRoughness 0 makes the coat a delta mirror lobe,
//! which shares the `SpecularReflection` component with a smooth base's mirror lobe: both are
//! one component, as in [`super::Mixture`].
//!
//! One-sided like the base: zero / `None` when `wo.z <= 0` or `wi.z <= 0`.

use super::bsdf::{reflect, smooth_reflection_sample, Bsdf, BsdfSample, Component, OpaqueBase, TransportMode};
use super::fresnel::schlick_f;
use super::metallic_roughness::MetallicRoughness;
use super::microfacet::{alpha_from_roughness, reflect_about, Ggx, Microfacet};
use crate::math::{Rgb, Vec2, Vec3};

/// The coat's reflectance at normal incidence: ior 1.5.
pub const COAT_F0: f32 = 0.04;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coated<B = MetallicRoughness> {
    pub base: B,
    /// clearcoatFactor (× clearcoatTexture's R), in [0, 1].
    pub weight: f32,
    /// The coat's GGX α (≥ `MIN_ALPHA`), or exactly 0 for clearcoatRoughness 0: a delta lobe.
    pub alpha: f32,
}

impl<B: OpaqueBase> Coated<B> {
    /// `roughness == 0` gives the delta coat; any positive roughness GGX with α = roughness².
    pub fn new(base: B, weight: f32, roughness: f32) -> Self {
        let alpha = if roughness <= 0.0 { 0.0 } else { alpha_from_roughness(roughness) };
        Coated { base, weight: weight.clamp(0.0, 1.0), alpha }
    }

    #[inline]
    pub fn is_coat_delta(&self) -> bool {
        self.alpha == 0.0
    }

    /// The coat's share of the mix towards `wo`: clearcoat · Schlick(0.04, cos θo).
    #[inline]
    pub fn blend(&self, wo: Vec3) -> f32 {
        self.weight * schlick_f(COAT_F0, 1.0, wo.z)
    }

    /// The probability of sampling the coat: its share against the base's estimated albedo.
    #[inline]
    fn coat_prob(&self, wo: Vec3, blend: f32) -> f32 {
        let base = (1.0 - blend) * self.base.albedo_hint(wo);
        if blend + base > 0.0 {
            blend / (blend + base)
        } else {
            0.0
        }
    }

    /// The summed coefficient and selection probability of the mirror component: the coat's
    /// when it is delta, and the base's (`base_coefficient`, `base_prob`) scaled by its share.
    #[inline]
    fn mirror(&self, blend: f32, coat_prob: f32, base_coefficient: Rgb, base_prob: f32) -> (Rgb, f32) {
        let (mut k, mut p) = (base_coefficient * (1.0 - blend), base_prob * (1.0 - coat_prob));
        if self.is_coat_delta() {
            k += Rgb::splat(blend);
            p += coat_prob;
        }
        (k, p)
    }

    /// The discrete probability with which `sample` picks delta component `c`.
    pub fn delta_prob(&self, c: Component, wo: Vec3) -> f32 {
        if c != Component::SpecularReflection || wo.z <= 0.0 {
            return 0.0;
        }
        let blend = self.blend(wo);
        let coat_prob = self.coat_prob(wo, blend);
        let (_, base_prob) = self.base.mirror(wo);
        self.mirror(blend, coat_prob, Rgb::ZERO, base_prob).1
    }
}

impl<B: OpaqueBase> Bsdf for Coated<B> {
    fn eval(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Rgb::ZERO;
        }
        let blend = self.blend(wo);
        let mut f = self.base.eval(wo, wi, mode) * (1.0 - blend);
        if !self.is_coat_delta() {
            f += Rgb::splat(blend * Ggx::new(self.alpha).specular_brdf(wo, wi));
        }
        f
    }

    fn pdf(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        let coat_prob = self.coat_prob(wo, self.blend(wo));
        let mut p = (1.0 - coat_prob) * self.base.pdf(wo, wi, mode);
        if !self.is_coat_delta() {
            p += coat_prob * Ggx::new(self.alpha).reflection_pdf(wo, wi);
        }
        p
    }

    fn sample(&self, wo: Vec3, u_lobe: f32, u: Vec2, mode: TransportMode) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let blend = self.blend(wo);
        let coat_prob = self.coat_prob(wo, blend);
        let (wi, component) = if u_lobe < coat_prob {
            if self.is_coat_delta() {
                let (base_k, base_p) = self.base.mirror(wo);
                let (k, p) = self.mirror(blend, coat_prob, base_k, base_p);
                return Some(BsdfSample { wi: reflect(wo), weight: k / p, pdf: p, component: Component::SpecularReflection, eta: 1.0 });
            }
            (reflect_about(wo, Ggx::new(self.alpha).sample_visible(wo, u)), Component::GlossyReflection)
        } else {
            // The rest of [0, 1) chooses among the base's lobes as the base alone would.
            let s = self.base.sample(wo, ((u_lobe - coat_prob) / (1.0 - coat_prob)).min(1.0 - f32::EPSILON), u, mode)?;
            if s.is_delta() {
                let (k, p) = self.mirror(blend, coat_prob, s.weight * s.pdf, s.pdf);
                return Some(BsdfSample { weight: k / p, pdf: p, ..s });
            }
            (s.wi, s.component)
        };
        smooth_reflection_sample(self, wo, wi, component, mode)
    }

    fn has_smooth(&self) -> bool {
        self.base.has_smooth() || !self.is_coat_delta()
    }

    fn propagate_specular(&self, c: Component, wo: Vec3, mode: TransportMode) -> Option<(Vec3, Rgb)> {
        if c != Component::SpecularReflection || wo.z <= 0.0 {
            return None;
        }
        let blend = self.blend(wo);
        let base = self.base.propagate_specular(c, wo, mode);
        if base.is_none() && !self.is_coat_delta() {
            return None;
        }
        let (k, _) = self.mirror(blend, 0.0, base.map_or(Rgb::ZERO, |b| b.1), 0.0);
        Some((reflect(wo), k))
    }
}
