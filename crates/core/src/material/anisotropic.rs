//! KHR_materials_anisotropy on the opaque glTF model: the specular lobes' GGX gets its own α
//! along a direction in the tangent plane,
//!
//! ```text
//! α_t = mix(roughness², 1, strength²)    along the anisotropy direction
//! α_b = roughness²                        across it
//! ```
//!
//! where the direction is (cos, sin) of anisotropyRotation in the (tangent, bitangent) frame, or
//! the anisotropy texture's RG direction turned by it. The shading frame's x axis is the mesh
//! tangent (`Frame::from_normal_tangent`), so the model turns its directions by the anisotropy
//! angle into a frame where the distribution's x axis is the direction, and evaluates the glTF
//! model there; the diffuse lobe does not see the turn. A material with roughness 0 stays rough
//! across the direction at GGX's smallest α: anisotropy has no delta lobe.

use super::bsdf::{smooth_reflection_sample, Bsdf, BsdfSample, Component, OpaqueBase, TransportMode};
use super::metallic_roughness::{Drawn, MetallicRoughness};
use super::microfacet::{AnisotropicGgx, MIN_ALPHA};
use crate::math::{Rgb, Vec2, Vec3};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Anisotropic {
    /// The glTF model with its own (isotropic, rough) α unused by the specular lobes.
    pub base: MetallicRoughness,
    /// α along and across the anisotropy direction.
    pub ggx: AnisotropicGgx,
    /// The direction's (cos, sin) in the shading frame.
    pub direction: Vec2,
}

impl Anisotropic {
    /// `base` carries the material's colour, metallic and specular; `roughness` its roughness,
    /// `strength` in [0, 1] and `direction` (any length; (1, 0) where it vanishes) the
    /// anisotropy's.
    pub fn new(base: MetallicRoughness, roughness: f32, strength: f32, direction: Vec2) -> Self {
        let across = roughness * roughness;
        let s2 = strength.clamp(0.0, 1.0).powi(2);
        let along = across * (1.0 - s2) + s2;
        let direction = direction.try_normalize().unwrap_or(Vec2::X);
        Anisotropic { base: MetallicRoughness { alpha: base.alpha.max(MIN_ALPHA), ..base }, ggx: AnisotropicGgx::new(along, across), direction }
    }

    /// `w` in the frame whose x axis is the anisotropy direction.
    #[inline]
    fn turned(&self, w: Vec3) -> Vec3 {
        let (c, s) = (self.direction.x, self.direction.y);
        Vec3::new(c * w.x + s * w.y, -s * w.x + c * w.y, w.z)
    }

    /// The inverse of `turned`.
    #[inline]
    fn unturned(&self, w: Vec3) -> Vec3 {
        let (c, s) = (self.direction.x, self.direction.y);
        Vec3::new(c * w.x - s * w.y, s * w.x + c * w.y, w.z)
    }
}

impl Bsdf for Anisotropic {
    fn eval(&self, wo: Vec3, wi: Vec3, _mode: TransportMode) -> Rgb {
        self.base.eval_with(self.ggx, self.turned(wo), self.turned(wi))
    }

    fn pdf(&self, wo: Vec3, wi: Vec3, _mode: TransportMode) -> f32 {
        self.base.pdf_with(self.ggx, self.turned(wo), self.turned(wi))
    }

    fn sample(&self, wo: Vec3, u_lobe: f32, u: Vec2, mode: TransportMode) -> Option<BsdfSample> {
        match self.base.draw_with(self.ggx, self.turned(wo), u_lobe, u)? {
            Drawn::Smooth(wi, component) => smooth_reflection_sample(self, wo, self.unturned(wi), component, mode),
            // `new` keeps the base rough; a base made smooth by hand has no mirror here.
            Drawn::Mirror(_) => None,
        }
    }

    fn has_smooth(&self) -> bool {
        true
    }

    fn propagate_specular(&self, _c: Component, _wo: Vec3, _mode: TransportMode) -> Option<(Vec3, Rgb)> {
        None
    }
}

impl OpaqueBase for Anisotropic {
    fn albedo_hint(&self, wo: Vec3) -> f32 {
        self.base.albedo_hint(wo)
    }

    fn is_delta(&self) -> bool {
        false
    }

    fn mirror(&self, _wo: Vec3) -> (Rgb, f32) {
        (Rgb::ZERO, 0.0)
    }
}
