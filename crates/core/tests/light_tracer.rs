//! Light tracing against path tracing: the two estimate the same pixels (notes §1.3's camera
//! importance is what makes a light path's deposit a pixel value), so their images must agree
//! within their statistical error wherever the camera does not look at a delta surface. Each
//! image is the mean of independent runs, whose spread gives the standard error of every block
//! of pixels.

use crate::common;

use pathsweep_core::animation::{Interpolation, Motion, NodeGraph, NodeMotion, Track};
use pathsweep_core::camera::Lens;
use pathsweep_core::geometry::accel::Instance;
use pathsweep_core::geometry::TriangleMesh;
use pathsweep_core::light::environment::Environment;
use pathsweep_core::material::{Bsdf, MaterialDesc};
use pathsweep_core::math::{Affine3A, Quat, Rgb, Vec3};
use pathsweep_core::render::{render_frame, render_frame_light_traced, FrameResult, RenderSettings};
use pathsweep_core::scene::gltf_import::load_gltf;
use pathsweep_core::scene::{CameraDesc, PunctualKind, PunctualLightDesc, Scene, SceneDesc};
use pathsweep_core::time::TimeDomain;

const SIZE: u32 = 24;
const BLOCK: u32 = 4;
const RUNS: u64 = 32;

/// Per run, the mean luminance-weighted RGB of each BLOCK × BLOCK block of pixels.
fn block_means(r: &FrameResult, spp: u32) -> Vec<f64> {
    let blocks = SIZE / BLOCK;
    let mut out = vec![0.0; (blocks * blocks) as usize];
    for y in 0..SIZE {
        for x in 0..SIZE {
            let i = ((y * SIZE + x) * 3) as usize;
            let lum = 0.2126 * r.film.sums[i] + 0.7152 * r.film.sums[i + 1] + 0.0722 * r.film.sums[i + 2];
            out[((y / BLOCK) * blocks + x / BLOCK) as usize] += lum / (spp * BLOCK * BLOCK) as f64;
        }
    }
    out
}

/// The mean and standard error over runs of each block.
fn statistics(runs: &[Vec<f64>]) -> Vec<(f64, f64)> {
    let n = runs.len() as f64;
    (0..runs[0].len())
        .map(|b| {
            let mean = runs.iter().map(|r| r[b]).sum::<f64>() / n;
            let var = runs.iter().map(|r| (r[b] - mean).powi(2)).sum::<f64>() / (n - 1.0);
            (mean, (var / n).sqrt())
        })
        .collect()
}

/// Renders `scene` both ways and checks every block and the whole image; returns the largest |z|.
fn compare(label: &str, scene: &Scene, max_depth: u32, shutter: f64) -> f64 {
    compare_blocks(label, scene, max_depth, shutter, &[true; ((SIZE / BLOCK) * (SIZE / BLOCK)) as usize], (16, 16))
}

/// `compare` on the blocks marked in `compared` (the image mean over them too), with the
/// samples per pixel of each run of each method.
fn compare_blocks(label: &str, scene: &Scene, max_depth: u32, shutter: f64, compared: &[bool], (pt_spp, lt_spp): (u32, u32)) -> f64 {
    let settings = |spp: u32, seed: u64| RenderSettings { width: SIZE, height: SIZE, spp_start: 0, spp_count: spp, max_depth, seed, nee: true, time: TimeDomain::new(24.0, shutter) };
    let pt: Vec<Vec<f64>> = (0..RUNS).map(|k| block_means(&render_frame(scene, 3, &settings(pt_spp, 100 + k)), pt_spp)).collect();
    let lt: Vec<Vec<f64>> = (0..RUNS).map(|k| block_means(&render_frame_light_traced(scene, 3, &settings(lt_spp, 200 + k)), lt_spp)).collect();
    let (pt, lt) = (statistics(&pt), statistics(&lt));
    let mut worst = 0.0f64;
    let keep = |s: Vec<(f64, f64)>| s.into_iter().zip(compared).filter(|(_, &c)| c).map(|(v, _)| v).collect::<Vec<_>>();
    let (pt, lt) = (keep(pt), keep(lt));
    assert!(pt.len() >= 4, "{label}: only {} blocks to compare", pt.len());
    for (b, ((m_pt, se_pt), (m_lt, se_lt))) in pt.iter().zip(&lt).enumerate() {
        let se = (se_pt * se_pt + se_lt * se_lt).sqrt();
        assert!(se > 0.0 || (m_pt - m_lt).abs() < 1e-12, "{label}: block {b} has no spread");
        let z = if se > 0.0 { (m_pt - m_lt) / se } else { 0.0 };
        worst = worst.max(z.abs());
        assert!(z.abs() < 4.5, "{label}: block {b}: path tracing {m_pt:.5} ± {se_pt:.5}, light tracing {m_lt:.5} ± {se_lt:.5} (z = {z:.2})");
    }
    let mean = |s: &[(f64, f64)]| s.iter().map(|v| v.0).sum::<f64>() / s.len() as f64;
    let se = |s: &[(f64, f64)]| s.iter().map(|v| v.1 * v.1).sum::<f64>().sqrt() / s.len() as f64;
    let z = (mean(&pt) - mean(&lt)) / (se(&pt).powi(2) + se(&lt).powi(2)).sqrt();
    assert!(z.abs() < 4.0, "{label}: image means {:.5} (path tracing) and {:.5} (light tracing), z = {z:.2}", mean(&pt), mean(&lt));
    assert!(mean(&pt) > 0.0, "{label}: a black image proves nothing");
    worst
}

/// The blocks where no camera ray of frame 3 (16 per pixel) meets a surface that only a camera
/// ray can see: one with no smooth lobe (a mirror, smooth glass).
fn blocks_without_delta_surfaces(scene: &Scene) -> Vec<bool> {
    let camera = scene.camera.with_resolution(SIZE, SIZE);
    let time = TimeDomain::new(24.0, 0.0).frame_open(3);
    let blocks = SIZE / BLOCK;
    let mut compared = vec![true; (blocks * blocks) as usize];
    for y in 0..SIZE {
        for x in 0..SIZE {
            for k in 0..16 {
                let film = pathsweep_core::math::Vec2::new(x as f32 + (k % 4) as f32 / 4.0 + 0.125, y as f32 + (k / 4) as f32 / 4.0 + 0.125);
                if let Some(hit) = scene.intersect(&camera.generate_ray(film, time)) {
                    if !scene.bsdf_at(&scene.pose_hit(&hit, time)).has_smooth() {
                        compared[((y / BLOCK) * blocks + x / BLOCK) as usize] = false;
                    }
                }
            }
        }
    }
    compared
}

/// The Cornell box as it is: the smooth glass sphere's caustic, which light tracing finds by
/// refraction chains from the light (delta vertices with shading normals), compared wherever
/// the camera does not see the sphere itself. The path tracer finds the caustic only by
/// hitting the light through the glass, so it gets 16 times the samples: then the worst block
/// is at |z| = 2.9, and light paths 10 % too bright at each delta vertex fail (z = −5.2).
#[test]
fn light_tracing_matches_path_tracing_through_smooth_glass() {
    let scene = Scene::build(load_gltf(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/cornell_static.gltf")).unwrap(), None).unwrap();
    let compared = blocks_without_delta_surfaces(&scene);
    assert!(compared.iter().any(|c| !c), "the camera sees the sphere");
    compare_blocks("smooth-glass Cornell box", &scene, 5, 0.0, &compared, (256, 16));
}

/// The Cornell box with its glass sphere made rough, so that the camera can see it from a
/// light path: diffuse and rough-glass transport, refraction's η² in importance mode, Beer's
/// law inside the sphere, and, with a point and a spot light added, delta-position emission.
#[test]
fn light_tracing_matches_path_tracing_in_the_cornell_box() {
    let mut desc = load_gltf(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/cornell_static.gltf")).unwrap();
    for m in desc.materials.iter_mut().filter(|m| m.transmission > 0.0) {
        m.roughness = 0.3;
    }
    compare("rough-glass Cornell box", &Scene::build(desc.clone(), None).unwrap(), 5, 0.0);
    let down = Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2);
    for (name, kind, p) in [("bulb", PunctualKind::Point, Vec3::new(0.25, 0.6, 0.1)), ("spot", PunctualKind::Spot { inner_cone: 0.2, outer_cone: 0.5 }, Vec3::new(-0.3, 0.9, 0.2))] {
        desc.punctual_lights.push(PunctualLightDesc { name: name.into(), kind, intensity: Rgb::new(1.5, 1.2, 0.8), motion: Motion::fixed(Affine3A::from_rotation_translation(down, p)), keys: None });
    }
    compare("Cornell box with point and spot lights", &Scene::build(desc, None).unwrap(), 4, 0.0);
}

/// Normal maps bend the shading frame away from the geometric one: the adjoint rule for
/// shading normals is what keeps light tracing unbiased there.
#[test]
fn light_tracing_matches_path_tracing_under_normal_maps() {
    let mut desc = common::load_test_file("normal_map.gltf");
    // The file's camera sees a few centimetres, which few light paths reach: look at the
    // authored, generated and mirrored maps from above instead.
    let above = Affine3A::from_rotation_translation(Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2), Vec3::new(1.5, 4.0, 0.0));
    desc.cameras = vec![CameraDesc { name: "above".into(), lens: Lens::Perspective { yfov: 1.4 }, aspect: Some(1.0), motion: Motion::fixed(above), lens_keys: None }];
    compare("normal maps", &Scene::build(desc, None).unwrap(), 4, 0.0);
}

/// Distant light, which enters through a disk across the scene: a directional light and an
/// environment over a floor under a moving translucent sheet, seen through an open shutter.
#[test]
fn light_tracing_matches_path_tracing_for_distant_light_and_motion() {
    let quad = |name: &str, s: f32, y: f32| {
        let p = |x: f32, z: f32| Vec3::new(x * s, y, z * s);
        TriangleMesh::new(name, vec![p(-1.0, -1.0), p(1.0, -1.0), p(1.0, 1.0), p(-1.0, 1.0)], vec![[0, 2, 1], [0, 3, 2]])
    };
    let mut block = NodeMotion::fixed("block", Affine3A::IDENTITY);
    block.translation = Some(Track { interpolation: Interpolation::Linear, times: vec![0.0, 0.5], values: vec![Vec3::new(-0.8, 0.0, 0.0), Vec3::new(0.8, 0.0, 0.0)] });
    let mut graph = NodeGraph::default();
    let id = graph.add(block, None);
    let moving = Motion::from_graph(&graph, id);
    let camera = Affine3A::from_rotation_translation(Quat::from_rotation_x(-1.1), Vec3::new(0.0, 3.0, 1.6));
    let desc = SceneDesc {
        source: "distant light".into(),
        meshes: vec![quad("floor", 4.0, 0.0), quad("block", 0.5, 0.6)],
        instances: vec![Instance::new("floor", 0, 0, Motion::fixed(Affine3A::IDENTITY)), Instance::new("block", 1, 1, moving)],
        materials: vec![
            MaterialDesc { name: "floor".into(), base_color: Rgb::new(0.7, 0.6, 0.5), metallic: 0.0, specular: 0.0, ..MaterialDesc::default() },
            // Thin and translucent (KHR_materials_diffuse_transmission): light goes through it both ways.
            MaterialDesc { name: "block".into(), base_color: Rgb::splat(0.8), metallic: 0.0, roughness: 0.4, diffuse_transmission: 0.5, diffuse_transmission_color: Rgb::new(0.9, 0.5, 0.3), ..MaterialDesc::default() },
        ],
        punctual_lights: vec![PunctualLightDesc { name: "sun".into(), kind: PunctualKind::Directional, intensity: Rgb::new(1.0, 0.9, 0.7), motion: Motion::fixed(Affine3A::from_quat(Quat::from_rotation_x(-1.0) * Quat::from_rotation_y(0.4))), keys: None }],
        cameras: vec![CameraDesc { name: "camera".into(), lens: Lens::Perspective { yfov: 0.6 }, aspect: Some(1.0), motion: Motion::fixed(camera), lens_keys: None }],
        environment: Some(Environment::Constant(Rgb::new(0.3, 0.4, 0.6))),
        ..SceneDesc::default()
    };
    compare("distant light", &Scene::build(desc, None).unwrap(), 4, 0.8);
}

/// An orthographic camera, whose importance is a delta in direction: light paths deposit where
/// the film plane's foot of each point is.
#[test]
fn light_tracing_matches_path_tracing_through_an_orthographic_camera() {
    compare("orthographic camera", &common::orthographic_floor(), 3, 0.0);
}

/// Animated lens and light parameters (KHR_animation_pointer) through an open shutter: the
/// field of view widens by half during the exposure, so every path's camera importance and film
/// position belong to its own time, and a spot light brightens, changes colour and opens its
/// cone meanwhile, while the ceiling light fades in and changes colour (selection weighs both
/// by their peak power). Then the same for an orthographic
/// camera whose height grows. Importance taken at the static lens instead is off by the ratio
/// of the pixel areas and fails.
#[test]
fn light_tracing_matches_path_tracing_while_the_lens_and_a_spot_light_animate() {
    use pathsweep_core::animation::KeyedColor;
    use pathsweep_core::light::punctual::LightKeys;
    // Frame 3 at 24 fps with shutter 0.8 is open over [0.125, 0.158] s.
    let (open, close) = (0.125f32, 0.125 + 0.8 / 24.0);
    let ramp = |a: f32, b: f32| Some(Track { interpolation: Interpolation::Linear, times: vec![open, close], values: vec![a, b] });
    let mut desc = load_gltf(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/cornell_static.gltf")).unwrap();
    for m in desc.materials.iter_mut().filter(|m| m.transmission > 0.0) {
        m.roughness = 0.3;
    }
    let Lens::Perspective { yfov } = desc.cameras[0].lens else { panic!("the Cornell box camera is perspective") };
    desc.cameras[0].lens_keys = ramp(0.8 * yfov, 1.2 * yfov);
    let keys = LightKeys {
        intensity: KeyedColor {
            color: Rgb::new(1.0, 0.8, 0.6),
            scale: 1.0,
            color_keys: Some(Track { interpolation: Interpolation::Step, times: vec![open, 0.14], values: vec![Vec3::new(1.0, 0.8, 0.6), Vec3::new(0.4, 0.9, 1.0)] }),
            scale_keys: ramp(2.0, 30.0),
            shown: None,
        },
        cone: (0.2, 0.5),
        inner_cone_keys: None,
        outer_cone_keys: ramp(0.3, 0.8),
    };
    let down = Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2);
    desc.punctual_lights.push(PunctualLightDesc {
        name: "spot".into(),
        kind: PunctualKind::Spot { inner_cone: 0.2, outer_cone: 0.5 },
        intensity: Rgb::new(1.0, 0.8, 0.6),
        motion: Motion::fixed(Affine3A::from_rotation_translation(down, Vec3::new(-0.3, 0.9, 0.2))),
        keys: Some(Box::new(keys)),
    });
    // The ceiling light fades in and changes colour meanwhile.
    for m in desc.materials.iter_mut().filter(|m| m.is_emissive()) {
        m.emission_keys = Some(Box::new(KeyedColor {
            color: m.emission,
            scale: 1.0,
            color_keys: Some(Track { interpolation: Interpolation::Linear, times: vec![open, close], values: vec![m.emission, Vec3::new(4.0, 12.0, 16.0)] }),
            scale_keys: ramp(0.1, 1.5),
            shown: None,
        }));
    }
    compare("zooming Cornell box with an animated spot and a fading ceiling light", &Scene::build(desc, None).unwrap(), 4, 0.8);

    let mut scene = common::orthographic_floor();
    let Lens::Orthographic { ymag } = scene.camera.lens else { panic!("the floor's camera is orthographic") };
    scene.camera = scene.camera.clone().with_lens_keys(ramp(0.7 * ymag, 1.3 * ymag));
    compare("widening orthographic camera", &scene, 3, 0.8);
}
