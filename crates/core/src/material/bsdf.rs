//! The BSDF interface. All directions are in the local shading frame (z = shading normal) and
//! point away from the surface: `wo` towards where the path came from (the camera side when
//! tracing from the eye), `wi` the sampled continuation.

use crate::math::{Rgb, Vec2, Vec3};

/// Which quantity flows along the path: radiance (paths traced from the camera) or importance
/// (paths traced from lights). Refraction scales radiance by 1/η² but not importance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TransportMode {
    Radiance,
    Importance,
}

/// The lobe a sample came from. Whether a lobe is delta is fixed by the material, never decided
/// per sample, so a path's signature (notes §1.4) is well defined.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Component {
    DiffuseReflection,
    DiffuseTransmission,
    GlossyReflection,
    GlossyTransmission,
    SpecularReflection,
    SpecularTransmission,
}

impl Component {
    pub fn is_delta(self) -> bool {
        matches!(self, Component::SpecularReflection | Component::SpecularTransmission)
    }
    pub fn is_transmission(self) -> bool {
        matches!(self, Component::DiffuseTransmission | Component::GlossyTransmission | Component::SpecularTransmission)
    }
}

#[derive(Clone, Copy, Debug)]
pub struct BsdfSample {
    pub wi: Vec3,
    /// The throughput factor f·|cos θi| / pdf of this sample (for a delta lobe: its coefficient F
    /// divided by the discrete probability of choosing the lobe).
    pub weight: Rgb,
    /// Smooth lobes: the solid-angle density of the whole mixture at `wi`, as `Bsdf::pdf` gives it.
    /// Delta lobes: the discrete probability of the chosen lobe.
    pub pdf: f32,
    pub component: Component,
    /// For transmission the relative index of refraction η_t/η_i of the side `wi` enters (pbrt's
    /// `etap`; radiance-mode weights carry 1/eta²), 1 for reflection. Russian roulette multiplies
    /// by eta² so the radiance compression of refraction does not kill paths.
    pub eta: f32,
}

impl BsdfSample {
    pub fn is_delta(&self) -> bool {
        self.component.is_delta()
    }
}

pub trait Bsdf {
    /// f(wo, wi) of the smooth lobes, without the cosine. Delta lobes evaluate to zero.
    fn eval(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb;
    /// Solid-angle density with which `sample` produces `wi` through its smooth lobes.
    fn pdf(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> f32;
    /// Chooses a lobe with `u_lobe` and a direction with `u`.
    fn sample(&self, wo: Vec3, u_lobe: f32, u: Vec2, mode: TransportMode) -> Option<BsdfSample>;
    /// Whether some lobe is smooth (light sampling can help).
    fn has_smooth(&self) -> bool;
    /// Deterministic continuation through a delta component: the outgoing direction and its
    /// coefficient F (Fresnel, colour, and 1/η² in radiance mode), not F/|cos θ|.
    fn propagate_specular(&self, component: Component, wo: Vec3, mode: TransportMode) -> Option<(Vec3, Rgb)>;
}

/// What a layer on top (a clear coat, a sheen) needs to know of the opaque BSDF under it.
pub trait OpaqueBase: Bsdf + Copy {
    /// An estimate of the directional albedo towards `wo`, to choose between layers with.
    fn albedo_hint(&self, wo: Vec3) -> f32;
    /// Whether it has the mirror lobe (a `SpecularReflection` component).
    fn is_delta(&self) -> bool;
    /// The mirror lobe's coefficient towards `wo` (above the surface) and the probability with
    /// which `sample` picks it; zeros without a mirror lobe.
    fn mirror(&self, wo: Vec3) -> (Rgb, f32);
}

/// The sample of a smooth reflection lobe that drew `wi`, with the whole BSDF's density and
/// value there (a mixture's sample carries its mixture density); `None` below the surface or
/// where the density vanishes.
#[inline(always)]
pub fn smooth_reflection_sample(b: &impl Bsdf, wo: Vec3, wi: Vec3, component: Component, mode: TransportMode) -> Option<BsdfSample> {
    if wi.z <= 0.0 {
        return None;
    }
    let pdf = b.pdf(wo, wi, mode);
    if !(pdf > 0.0) {
        return None;
    }
    let f = b.eval(wo, wi, mode);
    Some(BsdfSample { wi, weight: f * (wi.z / pdf), pdf, component, eta: 1.0 })
}

#[inline]
pub fn cos_theta(w: Vec3) -> f32 {
    w.z
}
#[inline]
pub fn abs_cos_theta(w: Vec3) -> f32 {
    w.z.abs()
}
#[inline]
pub fn same_hemisphere(a: Vec3, b: Vec3) -> bool {
    a.z * b.z > 0.0
}
#[inline]
pub fn reflect(wo: Vec3) -> Vec3 {
    Vec3::new(-wo.x, -wo.y, wo.z)
}

/// Refraction of `w` (pointing away from the surface) through an interface with unit normal `n`,
/// where `eta` = η on the side opposite to `n` over η on the side of `n` (the ior of a solid
/// whose outward normal is `n`). Works from either side. Returns the refracted direction (also
/// pointing away from the surface, on the other side) and the relative index η_t/η_i actually
/// crossed (pbrt's `etap`), or `None` under total internal reflection.
#[inline]
pub fn refract(w: Vec3, n: Vec3, eta: f32) -> Option<(Vec3, f32)> {
    let mut cos_i = n.dot(w);
    let mut eta = eta;
    let mut n = n;
    if cos_i < 0.0 {
        eta = 1.0 / eta;
        cos_i = -cos_i;
        n = -n;
    }
    let sin2_i = (1.0 - cos_i * cos_i).max(0.0);
    let sin2_t = sin2_i / (eta * eta);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let wt = -w / eta + n * (cos_i / eta - cos_t);
    Some((wt, eta))
}

/// `w` mirrored through the surface plane (z → −z): maps a reflection lobe onto the
/// straight-through transmission lobe of a thin wall and back.
#[inline]
pub fn flip_z(w: Vec3) -> Vec3 {
    Vec3::new(w.x, w.y, -w.z)
}
