//! KHR_materials_clearcoat on tests/data/gltf/clearcoat.gltf (made by make_files.py there): the
//! importer reads factors and textures and warns about what it cannot map, and a smooth coat
//! over black, lit by the default environment of radiance 1, shows exactly its Fresnel share.

use crate::common;

use pathsweep_core::glam::{Vec2, Vec3};
use pathsweep_core::material::fresnel::schlick_f;
use pathsweep_core::material::{bsdf_at, Coated, SurfaceBsdf};
use pathsweep_core::render::{render_frame, RenderSettings};
use pathsweep_core::scene::gltf_import::load_gltf;
use pathsweep_core::scene::{Scene, SceneDesc};
use pathsweep_core::time::TimeDomain;

const FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/gltf/clearcoat.gltf");

fn coat_at(d: &SceneDesc, material: &str, uv: Vec2) -> Coated {
    match common::material_bsdf(d, material, uv) {
        SurfaceBsdf::Coated(c) => c,
        other => panic!("{material}: {other:?} is not coated"),
    }
}

#[test]
fn factors_and_textures_are_read_and_the_rest_is_warned_about() {
    let d = load_gltf(FILE).unwrap();
    let warnings = |material: &str| common::material_warnings(&d, material);
    assert!(warnings("varnished_black").is_empty() && warnings("satin").is_empty(), "{:?}", d.warnings);
    let varnish = coat_at(&d, "varnished_black", Vec2::splat(0.5));
    assert_eq!((varnish.weight, varnish.alpha), (0.8, 0.0), "a smooth coat of weight 0.8");
    // The texture is 2 × 1 texels: R 64/255 then 1, G 128/255; read at the texels' centres.
    for (u, r) in [(0.25, 64.0 / 255.0), (0.75, 1.0)] {
        let satin = coat_at(&d, "satin", Vec2::new(u, 0.5));
        let roughness = 0.6 * 128.0 / 255.0;
        assert!((satin.weight - r).abs() < 1e-5, "u {u}: weight {}", satin.weight);
        assert!((satin.alpha - roughness * roughness).abs() < 1e-5, "u {u}: α {}", satin.alpha);
    }
    assert!(!pathsweep_core::material::uniform_bsdf(&d.materials[1]).is_some(), "a textured coat differs from point to point");
    let glass = warnings("coated_glass");
    assert!(glass.len() == 1 && glass[0].contains("not supported on transmissive materials"), "{glass:?}");
    assert!(matches!(bsdf_at(&d.materials[2], &d.textures, Vec2::ZERO), SurfaceBsdf::ThinDielectric(_)), "the coat is ignored: a thin wall");
    let bad = warnings("bad_coat");
    assert!(bad.len() == 1 && bad[0].contains("clearcoatFactor"), "{bad:?}");
    assert_eq!(d.materials[3].clearcoat, 0.0);
    assert!(d.warnings.iter().all(|w| !w.contains("KHR_materials_clearcoat is not supported;")), "{:?}", d.warnings);
    assert!(d.material_mappings[0].contains("clear coat 0.8 smooth"), "{}", d.material_mappings[0]);
}

#[test]
fn a_smooth_coat_over_black_reflects_its_fresnel_share_of_the_environment() {
    // Each camera ray meets the floor at cos θ = −d.y and its mirror ray sees radiance 1: the
    // pixel is 0.8 · Schlick(0.04, cos θ), here about 0.034. A coat blended by cos θi, or not
    // at all, or a missed 0.8 would be off by far more than the 0.3 % allowed.
    let scene = Scene::build(load_gltf(FILE).unwrap(), None).unwrap();
    assert!(scene.warnings.iter().any(|w| w.contains("no light")), "{:?}", scene.warnings);
    let w = 16u32;
    let s = RenderSettings { width: w, height: w, spp_start: 0, spp_count: 16, max_depth: 8, seed: 3, nee: true, time: TimeDomain::new(30.0, 0.0) };
    let film = render_frame(&scene, 0, &s).film.scaled(1.0 / 16.0);
    let camera = scene.camera.with_resolution(w, w);
    let (mut got, mut want) = (0.0f64, 0.0f64);
    for y in 0..w {
        for x in 0..w {
            let d: Vec3 = camera.generate_ray(Vec2::new(x as f32 + 0.5, y as f32 + 0.5), 0.0).d;
            want += 0.8 * schlick_f(0.04, 1.0, -d.y) as f64;
            got += film[((y * w + x) * 3) as usize] as f64;
        }
    }
    assert!((got - want).abs() < 3e-3 * want, "image sum {got}, want {want}");
}
