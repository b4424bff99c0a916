//! Dielectric interfaces with exact Fresnel:
//!
//! * [`Dielectric`]: the boundary of a closed solid (KHR_materials_transmission + volume with
//!   thickness > 0). `wo.z > 0` is outside, `wo.z < 0` inside (the index is inverted there);
//!   total internal reflection. Smooth (α = 0): a delta reflection and a delta refraction chosen
//!   with probability F. Rough: GGX with Walter et al. 2007's BTDF, pbrt-v4's DielectricBxDF.
//! * [`ThinDielectric`]: a thin wall (transmission without volume), pbrt-v4's
//!   ThinDielectricBxDF: internal reflections summed, R' = R + T²R/(1 − R²), and straight-through
//!   transmission wi = −wo. Rough walls use the glTF thin-wall model: the transmission lobe is the
//!   reflection lobe mirrored through the surface plane.
//!
//! Transmission is tinted by `tint` (glTF: baseColor) at every crossing of the interface.
//! Radiance mode divides refracted coefficients by η_t/η_i squared (pbrt's `etap`, η of the `wi`
//! side over η of the `wo` side); importance mode does not. Both models are two-sided.

use super::bsdf::{flip_z, reflect, refract, Bsdf, BsdfSample, Component, TransportMode};
use super::fresnel::{fresnel_dielectric, fresnel_dielectric_f, thin_dielectric_rt};
use super::microfacet::{reflect_about, Ggx, Microfacet, MIN_ALPHA};
use crate::math::{luminance, Rgb, Vec2, Vec3};

/// A valid relative index: finite and positive, else glTF's default 1.5.
#[inline]
pub fn sanitize_ior(ior: f32) -> f32 {
    if ior.is_finite() && ior > 0.0 {
        ior
    } else {
        1.5
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dielectric {
    /// η_inside / η_outside (the ior; exterior is 1).
    pub eta: f32,
    /// GGX α, or 0 for a smooth interface (delta lobes).
    pub alpha: f32,
    /// Multiplies every transmission (glTF baseColor).
    pub tint: Rgb,
}

impl Dielectric {
    pub fn smooth(eta: f32, tint: Rgb) -> Self {
        Dielectric { eta: sanitize_ior(eta), alpha: 0.0, tint }
    }
    pub fn rough(eta: f32, alpha: f32, tint: Rgb) -> Self {
        Dielectric { eta: sanitize_ior(eta), alpha: alpha.clamp(MIN_ALPHA, 1.0), tint }
    }
    #[inline]
    pub fn is_smooth(&self) -> bool {
        self.alpha == 0.0
    }
    /// Smooth, or index-matched (η = 1: a rough interface that does not refract is a delta
    /// pass-through, as in pbrt).
    #[inline]
    pub fn is_delta(&self) -> bool {
        self.alpha == 0.0 || self.eta == 1.0
    }

    /// Estimated albedo at `wo` (for lobe selection in mixtures): R + T·lum(tint) at |cos θo|.
    pub fn albedo_hint(&self, wo: Vec3) -> f32 {
        let r = fresnel_dielectric_f(wo.z, self.eta);
        r + (1.0 - r) * luminance(self.tint).max(0.0)
    }

    /// The discrete probability with which `sample` picks delta component `c`.
    pub fn delta_prob(&self, c: Component, wo: Vec3) -> f32 {
        if !self.is_delta() || wo.z == 0.0 {
            return 0.0;
        }
        let r = fresnel_dielectric_f(wo.z, self.eta);
        match c {
            Component::SpecularReflection => r,
            Component::SpecularTransmission => 1.0 - r,
            _ => 0.0,
        }
    }

    /// The generalised half vector of (wo, wi), facing +z, the relative index etap of the
    /// transmission (1 for reflection), and whether it is a reflection. `None` when degenerate
    /// or the microfacet is back-facing for either direction.
    #[inline]
    fn half_vector(&self, wo: Vec3, wi: Vec3) -> Option<(Vec3, f32, bool)> {
        let (co, ci) = (wo.z, wi.z);
        if co == 0.0 || ci == 0.0 {
            return None;
        }
        let is_reflect = co * ci > 0.0;
        let etap = if is_reflect {
            1.0
        } else if co > 0.0 {
            self.eta
        } else {
            1.0 / self.eta
        };
        let wm = wi * etap + wo;
        if wm.length_squared() == 0.0 {
            return None;
        }
        let mut wm = wm.normalize();
        if wm.z < 0.0 {
            wm = -wm;
        }
        if wm.dot(wi) * ci < 0.0 || wm.dot(wo) * co < 0.0 {
            return None;
        }
        Some((wm, etap, is_reflect))
    }
}

impl Bsdf for Dielectric {
    fn eval(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        if self.is_delta() {
            return Rgb::ZERO;
        }
        let Some((wm, etap, is_reflect)) = self.half_vector(wo, wi) else { return Rgb::ZERO };
        let g = Ggx::new(self.alpha);
        let f = fresnel_dielectric_f(wo.dot(wm), self.eta);
        if is_reflect {
            return Rgb::splat(g.d(wm) * g.g2(wo, wi) * f / (4.0 * wi.z * wo.z).abs());
        }
        let denom = wi.dot(wm) + wo.dot(wm) / etap;
        let denom = denom * denom * wi.z * wo.z;
        let mut ft = g.d(wm) * (1.0 - f) * g.g2(wo, wi) * (wi.dot(wm) * wo.dot(wm) / denom).abs();
        if mode == TransportMode::Radiance {
            ft /= etap * etap;
        }
        self.tint * ft
    }

    fn pdf(&self, wo: Vec3, wi: Vec3, _mode: TransportMode) -> f32 {
        if self.is_delta() {
            return 0.0;
        }
        let Some((wm, etap, is_reflect)) = self.half_vector(wo, wi) else { return 0.0 };
        let g = Ggx::new(self.alpha);
        let r = fresnel_dielectric_f(wo.dot(wm), self.eta);
        let dm = g.visible_pdf(wo, wm);
        if is_reflect {
            dm / (4.0 * wo.dot(wm).abs()) * r
        } else {
            let denom = wi.dot(wm) + wo.dot(wm) / etap;
            dm * wi.dot(wm).abs() / (denom * denom) * (1.0 - r)
        }
    }

    #[inline(always)]
    fn sample(&self, wo: Vec3, u_lobe: f32, u: Vec2, mode: TransportMode) -> Option<BsdfSample> {
        if wo.z == 0.0 {
            return None;
        }
        if self.is_delta() {
            let r = fresnel_dielectric_f(wo.z, self.eta);
            if u_lobe < r {
                return Some(BsdfSample { wi: reflect(wo), weight: Rgb::ONE, pdf: r, component: Component::SpecularReflection, eta: 1.0 });
            }
            let (wi, etap) = refract(wo, Vec3::Z, self.eta)?;
            let mut weight = self.tint;
            if mode == TransportMode::Radiance {
                weight /= etap * etap;
            }
            return Some(BsdfSample { wi, weight, pdf: 1.0 - r, component: Component::SpecularTransmission, eta: etap });
        }
        let g = Ggx::new(self.alpha);
        let wm = g.sample_visible(wo, u);
        let fr = fresnel_dielectric(wo.dot(wm), self.eta);
        let (wi, component, eta) = if u_lobe < fr.reflectance {
            let wi = reflect_about(wo, wm);
            if wi.z * wo.z <= 0.0 {
                return None;
            }
            (wi, Component::GlossyReflection, 1.0)
        } else {
            let (wi, etap) = refract(wo, wm, self.eta)?;
            if wi.z * wo.z >= 0.0 {
                return None;
            }
            (wi, Component::GlossyTransmission, etap)
        };
        let pdf = self.pdf(wo, wi, mode);
        if !(pdf > 0.0) {
            return None;
        }
        let f = self.eval(wo, wi, mode);
        Some(BsdfSample { wi, weight: f * (wi.z.abs() / pdf), pdf, component, eta })
    }

    fn has_smooth(&self) -> bool {
        !self.is_smooth() && self.eta != 1.0
    }

    fn propagate_specular(&self, c: Component, wo: Vec3, mode: TransportMode) -> Option<(Vec3, Rgb)> {
        if !self.is_delta() || wo.z == 0.0 {
            return None;
        }
        let r = fresnel_dielectric_f(wo.z, self.eta);
        match c {
            Component::SpecularReflection => Some((reflect(wo), Rgb::splat(r))),
            Component::SpecularTransmission => {
                let (wi, etap) = refract(wo, Vec3::Z, self.eta)?;
                let mut f = self.tint * (1.0 - r);
                if mode == TransportMode::Radiance {
                    f /= etap * etap;
                }
                Some((wi, f))
            }
            _ => None,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThinDielectric {
    /// The wall material's ior (relative to the surroundings on both sides).
    pub eta: f32,
    /// GGX α, or 0 for a smooth wall (delta lobes).
    pub alpha: f32,
    /// Multiplies the transmission (glTF baseColor).
    pub tint: Rgb,
}

impl ThinDielectric {
    pub fn smooth(eta: f32, tint: Rgb) -> Self {
        ThinDielectric { eta: sanitize_ior(eta), alpha: 0.0, tint }
    }
    pub fn rough(eta: f32, alpha: f32, tint: Rgb) -> Self {
        ThinDielectric { eta: sanitize_ior(eta), alpha: alpha.clamp(MIN_ALPHA, 1.0), tint }
    }
    #[inline]
    pub fn is_smooth(&self) -> bool {
        self.alpha == 0.0
    }

    /// (R', T') of the slab at |cos| = c.
    #[inline]
    pub fn rt(&self, c: f32) -> (f32, f32) {
        thin_dielectric_rt(c, self.eta)
    }

    pub fn albedo_hint(&self, wo: Vec3) -> f32 {
        let (r, t) = self.rt(wo.z.abs());
        r + t * luminance(self.tint).max(0.0)
    }

    pub fn delta_prob(&self, c: Component, wo: Vec3) -> f32 {
        if !self.is_smooth() || wo.z == 0.0 {
            return 0.0;
        }
        let (r, t) = self.rt(wo.z.abs());
        match c {
            Component::SpecularReflection => r,
            Component::SpecularTransmission => t,
            _ => 0.0,
        }
    }

    /// The upper-side configuration: (wo', wi') with wo'.z > 0 (both mirrored when wo is below),
    /// wi' mirrored again when it is a transmission so the lobe is a reflection lobe; and whether
    /// it was a transmission.
    #[inline]
    fn upper(wo: Vec3, wi: Vec3) -> (Vec3, Vec3, bool) {
        let (wo, wi) = if wo.z < 0.0 { (flip_z(wo), flip_z(wi)) } else { (wo, wi) };
        if wi.z < 0.0 {
            (wo, flip_z(wi), true)
        } else {
            (wo, wi, false)
        }
    }
}

impl Bsdf for ThinDielectric {
    fn eval(&self, wo: Vec3, wi: Vec3, _mode: TransportMode) -> Rgb {
        if self.is_smooth() || wo.z == 0.0 || wi.z == 0.0 {
            return Rgb::ZERO;
        }
        let (wo, wr, trans) = Self::upper(wo, wi);
        let g = Ggx::new(self.alpha);
        let h = (wo + wr).normalize();
        let (r, t) = self.rt(wo.dot(h));
        let s = g.specular_brdf(wo, wr);
        if trans {
            self.tint * (t * s)
        } else {
            Rgb::splat(r * s)
        }
    }

    fn pdf(&self, wo: Vec3, wi: Vec3, _mode: TransportMode) -> f32 {
        if self.is_smooth() || wo.z == 0.0 || wi.z == 0.0 {
            return 0.0;
        }
        let (wo, wr, trans) = Self::upper(wo, wi);
        let g = Ggx::new(self.alpha);
        let h = (wo + wr).normalize();
        let (r, t) = self.rt(wo.dot(h));
        g.reflection_pdf(wo, wr) * if trans { t } else { r }
    }

    #[inline(always)]
    fn sample(&self, wo: Vec3, u_lobe: f32, u: Vec2, mode: TransportMode) -> Option<BsdfSample> {
        if wo.z == 0.0 {
            return None;
        }
        if self.is_smooth() {
            let (r, t) = self.rt(wo.z.abs());
            if u_lobe < r {
                return Some(BsdfSample { wi: reflect(wo), weight: Rgb::ONE, pdf: r, component: Component::SpecularReflection, eta: 1.0 });
            }
            return Some(BsdfSample { wi: -wo, weight: self.tint, pdf: t, component: Component::SpecularTransmission, eta: 1.0 });
        }
        let below = wo.z < 0.0;
        let wo_u = if below { flip_z(wo) } else { wo };
        let g = Ggx::new(self.alpha);
        let m = g.sample_visible(wo_u, u);
        let wr = reflect_about(wo_u, m);
        if wr.z <= 0.0 {
            return None;
        }
        let (r, _) = self.rt(wo_u.dot(m));
        let (mut wi, component) = if u_lobe < r { (wr, Component::GlossyReflection) } else { (flip_z(wr), Component::GlossyTransmission) };
        if below {
            wi = flip_z(wi);
        }
        let pdf = self.pdf(wo, wi, mode);
        if !(pdf > 0.0) {
            return None;
        }
        let f = self.eval(wo, wi, mode);
        Some(BsdfSample { wi, weight: f * (wi.z.abs() / pdf), pdf, component, eta: 1.0 })
    }

    fn has_smooth(&self) -> bool {
        !self.is_smooth()
    }

    fn propagate_specular(&self, c: Component, wo: Vec3, _mode: TransportMode) -> Option<(Vec3, Rgb)> {
        if !self.is_smooth() || wo.z == 0.0 {
            return None;
        }
        let (r, t) = self.rt(wo.z.abs());
        match c {
            Component::SpecularReflection => Some((reflect(wo), Rgb::splat(r))),
            Component::SpecularTransmission => Some((-wo, self.tint * t)),
            _ => None,
        }
    }
}
