//! Scene description (what an importer produces) and the render-ready scene built from it.
//!
//! This module and its children are the only place that reads files (glTF, environment maps).

pub mod build;
pub mod environment_io;
pub mod gltf_import;
pub mod frozen;

use crate::animation::{Motion, Track};
use crate::geometry::accel::Instance;
use crate::geometry::{Accel, Hit, Ray, SurfacePoint, TriangleMesh};
use crate::light::environment::Environment;
use crate::light::punctual::LightKeys;
use crate::light::LightSampler;
use crate::material::{bsdf_tinted, normal_map, MaterialDesc, SurfaceBsdf, TexCoords, Texture};
use crate::camera::{Camera, Lens};
use crate::math::Rgb;
use crate::rng::{mix64, to_unit_f32};
use std::borrow::Cow;

/// A camera as the file describes it.
#[derive(Clone, Debug)]
pub struct CameraDesc {
    pub name: String,
    /// Perspective (vertical field of view) or orthographic (half height).
    pub lens: Lens,
    /// Width / height, if the file fixes it.
    pub aspect: Option<f32>,
    /// Camera-to-world over time; the camera looks down its local −Z with +Y up (glTF).
    pub motion: Motion,
    /// The lens's yfov (perspective) or ymag (orthographic) over time, when a
    /// KHR_animation_pointer channel animates it.
    pub lens_keys: Option<Track<f32>>,
}

#[derive(Clone, Debug)]
pub enum PunctualKind {
    Point,
    /// Cone angles in radians (KHR_lights_punctual).
    Spot { inner_cone: f32, outer_cone: f32 },
    /// Parallel light down the local −Z.
    Directional,
}

/// A KHR_lights_punctual light; spot and directional lights shine down their local −Z.
#[derive(Clone, Debug)]
pub struct PunctualLightDesc {
    pub name: String,
    pub kind: PunctualKind,
    /// colour × intensity: radiant intensity in W/sr per candela 1:1 (no 683 factor); for
    /// directional lights irradiance in W/m² per lux 1:1.
    pub intensity: Rgb,
    pub motion: Motion,
    /// Colour, intensity and cone over time, when KHR_animation_pointer channels animate them.
    pub keys: Option<Box<LightKeys>>,
}

/// An animation channel, kept for `info`.
#[derive(Clone, Debug)]
pub struct ChannelInfo {
    pub animation: String,
    /// What the channel animates: "node", or (KHR_animation_pointer) "camera", "light" or
    /// "material".
    pub target: String,
    /// The name of the node (camera, light, material) it animates.
    pub node: String,
    pub path: String,
    pub interpolation: String,
    pub keys: usize,
    pub start: f32,
    pub end: f32,
}

/// Everything an importer found, before acceleration structures and light tables are built.
#[derive(Clone, Debug, Default)]
pub struct SceneDesc {
    /// The file the scene came from (for messages).
    pub source: String,
    pub meshes: Vec<TriangleMesh>,
    pub instances: Vec<Instance>,
    pub materials: Vec<MaterialDesc>,
    pub textures: Vec<Texture>,
    pub punctual_lights: Vec<PunctualLightDesc>,
    pub cameras: Vec<CameraDesc>,
    pub environment: Option<Environment>,
    pub channels: Vec<ChannelInfo>,
    /// Seconds: the latest key time of any channel.
    pub duration: f32,
    /// Human-readable notes about how each material was mapped (parallel to `materials`).
    pub material_mappings: Vec<String>,
    /// One line each, already naming the file and element.
    pub warnings: Vec<String>,
}

/// The render-ready scene.
pub struct Scene {
    pub source: String,
    /// Shared with the scene frozen over a shutter when nothing in it rests then.
    pub accel: std::sync::Arc<Accel>,
    /// As built: `bsdf_at` serves untextured materials from BSDFs computed at build time.
    pub materials: Vec<MaterialDesc>,
    /// Shared with the scene frozen over a shutter.
    pub textures: std::sync::Arc<Vec<Texture>>,
    pub camera: Camera,
    pub camera_name: String,
    pub lights: LightSampler,
    pub punctual_lights: Vec<PunctualLightDesc>,
    pub environment: Option<Environment>,
    pub duration: f32,
    pub info: SceneInfo,
    pub warnings: Vec<String>,
    /// `material::uniform_bsdf` of each material (parallel to `materials`).
    uniform_bsdfs: Vec<Option<SurfaceBsdf>>,
    /// Whether any mesh has vertex colours (else no hit needs to look for them).
    vertex_colors: bool,
    /// Whether any normal-mapped material is on a mesh with tangents (else no hit bends its
    /// shading frame).
    normal_maps: bool,
    /// `MaterialDesc::reads_tex_coord_1` of each material.
    reads_tex_coord_1: Vec<bool>,
    /// For each instance, whether its material may be cut out somewhere (alphaMode MASK); empty
    /// when none is, so rays go straight to the acceleration structure.
    cutout_instances: Vec<bool>,
    /// Whether frames render the scene with what rests during their shutter frozen (the same
    /// image, sooner: `Scene::frozen`); on unless turned off to compare the two.
    pub freeze: bool,
    /// The scene frozen over the shutter last asked for.
    frozen: frozen::Memo,
}

/// The uniform number in [0, 1) that decides whether `ray` crosses a BLEND surface at `hit`: a
/// hash of the ray and the triangle, so the same ray always makes the same choice (a path stays
/// a function of its random numbers, which MCMC relies on) and rays that differ in any bit, or
/// the surfaces one ray meets, choose independently. Shadow rays choose too: the visibility
/// they return is 1 − coverage on average, which is what BLEND lets through.
fn crossing_number(ray: &Ray, hit: &Hit) -> f32 {
    let words = [ray.o.x, ray.o.y, ray.o.z, ray.d.x, ray.d.y, ray.d.z].map(f32::to_bits);
    let mut h = mix64(0x243f_6a88_85a3_08d3 ^ ((hit.instance as u64) << 32 | hit.prim as u64));
    for pair in words.chunks(2) {
        h = mix64(h ^ ((pair[0] as u64) << 32 | pair[1] as u64));
    }
    to_unit_f32(h)
}

/// The most cut-out surfaces one ray passes through before it counts as blocked (a guard
/// against stacks of coplanar cutouts, which no real scene has).
const MAX_CUTOUT_CROSSINGS: usize = 256;

impl Scene {
    /// The surface at an address at time `time`: posed by the acceleration structure, its
    /// shading frame bent by the material's normal map where the mesh has tangents (given or
    /// generated on import). Every hit that is shaded is posed here, so re-posing the same
    /// address at another time shades it the same way.
    #[inline]
    pub fn pose(&self, instance: u32, prim: u32, b1: f32, b2: f32, time: f64) -> SurfacePoint {
        let mut sp = self.accel.pose(instance, prim, b1, b2, time);
        if self.normal_maps {
            self.bend_normal(&mut sp);
        }
        sp
    }

    #[inline]
    pub fn pose_hit(&self, hit: &Hit, time: f64) -> SurfacePoint {
        self.pose(hit.instance, hit.prim, hit.b1, hit.b2, time)
    }

    /// The closest surface along `ray` that is there: the ray goes on through the points it
    /// crosses (cut out by alphaMode MASK, or let through by BLEND's coverage), as if from just
    /// beyond them. The hit's `t` is in units of the ray's direction from its origin, as the
    /// acceleration structure's is.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let hit = self.accel.intersect(ray)?;
        if self.cutout_instances.is_empty() || !self.cutout_instances[hit.instance as usize] {
            return Some(hit);
        }
        self.first_surface_there(ray, hit)
    }

    /// Whether any ray may cross a surface (else `intersect` and `occluded` are the
    /// acceleration structure's).
    pub fn has_cutouts(&self) -> bool {
        !self.cutout_instances.is_empty()
    }

    /// Whether a surface that is there blocks the shadow segment `ray`.
    #[inline]
    pub fn occluded(&self, ray: &Ray) -> bool {
        if self.cutout_instances.is_empty() {
            return self.accel.occluded(ray);
        }
        self.intersect(ray).is_some()
    }

    /// From `hit`, the hit of `ray` on an instance that may be crossed: that hit where the
    /// ray stops, else the first one beyond it where it does, or none. Each hit is posed once,
    /// for the test and, where the ray crosses, for the origin of the ray that goes on.
    #[inline(never)]
    fn first_surface_there(&self, ray: &Ray, mut hit: Hit) -> Option<Hit> {
        let mut travelled = 0.0;
        for crossing in 0..=MAX_CUTOUT_CROSSINGS {
            let Some(sp) = self.crossed_point(ray, &hit) else {
                return Some(Hit { t: travelled + hit.t, ..hit });
            };
            if crossing == MAX_CUTOUT_CROSSINGS {
                break;
            }
            travelled += hit.t;
            let rest = Ray::segment(sp.offset().origin(ray.d), ray.d, ray.t_max - travelled, ray.time);
            hit = self.accel.intersect(&rest)?;
        }
        // Give up as blocked, far along the ray.
        Some(Hit { t: travelled, ..hit })
    }

    /// The posed point of `hit`, a hit of `ray` (or of the ray that goes on from one of its
    /// crossings), where the ray crosses the surface; `None` where it stops there.
    fn crossed_point(&self, ray: &Ray, hit: &Hit) -> Option<SurfacePoint> {
        if !self.cutout_instances[hit.instance as usize] {
            return None;
        }
        let sp = self.accel.pose_hit(hit, ray.time);
        let mask = self.materials[sp.material as usize].alpha_mask_at(sp.time)?;
        let u = if mask.is_stochastic() { crossing_number(ray, hit) } else { 0.0 };
        mask.lets_through(&self.textures, self.tex_coords(&sp), u).then_some(sp)
    }

    /// Whether the posed point `sp` is on a surface that is there at its time: not cut out by
    /// alphaMode MASK there and then. A BLEND surface is there with its coverage, which each
    /// ray that meets it decides for itself.
    pub fn is_there(&self, sp: &SurfacePoint) -> bool {
        if self.cutout_instances.is_empty() || !self.cutout_instances[sp.instance as usize] {
            return true;
        }
        match self.materials[sp.material as usize].alpha_mask_at(sp.time) {
            Some(mask) if !mask.is_stochastic() => !mask.lets_through(&self.textures, self.tex_coords(sp), 0.0),
            _ => true,
        }
    }

    /// Out of line: most scenes have no normal map, and a hit pays only the flag's test.
    #[inline(never)]
    fn bend_normal(&self, sp: &mut SurfacePoint) {
        let desc = &self.materials[sp.material as usize];
        let Some(map) = desc.normal_texture else { return };
        if self.accel.meshes[self.accel.instances[sp.instance as usize].mesh].tangents.is_none() {
            return;
        }
        if let Some(texel) = map.texel(&self.textures, sp.uv) {
            sp.frame = normal_map::bend(&sp.frame, sp.ng, texel, desc.normal_scale);
        }
    }

    /// The BSDF of the surface at `sp`: its material at the point's texture coordinate, tinted
    /// by the mesh's vertex colour there; borrowed for untextured materials on meshes without
    /// vertex colours, so the 64-byte enum is not copied at every hit.
    #[inline]
    pub fn bsdf_at(&self, sp: &SurfacePoint) -> Cow<'_, SurfaceBsdf> {
        match &self.uniform_bsdfs[sp.material as usize] {
            Some(b) if !self.vertex_colors => Cow::Borrowed(b),
            _ => self.varying_bsdf_at(sp),
        }
    }

    /// `bsdf_at` where textures, vertex colours or animated factors may vary it (the latter at
    /// the point's time). Out of line, so that what is
    /// inlined at every hit stays the common case: one load and a branch.
    #[inline(never)]
    fn varying_bsdf_at(&self, sp: &SurfacePoint) -> Cow<'_, SurfaceBsdf> {
        let mesh = &self.accel.meshes[self.accel.instances[sp.instance as usize].mesh];
        match (&self.uniform_bsdfs[sp.material as usize], mesh.color_at(sp.prim, sp.b1, sp.b2)) {
            (Some(b), None) => Cow::Borrowed(b),
            (_, tint) => {
                let material = self.materials[sp.material as usize].at_time(sp.time);
                Cow::Owned(bsdf_tinted(&material, &self.textures, self.tex_coords(sp), tint.unwrap_or(Rgb::ONE)))
            }
        }
    }

    /// Both texture coordinate sets at `sp`: TEXCOORD_1 is interpolated only for materials that
    /// read it (and is TEXCOORD_0 again where the mesh has none).
    #[inline]
    fn tex_coords(&self, sp: &SurfacePoint) -> TexCoords {
        if !self.reads_tex_coord_1[sp.material as usize] {
            return sp.uv.into();
        }
        let mesh = &self.accel.meshes[self.accel.instances[sp.instance as usize].mesh];
        TexCoords([sp.uv, mesh.uv1_at(sp.prim, sp.b1, sp.b2).unwrap_or(sp.uv)])
    }

    /// The BSDF of an untextured material, the same at every point; `None` for textured ones.
    pub fn uniform_bsdf(&self, material: u32) -> Option<&SurfaceBsdf> {
        self.uniform_bsdfs[material as usize].as_ref()
    }
}

/// What `pathsweep info` prints.
#[derive(Clone, Debug, Default)]
pub struct SceneInfo {
    /// (name, lens at t = 0, aspect, whether its node or its lens is animated).
    pub cameras: Vec<(String, Lens, Option<f32>, bool)>,
    /// (name, triangles, instances, how its instances deform and whether they come and go: "" when
    /// rigid and always there).
    pub meshes: Vec<(String, usize, usize, String)>,
    pub materials: Vec<(String, String)>,
    pub lights: Vec<(String, String, String)>,
    pub channels: Vec<ChannelInfo>,
}
