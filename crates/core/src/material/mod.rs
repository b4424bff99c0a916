//! Materials: the glTF metallic-roughness model and its extensions, turned into BSDFs at a point.
//!
//! [`MaterialDesc`] holds the parameters as the file gives them; [`Material::bsdf_at`] evaluates
//! textures at a surface point and returns a concrete [`bsdf::SurfaceBsdf`] in the shading frame.

pub mod anisotropic;
pub mod bsdf;
pub mod clearcoat;
pub mod dielectric;
pub mod fresnel;
pub mod iridescence;
pub mod lambert;
pub mod metallic_roughness;
pub mod microfacet;
pub mod mixture;
pub mod normal_map;
pub mod sheen;
pub mod texture;
pub mod translucent;

#[cfg(test)]
pub mod chi2;
#[cfg(test)]
mod tests;

pub use bsdf::{Bsdf, BsdfSample, Component, TransportMode};
pub use texture::{TexCoords, Texture, TextureRef};

use crate::animation::{Interpolation, KeyedColor, Track};
use std::borrow::Cow;
use crate::math::Rgb;

/// A glTF material's parameters (core model plus the KHR extensions we read).
#[derive(Clone, Debug)]
pub struct MaterialDesc {
    pub name: String,
    pub base_color: Rgb,
    pub base_color_texture: Option<TextureRef>,
    pub metallic: f32,
    pub roughness: f32,
    /// glTF metallicRoughness texture: roughness in G, metallic in B.
    pub metallic_roughness_texture: Option<TextureRef>,
    pub normal_texture: Option<TextureRef>,
    pub normal_scale: f32,
    /// KHR_materials_specular: specularFactor, its texture (A), specularColorFactor and its
    /// texture (RGB, sRGB).
    pub specular: f32,
    pub specular_texture: Option<TextureRef>,
    pub specular_color: Rgb,
    pub specular_color_texture: Option<TextureRef>,
    /// KHR_materials_ior (default 1.5).
    pub ior: f32,
    /// KHR_materials_transmission: transmissionFactor and its texture (R). A factor above 0
    /// makes the material transmissive at all its points, even where the texture is 0.
    pub transmission: f32,
    pub transmission_texture: Option<TextureRef>,
    /// KHR_materials_volume: thickness > 0 makes a closed solid; otherwise a thin wall.
    pub thickness: f32,
    pub attenuation_color: Rgb,
    pub attenuation_distance: f32,
    /// emissiveFactor × KHR_materials_emissive_strength, in W·sr⁻¹·m⁻² (linear RGB).
    pub emission: Rgb,
    /// The same over time, when KHR_animation_pointer channels animate either factor.
    pub emission_keys: Option<Box<KeyedColor>>,
    /// baseColorFactor (RGB), metallicFactor and roughnessFactor over time, when
    /// KHR_animation_pointer channels animate them (`at_time`).
    pub factor_keys: Option<Box<FactorKeys>>,
    pub emissive_texture: Option<TextureRef>,
    pub double_sided: bool,
    /// glTF alphaMode: what the coverage (baseColorFactor's alpha times the base colour
    /// texture's) means.
    pub alpha_mode: AlphaMode,
    /// baseColorFactor's alpha.
    pub alpha: f32,
    /// The same over time, when a KHR_animation_pointer channel animates it (a fade); kept
    /// apart from `factor_keys`, since it changes where rays cross, not the BSDF.
    pub alpha_keys: Option<Box<Track<f32>>>,
    /// KHR_materials_clearcoat: clearcoatFactor, its texture (R), clearcoatRoughnessFactor and
    /// its texture (G). A factor of 0 is no coat.
    pub clearcoat: f32,
    pub clearcoat_texture: Option<TextureRef>,
    pub clearcoat_roughness: f32,
    pub clearcoat_roughness_texture: Option<TextureRef>,
    /// KHR_materials_sheen: sheenColorFactor, its texture (RGB, sRGB), sheenRoughnessFactor and
    /// its texture (A). A black colour is no sheen.
    pub sheen_color: Rgb,
    pub sheen_color_texture: Option<TextureRef>,
    pub sheen_roughness: f32,
    pub sheen_roughness_texture: Option<TextureRef>,
    /// KHR_materials_anisotropy: anisotropyStrength, anisotropyRotation (radians,
    /// counter-clockwise from the tangent) and the texture (RG direction, B strength). A
    /// strength of 0 is no anisotropy.
    pub anisotropy_strength: f32,
    pub anisotropy_rotation: f32,
    pub anisotropy_texture: Option<TextureRef>,
    /// KHR_materials_diffuse_transmission: diffuseTransmissionFactor and its texture (A),
    /// diffuseTransmissionColorFactor and its texture (RGB, sRGB). A factor of 0 is none.
    pub diffuse_transmission: f32,
    pub diffuse_transmission_texture: Option<TextureRef>,
    pub diffuse_transmission_color: Rgb,
    pub diffuse_transmission_color_texture: Option<TextureRef>,
    /// KHR_materials_iridescence: iridescenceFactor and its texture (R), iridescenceIor, and
    /// the film's thickness range in nanometres with its texture (G; the maximum without one).
    /// A factor of 0 is no film.
    pub iridescence: f32,
    pub iridescence_texture: Option<TextureRef>,
    pub iridescence_ior: f32,
    pub iridescence_thickness: (f32, f32),
    pub iridescence_thickness_texture: Option<TextureRef>,
}

/// glTF alphaMode.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum AlphaMode {
    /// Coverage is ignored.
    #[default]
    Opaque,
    /// MASK: the surface is not there where its coverage is below the cutoff.
    Mask { cutoff: f32 },
    /// BLEND: the surface covers the fraction of each point that its coverage gives, and lets
    /// the rest of the light through unchanged (a ray crosses it with probability 1 − coverage).
    Blend,
}

/// Where and how much a surface lets rays through it (alphaMode MASK or BLEND).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AlphaMask {
    pub texture: Option<TextureRef>,
    pub alpha: f32,
    pub mode: AlphaMode,
}

impl AlphaMask {
    /// baseColorFactor's alpha times the base colour texture's at `uv`.
    #[inline]
    pub fn coverage(&self, textures: &[Texture], uv: impl Into<TexCoords>) -> f32 {
        let uv = uv.into();
        self.alpha * lookup(textures, &self.texture, uv).map_or(1.0, |t| t.w)
    }

    /// Whether a ray crosses the surface at `uv`; `u` is uniform in [0, 1) and decides for
    /// BLEND, which a ray crosses with probability 1 − coverage.
    #[inline]
    pub fn lets_through(&self, textures: &[Texture], uv: impl Into<TexCoords>, u: f32) -> bool {
        let coverage = self.coverage(textures, uv);
        match self.mode {
            AlphaMode::Opaque => false,
            AlphaMode::Mask { cutoff } => coverage < cutoff,
            AlphaMode::Blend => u >= coverage,
        }
    }

    /// The fraction of the point at `uv` that is there: what a light emits from it, seen by
    /// light sampling (which does not cross the surface; a ray that hits it found it there).
    #[inline]
    pub fn covered(&self, textures: &[Texture], uv: impl Into<TexCoords>) -> f32 {
        let coverage = self.coverage(textures, uv);
        match self.mode {
            AlphaMode::Opaque => 1.0,
            AlphaMode::Mask { cutoff } => !(coverage < cutoff) as u32 as f32,
            AlphaMode::Blend => coverage.clamp(0.0, 1.0),
        }
    }

    /// Whether no point of the surface is there, by the factor alone.
    pub fn covers_nothing(&self) -> bool {
        self.texture.is_none() && self.covered(&[], Vec2::ZERO) == 0.0
    }

    /// Whether the answer of `lets_through` depends on `u`.
    pub fn is_stochastic(&self) -> bool {
        self.mode == AlphaMode::Blend
    }

    /// The mask with its alpha at `time` when `keys` animate it (clamped into [0, 1]).
    #[inline]
    pub fn at(self, keys: Option<&Track<f32>>, time: f64) -> AlphaMask {
        AlphaMask { alpha: keyed_alpha(self.alpha, keys, time), ..self }
    }
}

/// An alpha at `time`: `alpha` unless `keys` animate it (clamped into [0, 1]).
#[inline]
fn keyed_alpha(alpha: f32, keys: Option<&Track<f32>>, time: f64) -> f32 {
    keys.map_or(alpha, |k| k.sample(time as f32).clamp(0.0, 1.0))
}

impl Default for MaterialDesc {
    /// The glTF default material: metallic 1, roughness 1, base colour 1.
    fn default() -> Self {
        MaterialDesc {
            name: "default".into(),
            base_color: Rgb::ONE,
            base_color_texture: None,
            metallic: 1.0,
            roughness: 1.0,
            metallic_roughness_texture: None,
            normal_texture: None,
            normal_scale: 1.0,
            specular: 1.0,
            specular_texture: None,
            specular_color: Rgb::ONE,
            specular_color_texture: None,
            ior: 1.5,
            transmission: 0.0,
            transmission_texture: None,
            thickness: 0.0,
            attenuation_color: Rgb::ONE,
            attenuation_distance: f32::INFINITY,
            emission: Rgb::ZERO,
            emission_keys: None,
            factor_keys: None,
            emissive_texture: None,
            double_sided: false,
            alpha_mode: AlphaMode::Opaque,
            alpha: 1.0,
            alpha_keys: None,
            clearcoat: 0.0,
            clearcoat_texture: None,
            clearcoat_roughness: 0.0,
            clearcoat_roughness_texture: None,
            sheen_color: Rgb::ZERO,
            sheen_color_texture: None,
            sheen_roughness: 0.0,
            sheen_roughness_texture: None,
            anisotropy_strength: 0.0,
            anisotropy_rotation: 0.0,
            anisotropy_texture: None,
            diffuse_transmission: 0.0,
            diffuse_transmission_texture: None,
            diffuse_transmission_color: Rgb::ONE,
            diffuse_transmission_color_texture: None,
            iridescence: 0.0,
            iridescence_texture: None,
            iridescence_ior: 1.3,
            iridescence_thickness: (100.0, 400.0),
            iridescence_thickness_texture: None,
        }
    }
}

/// The metallic-roughness factors that KHR_animation_pointer animates; None where static.
#[derive(Clone, Debug, Default)]
pub struct FactorKeys {
    pub base_color: Option<Track<Vec3>>,
    pub metallic: Option<Track<f32>>,
    pub roughness: Option<Track<f32>>,
}

/// The least roughness an animated roughness takes. Whether a lobe is delta is the material's,
/// fixed for all times (path-space mutations rely on it), so an animated roughness keeps GGX
/// lobes however low its keys go.
pub const MIN_ANIMATED_ROUGHNESS: f32 = 1e-3;

impl MaterialDesc {
    /// The material at `time`, for shading: its animated factors (clamped into [0, 1],
    /// roughness into [`MIN_ANIMATED_ROUGHNESS`], 1]) in place of the static ones. The copy
    /// holds no keys and no name: shading reads neither, and copying them (a baked animation
    /// has a key per frame) allocated at every hit; the rest of it is plain values.
    pub fn at_time(&self, time: f64) -> Cow<'_, MaterialDesc> {
        if self.factor_keys.is_none() {
            return Cow::Borrowed(self);
        }
        Cow::Owned(self.snapshot(time, String::new()))
    }

    /// The material as it is at `time`, every key evaluated (emission and alpha too), with its
    /// name: what a scene frozen over a shutter holds for a material at rest.
    pub fn frozen_at(&self, time: f64) -> MaterialDesc {
        self.snapshot(time, self.name.clone())
    }

    fn snapshot(&self, time: f64, name: String) -> MaterialDesc {
        let t = time as f32;
        let mut d = MaterialDesc {
            name,
            emission: self.emission_keys.as_ref().map_or(self.emission, |k| k.at(time)),
            emission_keys: None,
            factor_keys: None,
            alpha: keyed_alpha(self.alpha, self.alpha_keys.as_deref(), time),
            alpha_keys: None,
            ..*self
        };
        let Some(keys) = &self.factor_keys else { return d };
        if let Some(k) = &keys.base_color {
            d.base_color = k.sample(t).clamp(Vec3::ZERO, Vec3::ONE);
        }
        if let Some(k) = &keys.metallic {
            d.metallic = k.sample(t).clamp(0.0, 1.0);
        }
        if let Some(k) = &keys.roughness {
            d.roughness = k.sample(t).clamp(MIN_ANIMATED_ROUGHNESS, 1.0);
        }
        d
    }

    /// Whether anything about it changes over time.
    pub fn is_animated(&self) -> bool {
        self.factor_keys.is_some() || self.emission_keys.is_some() || self.alpha_keys.is_some()
    }

    /// Whether it is the same at every time in [a, b] (seconds).
    pub fn constant_over(&self, a: f64, b: f64) -> bool {
        let (ka, kb) = (a as f32, b as f32);
        self.emission_keys.as_ref().is_none_or(|k| k.constant_over(a, b))
            && self.alpha_keys.as_ref().is_none_or(|k| k.constant_over(ka, kb))
            && self.factor_keys.as_ref().is_none_or(|k| {
                k.base_color.as_ref().is_none_or(|t| t.constant_over(ka, kb))
                    && k.metallic.as_ref().is_none_or(|t| t.constant_over(ka, kb))
                    && k.roughness.as_ref().is_none_or(|t| t.constant_over(ka, kb))
            })
    }

    /// Asked at every hit: per-component tests, not `max_element`'s NaN-aware maximum.
    pub fn is_emissive(&self) -> bool {
        self.emission.cmpgt(Rgb::ZERO).any() || self.emission_keys.as_ref().is_some_and(|k| k.peak().cmpgt(Rgb::ZERO).any())
    }
    /// Whether some ray may cross the surface: a MASK or BLEND material with a texture, or
    /// one whose factor alone lets rays through (a MASK factor below the cutoff cuts out all
    /// of it).
    pub fn has_cutouts(&self) -> bool {
        self.alpha_mask().is_some()
    }

    /// The alphaMode test of this material (with its static alpha), where it may let any ray
    /// through at some time.
    pub fn alpha_mask(&self) -> Option<AlphaMask> {
        let lets_through = |alpha: f32| match self.alpha_mode {
            AlphaMode::Opaque => false,
            AlphaMode::Mask { cutoff } => alpha < cutoff,
            AlphaMode::Blend => alpha < 1.0,
        };
        // A spline may dip below its keys: an animated alpha counts as letting rays through
        // wherever any of its values (tangents included) would.
        let keyed = self.alpha_keys.as_ref().is_some_and(|k| k.interpolation == Interpolation::CubicSpline || k.values.iter().any(|&a| lets_through(a)));
        let through_by_factor = lets_through(self.alpha) || keyed;
        (self.alpha_mode != AlphaMode::Opaque && (self.base_color_texture.is_some() || through_by_factor))
            .then_some(AlphaMask { texture: self.base_color_texture, alpha: self.alpha, mode: self.alpha_mode })
    }

    /// The alphaMode test with the alpha at `time`; None for OPAQUE. For surfaces that
    /// `has_cutouts` (the only ones asked at a hit): it does not go through the alpha keys again
    /// to ask whether rays may ever cross, which `alpha_mask` does.
    #[inline]
    pub fn alpha_mask_at(&self, time: f64) -> Option<AlphaMask> {
        (self.alpha_mode != AlphaMode::Opaque)
            .then_some(AlphaMask { texture: self.base_color_texture, alpha: self.alpha, mode: self.alpha_mode }.at(self.alpha_keys.as_deref(), time))
    }

    /// Transmissive materials are two-sided by nature; opaque ones only when doubleSided.
    pub fn is_two_sided(&self) -> bool {
        self.double_sided || self.is_transmissive()
    }
    /// Whether light goes through the surface: KHR_materials_transmission, or a diffuse
    /// transmission that is rendered.
    pub fn is_transmissive(&self) -> bool {
        self.transmission > 0.0 || self.is_translucent()
    }
    /// Whether the model is [`translucent::Translucent`]: a diffuse transmission on a material
    /// with no transmission, clear coat, sheen or anisotropy (the importer warns that those
    /// combinations drop the diffuse transmission).
    pub fn is_translucent(&self) -> bool {
        self.diffuse_transmission > 0.0 && !(self.transmission > 0.0) && !self.is_layered()
    }
    /// Whether a clear coat, a sheen or an anisotropy layers the opaque model.
    pub fn is_layered(&self) -> bool {
        self.clearcoat > 0.0 || self.has_sheen() || self.has_anisotropy()
    }
    /// Whether the model is [`iridescence::Iridescent`]: a thin film on an opaque material with
    /// no other extension layer (the importer warns where it drops one).
    pub fn is_iridescent(&self) -> bool {
        self.iridescence > 0.0 && !self.is_transmissive() && !self.is_layered()
    }
    /// A closed solid with an interior medium (KHR_materials_volume with thickness > 0).
    pub fn has_volume(&self) -> bool {
        self.transmission > 0.0 && self.thickness > 0.0
    }
    /// The textures the BSDF reads (by slot name), which may use TEXCOORD_0 or TEXCOORD_1;
    /// normal and emissive textures read TEXCOORD_0.
    pub fn shading_textures(&self) -> [(&'static str, Option<TextureRef>); 14] {
        [
            ("baseColorTexture", self.base_color_texture),
            ("metallicRoughnessTexture", self.metallic_roughness_texture),
            ("specularTexture", self.specular_texture),
            ("specularColorTexture", self.specular_color_texture),
            ("transmissionTexture", self.transmission_texture),
            ("clearcoatTexture", self.clearcoat_texture),
            ("clearcoatRoughnessTexture", self.clearcoat_roughness_texture),
            ("sheenColorTexture", self.sheen_color_texture),
            ("sheenRoughnessTexture", self.sheen_roughness_texture),
            ("anisotropyTexture", self.anisotropy_texture),
            ("diffuseTransmissionTexture", self.diffuse_transmission_texture),
            ("diffuseTransmissionColorTexture", self.diffuse_transmission_color_texture),
            ("iridescenceTexture", self.iridescence_texture),
            ("iridescenceThicknessTexture", self.iridescence_thickness_texture),
        ]
    }
    /// Whether some texture of the BSDF reads TEXCOORD_1.
    pub fn reads_tex_coord_1(&self) -> bool {
        self.shading_textures().iter().any(|(_, r)| r.is_some_and(|r| r.tex_coord == 1))
    }
    /// Whether a sheen layer covers the base (KHR_materials_sheen with a colour that is not black).
    pub fn has_sheen(&self) -> bool {
        self.sheen_color.cmpgt(Rgb::ZERO).any()
    }
    /// Whether the specular lobes are anisotropic (KHR_materials_anisotropy with a strength).
    pub fn has_anisotropy(&self) -> bool {
        self.anisotropy_strength > 0.0
    }
    /// Beer's-law extinction per world unit inside the volume.
    pub fn extinction(&self) -> Rgb {
        if !self.has_volume() || !self.attenuation_distance.is_finite() {
            return Rgb::ZERO;
        }
        let c = self.attenuation_color.max(Rgb::splat(1e-6));
        Rgb::new(-c.x.ln(), -c.y.ln(), -c.z.ln()) / self.attenuation_distance
    }
}

use crate::math::{Vec2, Vec3};
pub use clearcoat::Coated;
pub use dielectric::{Dielectric, ThinDielectric};
pub use lambert::Lambert;
pub use metallic_roughness::MetallicRoughness;
pub use mixture::{Interface, Mixture};
pub use anisotropic::Anisotropic;
pub use sheen::Sheened;
pub use iridescence::Iridescent;
pub use translucent::Translucent;

/// The BSDF of one surface point (static dispatch over the closed set of models).
///
/// Sidedness (all in the local shading frame, z = shading normal):
/// * `Lambert`, `MetallicRoughness`: one-sided; zero / `None` when `wo.z <= 0` or `wi.z <= 0`.
///   The integrator flips the frame for doubleSided materials.
/// * `ThinDielectric`, thin `Mixture`: symmetric under z → −z; they accept `wo.z < 0` (flipping
///   the frame first or not gives the same result).
/// * `Dielectric`, solid `Mixture`: `wo.z > 0` is outside the solid, `wo.z < 0` inside; the frame
///   must NOT be flipped (z must be the outward normal of the closed solid).
#[derive(Clone, Copy, Debug)]
pub enum SurfaceBsdf {
    Lambert(Lambert),
    MetallicRoughness(MetallicRoughness),
    Dielectric(Dielectric),
    ThinDielectric(ThinDielectric),
    Mixture(Mixture),
    Coated(Coated),
    Sheened(Sheened),
    CoatedSheen(Coated<Sheened>),
    Anisotropic(Anisotropic),
    CoatedAnisotropic(Coated<Anisotropic>),
    Translucent(Translucent),
    Iridescent(Iridescent),
}

macro_rules! dispatch {
    ($self:ident, $b:ident => $e:expr) => {
        match $self {
            SurfaceBsdf::Lambert($b) => $e,
            SurfaceBsdf::MetallicRoughness($b) => $e,
            SurfaceBsdf::Dielectric($b) => $e,
            SurfaceBsdf::ThinDielectric($b) => $e,
            SurfaceBsdf::Mixture($b) => $e,
            SurfaceBsdf::Coated($b) => $e,
            SurfaceBsdf::Sheened($b) => $e,
            SurfaceBsdf::CoatedSheen($b) => $e,
            SurfaceBsdf::Anisotropic($b) => $e,
            SurfaceBsdf::CoatedAnisotropic($b) => $e,
            SurfaceBsdf::Translucent($b) => $e,
            SurfaceBsdf::Iridescent($b) => $e,
        }
    };
}

impl Bsdf for SurfaceBsdf {
    fn eval(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        dispatch!(self, b => b.eval(wo, wi, mode))
    }
    fn pdf(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> f32 {
        dispatch!(self, b => b.pdf(wo, wi, mode))
    }
    // Inlined, with every model's `sample`, into the path loop: a called model returned its
    // Option<BsdfSample> through memory, which the inlined ones then shared, written in 4-byte
    // stores and read back in 8-byte loads that could not be forwarded (renders ~4 % slower).
    #[inline(always)]
    fn sample(&self, wo: Vec3, u_lobe: f32, u: Vec2, mode: TransportMode) -> Option<BsdfSample> {
        dispatch!(self, b => b.sample(wo, u_lobe, u, mode))
    }
    fn has_smooth(&self) -> bool {
        dispatch!(self, b => b.has_smooth())
    }
    fn propagate_specular(&self, c: Component, wo: Vec3, mode: TransportMode) -> Option<(Vec3, Rgb)> {
        dispatch!(self, b => b.propagate_specular(c, wo, mode))
    }
}

impl SurfaceBsdf {
    /// Whether `wo.z < 0` is meaningful (the inside of a closed solid): such BSDFs must be
    /// evaluated in the unflipped frame.
    pub fn is_solid_boundary(&self) -> bool {
        match self {
            SurfaceBsdf::Dielectric(_) => true,
            SurfaceBsdf::Mixture(m) => matches!(m.interface, Interface::Solid(_)),
            _ => false,
        }
    }
}

#[inline]
fn clamp01(x: f32) -> f32 {
    if x.is_finite() {
        x.clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// The ior used for the opaque F0: any finite value ≥ 0 (KHR_materials_ior allows 0, giving F0 = 1).
#[inline]
fn opaque_ior(ior: f32) -> f32 {
    if ior.is_finite() && ior >= 0.0 {
        ior
    } else {
        1.5
    }
}

fn lookup(textures: &[Texture], r: &Option<TextureRef>, uv: TexCoords) -> Option<crate::math::Vec4> {
    r.as_ref()?.texel(textures, uv)
}

/// The material's parameters at one surface point, textures applied.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointParams {
    pub base_color: Rgb,
    pub metallic: f32,
    /// Effective roughness; exactly 0 only when the material's roughnessFactor is 0 (delta lobes
    /// are fixed by the material, not by a texel).
    pub roughness: f32,
    pub transmission: f32,
    /// KHR_materials_specular's specular weight and colour.
    pub specular: f32,
    pub specular_color: Rgb,
}

/// Evaluates baseColorTexture (RGB multiplies baseColorFactor), metallicRoughnessTexture (G
/// multiplies roughnessFactor, B metallicFactor), transmissionTexture (R), specularTexture (A)
/// and specularColorTexture (RGB). Missing or malformed textures are ignored.
pub fn point_params(desc: &MaterialDesc, textures: &[Texture], uv: impl Into<TexCoords>, tint: Rgb) -> PointParams {
    let uv = uv.into();
    let mut base = desc.base_color;
    if let Some(t) = lookup(textures, &desc.base_color_texture, uv) {
        base *= Vec3::new(t.x, t.y, t.z);
    }
    // A vertex colour multiplies the base colour as the texture does (glTF COLOR_0).
    let base = base * tint;
    let base = Vec3::new(base.x.max(0.0), base.y.max(0.0), base.z.max(0.0));
    let base = if base.is_finite() { base } else { Rgb::ONE };
    let mut metallic = clamp01(desc.metallic);
    let mut roughness = clamp01(desc.roughness);
    if let Some(t) = lookup(textures, &desc.metallic_roughness_texture, uv) {
        metallic = clamp01(metallic * t.z);
        roughness = clamp01(roughness * t.y);
    }
    if clamp01(desc.roughness) > 0.0 {
        // A rough material stays rough where the texture is 0 (α clamps to MIN_ALPHA).
        roughness = roughness.max(f32::MIN_POSITIVE);
    } else {
        roughness = 0.0;
    }
    let mut transmission = clamp01(desc.transmission);
    if let Some(t) = lookup(textures, &desc.transmission_texture, uv) {
        transmission *= clamp01(t.x);
    }
    let mut specular = clamp01(desc.specular);
    if let Some(t) = lookup(textures, &desc.specular_texture, uv) {
        specular *= clamp01(t.w);
    }
    let mut specular_color = if desc.specular_color.is_finite() { desc.specular_color.max(Rgb::ZERO) } else { Rgb::ONE };
    if let Some(t) = lookup(textures, &desc.specular_color_texture, uv) {
        specular_color *= Vec3::new(t.x, t.y, t.z).max(Rgb::ZERO);
    }
    PointParams { base_color: base, metallic, roughness, transmission, specular, specular_color }
}

/// Evaluates a material's textures at a surface point and returns its BSDF there.
///
/// * transmission > 0, thickness > 0: the boundary of a closed solid, [`Dielectric`] (smooth, or
///   rough GGX after Walter 2007) with exact Fresnel at `ior`, transmission tinted by baseColor;
///   mixed with the opaque model ([`Mixture`]) when metallic > 0 or transmission < 1.
/// * transmission > 0, no thickness: a thin wall, [`ThinDielectric`], mixed likewise.
/// * otherwise the glTF metallic-roughness BRDF ([`MetallicRoughness`]), or exactly [`Lambert`]
///   when specularFactor is 0 and metallic is 0; with KHR_materials_diffuse_transmission (and
///   no layer), its diffuse base shared with a Lambertian transmission ([`Translucent`]); with
///   KHR_materials_iridescence (and no layer), its Fresnel term a thin film's
///   ([`Iridescent`]); under a sheen (KHR_materials_sheen, opaque
///   materials only), that BRDF layered with it ([`Sheened`]); with KHR_materials_anisotropy
///   (opaque materials without a sheen), its specular lobes anisotropic ([`Anisotropic`]);
///   under a clear coat (KHR_materials_clearcoat, opaque materials only), any of these layered
///   with it ([`Coated`]).
pub fn bsdf_at(desc: &MaterialDesc, textures: &[Texture], uv: impl Into<TexCoords>) -> SurfaceBsdf {
    bsdf_tinted(desc, textures, uv, Rgb::ONE)
}

/// [`bsdf_at`] with the base colour multiplied by `tint` (the mesh's vertex colour there).
pub fn bsdf_tinted(desc: &MaterialDesc, textures: &[Texture], uv: impl Into<TexCoords>, tint: Rgb) -> SurfaceBsdf {
    let uv = uv.into();
    let p = point_params(desc, textures, uv, tint);
    let opaque = MetallicRoughness::new(p.base_color, p.metallic, p.roughness, p.specular, p.specular_color, opaque_ior(desc.ior));
    if clamp01(desc.transmission) > 0.0 {
        let eta = dielectric::sanitize_ior(desc.ior);
        let interface = if desc.thickness > 0.0 {
            Interface::Solid(if opaque.is_delta() { Dielectric::smooth(eta, p.base_color) } else { Dielectric::rough(eta, opaque.alpha, p.base_color) })
        } else {
            Interface::Thin(if opaque.is_delta() { ThinDielectric::smooth(eta, p.base_color) } else { ThinDielectric::rough(eta, opaque.alpha, p.base_color) })
        };
        if p.metallic == 0.0 && p.transmission >= 1.0 {
            return match interface {
                Interface::Solid(d) => SurfaceBsdf::Dielectric(d),
                Interface::Thin(d) => SurfaceBsdf::ThinDielectric(d),
            };
        }
        return SurfaceBsdf::Mixture(Mixture::new(opaque, interface, p.transmission));
    }
    if desc.is_layered() {
        return layered(desc, textures, uv, opaque, p.roughness);
    }
    if desc.is_translucent() {
        return translucent(desc, textures, uv, opaque);
    }
    if desc.is_iridescent() {
        return iridescent(desc, textures, uv, opaque);
    }
    if p.metallic == 0.0 && clamp01(desc.specular) == 0.0 {
        return SurfaceBsdf::Lambert(Lambert { albedo: p.base_color });
    }
    SurfaceBsdf::MetallicRoughness(opaque)
}

/// The opaque model under its layers: a sheen or an anisotropy (not both: the sheen wins), and
/// over them a clear coat. Layered even where a texture takes a layer's weight to 0: the delta
/// lobes of a material are the same at all its points. Out of line, so that the common
/// unlayered materials do not pay for the layered ones' code at every hit.
#[inline(never)]
fn layered(desc: &MaterialDesc, textures: &[Texture], uv: TexCoords, opaque: MetallicRoughness, roughness: f32) -> SurfaceBsdf {
    let sheened = desc.has_sheen().then(|| {
        let (color, roughness) = sheen_params(desc, textures, uv);
        Sheened::new(opaque, color, roughness)
    });
    let anisotropic = (desc.has_anisotropy() && sheened.is_none()).then(|| {
        let (strength, direction) = anisotropy_params(desc, textures, uv);
        Anisotropic::new(opaque, roughness, strength, direction)
    });
    if desc.clearcoat > 0.0 {
        let (weight, roughness) = coat_params(desc, textures, uv);
        return match (sheened, anisotropic) {
            (Some(sheened), _) => SurfaceBsdf::CoatedSheen(Coated::new(sheened, weight, roughness)),
            (_, Some(anisotropic)) => SurfaceBsdf::CoatedAnisotropic(Coated::new(anisotropic, weight, roughness)),
            _ => SurfaceBsdf::Coated(Coated::new(opaque, weight, roughness)),
        };
    }
    match (sheened, anisotropic) {
        (Some(sheened), _) => SurfaceBsdf::Sheened(sheened),
        (_, Some(anisotropic)) => SurfaceBsdf::Anisotropic(anisotropic),
        _ => SurfaceBsdf::MetallicRoughness(opaque),
    }
}

/// The glTF model with its diffuse base shared with a diffuse transmission
/// (diffuseTransmissionFactor × its texture's A, of colour diffuseTransmissionColorFactor × its
/// texture's RGB). Out of line, as `layered` is.
#[inline(never)]
fn translucent(desc: &MaterialDesc, textures: &[Texture], uv: TexCoords, opaque: MetallicRoughness) -> SurfaceBsdf {
    let mut weight = clamp01(desc.diffuse_transmission);
    if let Some(t) = lookup(textures, &desc.diffuse_transmission_texture, uv) {
        weight *= clamp01(t.w);
    }
    let mut color = desc.diffuse_transmission_color;
    if let Some(t) = lookup(textures, &desc.diffuse_transmission_color_texture, uv) {
        color *= Vec3::new(t.x, t.y, t.z);
    }
    SurfaceBsdf::Translucent(Translucent::new(opaque, weight, color))
}

/// The glTF model under a thin film: strength iridescenceFactor × its texture's R, thickness
/// mix(minimum, maximum, the thickness texture's G), or the maximum without a texture. Out of
/// line, as `layered` is.
#[inline(never)]
fn iridescent(desc: &MaterialDesc, textures: &[Texture], uv: TexCoords, opaque: MetallicRoughness) -> SurfaceBsdf {
    let mut strength = clamp01(desc.iridescence);
    if let Some(t) = lookup(textures, &desc.iridescence_texture, uv) {
        strength *= clamp01(t.x);
    }
    let (thinnest, thickest) = desc.iridescence_thickness;
    let thickness = match lookup(textures, &desc.iridescence_thickness_texture, uv) {
        Some(t) => thinnest + (thickest - thinnest) * clamp01(t.y),
        None => thickest,
    };
    SurfaceBsdf::Iridescent(Iridescent::new(opaque, strength, desc.iridescence_ior, thickness))
}

/// The clear coat's weight (clearcoatFactor × its texture's R) and roughness
/// (clearcoatRoughnessFactor × its texture's G; exactly 0, a delta coat, only when the factor
/// is 0, as for the base).
fn coat_params(desc: &MaterialDesc, textures: &[Texture], uv: TexCoords) -> (f32, f32) {
    let mut weight = clamp01(desc.clearcoat);
    if let Some(t) = lookup(textures, &desc.clearcoat_texture, uv) {
        weight *= clamp01(t.x);
    }
    let factor = clamp01(desc.clearcoat_roughness);
    let mut roughness = factor;
    if let Some(t) = lookup(textures, &desc.clearcoat_roughness_texture, uv) {
        roughness *= clamp01(t.y);
    }
    if factor > 0.0 {
        roughness = roughness.max(f32::MIN_POSITIVE);
    }
    (weight, roughness)
}

/// The sheen's colour (sheenColorFactor × its texture's RGB) and roughness
/// (sheenRoughnessFactor × its texture's A).
fn sheen_params(desc: &MaterialDesc, textures: &[Texture], uv: TexCoords) -> (Rgb, f32) {
    let mut color = desc.sheen_color;
    if let Some(t) = lookup(textures, &desc.sheen_color_texture, uv) {
        color *= Vec3::new(t.x, t.y, t.z);
    }
    let mut roughness = clamp01(desc.sheen_roughness);
    if let Some(t) = lookup(textures, &desc.sheen_roughness_texture, uv) {
        roughness *= clamp01(t.w);
    }
    (color, roughness)
}

/// The anisotropy's strength (anisotropyStrength × the texture's B) and direction in the
/// (tangent, bitangent) frame: (cos, sin) of anisotropyRotation, or the texture's RG (mapped to
/// [−1, 1]) turned by it.
fn anisotropy_params(desc: &MaterialDesc, textures: &[Texture], uv: TexCoords) -> (f32, Vec2) {
    let mut strength = clamp01(desc.anisotropy_strength);
    let turn = if desc.anisotropy_rotation.is_finite() { Vec2::from_angle(desc.anisotropy_rotation) } else { Vec2::X };
    let mut direction = turn;
    if let Some(t) = lookup(textures, &desc.anisotropy_texture, uv) {
        strength *= clamp01(t.z);
        let texel = Vec2::new(2.0 * t.x - 1.0, 2.0 * t.y - 1.0).try_normalize().unwrap_or(Vec2::X);
        direction = turn.rotate(texel);
    }
    (strength, direction)
}

/// The BSDF of a material whose parameters no texture modulates: the same at every point, so
/// a scene computes it once instead of at every hit.
pub fn uniform_bsdf(desc: &MaterialDesc) -> Option<SurfaceBsdf> {
    // A layer that is off reads no texture, but the importer does not decode those anyway.
    if desc.factor_keys.is_some() || desc.shading_textures().iter().any(|(_, t)| t.is_some()) {
        return None;
    }
    Some(bsdf_at(desc, &[], Vec2::ZERO))
}

/// A number for messages: up to 4 decimals, trailing zeros trimmed.
fn num(x: f32) -> String {
    let s = format!("{x:.4}");
    let s = if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// " (textured: a, b)" for the named slots that have a texture; empty when none has.
fn textured_note(slots: &[(&str, Option<TextureRef>)]) -> String {
    let names: Vec<&str> = slots.iter().filter(|(_, t)| t.is_some()).map(|(name, _)| *name).collect();
    if names.is_empty() {
        String::new()
    } else {
        format!(" (textured: {})", names.join(", "))
    }
}

/// How [`bsdf_at`] maps this material (one line, for logs), and the features that are
/// unsupported or approximated (each a phrase naming the feature; the caller adds the material
/// name). Describes the material's factors; textures are mentioned but not evaluated.
pub fn mapping_description(desc: &MaterialDesc) -> (String, Vec<String>) {
    // An animated material is described as it is at t = 0.
    let mut keyed_note = if desc.factor_keys.is_some() { ", base colour, metallic or roughness animated (shown at t = 0)" } else { "" }.to_string();
    if desc.alpha_keys.is_some() && desc.alpha_mode != AlphaMode::Opaque {
        keyed_note += ", alpha animated";
    }
    let at_start = desc.at_time(0.0);
    let desc = &*at_start;
    let mut issues = Vec::new();
    let check01 = |name: &str, v: f32, issues: &mut Vec<String>| {
        if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
            issues.push(format!("{name} {v} outside [0, 1]: clamped to {}", num(clamp01(v))));
        }
    };
    check01("metallicFactor", desc.metallic, &mut issues);
    check01("roughnessFactor", desc.roughness, &mut issues);
    check01("transmissionFactor", desc.transmission, &mut issues);
    check01("specularFactor", desc.specular, &mut issues);
    for (name, r) in desc.shading_textures() {
        if let Some(r) = r.filter(|r| r.tex_coord > 1) {
            issues.push(format!("{name} uses TEXCOORD_{}: only TEXCOORD_0 and TEXCOORD_1 are read, TEXCOORD_0 used instead", r.tex_coord));
        }
    }
    for (name, r) in [("normalTexture", &desc.normal_texture), ("emissiveTexture", &desc.emissive_texture)] {
        if let Some(r) = r.filter(|r| r.tex_coord != 0) {
            issues.push(format!("{name} uses TEXCOORD_{}: only TEXCOORD_0 is read for it, used instead", r.tex_coord));
        }
    }
    let m = clamp01(desc.metallic);
    let r = clamp01(desc.roughness);
    let t = clamp01(desc.transmission);
    let s = clamp01(desc.specular);
    let alpha = if r > 0.0 { microfacet::alpha_from_roughness(r) } else { 0.0 };
    let tex_note = textured_note(&[
        ("baseColor", desc.base_color_texture),
        ("metallicRoughness", desc.metallic_roughness_texture),
        ("normal", desc.normal_texture),
        ("specular", desc.specular_texture),
        ("specularColor", desc.specular_color_texture),
        ("transmission", desc.transmission_texture),
    ]);
    let opaque_desc = || {
        let mut d = if r == 0.0 {
            format!("glTF metallic-roughness: smooth (delta mirror lobe) metallic {}", num(m))
        } else {
            format!("glTF metallic-roughness: GGX α={} metallic {}", num(alpha), num(m))
        };
        if s != 1.0 {
            d += &format!(" specular {}", num(s));
        }
        d
    };
    let text = if t > 0.0 {
        let eta = dielectric::sanitize_ior(desc.ior);
        if eta != desc.ior {
            issues.push(format!("ior {} unusable for refraction: {} used", desc.ior, num(eta)));
        }
        if s != 1.0 || desc.specular_color != Rgb::ONE {
            issues.push(format!("KHR_materials_specular ignored on the transmissive part: exact dielectric Fresnel at ior {} used there", num(eta)));
        }
        let solid = desc.thickness > 0.0;
        let iface = match (solid, r == 0.0) {
            (true, true) => format!("smooth solid dielectric ior {}", num(eta)),
            (true, false) => format!("rough solid dielectric ior {} GGX α={} (Walter 2007)", num(eta), num(alpha)),
            (false, true) => format!("thin dielectric wall ior {}", num(eta)),
            (false, false) => format!("rough thin dielectric wall ior {} GGX α={} (mirrored lobe)", num(eta), num(alpha)),
        };
        if m == 0.0 && t >= 1.0 {
            iface
        } else {
            if solid {
                issues.push(format!(
                    "partial transmission {} / metallic {} on a closed solid: the opaque lobes act on the outside only; from inside only the transmissive fraction scatters, the rest is absorbed",
                    num(t),
                    num(m)
                ));
            }
            format!("{} mixed with {} × {}", opaque_desc(), num((1.0 - m) * t), iface)
        }
    } else if desc.has_anisotropy() && !desc.has_sheen() {
        let strength = clamp01(desc.anisotropy_strength);
        let across = (r * r).max(microfacet::MIN_ALPHA);
        let along = r * r * (1.0 - strength * strength) + strength * strength;
        let degrees = if desc.anisotropy_rotation.is_finite() { desc.anisotropy_rotation.to_degrees() } else { 0.0 };
        let tex = textured_note(&[("anisotropy", desc.anisotropy_texture)]);
        format!(
            "glTF metallic-roughness: anisotropic GGX α={} along {}° from the tangent, α={} across{tex}, metallic {}",
            num(along),
            num(degrees),
            num(across),
            num(m)
        )
    } else if m == 0.0 && s == 0.0 {
        "Lambert (specularFactor 0)".to_string()
    } else if m == 1.0 && r == 0.0 && desc.base_color == Rgb::ONE && desc.base_color_texture.is_none() && desc.metallic_roughness_texture.is_none() {
        "perfect mirror".to_string()
    } else {
        opaque_desc()
    };
    let coat_note = if desc.clearcoat > 0.0 {
        let cr = clamp01(desc.clearcoat_roughness);
        let lobe = if cr == 0.0 { "smooth".to_string() } else { format!("GGX α={}", num(microfacet::alpha_from_roughness(cr))) };
        let tex = textured_note(&[("clearcoat", desc.clearcoat_texture), ("clearcoatRoughness", desc.clearcoat_roughness_texture)]);
        format!(", under a clear coat {} {lobe} ior 1.5{tex}", num(clamp01(desc.clearcoat)))
    } else {
        String::new()
    };
    let sheen_note = if desc.has_sheen() {
        let c = desc.sheen_color;
        let r = clamp01(desc.sheen_roughness);
        let used = sheen::CharlieSheen::new(r).roughness;
        let r_text = if used != r { format!("{} (taken as {})", num(r), num(used)) } else { num(r) };
        let tex = textured_note(&[("sheenColor", desc.sheen_color_texture), ("sheenRoughness", desc.sheen_roughness_texture)]);
        format!(", under a Charlie sheen colour ({}, {}, {}) roughness {r_text}{tex}", num(c.x), num(c.y), num(c.z))
    } else {
        String::new()
    };
    let translucent_note = if desc.is_translucent() {
        let c = desc.diffuse_transmission_color;
        let tex = textured_note(&[("diffuseTransmission", desc.diffuse_transmission_texture), ("diffuseTransmissionColor", desc.diffuse_transmission_color_texture)]);
        format!(
            ", its diffuse base transmitting {} as Lambertian colour ({}, {}, {}) to the other side (thin, both sides alike){tex}",
            num(clamp01(desc.diffuse_transmission)),
            num(c.x),
            num(c.y),
            num(c.z)
        )
    } else {
        String::new()
    };
    let film_note = if desc.is_iridescent() {
        let (thinnest, thickest) = desc.iridescence_thickness;
        let thickness = match desc.iridescence_thickness_texture {
            Some(_) => format!("{}–{} nm", num(thinnest), num(thickest)),
            None => format!("{} nm", num(thickest)),
        };
        let tex = textured_note(&[("iridescence", desc.iridescence_texture), ("iridescenceThickness", desc.iridescence_thickness_texture)]);
        format!(", under an iridescent thin film {} ior {} thickness {thickness}{tex}", num(clamp01(desc.iridescence)), num(desc.iridescence_ior))
    } else {
        String::new()
    };
    let mask_note = match desc.alpha_mode {
        AlphaMode::Mask { cutoff } => format!(", cut out where alpha < {} (alphaMode MASK)", num(cutoff)),
        AlphaMode::Blend if desc.has_cutouts() => ", covering the fraction alpha of each point (alphaMode BLEND)".to_string(),
        _ => String::new(),
    };
    (text + &tex_note + &translucent_note + &film_note + &sheen_note + &coat_note + &mask_note + &keyed_note, issues)
}
