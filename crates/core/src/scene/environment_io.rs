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
