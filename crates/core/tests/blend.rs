//! alphaMode BLEND on tests/data/gltf/blend.gltf (made by make_files.py there): a ray crosses a
//! surface with probability 1 − coverage, shadow rays too, and light sampling sees the covered
//! fraction of a BLEND emitter's light.

use crate::common;

use pathsweep_core::geometry::Ray;
use pathsweep_core::glam::Vec3;
use pathsweep_core::math::Rgb;
use pathsweep_core::render::{render_frame, RenderSettings};
use pathsweep_core::rng::SequentialRng;
use pathsweep_core::scene::gltf_import::load_gltf;
use pathsweep_core::scene::Scene;
use pathsweep_core::time::TimeDomain;

const FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/gltf/blend.gltf");

/// The coverage of "veil" (its factor) and of "textured" (factor 0.8 × the texture's 128/255).
const VEIL: f64 = 0.3;
const TEXTURED: f64 = 0.8 * 128.0 / 255.0;

fn scene() -> Scene {
    Scene::build(load_gltf(FILE).unwrap(), None).unwrap()
}

fn name_of(scene: &Scene, instance: u32) -> &str {
    &scene.accel.instances[instance as usize].name
}

/// Whether `count` out of `n` is within 5 binomial standard errors of probability `p`.
fn binomial_agrees(count: usize, n: usize, p: f64) -> (bool, f64) {
    let f = count as f64 / n as f64;
    let se = (p * (1.0 - p) / n as f64).sqrt().max(1e-12);
    ((f - p).abs() <= 5.0 * se, f)
}

#[test]
fn rays_cross_a_blend_surface_with_probability_one_minus_its_coverage() {
    let scene = scene();
    assert!(scene.warnings.iter().all(|w| !w.contains("alphaMode")), "{:?}", scene.warnings);
    let mut rng = SequentialRng::new(3);
    let n = 20_000;
    // (x of the surface's centre, the probability that a ray straight down reaches the floor):
    // the two stacked veils are crossed independently, (1 − 0.3)², not 1 − 0.3 as one choice
    // shared by both would give.
    for (x, through) in [(0.0, 1.0 - VEIL), (4.0, 1.0 - TEXTURED), (-4.0, 0.0), (8.0, (1.0 - VEIL) * (1.0 - VEIL))] {
        let (mut reached, mut unblocked) = (0, 0);
        for _ in 0..n {
            let (dx, dz) = (rng.next_f32() - 0.5, rng.next_f32() - 0.5);
            let down = Ray::new(Vec3::new(x + dx, 3.0, dz), -Vec3::Y, 0.0);
            let hit = scene.intersect(&down).unwrap_or_else(|| panic!("x = {x}: no hit"));
            // The same ray makes the same choice.
            assert_eq!(scene.intersect(&down), Some(hit), "x = {x}: the same ray crossed differently");
            if name_of(&scene, hit.instance) == "floor" {
                assert!((hit.t - 3.0).abs() < 1e-4, "x = {x}: floor at t {} (want 3, from the ray's origin)", hit.t);
                reached += 1;
            }
            let up = Ray::segment(Vec3::new(x + dx, 1e-3, dz), Vec3::new(0.0, 5.0, 0.0), 1.0, 0.0);
            unblocked += !scene.occluded(&up) as usize;
        }
        let (ok, f) = binomial_agrees(reached, n, through);
        assert!(ok, "x = {x}: {f} of the rays down reached the floor, want {through}");
        let (ok, f) = binomial_agrees(unblocked, n, through);
        assert!(ok, "x = {x}: {f} of the shadow segments up were not blocked, want {through}");
    }
}

/// Mean and standard error of the red channel over the image, from the spread of its pixels
/// (independent estimates of nearly the same value).
fn image_mean(scene: &Scene, spp: u32, max_depth: u32, nee: bool) -> (f64, f64) {
    let w = 16usize;
    let s = RenderSettings { width: w as u32, height: w as u32, spp_start: 0, spp_count: spp, max_depth, seed: 7, nee, time: TimeDomain::new(30.0, 0.0) };
    let film = render_frame(scene, 0, &s).film.scaled(1.0 / spp as f64);
    let px: Vec<f64> = (0..w * w).map(|i| film[i * 3] as f64).collect();
    common::mean_and_standard_error(&px)
}

#[test]
fn the_floor_is_seen_and_lit_through_a_veil() {
    // The camera sees only floor under "veil" (as in cutout.gltf's test): the sun of 2 W/m²
    // reaches it through the veil with probability 0.7, and the camera sees it through the veil
    // with 0.7 again, so the image is 0.7² × albedo 0.5 / π × 2. An opaque veil gives 0;
    // shadow rays that ignored it, 0.7 × (albedo / π × 2).
    let (mean, se) = image_mean(&scene(), 64, 8, true);
    let want = (1.0 - VEIL).powi(2) * 0.5 / std::f64::consts::PI * 2.0;
    let z = (mean - want) / se;
    assert!(z.abs() < 4.0, "image {mean} ± {se}, want {want}: z = {z}");
}

#[test]
fn light_sampling_sees_the_covered_fraction_of_a_blend_emitter() {
    // "veil" made a two-sided emitter of radiance 1 and the only light. A ray that hits it sees
    // radiance 1; one that would cross it does not. Light sampling does not cross it, so it
    // must see 0.3 of the light: with and without next-event estimation the image must
    // agree. Seeing all of it would make the floor's part of the image 3.3 times as bright
    // with NEE.
    let mut desc = load_gltf(FILE).unwrap();
    desc.punctual_lights.clear();
    let m = desc.materials.iter_mut().find(|m| m.name == "veil_blend").unwrap();
    m.emission = Rgb::ONE;
    m.double_sided = true;
    let scene = Scene::build(desc, None).unwrap();
    assert!(scene.environment.is_none());
    let (with, e1) = image_mean(&scene, 256, 3, true);
    let (without, e2) = image_mean(&scene, 256, 3, false);
    // The veil seen directly (0.3 of the rays) is most of the image; the floor adds to it.
    assert!(with > VEIL + 0.01, "the floor is lit: {with}");
    let z = (with - without).abs() / (e1 * e1 + e2 * e2).sqrt();
    assert!(z < 4.0, "with NEE {with} ± {e1}, without {without} ± {e2}: z = {z}");
}

#[test]
fn an_emitter_that_covers_nothing_is_no_light() {
    let mut desc = load_gltf(FILE).unwrap();
    desc.punctual_lights.clear();
    let m = desc.materials.iter_mut().find(|m| m.name == "veil_blend").unwrap();
    m.emission = Rgb::ONE;
    m.alpha = 0.0;
    let scene = Scene::build(desc, None).unwrap();
    let areas = scene.lights.lights.iter().filter(|l| matches!(l, pathsweep_core::light::Light::Area(_))).count();
    assert_eq!(areas, 0, "a BLEND emitter of alpha 0 is not a light");
}
