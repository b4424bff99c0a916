//! Instances and lights that come and go (KHR_node_visibility animated through
//! KHR_animation_pointer; `Instance::visibility`): while hidden they are not there for any ray,
//! light sample or re-posed path, and a shutter that is open across a switch sees the time
//! average. The scene is the repo's static Cornell box at 1 frame per second, with a blocker
//! under its light or the light itself shown until 0.5 s and hidden from then on.

use crate::common;

use pathsweep_core::animation::{Motion, Visibility};
use pathsweep_core::camera::Camera;
use pathsweep_core::geometry::accel::Instance;
use pathsweep_core::geometry::TriangleMesh;
use pathsweep_core::integrator::path_eval::{eval_path, NoPath};
use pathsweep_core::math::{max_component, Affine3A, Vec3};
use pathsweep_core::render::{render_frame, render_frame_light_traced, sample_pixel_paths, FrameResult, RenderSettings};
use pathsweep_core::scene::gltf_import::load_gltf;
use pathsweep_core::scene::{Scene, SceneDesc};
use pathsweep_core::time::TimeDomain;

const SIZE: u32 = 24;

fn cornell() -> SceneDesc {
    load_gltf(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/cornell_static.gltf")).unwrap()
}

/// Shown until 0.5 s, hidden from then on.
fn until_half_a_second() -> Visibility {
    Visibility::from_keys(&[0.0, 0.5], &[true, false])
}

/// The Cornell box with a white square just under its light, facing down, and the visibility
/// `blocker` gives it (None: always there).
fn with_blocker(blocker: Option<Visibility>) -> Scene {
    let mut desc = cornell();
    let h = 0.5;
    let square = TriangleMesh::new(
        "blocker",
        vec![Vec3::new(-h, 0.9, -h), Vec3::new(h, 0.9, -h), Vec3::new(h, 0.9, h), Vec3::new(-h, 0.9, h)],
        vec![[0, 1, 2], [0, 2, 3]],
    );
    desc.meshes.push(square);
    let white = common::instance(&desc, "floor").material;
    let mut instance = Instance::new("blocker", desc.meshes.len() - 1, white, Motion::fixed(Affine3A::IDENTITY));
    instance.visibility = blocker;
    desc.instances.push(instance);
    Scene::build(desc, None).unwrap()
}

/// The Cornell box whose light comes and goes as `light` says.
fn with_light(light: Visibility) -> Scene {
    let mut desc = cornell();
    desc.instances.iter_mut().find(|i| i.name == "light").expect("the Cornell box has a light").visibility = Some(light);
    Scene::build(desc, None).unwrap()
}

fn settings(spp_start: u32, spp: u32, shutter: f64, seed: u64) -> RenderSettings {
    RenderSettings { width: SIZE, height: SIZE, spp_start, spp_count: spp, max_depth: 6, seed, nee: true, time: TimeDomain::new(1.0, shutter) }
}

/// The image's mean (all channels) per sample.
fn mean(r: &FrameResult, spp: u32) -> f64 {
    r.film.sums.iter().sum::<f64>() / (r.film.sums.len() as f64 * spp as f64)
}

/// The image mean of frame 0 and its standard error, from `passes` independent passes.
fn mean_and_error(scene: &Scene, passes: u32, spp: u32, shutter: f64) -> (f64, f64) {
    let means: Vec<f64> = (0..passes).map(|k| mean(&render_frame(scene, 0, &settings(k * spp, spp, shutter, 11)), spp)).collect();
    common::mean_and_standard_error(&means)
}

#[test]
fn a_hidden_blocker_is_not_there_and_a_shown_one_is() {
    let blinking = with_blocker(Some(until_half_a_second()));
    let plain = Scene::build(cornell(), None).unwrap();
    let standing = with_blocker(None);
    let s = settings(0, 8, 0.0, 5);
    // At 1 s the blocker is hidden: the same image as without it, bit for bit.
    assert_eq!(render_frame(&blinking, 1, &s).film.sums, render_frame(&plain, 1, &s).film.sums);
    // At 0 s it is there: the image of a blocker that always is (up to the rounding of the
    // instanced route against the flattened one), far darker than the open box.
    let (shown, always) = (mean(&render_frame(&blinking, 0, &s), 8), mean(&render_frame(&standing, 0, &s), 8));
    assert!((shown - always).abs() < 1e-3 * always, "the shown blocker gives {shown}, a static one {always}");
    let open = mean(&render_frame(&plain, 0, &s), 8);
    assert!(shown < 0.7 * open, "the blocker darkens the box: {shown} against {open}");
}

#[test]
fn a_shutter_open_across_the_switch_sees_the_time_average() {
    let scene = with_blocker(Some(until_half_a_second()));
    // Instants on either side of the switch, then a shutter over [0, 1): shown half the time.
    let (shown, se_shown) = mean_and_error(&scene, 8, 8, 0.0);
    let hidden_scene = Scene::build(cornell(), None).unwrap();
    let (hidden, se_hidden) = mean_and_error(&hidden_scene, 8, 8, 0.0);
    let (blurred, se_blurred) = mean_and_error(&scene, 16, 8, 1.0);
    let want = 0.5 * (shown + hidden);
    let se = (se_blurred.powi(2) + 0.25 * (se_shown.powi(2) + se_hidden.powi(2))).sqrt();
    assert!((blurred - want).abs() < 4.0 * se, "blurred {blurred}, want {want} ± {se}");
    // Tight enough to tell a blocker there a quarter or three quarters of the time.
    assert!(0.25 * (hidden - shown) > 8.0 * se, "shown {shown}, hidden {hidden}, se {se}");
}

#[test]
fn a_hidden_light_gives_no_light_to_either_method() {
    let scene = with_light(until_half_a_second());
    let plain = Scene::build(cornell(), None).unwrap();
    let s = settings(0, 4, 0.0, 7);
    for (method, render) in [("pt", render_frame as fn(&Scene, u32, &RenderSettings) -> FrameResult), ("lt", render_frame_light_traced)] {
        let dark = render(&scene, 1, &s);
        assert!(dark.film.sums.iter().all(|&v| v == 0.0), "{method}: the hidden light still lights the box");
        let (lit, open) = (mean(&render(&scene, 0, &s), 4), mean(&render(&plain, 0, &s), 4));
        assert!(open > 0.0 && (lit - open).abs() < 1e-3 * open, "{method}: the shown light gives {lit}, a static one {open}");
    }
}

#[test]
fn paths_through_a_surface_that_is_hidden_at_another_time_are_absent_then() {
    let scene = with_light(until_half_a_second());
    let s = settings(0, 4, 0.0, 3);
    let camera: Camera = scene.camera.with_resolution(SIZE, SIZE);
    let mut on_the_light = 0;
    for (x, y) in (0..SIZE).step_by(3).flat_map(|x| (0..SIZE).step_by(3).map(move |y| (x, y))) {
        for r in sample_pixel_paths(&scene, &camera, 0, x, y, &s) {
            let last = r.vertices.last().unwrap();
            if max_component(r.estimate) <= 0.0 || last.surface.is_none() {
                continue;
            }
            assert!(eval_path(&scene, &camera, &r.vertices, 0.25).is_ok(), "a {} path while the light is there", r.signature());
            assert_eq!(eval_path(&scene, &camera, &r.vertices, 0.75).map(|c| c.f), Err(NoPath::Absent), "a {} path once the light is gone", r.signature());
            on_the_light += 1;
        }
    }
    assert!(on_the_light >= 100, "only {on_the_light} paths ended on the light");
}
