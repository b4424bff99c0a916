//! Materials and textures: glTF metallic-roughness plus the KHR extensions we read, mapped
//! one to one onto [`MaterialDesc`]; images decoded to linear float texels.

use std::collections::{BTreeSet, HashMap};
use std::io::Cursor;

use gltf::json;
use gltf::json::material::AlphaMode;
use gltf::json::texture::WrappingMode;
use gltf::json::validation::Checked;

use super::data::{read_uri, view_bytes, Ctx};
use super::pointers::{track_of, MaterialTracks, PointedTracks};
use crate::animation::KeyedColor;
use crate::error::SceneResult;
use crate::material::texture::Wrap;
use crate::material::{self, FactorKeys, MaterialDesc, Texture, TextureRef};
use crate::math::{Affine2, Rgb, Vec2, Vec4};

/// Material extensions that are mapped (everything else on a material gets a warning).
pub(super) const MATERIAL_EXTENSIONS: &[&str] = &[
    "KHR_materials_transmission",
    "KHR_materials_ior",
    "KHR_materials_volume",
    "KHR_materials_specular",
    "KHR_materials_emissive_strength",
    "KHR_materials_clearcoat",
    "KHR_materials_sheen",
    "KHR_materials_anisotropy",
    "KHR_materials_diffuse_transmission",
    "KHR_materials_iridescence",
];

/// Decodes each (texture, colour space) once.
pub(super) struct Textures {
    pub list: Vec<Texture>,
    cache: HashMap<(usize, bool), Option<usize>>,
}

#[inline]
fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn wrap_mode(m: &Checked<WrappingMode>) -> Wrap {
    match m {
        Checked::Valid(WrappingMode::ClampToEdge) => Wrap::Clamp,
        Checked::Valid(WrappingMode::MirroredRepeat) => Wrap::Mirror,
        _ => Wrap::Repeat,
    }
}

impl Textures {
    pub fn new() -> Self {
        Textures { list: Vec::new(), cache: HashMap::new() }
    }

    /// The decoded texture for a material's texture reference, or None (with a warning) when it
    /// cannot be used. `mel` names the material, `slot` the texture slot; `info` is the slot's
    /// texture info as the file has it, for its KHR_texture_transform.
    #[allow(clippy::too_many_arguments)]
    fn get(&mut self, ctx: &Ctx, mel: &str, slot: &str, info: Option<&json::Value>, tex: usize, tex_coord: u32, srgb: bool) -> Option<TextureRef> {
        let (transform, tex_coord_override) = texture_transform(ctx, mel, slot, info);
        // Which sets each slot may read is the material mapping's to report (`mapping_description`).
        let tex_coord = tex_coord_override.unwrap_or(tex_coord);
        let texture = match self.cache.get(&(tex, srgb)) {
            Some(&cached) => cached,
            None => {
                let decoded = self.decode(ctx, mel, slot, tex, srgb);
                self.cache.insert((tex, srgb), decoded);
                decoded
            }
        };
        texture.map(|texture| TextureRef { transform, tex_coord, ..TextureRef::new(texture) })
    }

    fn decode(&mut self, ctx: &Ctx, mel: &str, slot: &str, tex: usize, srgb: bool) -> Option<usize> {
        let tel = format!("textures[{tex}]");
        let Some(t) = ctx.root.textures.get(tex) else {
            ctx.warn(mel, format!("{slot} refers to {tel}, which does not exist; the texture is ignored"));
            return None;
        };
        // EXT_texture_webp names a WebP image, which is preferred; `source` is then a fallback
        // (or absent, when the file requires the extension).
        let webp = ctx.raw_extension("textures", tex, "EXT_texture_webp").and_then(|w| w.get("source")?.as_u64());
        let src = match webp {
            Some(i) if (i as usize) < ctx.root.images.len() => i as usize,
            Some(i) => {
                ctx.warn(&tel, format!("EXT_texture_webp source {i} does not exist; the texture's own source is used"));
                t.source.value()
            }
            None => t.source.value(),
        };
        if src == u32::MAX as usize || src >= ctx.root.images.len() {
            ctx.warn(&tel, format!("texture has no image source (used as {slot} of {mel}); the texture is ignored"));
            return None;
        }
        let iel = format!("images[{src}]");
        let img = &ctx.root.images[src];
        let bytes: Vec<u8> = match (&img.uri, &img.buffer_view) {
            (Some(uri), _) => match read_uri(&ctx.dir, uri) {
                Ok(b) => b,
                Err(m) => {
                    ctx.warn(&iel, format!("{m}; the texture is ignored"));
                    return None;
                }
            },
            (None, Some(v)) => match view_bytes(ctx, v.value()) {
                Ok((b, _)) => b.to_vec(),
                Err(e) => {
                    ctx.warn(&iel, format!("{}: {}; the texture is ignored", e.element, e.message));
                    return None;
                }
            },
            (None, None) => {
                ctx.warn(&iel, "image has neither uri nor bufferView; the texture is ignored");
                return None;
            }
        };
        let mut reader = image::ImageReader::new(Cursor::new(&bytes[..]));
        match img.mime_type.as_ref().and_then(|m| image::ImageFormat::from_mime_type(&m.0)) {
            Some(f) => reader.set_format(f),
            None => {
                reader = match reader.with_guessed_format() {
                    Ok(r) => r,
                    Err(e) => {
                        ctx.warn(&iel, format!("cannot read the image: {e}; the texture is ignored"));
                        return None;
                    }
                }
            }
        }
        let decoded = match reader.decode() {
            Ok(d) => d,
            Err(e) => {
                ctx.warn(&iel, format!("cannot decode the image: {e}; the texture is ignored"));
                return None;
            }
        };
        let rgba = decoded.to_rgba32f();
        let (width, height) = rgba.dimensions();
        if width == 0 || height == 0 {
            ctx.warn(&iel, "image is empty; the texture is ignored");
            return None;
        }
        let texels: Vec<Vec4> = rgba
            .pixels()
            .map(|p| {
                let [r, g, b, a] = p.0;
                if srgb {
                    Vec4::new(srgb_to_linear(r), srgb_to_linear(g), srgb_to_linear(b), a)
                } else {
                    Vec4::new(r, g, b, a)
                }
            })
            .collect();
        let (wrap_s, wrap_t) = match t.sampler.and_then(|s| ctx.root.samplers.get(s.value())) {
            Some(s) => (wrap_mode(&s.wrap_s), wrap_mode(&s.wrap_t)),
            None => (Wrap::Repeat, Wrap::Repeat),
        };
        let name = t
            .name
            .clone()
            .or_else(|| img.name.clone())
            .or_else(|| img.uri.as_ref().filter(|u| !u.starts_with("data:")).cloned())
            .unwrap_or_else(|| tel.clone());
        let name = if srgb { name } else { format!("{name} (linear)") };
        self.list.push(Texture { name, width, height, texels, wrap_s, wrap_t });
        Some(self.list.len() - 1)
    }
}

/// KHR_texture_transform on a texture info (`info`, as the file has it): the map from the
/// mesh's texture coordinates to the texture's, and the texCoord it sets instead of the info's.
/// A property of the wrong type or not finite leaves the texture untransformed, with a warning.
fn texture_transform(ctx: &Ctx, mel: &str, slot: &str, info: Option<&json::Value>) -> (Affine2, Option<u32>) {
    let Some(t) = info.and_then(|i| i.get("extensions")).and_then(|e| e.get("KHR_texture_transform")) else {
        return (Affine2::IDENTITY, None);
    };
    let number = |v: &json::Value| v.as_f64().map(|x| x as f32).filter(|x| x.is_finite());
    let pair = |key: &str, default: Vec2| -> Result<Vec2, String> {
        match t.get(key) {
            None => Ok(default),
            Some(v) => match v.as_array().map(|a| a.iter().map(number).collect::<Option<Vec<f32>>>()) {
                Some(Some(a)) if a.len() == 2 => Ok(Vec2::new(a[0], a[1])),
                _ => Err(format!("{key} {v} is not two finite numbers")),
            },
        }
    };
    let rotation = match t.get("rotation") {
        None => Ok(0.0),
        Some(v) => number(v).ok_or_else(|| format!("rotation {v} is not a finite number")),
    };
    let tex_coord = t.get("texCoord").and_then(|v| v.as_u64()).map(|v| v.min(u32::MAX as u64) as u32);
    match (pair("offset", Vec2::ZERO), rotation, pair("scale", Vec2::ONE)) {
        (Ok(offset), Ok(rotation), Ok(scale)) => (TextureRef::uv_transform(offset, rotation, scale), tex_coord),
        (Err(e), _, _) | (_, Err(e), _) | (_, _, Err(e)) => {
            ctx.warn(mel, format!("KHR_texture_transform on {slot}: {e}; the texture is used untransformed"));
            (Affine2::IDENTITY, tex_coord)
        }
    }
}

fn finite_factor(ctx: &Ctx, mel: &str, what: &str, v: f32, lo: f32, hi: f32, default: f32) -> f32 {
    if !v.is_finite() {
        ctx.warn(mel, format!("{what} {v} is not finite; using {default}"));
        return default;
    }
    if v < lo || v > hi {
        let c = v.clamp(lo, hi);
        ctx.warn(mel, format!("{what} {v} is outside [{lo}, {hi}]; using {c}"));
        return c;
    }
    v
}

fn finite_rgb(ctx: &Ctx, mel: &str, what: &str, v: [f32; 3], hi: f32, default: f32) -> Rgb {
    Rgb::new(
        finite_factor(ctx, mel, what, v[0], 0.0, hi, default),
        finite_factor(ctx, mel, what, v[1], 0.0, hi, default),
        finite_factor(ctx, mel, what, v[2], 0.0, hi, default),
    )
}

/// Names of extensions found inside a material's texture infos, with the slot they are on.
fn nested_extensions(v: &json::Value, slot: &str, out: &mut BTreeSet<(String, String)>) {
    if let Some(obj) = v.as_object() {
        for (k, child) in obj {
            if k == "extensions" {
                if let Some(exts) = child.as_object() {
                    for (name, ext) in exts {
                        if !slot.is_empty() && !MATERIAL_EXTENSIONS.contains(&name.as_str()) {
                            out.insert((name.clone(), slot.to_string()));
                        }
                        // Texture infos inside known extensions (e.g. transmissionTexture).
                        nested_extensions(ext, "", out);
                    }
                }
            } else if k != "extras" && child.is_object() {
                nested_extensions(child, k, out);
            }
        }
    }
}

/// Warns about every extension on material `i` that is not mapped.
fn unsupported_extensions(ctx: &Ctx, i: usize, mel: &str) {
    let Some(raw) = ctx.raw_at("materials", i) else { return };
    if let Some(exts) = raw.get("extensions").and_then(|e| e.as_object()) {
        for name in exts.keys() {
            if !MATERIAL_EXTENSIONS.contains(&name.as_str()) {
                ctx.warn(mel, format!("{name} is not supported; it is ignored"));
            }
        }
    }
    let mut nested = BTreeSet::new();
    nested_extensions(raw, "", &mut nested);
    for (name, slot) in nested {
        if slot.is_empty() {
            continue;
        }
        // Applied wherever a texture is read (and moot where it is not).
        if name == "KHR_texture_transform" {
            continue;
        }
        ctx.warn(mel, format!("{name} (on {slot}) is not supported; it is ignored"));
    }
}

fn load_material(ctx: &Ctx, textures: &mut Textures, i: usize, m: &json::Material, tracks: Option<&MaterialTracks>) -> MaterialDesc {
    let name = m.name.clone().unwrap_or_else(|| format!("material {i}"));
    let mel = match &m.name {
        Some(n) => format!("materials[{i}] (\"{n}\")"),
        None => format!("materials[{i}]"),
    };
    let mel = mel.as_str();
    let mut d = MaterialDesc { name, ..MaterialDesc::default() };
    let pbr = &m.pbr_metallic_roughness;
    let raw = ctx.raw_at("materials", i);
    let raw_pbr = raw.and_then(|r| r.get("pbrMetallicRoughness"));
    let bc = pbr.base_color_factor.0;
    d.base_color = finite_rgb(ctx, mel, "baseColorFactor", [bc[0], bc[1], bc[2]], 1.0, 1.0);
    let alpha = bc[3];
    d.metallic = finite_factor(ctx, mel, "metallicFactor", pbr.metallic_factor.0, 0.0, 1.0, 1.0);
    d.roughness = finite_factor(ctx, mel, "roughnessFactor", pbr.roughness_factor.0, 0.0, 1.0, 1.0);
    if let Some(t) = &pbr.base_color_texture {
        d.base_color_texture = textures.get(ctx, mel, "baseColorTexture", raw_pbr.and_then(|p| p.get("baseColorTexture")), t.index.value(), t.tex_coord, true);
    }
    if let Some(t) = &pbr.metallic_roughness_texture {
        d.metallic_roughness_texture = textures.get(ctx, mel, "metallicRoughnessTexture", raw_pbr.and_then(|p| p.get("metallicRoughnessTexture")), t.index.value(), t.tex_coord, false);
    }
    if let Some(t) = &m.normal_texture {
        d.normal_texture = textures.get(ctx, mel, "normalTexture", raw.and_then(|r| r.get("normalTexture")), t.index.value(), t.tex_coord, false);
        d.normal_scale = if t.scale.is_finite() { t.scale } else { 1.0 };
    }
    if let Some(t) = &m.emissive_texture {
        d.emissive_texture = textures.get(ctx, mel, "emissiveTexture", raw.and_then(|r| r.get("emissiveTexture")), t.index.value(), t.tex_coord, true);
    }
    d.alpha = finite_factor(ctx, mel, "baseColorFactor alpha", alpha, 0.0, 1.0, 1.0);
    d.alpha_mode = match m.alpha_mode {
        Checked::Valid(AlphaMode::Mask) => {
            let cutoff = m.alpha_cutoff.map_or(0.5, |c| c.0);
            material::AlphaMode::Mask { cutoff: finite_factor(ctx, mel, "alphaCutoff", cutoff, 0.0, f32::MAX, 0.5) }
        }
        Checked::Valid(AlphaMode::Blend) => material::AlphaMode::Blend,
        _ => material::AlphaMode::Opaque,
    };
    d.double_sided = m.double_sided;

    let ext = m.extensions.as_ref();
    let raw_ext = |name: &'static str| Some(RawExtension { ctx, mel, name, obj: raw?.get("extensions")?.get(name)? });
    // KHR_materials_emissive_strength (an empty object means 1).
    let strength = ext.and_then(|e| e.emissive_strength.as_ref()).map_or(1.0, |s| s.emissive_strength.0);
    let strength = finite_factor(ctx, mel, "KHR_materials_emissive_strength emissiveStrength", strength, 0.0, f32::MAX, 1.0);
    let factor = finite_rgb(ctx, mel, "emissiveFactor", m.emissive_factor.0, 1.0, 0.0);
    d.emission = factor * strength;
    if let Some(tracks) = tracks {
        if tracks.emissive_factor.is_some() || tracks.emissive_strength.is_some() {
            d.emission_keys = Some(Box::new(KeyedColor {
                color: factor,
                scale: strength,
                color_keys: track_of(&tracks.emissive_factor),
                scale_keys: track_of(&tracks.emissive_strength),
                shown: None,
            }));
        }
        if let Some((alpha, channel)) = &tracks.alpha {
            if d.alpha_mode == material::AlphaMode::Opaque {
                ctx.warn(channel, format!("animates the alpha of {mel}, whose alphaMode OPAQUE ignores it"));
            } else {
                d.alpha_keys = Some(Box::new(alpha.clone()));
            }
        }
        if tracks.base_color.is_some() || tracks.metallic.is_some() || tracks.roughness.is_some() {
            let (base_color, metallic, roughness) = (track_of(&tracks.base_color), track_of(&tracks.metallic), track_of(&tracks.roughness));
            d.factor_keys = Some(Box::new(FactorKeys { base_color, metallic, roughness }));
        }
    }

    if let Some(s) = ext.and_then(|e| e.specular.as_ref()) {
        d.specular = finite_factor(ctx, mel, "KHR_materials_specular specularFactor", s.specular_factor.0, 0.0, 1.0, 1.0);
        d.specular_color = finite_rgb(ctx, mel, "KHR_materials_specular specularColorFactor", s.specular_color_factor.0, f32::MAX, 1.0);
        if let Some(raw) = raw_ext("KHR_materials_specular") {
            d.specular_texture = raw.texture(textures, "specularTexture", false);
            d.specular_color_texture = raw.texture(textures, "specularColorTexture", true);
        }
    }
    if let Some(ior) = ext.and_then(|e| e.ior.as_ref()) {
        let v = ior.ior.0;
        d.ior = if v.is_finite() && v >= 1.0 {
            v
        } else if v == 0.0 {
            ctx.warn(mel, "KHR_materials_ior ior 0 (the extension's special value) is not supported; using 1.5");
            1.5
        } else {
            ctx.warn(mel, format!("KHR_materials_ior ior {v} is invalid (must be >= 1); using 1.5"));
            1.5
        };
    }
    if let Some(t) = ext.and_then(|e| e.transmission.as_ref()) {
        d.transmission = finite_factor(ctx, mel, "KHR_materials_transmission transmissionFactor", t.transmission_factor.0, 0.0, 1.0, 0.0);
        if let (Some(raw), true) = (raw_ext("KHR_materials_transmission"), d.transmission > 0.0) {
            d.transmission_texture = raw.texture(textures, "transmissionTexture", false);
        }
    }
    if let Some(v) = ext.and_then(|e| e.volume.as_ref()) {
        d.thickness = finite_factor(ctx, mel, "KHR_materials_volume thicknessFactor", v.thickness_factor.0, 0.0, f32::MAX, 0.0);
        d.attenuation_color = finite_rgb(ctx, mel, "KHR_materials_volume attenuationColor", v.attenuation_color.0, 1.0, 1.0);
        let dist = v.attenuation_distance.0;
        d.attenuation_distance = if dist > 0.0 && !dist.is_nan() {
            dist
        } else {
            ctx.warn(mel, format!("KHR_materials_volume attenuationDistance {dist} must be positive; using +inf (no absorption)"));
            f32::INFINITY
        };
        if v.thickness_texture.is_some() {
            ctx.warn(mel, "KHR_materials_volume thicknessTexture is not supported; only thicknessFactor is used");
        }
    }
    if let Some(sheen) = raw_ext("KHR_materials_sheen") {
        load_sheen(textures, &sheen, &mut d);
    }
    if let Some(anisotropy) = raw_ext("KHR_materials_anisotropy") {
        load_anisotropy(textures, &anisotropy, &mut d);
    }
    if let Some(coat) = raw_ext("KHR_materials_clearcoat") {
        load_clearcoat(textures, &coat, &mut d);
    }
    if let Some(translucency) = raw_ext("KHR_materials_diffuse_transmission") {
        load_diffuse_transmission(textures, &translucency, &mut d);
    }
    if let Some(film) = raw_ext("KHR_materials_iridescence") {
        load_iridescence(textures, &film, &mut d);
    }
    unsupported_extensions(ctx, i, mel);
    d
}

/// A material extension the typed document does not keep, read from the raw JSON.
struct RawExtension<'a> {
    ctx: &'a Ctx,
    mel: &'a str,
    name: &'static str,
    obj: &'a json::Value,
}

impl RawExtension<'_> {
    /// The number `key` in [0, `hi`] (`default` when absent; clamped or defaulted with a warning).
    fn factor(&self, key: &str, hi: f32, default: f32) -> f32 {
        self.number(key, 0.0, hi, default)
    }

    /// The number `key` in [`lo`, `hi`], as `factor`.
    fn number(&self, key: &str, lo: f32, hi: f32, default: f32) -> f32 {
        match self.obj.get(key) {
            None => default,
            Some(v) => match v.as_f64() {
                Some(x) => finite_factor(self.ctx, self.mel, &format!("{} {key}", self.name), x as f32, lo, hi, default),
                None => {
                    self.ctx.warn(self.mel, format!("{} {key} {v} is not a number; using {default}", self.name));
                    default
                }
            },
        }
    }

    /// The colour `key`, each channel in [0, 1] (`default` when absent or malformed, with a warning).
    fn rgb(&self, key: &str, default: Rgb) -> Rgb {
        let Some(v) = self.obj.get(key) else { return default };
        match v.as_array().map(|a| a.iter().filter_map(|x| x.as_f64()).map(|x| x as f32).collect::<Vec<_>>()) {
            Some(c) if c.len() == 3 => finite_rgb(self.ctx, self.mel, &format!("{} {key}", self.name), [c[0], c[1], c[2]], 1.0, 0.0),
            _ => {
                self.ctx.warn(self.mel, format!("{} {key} {v} is not three numbers; using {default}", self.name));
                default
            }
        }
    }

    /// Warns that the extension is not supported on `what` (when there is such a reason) and
    /// what is rendered instead; whether it warned, so the caller drops the layer.
    fn refused_on(&self, what: Option<&str>, instead: &str) -> bool {
        let Some(what) = what else { return false };
        self.ctx.warn(self.mel, format!("{} is not supported on {what}; {instead}", self.name));
        true
    }

    /// The texture in slot `key`, decoded (sRGB to linear where `srgb`), or None.
    fn texture(&self, textures: &mut Textures, key: &str, srgb: bool) -> Option<TextureRef> {
        let info = self.obj.get(key)?;
        let slot = format!("{} {key}", self.name);
        let Some(index) = info.get("index").and_then(|i| i.as_u64()) else {
            self.ctx.warn(self.mel, format!("{slot} has no texture index; it is ignored"));
            return None;
        };
        let tex_coord = info.get("texCoord").and_then(|v| v.as_u64()).map_or(0, |v| v.min(u32::MAX as u64) as u32);
        textures.get(self.ctx, self.mel, &slot, Some(info), index.min(usize::MAX as u64) as usize, tex_coord, srgb)
    }
}

/// KHR_materials_clearcoat.
fn load_clearcoat(textures: &mut Textures, coat: &RawExtension, d: &mut MaterialDesc) {
    d.clearcoat = coat.factor("clearcoatFactor", 1.0, 0.0);
    d.clearcoat_roughness = coat.factor("clearcoatRoughnessFactor", 1.0, 0.0);
    if d.clearcoat == 0.0 {
        return;
    }
    if coat.refused_on((d.transmission > 0.0).then_some("transmissive materials"), "the coat is ignored") {
        d.clearcoat = 0.0;
        return;
    }
    // Only a layer that is rendered has its textures decoded.
    d.clearcoat_texture = coat.texture(textures, "clearcoatTexture", false);
    d.clearcoat_roughness_texture = coat.texture(textures, "clearcoatRoughnessTexture", false);
    if coat.obj.get("clearcoatNormalTexture").is_some() {
        coat.ctx.warn(coat.mel, "KHR_materials_clearcoat clearcoatNormalTexture is not supported; the coat follows the base's shading normal");
    } else if d.normal_texture.is_some() {
        coat.ctx.warn(coat.mel, "KHR_materials_clearcoat over a normal map is approximated: the coat follows the normal-mapped shading normal, not the unmapped one");
    }
}

/// KHR_materials_sheen: colour (its texture in sRGB) and roughness (its texture's alpha).
fn load_sheen(textures: &mut Textures, sheen: &RawExtension, d: &mut MaterialDesc) {
    d.sheen_color = sheen.rgb("sheenColorFactor", Rgb::ZERO);
    d.sheen_roughness = sheen.factor("sheenRoughnessFactor", 1.0, 0.0);
    if !d.has_sheen() {
        return;
    }
    if sheen.refused_on((d.transmission > 0.0).then_some("transmissive materials"), "the sheen is ignored") {
        d.sheen_color = Rgb::ZERO;
        return;
    }
    d.sheen_color_texture = sheen.texture(textures, "sheenColorTexture", true);
    d.sheen_roughness_texture = sheen.texture(textures, "sheenRoughnessTexture", false);
}

/// KHR_materials_anisotropy: strength, rotation and the direction texture (linear).
fn load_anisotropy(textures: &mut Textures, anisotropy: &RawExtension, d: &mut MaterialDesc) {
    d.anisotropy_strength = anisotropy.factor("anisotropyStrength", 1.0, 0.0);
    d.anisotropy_rotation = anisotropy.number("anisotropyRotation", f32::MIN, f32::MAX, 0.0);
    if !d.has_anisotropy() {
        return;
    }
    let unsupported_with = if d.transmission > 0.0 {
        Some("transmissive materials")
    } else if d.has_sheen() {
        Some("materials with a sheen")
    } else {
        None
    };
    if anisotropy.refused_on(unsupported_with, "the specular lobe stays isotropic") {
        d.anisotropy_strength = 0.0;
        return;
    }
    d.anisotropy_texture = anisotropy.texture(textures, "anisotropyTexture", false);
}

/// KHR_materials_diffuse_transmission: strength (its texture's alpha) and colour (its texture in
/// sRGB). Read after the other extensions, which decide whether it is rendered.
fn load_diffuse_transmission(textures: &mut Textures, ext: &RawExtension, d: &mut MaterialDesc) {
    d.diffuse_transmission = ext.factor("diffuseTransmissionFactor", 1.0, 0.0);
    d.diffuse_transmission_color = ext.rgb("diffuseTransmissionColorFactor", Rgb::ONE);
    if d.diffuse_transmission == 0.0 {
        return;
    }
    if d.transmission > 0.0 || d.is_layered() {
        // The extension lets a transmission override it: only a partial one (the diffuse
        // part keeps a share) or a layer loses something.
        let overridden = d.transmission >= 1.0 && d.transmission_texture.is_none();
        if d.transmission > 0.0 && !overridden {
            ext.ctx.warn(ext.mel, "KHR_materials_diffuse_transmission under a transmissionFactor below 1 (or a transmission texture) is not supported; the diffuse part only reflects");
        } else if !overridden {
            ext.ctx.warn(ext.mel, "KHR_materials_diffuse_transmission is not supported with a clear coat, a sheen or an anisotropy; the diffuse base only reflects");
        }
        d.diffuse_transmission = 0.0;
        return;
    }
    d.diffuse_transmission_texture = ext.texture(textures, "diffuseTransmissionTexture", false);
    d.diffuse_transmission_color_texture = ext.texture(textures, "diffuseTransmissionColorTexture", true);
}

/// KHR_materials_iridescence: strength (its texture's red), the film's index and its thickness
/// range (its texture's green). Read after the other extensions, which decide whether it is
/// rendered.
fn load_iridescence(textures: &mut Textures, ext: &RawExtension, d: &mut MaterialDesc) {
    d.iridescence = ext.factor("iridescenceFactor", 1.0, 0.0);
    d.iridescence_ior = ext.number("iridescenceIor", 1.0, 10.0, 1.3);
    let thinnest = ext.number("iridescenceThicknessMinimum", 0.0, 1e5, 100.0);
    let thickest = ext.number("iridescenceThicknessMaximum", 0.0, 1e5, 400.0);
    d.iridescence_thickness = (thinnest, thickest);
    if d.iridescence == 0.0 {
        return;
    }
    let unsupported_with = if d.is_transmissive() {
        Some("transmissive or translucent materials")
    } else if d.is_layered() {
        Some("materials with a clear coat, a sheen or an anisotropy")
    } else {
        None
    };
    if ext.refused_on(unsupported_with, "the film is ignored") {
        d.iridescence = 0.0;
        return;
    }
    d.iridescence_texture = ext.texture(textures, "iridescenceTexture", false);
    d.iridescence_thickness_texture = ext.texture(textures, "iridescenceThicknessTexture", false);
}

/// All materials of the file in order (so glTF material i is `materials[i]`), with their
/// emission's KHR_animation_pointer tracks.
pub(super) fn load_materials(ctx: &Ctx, textures: &mut Textures, pointed: &PointedTracks) -> SceneResult<Vec<MaterialDesc>> {
    Ok(ctx.root.materials.iter().enumerate().map(|(i, m)| load_material(ctx, textures, i, m, pointed.materials.get(&i))).collect())
}
