//! `eval_path` against the path tracer: every recorded path's estimate is its MIS weight times
//! the contribution `eval_path` finds for its vertices, divided by the density the record
//! carries. Both halves are computed independently (the path tracer in solid angle along its
//! rays, `eval_path` in area measure from re-posed vertex addresses), so a missing cosine, a
//! wrong pdf, a lost 1/d² or a side rule that differs shows up as a mismatch.

use crate::common;

use pathsweep_core::animation::{Motion, Visibility};
use pathsweep_core::camera::Camera;
use pathsweep_core::integrator::path_eval::eval_path;
use pathsweep_core::light::environment::Environment;
use pathsweep_core::math::{max_component, Affine3A, Quat, Rgb, Vec3};
use pathsweep_core::path::{PathRecord, VertexKind};
use pathsweep_core::render::{sample_pixel_paths, RenderSettings};
use pathsweep_core::sampling::power_heuristic;
use pathsweep_core::scene::gltf_import::load_gltf;
use pathsweep_core::scene::{PunctualKind, PunctualLightDesc, Scene, SceneDesc};
use pathsweep_core::time::TimeDomain;
use std::collections::BTreeMap;

const SCENES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/");
const SIZE: u32 = 40;

fn repo_scene(name: &str) -> SceneDesc {
    load_gltf(&format!("{SCENES}{name}")).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn settings(max_depth: u32, shutter: f64, seed: u64) -> RenderSettings {
    RenderSettings { width: SIZE, height: SIZE, spp_start: 0, spp_count: 12, max_depth, seed, nee: true, time: TimeDomain::new(24.0, shutter) }
}

/// Records of a grid of pixels.
fn sample_records(scene: &Scene, frame: u32, s: &RenderSettings) -> (Camera, Vec<PathRecord>) {
    let camera = scene.camera.with_resolution(s.width, s.height);
    let mut all = Vec::new();
    for y in (1..s.height).step_by(3) {
        for x in (0..s.width).step_by(3) {
            all.extend(sample_pixel_paths(scene, &camera, frame, x, y, s));
        }
    }
    (camera, all)
}

/// Checks every record of `scene` that carries light and returns how many paths of each
/// signature it checked.
fn check(label: &str, scene: &Scene, frame: u32, s: &RenderSettings) -> BTreeMap<String, usize> {
    let (camera, records) = sample_records(scene, frame, s);
    let mut seen = BTreeMap::new();
    let mut checked = 0;
    let mut errors = Vec::new();
    for r in &records {
        if max_component(r.estimate) <= 0.0 {
            continue;
        }
        let time = s.time.time(r.frame, r.tau);
        let sig = r.signature();
        let c = eval_path(scene, &camera, &r.vertices, time).unwrap_or_else(|e| panic!("{label}: eval_path gives {e:?} for a {sig} path with estimate {:?}", r.estimate));
        let expected = r.estimate.as_dvec3();
        let got = c.f.as_dvec3() * (r.mis_weight as f64 / r.pdf());
        let err = (got - expected).abs().max_element() / expected.max_element();
        assert!(err < 1e-2, "{label}: {sig} path: eval_path gives {got:?}, the path tracer {expected:?} (relative {err:.2e})");
        errors.push(err);
        assert!((c.film - r.film).length() < 2e-3, "{label}: {sig} path lands at {} instead of {}", c.film, r.film);
        check_light_vertex(label, scene, r);
        *seen.entry(sig).or_insert(0) += 1;
        checked += 1;
    }
    assert!(checked >= 100, "{label}: only {checked} paths carried light");
    // Both sides round in f32: the path tracer's directions come from sampling, eval_path's
    // from vertex positions, whose rounding a short edge or a grazing cosine magnifies (the
    // worst cases are a few 1e-3). A missing factor moves the median, which rounding keeps
    // near 1e-7.
    errors.sort_by(f64::total_cmp);
    let quantile = |q: f64| errors[((errors.len() - 1) as f64 * q) as usize];
    assert!(quantile(0.5) < 1e-5 && quantile(0.99) < 3e-4, "{label}: relative differences: median {:.1e}, 99th percentile {:.1e}", quantile(0.5), quantile(0.99));
    seen
}

/// An emitter found by BSDF sampling after a smooth vertex carries the power-heuristic weight of
/// its two densities, which the record keeps (`pdf_fwd` by BSDF sampling, `pdf_rev` by light
/// sampling; the latter converted from the area measure both are in).
fn check_light_vertex(label: &str, scene: &Scene, r: &PathRecord) {
    let n = r.vertices.len();
    let (light, before) = (&r.vertices[n - 1], &r.vertices[n - 2]);
    assert!(light.pdf_rev > 0.0 || light.surface.is_none(), "{label}: a light point no light sampling could choose");
    let hit_after_smooth = before.kind == VertexKind::Diffuse && r.mis_weight < 1.0 && light.surface.is_some();
    if !hit_after_smooth || scene.lights.lights.is_empty() {
        return;
    }
    // Which technique made it: light sampling records pdf_fwd == pdf_rev.
    if light.pdf_fwd == light.pdf_rev {
        return;
    }
    let w = power_heuristic(light.pdf_fwd, light.pdf_rev);
    assert!((w - r.mis_weight).abs() < 1e-4 * r.mis_weight.max(1e-3), "{label}: MIS weight {} but the densities give {w}", r.mis_weight);
}

fn has(seen: &BTreeMap<String, usize>, pattern: impl Fn(&str) -> bool) -> bool {
    seen.keys().any(|s| pattern(s))
}

#[test]
fn records_are_what_eval_path_gives_in_the_demo_scene() {
    // The moving glass sphere (a solid with Beer's law), the moving camera, an open shutter,
    // paths long enough for Russian roulette.
    let scene = Scene::build(repo_scene("cornell.gltf"), None).unwrap();
    let seen = check("cornell", &scene, 31, &settings(10, 0.5, 3));
    assert!(has(&seen, |s| s.contains("SS")), "no path through the glass: {seen:?}");
    assert!(has(&seen, |s| s.len() >= 8), "no long path: {seen:?}");
    assert!(has(&seen, |s| s == "LE") && has(&seen, |s| s == "LDE"), "{seen:?}");
}

#[test]
fn records_are_what_eval_path_gives_with_textures_metals_normal_maps_and_translucency() {
    for name in ["room.gltf", "chess.gltf", "basement.gltf"] {
        let scene = Scene::build(repo_scene(name), None).unwrap();
        check(name, &scene, 0, &settings(6, 0.0, 5));
    }
    let normal_mapped = Scene::build(common::load_test_file("normal_map.gltf"), None).unwrap();
    check("normal_map", &normal_mapped, 0, &settings(5, 0.0, 7));
    let translucent = Scene::build(common::load_test_file("diffuse_transmission.gltf"), None).unwrap();
    let seen = check("diffuse_transmission", &translucent, 0, &settings(5, 0.0, 9));
    assert!(seen.contains_key("LDE"), "{seen:?}");
}

#[test]
fn records_are_what_eval_path_gives_while_surfaces_come_and_go() {
    // Over frame 0's open shutter ([0, 1/24) s) the tall block is there for the first half and
    // the light for the first three quarters (KHR_node_visibility): no path the tracer records
    // may meet either while it is hidden.
    let mut desc = repo_scene("cornell_static.gltf");
    for (name, until) in [("tall_block", 1.0 / 48.0), ("light", 3.0 / 96.0)] {
        let instance = desc.instances.iter_mut().find(|i| i.name == name).unwrap_or_else(|| panic!("no {name}"));
        instance.visibility = Some(Visibility::from_keys(&[0.0, until], &[true, false]));
    }
    let scene = Scene::build(desc, None).unwrap();
    let seen = check("cornell with a block and a light that go", &scene, 0, &settings(6, 1.0, 13));
    assert!(has(&seen, |s| s == "LDE"), "{seen:?}");
}

#[test]
fn records_are_what_eval_path_gives_for_delta_and_distant_lights() {
    let mut desc = repo_scene("cornell_static.gltf");
    let at = |p: Vec3, q: Quat| Motion::fixed(Affine3A::from_rotation_translation(q, p));
    let down = Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2);
    for (name, kind, p, q) in [
        ("bulb", PunctualKind::Point, Vec3::new(0.2, 1.2, 0.1), Quat::IDENTITY),
        ("spot", PunctualKind::Spot { inner_cone: 0.3, outer_cone: 0.6 }, Vec3::new(-0.3, 1.7, 0.2), down),
        ("sun", PunctualKind::Directional, Vec3::ZERO, Quat::from_rotation_x(-1.2)),
    ] {
        desc.punctual_lights.push(PunctualLightDesc { name: name.into(), kind, intensity: Rgb::new(2.0, 1.5, 1.0), motion: at(p, q), keys: None });
    }
    desc.environment = Some(Environment::Constant(Rgb::new(0.2, 0.3, 0.4)));
    let scene = Scene::build(desc, None).unwrap();
    let seen = check("cornell_static with delta lights", &scene, 0, &settings(6, 0.0, 11));
    assert!(seen.len() > 10, "{seen:?}");

    // An environment map seen through an open box: directions at infinity, hit and sampled.
    let texels: Vec<Rgb> = (0..16 * 8).map(|i| Rgb::new(0.2 + (i % 16) as f32 / 16.0, 0.5, 1.0 - (i / 16) as f32 / 8.0)).collect();
    let mut desc = repo_scene("chess.gltf");
    desc.environment = Some(Environment::map(16, 8, texels, 30.0));
    let scene = Scene::build(desc, None).unwrap();
    check("chess with an environment map", &scene, 0, &settings(5, 0.0, 13));

    // An orthographic camera: its first vertex's density is the film plane's.
    check("orthographic camera", &common::orthographic_floor(), 0, &settings(4, 0.0, 15));
}

/// Re-posing: a path among static objects seen by a static camera is worth the same at any time;
/// in the demo scene, where the sphere and the camera move, moving a path in time changes what
/// it is worth or makes it no path at all, and evaluating it back at its own time gives its value.
#[test]
fn eval_path_reposes_vertices_at_the_time_asked() {
    let scene = Scene::build(repo_scene("cornell_static.gltf"), None).unwrap();
    let s = settings(5, 0.0, 17);
    let (camera, records) = sample_records(&scene, 0, &s);
    for r in records.iter().filter(|r| max_component(r.estimate) > 0.0).take(200) {
        let a = eval_path(&scene, &camera, &r.vertices, 0.0).unwrap();
        let b = eval_path(&scene, &camera, &r.vertices, 1.3).unwrap();
        assert_eq!(a.f, b.f, "{}", r.signature());
    }

    let scene = Scene::build(repo_scene("cornell.gltf"), None).unwrap();
    let (camera, records) = sample_records(&scene, 12, &s);
    let (mut changed, mut same) = (0, 0);
    for r in records.iter().filter(|r| max_component(r.estimate) > 0.0) {
        let t = s.time.time(r.frame, r.tau);
        let here = eval_path(&scene, &camera, &r.vertices, t).unwrap();
        match eval_path(&scene, &camera, &r.vertices, t + 0.4) {
            Ok(later) if later.f == here.f && later.film == here.film => same += 1,
            _ => changed += 1,
        }
    }
    // The camera moves over the whole animation, so every path's film position moves.
    assert!(changed > 100 && same == 0, "changed {changed}, same {same}");
}

/// Chains that are not paths of the scene are refused with `Malformed`, never a panic: what a
/// Markov chain's bookkeeping bug would hand it.
#[test]
fn eval_path_refuses_what_is_not_a_path() {
    use pathsweep_core::integrator::path_eval::NoPath;
    let scene = Scene::build(repo_scene("cornell.gltf"), None).unwrap();
    let s = settings(6, 0.0, 19);
    let (camera, records) = sample_records(&scene, 4, &s);
    let time = s.time.time(4, 0.0);
    let r = records.iter().find(|r| r.vertices.len() >= 4 && max_component(r.estimate) > 0.0).unwrap();
    assert!(eval_path(&scene, &camera, &r.vertices, time).is_ok());
    let broken: Vec<(&str, Box<dyn Fn(&mut Vec<pathsweep_core::path::PathVertex>)>)> = vec![
        ("no vertices", Box::new(|v| v.clear())),
        ("the eye alone", Box::new(|v| v.truncate(1))),
        ("no light at the end", Box::new(|v| v.truncate(v.len() - 1))),
        ("reversed", Box::new(|v| v.reverse())),
        ("an instance that does not exist", Box::new(|v| v[1].surface.as_mut().unwrap().instance = 9999)),
        ("a primitive that does not exist", Box::new(|v| v[1].surface.as_mut().unwrap().prim = u32::MAX)),
        ("barycentrics outside the triangle", Box::new(|v| v[1].surface.as_mut().unwrap().b1 = 1.5)),
        ("NaN barycentrics", Box::new(|v| v[1].surface.as_mut().unwrap().b2 = f32::NAN)),
        ("a light vertex without a light", Box::new(|v| {
            let n = v.len() - 1;
            v[n].surface = None;
            v[n].light = Some(77);
        })),
        ("a scattering vertex without an address", Box::new(|v| v[1].surface = None)),
        ("a second eye", Box::new(|v| v[1].kind = VertexKind::Eye)),
    ];
    for (what, f) in broken {
        let mut v = r.vertices.clone();
        f(&mut v);
        assert_eq!(eval_path(&scene, &camera, &v, time).err(), Some(NoPath::Malformed), "{what}");
    }
}
