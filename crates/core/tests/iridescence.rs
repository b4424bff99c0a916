//! KHR_materials_iridescence on tests/data/gltf/iridescence.gltf (made by make_files.py there):
//! the importer reads factors and textures and warns about what it cannot map, and a soap film
//! on black, lit by the default environment of radiance 1, reflects a colour that moves with
//! the film's thickness, of about the brightness of the bare Fresnel reflection.

use crate::common;

use pathsweep_core::glam::{Vec2, Vec3};
use pathsweep_core::material::{bsdf_at, uniform_bsdf, Iridescent, SurfaceBsdf};
use pathsweep_core::render::{render_frame, RenderSettings};
use pathsweep_core::scene::gltf_import::load_gltf;
use pathsweep_core::scene::{Scene, SceneDesc};
use pathsweep_core::time::TimeDomain;

const FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/gltf/iridescence.gltf");

fn film_at(d: &SceneDesc, material: &str, uv: Vec2) -> Iridescent {
    match common::material_bsdf(d, material, uv) {
        SurfaceBsdf::Iridescent(i) => i,
        other => panic!("{material}: {other:?} has no film"),
    }
}

#[test]
fn factors_and_textures_are_read_and_the_rest_is_warned_about() {
    let d = load_gltf(FILE).unwrap();
    let warnings = |material: &str| common::material_warnings(&d, material);
    for m in ["soap", "oil"] {
        assert!(warnings(m).is_empty(), "{m}: {:?}", d.warnings);
    }
    let soap = film_at(&d, "soap", Vec2::splat(0.5)).film;
    assert_eq!((soap.strength, soap.ior, soap.thickness), (1.0, 1.33, 450.0));
    assert!(uniform_bsdf(&d.materials[0]).is_some());
    // The texture is 2 × 1 texels, RGBA (188, 64, 0, 128) then white: strength 0.8 × red,
    // thickness mix(100, 400, green) nm (the defaults), both linear.
    let left = film_at(&d, "oil", Vec2::new(0.25, 0.5)).film;
    assert!((left.strength - 0.8 * 188.0 / 255.0).abs() < 1e-5, "{left:?}");
    assert!((left.thickness - (100.0 + 300.0 * 64.0 / 255.0)).abs() < 1e-3, "{left:?}");
    let right = film_at(&d, "oil", Vec2::new(0.75, 0.5)).film;
    assert!((right.strength - 0.8).abs() < 1e-6 && (right.thickness - 400.0).abs() < 1e-3, "{right:?}");
    assert!(uniform_bsdf(&d.materials[1]).is_none(), "a textured film differs from point to point");
    let glass = warnings("film_on_glass");
    assert!(glass.len() == 1 && glass[0].contains("KHR_materials_iridescence is not supported on transmissive"), "{glass:?}");
    let coated = warnings("coated_film");
    assert!(coated.len() == 1 && coated[0].contains("with a clear coat"), "{coated:?}");
    assert!(matches!(bsdf_at(&d.materials[2], &d.textures, Vec2::ZERO), SurfaceBsdf::ThinDielectric(_)));
    assert!(matches!(bsdf_at(&d.materials[3], &d.textures, Vec2::ZERO), SurfaceBsdf::Coated(_)));
    assert!(d.warnings.iter().all(|w| !w.contains("KHR_materials_iridescence is not supported;")), "{:?}", d.warnings);
    assert!(d.material_mappings[0].contains("under an iridescent thin film 1 ior 1.33 thickness 450 nm"), "{}", d.material_mappings[0]);
}

#[test]
fn a_soap_film_on_black_reflects_a_colour_that_moves_with_its_thickness() {
    // On a black base only the specular lobe reflects: without the film about 4-10 % of the
    // environment at these angles, grey; with it a colour whose hue depends on the thickness.
    let render = |thickness: Option<f32>| {
        let mut d = load_gltf(FILE).unwrap();
        match thickness {
            Some(t) => d.materials[0].iridescence_thickness = (100.0, t),
            None => d.materials[0].iridescence = 0.0,
        }
        let scene = Scene::build(d, None).unwrap();
        let (w, spp) = (8u32, 64);
        let s = RenderSettings { width: w, height: w, spp_start: 0, spp_count: spp, max_depth: 4, seed: 5, nee: true, time: TimeDomain::new(30.0, 0.0) };
        let image = render_frame(&scene, 0, &s).film.scaled(1.0 / spp as f64);
        let mut mean = Vec3::ZERO;
        for px in image.chunks(3) {
            mean += Vec3::new(px[0], px[1], px[2]) / (w * w) as f32;
        }
        mean
    };
    let bare = render(None);
    assert!((bare.x - bare.z).abs() < 0.02 * bare.x && bare.x > 0.02 && bare.x < 0.2, "{bare}");
    let (thin, thick) = (render(Some(250.0)), render(Some(450.0)));
    for film in [thin, thick] {
        assert!(film.max_element() < 4.0 * bare.max_element() && film.min_element() >= 0.0, "{film} against {bare}");
    }
    let hue = |c: Vec3| (c.x / c.y, c.z / c.y);
    let (a, b) = (hue(thin), hue(thick));
    assert!((a.0 - b.0).abs() > 0.2 || (a.1 - b.1).abs() > 0.2, "the colour does not move: {thin} vs {thick}");
    assert!((a.0 - 1.0).abs() > 0.1 || (a.1 - 1.0).abs() > 0.1, "a 250 nm film looks grey: {thin}");
}
