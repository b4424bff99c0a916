//! A directional light (KHR_lights_punctual "directional"): parallel light whose irradiance a
//! Lambertian floor reflects as albedo / π · E · cos θ, and which an occluder anywhere along
//! the light's direction shadows.

use pathsweep_core::camera::Lens;
use pathsweep_core::animation::Motion;
use pathsweep_core::geometry::accel::Instance;
use pathsweep_core::geometry::TriangleMesh;
use pathsweep_core::material::MaterialDesc;
use pathsweep_core::math::{Affine3A, Quat, Rgb, Vec3};
use pathsweep_core::render::{render_frame, RenderSettings};
use pathsweep_core::scene::{CameraDesc, PunctualKind, PunctualLightDesc, Scene, SceneDesc};
use pathsweep_core::time::TimeDomain;

const ALBEDO: f32 = 0.5;
const IRRADIANCE: f32 = 3.0;

fn quad(name: &str, y: f32, half: f32) -> TriangleMesh {
    let p = |x: f32, z: f32| Vec3::new(x, y, z);
    // Counter-clockwise seen from +Y.
    TriangleMesh::new(name, vec![p(-half, -half), p(half, -half), p(half, half), p(-half, half)], vec![[0, 2, 1], [0, 3, 2]])
}

/// A large floor at y = 0 seen from straight above, lit by a sun `zenith` radians from the
/// vertical; with `roof`, a quad far up along the light's way hides the floor from it.
fn scene(zenith: f32, roof: bool) -> Scene {
    let lambert = MaterialDesc { name: "floor".into(), base_color: Rgb::splat(ALBEDO), metallic: 0.0, specular: 0.0, ..MaterialDesc::default() };
    let mut meshes = vec![quad("floor", 0.0, 100.0)];
    let mut instances = vec![Instance::new("floor", 0, 0, Motion::fixed(Affine3A::IDENTITY))];
    // The light travels down −Z of its node: turned by π/2 about X it points down, then tilted
    // about Z by the zenith angle.
    let sun_turn = Quat::from_rotation_z(zenith) * Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2);
    if roof {
        // 50 m up the light's way, wide enough to shadow all the floor in view.
        let towards_sun = sun_turn * Vec3::Z;
        meshes.push(quad("roof", 0.0, 5.0));
        let at = towards_sun * (50.0 / towards_sun.y);
        instances.push(Instance::new("roof", 1, 0, Motion::fixed(Affine3A::from_translation(at))));
    }
    let desc = SceneDesc {
        source: "directional-light".into(),
        meshes,
        instances,
        materials: vec![lambert],
        punctual_lights: vec![PunctualLightDesc {
            name: "sun".into(),
            kind: PunctualKind::Directional,
            intensity: Rgb::splat(IRRADIANCE),
            motion: Motion::fixed(Affine3A::from_quat(sun_turn)),
            keys: None,
        }],
        cameras: vec![CameraDesc {
            name: "above".into(),
            lens: Lens::Perspective { yfov: 0.3 },
            aspect: Some(1.0),
            motion: Motion::fixed(Affine3A::from_rotation_translation(Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2), Vec3::new(0.0, 2.0, 0.0))),
            lens_keys: None,
        }],
        ..SceneDesc::default()
    };
    Scene::build(desc, None).unwrap()
}

fn image_mean(scene: &Scene, depth: u32) -> f64 {
    let spp = 4;
    let s = RenderSettings { width: 16, height: 16, spp_start: 0, spp_count: spp, max_depth: depth, seed: 3, nee: true, time: TimeDomain::new(30.0, 0.0) };
    let film = render_frame(scene, 0, &s).film.scaled(1.0 / spp as f64);
    film.iter().map(|&v| v as f64).sum::<f64>() / film.len() as f64
}

#[test]
fn a_lambertian_floor_reflects_albedo_over_pi_times_the_irradiance_and_the_cosine() {
    for zenith_deg in [0.0f32, 30.0, 60.0] {
        let zenith = zenith_deg.to_radians();
        let scene = scene(zenith, false);
        assert!(scene.environment.is_none(), "a directional light is a light: no default environment");
        let want = (ALBEDO / std::f32::consts::PI * IRRADIANCE * zenith.cos()) as f64;
        // The light is a delta and the floor the only surface: every sample gives exactly this.
        for depth in [2, 8] {
            let got = image_mean(&scene, depth);
            assert!((got - want).abs() < 1e-4 * want, "zenith {zenith_deg}°, depth {depth}: {got}, want {want}");
        }
    }
}

#[test]
fn an_occluder_on_the_lights_way_shadows_the_floor() {
    assert_eq!(image_mean(&scene(30f32.to_radians(), true), 8), 0.0);
}
