//! Materials: the glTF metallic-roughness model and its extensions, turned into BSDFs at a point.
//!
//! [`MaterialDesc`] holds the parameters as the file gives them; [`Material::bsdf_at`] evaluates
//! textures at a surface point and returns a concrete [`bsdf::SurfaceBsdf`] in the shading frame.

pub mod bsdf;
pub mod texture;

pub use bsdf::{Bsdf, BsdfSample, Component, TransportMode};
pub use texture::{Texture, TextureRef};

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
    /// KHR_materials_specular.
    pub specular: f32,
    pub specular_color: Rgb,
    /// KHR_materials_ior (default 1.5).
    pub ior: f32,
    /// KHR_materials_transmission.
    pub transmission: f32,
    /// KHR_materials_volume: thickness > 0 makes a closed solid; otherwise a thin wall.
    pub thickness: f32,
    pub attenuation_color: Rgb,
    pub attenuation_distance: f32,
    /// emissiveFactor × KHR_materials_emissive_strength, in W·sr⁻¹·m⁻² (linear RGB).
    pub emission: Rgb,
    pub emissive_texture: Option<TextureRef>,
    pub double_sided: bool,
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
            specular_color: Rgb::ONE,
            ior: 1.5,
            transmission: 0.0,
            thickness: 0.0,
            attenuation_color: Rgb::ONE,
            attenuation_distance: f32::INFINITY,
            emission: Rgb::ZERO,
            emissive_texture: None,
            double_sided: false,
        }
    }
}

impl MaterialDesc {
    pub fn is_emissive(&self) -> bool {
        self.emission.max_element() > 0.0
    }
    /// Transmissive materials are two-sided by nature; opaque ones only when doubleSided.
    pub fn is_two_sided(&self) -> bool {
        self.double_sided || self.transmission > 0.0
    }
    /// A closed solid with an interior medium (KHR_materials_volume with thickness > 0).
    pub fn has_volume(&self) -> bool {
        self.transmission > 0.0 && self.thickness > 0.0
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

pub mod lambert;

use crate::math::{Vec2, Vec3};
pub use lambert::Lambert;

/// The BSDF of one surface point (static dispatch over the closed set of models).
#[derive(Clone, Copy, Debug)]
pub enum SurfaceBsdf {
    Lambert(Lambert),
}

macro_rules! dispatch {
    ($self:ident, $b:ident => $e:expr) => {
        match $self {
            SurfaceBsdf::Lambert($b) => $e,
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

/// Evaluates a material's textures at a surface point and returns its BSDF there.
pub fn bsdf_at(desc: &MaterialDesc, _textures: &[Texture], _uv: Vec2) -> SurfaceBsdf {
    SurfaceBsdf::Lambert(Lambert { albedo: desc.base_color })
}
