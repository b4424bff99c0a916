//! Deforming meshes: glTF skins and animated morph weights, imported from
//! tests/data/gltf/deforming.gltf (written by make_files.py there) and rendered with motion blur.
//! Every expected number is worked out by hand from the keys in make_files.py.

use crate::common;

use std::sync::Arc;

use pathsweep_core::animation::{Interpolation, Motion, Track};
use pathsweep_core::camera::Lens;
use pathsweep_core::geometry::accel::Instance;
use pathsweep_core::geometry::deform::{Deformation, Morph, MorphTarget, KEY_STEP};
use pathsweep_core::geometry::{Ray, TriangleMesh};
use pathsweep_core::glam::Vec3;
use pathsweep_core::material::MaterialDesc;
use pathsweep_core::math::{Affine3A, Rgb};
use pathsweep_core::render::{render_frame, with_threads, RenderSettings};
use pathsweep_core::scene::{CameraDesc, Scene, SceneDesc};
use pathsweep_core::time::TimeDomain;

use common::{instance, load_test_file as load};

/// The world positions of an instance's vertices at time t.
fn world_vertices(d: &SceneDesc, name: &str, t: f64) -> Vec<Vec3> {
    let inst = instance(d, name);
    let pose = inst.deformation.as_ref().unwrap_or_else(|| panic!("{name} does not deform")).pose(&d.meshes[inst.mesh], t);
    let m = inst.motion.at(t);
    pose.positions.iter().map(|&p| m.transform_point3(p)).collect()
}

fn assert_vec(got: Vec3, want: Vec3, what: &str) {
    assert!((got - want).length() < 1e-5, "{what}: got {got:?}, want {want:?}");
}

/// The strip: row 0 on "base" (at the origin), row 1 0.2 base + 0.8 "arm" (at (0, 1, 0),
/// turning about z from 0° at 0 s to 90° at 1 s), row 2 on the arm, vertex 5 shared (bytes
/// 128 and 127 of 255) with "lifter" at (0, 0, 1). The node's own translation (100, 0, 0) is
/// ignored.
#[test]
fn a_skinned_strip_follows_its_joints() {
    let d = load("deforming.gltf");
    let strip = instance(&d, "skinned");
    assert!(!strip.motion.is_animated());
    assert_eq!(strip.motion.at(0.5), Affine3A::IDENTITY, "the joints alone place a skinned mesh");
    let skin = strip.deformation.as_ref().unwrap().skin().unwrap();
    assert_eq!(skin.joints.len(), 3);

    // At rest (the arm unturned) every vertex is where the mesh has it, except vertex 5, which
    // the lifter raises by its weight.
    let w_lift = 127.0 / 255.0;
    let rest = world_vertices(&d, "skinned", 0.0);
    for (v, &p) in rest.iter().enumerate().take(5) {
        assert_vec(p, d.meshes[strip.mesh].positions[v], &format!("vertex {v} at rest"));
    }
    assert_vec(rest[5], Vec3::new(0.5, 2.0, w_lift), "vertex 5 at rest");

    // At 1 s the arm has turned 90° about (0, 1): relative (x, y − 1) goes to (1 − y, x).
    let at_1 = world_vertices(&d, "skinned", 1.0);
    assert_vec(at_1[0], Vec3::new(-0.5, 0.0, 0.0), "vertex 0 (base)");
    assert_vec(at_1[1], Vec3::new(0.5, 0.0, 0.0), "vertex 1 (base)");
    // (−0.5, 1): 0.2 · (−0.5, 1) + 0.8 · (0, 0.5).
    assert_vec(at_1[2], Vec3::new(-0.1, 0.6, 0.0), "vertex 2 (0.2 base + 0.8 arm)");
    // (0.5, 1): 0.2 · (0.5, 1) + 0.8 · (0, 1.5).
    assert_vec(at_1[3], Vec3::new(0.1, 1.4, 0.0), "vertex 3 (0.2 base + 0.8 arm)");
    assert_vec(at_1[4], Vec3::new(-1.0, 0.5, 0.0), "vertex 4 (arm)");
    // (0.5, 2): the arm takes it to (−1, 1.5, 0), the lifter to (0.5, 2, 1).
    let want5 = Vec3::new(-1.0, 1.5, 0.0) * (1.0 - w_lift) + Vec3::new(0.5, 2.0, 1.0) * w_lift;
    assert_vec(at_1[5], want5, "vertex 5 (arm and lifter, second weight set)");

    // At 0.5 s the slerp is halfway: 45°.
    let (c, s) = (std::f32::consts::FRAC_1_SQRT_2, std::f32::consts::FRAC_1_SQRT_2);
    let at_half = world_vertices(&d, "skinned", 0.5);
    assert_vec(at_half[4], Vec3::new(-0.5 * c - s, 1.0 - 0.5 * s + c, 0.0), "vertex 4 at 0.5 s");
}

/// A skin whose joint is not in the scene, and a skinned node whose mesh has no joint weights,
/// are warned about, and their meshes are placed by their nodes, unskinned.
#[test]
fn skins_that_cannot_apply_are_warned_about() {
    let d = load("deforming.gltf");
    assert_eq!(d.warnings.len(), 2, "{:?}", d.warnings);
    assert!(d.warnings[0].ends_with("skins[1]: joint nodes[6] is not in the scene; meshes it skins are rendered unskinned"), "{}", d.warnings[0]);
    assert!(d.warnings[1].ends_with("meshes[2].primitives[0]: is skinned by skins[0] (nodes[8]) but has no JOINTS_0; rendered unskinned"), "{}", d.warnings[1]);
    for (name, z) in [("unplaced", 7.0), ("unweighted", 9.0)] {
        let inst = instance(&d, name);
        assert!(inst.deformation.is_none(), "{name}");
        assert_eq!(inst.motion.at(0.0).transform_point3(Vec3::ZERO), Vec3::new(0.0, 0.0, z), "{name}");
    }
}

/// The two triangles share a mesh (default weights 0.3, 0.3, which animated weights replace);
/// target 0 moves vertex 2 by +x and tilts its normal, target 1 moves vertex 1 by −2 y. Their
/// nodes' translations still place them.
#[test]
fn animated_morph_weights_follow_step_and_cubic_keys() {
    let d = load("deforming.gltf");
    let base = [Vec3::ZERO, Vec3::X, Vec3::Y];
    let morphed = |w0: f32, w1: f32, z: f32| [base[0], base[1] + Vec3::new(0.0, -2.0, 0.0) * w1, base[2] + Vec3::X * w0].map(|p| p + Vec3::Z * z);
    let check = |name: &str, t: f64, want: [Vec3; 3]| {
        let got = world_vertices(&d, name, t);
        for v in 0..3 {
            assert_vec(got[v], want[v], &format!("{name} vertex {v} at {t} s"));
        }
    };
    // The mesh holds the base shape: animated weights start from it, not from the defaults.
    assert_eq!(d.meshes[instance(&d, "morph_step").mesh].positions, base.to_vec());
    // STEP: (0, 0) until 1 s, then (1, 0.5).
    check("morph_step", 0.0, morphed(0.0, 0.0, 5.0));
    check("morph_step", 0.99, morphed(0.0, 0.0, 5.0));
    check("morph_step", 1.0, morphed(1.0, 0.5, 5.0));
    check("morph_step", 7.0, morphed(1.0, 0.5, 5.0));
    // CUBICSPLINE over [0, 2] s, halfway (s = 0.5, Δt = 2): h00 = h01 = 0.5, h10 = 0.125,
    // h11 = −0.125, so w0 = 0.125 · 2 · 1 + 0.5 · 1 = 0.75 and w1 = 0.5 · 1 = 0.5.
    check("morph_cubic", 1.0, morphed(0.75, 0.5, -5.0));
    check("morph_cubic", 2.0, morphed(1.0, 1.0, -5.0));
    // The normal of vertex 2 turns with target 0: (0, 0, 1) + 0.75 (1, 0, 0), normalised.
    let inst = instance(&d, "morph_cubic");
    let pose = inst.deformation.as_ref().unwrap().pose(&d.meshes[inst.mesh], 1.0);
    assert_vec(pose.normals.unwrap()[2], Vec3::new(0.75, 0.0, 1.0).normalize(), "normal of vertex 2 at 1 s");
}

/// Rays meet the skinned strip where its joints put it at the ray's time, and posing the hit
/// gives the moved surface; the scene's bounds hold it at every time.
#[test]
fn rays_see_the_pose_at_their_time() {
    let mut d = load("deforming.gltf");
    d.instances.retain(|i| i.name == "skinned");
    d.cameras.push(CameraDesc { name: "cam".into(), lens: Lens::Perspective { yfov: 0.8 }, aspect: Some(1.0), motion: Motion::fixed(Affine3A::IDENTITY), lens_keys: None });
    let scene = Scene::build(d, None).unwrap();
    // At 1 s the arm's quad (vertices 2, 3, 5, 4 at (−0.1, 0.6), (0.1, 1.4), (−0.25, 1.75),
    // (−1, 0.5)) covers (−0.6, 0.9); at rest nothing does.
    let down = |x: f32, y: f32, time: f64| scene.intersect(&Ray::new(Vec3::new(x, y, 3.0), -Vec3::Z, time));
    assert!(down(-0.6, 0.9, 0.0).is_none(), "at rest the strip spans |x| ≤ 0.5");
    let hit = down(-0.6, 0.9, 1.0).expect("the turned arm covers (−0.6, 0.9)");
    let sp = scene.pose_hit(&hit, 1.0);
    // Vertex 5 is lifted to z ≈ 0.5, so the arm's triangles slope up towards it.
    assert!((sp.p - Vec3::new(-0.6, 0.9, 3.0 - hit.t)).length() < 1e-5 && (0.0..0.5).contains(&sp.p.z), "{:?} at t {}", sp.p, hit.t);
    // Between keys, too (at 0.7 s the arm has turned 63°: its quad spans (−0.28, 0.64),
    // (0.28, 1.36), (−0.08, 1.95), (−1.12, 1.01)); and the strip's old place is empty there.
    assert!(down(-0.6, 1.1, 0.7 + 0.4 * KEY_STEP).is_some());
    assert!(down(-0.6, 1.1, 0.0).is_none());
    assert!(down(0.3, 1.8, 0.7 + 0.4 * KEY_STEP).is_none());
    assert!(down(0.3, 1.8, 0.0).is_some());
    let b = scene.accel.world_bounds();
    for t in [0.0, 0.3, 0.5, 1.0] {
        let pb = scene.accel.instance_bounds(0, t);
        assert!(b.min.cmple(pb.min).all() && pb.max.cmple(b.max).all(), "{pb:?} at {t} outside {b:?}");
    }
}

/// An emissive quad whose right edge a morph target slides from x = −0.5 at 0 s to 0.5 at 1 s
/// (weight LINEAR 0 → 1), seen through an orthographic camera of half height 1 on an 8 × 8
/// film: pixel column i spans x ∈ [−1 + i/4, −0.75 + i/4]. With the shutter open over the
/// whole frame, a pixel's value is the fraction of its area and of the second that the quad
/// covers it: ∫₀¹ clamp((e(t) − x₀)/0.25, 0, 1) dt. Vertices move linearly, so the key blend
/// is exact. Without shutter each frame sees the edge where it is at the frame's time. The
/// image does not depend on the number of threads that build and share the posed blocks.
#[test]
fn motion_blur_integrates_the_deformation() {
    let sliding_edge = || {
        let positions = vec![Vec3::new(-1.0, -1.0, -1.0), Vec3::new(-0.5, -1.0, -1.0), Vec3::new(-0.5, 1.0, -1.0), Vec3::new(-1.0, 1.0, -1.0)];
        let quad = TriangleMesh::new("quad", positions, vec![[0, 1, 2], [0, 2, 3]]);
        let slide = MorphTarget { positions: Some(vec![Vec3::ZERO, Vec3::X, Vec3::X, Vec3::ZERO]), ..MorphTarget::default() };
        let weights = Track { interpolation: Interpolation::Linear, times: vec![0.0, 1.0], values: vec![0.0, 1.0] };
        let mut instance = Instance::new("quad", 0, 0, Motion::fixed(Affine3A::IDENTITY));
        instance.deformation = Some(Arc::new(Deformation::new(Some(Morph { targets: vec![slide], weights: vec![weights] }), None)));
        let glow = MaterialDesc { emission: Rgb::ONE, base_color: Rgb::ZERO, metallic: 0.0, specular: 0.0, ..MaterialDesc::default() };
        let desc = SceneDesc {
            source: "sliding-edge".into(),
            meshes: vec![quad],
            instances: vec![instance],
            materials: vec![glow],
            cameras: vec![CameraDesc { name: "cam".into(), lens: Lens::Orthographic { ymag: 1.0 }, aspect: Some(1.0), motion: Motion::fixed(Affine3A::IDENTITY), lens_keys: None }],
            ..SceneDesc::default()
        };
        let mut scene = Scene::build(desc, None).unwrap();
        scene.set_resolution(8, 8);
        scene
    };
    let scene = sliding_edge();
    let columns = |time: TimeDomain, frame: u32, spp: u32| -> Vec<(f64, f64)> {
        let s = RenderSettings { width: 8, height: 8, spp_start: 0, spp_count: spp, max_depth: 2, seed: 9, nee: true, time };
        let film = render_frame(&scene, frame, &s).film;
        (0..8)
            .map(|x| {
                let v: Vec<f64> = (0..8).map(|y| film.sums[3 * (y * 8 + x)] / spp as f64).collect();
                let m = v.iter().sum::<f64>() / 8.0;
                (m, (v.iter().map(|a| (a - m).powi(2)).sum::<f64>() / 7.0 / 8.0).sqrt())
            })
            .collect()
    };
    let coverage = |x0: f64, t0: f64, t1: f64| {
        let steps = 100_000;
        (0..steps).map(|k| ((-0.5 + t0 + (t1 - t0) * (k as f64 + 0.5) / steps as f64 - x0) / 0.25).clamp(0.0, 1.0)).sum::<f64>() / steps as f64
    };
    // Whole-second shutter at 1 fps.
    let blurred = columns(TimeDomain::new(1.0, 1.0), 0, 512);
    for (i, &(m, se)) in blurred.iter().enumerate() {
        let want = coverage(-1.0 + 0.25 * i as f64, 0.0, 1.0);
        // Each sample is 0 or 1: the per-pixel spread gives the error of the column mean.
        let se = se.max((want * (1.0 - want) / (512.0 * 8.0)).sqrt()).max(1e-9);
        assert!((m - want).abs() <= 5.0 * se + 1e-9, "column {i}: {m} against {want} (se {se})");
    }
    // The blur is there: the columns the edge sweeps are neither 0 nor 1.
    assert!(blurred[3].0 > 0.2 && blurred[3].0 < 0.9 && blurred[5].0 > 0.05 && blurred[5].0 < 0.5, "{blurred:?}");
    // The same image on fresh scenes (empty block caches) with one thread and with three.
    let s = RenderSettings { width: 8, height: 8, spp_start: 0, spp_count: 64, max_depth: 2, seed: 4, nee: true, time: TimeDomain::new(1.0, 1.0) };
    let one = with_threads(1, || render_frame(&sliding_edge(), 0, &s).film.sums);
    let three = with_threads(3, || render_frame(&sliding_edge(), 0, &s).film.sums);
    assert_eq!(one, three);
    // Instant shutter, frame 2 of 4 fps (t = 0.5 s): the edge is at x = 0, between columns 3 and 4.
    let still = columns(TimeDomain::new(4.0, 0.0), 2, 16);
    for (i, &(m, _)) in still.iter().enumerate() {
        assert_eq!(m, if i < 4 { 1.0 } else { 0.0 }, "column {i} at 0.5 s: {still:?}");
    }
}

/// A deforming emitter is sampled at its pose at the path's time: light points are chosen by
/// the rest pose's triangle areas, and their density must use the posed areas. A square light
/// over a white Lambertian floor has one corner pulled out by a morph target, so that at the
/// frame's time one of its two triangles has three times its rest area and the other keeps its
/// own. Next-event estimation with MIS and pure BSDF sampling must then agree; with the rest
/// areas in the density, the pulled triangle's light would count a third (NEE 0.078 against
/// 0.146 when tried).
#[test]
fn light_sampling_follows_a_deforming_emitter() {
    let floor = TriangleMesh::new(
        "floor",
        vec![Vec3::new(-3.0, 0.0, 3.0), Vec3::new(3.0, 0.0, 3.0), Vec3::new(3.0, 0.0, -3.0), Vec3::new(-3.0, 0.0, -3.0)],
        vec![[0, 1, 2], [0, 2, 3]],
    );
    // Facing down (clockwise seen from above); triangle 0 is (0, 1, 2), whose corner 1 moves.
    let light = TriangleMesh::new(
        "light",
        vec![Vec3::new(-0.3, 1.0, -0.3), Vec3::new(0.3, 1.0, -0.3), Vec3::new(0.3, 1.0, 0.3), Vec3::new(-0.3, 1.0, 0.3)],
        vec![[0, 1, 2], [0, 2, 3]],
    );
    // Corner 1 moves 0.6 along x per unit weight; the weight goes LINEAR from 0 to 2 over
    // [0, 1] s and then holds: triangle 0's area grows from 0.18 to 0.18 + 0.5 · 1.2 · 0.6 = 0.54.
    let pull = MorphTarget { positions: Some(vec![Vec3::ZERO, Vec3::X * 0.6, Vec3::ZERO, Vec3::ZERO]), ..MorphTarget::default() };
    let weights = Track { interpolation: Interpolation::Linear, times: vec![0.0, 1.0], values: vec![0.0, 2.0] };
    let mut light_instance = Instance::new("light", 1, 1, Motion::fixed(Affine3A::IDENTITY));
    light_instance.deformation = Some(Arc::new(Deformation::new(Some(Morph { targets: vec![pull], weights: vec![weights] }), None)));
    let white = MaterialDesc { base_color: Rgb::splat(0.8), metallic: 0.0, specular: 0.0, ..MaterialDesc::default() };
    let glow = MaterialDesc { emission: Rgb::splat(5.0), base_color: Rgb::ZERO, metallic: 0.0, specular: 0.0, ..MaterialDesc::default() };
    let camera = Affine3A::from_translation(Vec3::new(0.0, 2.0, 2.5)) * Affine3A::from_rotation_x(-0.6);
    let desc = SceneDesc {
        source: "pulled-light".into(),
        meshes: vec![floor, light],
        instances: vec![Instance::new("floor", 0, 0, Motion::fixed(Affine3A::IDENTITY)), light_instance],
        materials: vec![white, glow],
        cameras: vec![CameraDesc { name: "cam".into(), lens: Lens::Perspective { yfov: 0.9 }, aspect: Some(1.0), motion: Motion::fixed(camera), lens_keys: None }],
        ..SceneDesc::default()
    };
    let mut scene = Scene::build(desc, None).unwrap();
    scene.set_resolution(16, 16);
    let area = |prim: u32, t: f64| scene.accel.pose(1, prim, 0.3, 0.3, t).triangle_area;
    assert!((area(0, 1.5) / area(0, 0.0) - 3.0).abs() < 1e-4 && (area(1, 1.5) - area(1, 0.0)).abs() < 1e-6, "{} {} {} {}", area(0, 0.0), area(0, 1.5), area(1, 0.0), area(1, 1.5));
    // Frame 3 at 2 fps is at 1.5 s: weight 2, triangle 0 three times its rest area.
    // The image mean and its standard error over independent passes (seeds).
    let mean = |nee: bool, spp: u32| -> (f64, f64) {
        let passes: Vec<f64> = (0..8)
            .map(|seed| {
                let s = RenderSettings { width: 16, height: 16, spp_start: 0, spp_count: spp, max_depth: 2, seed, nee, time: TimeDomain::new(2.0, 0.0) };
                let film = render_frame(&scene, 3, &s).film;
                film.sums.chunks(3).map(|c| c[1]).sum::<f64>() / (spp as f64 * 256.0)
            })
            .collect();
        let m = passes.iter().sum::<f64>() / 8.0;
        (m, (passes.iter().map(|a| (a - m).powi(2)).sum::<f64>() / 7.0 / 8.0).sqrt())
    };
    let (with_nee, se_nee) = mean(true, 32);
    let (without, se_bsdf) = mean(false, 256);
    let se = (se_nee * se_nee + se_bsdf * se_bsdf).sqrt();
    assert!((with_nee - without).abs() < 4.0 * se, "NEE {with_nee} ± {se_nee}, BSDF sampling {without} ± {se_bsdf}");
    assert!(se < 0.01 * without, "too noisy to tell: se {se} of {without}");
}
