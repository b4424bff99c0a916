//! Reading equirectangular environment maps (.exr, .hdr) into an [`Environment`].

use crate::error::{SceneError, SceneResult};
use crate::light::environment::Environment;
use crate::math::Rgb;

pub fn load_environment_map(path: &str, rotation_deg: f32) -> SceneResult<Environment> {
    let lower = path.to_ascii_lowercase();
    if !(lower.ends_with(".exr") || lower.ends_with(".hdr")) {
        return Err(SceneError::new(path, "", "environment map must be an equirectangular .exr or .hdr file"));
    }
    let img = image::open(path).map_err(|e| SceneError::new(path, "", format!("cannot read environment map: {e}")))?;
    let rgb = img.to_rgb32f();
    let (w, h) = rgb.dimensions();
    if w == 0 || h == 0 {
        return Err(SceneError::new(path, "", "environment map is empty"));
    }
    let mut texels = Vec::with_capacity((w * h) as usize);
    for (i, p) in rgb.pixels().enumerate() {
        let c = Rgb::new(p[0], p[1], p[2]);
        if !(c.is_finite() && c.min_element() >= 0.0) {
            return Err(SceneError::new(path, format!("pixel ({}, {})", i as u32 % w, i as u32 / w), "environment map has a negative or non-finite value"));
        }
        texels.push(c);
    }
    Ok(Environment::map(w as usize, h as usize, texels, rotation_deg))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;

    #[test]
    fn reads_an_exr_map_and_rejects_bad_files() {
        let dir = std::env::temp_dir().join(format!("pathsweep-env-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("sky.exr");
        // Top half bright blue (+Y), bottom half dark red.
        let (w, h) = (16u32, 8u32);
        let img = image::Rgb32FImage::from_fn(w, h, |_, y| if y < h / 2 { image::Rgb([0.1, 0.2, 3.0]) } else { image::Rgb([0.5, 0.0, 0.0]) });
        image::DynamicImage::ImageRgb32F(img).save(&path).unwrap();
        let env = load_environment_map(path.to_str().unwrap(), 0.0).unwrap();
        assert!((env.radiance(Vec3::Y).z - 3.0).abs() < 1e-6);
        assert!((env.radiance(-Vec3::Y).x - 0.5).abs() < 1e-6);
        let bad = dir.join("sky.txt");
        std::fs::write(&bad, b"nope").unwrap();
        assert!(load_environment_map(bad.to_str().unwrap(), 0.0).is_err());
        let missing = dir.join("missing.exr");
        let e = load_environment_map(missing.to_str().unwrap(), 0.0).unwrap_err();
        assert!(e.to_string().contains("missing.exr"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
