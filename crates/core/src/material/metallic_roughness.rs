//! The glTF 2.0 metallic-roughness BRDF (spec Appendix B) with KHR_materials_specular and
//! KHR_materials_ior:
//!
//! ```text
//! metal      = specular_brdf(α) · Schlick(f0 = baseColor, f90 = 1, VdotH)
//! dielectric = (1 − s·max(F)) · baseColor/π + s · F · specular_brdf(α),
//!              F = Schlick(f0 = min(F0(ior) · specularColor, 1), f90 = 1, VdotH)
//! material   = mix(dielectric, metal, metallic)
//! specular_brdf(α) = D(h) G2(wo, wi) / (4 |cos θo| |cos θi|),   α = roughness²
//! ```
//!
//! Roughness 0 makes both specular parts one delta lobe (perfect mirror reflection, coefficient
//! evaluated at VdotH = cos θo); the diffuse base then uses (1 − s·max F(cos θo)), so a white
//! smooth dielectric with white specularColor reflects exactly 1.
//!
//! One-sided: zero / `None` when `wo.z <= 0` or `wi.z <= 0`. Double-sided materials are handled
//! by the integrator flipping the shading frame.

use super::bsdf::{reflect, smooth_reflection_sample, Bsdf, BsdfSample, Component, OpaqueBase, TransportMode};
use super::fresnel::{f0_from_ior, schlick};
use super::microfacet::{alpha_from_roughness, reflect_about, Ggx, Microfacet};
use crate::math::{luminance, max_component, Rgb, Vec2, Vec3};
use crate::sampling::{cosine_hemisphere, cosine_hemisphere_pdf};
use std::f32::consts::FRAC_1_PI;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MetallicRoughness {
    pub base_color: Rgb,
    pub metallic: f32,
    /// GGX α (≥ `MIN_ALPHA`), or exactly 0 for roughness 0: delta specular lobe.
    pub alpha: f32,
    /// KHR_materials_specular `specularFactor` s (the weight of the dielectric layer).
    pub specular: f32,
    /// Dielectric F0 = min(F0(ior) · specularColor, 1).
    pub f0: Rgb,
}

impl MetallicRoughness {
    /// From glTF parameters. `roughness == 0` gives the delta (mirror) specular lobe; any positive
    /// roughness gives GGX with α = max(roughness², `MIN_ALPHA`).
    pub fn new(base_color: Rgb, metallic: f32, roughness: f32, specular: f32, specular_color: Rgb, ior: f32) -> Self {
        let alpha = if roughness <= 0.0 { 0.0 } else { alpha_from_roughness(roughness) };
        MetallicRoughness {
            base_color: base_color.max(Rgb::ZERO),
            metallic: metallic.clamp(0.0, 1.0),
            alpha,
            specular: specular.clamp(0.0, 1.0),
            f0: (specular_color.max(Rgb::ZERO) * f0_from_ior(ior)).min(Rgb::ONE),
        }
    }

    #[inline]
    pub fn is_delta(&self) -> bool {
        self.alpha == 0.0
    }

    #[inline]
    fn ggx(&self) -> Ggx {
        Ggx::new(self.alpha)
    }

    /// The diffuse coefficient (multiplies 1/π) and the specular coefficient (multiplies
    /// specular_brdf, or is the delta lobe's coefficient) at VdotH = `c`.
    #[inline]
    pub fn coefficients(&self, c: f32) -> (Rgb, Rgb) {
        let (diffuse, ks) = self.diffuse_weight_and_specular(c);
        ((self.base_color * diffuse).max(Rgb::ZERO), ks)
    }

    /// What the diffuse base gets of the light at VdotH = `c`, (1 − metallic)·(1 − s·max F), and
    /// the specular coefficient: the diffuse coefficient without its colour, which a diffuse
    /// transmission lobe shares (KHR_materials_diffuse_transmission).
    #[inline]
    pub fn diffuse_weight_and_specular(&self, c: f32) -> (f32, Rgb) {
        let m = self.metallic;
        let f_d = schlick(self.f0, 1.0, c);
        let f_m = schlick(self.base_color, 1.0, c);
        let ks = f_d * ((1.0 - m) * self.specular) + f_m * m;
        ((1.0 - m) * (1.0 - self.specular * max_component(f_d)), ks)
    }

    /// Unnormalised lobe-selection weights (diffuse, specular) at cos θo: the lobes' estimated
    /// albedos (luminance of their coefficients at VdotH = cos θo). Zero below the surface.
    #[inline]
    pub fn lobe_weights(&self, wo: Vec3) -> (f32, f32) {
        lobe_weights_of(|c| self.coefficients(c), wo)
    }

    /// An estimate of the directional albedo at `wo`, for lobe selection in mixtures.
    #[inline]
    pub fn albedo_hint(&self, wo: Vec3) -> f32 {
        let (a, b) = self.lobe_weights(wo);
        a + b
    }

    #[inline]
    fn probs(&self, wo: Vec3) -> Option<(f32, f32)> {
        probs_of(|c| self.coefficients(c), wo)
    }

    /// The discrete probability with which `sample` picks delta component `c`.
    pub fn delta_prob(&self, c: Component, wo: Vec3) -> f32 {
        if c != Component::SpecularReflection || !self.is_delta() {
            return 0.0;
        }
        self.probs(wo).map_or(0.0, |p| p.1)
    }
}

/// `MetallicRoughness::lobe_weights` for the coefficients `k` (a function of VdotH).
#[inline(always)]
fn lobe_weights_of(k: impl Fn(f32) -> (Rgb, Rgb), wo: Vec3) -> (f32, f32) {
    if wo.z <= 0.0 {
        return (0.0, 0.0);
    }
    let (kd, ks) = k(wo.z);
    (luminance(kd).max(0.0), luminance(ks).max(0.0))
}

/// The lobe probabilities (diffuse, specular) for the coefficients `k`.
#[inline(always)]
fn probs_of(k: impl Fn(f32) -> (Rgb, Rgb), wo: Vec3) -> Option<(f32, f32)> {
    let (wd, ws) = lobe_weights_of(k, wo);
    let t = wd + ws;
    if !(t > 0.0) {
        return None;
    }
    Some((wd / t, ws / t))
}

/// What [`MetallicRoughness::draw_with`] drew: a direction from a smooth lobe, whose value and
/// density the caller completes (`smooth_reflection_sample`), or the whole mirror sample.
pub enum Drawn {
    Smooth(Vec3, Component),
    Mirror(BsdfSample),
}

/// The model's value, density and sampling with the specular lobe's distribution `g` given:
/// `self.ggx()` for the glTF model, an anisotropic one for KHR_materials_anisotropy (whose
/// caller has turned the directions into the anisotropy's frame).
impl MetallicRoughness {
    #[inline(always)]
    pub fn eval_with<G: Microfacet>(&self, g: G, wo: Vec3, wi: Vec3) -> Rgb {
        self.eval_coefficients(g, |c| self.coefficients(c), wo, wi)
    }

    #[inline(always)]
    pub fn pdf_with<G: Microfacet>(&self, g: G, wo: Vec3, wi: Vec3) -> f32 {
        self.pdf_coefficients(g, |c| self.coefficients(c), wo, wi)
    }

    /// Chooses a lobe and draws from it.
    #[inline(always)]
    pub fn draw_with<G: Microfacet>(&self, g: G, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<Drawn> {
        self.draw_coefficients(g, |c| self.coefficients(c), wo, u_lobe, u)
    }

    /// The model with the diffuse and specular coefficients `k` at VdotH (the plain model's are
    /// `coefficients`; a thin film changes them, `iridescence`).
    #[inline(always)]
    pub fn eval_coefficients<G: Microfacet>(&self, g: G, k: impl Fn(f32) -> (Rgb, Rgb), wo: Vec3, wi: Vec3) -> Rgb {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Rgb::ZERO;
        }
        if self.is_delta() {
            let (kd, _) = k(wo.z);
            return kd * FRAC_1_PI;
        }
        let h = (wo + wi).normalize();
        let c = wo.dot(h);
        let (kd, ks) = k(c);
        kd * FRAC_1_PI + ks * g.specular_brdf(wo, wi)
    }

    #[inline(always)]
    pub fn pdf_coefficients<G: Microfacet>(&self, g: G, k: impl Fn(f32) -> (Rgb, Rgb), wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        let Some((pd, ps)) = probs_of(k, wo) else { return 0.0 };
        let mut p = pd * cosine_hemisphere_pdf(wi.z);
        if !self.is_delta() && ps > 0.0 {
            p += ps * g.reflection_pdf(wo, wi);
        }
        p
    }

    #[inline(always)]
    pub fn draw_coefficients<G: Microfacet>(&self, g: G, k: impl Fn(f32) -> (Rgb, Rgb), wo: Vec3, u_lobe: f32, u: Vec2) -> Option<Drawn> {
        if wo.z <= 0.0 {
            return None;
        }
        let (pd, ps) = probs_of(&k, wo)?;
        Some(if u_lobe < pd || ps == 0.0 {
            Drawn::Smooth(cosine_hemisphere(u), Component::DiffuseReflection)
        } else if self.is_delta() {
            let (_, ks) = k(wo.z);
            Drawn::Mirror(BsdfSample { wi: reflect(wo), weight: ks / ps, pdf: ps, component: Component::SpecularReflection, eta: 1.0 })
        } else {
            Drawn::Smooth(reflect_about(wo, g.sample_visible(wo, u)), Component::GlossyReflection)
        })
    }
}

impl Bsdf for MetallicRoughness {
    fn eval(&self, wo: Vec3, wi: Vec3, _mode: TransportMode) -> Rgb {
        self.eval_with(self.ggx(), wo, wi)
    }

    fn pdf(&self, wo: Vec3, wi: Vec3, _mode: TransportMode) -> f32 {
        self.pdf_with(self.ggx(), wo, wi)
    }

    #[inline(always)]
    fn sample(&self, wo: Vec3, u_lobe: f32, u: Vec2, mode: TransportMode) -> Option<BsdfSample> {
        match self.draw_with(self.ggx(), wo, u_lobe, u)? {
            Drawn::Smooth(wi, component) => smooth_reflection_sample(self, wo, wi, component, mode),
            Drawn::Mirror(sample) => Some(sample),
        }
    }

    fn has_smooth(&self) -> bool {
        !self.is_delta() || (self.metallic < 1.0 && max_component(self.base_color) > 0.0)
    }

    fn propagate_specular(&self, c: Component, wo: Vec3, _mode: TransportMode) -> Option<(Vec3, Rgb)> {
        if c != Component::SpecularReflection || !self.is_delta() || wo.z <= 0.0 {
            return None;
        }
        let (_, ks) = self.coefficients(wo.z);
        Some((reflect(wo), ks))
    }
}

impl OpaqueBase for MetallicRoughness {
    fn albedo_hint(&self, wo: Vec3) -> f32 {
        MetallicRoughness::albedo_hint(self, wo)
    }

    fn is_delta(&self) -> bool {
        MetallicRoughness::is_delta(self)
    }

    fn mirror(&self, wo: Vec3) -> (Rgb, f32) {
        if !self.is_delta() {
            return (Rgb::ZERO, 0.0);
        }
        (self.coefficients(wo.z).1, self.delta_prob(Component::SpecularReflection, wo))
    }
}
