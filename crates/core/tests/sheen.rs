//! KHR_materials_sheen on tests/data/gltf/sheen.gltf (made by make_files.py there): the importer
//! reads factors and textures and warns about what it cannot map, and a sheen over black, lit by
//! the default environment of radiance 1, shows exactly sheenColor times the lobe's albedo.

use crate::common;

use pathsweep_core::glam::{Vec2, Vec3};
use pathsweep_core::material::{bsdf_at, uniform_bsdf, Sheened, SurfaceBsdf};
use pathsweep_core::render::{render_frame, RenderSettings};
use pathsweep_core::scene::gltf_import::load_gltf;
use pathsweep_core::scene::{Scene, SceneDesc};
use pathsweep_core::time::TimeDomain;

const FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/gltf/sheen.gltf");

fn sheen_at(d: &SceneDesc, material: &str, uv: Vec2) -> Sheened {
    match common::material_bsdf(d, material, uv) {
        SurfaceBsdf::Sheened(s) => s,
        other => panic!("{material}: {other:?} has no sheen"),
    }
}

#[test]
fn factors_and_textures_are_read_and_the_rest_is_warned_about() {
    let d = load_gltf(FILE).unwrap();
    let warnings = |material: &str| common::material_warnings(&d, material);
    for m in ["velvet", "cushion", "varnished_velvet"] {
        assert!(warnings(m).is_empty(), "{m}: {:?}", d.warnings);
    }
    let velvet = sheen_at(&d, "velvet", Vec2::splat(0.5));
    assert_eq!((velvet.color, velvet.lobe.roughness), (Vec3::new(1.0, 0.5, 0.25), 0.5));
    assert!(uniform_bsdf(&d.materials[0]).is_some());
    // The texture is 2 × 1 texels, RGBA (188, 64, 0, 128) then white; colour in sRGB, roughness
    // from the linear alpha, both multiplying the factors (1, 1, 0.5) and 0.8.
    let left = sheen_at(&d, "cushion", Vec2::new(0.25, 0.5));
    let want = common::first_texel_as_colour();
    assert!((left.color - want).abs().max_element() < 1e-5, "{} vs {want}", left.color);
    assert!((left.lobe.roughness - 0.8 * 128.0 / 255.0).abs() < 1e-5, "{}", left.lobe.roughness);
    let right = sheen_at(&d, "cushion", Vec2::new(0.75, 0.5));
    assert!((right.color - Vec3::new(1.0, 1.0, 0.5)).abs().max_element() < 1e-6 && (right.lobe.roughness - 0.8).abs() < 1e-6, "{right:?}");
    assert!(uniform_bsdf(&d.materials[1]).is_none(), "a textured sheen differs from point to point");
    assert!(matches!(bsdf_at(&d.materials[2], &d.textures, Vec2::ZERO), SurfaceBsdf::CoatedSheen(c) if c.base.color == velvet.color && c.weight == 1.0));
    let glass = warnings("sheer_glass");
    assert!(glass.len() == 1 && glass[0].contains("KHR_materials_sheen is not supported on transmissive materials"), "{glass:?}");
    assert!(matches!(bsdf_at(&d.materials[3], &d.textures, Vec2::ZERO), SurfaceBsdf::ThinDielectric(_)), "the sheen is ignored: a thin wall");
    let bad = warnings("bad_sheen");
    assert!(bad.len() == 1 && bad[0].contains("sheenColorFactor"), "{bad:?}");
    assert!(!d.materials[4].has_sheen());
    assert!(d.warnings.iter().all(|w| !w.contains("KHR_materials_sheen is not supported;")), "{:?}", d.warnings);
    assert!(d.material_mappings[0].contains("under a Charlie sheen colour (1, 0.5, 0.25) roughness 0.5"), "{}", d.material_mappings[0]);
}

#[test]
fn a_sheen_over_black_reflects_its_albedo_of_the_environment() {
    // Each camera ray meets the floor at cos θ = −d.y; with radiance 1 all around, the pixel is
    // sheenColor · E(cos θ), about 0.10 in red. The image sum's relative standard deviation was
    // 0.45 % at 64 spp over 8 seeds, so about 0.23 % at this sample count; a lobe without its
    // cosine, a halved pdf or a lost colour channel is off by far more than the 1 % allowed.
    let scene = Scene::build(load_gltf(FILE).unwrap(), None).unwrap();
    assert!(scene.warnings.iter().any(|w| w.contains("no light")), "{:?}", scene.warnings);
    let w = 16u32;
    let spp = 256;
    let s = RenderSettings { width: w, height: w, spp_start: 0, spp_count: spp, max_depth: 8, seed: 3, nee: true, time: TimeDomain::new(30.0, 0.0) };
    let film = render_frame(&scene, 0, &s).film.scaled(1.0 / spp as f64);
    let camera = scene.camera.with_resolution(w, w);
    let velvet = sheen_at(&load_gltf(FILE).unwrap(), "velvet", Vec2::ZERO);
    let (mut got, mut want) = ([0.0f64; 3], [0.0f64; 3]);
    for y in 0..w {
        for x in 0..w {
            let d: Vec3 = camera.generate_ray(Vec2::new(x as f32 + 0.5, y as f32 + 0.5), 0.0).d;
            let e = velvet.lobe.albedo(-d.y) as f64;
            for c in 0..3 {
                want[c] += velvet.color[c] as f64 * e;
                got[c] += film[((y * w + x) * 3) as usize + c] as f64;
            }
        }
    }
    for c in 0..3 {
        assert!((got[c] - want[c]).abs() < 1e-2 * want[c], "channel {c}: image sum {}, want {}", got[c], want[c]);
    }
}

#[test]
fn a_file_that_uses_only_the_sheen_gets_no_warning_about_it() {
    let dir = std::env::temp_dir().join(format!("pathsweep-sheen-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("velvet.gltf");
    let json = r#"{"asset": {"version": "2.0"}, "extensionsUsed": ["KHR_materials_sheen"],
        "materials": [{"name": "velvet", "extensions": {"KHR_materials_sheen": {"sheenColorFactor": [1, 1, 1]}}}]}"#;
    std::fs::write(&path, json).unwrap();
    let d = load_gltf(path.to_str().unwrap()).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    assert!(d.materials[0].has_sheen());
    assert!(d.warnings.iter().all(|w| !w.contains("KHR_materials_sheen")), "{:?}", d.warnings);
}
