//! Orthographic cameras: parallel rays from a film plane of half height `ymag`. Looking straight
//! down at a Lambertian floor under a point light, each pixel sees the floor point right below
//! it, whose radiance is albedo / π · I · cos θ / r², so the image is that function of the
//! pixel's position on the film plane (a pinhole camera would see other points).

use pathsweep_core::animation::Motion;
use pathsweep_core::camera::{Camera, Lens};
use pathsweep_core::geometry::accel::Instance;
use pathsweep_core::geometry::TriangleMesh;
use pathsweep_core::material::MaterialDesc;
use pathsweep_core::math::{Affine3A, Quat, Rgb, Vec2, Vec3};
use pathsweep_core::render::{render_frame, RenderSettings};
use pathsweep_core::scene::{CameraDesc, PunctualKind, PunctualLightDesc, Scene, SceneDesc};
use pathsweep_core::time::TimeDomain;

const ALBEDO: f32 = 0.5;
const INTENSITY: f32 = 4.0;
const LIGHT: Vec3 = Vec3::new(0.7, 1.5, -0.4);
/// Half the film plane's height (and width: the film is square).
const YMAG: f32 = 2.0;

fn looking_down(height: f32) -> Affine3A {
    Affine3A::from_rotation_translation(Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2), Vec3::new(0.0, height, 0.0))
}

fn scene() -> Scene {
    scene_with(MaterialDesc { name: "floor".into(), base_color: Rgb::splat(ALBEDO), metallic: 0.0, specular: 0.0, ..MaterialDesc::default() })
}

/// The floor of material `floor` under the bulb, seen from above.
fn scene_with(floor_material: MaterialDesc) -> Scene {
    let p = |x: f32, z: f32| Vec3::new(x, 0.0, z);
    let floor = TriangleMesh::new("floor", vec![p(-50.0, -50.0), p(50.0, -50.0), p(50.0, 50.0), p(-50.0, 50.0)], vec![[0, 2, 1], [0, 3, 2]]);
    let desc = SceneDesc {
        source: "orthographic".into(),
        meshes: vec![floor],
        instances: vec![Instance::new("floor", 0, 0, Motion::fixed(Affine3A::IDENTITY))],
        materials: vec![floor_material],
        punctual_lights: vec![PunctualLightDesc {
            name: "bulb".into(),
            kind: PunctualKind::Point,
            intensity: Rgb::splat(INTENSITY),
            motion: Motion::fixed(Affine3A::from_translation(LIGHT)),
            keys: None,
        }],
        cameras: vec![CameraDesc { name: "plan".into(), lens: Lens::Orthographic { ymag: YMAG }, aspect: Some(1.0), motion: Motion::fixed(looking_down(3.0)), lens_keys: None }],
        ..SceneDesc::default()
    };
    Scene::build(desc, None).unwrap()
}

/// The largest relative error of frame `frame` (at 30 fps) against albedo / π · I · cos θ / r²
/// of the floor point below each pixel.
fn worst_pixel_error(scene: &Scene, frame: u32, albedo: f32) -> f64 {
    let w = 16u32;
    let spp = 64;
    let s = RenderSettings { width: w, height: w, spp_start: 0, spp_count: spp, max_depth: 8, seed: 9, nee: true, time: TimeDomain::new(30.0, 0.0) };
    let film = render_frame(scene, frame, &s).film.scaled(1.0 / spp as f64);
    let pixel = 2.0 * YMAG / w as f32;
    let mut worst = 0.0f64;
    for j in 0..w {
        for i in 0..w {
            // The camera looks down −Y with its +Y along −Z: film x runs along +X, film y along +Z.
            // The pixel's mean over its square, by a fine midpoint rule.
            let n = 8;
            let mut want = 0.0f64;
            for a in 0..n {
                for b in 0..n {
                    let x = -YMAG + (i as f32 + (a as f32 + 0.5) / n as f32) * pixel;
                    let z = -YMAG + (j as f32 + (b as f32 + 0.5) / n as f32) * pixel;
                    let to_light = LIGHT - Vec3::new(x, 0.0, z);
                    let r2 = to_light.length_squared();
                    want += (albedo / std::f32::consts::PI * INTENSITY * (to_light.y / r2.sqrt()) / r2) as f64;
                }
            }
            want /= (n * n) as f64;
            let got = film[((j * w + i) * 3) as usize] as f64;
            worst = worst.max((got - want).abs() / want);
        }
    }
    worst
}

#[test]
fn each_pixel_sees_the_floor_right_below_it() {
    // Jittered samples within each pixel: a few per cent where the light is closest.
    let worst = worst_pixel_error(&scene(), 0, ALBEDO);
    assert!(worst < 0.03, "worst relative pixel error {worst}");
}

/// An animated base colour (KHR_animation_pointer's baseColorFactor): each frame's floor has the
/// albedo of its own time (LINEAR 0.2 → 0.8 over 1 s), not the static one.
#[test]
fn an_animated_base_colour_is_taken_at_each_frames_time() {
    use pathsweep_core::animation::{Interpolation, Track};
    use pathsweep_core::material::FactorKeys;
    let ramp = Track { interpolation: Interpolation::Linear, times: vec![0.0, 1.0], values: vec![Vec3::splat(0.2), Vec3::splat(0.8)] };
    let keys = FactorKeys { base_color: Some(ramp), ..FactorKeys::default() };
    let floor = MaterialDesc { name: "floor".into(), base_color: Rgb::splat(ALBEDO), metallic: 0.0, specular: 0.0, factor_keys: Some(Box::new(keys)), ..MaterialDesc::default() };
    let scene = scene_with(floor);
    for (frame, albedo) in [(0, 0.2f32), (15, 0.5), (30, 0.8)] {
        let worst = worst_pixel_error(&scene, frame, albedo);
        assert!(worst < 0.03, "frame {frame}: worst relative pixel error {worst} against albedo {albedo}");
    }
}

#[test]
fn rays_are_parallel_and_project_inverts_them() {
    let camera = Camera::new(Motion::fixed(looking_down(3.0)), Lens::Orthographic { ymag: YMAG }, 32, 16);
    let forward = -Vec3::Y;
    for film in [Vec2::new(0.0, 0.0), Vec2::new(16.0, 8.0), Vec2::new(31.5, 2.25)] {
        let ray = camera.generate_ray(film, 0.0);
        assert!((ray.d - forward).length() < 1e-6, "{film}: direction {}", ray.d);
        assert!((ray.o.y - 3.0).abs() < 1e-6, "{film}: rays start on the film plane, {}", ray.o);
        // The film is twice as wide as high: x spans ±2 · YMAG, y ±YMAG (along +Z at the bottom).
        let want = Vec3::new((film.x / 32.0 * 2.0 - 1.0) * 2.0 * YMAG, 3.0, (film.y / 16.0 * 2.0 - 1.0) * YMAG);
        assert!((ray.o - want).length() < 1e-5, "{film}: origin {} want {want}", ray.o);
        let seen = camera.project(ray.at(2.5), 0.0).expect("in view");
        assert!((seen.film - film).length() < 1e-4, "{film}: projected to {}", seen.film);
        assert!((seen.dist - 2.5).abs() < 1e-5 && (seen.dir - forward).length() < 1e-5, "{seen:?}");
        assert!((seen.importance * camera.pixel_area(0.0) - 1.0).abs() < 1e-5, "{}", seen.importance);
    }
    assert!(camera.project(Vec3::new(0.0, 4.0, 0.0), 0.0).is_none(), "behind the film plane");
    assert!(camera.project(Vec3::new(9.0, 0.0, 0.0), 0.0).is_none(), "beside the film");
}
