//! Partial transmission: a glTF metallic-roughness surface mixed with a dielectric interface.
//!
//! ```text
//! f = (1 − w) · f_opaque + w · f_interface,   w = (1 − metallic) · transmission
//! ```
//!
//! where `f_opaque` is [`MetallicRoughness`] with metallic' = metallic / (1 − w), so that the
//! metal part keeps weight `metallic` and the opaque dielectric (Lambert + specular layer) gets
//! (1 − metallic)(1 − transmission): transmission replaces that fraction of the dielectric base,
//! the metal part is unchanged. At transmission 1 (metallic 0) this is exactly the interface
//! model; at transmission 0 exactly the opaque glTF model.
//!
//! Sidedness: a thin-wall mixture is symmetric (both directions are mirrored to the upper side
//! when `wo.z < 0`). A solid mixture is not: its opaque lobes act on the outside only, so from
//! inside the solid only the interface (weight w) scatters and the rest is absorbed (the
//! documented approximation for partial transmission on a closed solid).
//!
//! Delta lobes of both parts that share a component (the mirror reflection of a smooth opaque
//! part and of a smooth interface) are one component: `propagate_specular` returns the summed
//! coefficient and `sample` the summed selection probability.

use super::bsdf::{flip_z, Bsdf, BsdfSample, Component, TransportMode};
use super::dielectric::{Dielectric, ThinDielectric};
use super::metallic_roughness::MetallicRoughness;
use crate::math::{Rgb, Vec2, Vec3};

/// The transmissive part of a [`Mixture`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Interface {
    Solid(Dielectric),
    Thin(ThinDielectric),
}

impl Interface {
    fn albedo_hint(&self, wo: Vec3) -> f32 {
        match self {
            Interface::Solid(d) => d.albedo_hint(wo),
            Interface::Thin(d) => d.albedo_hint(wo),
        }
    }
    fn delta_prob(&self, c: Component, wo: Vec3) -> f32 {
        match self {
            Interface::Solid(d) => d.delta_prob(c, wo),
            Interface::Thin(d) => d.delta_prob(c, wo),
        }
    }
    fn bsdf(&self) -> &dyn Bsdf {
        match self {
            Interface::Solid(d) => d,
            Interface::Thin(d) => d,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mixture {
    pub opaque: MetallicRoughness,
    pub interface: Interface,
    /// The interface's weight w = (1 − metallic)·transmission ∈ [0, 1].
    pub weight: f32,
}

impl Mixture {
    /// From the glTF parameters: `opaque` carries the material's own metallic, which is
    /// renormalised here.
    pub fn new(mut opaque: MetallicRoughness, interface: Interface, transmission: f32) -> Self {
        let m = opaque.metallic;
        let w = ((1.0 - m) * transmission.clamp(0.0, 1.0)).clamp(0.0, 1.0);
        opaque.metallic = if w < 1.0 { (m / (1.0 - w)).clamp(0.0, 1.0) } else { 0.0 };
        Mixture { opaque, interface, weight: w }
    }

    #[inline]
    fn is_thin(&self) -> bool {
        matches!(self.interface, Interface::Thin(_))
    }

    /// Local directions: thin mixtures are evaluated on the upper side.
    #[inline]
    fn orient(&self, wo: Vec3, wi: Vec3) -> (Vec3, Vec3, bool) {
        if self.is_thin() && wo.z < 0.0 {
            (flip_z(wo), flip_z(wi), true)
        } else {
            (wo, wi, false)
        }
    }

    /// Selection probabilities (opaque, interface) at an oriented `wo`.
    #[inline]
    fn probs(&self, wo: Vec3) -> Option<(f32, f32)> {
        let a = (1.0 - self.weight) * self.opaque.albedo_hint(wo);
        let b = self.weight * self.interface.albedo_hint(wo);
        let t = a + b;
        if !(t > 0.0) {
            return None;
        }
        Some((a / t, b / t))
    }

    fn eval_oriented(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        let w = self.weight;
        let mut f = Rgb::ZERO;
        if w < 1.0 {
            f += self.opaque.eval(wo, wi, mode) * (1.0 - w);
        }
        if w > 0.0 {
            f += self.interface.bsdf().eval(wo, wi, mode) * w;
        }
        f
    }

    fn pdf_oriented(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> f32 {
        let Some((pa, pb)) = self.probs(wo) else { return 0.0 };
        let mut p = 0.0;
        if pa > 0.0 {
            p += pa * self.opaque.pdf(wo, wi, mode);
        }
        if pb > 0.0 {
            p += pb * self.interface.bsdf().pdf(wo, wi, mode);
        }
        p
    }

    fn propagate_oriented(&self, c: Component, wo: Vec3, mode: TransportMode) -> Option<(Vec3, Rgb)> {
        let w = self.weight;
        let a = if w < 1.0 { self.opaque.propagate_specular(c, wo, mode) } else { None };
        let b = if w > 0.0 { self.interface.bsdf().propagate_specular(c, wo, mode) } else { None };
        match (a, b) {
            (Some((wa, fa)), Some((_, fb))) => Some((wa, fa * (1.0 - w) + fb * w)),
            (Some((wa, fa)), None) => Some((wa, fa * (1.0 - w))),
            (None, Some((wb, fb))) => Some((wb, fb * w)),
            (None, None) => None,
        }
    }
}

impl Bsdf for Mixture {
    fn eval(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        let (wo, wi, _) = self.orient(wo, wi);
        self.eval_oriented(wo, wi, mode)
    }

    fn pdf(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> f32 {
        let (wo, wi, _) = self.orient(wo, wi);
        self.pdf_oriented(wo, wi, mode)
    }

    #[inline(always)]
    fn sample(&self, wo: Vec3, u_lobe: f32, u: Vec2, mode: TransportMode) -> Option<BsdfSample> {
        let (wo, _, flipped) = self.orient(wo, Vec3::Z);
        let (pa, pb) = self.probs(wo)?;
        let s = if u_lobe < pa {
            self.opaque.sample(wo, (u_lobe / pa).min(0.999_999_9), u, mode)?
        } else {
            self.interface.bsdf().sample(wo, ((u_lobe - pa) / pb).clamp(0.0, 0.999_999_9), u, mode)?
        };
        let unflip = |w: Vec3| if flipped { flip_z(w) } else { w };
        if s.component.is_delta() {
            let c = s.component;
            let p = pa * self.opaque.delta_prob(c, wo) + pb * self.interface.delta_prob(c, wo);
            let (_, f) = self.propagate_oriented(c, wo, mode)?;
            if !(p > 0.0) {
                return None;
            }
            return Some(BsdfSample { wi: unflip(s.wi), weight: f / p, pdf: p, component: c, eta: s.eta });
        }
        let pdf = self.pdf_oriented(wo, s.wi, mode);
        if !(pdf > 0.0) {
            return None;
        }
        let f = self.eval_oriented(wo, s.wi, mode);
        Some(BsdfSample { wi: unflip(s.wi), weight: f * (s.wi.z.abs() / pdf), pdf, component: s.component, eta: s.eta })
    }

    fn has_smooth(&self) -> bool {
        (self.weight < 1.0 && self.opaque.has_smooth()) || (self.weight > 0.0 && self.interface.bsdf().has_smooth())
    }

    fn propagate_specular(&self, c: Component, wo: Vec3, mode: TransportMode) -> Option<(Vec3, Rgb)> {
        let (wo, _, flipped) = self.orient(wo, Vec3::Z);
        let (wi, f) = self.propagate_oriented(c, wo, mode)?;
        Some((if flipped { flip_z(wi) } else { wi }, f))
    }
}
