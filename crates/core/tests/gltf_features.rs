//! glTF import of the hand-made files in tests/data/gltf (written by make_files.py there):
//! STEP and CUBICSPLINE keys, quantized rotations, world-transform composition, mirrored
//! instances, primitive modes, materials, textures, lights, external files and .glb.
//! Every expected number below is worked out by hand from the keys in make_files.py.

use crate::common;

use pathsweep_core::geometry::Accel;
use pathsweep_core::glam::{Quat, Vec3, Vec4};
use pathsweep_core::material::texture::Wrap;
use pathsweep_core::scene::{PunctualKind, SceneDesc};

use common::{instance, load_test_file as load};

fn position(d: &SceneDesc, name: &str, t: f64) -> Vec3 {
    instance(d, name).motion.at(t).transform_point3(Vec3::ZERO)
}

fn assert_vec(got: Vec3, want: Vec3, what: &str) {
    assert!((got - want).length() < 1e-4, "{what}: got {got:?}, want {want:?}");
}

fn assert_rot(got: Quat, want: Quat, what: &str) {
    assert!(got.dot(want).abs() > 1.0 - 1e-5, "{what}: got {got:?}, want {want:?}");
}

fn rotation(d: &SceneDesc, name: &str, t: f64) -> Quat {
    instance(d, name).motion.at(t).to_scale_rotation_translation().1
}

fn count_warnings(d: &SceneDesc, text: &str) -> usize {
    d.warnings.iter().filter(|w| w.contains(text)).count()
}

#[test]
fn step_keys_hold_until_the_next_key() {
    let d = load("interpolation.gltf");
    // STEP keys at 0, 1, 2 s: (0,0,0), (1,0,0), (2,5,0).
    for (t, want) in [
        (0.0, Vec3::ZERO),
        (0.5, Vec3::ZERO),
        (0.999, Vec3::ZERO),
        (1.0, Vec3::X),
        (1.7, Vec3::X),
        (2.0, Vec3::new(2.0, 5.0, 0.0)),
        (9.0, Vec3::new(2.0, 5.0, 0.0)),
    ] {
        assert_vec(position(&d, "step", t), want, &format!("step at {t}"));
    }
    let c = d.channels.iter().find(|c| c.node == "step").unwrap();
    assert_eq!((c.animation.as_str(), c.path.as_str(), c.interpolation.as_str(), c.keys), ("steps", "translation", "STEP", 3));
    // Two animations on one clock: the longest channel ends at 2 s.
    assert_eq!(d.duration, 2.0);
    assert!(d.warnings.is_empty(), "{:?}", d.warnings);
}

#[test]
fn cubic_spline_translation_scales_tangents_by_the_key_interval() {
    let d = load("interpolation.gltf");
    // Keys at 0 and 2 s (dt = 2): p0 = (0,0,0), out-tangent m0 = (1,0,1); in-tangent m1 =
    // (3,0,-1), p1 = (4,2,0). The first in-tangent and last out-tangent (9,9,9) are unused.
    // s = 0.5: (p0 + p1)/2 + dt (m0 - m1)/8 = (2,1,0) + 2 (-2,0,2)/8 = (1.5, 1, 0.5).
    assert_vec(position(&d, "cubic", 1.0), Vec3::new(1.5, 1.0, 0.5), "s = 0.5");
    // s = 0.25: h00 = 0.84375, h10 = 0.140625, h01 = 0.15625, h11 = -0.046875;
    // p = h00 p0 + h10 dt m0 + h01 p1 + h11 dt m1 = 0.28125 (1,0,1) + 0.15625 (4,2,0) - 0.09375 (3,0,-1)
    //   = (0.625, 0.3125, 0.375).
    assert_vec(position(&d, "cubic", 0.5), Vec3::new(0.625, 0.3125, 0.375), "s = 0.25");
    // Clamped at both ends to the key values, not the tangents.
    assert_vec(position(&d, "cubic", 0.0), Vec3::ZERO, "t = 0");
    assert_vec(position(&d, "cubic", 2.0), Vec3::new(4.0, 2.0, 0.0), "t = 2");
    assert_vec(position(&d, "cubic", 3.0), Vec3::new(4.0, 2.0, 0.0), "t = 3");
    let c = d.channels.iter().find(|c| c.node == "cubic").unwrap();
    assert_eq!((c.interpolation.as_str(), c.keys, c.start, c.end), ("CUBICSPLINE", 2, 0.0, 2.0));
}

#[test]
fn cubic_spline_rotation_is_normalised() {
    let d = load("interpolation.gltf");
    // Identity to 90 degrees about Z with zero tangents: at s = 0.5 the Hermite value is
    // (q0 + q1)/2, which normalises to 45 degrees about Z.
    assert_rot(rotation(&d, "cubic_rot", 0.5), Quat::from_rotation_z(45f32.to_radians()), "s = 0.5");
    assert_rot(rotation(&d, "cubic_rot", 1.0), Quat::from_rotation_z(90f32.to_radians()), "t = 1");
    // The instance transform is a pure rotation (unit quaternion, scale 1).
    let (s, _, _) = instance(&d, "cubic_rot").motion.at(0.3).to_scale_rotation_translation();
    assert_vec(s, Vec3::ONE, "scale");
}

#[test]
fn normalized_short_rotation_keys_are_converted() {
    let d = load("interpolation.gltf");
    // Keys (0,0,0,32767) and (0,0,23170,23170) as normalized SHORT: c / 32767, so identity and
    // (0,0,0.70711,0.70711) = 90 degrees about Z; halfway is 45 degrees.
    assert_rot(rotation(&d, "short_rot", 0.0), Quat::IDENTITY, "t = 0");
    assert_rot(rotation(&d, "short_rot", 0.5), Quat::from_rotation_z(45f32.to_radians()), "t = 0.5");
    assert_rot(rotation(&d, "short_rot", 1.0), Quat::from_rotation_z(90f32.to_radians()), "t = 1");
}

#[test]
fn parent_rotation_and_child_translation_compose_per_node() {
    let d = load("hierarchy.gltf");
    // Parent: static translation (0,0,-2), rotation identity -> 90 degrees about Z over 0-1 s.
    // Child: translation (1,0,0) -> (2,0,0) over 0-1 s. World = T_parent R_parent(t) T_child(t).
    // At 0.5 s: 45 degrees, child at (1.5,0,0): (1.5 cos 45, 1.5 sin 45, -2) = (1.06066, 1.06066, -2).
    for (t, want) in [
        (0.0, Vec3::new(1.0, 0.0, -2.0)),
        (0.5, Vec3::new(1.060_660_2, 1.060_660_2, -2.0)),
        (1.0, Vec3::new(0.0, 2.0, -2.0)),
        (4.0, Vec3::new(0.0, 2.0, -2.0)),
    ] {
        assert_vec(position(&d, "child", t), want, &format!("child at {t}"));
    }
    // Interpolating matrices instead would give the chord midpoint (0.75, 0.75, -2) scaled by
    // 1.5: (1.125, 1.125, -2), shrunken by cos 45 = 0.7071 -> not what we get.
    assert_rot(rotation(&d, "child", 0.5), Quat::from_rotation_z(45f32.to_radians()), "child rotation");
    assert!(instance(&d, "child").motion.is_animated());
    assert!(!instance(&d, "plain").motion.is_animated());
    // The swept bounds of the moving instance cover its path (through Accel).
    let accel = Accel::new(d.meshes.clone(), d.instances.clone());
    let b = accel.world_bounds();
    assert!(b.min.x <= 0.0 && b.max.x >= 2.0 && b.max.y >= 3.0 - 1e-3, "{b:?}");
}

#[test]
fn mirrored_instances_keep_the_front_face_of_their_normals() {
    let d = load("hierarchy.gltf");
    // One triangle (0,0,0), (1,0,0), (0,1,0): counter-clockwise seen from +Z, NORMAL +Z, shared
    // by three nodes: plain, scale (-1,1,1), and a matrix diag(1,-1,1). A mirrored node's
    // triangle is clockwise seen from +Z, which glTF makes its front (a negative determinant
    // turns the front-face winding to clockwise): the front stays +Z, where NORMAL points.
    assert_eq!(d.meshes.len(), 1, "one mesh per (mesh, primitive), however many nodes use it");
    let accel = Accel::new(d.meshes.clone(), d.instances.clone());
    let idx = |name: &str| d.instances.iter().position(|i| i.name == name).unwrap() as u32;
    for name in ["plain", "mirrored", "mirrored_matrix"] {
        let sp = accel.pose(idx(name), 0, 0.25, 0.25, 0.0);
        assert_vec(sp.ng, Vec3::Z, &format!("{name} ng"));
        assert_vec(sp.frame.n, Vec3::Z, &format!("{name} shading normal"));
    }
    let sp = accel.pose(idx("mirrored"), 0, 0.25, 0.25, 0.0);
    assert_vec(sp.p, Vec3::new(-0.25, 0.25, 0.0), "mirrored point");
}

#[test]
fn properties_the_spec_leaves_optional() {
    let d = load("optional_properties.gltf");
    // An accessor without a buffer view is zeros: the TEXCOORD_0 of the one mesh.
    assert_eq!(d.meshes[0].uvs.as_deref(), Some(&[pathsweep_core::glam::Vec2::ZERO; 3][..]));
    // Scene 0 is loaded (scene 1, without `nodes`, is valid too).
    assert_eq!(d.instances.len(), 2);
    // The channel without a target node (a pointer to a property that is not read) is left out,
    // with one warning naming it; the channel after it keeps its index in the file, in the
    // duplicate's warning.
    assert_eq!(count_warnings(&d, "animations[0].channels[0]: pointer /meshes/0/weights is not supported"), 1, "{:?}", d.warnings);
    assert_eq!(count_warnings(&d, "animations[0].channels[2]: nodes[1] translation is already animated by animations[0].channels[1]"), 1, "{:?}", d.warnings);
    assert_eq!(count_warnings(&d, "animations[0].channels[3]: its target names no node; the channel is ignored"), 1, "{:?}", d.warnings);
    assert_eq!(count_warnings(&d, "extensionsUsed"), 0, "KHR_animation_pointer is read: {:?}", d.warnings);
    assert_eq!(d.channels.len(), 2);
    assert_vec(position(&d, "moving", 0.5), Vec3::new(1.0, 0.0, 0.0), "moving at 0.5 s");
    assert_vec(position(&d, "still", 0.5), Vec3::ZERO, "the pointer channel moves nothing");
}

#[test]
fn vertex_colours_tint_the_base_colour() {
    use pathsweep_core::material::SurfaceBsdf;
    use pathsweep_core::scene::Scene;
    let d = load("vertex_colors.gltf");
    // COLOR_0 as float RGBA (alpha dropped) and as normalized unsigned bytes (51/255 = 0.2, ...).
    let want = [
        [Vec3::X, Vec3::Y, Vec3::Z, Vec3::ONE],
        [Vec3::X, Vec3::Y, Vec3::Z, Vec3::new(0.2, 0.4, 1.0)],
    ];
    for (mesh, want) in d.meshes.iter().zip(want) {
        let got = mesh.colors.as_deref().unwrap_or_else(|| panic!("{}: no colours", mesh.name));
        for (g, w) in got.iter().zip(want) {
            assert_vec(*g, w, &format!("{} colour", mesh.name));
        }
    }
    assert_eq!(count_warnings(&d, "COLOR_0"), 0, "{:?}", d.warnings);
    // The Lambertian albedo at a point is the base colour 0.5 times the interpolated colour:
    // triangle 0 has vertices 0, 2, 1, so (b1, b2) = (0.25, 0.5) weighs them 0.25, 0.25, 0.5.
    let scene = Scene::build(d, None).unwrap();
    let i = scene.accel.instances.iter().position(|i| i.name == "ubyte_rgb").unwrap() as u32;
    let sp = scene.accel.pose(i, 0, 0.25, 0.5, 0.0);
    match &*scene.bsdf_at(&sp) {
        SurfaceBsdf::Lambert(l) => assert_vec(l.albedo, Vec3::new(0.125, 0.25, 0.125), "albedo"),
        other => panic!("not Lambertian: {other:?}"),
    }
}

#[test]
fn a_scene_without_a_camera_is_framed_as_it_stands_at_time_zero() {
    use pathsweep_core::geometry::Ray;
    use pathsweep_core::scene::Scene;
    // A triangle 10 µm wide, which moves 1 m away over 1 s: framing its bounds at t = 0 (not over
    // the animation, and with no absolute floor on the size) makes it fill a good part of the frame.
    let scene = Scene::build(load("framing.gltf"), None).unwrap();
    assert_eq!(scene.warnings.iter().filter(|w| w.contains("no camera")).count(), 1, "{:?}", scene.warnings);
    let camera = scene.camera.with_resolution(32, 32);
    let rays: Vec<Ray> = (0..32 * 32).map(|i| camera.generate_ray(pathsweep_core::glam::Vec2::new((i % 32) as f32 + 0.5, (i / 32) as f32 + 0.5), 0.0)).collect();
    let hits = rays.iter().filter(|r| scene.accel.intersect(r).is_some()).count();
    assert!(hits > 32 * 32 / 10, "the triangle covers {hits} of 1024 pixel centres");
}

#[test]
fn strips_fans_and_lists_become_triangles_and_lines_are_skipped() {
    let d = load("modes.gltf");
    // Two nodes use the mesh; each of its three triangle primitives is one TriangleMesh.
    assert_eq!(d.meshes.len(), 3);
    assert_eq!(d.instances.len(), 6);
    let strip = &d.meshes[0];
    // Strip 0 1 2 3: triangles (0,1,2) and (1,3,2) (spec: v_i, v_{i+1+i%2}, v_{i+2-i%2}), both
    // counter-clockwise seen from +Z.
    assert_eq!(strip.indices, vec![[0, 1, 2], [1, 3, 2]]);
    // Fan 0 1 2 3: (v_{i+1}, v_{i+2}, v_0) -> (1,2,0) and (2,3,0).
    assert_eq!(d.meshes[1].indices, vec![[1, 2, 0], [2, 3, 0]]);
    // Non-indexed list of 6 vertices: consecutive triples.
    assert_eq!(d.meshes[2].indices, vec![[0, 1, 2], [3, 4, 5]]);
    for m in &d.meshes {
        for i in 0..m.triangle_count() {
            let [a, b, c] = m.vertices(i);
            assert!((b - a).cross(c - a).z > 0.0, "{}: triangle {i} is wound clockwise", m.name);
        }
    }
    assert_eq!(strip.name, "shapes[0]");
    assert!(d.warnings.iter().any(|w| w.contains("meshes[0].primitives[3]: mode LINES is not supported")), "{:?}", d.warnings);
    assert_eq!(count_warnings(&d, "mode LINES"), 1);
    // Primitives 1 and 2 have no material: the default material is appended after the file's.
    assert_eq!(d.materials.len(), 2);
    assert_eq!(d.instances[1].material, 1);
    assert_eq!(d.materials[1].name, "default");
    assert_eq!((d.materials[1].metallic, d.materials[1].roughness), (1.0, 1.0));
    // Unknown required extension: a warning, and the file still renders.
    assert_eq!(count_warnings(&d, "extensionsRequired: KHR_draco_mesh_compression is not supported"), 1, "{:?}", d.warnings);
}

#[test]
fn material_extensions_map_one_to_one() {
    let d = load("modes.gltf");
    let m = &d.materials[0];
    assert_eq!(m.name, "glass");
    assert_vec(m.base_color, Vec3::new(0.5, 0.25, 1.0), "base colour (alpha dropped)");
    assert_eq!((m.metallic, m.roughness), (0.0, 0.0));
    // emissiveFactor (1, 0.5, 0.25) × emissiveStrength 4.
    assert_vec(m.emission, Vec3::new(4.0, 2.0, 1.0), "emission");
    assert_eq!(m.transmission, 1.0);
    assert_eq!((m.thickness, m.attenuation_distance), (0.5, 2.0));
    assert_vec(m.attenuation_color, Vec3::new(0.5, 0.8, 1.0), "attenuation colour");
    assert_eq!(m.specular, 0.5);
    assert_vec(m.specular_color, Vec3::new(1.0, 0.9, 0.8), "specular colour");
    assert!((m.ior - 1.33).abs() < 1e-6);
    assert!(m.double_sided);
    assert!(m.has_volume());
    let w = |text: &str| d.warnings.iter().filter(|w| w.contains("materials[0] (\"glass\")") && w.contains(text)).count();
    // alphaMode BLEND with alpha 0.5: read, not warned about.
    assert_eq!((m.alpha_mode, m.alpha), (pathsweep_core::material::AlphaMode::Blend, 0.5));
    assert!(m.has_cutouts());
    assert_eq!(w("alphaMode"), 0, "{:?}", d.warnings);
    assert_eq!(w("KHR_materials_clearcoat is not supported"), 1, "{:?}", d.warnings);
    // The clearcoat warning is not repeated as an extensionsUsed warning.
    assert_eq!(count_warnings(&d, "KHR_materials_clearcoat"), 1, "{:?}", d.warnings);
    assert!(!d.material_mappings[0].is_empty());
}

/// specularTexture (A), specularColorTexture (RGB, sRGB), transmissionTexture (R) and
/// anisotropyTexture (RG direction, B strength) modulate their factors point by point; a
/// transmissive material stays one where the texture is low.
#[test]
fn extension_textures_modulate_their_factors() {
    use pathsweep_core::glam::Vec2;
    use pathsweep_core::material::{bsdf_at, uniform_bsdf, SurfaceBsdf};
    let d = load("factor_textures.gltf");
    let glass = "materials[2] (\"brushed_glass\"): KHR_materials_anisotropy is not supported on transmissive materials";
    assert!(d.warnings.len() == 1 && d.warnings[0].contains(glass), "{:?}", d.warnings);
    let at = |m: usize, u: f32| bsdf_at(&d.materials[m], &d.textures, Vec2::new(u, 0.5));
    let f0 = 0.04f32;
    for (u, s, color) in [(0.25, 0.8 * 128.0 / 255.0, common::first_texel_as_colour()), (0.75, 0.8, Vec3::new(1.0, 1.0, 2.0))] {
        match at(0, u) {
            SurfaceBsdf::MetallicRoughness(m) => {
                assert!((m.specular - s).abs() < 1e-5, "u {u}: specular {}", m.specular);
                assert_vec(m.f0, color * f0, &format!("u {u}: F0"));
            }
            other => panic!("u {u}: {other:?}"),
        }
    }
    match at(3, 0.25) {
        SurfaceBsdf::Mixture(m) => assert!((m.weight - 188.0 / 255.0).abs() < 1e-5, "{}", m.weight),
        other => panic!("{other:?}"),
    }
    assert!(matches!(at(3, 0.75), SurfaceBsdf::ThinDielectric(_)));
    assert!([0, 1, 3].iter().all(|&m| uniform_bsdf(&d.materials[m]).is_none()));
    assert!(d.material_mappings[0].ends_with("(textured: specular, specularColor)"), "{}", d.material_mappings[0]);
    assert!(d.material_mappings[3].ends_with("(textured: transmission)"), "{}", d.material_mappings[3]);
    // The brushed plate: the white texel's direction (1, 1) turned by −90° is −45° from the
    // tangent, at strength 0.6; the left texel's blue 0 takes the strength to 0, leaving α 0.25
    // both ways.
    let turn = |x: f32, y: f32| Vec2::new(x, y).normalize().rotate(Vec2::from_angle(-std::f32::consts::FRAC_PI_2));
    for (u, direction, along) in [(0.75, turn(1.0, 1.0), 0.25 * 0.64 + 0.36), (0.25, turn(2.0 * 188.0 / 255.0 - 1.0, 2.0 * 64.0 / 255.0 - 1.0), 0.25)] {
        match at(1, u) {
            SurfaceBsdf::Anisotropic(a) => {
                assert!((a.direction - direction).length() < 1e-4, "u {u}: direction {} vs {direction}", a.direction);
                assert!((a.ggx.alpha_x - along).abs() < 1e-5 && (a.ggx.alpha_y - 0.25).abs() < 1e-6, "u {u}: {:?}", a.ggx);
            }
            other => panic!("u {u}: {other:?}"),
        }
    }
    assert!(matches!(at(2, 0.5), SurfaceBsdf::Dielectric(_) | SurfaceBsdf::ThinDielectric(_)), "the glass keeps an isotropic lobe");
    // The plate has no TANGENT: the importer made them for the anisotropy, the floor has none.
    let tangents = |name: &str| d.meshes[instance(&d, name).mesh].tangents.is_some();
    assert!(tangents("brushed plate") && !tangents("floor"));
}

/// A baseColorTexture with texCoord 1 reads the mesh's TEXCOORD_1 at the hit, and TEXCOORD_0
/// (with a warning) on a mesh that has no second set.
#[test]
fn textures_read_through_tex_coord_1() {
    use pathsweep_core::scene::Scene;
    let scene = Scene::build(load("tex_coord_1.gltf"), None).unwrap();
    let missing: Vec<_> = scene.warnings.iter().filter(|w| w.contains("TEXCOORD_1")).collect();
    assert!(missing.len() == 1 && missing[0].contains("mesh \"one set\" has no TEXCOORD_1, which material \"second_set\" reads"), "{:?}", scene.warnings);
    let albedo_at = |name: &str| {
        let i = scene.accel.instances.iter().position(|inst| inst.name == name).unwrap() as u32;
        // Triangle 0 has corners 0, 2, 1: TEXCOORD_0 (0.2, 0.1) here, TEXCOORD_1 (0.8, 0.1).
        let sp = scene.pose(i, 0, 0.1, 0.1, 0.0);
        assert!((sp.uv - pathsweep_core::glam::Vec2::new(0.2, 0.1)).length() < 1e-6, "{}", sp.uv);
        match &*scene.bsdf_at(&sp) {
            pathsweep_core::material::SurfaceBsdf::Lambert(l) => l.albedo,
            other => panic!("{other:?}"),
        }
    };
    assert_vec(albedo_at("two sets"), Vec3::Y, "TEXCOORD_1 reads the green texel");
    assert_vec(albedo_at("one set"), Vec3::X, "TEXCOORD_0 reads the red one");
}

/// EXT_texture_webp: a WebP image is decoded and preferred to the texture's fallback source.
#[test]
fn webp_textures_are_decoded_and_preferred() {
    let d = load("webp.gltf");
    assert!(d.warnings.is_empty(), "{:?}", d.warnings);
    let left = common::first_texel_as_colour();
    for m in &d.materials[..2] {
        for (u, want) in [(0.25, left), (0.75, Vec3::ONE)] {
            match pathsweep_core::material::bsdf_at(m, &d.textures, pathsweep_core::glam::Vec2::new(u, 0.5)) {
                pathsweep_core::material::SurfaceBsdf::Lambert(l) => assert_vec(l.albedo, want, &format!("{} at u = {u}", m.name)),
                other => panic!("{}: {other:?}", m.name),
            }
        }
    }
}

#[test]
fn punctual_lights_on_nodes() {
    let d = load("lights.gltf");
    assert_eq!(d.punctual_lights.len(), 3);
    let spot = &d.punctual_lights[0];
    assert_eq!(spot.name, "spot");
    // colour (1, 0.5, 0.25) × intensity 8 candela = W/sr 1:1.
    assert_vec(spot.intensity, Vec3::new(8.0, 4.0, 2.0), "spot intensity");
    match spot.kind {
        PunctualKind::Spot { inner_cone, outer_cone } => assert_eq!((inner_cone, outer_cone), (0.25, 0.5)),
        _ => panic!("not a spot light"),
    }
    assert_vec(spot.motion.at(0.0).transform_point3(Vec3::ZERO), Vec3::new(1.0, 2.0, 3.0), "spot position");
    // The unnamed point light takes its node's name.
    let bulb = &d.punctual_lights[1];
    assert_eq!(bulb.name, "bulb node");
    assert!(matches!(bulb.kind, PunctualKind::Point));
    assert_vec(bulb.intensity, Vec3::splat(3.0), "point intensity");
    assert_vec(bulb.motion.at(0.0).transform_point3(Vec3::ZERO), Vec3::new(0.0, 4.0, 0.0), "point position");
    assert_eq!(count_warnings(&d, "lights[0]: range is ignored (physically based inverse-square falloff)"), 1, "{:?}", d.warnings);
    // The sun: irradiance 2 W/m² (lux 1:1), down its node's −Z, which a −90° turn about X
    // points straight down.
    let sun = &d.punctual_lights[2];
    assert!(matches!(sun.kind, PunctualKind::Directional));
    assert_vec(sun.intensity, Vec3::splat(2.0), "sun irradiance");
    assert_vec(sun.motion.at(0.0).transform_vector3(-Vec3::Z), -Vec3::Y, "sun direction");
    assert_eq!(d.warnings.len(), 1, "{:?}", d.warnings);
}

#[test]
fn external_buffer_and_texture_files() {
    let d = load("external.gltf");
    assert_eq!(d.instances.len(), 1);
    assert!(d.meshes[0].uvs.is_some());
    let m = &d.materials[0];
    let base = m.base_color_texture.expect("base colour texture");
    let mr = m.metallic_roughness_texture.expect("metallic-roughness texture");
    // One image used as sRGB colour and as linear data: two decoded textures.
    assert_ne!(base.texture, mr.texture);
    assert_eq!(d.textures.len(), 2);
    let srgb = &d.textures[base.texture];
    let lin = &d.textures[mr.texture];
    assert_eq!((srgb.width, srgb.height), (2, 2));
    // Row 0 is the top row of the PNG: red, grey 128; then black, white.
    assert_eq!(srgb.texels[0], Vec4::new(1.0, 0.0, 0.0, 1.0));
    // sRGB 128/255 = 0.50196 decodes to ((0.50196 + 0.055)/1.055)^2.4 = 0.21586.
    assert!((srgb.texels[1].x - 0.215_86).abs() < 1e-4, "{:?}", srgb.texels[1]);
    assert!((lin.texels[1].x - 128.0 / 255.0).abs() < 1e-6, "{:?}", lin.texels[1]);
    assert_eq!(srgb.texels[2], Vec4::new(0.0, 0.0, 0.0, 1.0));
    assert_eq!(srgb.texels[3], Vec4::ONE);
    // Sampler: wrapS CLAMP_TO_EDGE, wrapT MIRRORED_REPEAT.
    assert_eq!((srgb.wrap_s, srgb.wrap_t), (Wrap::Clamp, Wrap::Mirror));
    // KHR_texture_transform scale 2 on the base colour: uv 0.25 reads texel 0.5.
    assert_eq!(base.transform.transform_point2(pathsweep_core::glam::Vec2::splat(0.25)), pathsweep_core::glam::Vec2::splat(0.5));
    // A texture without an image (materials[1]): ignored with a warning, never an error.
    assert_eq!(d.materials[1].base_color_texture, None);
    assert_eq!(count_warnings(&d, "textures[1]: texture has no image source"), 1, "{:?}", d.warnings);
    assert_eq!(d.warnings.len(), 1, "{:?}", d.warnings);
}

#[test]
fn binary_glb_with_a_bin_chunk() {
    let d = load("triangle.glb");
    assert_eq!(d.meshes.len(), 1);
    assert_eq!(d.meshes[0].positions, vec![Vec3::ZERO, Vec3::X, Vec3::Y]);
    assert_eq!(d.meshes[0].normals.as_deref(), Some(&[Vec3::Z; 3][..]));
    assert_vec(position(&d, "node 0", 0.0), Vec3::new(0.0, 0.0, 1.0), "translation");
    assert!(d.warnings.is_empty(), "{:?}", d.warnings);
}

#[test]
fn sparse_accessors_and_quantized_attributes() {
    let d = load("sparse_quantized.gltf");
    // Sparse on top of the base triangle: vertex 1 (1,0,0) becomes (2,0,0).
    let sparse = &d.meshes[d.instances[0].mesh];
    assert_eq!(sparse.positions, vec![Vec3::ZERO, Vec3::new(2.0, 0.0, 0.0), Vec3::Y]);
    // No bufferView: zeros, with vertex 2 set to (0,3,0) by the sparse values.
    let zeros = &d.meshes[d.instances[1].mesh];
    assert_eq!(zeros.positions, vec![Vec3::ZERO, Vec3::ZERO, Vec3::new(0.0, 3.0, 0.0)]);
    // SHORT positions (0,0,0), (4,0,0), (0,0,4) in 8-byte elements, node scale 0.25.
    let q = &d.meshes[d.instances[2].mesh];
    assert_eq!(q.positions, vec![Vec3::ZERO, Vec3::new(4.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 4.0)]);
    let m = d.instances[2].motion.at(0.0);
    assert_vec(m.transform_point3(q.positions[2]), Vec3::Z, "dequantized by the node scale");
    // Normalized UNSIGNED_BYTE texture coordinates: c / 255.
    let uv = q.uvs.as_ref().unwrap();
    assert_eq!(uv[1].to_array(), [1.0, 0.0]);
    assert_eq!(uv[2].to_array(), [0.0, 1.0]);
    // KHR_mesh_quantization is required and read: no warning.
    assert!(d.warnings.is_empty(), "{:?}", d.warnings);
}

#[test]
fn texture_transforms_offset_turn_and_scale_the_texture_coordinates() {
    use pathsweep_core::glam::Vec2;
    use pathsweep_core::material::{bsdf_at, SurfaceBsdf};
    let d = load("texture_transform.gltf");
    let albedo = |name: &str, u: f32, v: f32| {
        let m = d.materials.iter().find(|m| m.name == name).unwrap_or_else(|| panic!("no material {name}"));
        match bsdf_at(m, &d.textures, Vec2::new(u, v)) {
            SurfaceBsdf::Lambert(l) => l.albedo,
            other => panic!("{name}: not Lambertian: {other:?}"),
        }
    };
    // The texels, top row first: red, green / blue, white; read at their centres.
    let (red, green, blue, white) = (Vec3::X, Vec3::Y, Vec3::Z, Vec3::ONE);
    let cases = [
        // uv + (0.5, 0).
        ("offset", (0.25, 0.25), green),
        ("offset", (0.25, 0.75), white),
        // (u, v) -> (v, 1 - u): the rows (cos, sin), (-sin, cos) at 90 degrees, then the offset.
        ("quarter_turn", (0.25, 0.25), blue),
        ("quarter_turn", (0.75, 0.25), red),
        ("quarter_turn", (0.75, 0.75), green),
        // uv / 2.
        ("scale", (1.5, 0.5), green),
        ("scale", (0.5, 1.5), blue),
        ("bad_rotation", (0.75, 0.75), white),
    ];
    for (name, (u, v), want) in cases {
        assert_vec(albedo(name, u, v), want, &format!("{name} at ({u}, {v})"));
    }
    // A malformed rotation leaves the texture as it is.
    let bad = d.materials.iter().find(|m| m.name == "bad_rotation").unwrap();
    assert_eq!(bad.normal_texture.map(|t| t.transform), Some(pathsweep_core::glam::Affine2::IDENTITY));
    // The texCoord override is kept: the texture reads TEXCOORD_1 (tested on a mesh in
    // `textures_read_through_tex_coord_1`).
    let tex_coord = d.materials.iter().find(|m| m.name == "tex_coord").unwrap();
    assert_eq!(tex_coord.base_color_texture.map(|t| t.tex_coord), Some(1));
    assert_eq!(count_warnings(&d, "TEXCOORD"), 0, "{:?}", d.warnings);
    assert_eq!(count_warnings(&d, "rotation \"quarter\" is not a finite number"), 1, "{:?}", d.warnings);
    assert_eq!(count_warnings(&d, "KHR_texture_transform"), 1, "only the malformed one is warned about: {:?}", d.warnings);
}

#[test]
fn morph_targets_take_the_nodes_or_the_meshs_weights() {
    let d = load("morph.gltf");
    // Three weightings, three meshes; each node's instance uses its own.
    assert_eq!(d.meshes.len(), 3, "{:?}", d.meshes.iter().map(|m| &m.name).collect::<Vec<_>>());
    let mesh_of = |node: &str| &d.meshes[instance(&d, node).mesh];
    // (node, weights in effect): corner 0 rises by w0, corner 2 moves by 2 w1 along +Z, and
    // the normals are (0, 1, 0) + w0 (1, 0, 0), normalised.
    for (node, w0, w1) in [("default", 0.5f32, 0.25f32), ("override", 1.0, 0.0), ("short", 2.0, 0.0)] {
        let m = mesh_of(node);
        assert_vec(m.positions[0], Vec3::new(-1.0, w0, -1.0), &format!("{node}: corner 0"));
        assert_vec(m.positions[1], Vec3::new(1.0, 0.0, -1.0), &format!("{node}: corner 1"));
        assert_vec(m.positions[2], Vec3::new(1.0, 0.0, 1.0 + 2.0 * w1), &format!("{node}: corner 2"));
        let n = m.normals.as_ref().unwrap();
        assert_vec(n[3], Vec3::new(w0, 1.0, 0.0).normalize(), &format!("{node}: normal"));
    }
    assert_eq!(count_warnings(&d, "nodes[2]"), 1, "{:?}", d.warnings);
    assert!(d.warnings.iter().any(|w| w.contains("nodes[2]") && w.contains("has 1 morph target weights, but meshes[0] has 2 targets")), "{:?}", d.warnings);
    assert_eq!(d.warnings.len(), 1, "{:?}", d.warnings);
}

#[test]
fn gpu_instances_are_placed_by_their_node_and_their_own_transforms() {
    let d = load("gpu_instancing.gltf");
    // Vertex (1, 0, 0) of each instance: the node's translation (LINEAR (0, 0, -2) → (1, 0, -2)
    // over 1 s) after the instance's own TRS.
    let corner = |name: &str, t: f64| instance(&d, name).motion.at(t).transform_point3(Vec3::X);
    for (name, at_0) in [("forest (instance 0)", Vec3::new(1.0, 0.0, -2.0)), ("forest (instance 1)", Vec3::new(2.0, 1.0, -2.0)), ("forest (instance 2)", Vec3::new(2.0, 3.0, -2.0))] {
        assert_vec(corner(name, 0.0), at_0, name);
        assert_vec(corner(name, 1.0), at_0 + Vec3::X, name);
    }
    // The fourth has a zero scale: left out, with one warning.
    assert_eq!(d.instances.len(), 3);
    assert_eq!(d.meshes.len(), 1, "the instances share one mesh");
    assert_eq!(count_warnings(&d, "nodes[0]: 1 of its 4 EXT_mesh_gpu_instancing instances have a singular world transform"), 1, "{:?}", d.warnings);
    assert_eq!(d.warnings.len(), 1, "{:?}", d.warnings);
}

#[test]
fn hidden_nodes_hide_their_meshes_and_lights_but_not_their_cameras() {
    let d = load("node_visibility.gltf");
    let names: Vec<&str> = d.instances.iter().map(|i| i.name.as_str()).collect();
    assert_eq!(names, ["plain", "explicit"], "a hidden node hides its whole subtree, whatever the children say");
    assert!(d.punctual_lights.is_empty(), "the bulb under the hidden node gives no light");
    assert_eq!(d.cameras.len(), 1, "visibility does not affect cameras");
    assert!(d.warnings.is_empty(), "{:?}", d.warnings);
}
