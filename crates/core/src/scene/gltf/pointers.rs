//! KHR_animation_pointer: channels whose target is a JSON pointer into the document (glTF 2.0
//! Asset Object Model) rather than a node.
//!
//! Read: a node's `translation`, `rotation`, `scale` and `weights` (the same tracks as node
//! channels), a camera's `perspective/yfov` and `orthographic/ymag` (a zoom), and a
//! KHR_lights_punctual light's `color`, `intensity`, `spot/innerConeAngle` and
//! `spot/outerConeAngle`, and a material's `emissiveFactor`,
//! `extensions/KHR_materials_emissive_strength/emissiveStrength` and
//! `pbrMetallicRoughness/baseColorFactor|metallicFactor|roughnessFactor` (the base colour's
//! alpha, which decides where rays cross, apart from its RGB), and a node's
//! `extensions/KHR_node_visibility/visible` (a boolean: its node and everything below it come
//! and go). Any other pointer is ignored with one warning naming the channel and the pointer;
//! its key times still count towards the animation's duration. A pointer to an element that
//! does not exist is an error, as a node channel's target is.
//!
//! The typed document never holds these channels (`data::lenient_copy` leaves them out, since
//! their target has no node): they are read here from the raw JSON, their samplers from the
//! typed document.

use std::collections::HashMap;

use gltf::json;
use gltf::json::accessor::Type;
use gltf::json::animation::Property;
use gltf::json::camera::Type as CameraType;
use gltf::json::extensions::scene::khr_lights_punctual::Type as LightType;
use gltf::json::validation::Checked;

use super::animation::{animation_name, sampler_keys, Animations, Keys};
use super::data::{ct_name, first_non_finite, read_floats, Ctx, Decoded};
use crate::animation::{Interpolation, Track, Visibility};
use crate::error::SceneResult;
use crate::math::Vec3;

/// An animated property with the channel that animates it (for messages).
pub(super) type Keyed<T> = Option<(Track<T>, String)>;

/// The track of an animated property, for the scene description.
pub(super) fn track_of<T: crate::animation::Keyable>(keyed: &Keyed<T>) -> Option<Track<T>> {
    keyed.as_ref().map(|(track, _)| track.clone())
}

/// What pointer channels animate on one punctual light.
#[derive(Clone, Default)]
pub(super) struct LightTracks {
    pub color: Keyed<Vec3>,
    pub intensity: Keyed<f32>,
    pub inner_cone: Keyed<f32>,
    pub outer_cone: Keyed<f32>,
}

/// What pointer channels animate on one material.
#[derive(Clone, Default)]
pub(super) struct MaterialTracks {
    pub emissive_factor: Keyed<Vec3>,
    pub emissive_strength: Keyed<f32>,
    /// The RGB of baseColorFactor, unless its keys all repeat the static colour.
    pub base_color: Keyed<Vec3>,
    /// The alpha of baseColorFactor, when its keys differ from the static alpha.
    pub alpha: Keyed<f32>,
    pub metallic: Keyed<f32>,
    pub roughness: Keyed<f32>,
}

/// A material property that pointers animate.
#[derive(Clone, Copy, Debug, PartialEq)]
enum MaterialProperty {
    EmissiveFactor,
    EmissiveStrength,
    BaseColor,
    Metallic,
    Roughness,
}

impl MaterialProperty {
    const ALL: [MaterialProperty; 5] = [Self::EmissiveFactor, Self::EmissiveStrength, Self::BaseColor, Self::Metallic, Self::Roughness];

    /// The pointer's path after `/materials/i/`.
    fn path(self) -> &'static str {
        match self {
            Self::EmissiveFactor => "emissiveFactor",
            Self::EmissiveStrength => "extensions/KHR_materials_emissive_strength/emissiveStrength",
            Self::BaseColor => "pbrMetallicRoughness/baseColorFactor",
            Self::Metallic => "pbrMetallicRoughness/metallicFactor",
            Self::Roughness => "pbrMetallicRoughness/roughnessFactor",
        }
    }

    fn components(self) -> usize {
        match self {
            Self::EmissiveFactor => 3,
            Self::BaseColor => 4,
            _ => 1,
        }
    }
}

/// The tracks of pointer channels on things other than nodes, by the index of what they animate.
#[derive(Default)]
pub(super) struct PointedTracks {
    /// A camera's yfov (perspective) or ymag (orthographic).
    pub cameras: HashMap<usize, Keyed<f32>>,
    pub lights: HashMap<usize, LightTracks>,
    pub materials: HashMap<usize, MaterialTracks>,
    /// A node's KHR_node_visibility `visible`, with the channel that animates it.
    pub visibility: HashMap<usize, (Visibility, String)>,
}

/// A property that a pointer names and this importer animates.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Target {
    Node(usize, Property),
    NodeVisible(usize),
    CameraYfov(usize),
    CameraYmag(usize),
    LightColor(usize),
    LightIntensity(usize),
    LightInnerCone(usize),
    LightOuterCone(usize),
    Material(usize, MaterialProperty),
}

/// The document's top-level collection a pointer starts in, and the property path after the
/// element's index.
fn target_of(pointer: &str) -> Option<(&'static str, usize, Result<Target, ()>)> {
    let tokens: Vec<String> = pointer.strip_prefix('/')?.split('/').map(|t| t.replace("~1", "/").replace("~0", "~")).collect();
    let tokens: Vec<&str> = tokens.iter().map(String::as_str).collect();
    let index = |s: &str| -> Option<usize> { (s == "0" || !s.starts_with('0')).then(|| s.parse().ok()).flatten() };
    match tokens.as_slice() {
        ["nodes", i, rest @ ..] => {
            let i = index(i)?;
            let t = match rest {
                ["translation"] => Ok(Target::Node(i, Property::Translation)),
                ["rotation"] => Ok(Target::Node(i, Property::Rotation)),
                ["scale"] => Ok(Target::Node(i, Property::Scale)),
                ["weights"] => Ok(Target::Node(i, Property::MorphTargetWeights)),
                ["extensions", "KHR_node_visibility", "visible"] => Ok(Target::NodeVisible(i)),
                _ => Err(()),
            };
            Some(("nodes", i, t))
        }
        ["cameras", i, rest @ ..] => {
            let i = index(i)?;
            let t = match rest {
                ["perspective", "yfov"] => Ok(Target::CameraYfov(i)),
                ["orthographic", "ymag"] => Ok(Target::CameraYmag(i)),
                _ => Err(()),
            };
            Some(("cameras", i, t))
        }
        ["extensions", "KHR_lights_punctual", "lights", i, rest @ ..] => {
            let i = index(i)?;
            let t = match rest {
                ["color"] => Ok(Target::LightColor(i)),
                ["intensity"] => Ok(Target::LightIntensity(i)),
                ["spot", "innerConeAngle"] => Ok(Target::LightInnerCone(i)),
                ["spot", "outerConeAngle"] => Ok(Target::LightOuterCone(i)),
                _ => Err(()),
            };
            Some(("extensions.KHR_lights_punctual.lights", i, t))
        }
        ["materials", i, rest @ ..] => {
            let i = index(i)?;
            let rest = rest.join("/");
            let t = MaterialProperty::ALL.into_iter().find(|p| p.path() == rest).map(|p| Target::Material(i, p)).ok_or(());
            Some(("materials", i, t))
        }
        _ => None,
    }
}

/// How many elements the collection `top` (as `target_of` names it) has.
fn collection_len(ctx: &Ctx, top: &str) -> usize {
    match top {
        "nodes" => ctx.root.nodes.len(),
        "cameras" => ctx.root.cameras.len(),
        "materials" => ctx.root.materials.len(),
        _ => ctx.punctual_lights().len(),
    }
}

/// The key values of a float property of `comps` components (1, 3 or 4), one per key (three for
/// CUBICSPLINE), finite.
fn read_keyed_floats(ctx: &Ctx, keys: &Keys, comps: usize) -> SceneResult<Vec<f32>> {
    let ty = match comps {
        4 => Type::Vec4,
        3 => Type::Vec3,
        _ => Type::Scalar,
    };
    let d = read_keyed_output(ctx, keys, ty, false)?;
    Ok(d.data.iter().map(|&v| v as f32).collect())
}

/// The output accessor of a channel's sampler, of type `ty` (integer components only with
/// `allow_int`), with as many values as its keys need, all finite.
fn read_keyed_output(ctx: &Ctx, keys: &Keys, ty: Type, allow_int: bool) -> SceneResult<Decoded> {
    let acc = keys.output;
    let d = read_floats(ctx, acc, &[ty], allow_int, &format!("output of {}", keys.element))?;
    let expect = keys.expected_values();
    if d.count != expect {
        let per = if keys.cubic() { " (3 per key for CUBICSPLINE: in-tangent, value, out-tangent)" } else { "" };
        return Err(ctx.err(&keys.element, format!("output (accessors[{acc}]) has {} values, expected {expect}{per}", d.count)));
    }
    if let Some((i, v)) = first_non_finite(&d) {
        return Err(ctx.err(&keys.element, format!("output (accessors[{acc}]) value {i} is {v}, which is not finite")));
    }
    Ok(d)
}

/// A node's visibility, after `/nodes/i/`.
const VISIBLE: &str = "extensions/KHR_node_visibility/visible";

/// The key values of a boolean property: UNSIGNED_BYTE scalars, 0 for false and anything else
/// for true, interpolated by STEP (KHR_animation_pointer). Other numbers and interpolations are
/// read the same way (any number but 0 is true; between keys the earlier one holds), with a
/// warning.
fn read_keyed_switches(ctx: &Ctx, keys: &Keys) -> SceneResult<Vec<bool>> {
    // Normalized integers are scaled, which keeps 0 at 0.
    let d = read_keyed_output(ctx, keys, Type::Scalar, true)?;
    if d.ct != gltf::json::accessor::ComponentType::U8 {
        let ct = ct_name(d.ct);
        ctx.warn(&keys.element, format!("output (accessors[{}]) is {ct}, but a boolean is animated with UNSIGNED_BYTE values; any value but 0 is read as true", keys.output));
    }
    if keys.interpolation != Interpolation::Step {
        ctx.warn(&keys.element, format!("animates a boolean with {} interpolation, not STEP; each key holds until the next", keys.name));
    }
    Ok(key_values(keys, &d.data).into_iter().map(|(_, v)| v != 0.0).collect())
}

/// Where key k's value (not its tangents) is in a track's raw values: k · stride + offset.
fn value_layout(keys: &Keys) -> (usize, usize) {
    if keys.cubic() {
        (3, 1)
    } else {
        (1, 0)
    }
}

/// The key values (not the tangents) of a track's raw values, with their key numbers.
fn key_values<T: Copy>(keys: &Keys, values: &[T]) -> Vec<(usize, T)> {
    let (stride, offset) = value_layout(keys);
    (0..keys.times.len()).map(|k| (k, values[k * stride + offset])).collect()
}

fn scalar_track(keys: &Keys, values: Vec<f32>) -> Track<f32> {
    Track { interpolation: keys.interpolation, times: keys.times.clone(), values }
}

/// The colour track of raw values of `comps` components per entry (3, or 4 with an alpha that
/// is dropped).
fn colour_track(keys: &Keys, values: &[f32], comps: usize) -> Track<Vec3> {
    let values = values.chunks_exact(comps).map(|c| Vec3::new(c[0], c[1], c[2])).collect();
    Track { interpolation: keys.interpolation, times: keys.times.clone(), values }
}

/// Keeps `track` in `slot` unless an earlier channel animates the property already.
fn keep<T: crate::animation::Keyable>(ctx: &Ctx, slot: &mut Keyed<T>, track: Track<T>, channel: &str, what: &str) {
    match slot {
        Some((_, prev)) => ctx.warn(channel, format!("{what} is already animated by {prev}; this channel is ignored")),
        None => *slot = Some((track, channel.to_string())),
    }
}

/// The raw channel's pointer string, or an error naming what is missing.
fn pointer_of<'a>(ctx: &Ctx, channel: &'a json::Value, element: &str) -> SceneResult<&'a str> {
    channel
        .get("target")
        .and_then(|t| t.get("extensions"))
        .and_then(|e| e.get("KHR_animation_pointer"))
        .and_then(|p| p.get("pointer"))
        .and_then(|p| p.as_str())
        .ok_or_else(|| ctx.err(element, "target path is \"pointer\" but target.extensions.KHR_animation_pointer.pointer is missing"))
}

/// Reads every channel whose target path is "pointer" into `out`.
pub(super) fn load_pointer_channels(ctx: &Ctx, out: &mut Animations) -> SceneResult<()> {
    let raw_animations = ctx.raw.get("animations").and_then(|a| a.as_array()).map_or(&[][..], |a| &a[..]);
    for (ai, raw) in raw_animations.iter().enumerate().take(ctx.root.animations.len()) {
        let channels = raw.get("channels").and_then(|c| c.as_array()).map_or(&[][..], |c| &c[..]);
        for (ci, channel) in channels.iter().enumerate() {
            let target = channel.get("target");
            if target.and_then(|t| t.get("path")).and_then(|p| p.as_str()) != Some("pointer") || target.is_some_and(|t| t.get("node").is_some()) {
                continue;
            }
            let element = format!("animations[{ai}].channels[{ci}]");
            let pointer = pointer_of(ctx, channel, &element)?;
            let si = channel
                .get("sampler")
                .and_then(|s| s.as_u64())
                .ok_or_else(|| ctx.err(&element, "sampler is missing or not an index"))? as usize;
            let keys = sampler_keys(ctx, ai, si, &element)?;
            load_channel(ctx, out, ai, &element, pointer, keys)?;
        }
    }
    Ok(())
}

const READ: &str = "node translation, rotation, scale, weights and KHR_node_visibility visible, camera perspective/yfov and orthographic/ymag, \
                    KHR_lights_punctual color, intensity and spot cone angles, material emissiveFactor, emissiveStrength, \
                    baseColorFactor, metallicFactor and roughnessFactor";

fn load_channel(ctx: &Ctx, out: &mut Animations, ai: usize, element: &str, pointer: &str, keys: Keys) -> SceneResult<()> {
    let ignored = |out: &mut Animations, keys: &Keys, why: String| {
        ctx.warn(element, format!("pointer {pointer} {why}; the channel is ignored"));
        out.duration = out.duration.max(*keys.times.last().unwrap_or(&0.0));
    };
    let Some((top, index, target)) = target_of(pointer) else {
        ignored(out, &keys, format!("is not supported (read: {READ})"));
        return Ok(());
    };
    if index >= collection_len(ctx, top) {
        return Err(ctx.err(element, format!("pointer {pointer} names {top}[{index}], which does not exist")));
    }
    let Ok(target) = target else {
        ignored(out, &keys, format!("is not supported (read: {READ})"));
        return Ok(());
    };
    let animation = animation_name(ctx, ai);
    match target {
        Target::Node(node, path) => out.add_node_channel(ctx, &animation, element, node, path, keys)?,
        Target::NodeVisible(node) => {
            let shown = read_keyed_switches(ctx, &keys)?;
            let times = keys.times.clone();
            let name = ctx.root.nodes[node].name.clone().unwrap_or_else(|| format!("node {node}"));
            out.record(&animation, "node", name, VISIBLE, &keys);
            match out.pointed.visibility.get(&node) {
                Some((_, prev)) => ctx.warn(element, format!("nodes[{node}] {VISIBLE} is already animated by {prev}; this channel is ignored")),
                None => {
                    out.pointed.visibility.insert(node, (Visibility::from_keys(&times, &shown), element.to_string()));
                }
            }
        }
        Target::CameraYfov(ci) | Target::CameraYmag(ci) => {
            let camera = &ctx.root.cameras[ci];
            let (wanted, property) = match target {
                Target::CameraYfov(_) => (CameraType::Perspective, "perspective/yfov"),
                _ => (CameraType::Orthographic, "orthographic/ymag"),
            };
            if camera.type_ != Checked::Valid(wanted) {
                ignored(out, &keys, format!("animates a {} camera's property, but cameras[{ci}] is not one", property.split('/').next().unwrap_or("")));
                return Ok(());
            }
            let mut values = read_keyed_floats(ctx, &keys, 1)?;
            for (k, v) in key_values(&keys, &values) {
                let fine = match wanted {
                    CameraType::Perspective => v > 0.0 && v < std::f32::consts::PI,
                    CameraType::Orthographic => v != 0.0,
                };
                if !fine {
                    let range = if wanted == CameraType::Perspective { "between 0 and pi radians" } else { "other than zero" };
                    return Err(ctx.err(&keys.element, format!("key {k} sets {property} to {v}, which must be {range}")));
                }
            }
            // As for the static ymag: a negative one is used as its magnitude (tangents stay).
            let negative: Vec<usize> = key_values(&keys, &values).into_iter().filter(|(_, v)| *v < 0.0).map(|(k, _)| k).collect();
            if !negative.is_empty() {
                ctx.warn(&keys.element, "orthographic/ymag has negative keys; using their magnitudes");
                let (stride, offset) = value_layout(&keys);
                negative.iter().for_each(|&k| values[k * stride + offset] = -values[k * stride + offset]);
            }
            let name = camera.name.clone().unwrap_or_else(|| format!("camera {ci}"));
            out.record(&animation, "camera", name, property, &keys);
            let slot = out.pointed.cameras.entry(ci).or_default();
            keep(ctx, slot, scalar_track(&keys, values), element, &format!("cameras[{ci}] {property}"));
        }
        Target::LightColor(li) | Target::LightIntensity(li) | Target::LightInnerCone(li) | Target::LightOuterCone(li) => {
            let light = &ctx.punctual_lights()[li];
            let property = match target {
                Target::LightColor(_) => "color",
                Target::LightIntensity(_) => "intensity",
                Target::LightInnerCone(_) => "spot/innerConeAngle",
                _ => "spot/outerConeAngle",
            };
            let cone = matches!(target, Target::LightInnerCone(_) | Target::LightOuterCone(_));
            if cone && light.type_ != Checked::Valid(LightType::Spot) {
                ignored(out, &keys, format!("animates a spot cone, but extensions.KHR_lights_punctual.lights[{li}] is not a spot light"));
                return Ok(());
            }
            let values = read_keyed_floats(ctx, &keys, if target == Target::LightColor(li) { 3 } else { 1 })?;
            let slots = out.pointed.lights.entry(li).or_default();
            let what = format!("extensions.KHR_lights_punctual.lights[{li}] {property}");
            match target {
                Target::LightColor(_) => {
                    let track = colour_track(&keys, &values, 3);
                    if let Some((k, c)) = key_values(&keys, &track.values).into_iter().find(|(_, c)| c.min_element() < 0.0) {
                        return Err(ctx.err(&keys.element, format!("key {k} sets color to {:?}, which must be non-negative", c.to_array())));
                    }
                    keep(ctx, &mut slots.color, track, element, &what);
                }
                _ => {
                    if target == Target::LightIntensity(li) {
                        if let Some((k, v)) = key_values(&keys, &values).into_iter().find(|(_, v)| *v < 0.0) {
                            return Err(ctx.err(&keys.element, format!("key {k} sets intensity to {v}, which must be non-negative")));
                        }
                    } else if key_values(&keys, &values).iter().any(|(_, v)| !(0.0..=std::f32::consts::FRAC_PI_2).contains(v)) {
                        ctx.warn(&keys.element, format!("{property} has keys outside 0..pi/2; they are clamped there (and the inner angle to the outer one)"));
                    }
                    let track = scalar_track(&keys, values);
                    let slot = match target {
                        Target::LightIntensity(_) => &mut slots.intensity,
                        Target::LightInnerCone(_) => &mut slots.inner_cone,
                        _ => &mut slots.outer_cone,
                    };
                    keep(ctx, slot, track, element, &what);
                }
            }
            let name = light.name.clone().unwrap_or_else(|| format!("light {li}"));
            out.record(&animation, "light", name, property, &keys);
        }
        Target::Material(mi, property) => {
            let comps = property.components();
            let mut values = read_keyed_floats(ctx, &keys, comps)?;
            // As for the static factors: keys outside their range are clamped into it, with a
            // warning.
            let (lo, hi) = if property == MaterialProperty::EmissiveStrength { (0.0, f32::MAX) } else { (0.0, 1.0) };
            let (stride, offset) = value_layout(&keys);
            let mut clamped = false;
            for k in 0..keys.times.len() {
                let at = (k * stride + offset) * comps;
                for v in &mut values[at..at + comps] {
                    clamped |= !(lo..=hi).contains(v);
                    *v = v.clamp(lo, hi);
                }
            }
            let path = property.path();
            if clamped {
                ctx.warn(&keys.element, format!("{path} has keys outside [{lo}, {hi}]; they are clamped there"));
            }
            let slots = out.pointed.materials.entry(mi).or_default();
            let what = format!("materials[{mi}] {path}");
            match property {
                MaterialProperty::EmissiveFactor => keep(ctx, &mut slots.emissive_factor, colour_track(&keys, &values, comps), element, &what),
                MaterialProperty::BaseColor => {
                    // Exporters write the whole vector when only the alpha fades (or only the
                    // colour changes): a part whose keys hold the static value stays static,
                    // so a fading material keeps its BSDF computed once.
                    let factor = ctx.root.materials[mi].pbr_metallic_roughness.base_color_factor.0;
                    let holds = |c: usize| !keys.cubic() && values.chunks_exact(4).all(|v| v[c] == factor[c].clamp(0.0, 1.0));
                    if !(holds(0) && holds(1) && holds(2)) {
                        keep(ctx, &mut slots.base_color, colour_track(&keys, &values, comps), element, &what);
                    }
                    if !holds(3) {
                        let alpha = values.chunks_exact(4).map(|v| v[3]).collect();
                        keep(ctx, &mut slots.alpha, scalar_track(&keys, alpha), element, &format!("{what} alpha"));
                    }
                }
                MaterialProperty::EmissiveStrength => keep(ctx, &mut slots.emissive_strength, scalar_track(&keys, values), element, &what),
                MaterialProperty::Metallic => keep(ctx, &mut slots.metallic, scalar_track(&keys, values), element, &what),
                MaterialProperty::Roughness => keep(ctx, &mut slots.roughness, scalar_track(&keys, values), element, &what),
            }
            let name = ctx.root.materials[mi].name.clone().unwrap_or_else(|| format!("material {mi}"));
            out.record(&animation, "material", name, path, &keys);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pointers_name_their_targets() {
        assert_eq!(target_of("/nodes/3/rotation"), Some(("nodes", 3, Ok(Target::Node(3, Property::Rotation)))));
        assert_eq!(target_of("/cameras/0/perspective/yfov"), Some(("cameras", 0, Ok(Target::CameraYfov(0)))));
        assert_eq!(target_of("/cameras/1/orthographic/ymag"), Some(("cameras", 1, Ok(Target::CameraYmag(1)))));
        assert_eq!(
            target_of("/extensions/KHR_lights_punctual/lights/2/spot/outerConeAngle"),
            Some(("extensions.KHR_lights_punctual.lights", 2, Ok(Target::LightOuterCone(2))))
        );
        assert_eq!(target_of("/cameras/0/perspective/znear"), Some(("cameras", 0, Err(()))));
        assert_eq!(target_of("/materials/0/emissiveFactor"), Some(("materials", 0, Ok(Target::Material(0, MaterialProperty::EmissiveFactor)))));
        assert_eq!(
            target_of("/materials/2/pbrMetallicRoughness/roughnessFactor"),
            Some(("materials", 2, Ok(Target::Material(2, MaterialProperty::Roughness))))
        );
        assert_eq!(target_of("/materials/0/normalTexture/scale"), Some(("materials", 0, Err(()))));
        assert_eq!(target_of("/nodes/4/extensions/KHR_node_visibility/visible"), Some(("nodes", 4, Ok(Target::NodeVisible(4)))));
        assert_eq!(target_of("/meshes/0/weights"), None);
        // Indices are decimal without leading zeros (JSON pointer array indices).
        assert_eq!(target_of("/nodes/01/scale"), None);
        assert_eq!(target_of("/nodes/x/scale"), None);
        assert_eq!(target_of("nodes/0/scale"), None);
    }
}
