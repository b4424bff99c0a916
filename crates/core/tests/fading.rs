//! baseColorFactor's alpha animated through KHR_animation_pointer (tests/data/gltf/fading.gltf,
//! made by make_files.py there): a BLEND surface that fades out is crossed with probability
//! 1 − alpha(t) at each ray's time, a MASK one is cut out while alpha(t) is below its cutoff,
//! and light sampling sees a fading emitter's covered fraction at the sample's time.

use crate::common;

use pathsweep_core::animation::Motion;
use pathsweep_core::geometry::Ray;
use pathsweep_core::glam::{Quat, Vec3};
use pathsweep_core::integrator::path_eval::{eval_path, NoPath};
use pathsweep_core::math::{max_component, Affine3A, Rgb};
use pathsweep_core::render::{render_frame, sample_pixel_paths, RenderSettings};
use pathsweep_core::rng::SequentialRng;
use pathsweep_core::scene::gltf_import::load_gltf;
use pathsweep_core::scene::{Scene, SceneDesc};
use pathsweep_core::time::TimeDomain;

const FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/gltf/fading.gltf");

fn desc() -> SceneDesc {
    load_gltf(FILE).unwrap()
}

/// The alpha of "veil" and "stencil" at `t`: LINEAR from 1 to 0 over the first second.
fn alpha(t: f64) -> f64 {
    (1.0 - t).clamp(0.0, 1.0)
}

#[test]
fn the_alpha_is_read_apart_from_the_colour() {
    let d = desc();
    let material = |name: &str| d.materials.iter().find(|m| m.name == name).unwrap();
    for name in ["veil_fading", "stencil_fading"] {
        let m = material(name);
        assert!(m.alpha_keys.is_some(), "{name}: the alpha is animated");
        assert!(m.factor_keys.is_none(), "{name}: its RGB keys repeat the static colour, which stays static");
    }
    assert!(material("solid_fading").alpha_keys.is_none(), "alphaMode OPAQUE ignores the alpha");
    let veil = d.materials.iter().position(|m| m.name == "veil_fading").unwrap();
    assert!(d.material_mappings[veil].ends_with("(alphaMode BLEND), alpha animated"), "{}", d.material_mappings[veil]);
    assert_eq!(d.warnings.len(), 1, "{:?}", d.warnings);
    let w = &d.warnings[0];
    assert!(w.contains("animations[0].channels[2]: animates the alpha of materials[3]") && w.ends_with("whose alphaMode OPAQUE ignores it"), "{w}");
}

#[test]
fn rays_cross_a_fading_surface_as_its_alpha_at_their_time_says() {
    let scene = Scene::build(desc(), None).unwrap();
    let mut rng = SequentialRng::new(5);
    let n = 20_000;
    for t in [0.0, 0.25, 0.75, 1.5] {
        // (x of the screen's centre, the probability that a ray straight down reaches the floor)
        for (x, through) in [(0.0, 1.0 - alpha(t)), (4.0, if alpha(t) < 0.5 { 1.0 } else { 0.0 }), (-4.0, 0.0)] {
            let mut reached = 0;
            for _ in 0..n {
                let (dx, dz) = (rng.next_f32() - 0.5, rng.next_f32() - 0.5);
                let down = Ray::new(Vec3::new(x + dx, 3.0, dz), -Vec3::Y, t);
                let hit = scene.intersect(&down).unwrap_or_else(|| panic!("t = {t}, x = {x}: no hit"));
                reached += (scene.accel.instances[hit.instance as usize].name == "floor") as usize;
            }
            let f = reached as f64 / n as f64;
            let se = (through * (1.0 - through) / n as f64).sqrt().max(1e-12);
            assert!((f - through).abs() <= 5.0 * se, "t = {t}, x = {x}: {f} of the rays reached the floor, want {through}");
        }
    }
}

/// Mean and standard error of the red channel over frame 0 (at 1 frame per second), from the
/// spread of its pixels.
fn image_mean(scene: &Scene, spp: u32, shutter: f64, nee: bool, frame_time: f64) -> (f64, f64) {
    let w = 16usize;
    // Frame k opens at k / fps: at 4 frames per second frame 1 is at 0.25 s.
    let (fps, frame) = if frame_time > 0.0 { (1.0 / frame_time, 1) } else { (1.0, 0) };
    let s = RenderSettings { width: w as u32, height: w as u32, spp_start: 0, spp_count: spp, max_depth: 3, seed: 7, nee, time: TimeDomain::new(fps, shutter) };
    let film = render_frame(scene, frame, &s).film.scaled(1.0 / spp as f64);
    let px: Vec<f64> = (0..w * w).map(|i| film[i * 3] as f64).collect();
    common::mean_and_standard_error(&px)
}

#[test]
fn the_floor_behind_a_fading_veil_is_seen_and_lit_through_it_at_each_time() {
    // The camera sees only floor under "veil": the sun (2 W/m²) reaches it through the veil
    // with probability 1 − alpha(t), and the camera sees it through the veil with the same, so
    // an instant at t gives (1 − alpha(t))² × albedo 0.5 / π × 2, here t² / π; an open shutter
    // over the first second the mean of t², 1/3 of 1/π. A static alpha gives 0, an alpha that
    // only the camera ray or the shadow ray followed gives 1/2 of 1/π.
    let scene = Scene::build(desc(), None).unwrap();
    let floor = 0.5 / std::f64::consts::PI * 2.0;
    for (what, spp, shutter, time, want) in [("at 0.5 s", 64, 0.0, 0.5, 0.25 * floor), ("over [0, 1) s", 128, 1.0, 0.0, floor / 3.0)] {
        let (mean, se) = image_mean(&scene, spp, shutter, true, time);
        let z = (mean - want) / se;
        assert!(z.abs() < 4.0 && se < 0.03 * want, "{what}: image {mean} ± {se}, want {want}: z = {z}");
    }
}

#[test]
fn light_sampling_sees_a_fading_emitter_at_its_time() {
    // "veil" made a two-sided emitter of radiance 1 and the only light: it fades out as above.
    // A ray that hits it sees radiance 1; light sampling, which does not cross it, must see the
    // fraction alpha(t) of it, so images with and without next-event estimation agree. A light
    // sample that kept the static alpha (1) would make the floor's light at 0.5 s twice as
    // bright with NEE.
    let mut d = desc();
    d.punctual_lights.clear();
    let m = d.materials.iter_mut().find(|m| m.name == "veil_fading").unwrap();
    m.emission = Rgb::ONE;
    m.double_sided = true;
    let scene = Scene::build(d, None).unwrap();
    let (with, e1) = image_mean(&scene, 256, 0.0, true, 0.5);
    let (without, e2) = image_mean(&scene, 256, 0.0, false, 0.5);
    assert!(with > alpha(0.5) + 0.01, "the floor is lit: {with}");
    let z = (with - without).abs() / (e1 * e1 + e2 * e2).sqrt();
    assert!(z < 4.0, "with NEE {with} ± {e1}, without {without} ± {e2}: z = {z}");
}

#[test]
fn paths_on_a_surface_that_is_cut_out_at_another_time_are_absent_then() {
    // The camera moved over "stencil", which is made grey so that paths on it carry light: it
    // is there until 0.5 s (alpha 1 − t against the cutoff 0.5) and cut out from then on.
    let mut d = desc();
    d.cameras[0].motion = Motion::fixed(Affine3A::from_rotation_translation(Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2), Vec3::new(4.0, 3.0, 0.0)));
    d.materials.iter_mut().find(|m| m.name == "stencil_fading").unwrap().base_color = Rgb::splat(0.5);
    let scene = Scene::build(d, None).unwrap();
    let s = RenderSettings { width: 8, height: 8, spp_start: 0, spp_count: 4, max_depth: 3, seed: 3, nee: true, time: TimeDomain::new(4.0, 0.0) };
    let camera = scene.camera.with_resolution(8, 8);
    let mut on_the_stencil = 0;
    for (x, y) in (0..8).flat_map(|x| (0..8).map(move |y| (x, y))) {
        // Frame 1 at 4 frames per second: 0.25 s, while the stencil is there.
        for r in sample_pixel_paths(&scene, &camera, 1, x, y, &s) {
            let first = r.vertices[1].surface.map(|a| scene.accel.instances[a.instance as usize].name.as_str());
            if max_component(r.estimate) <= 0.0 || first != Some("stencil") {
                continue;
            }
            assert!(eval_path(&scene, &camera, &r.vertices, 0.25).is_ok(), "a {} path while the stencil is there", r.signature());
            assert_eq!(eval_path(&scene, &camera, &r.vertices, 0.75).map(|c| c.f), Err(NoPath::Absent), "a {} path once it is cut out", r.signature());
            on_the_stencil += 1;
        }
    }
    assert!(on_the_stencil >= 100, "only {on_the_stencil} paths met the stencil");
}
