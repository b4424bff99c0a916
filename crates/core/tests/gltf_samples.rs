//! glTF import of the third-party sample files in shared/assets/gltf-samples: every file loads,
//! with the warnings its unsupported features call for, and animated nodes are where the spec
//! puts them. Expected values are worked out by hand from the keyframes listed in the samples'
//! README.

use pathsweep_core::camera::Lens;
use pathsweep_core::glam::{Quat, Vec2, Vec3};
use pathsweep_core::scene::gltf_import::load_gltf;
use pathsweep_core::scene::SceneDesc;

const SAMPLES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/assets/gltf-samples");

fn sample(name: &str) -> String {
    format!("{SAMPLES}/{name}")
}

fn load(name: &str) -> SceneDesc {
    let path = sample(name);
    match load_gltf(&path) {
        Ok(d) => d,
        Err(e) => panic!("{name} does not load: {e}"),
    }
}

fn instance<'a>(d: &'a SceneDesc, name: &str) -> &'a pathsweep_core::geometry::accel::Instance {
    d.instances
        .iter()
        .find(|i| i.name == name)
        .unwrap_or_else(|| panic!("no instance {name}: {:?}", d.instances.iter().map(|i| &i.name).collect::<Vec<_>>()))
}

fn assert_vec(got: Vec3, want: Vec3, what: &str) {
    assert!((got - want).length() < 1e-4, "{what}: got {got:?}, want {want:?}");
}

/// The same rotation (q and -q), within float tolerance.
fn assert_rot(got: Quat, want: Quat, what: &str) {
    assert!(got.dot(want).abs() > 1.0 - 1e-5, "{what}: got {got:?}, want {want:?}");
}

fn has_warning(d: &SceneDesc, element: &str, text: &str) -> bool {
    d.warnings.iter().any(|w| w.contains(element) && w.contains(text))
}

#[test]
fn every_sample_loads_and_warnings_start_with_the_file() {
    for name in [
        "AnimatedTriangle.gltf",
        "Box.gltf",
        "BoxAnimated.gltf",
        "Cameras.gltf",
        "RiggedSimple.gltf",
        "SimpleMorph.gltf",
        "SimpleSkin.gltf",
        "validator_KHR_lights_punctual_node_valid.gltf",
        "validator_KHR_lights_punctual_spot_light_valid.gltf",
        "validator_KHR_materials_emissive_strength_valid.gltf",
        "validator_KHR_materials_ior_valid.gltf",
        "validator_KHR_materials_transmission_valid.gltf",
    ] {
        let d = load(name);
        let path = sample(name);
        assert_eq!(d.source, path);
        for w in &d.warnings {
            assert!(w.starts_with(&format!("{path}: ")), "{w}");
            assert!(!w.contains('\n'), "{w}");
        }
        assert_eq!(d.material_mappings.len(), d.materials.len(), "{name}");
        for inst in &d.instances {
            assert!(inst.mesh < d.meshes.len() && inst.material < d.materials.len(), "{name}: {}", inst.name);
        }
    }
}

#[test]
fn files_without_unsupported_features_load_without_warnings() {
    for name in [
        "AnimatedTriangle.gltf",
        "Box.gltf",
        "BoxAnimated.gltf",
        "RiggedSimple.gltf",
        "SimpleMorph.gltf",
        "SimpleSkin.gltf",
        "validator_KHR_materials_emissive_strength_valid.gltf",
    ] {
        let d = load(name);
        assert!(d.warnings.is_empty(), "{name}: {:?}", d.warnings);
    }
}

#[test]
fn box_animated_channels_share_one_clock() {
    let d = load("BoxAnimated.gltf");
    // Channels of different lengths: rotation of node 2 over 1.25-2.5 s, translation of node 0
    // over 0-3.708 s. One clock: the duration is the longer one.
    assert!((d.duration - 3.70833).abs() < 1e-4, "{}", d.duration);
    assert_eq!(d.channels.len(), 2);
    let rot = d.channels.iter().find(|c| c.path == "rotation").unwrap();
    assert_eq!((rot.node.as_str(), rot.keys, rot.interpolation.as_str()), ("node 2", 2, "LINEAR"));
    assert!((rot.start - 1.25).abs() < 1e-6 && (rot.end - 2.5).abs() < 1e-6);
    let tr = d.channels.iter().find(|c| c.path == "translation").unwrap();
    assert_eq!((tr.node.as_str(), tr.keys), ("node 0", 4));

    // Scene nodes [3, 0]: node 3 (outer box) is static; node 0 -> node 1 -> node 2 (inner box).
    assert_eq!(d.instances.len(), 2);
    assert_eq!(d.meshes.len(), 2);
    let outer = instance(&d, "node 3");
    assert!(!outer.motion.is_animated());
    let inner = instance(&d, "node 2");
    assert!(inner.motion.is_animated());
    assert_eq!(d.materials[inner.material].name, "inner");
    assert!((d.materials[inner.material].metallic - 0.0).abs() < 1e-6);

    // Node 0's translation keys: t=0 (0,0,0), 1.25 (0,2.52,0), 2.5 (0,2.52,0), 3.70833 (0,0,0).
    // Node 2's rotation keys: t=1.25 (-0,-0,-0,-1) (identity), t=2.5 (1,0,0,4.49e-11) (180 deg
    // about X). The static rotations (-0,-0,-0,-1) of nodes 0 and 2 are the identity.
    let world = |t: f64| inner.motion.at(t);
    let cases: [(f64, f32, Quat); 7] = [
        // Before the first translation key is impossible (it is at 0); before the first rotation
        // key (1.25 s) the rotation is clamped to the identity.
        (0.0, 0.0, Quat::IDENTITY),
        (0.625, 1.26, Quat::IDENTITY),
        (1.25, 2.52, Quat::IDENTITY),
        // Halfway between the rotation keys: dot(q0, q1) = -4.49e-11 < 0, so the shortest arc
        // negates q1 to (-1,0,0,0): the midpoint (q0 + (-q1))/|..| = -(0.7071,0,0,0.7071), i.e.
        // +90 degrees about X.
        (1.875, 2.52, Quat::from_rotation_x(std::f32::consts::FRAC_PI_2)),
        // 3.0 s: y = 2.52 * (1 - (3 - 2.5) / (3.70833 - 2.5)) = 2.52 * 0.58621 = 1.47724; the
        // rotation is clamped to its last key (180 deg about X).
        (3.0, 1.47724, Quat::from_rotation_x(std::f32::consts::PI)),
        (3.70833, 0.0, Quat::from_rotation_x(std::f32::consts::PI)),
        // After the last key of every channel: clamped.
        (10.0, 0.0, Quat::from_rotation_x(std::f32::consts::PI)),
    ];
    for (t, y, q) in cases {
        let m = world(t);
        let (_, r, tr) = m.to_scale_rotation_translation();
        assert_vec(tr, Vec3::new(0.0, y, 0.0), &format!("translation at {t}"));
        assert_rot(r, q, &format!("rotation at {t}"));
    }
    // At 1.875 s a point on +Y turns to +Z (+90 degrees about X, not -90).
    let p = world(1.875).transform_point3(Vec3::Y) - Vec3::new(0.0, 2.52, 0.0);
    assert_vec(p, Vec3::Z, "+Y at 1.875 s");
}

#[test]
fn animated_triangle_keeps_turning_the_same_way() {
    let d = load("AnimatedTriangle.gltf");
    assert_eq!(d.instances.len(), 1);
    // No material in the file: the glTF default material (metallic 1, roughness 1, base 1).
    let m = &d.materials[d.instances[0].material];
    assert_eq!((m.metallic, m.roughness, m.base_color), (1.0, 1.0, Vec3::ONE));
    assert!((d.duration - 1.0).abs() < 1e-6);
    let motion = &d.instances[0].motion;
    // Keys every 0.25 s: 0, 90, 180, 270, 360 degrees about Z. At t the angle is 360 t degrees,
    // including t = 0.875 (315 degrees), where the last key pair has a negative dot product.
    for (t, deg) in [(0.0, 0.0f32), (0.125, 45.0), (0.375, 135.0), (0.625, 225.0), (0.875, 315.0), (1.0, 360.0), (2.0, 360.0)] {
        let x = motion.at(t).transform_vector3(Vec3::X);
        let a = deg.to_radians();
        assert_vec(x, Vec3::new(a.cos(), a.sin(), 0.0), &format!("+X at {t} s"));
    }
}

#[test]
fn cameras_sample() {
    let d = load("Cameras.gltf");
    // A perspective camera and an orthographic one (xmag = ymag = 1), both at (0.5, 0.5, 3)
    // looking down −Z; neither is named.
    assert_eq!(d.cameras.len(), 2, "{:?}", d.cameras.iter().map(|c| &c.name).collect::<Vec<_>>());
    for (c, name, lens) in [(&d.cameras[0], "camera 0", Lens::Perspective { yfov: 0.7 }), (&d.cameras[1], "camera 1", Lens::Orthographic { ymag: 1.0 })] {
        assert_eq!((c.name.as_str(), c.lens, c.aspect), (name, lens, Some(1.0)));
        assert!(!c.motion.is_animated());
        assert_vec(c.motion.at(0.0).transform_point3(Vec3::ZERO), Vec3::new(0.5, 0.5, 3.0), "camera position");
        assert_vec(c.motion.at(0.0).transform_vector3(-Vec3::Z), -Vec3::Z, "camera view direction");
    }
    assert!(d.warnings.is_empty(), "{:?}", d.warnings);
    // The quad, rotated by (-0.383, 0, 0, 0.92375) (-45 degrees about X).
    assert_eq!(d.instances.len(), 1);
    assert_eq!(d.meshes[0].triangle_count(), 2);
    assert!(d.meshes[0].normals.is_none());
    // Asking for a camera that is not there names the ones there are.
    let e = pathsweep_core::scene::Scene::build(d.clone(), Some("ortho")).err().expect("no camera \"ortho\"");
    assert_eq!(e.element, "camera \"ortho\"");
    assert_eq!(e.message, "no such camera (the file has: camera 0, camera 1)");
    // The orthographic camera sees the quad (1 × 1, from (0, 0) to (1, 1) before its −45° turn
    // about X) in parallel rays: straight down −Z from every point of its 2 × 2 film plane.
    let scene = pathsweep_core::scene::Scene::build(d, Some("camera 1")).unwrap();
    let camera = scene.camera.with_resolution(8, 8);
    assert!(camera.is_orthographic());
    let corner = camera.generate_ray(Vec2::new(0.0, 0.0), 0.0);
    assert_vec(corner.o, Vec3::new(-0.5, 1.5, 3.0), "top-left corner of the film plane");
    assert_vec(corner.d, -Vec3::Z, "orthographic rays are parallel");
    let centre = camera.generate_ray(Vec2::new(4.0, 4.0), 0.0);
    let hit = scene.intersect(&centre).expect("the quad is in front of the camera");
    assert_eq!(hit.instance, 0);
}

#[test]
fn box_matrix_turns_z_up_into_y_up() {
    let d = load("Box.gltf");
    assert_eq!(d.instances.len(), 1);
    assert_eq!(d.meshes.len(), 1);
    let mesh = &d.meshes[0];
    assert_eq!((mesh.positions.len(), mesh.triangle_count()), (24, 12));
    assert!(mesh.normals.is_some());
    let inst = &d.instances[0];
    assert_eq!(inst.name, "node 1");
    let m = inst.motion.at(0.0);
    // Root matrix columns (1,0,0), (0,0,-1), (0,1,0): +Y goes to -Z, +Z goes to +Y.
    assert_vec(m.transform_vector3(Vec3::Y), -Vec3::Z, "+Y");
    assert_vec(m.transform_vector3(Vec3::Z), Vec3::Y, "+Z");
    // World bounds: the unit cube stays the unit cube.
    let b = mesh.bounds().transformed(&m);
    assert_vec(b.min, Vec3::splat(-0.5), "min");
    assert_vec(b.max, Vec3::splat(0.5), "max");
    // A vertex with object z = +0.5 ends up at world y = +0.5.
    let v = *mesh.positions.iter().find(|p| p.z > 0.4).unwrap();
    assert!((m.transform_point3(v).y - 0.5).abs() < 1e-6);
    let mat = &d.materials[inst.material];
    assert_vec(mat.base_color, Vec3::new(0.8, 0.0, 0.0), "base colour");
    assert_eq!((mat.metallic, mat.roughness), (1.0, 1.0));
    assert!(!mat.double_sided);
}

/// The world positions of an instance's vertices at time t (its deformation, then its motion).
fn posed(d: &SceneDesc, t: f64) -> Vec<Vec3> {
    let inst = &d.instances[0];
    let pose = inst.deformation.as_ref().expect("the instance deforms").pose(&d.meshes[inst.mesh], t);
    pose.positions.iter().map(|&p| inst.motion.at(t).transform_point3(p)).collect()
}

#[test]
fn simple_skin_bends_where_its_joint_turns() {
    let d = load("SimpleSkin.gltf");
    assert!(d.warnings.is_empty(), "{:?}", d.warnings);
    assert_eq!(d.instances.len(), 1);
    assert!((d.duration - 5.5).abs() < 1e-5);
    // A 1 × 2 strip, rows y = 0, 0.5, .. 2 at x = ±0.5; joint 1 at (0, 1, 0) (unanimated),
    // joint 2 its child, turning about z; both inverse bind matrices move (0, 1, 0) to the
    // origin. Row 0 is all joint 1, row 4 all joint 2, rows between 0.75/0.25 .. 0.25/0.75.
    let rest = posed(&d, 0.0);
    assert_eq!(rest, d.meshes[0].positions, "the rotation starts at the identity");
    // At 1 s the key is (0, 0, 0.707, 0.707): 90° about (0, 1, 0), so what joint 2 carries goes
    // (x, y) ↦ (1 − y, x + 1): (−0.5, 2) ↦ (−1, 0.5), (0.5, 2) ↦ (−1, 1.5).
    let at_1 = posed(&d, 1.0);
    assert_vec(at_1[8], Vec3::new(-1.0, 0.5, 0.0), "vertex 8 at 1 s");
    assert_vec(at_1[9], Vec3::new(-1.0, 1.5, 0.0), "vertex 9 at 1 s");
    // (−0.5, 1) half on each: 0.5 (−0.5, 1) + 0.5 (0, 0.5).
    assert_vec(at_1[4], Vec3::new(-0.25, 0.75, 0.0), "vertex 4 at 1 s");
    assert_vec(at_1[0], Vec3::new(-0.5, 0.0, 0.0), "vertex 0 stays");
    // At 0.25 s the slerp is halfway to the key at 0.5 s, (0, 0, 0.383, 0.924) as the file
    // rounds it: a turn of 2 atan2(0.383, 0.924) = 45.03°, so 22.51° now.
    let (s, c) = 0.383f32.atan2(0.924).sin_cos();
    assert_vec(posed(&d, 0.25)[9], Vec3::new(0.5 * c - s, 1.0 + 0.5 * s + c, 0.0), "vertex 9 at 0.25 s");
    // At 4 s the keys go the other way: −90° at 4 .. 4.5 s.
    assert_vec(posed(&d, 4.0)[8], Vec3::new(1.0, 1.5, 0.0), "vertex 8 at 4 s");
}

#[test]
fn rigged_simple_moves_what_its_animated_bone_carries_rigidly() {
    let d = load("RiggedSimple.gltf");
    assert!(d.warnings.is_empty(), "{:?}", d.warnings);
    assert_eq!(d.channels.len(), 3);
    assert!(d.channels.iter().all(|c| c.node == "Bone.001" && c.keys == 50));
    let skin = d.instances[0].deformation.as_ref().unwrap().skin().unwrap();
    // The vertices fully on "Bone" (unanimated) stay put; those fully on "Bone.001" (its
    // scale keys are all 1) move as one rigid body: their distances do not change.
    let on = |joint: u32| -> Vec<usize> {
        (0..d.meshes[0].positions.len())
            .filter(|&v| {
                let i = &skin.influences[skin.starts[v] as usize..skin.starts[v + 1] as usize];
                i.len() == 1 && i[0].0 == joint
            })
            .collect()
    };
    let (still, carried) = (on(0), on(1));
    assert_eq!((still.len(), carried.len()), (64, 64));
    let (start, bent) = (posed(&d, 0.0), posed(&d, 1.0));
    for &v in &still {
        assert_vec(bent[v], start[v], &format!("vertex {v} on the still bone"));
    }
    let mut moved = 0.0f32;
    for (k, &a) in carried.iter().enumerate() {
        moved = moved.max((bent[a] - start[a]).length());
        for &b in &carried[k + 1..] {
            let (d0, d1) = ((start[a] - start[b]).length(), (bent[a] - bent[b]).length());
            assert!((d0 - d1).abs() < 1e-4 * d0.max(1.0), "vertices {a} and {b}: {d0} at 0 s, {d1} at 1 s");
        }
    }
    assert!(moved > 0.5, "the carried end moves (by {moved})");
}

#[test]
fn simple_morph_follows_its_weight_keys() {
    // SimpleMorph has no `scene` property and one scene: scene 0 is used.
    let d = load("SimpleMorph.gltf");
    assert!(d.warnings.is_empty(), "{:?}", d.warnings);
    assert_eq!(d.instances.len(), 1);
    // A triangle (0, 0, 0), (1, 0, 0), (0.5, 0.5, 0); its two targets move the apex by
    // (−1, 1, 0) and (1, 1, 0). The mesh keeps the base shape (the weights channel, not the
    // default weights 0.5, 0.5, decides).
    let p = &d.meshes[0].positions;
    assert_vec(p[2], Vec3::new(0.5, 0.5, 0.0), "the apex of the base mesh");
    // Weight keys at 0, 1, 2, 3, 4 s: (0, 0), (0, 1), (1, 1), (1, 0), (0, 0).
    for (t, apex) in [(0.0, (0.5, 0.5)), (0.5, (1.0, 1.0)), (1.0, (1.5, 1.5)), (2.0, (0.5, 2.5)), (3.0, (-0.5, 1.5)), (3.75, (0.25, 0.75)), (4.0, (0.5, 0.5))] {
        let v = posed(&d, t);
        assert_vec(v[2], Vec3::new(apex.0, apex.1, 0.0), &format!("apex at {t} s"));
        assert_vec(v[0], Vec3::ZERO, "vertex 0");
    }
    // The weights channel is listed and sets the duration.
    assert_eq!(d.channels.len(), 1);
    assert_eq!(d.channels[0].path, "weights");
    assert!((d.duration - 4.0).abs() < 1e-6);
    assert!(!d.instances[0].motion.is_animated());
}

#[test]
fn emissive_strength_validator_file() {
    let d = load("validator_KHR_materials_emissive_strength_valid.gltf");
    assert_eq!(d.materials.len(), 3);
    assert!(d.instances.is_empty() && d.meshes.is_empty());
    // emissiveFactor × emissiveStrength: 2, an empty object (1) and 0.
    assert_vec(d.materials[0].emission, Vec3::new(2.0, 0.0, 0.0), "strength 2");
    assert_vec(d.materials[1].emission, Vec3::new(0.0, 1.0, 0.0), "empty extension");
    assert_vec(d.materials[2].emission, Vec3::ZERO, "strength 0");
    assert!(!d.materials[2].is_emissive());
}

#[test]
fn ior_validator_file() {
    let d = load("validator_KHR_materials_ior_valid.gltf");
    assert_eq!(d.materials.len(), 3);
    assert_eq!(d.materials[0].ior, 2.0);
    assert_eq!(d.materials[1].ior, 1.5);
    // ior 0 is valid for the validator; it is not supported and falls back to 1.5 with a warning.
    assert_eq!(d.materials[2].ior, 1.5);
    assert!(has_warning(&d, "materials[2]", "ior 0"), "{:?}", d.warnings);
    assert_eq!(d.warnings.len(), 1, "{:?}", d.warnings);
}

#[test]
fn transmission_validator_file_with_an_empty_texture() {
    let d = load("validator_KHR_materials_transmission_valid.gltf");
    assert_eq!(d.materials.len(), 1);
    assert_eq!(d.materials[0].transmission, 0.5);
    assert!(d.textures.is_empty());
    // The texture has no image: warned about and ignored, the factor stays.
    assert!(has_warning(&d, "materials[0]", "has no image source (used as KHR_materials_transmission transmissionTexture"), "{:?}", d.warnings);
    assert!(d.materials[0].transmission_texture.is_none());
}

#[test]
fn lights_punctual_validator_files() {
    // A point light with every default, on a node, no scene: the root nodes are used.
    let d = load("validator_KHR_lights_punctual_node_valid.gltf");
    assert_eq!(d.punctual_lights.len(), 1);
    let l = &d.punctual_lights[0];
    assert!(matches!(l.kind, pathsweep_core::scene::PunctualKind::Point));
    assert_eq!(l.name, "light 0");
    assert_vec(l.intensity, Vec3::ONE, "colour 1 × intensity 1");
    assert_vec(l.motion.at(0.0).transform_point3(Vec3::ZERO), Vec3::ZERO, "position");
    assert!(d.warnings.is_empty(), "{:?}", d.warnings);
    // A spot light that no node uses: nothing is placed, nothing fails.
    let d = load("validator_KHR_lights_punctual_spot_light_valid.gltf");
    assert!(d.punctual_lights.is_empty());
    assert!(d.instances.is_empty());
}
