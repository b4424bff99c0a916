//! Time: motion blur over the shutter, and robust ray offsets on moving instances.

use crate::common;

use pathsweep_core::camera::Lens;
use pathsweep_core::animation::{Interpolation, Motion, NodeGraph, NodeMotion, Track};
use pathsweep_core::geometry::accel::Instance;
use pathsweep_core::geometry::{Accel, TriangleMesh};
use pathsweep_core::material::MaterialDesc;
use pathsweep_core::math::{Affine3A, Quat, Rgb, Vec3};
use pathsweep_core::render::{render_frame, RenderSettings};
use pathsweep_core::rng::SequentialRng;
use pathsweep_core::scene::{CameraDesc, Scene, SceneDesc};
use pathsweep_core::time::TimeDomain;

fn animated(node: NodeMotion) -> Motion {
    let mut g = NodeGraph::default();
    let id = g.add(node, None);
    Motion::from_graph(&g, id)
}

/// An emissive wall in front of the camera that jumps out of view at t = 0.5 s (STEP key).
fn jumping_wall() -> Scene {
    let quad = TriangleMesh::new(
        "wall",
        vec![Vec3::new(-50.0, -50.0, -5.0), Vec3::new(50.0, -50.0, -5.0), Vec3::new(50.0, 50.0, -5.0), Vec3::new(-50.0, 50.0, -5.0)],
        vec![[0, 1, 2], [0, 2, 3]],
    );
    let mut node = NodeMotion::fixed("wall", Affine3A::IDENTITY);
    node.translation = Some(Track { interpolation: Interpolation::Step, times: vec![0.0, 0.5], values: vec![Vec3::ZERO, Vec3::new(1000.0, 0.0, 0.0)] });
    let mat = MaterialDesc { emission: Rgb::new(2.0, 1.0, 0.5), base_color: Rgb::ZERO, metallic: 0.0, specular: 0.0, ..MaterialDesc::default() };
    let desc = SceneDesc {
        source: "jumping-wall".into(),
        meshes: vec![quad],
        instances: vec![Instance::new("wall", 0, 0, animated(node))],
        materials: vec![mat],
        cameras: vec![CameraDesc { name: "cam".into(), lens: Lens::Perspective { yfov: 0.8 }, aspect: Some(1.0), motion: Motion::fixed(Affine3A::IDENTITY), lens_keys: None }],
        ..SceneDesc::default()
    };
    Scene::build(desc, None).unwrap()
}

fn mean_red(scene: &Scene, frame: u32, time: TimeDomain, spp: u32) -> (f64, f64) {
    let s = RenderSettings { width: 8, height: 8, spp_start: 0, spp_count: spp, max_depth: 4, seed: 3, nee: true, time };
    let r = render_frame(scene, frame, &s);
    let vals: Vec<f64> = r.film.sums.chunks(3).map(|c| c[0] / spp as f64).collect();
    common::mean_and_standard_error(&vals)
}

#[test]
fn shutter_averages_over_time() {
    let scene = jumping_wall();
    // Instant shutter at t = 0: the wall is there.
    let (m, _) = mean_red(&scene, 0, TimeDomain::new(1.0, 0.0), 4);
    assert!((m - 2.0).abs() < 1e-6, "{m}");
    // Frame 1 opens at t = 1 s: the wall is gone.
    let (m, _) = mean_red(&scene, 1, TimeDomain::new(1.0, 0.0), 4);
    assert_eq!(m, 0.0);
    // A full-period shutter on frame 0 sees the wall half of the time: 2 · 0.5 = 1.
    let spp = 256;
    let (m, se) = mean_red(&scene, 0, TimeDomain::new(1.0, 1.0), spp);
    assert!((m - 1.0).abs() < 4.0 * se && se < 0.02, "mean {m} se {se}");
    // Shutter 0.25 at 2 fps: frame 0 covers [0, 0.125] s, all before the jump.
    let (m, _) = mean_red(&scene, 0, TimeDomain::new(2.0, 0.25), 16);
    assert!((m - 2.0).abs() < 1e-6, "{m}");
    // Shutter 0.5 at 1 fps, frame 0 covers [0, 0.5): always before the jump.
    let (m, _) = mean_red(&scene, 0, TimeDomain::new(1.0, 0.4), 16);
    assert!((m - 2.0).abs() < 1e-6, "{m}");
}

/// A closed sphere moving, turning and scaled non-uniformly over time.
fn moving_sphere_accel() -> Accel {
    let mesh = {
        let inward = common::inward_sphere(1.0, 16, 32);
        // Flip to outward winding.
        let idx = inward.indices.iter().map(|t| [t[0], t[2], t[1]]).collect();
        TriangleMesh::new("sphere", inward.positions.clone(), idx)
    };
    let mut node = NodeMotion::fixed("sphere", Affine3A::IDENTITY);
    node.translation = Some(Track { interpolation: Interpolation::Linear, times: vec![0.0, 1.0], values: vec![Vec3::new(-3.0, 0.0, 0.0), Vec3::new(300.0, 20.0, -7.0)] });
    node.rotation = Some(Track { interpolation: Interpolation::Linear, times: vec![0.0, 1.0], values: vec![Quat::IDENTITY, Quat::from_rotation_y(3.0)] });
    node.scale = Some(Track { interpolation: Interpolation::Linear, times: vec![0.0, 1.0], values: vec![Vec3::new(1.0, 2.0, 0.5), Vec3::new(30.0, 3.0, 10.0)] });
    Accel::new(vec![mesh], vec![Instance::new("s", 0, 0, animated(node))])
}

#[test]
fn offsets_on_moving_instances_never_self_intersect() {
    let accel = moving_sphere_accel();
    let tri = accel.meshes[0].triangle_count() as u32;
    let mut rng = SequentialRng::new(9);
    let mut through = 0;
    for _ in 0..20_000 {
        let time = rng.next_f64();
        let prim = (rng.next_u64() % tri as u64) as u32;
        let (mut b1, mut b2) = (rng.next_f32(), rng.next_f32());
        if b1 + b2 > 1.0 {
            b1 = 1.0 - b1;
            b2 = 1.0 - b2;
        }
        let sp = accel.pose(0, prim, b1, b2, time);
        // A random direction on the outer side of the (convex) surface must escape.
        let mut w = Vec3::new(rng.next_f32() - 0.5, rng.next_f32() - 0.5, rng.next_f32() - 0.5).normalize();
        if w.dot(sp.ng) < 0.0 {
            w = -w;
        }
        if w.dot(sp.ng) < 1e-3 {
            continue;
        }
        assert!(accel.intersect(&sp.spawn_ray(w)).is_none(), "self-hit leaving the surface at t = {time}");
        // Going inwards it must reach the far side, not the same triangle at distance ~0.
        if let Some(h) = accel.intersect(&sp.spawn_ray(-w)) {
            assert!(h.prim != prim || h.t > 1e-3, "inward ray re-hit its own triangle at t = {} (time {time}, p {:?}, err {:?})", h.t, sp.p, sp.p_error);
            through += 1;
        }
    }
    assert!(through > 10_000);
}

/// The light-sampling pose (no shading normal) places the point exactly where the full pose
/// does, with the same error bound, face and area; only its frame is built on ng.
#[test]
fn geometric_pose_matches_the_full_pose() {
    let mut accel = moving_sphere_accel();
    let smooth: Vec<Vec3> = accel.meshes[0].positions.iter().map(|p| p.normalize()).collect();
    std::sync::Arc::make_mut(&mut accel.meshes)[0].normals = Some(smooth);
    let tri = accel.meshes[0].triangle_count() as u32;
    let mut rng = SequentialRng::new(4);
    let mut shading_differs = 0;
    for _ in 0..2_000 {
        let time = rng.next_f64();
        let prim = (rng.next_u64() % tri as u64) as u32;
        let (b1, b2) = (rng.next_f32() * 0.5, rng.next_f32() * 0.5);
        let full = accel.pose(0, prim, b1, b2, time);
        let geo = accel.pose_geometric(0, prim, b1, b2, time);
        assert_eq!((full.p, full.p_error, full.ng, full.uv), (geo.p, geo.p_error, geo.ng, geo.uv));
        assert_eq!(full.triangle_area.to_bits(), geo.triangle_area.to_bits());
        assert!(full.frame.n.dot(full.ng) > 0.0);
        shading_differs += (full.frame.n.dot(full.ng) < 0.9999) as u32;
    }
    // The smooth normals really differ from the faces, so the full pose did interpolate them.
    assert!(shading_differs > 1_000, "{shading_differs}");
}

#[test]
fn swept_bounds_cover_every_pose() {
    let accel = moving_sphere_accel();
    let inst = &accel.instances[0];
    let bounds = inst.motion.swept_bounds(&accel.meshes[0].bounds());
    for i in 0..=1000 {
        let t = i as f64 / 1000.0;
        let b = accel.meshes[0].bounds().transformed(&inst.motion.at(t));
        assert!(b.min.cmpge(bounds.min).all() && b.max.cmple(bounds.max).all(), "t = {t}: {b:?} outside {bounds:?}");
    }
}

#[test]
fn bounds_swept_over_a_shutter_cover_its_poses_and_no_more() {
    let accel = moving_sphere_accel();
    let (motion, local) = (&accel.instances[0].motion, accel.meshes[0].bounds());
    let whole = motion.swept_bounds(&local);
    for (a, b) in [(0.2, 0.2 + 0.5 / 24.0), (0.9, 1.3), (-1.0, 0.01), (0.5, 0.5)] {
        let bounds = motion.swept_bounds_over(&local, a, b);
        for i in 0..=200 {
            let t = a + (b - a) * i as f64 / 200.0;
            let posed = local.transformed(&motion.at(t));
            assert!(posed.min.cmpge(bounds.min).all() && posed.max.cmple(bounds.max).all(), "t = {t}: {posed:?} outside {bounds:?}");
        }
        // Tight: a sliver of the path over the animation (the sphere travels 300 units in 1 s,
        // growing to 30), at most the poses' extent and their largest step between samples.
        let (first, last) = (local.transformed(&motion.at(a)), local.transformed(&motion.at(b.min(1.0))));
        let span = first.union(&last).extent().max_element();
        assert!(bounds.extent().x <= 1.1 * span + 0.5 && bounds.extent().x < whole.extent().x, "[{a}, {b}]: {bounds:?} for poses spanning {span}, the whole sweep {whole:?}");
    }
}
