//! Turning a [`SceneDesc`] into a render-ready [`Scene`]: camera choice, acceleration, lights.

use std::collections::BTreeSet;

use super::{Scene, SceneDesc, SceneInfo};
use crate::animation::{KeyedColor, Motion};
use crate::camera::{lens_at, Camera, Lens};
use crate::error::{SceneError, SceneResult};
use crate::geometry::Accel;
use crate::light::area::AreaLight;
use crate::light::environment::Environment;
use crate::light::punctual::{DirectionalLight, PunctualLight};
use crate::light::{Light, LightSampler};
use crate::material::{uniform_bsdf, MaterialDesc};
use crate::math::{luminance, Aabb, Affine3A, Rgb, Vec3};
use crate::scene::PunctualKind;

/// Default film size until the renderer sets the resolution.
const DEFAULT_RES: u32 = 256;

impl Scene {
    /// Builds the scene, looking through the camera named `camera` (or the first one).
    pub fn build(desc: SceneDesc, camera: Option<&str>) -> SceneResult<Scene> {
        let SceneDesc {
            source,
            meshes,
            instances,
            materials,
            textures,
            punctual_lights,
            cameras,
            mut environment,
            channels,
            duration,
            material_mappings,
            mut warnings,
        } = desc;
        let accel = Accel::new(meshes, instances);

        let (camera_motion, lens, lens_keys, camera_name) = match camera {
            Some(name) => {
                let c = cameras.iter().find(|c| c.name == name).ok_or_else(|| {
                    let known: Vec<&str> = cameras.iter().map(|c| c.name.as_str()).collect();
                    let known = if known.is_empty() { "none".into() } else { known.join(", ") };
                    SceneError::new(&source, format!("camera \"{name}\""), format!("no such camera (the file has: {known})"))
                })?;
                (c.motion.clone(), c.lens, c.lens_keys.clone(), c.name.clone())
            }
            None => match cameras.first() {
                Some(c) => (c.motion.clone(), c.lens, c.lens_keys.clone(), c.name.clone()),
                None => {
                    warnings.push(format!("{source}: scene has no camera; using one that frames the scene's bounds at t = 0"));
                    let (m, yfov) = framing_camera(&accel);
                    (Motion::fixed(m), Lens::Perspective { yfov }, None, "auto".to_string())
                }
            },
        };
        let aspect = cameras.iter().find(|c| c.name == camera_name).and_then(|c| c.aspect).unwrap_or(1.0);
        let width = DEFAULT_RES;
        let height = ((DEFAULT_RES as f32 / aspect).round() as u32).max(1);
        let camera = Camera::new(camera_motion, lens, width, height).with_lens_keys(lens_keys);

        let (mut lights, mut light_info) = build_lights(&accel, &materials, &punctual_lights, environment.as_ref(), None);
        if lights.is_empty() {
            warnings.push(format!("{source}: scene has no light; using a uniform environment of radiance 1"));
            environment = Some(Environment::Constant(Rgb::ONE));
            (lights, light_info) = build_lights(&accel, &materials, &punctual_lights, environment.as_ref(), None);
        }
        let mut without_second_set = BTreeSet::new();
        for inst in &accel.instances {
            if materials[inst.material].reads_tex_coord_1() && accel.meshes[inst.mesh].uvs1.is_none() {
                without_second_set.insert((inst.mesh, inst.material));
            }
        }
        for (mesh, material) in without_second_set {
            let (mesh, material) = (&accel.meshes[mesh].name, &materials[material].name);
            warnings.push(format!("{source}: mesh \"{mesh}\" has no TEXCOORD_1, which material \"{material}\" reads; TEXCOORD_0 is used instead"));
        }
        let info = SceneInfo {
            cameras: cameras.iter().map(|c| (c.name.clone(), lens_at(c.lens, c.lens_keys.as_ref(), 0.0), c.aspect, c.motion.is_animated() || c.lens_keys.is_some())).collect(),
            meshes: accel
                .meshes
                .iter()
                .enumerate()
                .map(|(k, m)| (m.name.clone(), m.triangle_count(), accel.instances.iter().filter(|i| i.mesh == k).count(), instance_note(&accel, k)))
                .collect(),
            materials: materials
                .iter()
                .enumerate()
                .map(|(i, m)| (m.name.clone(), material_mappings.get(i).cloned().unwrap_or_default()))
                .collect(),
            lights: Vec::new(),
            channels,
        };
        let parts = Parts { source, accel: std::sync::Arc::new(accel), materials, textures: std::sync::Arc::new(textures), camera, camera_name, punctual_lights, environment, duration };
        Ok(Scene::from_parts(parts, lights, SceneInfo { lights: light_info, ..info }, warnings))
    }

    /// The scene of these parts, with what it derives from them for shading.
    pub(super) fn from_parts(parts: Parts, lights: LightSampler, info: SceneInfo, warnings: Vec<String>) -> Scene {
        let Parts { source, accel, materials, textures, camera, camera_name, punctual_lights, environment, duration } = parts;
        Scene {
            uniform_bsdfs: materials.iter().map(uniform_bsdf).collect(),
            vertex_colors: accel.meshes.iter().any(|m| m.colors.is_some()),
            reads_tex_coord_1: materials.iter().map(MaterialDesc::reads_tex_coord_1).collect(),
            normal_maps: materials.iter().any(|m| m.normal_texture.is_some()) && accel.meshes.iter().any(|m| m.tangents.is_some()),
            cutout_instances: if materials.iter().any(|m| m.has_cutouts()) {
                accel.instances.iter().map(|i| materials[i.material].has_cutouts()).collect()
            } else {
                Vec::new()
            },
            source,
            accel,
            materials,
            textures,
            camera,
            camera_name,
            lights,
            punctual_lights,
            environment,
            duration,
            info,
            warnings,
            freeze: true,
            frozen: super::frozen::Memo::default(),
        }
    }

    /// Sets the film resolution (the camera's horizontal extent follows the aspect).
    pub fn set_resolution(&mut self, width: u32, height: u32) {
        self.camera = self.camera.with_resolution(width, height);
        self.frozen = Default::default();
    }

    /// Replaces the environment light (and rebuilds light selection).
    pub fn set_environment(&mut self, env: Option<Environment>) {
        self.environment = env;
        let (lights, info) = build_lights(&self.accel, &self.materials, &self.punctual_lights, self.environment.as_ref(), Some(&self.lights));
        self.lights = lights;
        self.info.lights = info;
        self.frozen = Default::default();
    }
}

/// What a scene is made of, before light selection and the shading tables.
pub(super) struct Parts {
    pub source: String,
    pub accel: std::sync::Arc<Accel>,
    pub materials: Vec<MaterialDesc>,
    pub textures: std::sync::Arc<Vec<crate::material::Texture>>,
    pub camera: Camera,
    pub camera_name: String,
    pub punctual_lights: Vec<super::PunctualLightDesc>,
    pub environment: Option<Environment>,
    pub duration: f32,
}

/// Light table with selection by approximate emitted power, plus its description for `info`.
/// `sampled`, the lights of the same instances built before, spares sampling the size of
/// the emitters again.
pub(super) fn build_lights(
    accel: &Accel,
    materials: &[crate::material::MaterialDesc],
    punctual: &[super::PunctualLightDesc],
    environment: Option<&Environment>,
    sampled: Option<&LightSampler>,
) -> (LightSampler, Vec<(String, String, String)>) {
    let mut lights = Vec::new();
    let mut powers = Vec::new();
    let mut info = Vec::new();
    for (i, inst) in accel.instances.iter().enumerate() {
        let m = &materials[inst.material];
        // A mask that lets all of the surface through (by its factor alone) leaves no light.
        if !m.is_emissive() || (m.alpha_keys.is_none() && m.alpha_mask().is_some_and(|mask| mask.covers_nothing())) {
            continue;
        }
        let two_sided = m.double_sided;
        let mut a = AreaLight::new(accel, i as u32, m.emission, two_sided, m.emissive_texture);
        a.mask = m.alpha_mask();
        a.alpha_keys = m.alpha_keys.clone().filter(|_| a.mask.is_some());
        a.keys = m.emission_keys.clone();
        if let Some(visibility) = &inst.visibility {
            a.keys.get_or_insert_with(|| Box::new(KeyedColor::constant(m.emission))).shown = Some(visibility.clone());
        }
        // An instance that still moves or deforms as it did in `sampled` has the size sampled
        // there (a frozen one has a fixed size, which `size_over_time` finds at once).
        let known = sampled.filter(|_| inst.motion.is_animated() || inst.deformation.is_some()).and_then(|l| l.area_light_of(i as u32).map(|k| &l.lights[k as usize]));
        a.size = match known {
            Some(Light::Area(known)) => known.size.clone(),
            _ => a.size_over_time(accel).map(Box::new),
        };
        // doubleSided emitters radiate from both faces: twice the power; animated ones are
        // weighed by their peak emission and size.
        let area = a.size.as_ref().map_or_else(|| a.world_area(accel, 0.0), |s| s.peak()) * if two_sided { 2.0 } else { 1.0 };
        let peak = a.keys.as_ref().map_or(m.emission, |k| k.peak());
        powers.push(LightSampler::power_of(peak, area * std::f32::consts::PI));
        let animated = animated_note(a.keys.is_some());
        info.push((
            "area".to_string(),
            inst.name.clone(),
            format!("emissive mesh, radiance {:?}{animated}{}", a.radiance_at(0.0).to_array(), if two_sided { ", two-sided" } else { "" }),
        ));
        lights.push(Light::Area(a));
    }
    let b = accel.world_bounds();
    let scene_radius = if b.is_empty() { 1.0 } else { 0.5 * b.extent().length() };
    for l in punctual {
        let cone = match l.kind {
            PunctualKind::Point => None,
            PunctualKind::Spot { inner_cone, outer_cone } => Some((outer_cone.cos(), inner_cone.cos())),
            PunctualKind::Directional => {
                // Power through a disc of the scene's radius facing the light.
                let sun = DirectionalLight { name: l.name.clone(), irradiance: l.intensity, motion: l.motion.clone(), keys: l.keys.clone() };
                powers.push(LightSampler::power_of(sun.peak_irradiance(), std::f32::consts::PI * scene_radius * scene_radius));
                info.push(("directional".to_string(), l.name.clone(), format!("irradiance {:?} W/m²{}", sun.irradiance_at(0.0).to_array(), animated_note(l.keys.is_some()))));
                lights.push(Light::Directional(sun));
                continue;
            }
        };
        let p = PunctualLight { name: l.name.clone(), intensity: l.intensity, motion: l.motion.clone(), cone, keys: l.keys.clone() };
        powers.push(p.selection_power());
        info.push((
            if cone.is_some() { "spot" } else { "point" }.to_string(),
            l.name.clone(),
            format!("intensity {:?} W/sr{}", p.intensity_at(0.0).to_array(), animated_note(l.keys.is_some())),
        ));
        lights.push(Light::Punctual(p));
    }
    if let Some(env) = environment {
        // What a one-sided disc of the scene's radius receives from it (irradiance π·L over
        // the disc), as a directional light is weighed by that disc facing it; not pbrt's power
        // through the disc from every direction (4π·L·πr²), most of which falls where the
        // camera does not look and which starved the scene's own lights (docs/conventions.md).
        let r = scene_radius;
        powers.push(luminance(env.mean_radiance()).max(0.0) * std::f32::consts::PI * std::f32::consts::PI * r * r);
        info.push((
            "environment".to_string(),
            "environment".to_string(),
            match env {
                Environment::Constant(c) => format!("constant radiance {:?}", c.to_array()),
                Environment::Map(m) => format!("equirectangular map {}x{}", m.width, m.height),
            },
        ));
        lights.push(Light::Environment);
    }
    (LightSampler::new(lights, powers, accel.instances.len()), info)
}

/// What `info` adds to a light whose emission (colour, intensity, cone) is animated.
fn animated_note(animated: bool) -> &'static str {
    if animated {
        " at t = 0, animated (KHR_animation_pointer)"
    } else {
        ""
    }
}

/// How the instances of mesh `mesh` deform and whether they come and go, for `info` ("" when
/// they are rigid and always there).
fn instance_note(accel: &Accel, mesh: usize) -> String {
    let mut notes: Vec<String> = Vec::new();
    let instances: Vec<&crate::geometry::accel::Instance> = accel.instances.iter().filter(|i| i.mesh == mesh).collect();
    for d in instances.iter().filter_map(|i| i.deformation.as_deref()) {
        let skin = d.skin().map(|skin| format!("skinned by {} joints", skin.joints.len()));
        let morph = d.morph().map(|morph| format!("morph weights animated ({} targets)", morph.targets.len()));
        for note in [skin, morph].into_iter().flatten() {
            if !notes.contains(&note) {
                notes.push(note);
            }
        }
    }
    match instances.iter().filter(|i| i.visibility.is_some()).count() {
        0 => {}
        k if k == instances.len() => notes.push("hidden part of the time (KHR_node_visibility)".to_string()),
        k => notes.push(format!("{k} of them hidden part of the time (KHR_node_visibility)")),
    }
    notes.join(", ")
}

/// A camera at +Z looking at the centre of the bounds, far enough to see all of it.
fn framing_camera(accel: &Accel) -> (Affine3A, f32) {
    let b = (0..accel.instances.len()).fold(Aabb::EMPTY, |b, i| b.union(&accel.instance_bounds(i, 0.0)));
    let yfov = 0.8f32;
    if b.is_empty() {
        return (Affine3A::from_translation(Vec3::new(0.0, 0.0, 5.0)), yfov);
    }
    let c = b.center();
    // Relative to the scene's size, however small; a single point gets a unit radius.
    let r: f32 = 0.5 * b.extent().length();
    let r = if r > 0.0 && r.is_finite() { r } else { 1.0 };
    let dist = r / (0.5 * yfov).sin();
    (Affine3A::from_translation(c + Vec3::new(0.0, 0.0, dist)), yfov)
}
