//! alphaMode MASK on tests/data/gltf/cutout.gltf (made by make_files.py there): rays and shadow
//! rays pass through the cut-out part of a textured screen and through a screen whose factor
//! alone is below the cutoff, and are stopped by the rest.

use pathsweep_core::geometry::Ray;
use pathsweep_core::glam::Vec3;
use pathsweep_core::render::{render_frame, RenderSettings};
use pathsweep_core::scene::gltf_import::load_gltf;
use pathsweep_core::scene::Scene;
use pathsweep_core::time::TimeDomain;

const FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/gltf/cutout.gltf");

fn scene() -> Scene {
    Scene::build(load_gltf(FILE).unwrap(), None).unwrap()
}

fn name_of(scene: &Scene, instance: u32) -> &str {
    &scene.accel.instances[instance as usize].name
}

#[test]
fn rays_pass_where_the_surface_is_cut_out_and_stop_where_it_is_not() {
    let scene = scene();
    assert!(scene.warnings.iter().all(|w| !w.contains("alphaMode")), "{:?}", scene.warnings);
    // (x of a ray straight down from y = 3, the surface it must stop on): the textured screen's
    // left half has alpha 0, its right half 1; "faint" has alpha 0.3, "solid" 0.7 (cutoff 0.5).
    for (x, want) in [(-0.5, "floor"), (0.5, "textured"), (4.0, "floor"), (-4.0, "solid")] {
        let down = Ray::new(Vec3::new(x, 3.0, 0.0), -Vec3::Y, 0.0);
        let hit = scene.intersect(&down).unwrap_or_else(|| panic!("x = {x}: no hit"));
        assert_eq!(name_of(&scene, hit.instance), want, "x = {x}");
        let depth = if want == "floor" { 3.0 } else { 2.0 };
        assert!((hit.t - depth).abs() < 1e-4, "x = {x}: t {} (want {depth}, from the ray's origin)", hit.t);
        // A shadow segment from the floor up past the screens is blocked by the same surfaces.
        let up = Ray::segment(Vec3::new(x, 1e-3, 0.0), Vec3::new(0.0, 5.0, 0.0), 1.0, 0.0);
        assert_eq!(scene.occluded(&up), want != "floor", "x = {x}: shadow segment");
    }
}

#[test]
fn the_floor_is_seen_and_lit_through_the_cut_out_half() {
    // Seen from 3 m up with a 0.5 rad field of view the image spans |x|, |z| < 0.77: the left
    // columns look through the cut-out half at the floor (albedo 0.5) lit through it, the right
    // ones at the opaque half (albedo 1); both under a sun of 2 W/m² straight down.
    let scene = scene();
    let (w, spp) = (16usize, 4);
    let s = RenderSettings { width: w as u32, height: w as u32, spp_start: 0, spp_count: spp, max_depth: 8, seed: 5, nee: true, time: TimeDomain::new(30.0, 0.0) };
    let film = render_frame(&scene, 0, &s).film.scaled(1.0 / spp as f64);
    let film = &film;
    let columns_mean = |cols: std::ops::Range<usize>| {
        let n = cols.len() * w;
        cols.flat_map(|x| (0..w).map(move |y| film[(y * w + x) * 3] as f64)).sum::<f64>() / n as f64
    };
    let lit = |albedo: f64| albedo / std::f64::consts::PI * 2.0;
    let (left, right) = (columns_mean(0..6), columns_mean(10..16));
    assert!((left - lit(0.5)).abs() < 1e-3 * lit(0.5), "through the cutout: {left}, want {}", lit(0.5));
    assert!((right - lit(1.0)).abs() < 1e-3 * lit(1.0), "on the opaque half: {right}, want {}", lit(1.0));
}

#[test]
fn a_cut_out_emitter_lights_only_from_where_it_is_there() {
    // The textured screen made a two-sided emitter of radiance 1 and the only light: rays pass
    // through its cut-out half, so light sampling must find no light there either. With and
    // without next-event estimation the image must agree; counting the cut-out half as lit
    // would make the floor about twice as bright with it.
    let mut desc = load_gltf(FILE).unwrap();
    desc.punctual_lights.clear();
    let m = desc.materials.iter_mut().find(|m| m.name == "textured_mask").unwrap();
    m.emission = pathsweep_core::math::Rgb::ONE;
    m.double_sided = true;
    let scene = Scene::build(desc, None).unwrap();
    assert!(scene.environment.is_none());
    let (w, spp) = (16usize, 256);
    let mean_and_error = |nee: bool| {
        let s = RenderSettings { width: w as u32, height: w as u32, spp_start: 0, spp_count: spp, max_depth: 3, seed: 11, nee, time: TimeDomain::new(30.0, 0.0) };
        // The left columns look through the cut-out half at the floor.
        let film = render_frame(&scene, 0, &s).film.scaled(1.0 / spp as f64);
        let px: Vec<f64> = (0..6).flat_map(|x| (0..w).map(move |y| (x, y))).map(|(x, y)| film[(y * w + x) * 3] as f64).collect();
        let n = px.len() as f64;
        let mean = px.iter().sum::<f64>() / n;
        // Pixels are independent estimates of nearly the same value: their spread bounds the
        // error of the mean.
        let var = px.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
        (mean, (var / n).sqrt())
    };
    let (with, e1) = mean_and_error(true);
    let (without, e2) = mean_and_error(false);
    assert!(with > 0.01, "the floor is lit: {with}");
    let z = (with - without).abs() / (e1 * e1 + e2 * e2).sqrt();
    assert!(z < 4.0, "with NEE {with} ± {e1}, without {without} ± {e2}: z = {z}");
}
