//! KHR_animation_pointer (tests/data/gltf/animation_pointer.gltf, written by make_files.py
//! there): channels that animate a node, a camera's zoom, a spot light's colour, intensity
//! and cone, and a material's emission. Every expected number is worked out by hand from the keys in make_files.py.

use crate::common;

use pathsweep_core::glam::{Vec2, Vec3};
use pathsweep_core::scene::{Scene, SceneDesc};

use common::{instance, load_test_file};

fn load() -> SceneDesc {
    load_test_file("animation_pointer.gltf")
}

fn close(got: f32, want: f32, what: &str) {
    assert!((got - want).abs() < 1e-5 * want.abs().max(1.0), "{what}: got {got}, want {want}");
}

#[test]
fn pointer_channels_are_read_and_the_others_named_in_one_warning_each() {
    let d = load();
    // The node's translation runs LINEAR from 0 to (4, 0, 0) over 2 s.
    let p = instance(&d, "mover").motion.at(0.5).transform_point3(Vec3::ZERO);
    assert!((p - Vec3::new(1.0, 0.0, 0.0)).length() < 1e-6, "{p:?}");
    let listed: Vec<(String, String, String)> = d.channels.iter().map(|c| (c.target.clone(), c.node.clone(), c.path.clone())).collect();
    let want = [
        ("node", "mover", "translation"),
        ("camera", "zoom", "perspective/yfov"),
        ("camera", "plan", "orthographic/ymag"),
        ("light", "spot", "intensity"),
        ("light", "spot", "color"),
        ("light", "spot", "spot/outerConeAngle"),
        ("material", "glow", "extensions/KHR_materials_emissive_strength/emissiveStrength"),
        ("material", "glow", "emissiveFactor"),
        ("material", "plain", "pbrMetallicRoughness/baseColorFactor"),
        ("material", "plain", "pbrMetallicRoughness/roughnessFactor"),
    ];
    assert_eq!(listed, want.map(|(a, b, c)| (a.to_string(), b.to_string(), c.to_string())).to_vec());
    // The znear channel is not read, but its keys (to 3 s) are part of the animation.
    assert_eq!(d.duration, 3.0);
    for (channel, pointer) in [(6, "/materials/0/normalTexture/scale"), (7, "/cameras/0/perspective/znear")] {
        let about: Vec<&String> = d.warnings.iter().filter(|w| w.contains(pointer)).collect();
        assert_eq!(about.len(), 1, "{:?}", d.warnings);
        assert!(about[0].contains(&format!("animations[0].channels[{channel}]")) && about[0].contains("ignored"), "{}", about[0]);
    }
    assert_eq!(d.warnings.len(), 2, "{:?}", d.warnings);
}

#[test]
fn an_animated_field_of_view_zooms_the_camera_and_its_importance() {
    let mut scene = Scene::build(load(), Some("zoom")).unwrap();
    scene.set_resolution(8, 8);
    let camera = &scene.camera;
    // yfov: CUBICSPLINE from 0.4 to 0.8 over 2 s (0.6 at 1 s); the file's static 0.3 is unused.
    for (t, yfov) in [(0.0, 0.4f32), (1.0, 0.6), (2.0, 0.8), (5.0, 0.8)] {
        let h = (0.5 * yfov).tan();
        let corner = camera.generate_ray(Vec2::ZERO, t);
        let want = Vec3::new(-h, h, -1.0).normalize();
        assert!((corner.d - want).length() < 1e-5, "t = {t}: {:?}, want {want:?}", corner.d);
        // The film position comes back, and a pixel's importance integrates to one at t.
        let film = Vec2::new(2.3, 6.6);
        let ray = camera.generate_ray(film, t);
        let seen = camera.project(ray.at(3.0), t).unwrap();
        assert!((seen.film - film).length() < 1e-3, "t = {t}: {:?}", seen.film);
        close(camera.pixel_area(t), 4.0 * h * h / 64.0, "pixel area");
        close(seen.importance * camera.pixel_area(t) * seen.cos_theta.powi(4), 1.0, "W_e");
    }
}

#[test]
fn an_animated_orthographic_height_widens_the_view() {
    let mut scene = Scene::build(load(), Some("plan")).unwrap();
    scene.set_resolution(8, 8);
    // ymag LINEAR from 1 to 3 over 1 s: 2 at 0.5 s; rays start on the film plane at z = 5.
    for (t, ymag) in [(0.0, 1.0f32), (0.5, 2.0), (1.0, 3.0)] {
        let corner = scene.camera.generate_ray(Vec2::ZERO, t);
        assert!((corner.o - Vec3::new(-ymag, ymag, 5.0)).length() < 1e-5, "t = {t}: {:?}", corner.o);
        close(scene.camera.pixel_area(t), 4.0 * ymag * ymag / 64.0, "pixel area");
    }
}

#[test]
fn a_spot_lights_colour_intensity_and_cone_follow_their_keys() {
    let scene = Scene::build(load(), None).unwrap();
    let spot = scene.lights.lights.iter().find_map(|l| match l {
        pathsweep_core::light::Light::Punctual(p) => Some(p),
        _ => None,
    });
    let spot = spot.expect("the spot light");
    // 2 units below the light, on its axis: intensity (LINEAR 10 → 30 over 1 s) × colour
    // (STEP: white, then (1, 0.5, 0) from 1 s) / 4.
    for (t, want) in [(0.25, Vec3::splat(3.75)), (0.5, Vec3::splat(5.0)), (1.5, Vec3::new(7.5, 3.75, 0.0))] {
        let s = spot.sample(Vec3::ZERO, t).unwrap();
        assert!((s.radiance - want).length() < 1e-5, "t = {t}: {:?}, want {want:?}", s.radiance);
    }
    // 0.5 rad off the axis: outside the cone at first (outer angle 0.4), inside it at 1 s
    // (LINEAR 0.4 → 0.8 over 2 s: 0.6), where the falloff is ((cos 0.5 − cos 0.6) / (cos 0.2 − cos 0.6))².
    let off_axis = Vec3::new(2.0 * 0.5f32.tan(), 0.0, 0.0);
    assert!(spot.sample(off_axis, 0.0).is_none());
    let s = spot.sample(off_axis, 1.0).unwrap();
    let falloff = ((0.5f32.cos() - 0.6f32.cos()) / (0.2f32.cos() - 0.6f32.cos())).powi(2);
    let d2 = off_axis.length_squared() + 4.0;
    close(s.radiance.x, 30.0 * falloff / d2, "off-axis radiance");
}

#[test]
fn an_emissive_materials_strength_and_factor_follow_their_keys() {
    let scene = Scene::build(load(), None).unwrap();
    // The lamp emits nothing at t = 0 (strength key 0) but is a light: its keys rise later.
    let area = scene.lights.lights.iter().find_map(|l| match l {
        pathsweep_core::light::Light::Area(a) => Some(a),
        _ => None,
    });
    let area = area.expect("the lamp is an area light");
    // strength LINEAR 0 → 4 over 1 s; factor STEP white, then (0, 1, 0) from 1 s; the static
    // factor (1, 0.5, 0.25) and strength 2 are not used.
    for (t, want) in [(0.0, Vec3::ZERO), (0.5, Vec3::splat(2.0)), (1.0, Vec3::new(0.0, 4.0, 0.0)), (2.0, Vec3::new(0.0, 4.0, 0.0))] {
        assert!((area.radiance_at(t) - want).length() < 1e-6, "t = {t}: {:?}", area.radiance_at(t));
    }
    // What a ray that meets the lamp's front at t sees.
    for (t, want) in [(0.25, Vec3::splat(1.0)), (1.5, Vec3::new(0.0, 4.0, 0.0))] {
        let sp = scene.pose(area.instance, 0, 0.2, 0.2, t);
        let seen = area.emitted(&sp, Vec3::Z, &scene.textures);
        assert!((seen - want).length() < 1e-6, "t = {t}: {seen:?}");
    }
}

#[test]
fn a_materials_base_colour_and_roughness_follow_their_keys() {
    let d = load();
    let plain = d.materials.iter().find(|m| m.name == "plain").unwrap();
    // baseColorFactor LINEAR white → red and roughnessFactor LINEAR 1 → 0 over 1 s; an animated
    // roughness stays above MIN_ANIMATED_ROUGHNESS, so the lobe is GGX at every time.
    for (t, colour, roughness) in [(0.0, Vec3::ONE, 1.0), (0.5, Vec3::new(1.0, 0.5, 0.5), 0.5), (1.0, Vec3::X, pathsweep_core::material::MIN_ANIMATED_ROUGHNESS)] {
        let at = plain.at_time(t);
        assert!((at.base_color - colour).length() < 1e-6, "t = {t}: {:?}", at.base_color);
        close(at.roughness, roughness, "roughness");
    }
    assert_eq!(plain.at_time(2.0).metallic, 1.0, "metallic is not animated");
    let scene = Scene::build(load(), None).unwrap();
    assert!(scene.info.materials.iter().any(|(name, text)| name == "plain" && text.contains("animated (shown at t = 0)")), "{:?}", scene.info.materials);
}

#[test]
fn animated_visibility_shows_and_hides_a_subtree_and_its_light() {
    let d = load_test_file("node_visibility_animated.gltf");
    let shown = |name: &str, t: f64| instance(&d, name).shown_at(t);
    let times = [0.0, 0.25, 0.5, 0.99, 1.0, 1.49, 1.5, 1.99, 2.0, 3.0];
    let when = |name: &str| -> Vec<bool> { times.iter().map(|&t| shown(name, t)).collect() };
    // Shown, hidden over [1, 2), shown again; a child without keys of its own follows.
    let blinking = [true, true, true, true, false, false, false, false, true, true];
    assert_eq!(when("blinker"), blinking);
    assert_eq!(when("follower"), blinking);
    // Its own keys hide it until 1.5 s, its parent's over [1, 2): there from 2 s.
    assert_eq!(when("late"), [false, false, false, false, false, false, false, false, true, true]);
    // Hidden in the file, shown by its (float, LINEAR) keys from 0.5 s.
    assert_eq!(when("dormant"), [false, false, true, true, true, true, true, true, true, true]);
    assert!(instance(&d, "always").visibility.is_none(), "a node that never changes carries no visibility");
    // The bulb under the blinker shines only while it is shown.
    let bulb = d.punctual_lights.iter().find(|l| l.name == "bulb").expect("the bulb is kept");
    let keys = bulb.keys.as_ref().expect("a light that comes and goes has keys");
    for (&t, &on) in times.iter().zip(&blinking) {
        let intensity = keys.intensity.at(t).x;
        assert_eq!(intensity, if on { 2.0 } else { 0.0 }, "the bulb's intensity at {t} s");
    }
    let listed: Vec<(&str, &str, &str)> = d.channels.iter().map(|c| (c.target.as_str(), c.node.as_str(), c.path.as_str())).collect();
    let visible = "extensions/KHR_node_visibility/visible";
    assert_eq!(listed, [("node", "blinker", visible), ("node", "late", visible), ("node", "dormant", visible)]);
    assert_eq!(d.duration, 2.0);
    assert_eq!(d.warnings.len(), 2, "{:?}", d.warnings);
    assert!(d.warnings.iter().any(|w| w.contains("animations[0].samplers[2]: output (accessors[") && w.contains("is FLOAT, but a boolean is animated with UNSIGNED_BYTE values")), "{:?}", d.warnings);
    assert!(d.warnings.iter().any(|w| w.contains("animations[0].samplers[2]: animates a boolean with LINEAR interpolation")), "{:?}", d.warnings);

    // Rays pass through the instances that are hidden at their time: a ray down the stack of
    // triangles (dormant nearest, then late, follower, blinker, always) meets the follower
    // until the dormant one shows up at 0.5 s.
    let scene = Scene::build(d, None).unwrap();
    for &t in &times {
        let ray = pathsweep_core::geometry::Ray::new(Vec3::new(0.2, 0.2, 5.0), -Vec3::Z, t);
        let hit = scene.accel.intersect(&ray).expect("\"always\" is always there");
        let want = if t < 0.5 { "follower" } else { "dormant" };
        assert_eq!(scene.accel.instances[hit.instance as usize].name, want, "the first triangle shown at {t} s");
        // A shadow ray that ends between the dormant and the late triangle: blocked only
        // while the dormant one is there.
        let mut segment = ray;
        segment.t_max = 4.75;
        assert_eq!(scene.accel.occluded(&segment), t >= 0.5, "a shadow segment through the dormant triangle at {t} s");
    }
}
