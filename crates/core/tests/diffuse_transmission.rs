//! KHR_materials_diffuse_transmission on tests/data/gltf/diffuse_transmission.gltf (made by
//! make_files.py there): the importer reads factors and textures and warns about what it cannot
//! map, and a thin translucent sheet lit from both sides by the default environment of radiance
//! 1 shows exactly what it reflects plus what it transmits, from the front and from behind.

use crate::common;

use pathsweep_core::animation::Motion;
use pathsweep_core::glam::{Affine3A, Quat, Vec2, Vec3};
use pathsweep_core::material::{bsdf_at, uniform_bsdf, SurfaceBsdf, Translucent};
use pathsweep_core::render::{render_frame, RenderSettings};
use pathsweep_core::scene::gltf_import::load_gltf;
use pathsweep_core::scene::{Scene, SceneDesc};
use pathsweep_core::time::TimeDomain;

const FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/gltf/diffuse_transmission.gltf");

fn translucent_at(d: &SceneDesc, material: &str, uv: Vec2) -> Translucent {
    match common::material_bsdf(d, material, uv) {
        SurfaceBsdf::Translucent(t) => t,
        other => panic!("{material}: {other:?} does not transmit diffusely"),
    }
}

#[test]
fn factors_and_textures_are_read_and_the_rest_is_warned_about() {
    let d = load_gltf(FILE).unwrap();
    let warnings = |material: &str| common::material_warnings(&d, material);
    for m in ["leaf", "paper", "glass_leaf"] {
        assert!(warnings(m).is_empty(), "{m}: {:?}", d.warnings);
    }
    let leaf = translucent_at(&d, "leaf", Vec2::splat(0.5));
    assert_eq!((leaf.transmission, leaf.color), (0.4, Vec3::new(0.3, 0.6, 0.9)));
    assert!(uniform_bsdf(&d.materials[0]).is_some());
    // The texture is 2 × 1 texels, RGBA (188, 64, 0, 128) then white: the strength from the
    // linear alpha, the colour in sRGB, multiplying the factors 0.8 and (1, 1, 0.5).
    let left = translucent_at(&d, "paper", Vec2::new(0.25, 0.5));
    assert!((left.transmission - 0.8 * 128.0 / 255.0).abs() < 1e-5, "{}", left.transmission);
    let want = common::first_texel_as_colour();
    assert!((left.color - want).abs().max_element() < 1e-5, "{} vs {want}", left.color);
    let right = translucent_at(&d, "paper", Vec2::new(0.75, 0.5));
    assert!((right.transmission - 0.8).abs() < 1e-6 && (right.color - Vec3::new(1.0, 1.0, 0.5)).abs().max_element() < 1e-6, "{right:?}");
    assert!(uniform_bsdf(&d.materials[1]).is_none(), "a textured translucency differs from point to point");
    let frosted = warnings("frosted_glass");
    assert!(frosted.len() == 1 && frosted[0].contains("under a transmissionFactor below 1"), "{frosted:?}");
    let varnished = warnings("varnished_leaf");
    assert!(varnished.len() == 1 && varnished[0].contains("not supported with a clear coat"), "{varnished:?}");
    for (i, m) in d.materials.iter().enumerate().skip(2) {
        assert!(!m.is_translucent(), "{}: the diffuse transmission is dropped", m.name);
        assert!(!matches!(bsdf_at(m, &d.textures, Vec2::ZERO), SurfaceBsdf::Translucent(_)), "material {i}");
    }
    assert!(matches!(bsdf_at(&d.materials[3], &d.textures, Vec2::ZERO), SurfaceBsdf::Coated(_)));
    assert!(d.warnings.iter().all(|w| !w.contains("KHR_materials_diffuse_transmission is not supported;")), "{:?}", d.warnings);
    assert!(d.material_mappings[0].contains("transmitting 0.4 as Lambertian colour (0.3, 0.6, 0.9)"), "{}", d.material_mappings[0]);
}

#[test]
fn a_translucent_sheet_shows_what_it_reflects_and_transmits_from_either_side() {
    // Radiance 1 from every direction and no specular layer: every pixel is the diffuse
    // reflection's albedo (1 − dt)·baseColor plus the transmission's dt·color, whichever side
    // the camera is on (the sheet is not doubleSided: translucency makes it two-sided). A
    // transmission that the integrator did not follow, a one-sided back or a lost 1 − dt is
    // off by 10 % or more; the image mean's noise is well below the 0.5 % allowed.
    let expected = Vec3::new(0.8, 0.6, 0.3) * 0.6 + Vec3::new(0.3, 0.6, 0.9) * 0.4;
    let front = load_gltf(FILE).unwrap();
    let mut behind = front.clone();
    // Below the floor, looking up at it at about 45 degrees.
    let up = Affine3A::from_rotation_translation(Quat::from_rotation_x(std::f32::consts::FRAC_PI_4), Vec3::new(0.0, -1.0, 1.0));
    behind.cameras[0].motion = Motion::fixed(up);
    for (label, desc) in [("front", front), ("behind", behind)] {
        let scene = Scene::build(desc, None).unwrap();
        assert!(scene.warnings.iter().any(|w| w.contains("no light")), "{:?}", scene.warnings);
        let (w, spp) = (12u32, 128);
        let s = RenderSettings { width: w, height: w, spp_start: 0, spp_count: spp, max_depth: 4, seed: 9, nee: true, time: TimeDomain::new(30.0, 0.0) };
        let image = render_frame(&scene, 0, &s).film.scaled(1.0 / spp as f64);
        for c in 0..3 {
            let mean = image.iter().skip(c).step_by(3).map(|&v| v as f64).sum::<f64>() / (w * w) as f64;
            assert!((mean - expected[c] as f64).abs() < 5e-3 * expected[c] as f64, "{label}, channel {c}: {mean} instead of {}", expected[c]);
        }
    }
}
