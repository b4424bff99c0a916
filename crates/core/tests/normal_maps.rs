//! Normal maps (glTF normalTexture) on tests/data/gltf/normal_map.gltf (made by make_files.py
//! there): the bent shading normal with authored and generated tangents, on plain and mirrored
//! nodes, and the light a Lambertian floor reflects with it.

use pathsweep_core::glam::Vec3;
use pathsweep_core::render::{render_frame, RenderSettings};
use pathsweep_core::scene::gltf_import::load_gltf;
use pathsweep_core::scene::Scene;
use pathsweep_core::time::TimeDomain;

const FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/gltf/normal_map.gltf");
/// The map's one texel, as make_files.py writes it.
const TEXEL: [f32; 3] = [128.0, 191.0, 238.0];

fn scene() -> Scene {
    Scene::build(load_gltf(FILE).unwrap(), None).unwrap()
}

/// The texel's tangent-space normal.
fn texel_normal() -> Vec3 {
    Vec3::from(TEXEL.map(|c| 2.0 * c / 255.0 - 1.0)).normalize()
}

/// The bent normal on a floor facing +Y whose bitangent (the map's +Y) is world −Z and whose
/// tangent is `tangent`.
fn bent(tangent: Vec3) -> Vec3 {
    let m = texel_normal();
    (tangent * m.x - Vec3::Z * m.y + Vec3::Y * m.z).normalize()
}

fn instance(scene: &Scene, name: &str) -> u32 {
    scene.accel.instances.iter().position(|i| i.name == name).unwrap_or_else(|| panic!("no instance {name}")) as u32
}

#[test]
fn the_map_bends_the_shading_normal_towards_its_bitangent_on_plain_and_mirrored_nodes() {
    let scene = scene();
    // A mirroring turns the tangent with the node but not the bitangent, which is −Z in both
    // (the cross product of the world normal and tangent would turn it to +Z).
    for (name, tangent) in [("authored", Vec3::X), ("generated", Vec3::X), ("authored_mirrored", -Vec3::X), ("generated_mirrored", -Vec3::X)] {
        let i = instance(&scene, name);
        for (prim, b1, b2) in [(0, 0.2, 0.3), (1, 0.6, 0.1)] {
            let sp = scene.pose(i, prim, b1, b2, 0.0);
            let want = bent(tangent);
            assert!((sp.frame.n - want).length() < 1e-4, "{name} triangle {prim}: normal {}, want {want}", sp.frame.n);
            assert!((sp.frame.s - tangent).length() < 0.02, "{name}: tangent {}, want {tangent}", sp.frame.s);
            assert!(sp.frame.n.dot(sp.frame.s).abs() < 1e-5 && sp.frame.n.dot(sp.frame.t).abs() < 1e-5, "{name}: frame not orthonormal");
            // The geometry itself is not bent: the geometric normal still faces +Y.
            assert!((sp.ng - Vec3::Y).length() < 1e-6, "{name}: ng {}", sp.ng);
        }
    }
    // Without TEXCOORD_0 the map cannot apply: the interpolated normal shades, with a warning.
    let sp = scene.pose(instance(&scene, "no_uv"), 0, 0.2, 0.3, 0.0);
    assert!((sp.frame.n - Vec3::Y).length() < 1e-6, "no_uv: normal {}", sp.frame.n);
    let warned: Vec<_> = scene.warnings.iter().filter(|w| w.contains("TEXCOORD_0") && w.contains("normalTexture")).collect();
    assert_eq!(warned.len(), 1, "{:?}", scene.warnings);
    assert!(scene.warnings.iter().all(|w| !w.contains("normalTexture is not supported")), "{:?}", scene.warnings);
    let (_, mapping) = scene.info.materials.iter().find(|(n, _)| n == "bumpy").unwrap();
    assert!(mapping.contains("normal"), "{mapping}");
}

/// Direct light of the point light from a Lambertian floor of albedo 1 with shading normal `n`
/// at (x, 0, z): I · max(0, n·ω) / (π r²).
fn reflected(n: Vec3, x: f32, z: f32) -> f64 {
    let to_light = Vec3::new(0.0, 4.0, -4.0) - Vec3::new(x, 0.0, z);
    let r2 = to_light.length_squared();
    (10.0 * n.dot(to_light / r2.sqrt()).max(0.0) / (std::f32::consts::PI * r2)) as f64
}

#[test]
fn a_lambertian_floor_reflects_the_light_its_bent_normal_faces() {
    // The camera looks straight down from 1 m with a 0.05 rad field of view: the image is the
    // square |x|, |z| <= tan(0.025) of the "generated" floor, a plane parallel to the image, so
    // the image mean is the mean of the reflected radiance over that square.
    let scene = scene();
    let spp = 64;
    let s = RenderSettings { width: 16, height: 16, spp_start: 0, spp_count: spp, max_depth: 2, seed: 7, nee: true, time: TimeDomain::new(30.0, 0.0) };
    let film = render_frame(&scene, 0, &s).film.scaled(1.0 / spp as f64);
    let mean = film.iter().step_by(3).map(|&v| v as f64).sum::<f64>() / (16.0 * 16.0);
    let h = 0.025f32.tan();
    let grid = 64;
    let square_mean = |n: Vec3| {
        let at = |k: usize| -h + 2.0 * h * (k as f32 + 0.5) / grid as f32;
        (0..grid * grid).map(|k| reflected(n, at(k % grid), at(k / grid))).sum::<f64>() / (grid * grid) as f64
    };
    let want = square_mean(bent(Vec3::X));
    // Without the map, or with the bitangent turned, the floor would be far darker.
    let unbent = square_mean(Vec3::Y);
    let turned = square_mean((Vec3::X * texel_normal().x + Vec3::Z * texel_normal().y + Vec3::Y * texel_normal().z).normalize());
    assert!(unbent < 0.8 * want && turned < 0.5 * want, "the test must tell them apart: {want} {unbent} {turned}");
    assert!((mean - want).abs() < 0.005 * want, "image mean {mean}, want {want} (unbent {unbent})");
}
