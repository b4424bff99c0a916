//! glTF 2.0 import (.gltf and .glb) into a [`SceneDesc`].
//!
//! What is read, and how:
//! - **Files**: .gltf (JSON, with external buffers and images relative to the file, or `data:`
//!   URIs of any media type) and .glb (binary container with a BIN chunk).
//! - **Scene**: the `scene` property, else scene 0, else (no scenes) every root node. Nodes are
//!   walked depth first, children in file order; every node becomes a [`NodeGraph`] node (TRS
//!   nodes keep their TRS and get their animation channels; matrix nodes are fixed).
//! - **Meshes**: one [`TriangleMesh`] per (mesh, primitive), shared by every node that uses it.
//!   Triangle lists, strips and fans are read; points and lines are skipped with a warning.
//!   NORMAL (normalised), TEXCOORD_0, TANGENT and COLOR_0 (RGB, multiplying the base colour;
//!   alpha is dropped) are kept. Morph targets are applied with the node's (else the mesh's)
//!   default weights, unless a `weights` channel animates them. EXT_mesh_gpu_instancing places
//!   a node's mesh once per instance (the node's transform times the instance's TRS).
//!   KHR_node_visibility `visible: false` leaves out the meshes and lights of the node and all
//!   its descendants (cameras stay); animated through KHR_animation_pointer, they are there
//!   only while the node and every node above it are visible.
//! - **Skins and animated morph weights** make the instance a deforming one
//!   (`geometry::deform`): JOINTS_n / WEIGHTS_n sets and inverseBindMatrices are read
//!   (`gltf/skins.rs`), and a skinned mesh is placed by its joints, not by its node.
//! - **Cameras**: perspective and orthographic cameras in node order (the first is the
//!   default).
//! - **Materials**: glTF material i is `materials[i]`; primitives without a material use the glTF
//!   default material, appended after the file's materials. Textures: baseColor,
//!   metallicRoughness, emissive, normal and those of the extensions read (specular,
//!   specularColor, transmission, clearcoat, clearcoatRoughness, sheenColor, sheenRoughness,
//!   anisotropy, diffuseTransmission, diffuseTransmissionColor, iridescence,
//!   iridescenceThickness), through TEXCOORD_0 or
//!   TEXCOORD_1 (normal and emissive textures: TEXCOORD_0) and each one's KHR_texture_transform;
//!   PNG, JPEG and WebP images (EXT_texture_webp's source preferred to the fallback).
//!   A primitive whose material has a normalTexture or an anisotropy but no TANGENT gets
//!   MikkTSpace tangents (`geometry::tangents`). alphaMode MASK cuts surfaces out and BLEND
//!   lets rays cross them with probability 1 − coverage (`Scene::intersect`).
//!   KHR_materials_sheen (`material::sheen`) and KHR_materials_clearcoat
//!   (`material::clearcoat`) layer opaque materials, the coat over the sheen;
//!   KHR_materials_anisotropy (`material::anisotropic`) stretches their specular lobes;
//!   KHR_materials_diffuse_transmission (`material::translucent`) lets the diffuse base through;
//!   KHR_materials_iridescence (`material::iridescence`) puts a thin film on it.
//! - **Lights**: KHR_lights_punctual point, spot and directional lights on nodes (colour ×
//!   intensity: candela 1:1 as W/sr, lux 1:1 as W/m² for directional lights).
//! - **Animation**: every translation/rotation/scale/weights channel of every animation, all on one clock
//!   starting at 0 s; the duration is the latest key time of any channel. Key times must be
//!   finite, non-negative and non-decreasing, values finite. KHR_animation_pointer channels
//!   (`gltf/pointers.rs`) animate the same node properties and a node's visibility, a
//!   camera's yfov or ymag, a punctual light's colour, intensity and spot cone, and a
//!   material's emission, base colour and alpha, metallic and roughness factors.
//! - **Optional properties** the `gltf` crate's types would refuse are accepted as the spec
//!   reads them: a scene without `nodes` is empty, an accessor without a buffer view is zeros,
//!   and a channel whose target names no node (and is no KHR_animation_pointer channel) is
//!   ignored with a warning.
//! - **Extensions**: an unknown required extension is a warning, except compression that an
//!   element uses (Draco, meshopt): that data cannot be read, which is an error.
//!
//! Nothing in a file can make this panic: the document and every accessor are checked before
//! they are read, and as a last resort a panic is caught (silently) and turned into an error.
//! Every error is a [`SceneError`] naming the file and the element (`accessors[3]`,
//! `meshes[0].primitives[1]`, `animations[0].samplers[2]`, ...); every warning is one line that
//! starts with the file path.
//!
//! [`NodeGraph`]: crate::animation::NodeGraph
//! [`TriangleMesh`]: crate::geometry::TriangleMesh

#[path = "gltf/animation.rs"]
mod animation;
#[path = "gltf/data.rs"]
mod data;
#[path = "gltf/materials.rs"]
mod materials;
#[path = "gltf/nodes.rs"]
mod nodes;
#[path = "gltf/pointers.rs"]
mod pointers;
#[path = "gltf/skins.rs"]
mod skins;

use std::cell::{Cell, RefCell};
use std::path::{Path, PathBuf};

use super::SceneDesc;
use crate::error::{SceneError, SceneResult};
use crate::material::MaterialDesc;

thread_local! {
    static QUIET_PANICS: Cell<u32> = const { Cell::new(0) };
}

/// Installs (once) a panic hook that stays silent for panics inside an import on this thread
/// and hands every other panic to the hook that was there before.
fn install_quiet_hook() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if QUIET_PANICS.with(|q| q.get()) == 0 {
                previous(info);
            }
        }));
    });
}

struct QuietGuard;

impl QuietGuard {
    fn new() -> Self {
        QUIET_PANICS.with(|q| q.set(q.get() + 1));
        QuietGuard
    }
}

impl Drop for QuietGuard {
    fn drop(&mut self) {
        QUIET_PANICS.with(|q| q.set(q.get().saturating_sub(1)));
    }
}

/// Reads a glTF file. Every problem with the file is a [`SceneError`] naming the element.
pub fn load_gltf(path: &str) -> SceneResult<SceneDesc> {
    install_quiet_hook();
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let _quiet = QuietGuard::new();
        load(path)
    }));
    match result {
        Ok(r) => r,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown cause".into());
            Err(SceneError::new(path, "", format!("the file could not be imported (internal error: {what})")))
        }
    }
}

fn load(path: &str) -> SceneResult<SceneDesc> {
    let (json_bytes, bin) = data::read_container(path)?;
    let (root, raw, leniency) = data::parse_json(path, &json_bytes)?;
    drop(json_bytes);
    data::required_compression(path, &raw, &root.extensions_required)?;
    data::validate(path, &root)?;
    let dir: PathBuf = Path::new(path).parent().map(Path::to_path_buf).unwrap_or_default();
    let buffers = data::load_buffers(path, &dir, &root, bin)?;
    let ctx = data::Ctx { file: path.to_string(), dir, root, raw, leniency, buffers, warnings: RefCell::new(Vec::new()) };
    for (element, message) in &ctx.leniency.warnings {
        ctx.warn(element, message);
    }

    for ext in &ctx.root.extensions_required {
        if !data::is_known_extension(ext) {
            ctx.warn("extensionsRequired", format!("{ext} is not supported; rendering without it (the result may be wrong)"));
        }
    }

    let anims = animation::load_animations(&ctx)?;
    let mut textures = materials::Textures::new();
    let mut mats = materials::load_materials(&ctx, &mut textures, &anims.pointed)?;
    let walk = nodes::walk(&ctx, anims.tracks, &anims.pointed, &mats)?;
    if walk.uses_default_material {
        mats.push(MaterialDesc::default());
    }
    let mut material_mappings = Vec::with_capacity(mats.len());
    for (i, m) in mats.iter().enumerate() {
        let (text, issues) = crate::material::mapping_description(m);
        let element = match (i < ctx.root.materials.len(), &ctx.root.materials.get(i).and_then(|j| j.name.clone())) {
            (true, Some(n)) => format!("materials[{i}] (\"{n}\")"),
            (true, None) => format!("materials[{i}]"),
            (false, _) => "default material".to_string(),
        };
        for issue in issues {
            ctx.warn(&element, issue);
        }
        material_mappings.push(text);
    }

    // Extensions the file uses that no element has warned about yet.
    for ext in &ctx.root.extensions_used {
        let known = data::is_known_extension(ext);
        let required = ctx.root.extensions_required.contains(ext);
        let mentioned = ctx.warnings.borrow().iter().any(|w| w.contains(ext.as_str()));
        if !known && !required && !mentioned {
            ctx.warn("extensionsUsed", format!("{ext} is not supported; it is ignored"));
        }
    }

    let warnings = ctx.warnings.into_inner();
    Ok(SceneDesc {
        source: path.to_string(),
        meshes: walk.meshes,
        instances: walk.instances,
        materials: mats,
        textures: textures.list,
        punctual_lights: walk.lights,
        cameras: walk.cameras,
        environment: None,
        channels: anims.channels,
        duration: anims.duration,
        material_mappings,
        warnings,
    })
}
