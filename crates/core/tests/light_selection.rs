//! Light selection follows the animation: a light that is hidden or dimmed for a while gets
//! the share of the samples that its emission then earns, not the share of its peak, and the
//! densities that MIS and light tracing use are those of the sample's time. A light that grows
//! from nothing is weighed by its size at each time. The scene is the
//! repo's static Cornell box at 1 frame per second with a second ceiling light beside the first.

use crate::common;

use pathsweep_core::animation::{Interpolation, KeyedColor, Motion, NodeGraph, NodeMotion, Track, Visibility};
use pathsweep_core::geometry::accel::Instance;
use pathsweep_core::math::{Affine3A, Vec3};
use pathsweep_core::render::{render_frame, render_frame_light_traced, FrameResult, RenderSettings};
use pathsweep_core::scene::gltf_import::load_gltf;
use pathsweep_core::scene::{Scene, SceneDesc};
use pathsweep_core::time::TimeDomain;

const SIZE: u32 = 16;

fn cornell() -> SceneDesc {
    load_gltf(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/cornell_static.gltf")).unwrap()
}

/// The Cornell box with a copy of its light beside the first, coming and going as `shown`
/// says, its emission scaled over time by `scale` (None: fixed); without the glass sphere when
/// `glass` is false (light tracing cannot see through it).
fn with_second_light(shown: Option<Visibility>, scale: Option<Track<f32>>, glass: bool) -> Scene {
    with_second_light_sized(shown, scale, glass, None)
}

/// The same, with the second light's size scaled about its centre over time by `size`.
fn with_second_light_sized(shown: Option<Visibility>, scale: Option<Track<f32>>, glass: bool, size: Option<Track<Vec3>>) -> Scene {
    let mut desc = cornell();
    if !glass {
        desc.instances.retain(|i| i.name != "glass_sphere");
    }
    let first = common::instance(&desc, "light").clone();
    let mut material = desc.materials[first.material].clone();
    material.name = "second light".into();
    if scale.is_some() {
        material.emission_keys = Some(Box::new(KeyedColor { scale_keys: scale, ..KeyedColor::constant(material.emission) }));
    }
    desc.materials.push(material);
    let offset = Vec3::new(0.55, -0.002, 0.4);
    let beside = match size {
        None => Motion::fixed(Affine3A::from_translation(offset)),
        Some(scale) => {
            let centre = desc.meshes[first.mesh].bounds().center();
            let mut nodes = NodeGraph::default();
            let placed = nodes.add(NodeMotion::fixed("placed", Affine3A::from_translation(centre + offset)), None);
            let grown = nodes.add(NodeMotion { scale: Some(scale), ..NodeMotion::fixed("grown", Affine3A::IDENTITY) }, Some(placed));
            let centred = nodes.add(NodeMotion::fixed("centred", Affine3A::from_translation(-centre)), Some(grown));
            Motion::from_graph(&nodes, centred)
        }
    };
    let mut second = Instance::new("second_light", first.mesh, desc.materials.len() - 1, beside);
    second.visibility = shown;
    desc.instances.push(second);
    Scene::build(desc, None).unwrap()
}

fn settings(spp_start: u32, spp: u32, shutter: f64, nee: bool) -> RenderSettings {
    RenderSettings { width: SIZE, height: SIZE, spp_start, spp_count: spp, max_depth: 5, seed: 3, nee, time: TimeDomain::new(1.0, shutter) }
}

/// The image's mean (all channels) per sample.
fn mean(r: &FrameResult, spp: u32) -> f64 {
    r.film.sums.iter().sum::<f64>() / (r.film.sums.len() as f64 * spp as f64)
}

type Renderer = fn(&Scene, u32, &RenderSettings) -> FrameResult;

/// The mean of frame 0 with its shutter open over the whole second, and its standard error,
/// from `passes` independent passes.
fn time_average(scene: &Scene, render: Renderer, passes: u32, spp: u32, nee: bool) -> (f64, f64) {
    let means: Vec<f64> = (0..passes).map(|k| mean(&render(scene, 0, &settings(k * spp, spp, 1.0, nee)), spp)).collect();
    common::mean_and_standard_error(&means)
}

/// Path tracing with NEE, BSDF sampling alone and light tracing give the same time average
/// of frame 0 with its shutter open over the whole second (z < 4), to within 1 %.
fn assert_the_estimators_agree(scene: &Scene) {
    let (nee, e_nee) = time_average(scene, render_frame, 16, 64, true);
    let (bsdf, e_bsdf) = time_average(scene, render_frame, 16, 256, false);
    let (lt, e_lt) = time_average(scene, render_frame_light_traced, 16, 64, true);
    for (what, other, e_other) in [("BSDF sampling alone", bsdf, e_bsdf), ("light tracing", lt, e_lt)] {
        let z = (nee - other) / (e_nee * e_nee + e_other * e_other).sqrt();
        assert!(z.abs() < 4.0, "path tracing with NEE {nee} ± {e_nee}, {what} {other} ± {e_other}: z = {z}");
    }
    assert!(e_nee < 0.01 * nee, "tight enough: {nee} ± {e_nee}");
}

#[test]
fn while_a_light_is_hidden_the_others_get_all_of_its_samples() {
    let mut scene = with_second_light(Some(Visibility::from_keys(&[0.0, 0.5], &[true, false])), None, true);
    assert!(scene.lights.selection_bins() >= 2, "the selection changes when the light goes");
    let plain = Scene::build(cornell(), None).unwrap();
    let s = settings(0, 4, 0.0, true);
    // At 1 s the second light is gone: light sampling must give every sample to the first, as
    // in the box that has only it, so the images are the same bit for bit, for both methods,
    // whether the instant is rendered frozen or through the animated scene's time bins.
    // Chosen by its peak power, the hidden light would take half of the samples and waste them.
    for freeze in [true, false] {
        scene.freeze = freeze;
        for (method, render) in [("pt", render_frame as Renderer), ("lt", render_frame_light_traced)] {
            assert_eq!(render(&scene, 1, &s).film.sums, render(&plain, 1, &s).film.sums, "{method}, frozen: {freeze}");
            // At 0 s it shines.
            let (both, one) = (mean(&render(&scene, 0, &s), 4), mean(&render(&plain, 0, &s), 4));
            assert!(both > 1.5 * one, "{method}: two lights give {both}, one {one}");
        }
    }
}

#[test]
fn a_light_fading_in_is_weighed_by_its_emission_at_each_time() {
    let fade_in = Track { interpolation: Interpolation::Linear, times: vec![0.0, 1.0], values: vec![0.0, 1.0] };
    let scene = with_second_light(None, Some(fade_in), false);
    let pmf = |t: f64| scene.lights.selection_pmf(1, t);
    // The two lights are alike once the second has faded in; until then its share follows its
    // emission t, bounded over bins of at most 1/253 s: t / (1 + t) and a little more.
    assert_eq!(pmf(-1.0), 0.0);
    for t in [0.0, 0.25, 0.5, 0.9, 0.99] {
        let share = t / (1.0 + t);
        assert!(pmf(t) as f64 >= share - 1e-6 && (pmf(t) as f64) < share + 0.01, "at {t} s: {} against an emission share of {share}", pmf(t));
    }
    assert_eq!(pmf(1.5), 0.5);
    // With the shutter open over the whole fade every sample has its own time. The densities
    // MIS weighs with must be those of that time: weighing a hit on the second light by its
    // selection at 0 s (almost none) would count its light twice, once by each strategy.
    // Light tracing, which starts only from what the selection gives it, must agree too.
    assert_the_estimators_agree(&scene);
}

#[test]
fn a_light_that_grows_from_nothing_is_weighed_by_its_size_at_each_time() {
    // Scaled about its centre from 0 at 0 s to 1 at 1 s: its area grows as t². Weighed by its
    // area at 0 s it would never be chosen, so light tracing would never start from it and
    // next-event estimation would leave it to BSDF sampling.
    let grow = Track { interpolation: Interpolation::Linear, times: vec![0.0, 1.0], values: vec![Vec3::ZERO, Vec3::ONE] };
    let scene = with_second_light_sized(None, None, false, Some(grow));
    let pmf = |t: f64| scene.lights.selection_pmf(1, t);
    assert_eq!(pmf(-1.0), 0.0);
    assert_eq!(pmf(1.5), 0.5);
    for t in [0.1, 0.25, 0.5, 0.9] {
        let share = t * t / (1.0 + t * t);
        assert!(pmf(t) as f64 >= share * (1.0 - 1e-4) && (pmf(t) as f64) < share + 0.1, "at {t} s: {} against an area share of {share}", pmf(t));
    }
    // The three estimators agree with the shutter open over the growth.
    // The second light is a third of the first's time-averaged power: missing it is ~25 %
    // of the image, far outside their errors.
    assert_the_estimators_agree(&scene);
}
