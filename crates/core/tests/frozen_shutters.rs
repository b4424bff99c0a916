//! A frame renders the scene with what rests while its shutter is open frozen
//! (`Scene::frozen`): for an instant everything but deforming meshes, for an open shutter the
//! objects, materials, lights and camera whose keys hold during it. Frozen instances are
//! flattened, keyed materials and lights made plain, the camera fixed. It must be the same
//! image as the animated scene gives, from the same random numbers: equal up to the rounding
//! of the flattened route against the instanced one, and statistically equal where light
//! selection differs (frozen lights are weighed by their power then, animated ones by a bound
//! over a time bin).

use crate::common;

use pathsweep_core::animation::{Interpolation, Motion, NodeGraph, NodeMotion, Track, Visibility};
use pathsweep_core::geometry::accel::Instance;
use pathsweep_core::geometry::mesh::TriangleMesh;
use pathsweep_core::math::{Affine3A, Vec3};
use pathsweep_core::render::{render_frame, render_frame_light_traced, FrameResult, RenderSettings};
use pathsweep_core::scene::gltf_import::load_gltf;
use pathsweep_core::scene::{Scene, SceneDesc};
use pathsweep_core::time::TimeDomain;

const SIZE: u32 = 24;
const FPS: f64 = 24.0;

fn repo_scene(name: &str) -> SceneDesc {
    load_gltf(&format!("{}/../../scenes/{name}.gltf", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

fn settings(spp_start: u32, spp: u32, shutter: f64) -> RenderSettings {
    RenderSettings { width: SIZE, height: SIZE, spp_start, spp_count: spp, max_depth: 6, seed: 9, nee: true, time: TimeDomain::new(FPS, shutter) }
}

type Renderer = fn(&Scene, u32, &RenderSettings) -> FrameResult;

/// Per-pass image means of `frame`, frozen or not.
fn pass_means(scene: &mut Scene, render: Renderer, frame: u32, shutter: f64, freeze: bool, passes: u32, spp: u32) -> Vec<f64> {
    scene.freeze = freeze;
    let pixels = (SIZE * SIZE * 3) as f64;
    (0..passes).map(|k| render(scene, frame, &settings(k * spp, spp, shutter)).film.sums.iter().sum::<f64>() / (pixels * spp as f64)).collect()
}

/// Asserts that frozen and animated renders of `frame` agree: the same random numbers in both,
/// so the pass-by-pass differences are far smaller than either pass's noise (zero where nothing
/// took another route) and average to zero within their own spread.
fn assert_frozen_agrees(name: &str, scene: &mut Scene, frame: u32, shutter: f64) {
    for (method, render) in [("pt", render_frame as Renderer), ("lt", render_frame_light_traced)] {
        let (passes, spp) = (8, 4);
        let animated = pass_means(scene, render, frame, shutter, false, passes, spp);
        let still = pass_means(scene, render, frame, shutter, true, passes, spp);
        let differences: Vec<f64> = animated.iter().zip(&still).map(|(a, b)| a - b).collect();
        let (d, e_d) = common::mean_and_standard_error(&differences);
        let (mean, e) = common::mean_and_standard_error(&animated);
        assert!(d.abs() <= 4.0 * e_d + 1e-6 * mean.abs(), "{name} {method}, shutter {shutter}: animated {mean} ± {e}, frozen {d} ± {e_d} away");
    }
}

#[test]
fn frozen_instants_render_what_the_animated_scene_renders() {
    // The repo's animated scenes, mid-animation: moving objects, cameras, lights and, in the
    // test files, skins, morphs, fades, blinking nodes and keyed lights.
    let mut scenes: Vec<(String, SceneDesc)> = ["cornell", "room", "chess", "basement"].iter().map(|n| (n.to_string(), repo_scene(n))).collect();
    for file in ["animation_pointer.gltf", "fading.gltf", "gpu_instancing.gltf", "hierarchy.gltf", "interpolation.gltf"] {
        scenes.push((file.to_string(), common::load_test_file(file)));
    }
    // The moving Cornell box with its tall block gone from 0.5 s (frames from 0.8 s).
    let mut blinking = repo_scene("cornell");
    blinking.instances.iter_mut().find(|i| i.name == "tall_block").unwrap().visibility = Some(Visibility::from_keys(&[0.0, 0.5], &[true, false]));
    scenes.push(("cornell without its block".to_string(), blinking));
    for (name, desc) in scenes {
        let mut scene = Scene::build(desc, None).unwrap();
        assert!(scene.is_animated(), "{name} is animated");
        let frame = (0.4 * scene.duration as f64 * FPS) as u32;
        let t = frame as f64 / FPS;
        let frozen = scene.frozen_over(t, t).unwrap_or_else(|| panic!("{name}: nothing to freeze"));
        assert_eq!(
            (frozen.accel.instances.len(), frozen.materials.len(), frozen.lights.lights.len()),
            (scene.accel.instances.len(), scene.materials.len(), scene.lights.lights.len()),
            "{name}: every instance and material keeps its index, and here every light too"
        );
        assert!(!frozen.materials.iter().any(|m| m.is_animated()) && frozen.lights.selection_bins() == 1, "{name}: nothing keyed is left");
        assert_frozen_agrees(&name, &mut scene, frame, 0.0);
    }
}

#[test]
fn what_rests_during_an_open_shutter_is_frozen_for_it() {
    // The chess pieces move one after another: while one moves, the others rest, and so, in
    // the test files, do lights and materials between their keys.
    let chess = Scene::build(repo_scene("chess"), None).unwrap();
    let resting = |scene: &Scene, a: f64, b: f64| scene.accel.instances.iter().filter(|i| i.motion.is_animated() && i.motion.constant_over(a, b)).count();
    let shutter = 0.5;
    let frames: Vec<u32> = (0..(chess.duration as f64 * FPS) as u32).filter(|&k| {
        let a = k as f64 / FPS;
        let r = resting(&chess, a, a + shutter / FPS);
        r > 0 && r < chess.accel.instances.iter().filter(|i| i.motion.is_animated()).count()
    }).collect();
    assert!(!frames.is_empty(), "some frames have moving and resting pieces");
    let mut chess = chess;
    let frame = frames[frames.len() / 2];
    let open = frame as f64 / FPS;
    let frozen = chess.frozen(open, open + shutter / FPS).expect("the resting pieces freeze");
    let moving = |s: &Scene| s.accel.instances.iter().filter(|i| i.motion.is_animated()).count();
    assert_eq!(moving(&frozen), moving(&chess) - resting(&chess, open, open + shutter / FPS), "the moving ones stay animated");
    assert_frozen_agrees("chess", &mut chess, frame, shutter);
    // At 1.5 s the test files' materials have reached their last keys; in animation_pointer.gltf
    // the spot light's cone, the zoom and "mover" still change (to 2 s).
    for file in ["animation_pointer.gltf", "fading.gltf"] {
        let mut scene = Scene::build(common::load_test_file(file), None).unwrap();
        let (frame, open) = ((1.5 * FPS) as u32, 1.5);
        let frozen = scene.frozen(open, open + shutter / FPS).expect("the materials freeze");
        assert!(scene.materials.iter().any(|m| m.is_animated()) && !frozen.materials.iter().any(|m| m.is_animated()), "{file}");
        if file == "animation_pointer.gltf" {
            assert!(frozen.punctual_lights.iter().any(|l| l.keys.is_some()) && moving(&frozen) == 1, "what still changes stays animated");
        }
        assert_frozen_agrees(file, &mut scene, frame, shutter);
    }
}

#[test]
fn where_light_selection_is_the_same_the_images_are_the_same() {
    // The Cornell box's glass sphere and camera move, its light does not: at frame 0 the
    // frozen box is the static one, bit for bit, and at later frames the frozen and animated
    // images agree pixel by pixel but for the rounding of the two routes.
    let mut moving = Scene::build(repo_scene("cornell"), None).unwrap();
    let still = Scene::build(repo_scene("cornell_static"), None).unwrap();
    let s = settings(0, 4, 0.0);
    assert_eq!(render_frame(&moving, 0, &s).film.sums, render_frame(&still, 0, &s).film.sums);
    let frozen = render_frame(&moving, 30, &s).film.sums;
    moving.freeze = false;
    let animated = render_frame(&moving, 30, &s).film.sums;
    let total: f64 = animated.iter().sum();
    let differ = frozen.iter().zip(&animated).filter(|(a, b)| (*a - *b).abs() > 1e-4 * b.abs().max(1e-3)).count();
    let moved: f64 = frozen.iter().zip(&animated).map(|(a, b)| (a - b).abs()).sum();
    assert!(differ * 50 <= frozen.len() && moved < 0.02 * total, "{differ} of {} values differ, by {moved} of {total} in all", frozen.len());
    assert_ne!(frozen, render_frame(&still, 0, &s).film.sums, "frame 30 is not frame 0");
}

#[test]
fn a_shutter_over_which_everything_moves_is_not_frozen_and_the_last_instant_is_kept() {
    // The Cornell box's sphere and camera move all the time and nothing else is animated.
    let mut scene = Scene::build(repo_scene("cornell"), None).unwrap();
    let blurred = settings(0, 2, 0.5);
    assert!(scene.frozen(0.5, 0.5 + 0.5 / FPS).is_none());
    let frozen_setting = render_frame(&scene, 12, &blurred).film.sums;
    scene.freeze = false;
    assert_eq!(frozen_setting, render_frame(&scene, 12, &blurred).film.sums, "a shutter open over motion samples the animation");
    let (a, b) = (scene.frozen(0.5, 0.5).unwrap(), scene.frozen(0.5, 0.5).unwrap());
    assert!(std::sync::Arc::ptr_eq(&a, &b), "the passes of one frame share one frozen scene");
    let c = scene.frozen(0.75, 0.75).unwrap();
    assert!(!std::sync::Arc::ptr_eq(&a, &c));
    scene.set_environment(None);
    assert!(!std::sync::Arc::ptr_eq(&c, &scene.frozen(0.75, 0.75).unwrap()), "a changed scene freezes anew");
    let still = Scene::build(repo_scene("cornell_static"), None).unwrap();
    assert!(!still.is_animated() && still.frozen(0.5, 0.5).is_none(), "a static scene has nothing to freeze");
    // A scene with many static triangles keeps its static BVH: only what rests is flattened
    // anew, into a BVH of its own.
    let mut huge = SceneDesc { meshes: vec![common::inward_sphere(2.0, 260, 512), common::inward_sphere(0.2, 8, 16)], materials: vec![common::lambert_emitter(0.5, 1.0)], ..SceneDesc::default() };
    huge.instances.push(Instance::new("wall", 0, 0, Motion::fixed(Affine3A::IDENTITY)));
    let sliding = scene.accel.instances.iter().find(|i| i.name == "glass_sphere").unwrap().motion.clone();
    huge.instances.push(Instance::new("ball", 1, 0, sliding.clone()));
    let huge_scene = Scene::build(huge.clone(), None).unwrap();
    let frozen = huge_scene.frozen(0.5, 0.5).expect("the ball freezes");
    assert!(frozen.accel.shares_static_bvh(&huge_scene.accel), "the wall's 266 000 triangles are not flattened again");
    // Unless what rests is too large itself.
    huge.meshes[1] = common::inward_sphere(0.2, 260, 512);
    let huge = Scene::build(huge, None).unwrap();
    assert!(huge.is_animated() && huge.frozen(0.5, 0.5).is_none(), "a 266 000-triangle ball is not flattened for every frame");
    // Deforming meshes deform at the ray's time either way; frozen, this file's (more than two)
    // are bounded by their pose then rather than over the whole animation, and the hits and the
    // image stay the same, bit for bit.
    let mut deforming = Scene::build(common::load_test_file("deforming.gltf"), None).unwrap();
    let frozen = deforming.frozen(0.5, 0.5).expect("the boxes are tightened");
    let deformed = |s: &Scene| s.accel.instances.iter().filter(|i| i.deformation.is_some()).count();
    assert!(deformed(&frozen) == deformed(&deforming) && deformed(&deforming) > 2);
    let instant = settings(0, 2, 0.0);
    let tightened = render_frame(&deforming, 12, &instant).film.sums;
    deforming.freeze = false;
    assert_eq!(tightened, render_frame(&deforming, 12, &instant).film.sums);
}

/// The Cornell box with a rug of `triangles` triangles on its floor, and `extra` more glass
/// spheres moving as the first does, each shifted along x.
fn cornell_with(rug_triangles: u32, extra_spheres: usize) -> SceneDesc {
    let mut desc = repo_scene("cornell");
    let n = ((rug_triangles / 2) as f32).sqrt().ceil() as u32;
    let corner = |i: u32, j: u32| Vec3::new(-0.9 + 1.8 * i as f32 / n as f32, -0.995, -0.9 + 1.8 * j as f32 / n as f32);
    let positions = (0..=n).flat_map(|j| (0..=n).map(move |i| corner(i, j))).collect();
    let at = |i: u32, j: u32| j * (n + 1) + i;
    // Counter-clockwise seen from above (+y).
    let indices = (0..n).flat_map(|j| (0..n).flat_map(move |i| [[at(i, j), at(i, j + 1), at(i + 1, j)], [at(i + 1, j), at(i, j + 1), at(i + 1, j + 1)]])).collect();
    desc.meshes.push(TriangleMesh::new("rug", positions, indices));
    let floor = common::instance(&desc, "floor").material;
    desc.instances.push(Instance::new("rug", desc.meshes.len() - 1, floor, Motion::fixed(Affine3A::IDENTITY)));
    let sphere = common::instance(&desc, "glass_sphere").clone();
    for k in 0..extra_spheres {
        // Across the box in 2 s, each at its own height and depth.
        let (y, z) = (-0.5 + 0.4 * k as f32, -0.4 + 0.3 * k as f32);
        let path = Track { interpolation: Interpolation::Linear, times: vec![0.0, 2.0], values: vec![Vec3::new(-0.7, y, z), Vec3::new(0.7, y, z)] };
        let mut nodes = NodeGraph::default();
        let node = nodes.add(NodeMotion { translation: Some(path), ..NodeMotion::fixed("path", Affine3A::from_scale(Vec3::splat(0.5))) }, None);
        desc.instances.push(Instance { name: format!("sphere {k}"), motion: Motion::from_graph(&nodes, node), ..sphere.clone() });
    }
    desc
}

#[test]
fn a_big_static_scene_freezes_without_flattening_its_static_triangles_again() {
    // 300 000 static triangles: the glass sphere frozen at frame 30 gets a BVH of its own,
    // and the image is what the animated scene renders.
    let mut scene = Scene::build(cornell_with(300_000, 0), None).unwrap();
    let t = 30.0 / FPS;
    let frozen = scene.frozen(t, t).expect("the sphere and camera freeze");
    assert!(frozen.accel.shares_static_bvh(&scene.accel));
    assert_frozen_agrees("cornell with a rug", &mut scene, 30, 0.0);
    // With a small static part the two are flattened together.
    let small = Scene::build(cornell_with(2_000, 0), None).unwrap();
    assert!(!small.frozen(t, t).unwrap().accel.shares_static_bvh(&small.accel));
}

#[test]
fn moving_instances_are_bounded_over_the_shutter_alone() {
    // Four glass spheres move all the time: with the shutter open nothing rests, but their
    // boxes swept over the frame's shutter are far smaller than over the animation. The hits
    // are the same, so the images are too, bit for bit.
    let mut scene = Scene::build(cornell_with(0, 3), None).unwrap();
    let (frame, shutter) = (20, 0.5);
    let open = frame as f64 / FPS;
    let frozen = scene.frozen(open, open + shutter / FPS).expect("the boxes are tightened");
    assert_eq!(frozen.accel.instances.iter().filter(|i| i.motion.is_animated()).count(), 4, "all of them still move");
    let blurred = settings(0, 4, shutter);
    let tightened = render_frame(&scene, frame, &blurred).film.sums;
    scene.freeze = false;
    assert_eq!(tightened, render_frame(&scene, frame, &blurred).film.sums);
}
