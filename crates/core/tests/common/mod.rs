//! Scenes built in code for the integrator tests, and the hand-made glTF files' loader.
#![allow(dead_code)]

use pathsweep_core::camera::Lens;
use pathsweep_core::animation::Motion;
use pathsweep_core::geometry::accel::Instance;
use pathsweep_core::geometry::TriangleMesh;
use pathsweep_core::material::MaterialDesc;
use pathsweep_core::math::{Affine3A, Rgb, Vec3};
use pathsweep_core::scene::gltf_import::load_gltf;
use pathsweep_core::scene::{CameraDesc, Scene, SceneDesc};

/// The hand-made glTF files in tests/data/gltf (written by make_files.py there).
const TEST_FILES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/gltf");

/// Imports one of the files in tests/data/gltf.
pub fn load_test_file(name: &str) -> SceneDesc {
    let path = format!("{TEST_FILES}/{name}");
    load_gltf(&path).unwrap_or_else(|e| panic!("{name} does not load: {e}"))
}

/// The instance called `name`.
pub fn instance<'a>(d: &'a SceneDesc, name: &str) -> &'a Instance {
    d.instances.iter().find(|i| i.name == name).unwrap_or_else(|| panic!("no instance {name}"))
}

/// A UV sphere of radius r whose front faces (counter-clockwise winding) point inwards.
pub fn inward_sphere(r: f32, rings: u32, segments: u32) -> TriangleMesh {
    let mut pos = Vec::new();
    for i in 0..=rings {
        let th = std::f32::consts::PI * i as f32 / rings as f32;
        for j in 0..segments {
            let ph = 2.0 * std::f32::consts::PI * j as f32 / segments as f32;
            pos.push(Vec3::new(th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin()) * r);
        }
    }
    let mut idx = Vec::new();
    for i in 0..rings {
        for j in 0..segments {
            let a = i * segments + j;
            let b = i * segments + (j + 1) % segments;
            let c = (i + 1) * segments + j;
            let d = (i + 1) * segments + (j + 1) % segments;
            // (a, b, c) winds outwards (∂φ × ∂θ points out); reversed so the front faces the centre.
            if i != 0 {
                idx.push([a, c, b]);
            }
            if i != rings - 1 {
                idx.push([b, c, d]);
            }
        }
    }
    TriangleMesh::new("sphere", pos, idx)
}

pub fn lambert_emitter(albedo: f32, emission: f32) -> MaterialDesc {
    MaterialDesc {
        name: "enclosure".into(),
        base_color: Rgb::splat(albedo),
        metallic: 0.0,
        roughness: 1.0,
        specular: 0.0,
        emission: Rgb::splat(emission),
        ..MaterialDesc::default()
    }
}

/// A camera at the centre of a closed sphere whose walls all emit `emission` and reflect `albedo`.
pub fn furnace_sphere(albedo: f32, emission: f32) -> Scene {
    let desc = SceneDesc {
        source: "furnace-sphere".into(),
        meshes: vec![inward_sphere(2.0, 24, 48)],
        instances: vec![Instance::new("enclosure", 0, 0, Motion::fixed(Affine3A::IDENTITY))],
        materials: vec![lambert_emitter(albedo, emission)],
        cameras: vec![CameraDesc { name: "cam".into(), lens: Lens::Perspective { yfov: 1.2 }, aspect: Some(1.0), motion: Motion::fixed(Affine3A::from_translation(Vec3::new(0.3, -0.2, 0.1))), lens_keys: None }],
        ..SceneDesc::default()
    };
    Scene::build(desc, None).expect("scene builds")
}

/// sRGB decoding, for the expected values of colour textures.
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// The first texel of make_files.py's 2 × 1 test texture, RGBA (188, 64, 0, 128), read as an
/// sRGB colour.
pub fn first_texel_as_colour() -> Vec3 {
    Vec3::new(srgb_to_linear(188.0 / 255.0), srgb_to_linear(64.0 / 255.0), 0.0)
}

/// A rough floor lit by a point light, seen from above through an orthographic camera.
pub fn orthographic_floor() -> Scene {
    use pathsweep_core::math::Quat;
    use pathsweep_core::scene::{PunctualKind, PunctualLightDesc};
    let p = |x: f32, z: f32| Vec3::new(x, 0.0, z);
    let floor = TriangleMesh::new("floor", vec![p(-5.0, -5.0), p(5.0, -5.0), p(5.0, 5.0), p(-5.0, 5.0)], vec![[0, 2, 1], [0, 3, 2]]);
    let looking_down = Affine3A::from_rotation_translation(Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2), Vec3::new(0.3, 3.0, 0.0));
    let desc = SceneDesc {
        source: "orthographic floor".into(),
        meshes: vec![floor],
        instances: vec![Instance::new("floor", 0, 0, Motion::fixed(Affine3A::IDENTITY))],
        materials: vec![MaterialDesc { name: "floor".into(), base_color: Rgb::new(0.7, 0.5, 0.3), metallic: 0.0, roughness: 0.5, ..MaterialDesc::default() }],
        punctual_lights: vec![PunctualLightDesc { name: "bulb".into(), kind: PunctualKind::Point, intensity: Rgb::splat(3.0), motion: Motion::fixed(Affine3A::from_translation(Vec3::new(-0.5, 1.0, 0.4))), keys: None }],
        cameras: vec![CameraDesc { name: "plan".into(), lens: Lens::Orthographic { ymag: 2.0 }, aspect: Some(1.0), motion: Motion::fixed(looking_down), lens_keys: None }],
        ..SceneDesc::default()
    };
    Scene::build(desc, None).unwrap()
}

/// The warnings about material `name` of `d` (they name it as `("name")`).
pub fn material_warnings(d: &SceneDesc, name: &str) -> Vec<String> {
    d.warnings.iter().filter(|w| w.contains(&format!("(\"{name}\")"))).cloned().collect()
}

/// The BSDF of material `name` of `d` at texture coordinate `uv`.
pub fn material_bsdf(d: &SceneDesc, name: &str, uv: pathsweep_core::math::Vec2) -> pathsweep_core::material::SurfaceBsdf {
    let m = d.materials.iter().find(|m| m.name == name).unwrap_or_else(|| panic!("no material {name}"));
    pathsweep_core::material::bsdf_at(m, &d.textures, uv)
}

/// The mean of independent estimates of one value and its standard error.
pub fn mean_and_standard_error(estimates: &[f64]) -> (f64, f64) {
    let n = estimates.len() as f64;
    let mean = estimates.iter().sum::<f64>() / n;
    let var = estimates.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}
