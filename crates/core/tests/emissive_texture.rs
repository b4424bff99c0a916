//! An emissiveTexture multiplies emission both where paths hit the emitter and in light sampling.

use pathsweep_core::camera::Lens;
use pathsweep_core::animation::Motion;
use pathsweep_core::geometry::accel::Instance;
use pathsweep_core::geometry::TriangleMesh;
use pathsweep_core::material::texture::Wrap;
use pathsweep_core::material::{MaterialDesc, Texture, TextureRef};
use pathsweep_core::math::{Affine3A, Rgb, Vec2, Vec3, Vec4};
use pathsweep_core::render::{render_frame, RenderSettings};
use pathsweep_core::scene::{CameraDesc, Scene, SceneDesc};
use pathsweep_core::time::TimeDomain;

fn scene(floor: bool) -> Scene {
    // Left half of the texture emits 4, right half 0: the wall's mean emission is 2.
    let tex = Texture {
        name: "halves".into(),
        width: 8,
        height: 1,
        texels: (0..8).map(|i| if i < 4 { Vec4::new(4.0, 4.0, 4.0, 1.0) } else { Vec4::ZERO }).collect(),
        wrap_s: Wrap::Clamp,
        wrap_t: Wrap::Clamp,
    };
    let mut wall = TriangleMesh::new(
        "wall",
        vec![Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 0.0, -1.0), Vec3::new(1.0, 2.0, -1.0), Vec3::new(-1.0, 2.0, -1.0)],
        vec![[0, 1, 2], [0, 2, 3]],
    );
    wall.uvs = Some(vec![Vec2::new(0.0, 1.0), Vec2::new(1.0, 1.0), Vec2::new(1.0, 0.0), Vec2::new(0.0, 0.0)]);
    let emitter = MaterialDesc {
        name: "wall".into(),
        base_color: Rgb::ZERO,
        metallic: 0.0,
        specular: 0.0,
        emission: Rgb::ONE,
        emissive_texture: Some(TextureRef::new(0)),
        ..MaterialDesc::default()
    };
    let mut meshes = vec![wall];
    let mut instances = vec![Instance::new("wall", 0, 0, Motion::fixed(Affine3A::IDENTITY))];
    let mut materials = vec![emitter];
    if floor {
        // A huge white Lambert floor at y = 0 facing up, lit by the wall.
        meshes.push(TriangleMesh::new(
            "floor",
            vec![Vec3::new(-50.0, 0.0, 50.0), Vec3::new(50.0, 0.0, 50.0), Vec3::new(50.0, 0.0, -50.0), Vec3::new(-50.0, 0.0, -50.0)],
            vec![[0, 1, 2], [0, 2, 3]],
        ));
        instances.push(Instance::new("floor", 1, 1, Motion::fixed(Affine3A::IDENTITY)));
        materials.push(MaterialDesc { name: "floor".into(), base_color: Rgb::ONE, metallic: 0.0, specular: 0.0, ..MaterialDesc::default() });
    }
    let cam = if floor {
        Affine3A::look_at_rh(Vec3::new(0.0, 1.0, 1.0), Vec3::new(0.0, 0.0, -0.5), Vec3::Y).inverse()
    } else {
        Affine3A::from_translation(Vec3::new(0.0, 1.0, 1.0))
    };
    let desc = SceneDesc {
        source: "emissive-texture".into(),
        meshes,
        instances,
        materials,
        textures: vec![tex],
        cameras: vec![CameraDesc { name: "c".into(), lens: Lens::Perspective { yfov: 0.5 }, aspect: Some(1.0), motion: Motion::fixed(cam), lens_keys: None }],
        ..SceneDesc::default()
    };
    Scene::build(desc, None).unwrap()
}

fn render(scene: &Scene, nee: bool, depth: u32) -> Vec<f64> {
    let s = RenderSettings { width: 16, height: 16, spp_start: 0, spp_count: 256, max_depth: depth, seed: 2, nee, time: TimeDomain::new(30.0, 0.0) };
    render_frame(scene, 0, &s).film.scaled(1.0 / 256.0).iter().map(|&v| v as f64).collect()
}

#[test]
fn seen_directly_the_texture_shows() {
    let img = render(&scene(false), true, 1);
    // Column 2 looks at the left (bright) half, column 13 at the right (dark) half.
    let at = |x: usize, y: usize| img[(y * 16 + x) * 3];
    assert!(at(2, 8) > 3.9 && at(13, 8) < 0.1, "{} {}", at(2, 8), at(13, 8));
}

#[test]
fn light_sampling_and_bsdf_sampling_see_the_same_texture() {
    let s = scene(true);
    let (a, b) = (render(&s, true, 2), render(&s, false, 2));
    let (ma, mb) = (a.iter().sum::<f64>() / a.len() as f64, b.iter().sum::<f64>() / b.len() as f64);
    // Without the texture in light sampling, NEE would see emission 1 everywhere (mean 1 vs 2).
    assert!((ma - mb).abs() < 0.03 * mb, "NEE {ma} vs BSDF sampling {mb}");
    assert!(ma > 0.01);
}
