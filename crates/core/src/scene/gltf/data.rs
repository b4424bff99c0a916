//! Reading the file: .gltf / .glb containers, the JSON document, buffers and accessors.
//!
//! Everything here is checked by hand before it is used: the `gltf` crate panics on some
//! malformed files and returns nothing, without saying why, for an accessor that runs past
//! its buffer. Every error names the element at fault (`buffers[1]`, `accessors[3]`, ...).

use std::cell::RefCell;
use std::path::{Path, PathBuf};

use base64::engine::{DecodePaddingMode, GeneralPurpose, GeneralPurposeConfig};
use base64::Engine as _;
use gltf::json;
use gltf::json::accessor::{ComponentType, Type};
use gltf::json::validation::{Checked, Validate};

use crate::error::{SceneError, SceneResult};

/// Compression extensions: an element that uses one cannot be read here. Where the file requires
/// the extension, such elements may have no uncompressed fallback, so that is an error; other
/// unknown required extensions are a warning.
const COMPRESSION: &[(&str, &str)] = &[
    ("KHR_draco_mesh_compression", "a Draco-compressed mesh"),
    ("EXT_meshopt_compression", "a meshopt-compressed buffer view"),
    ("KHR_meshopt_compression", "a meshopt-compressed buffer view"),
];

/// The first element compressed with an extension the file requires, as an error.
pub(super) fn required_compression(file: &str, raw: &json::Value, required: &[String]) -> SceneResult<()> {
    let required: Vec<&(&str, &str)> = COMPRESSION.iter().filter(|(ext, _)| required.iter().any(|r| r == ext)).collect();
    if required.is_empty() {
        return Ok(());
    }
    let mut elements: Vec<(String, &json::Value)> = Vec::new();
    for (mi, mesh) in json_list(raw, "meshes").iter().enumerate() {
        for (pi, prim) in json_list(mesh, "primitives").iter().enumerate() {
            elements.push((format!("meshes[{mi}].primitives[{pi}]"), prim));
        }
    }
    elements.extend(json_list(raw, "bufferViews").iter().enumerate().map(|(i, v)| (format!("bufferViews[{i}]"), v)));
    for (ext, what) in required {
        if let Some((element, _)) = elements.iter().find(|(_, v)| v.get("extensions").and_then(|e| e.get(*ext)).is_some()) {
            return Err(SceneError::new(file, element, format!("{ext} is not supported, and the file requires it: {what} cannot be read")));
        }
    }
    Ok(())
}

/// The array at `key` of a JSON object, or nothing (absent, or not an array).
fn json_list<'a>(v: &'a json::Value, key: &str) -> &'a [json::Value] {
    v.get(key).and_then(|l| l.as_array()).map_or(&[], |l| l.as_slice())
}

/// Extensions this importer reads besides the material ones (`materials::MATERIAL_EXTENSIONS`).
const KNOWN_EXTENSIONS: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_texture_transform",
    // Integer vertex attributes are dequantized on read.
    "KHR_mesh_quantization",
    // WebP textures (Blender's exporter writes them on request).
    "EXT_texture_webp",
    // Mesh instances on a node (`nodes::gpu_instances`).
    "EXT_mesh_gpu_instancing",
    // Hidden subtrees (`nodes::node_visible`; animated through `pointers`).
    "KHR_node_visibility",
    // Animated camera, light and node properties (`pointers`; others are warned about there).
    "KHR_animation_pointer",
];

/// Whether extension `ext` is read (the material extensions are listed with the materials).
pub(super) fn is_known_extension(ext: &str) -> bool {
    KNOWN_EXTENSIONS.contains(&ext) || super::materials::MATERIAL_EXTENSIONS.contains(&ext)
}

/// The parsed document with its buffers, shared by all import stages.
pub(super) struct Ctx {
    /// The path as the user gave it (for messages).
    pub file: String,
    /// Folder that relative URIs are resolved against.
    pub dir: PathBuf,
    pub root: json::Root,
    /// The raw JSON, for extensions the typed document does not keep.
    pub raw: json::Value,
    /// What the typed document left out of the raw one.
    pub leniency: Leniency,
    pub buffers: Vec<Vec<u8>>,
    pub warnings: RefCell<Vec<String>>,
}

impl Ctx {
    pub fn err(&self, element: impl Into<String>, message: impl Into<String>) -> SceneError {
        SceneError::new(&self.file, element, message)
    }

    pub fn warn(&self, element: &str, message: impl AsRef<str>) {
        let line = if element.is_empty() {
            format!("{}: {}", self.file, message.as_ref())
        } else {
            format!("{}: {}: {}", self.file, element, message.as_ref())
        };
        let mut w = self.warnings.borrow_mut();
        if !w.contains(&line) {
            w.push(line);
        }
    }

    pub fn raw_at(&self, top: &str, index: usize) -> Option<&json::Value> {
        self.raw.get(top)?.get(index)
    }

    /// Extension `name` of element `index` of `top` in the raw JSON, for extensions the typed
    /// document does not keep.
    pub fn raw_extension(&self, top: &str, index: usize, name: &str) -> Option<&json::Value> {
        self.raw_at(top, index)?.get("extensions")?.get(name)
    }

    /// The file's KHR_lights_punctual lights (none without the extension).
    pub fn punctual_lights(&self) -> &[json::extensions::scene::khr_lights_punctual::Light] {
        self.root.extensions.as_ref().and_then(|e| e.khr_lights_punctual.as_ref()).map_or(&[], |l| &l.lights[..])
    }
}

/// Describes an I/O error in a few words ("No such file", "Permission denied", ...).
pub(super) fn io_message(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::NotFound => "No such file".into(),
        std::io::ErrorKind::PermissionDenied => "Permission denied".into(),
        _ => {
            let s = e.to_string();
            match s.find(" (os error") {
                Some(i) => s[..i].to_string(),
                None => s,
            }
        }
    }
}

/// Reads the file and splits a .glb into its JSON and BIN chunks.
pub(super) fn read_container(file: &str) -> SceneResult<(Vec<u8>, Option<Vec<u8>>)> {
    let bytes = std::fs::read(file).map_err(|e| SceneError::new(file, "", format!("cannot read the file: {}", io_message(&e))))?;
    if !bytes.starts_with(b"glTF") {
        // A .glb whose header is damaged would otherwise be read, and refused, as JSON.
        let glb_name = Path::new(file).extension().is_some_and(|e| e.eq_ignore_ascii_case("glb"));
        let json_like = bytes.iter().find(|b| !b.is_ascii_whitespace()).is_some_and(|&b| b == b'{' || b == 0xEF);
        if glb_name && !json_like {
            return Err(SceneError::new(file, "", "not a valid .glb file: it does not start with the magic bytes \"glTF\""));
        }
        return Ok((bytes, None));
    }
    let bad = |m: String| SceneError::new(file, "", format!("not a valid .glb file: {m}"));
    let u32_at = |o: usize| -> Option<u32> { bytes.get(o..o + 4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]])) };
    let version = u32_at(4).ok_or_else(|| bad("the 12-byte header is truncated".into()))?;
    if version != 2 {
        return Err(bad(format!("container version {version}; only glTF 2.0 (version 2) is supported")));
    }
    let length = u32_at(8).ok_or_else(|| bad("the 12-byte header is truncated".into()))? as usize;
    if length > bytes.len() {
        return Err(bad(format!("the header says {length} bytes but the file has {} (truncated?)", bytes.len())));
    }
    let mut json: Option<Vec<u8>> = None;
    let mut bin: Option<Vec<u8>> = None;
    let mut off = 12usize;
    let mut chunk = 0;
    while off + 8 <= length {
        let clen = u32_at(off).unwrap_or(0) as usize;
        let ctype = u32_at(off + 4).unwrap_or(0);
        let start = off + 8;
        let end = start
            .checked_add(clen)
            .filter(|&e| e <= length)
            .ok_or_else(|| bad(format!("chunk {chunk} ({clen} bytes) runs past the end of the file")))?;
        match ctype {
            0x4E4F_534A if chunk == 0 => json = Some(bytes[start..end].to_vec()),
            0x004E_4942 if chunk == 1 => bin = Some(bytes[start..end].to_vec()),
            0x4E4F_534A | 0x004E_4942 => {
                return Err(bad(format!("chunk {chunk} is out of order (JSON must come first, then at most one BIN)")))
            }
            _ => {} // Unknown chunks are skipped, as the spec asks.
        }
        // Chunk lengths include their padding, so the next chunk starts right here.
        off = end;
        chunk += 1;
    }
    let json = json.ok_or_else(|| bad("the first chunk is not a JSON chunk".into()))?;
    Ok((json, bin))
}

/// Parses the JSON twice: as the typed document, and as a plain value for extension lookups.
pub(super) fn parse_json(file: &str, bytes: &[u8]) -> SceneResult<(json::Root, json::Value, Leniency)> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let raw: json::Value = json::deserialize::from_slice(bytes).map_err(|e| SceneError::new(file, "", format!("invalid JSON: {e}")))?;
    if !raw.is_object() {
        return Err(SceneError::new(file, "", "invalid glTF: the top level is not a JSON object"));
    }
    if let Some(v) = raw.get("asset").and_then(|a| a.get("version")).and_then(|v| v.as_str()) {
        if !v.starts_with("2.") {
            return Err(SceneError::new(file, "asset.version", format!("glTF version {v} is not supported (only 2.x)")));
        }
    }
    let (lenient, leniency) = lenient_copy(&raw);
    // Parsed from the bytes where nothing was changed, for errors with a line and column.
    let root: Result<json::Root, _> = match lenient {
        Some(doc) => json::deserialize::from_value(doc),
        None => json::deserialize::from_slice(bytes),
    };
    let root = root.map_err(|e| SceneError::new(file, "", format!("invalid glTF: {e}")))?;
    Ok((root, raw, leniency))
}

/// What the typed document was spared of a valid file: properties the spec makes optional that
/// the `gltf` crate's types require.
#[derive(Default)]
pub(super) struct Leniency {
    /// (element, message) for each thing left out.
    pub warnings: Vec<(String, String)>,
    /// Per animation, the file's index of each channel kept, where some were left out.
    pub channel_index: Vec<Option<Vec<usize>>>,
}

impl Leniency {
    /// The file's index of kept channel `ci` of animation `ai`.
    pub fn channel(&self, ai: usize, ci: usize) -> usize {
        match self.channel_index.get(ai) {
            Some(Some(kept)) => kept.get(ci).copied().unwrap_or(ci),
            _ => ci,
        }
    }
}

/// A copy of the document the typed one can hold, or `None` where it can hold it as it is:
/// a scene without `nodes` gets an empty list (spec: optional), and an animation channel whose
/// target has no `node` (spec: then an extension, such as KHR_animation_pointer, names what it
/// animates) is left out: with a warning, unless it is a KHR_animation_pointer channel, which
/// `pointers` reads.
fn lenient_copy(raw: &json::Value) -> (Option<json::Value>, Leniency) {
    let targetless = |channel: &json::Value| channel.get("target").is_some_and(|t| t.is_object() && t.get("node").is_none());
    let animations = json_list(raw, "animations");
    let any_targetless = animations.iter().any(|a| json_list(a, "channels").iter().any(targetless));
    let empty_scenes: Vec<usize> =
        json_list(raw, "scenes").iter().enumerate().filter(|(_, s)| s.is_object() && s.get("nodes").is_none()).map(|(i, _)| i).collect();
    let mut leniency = Leniency::default();
    if empty_scenes.is_empty() && !any_targetless {
        return (None, leniency);
    }
    let mut doc = raw.clone();
    for i in empty_scenes {
        doc["scenes"][i]["nodes"] = json::Value::Array(Vec::new());
    }
    for (ai, animation) in animations.iter().enumerate().filter(|_| any_targetless) {
        let channels = json_list(animation, "channels");
        let (mut kept, mut index) = (Vec::new(), Vec::new());
        for (ci, channel) in channels.iter().enumerate() {
            if targetless(channel) {
                // KHR_animation_pointer channels are read from the raw document (`pointers`).
                if channel["target"].get("path").and_then(|p| p.as_str()) != Some("pointer") {
                    leniency.warnings.push((format!("animations[{ai}].channels[{ci}]"), "its target names no node; the channel is ignored".to_string()));
                }
            } else {
                kept.push(channel.clone());
                index.push(ci);
            }
        }
        let dropped = index.len() < channels.len();
        if dropped {
            doc["animations"][ai]["channels"] = json::Value::Array(kept);
        }
        leniency.channel_index.push(dropped.then_some(index));
    }
    (Some(doc), leniency)
}

/// Checks the document's references and enumerations.
///
/// The `gltf` crate's own validation indexes a primitive's POSITION accessor before checking
/// that it exists, so attribute references are checked here first.
pub(super) fn validate(file: &str, root: &json::Root) -> SceneResult<()> {
    let nacc = root.accessors.len();
    for (mi, mesh) in root.meshes.iter().enumerate() {
        for (pi, prim) in mesh.primitives.iter().enumerate() {
            for (sem, acc) in &prim.attributes {
                if acc.value() >= nacc {
                    let name = match sem {
                        Checked::Valid(s) => s.to_string(),
                        Checked::Invalid => "?".into(),
                    };
                    return Err(SceneError::new(
                        file,
                        format!("meshes[{mi}].primitives[{pi}].attributes[\"{name}\"]"),
                        format!("accessors[{}] does not exist (the file has {nacc} accessors)", acc.value()),
                    ));
                }
            }
        }
    }
    let mut errors: Vec<(String, json::validation::Error)> = Vec::new();
    root.validate(root, json::Path::new, &mut |path, error| errors.push((path().to_string(), error)));
    let empty_texture_sources: Vec<String> = root
        .textures
        .iter()
        .enumerate()
        .filter(|(_, t)| t.source.value() == u32::MAX as usize)
        .map(|(i, _)| format!("textures[{i}].source"))
        .collect();
    for (path, error) in errors {
        use json::validation::Error as E;
        let message = match error {
            // extensionsRequired is checked against our own list (a warning, not an error).
            E::Unsupported => continue,
            // A texture without an image is valid glTF (the validator's samples have one); the
            // material importer ignores it with a warning. The `gltf` crate reports it unless its
            // `allow_empty_texture` feature is on.
            E::Missing if empty_texture_sources.contains(&path) => continue,
            // An accessor without a buffer view is all zeros (spec 3.6.2.3), which the reader
            // gives; the `gltf` crate wants one unless the accessor is sparse.
            E::Missing if path.starts_with("accessors[") && path.ends_with("].bufferView") => continue,
            E::IndexOutOfBounds => "refers to an element that does not exist",
            E::Invalid => "invalid value",
            E::Missing => "a required property is missing",
            E::Oversize => "size exceeds the system's limits",
        };
        return Err(SceneError::new(file, path, message));
    }
    Ok(())
}

fn b64() -> GeneralPurpose {
    GeneralPurpose::new(
        &base64::alphabet::STANDARD,
        GeneralPurposeConfig::new().with_decode_padding_mode(DecodePaddingMode::Indifferent).with_decode_allow_trailing_bits(true),
    )
}

/// Percent-decodes a relative URI (lenient: a malformed escape is kept as-is).
fn percent_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            let h = std::str::from_utf8(&b[i + 1..i + 3]).ok().and_then(|h| u8::from_str_radix(h, 16).ok());
            if let Some(v) = h {
                out.push(v);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// The bytes behind a URI: a `data:` URI (any media type, base64) or a file relative to `dir`.
/// Errors are plain messages; the caller names the element.
pub(super) fn read_uri(dir: &Path, uri: &str) -> Result<Vec<u8>, String> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let comma = rest.find(',').ok_or("malformed data: URI (no ',')")?;
        let (meta, payload) = (&rest[..comma], &rest[comma + 1..]);
        if !meta.ends_with(";base64") {
            return Err("data: URIs without base64 encoding are not supported".into());
        }
        let cleaned: String = payload.chars().filter(|c| !c.is_ascii_whitespace()).collect();
        return b64().decode(cleaned.as_bytes()).map_err(|e| format!("invalid base64 in data: URI: {e}"));
    }
    let lower = uri.to_ascii_lowercase();
    let rel = if let Some(p) = uri.strip_prefix("file://") {
        p.to_string()
    } else if lower.contains("://") {
        return Err(format!("cannot read '{uri}': only data: URIs and relative file paths are supported"));
    } else {
        percent_decode(uri)
    };
    let p = dir.join(&rel);
    std::fs::read(&p).map_err(|e| format!("cannot read '{rel}': {}", io_message(&e)))
}

/// Loads every buffer and checks that it holds at least `byteLength` bytes.
pub(super) fn load_buffers(file: &str, dir: &Path, root: &json::Root, mut bin: Option<Vec<u8>>) -> SceneResult<Vec<Vec<u8>>> {
    let mut out = Vec::with_capacity(root.buffers.len());
    for (i, b) in root.buffers.iter().enumerate() {
        let el = format!("buffers[{i}]");
        let (data, what) = match &b.uri {
            Some(uri) => {
                let what = if uri.starts_with("data:") { "the data: URI".to_string() } else { format!("'{uri}'") };
                (read_uri(dir, uri).map_err(|m| SceneError::new(file, &el, m))?, what)
            }
            None => match bin.take() {
                Some(d) if i == 0 => (d, "the GLB BIN chunk".to_string()),
                _ => return Err(SceneError::new(file, &el, "buffer has no uri, and only buffers[0] of a .glb file can use the BIN chunk")),
            },
        };
        let need = b.byte_length.0;
        if (data.len() as u64) < need {
            return Err(SceneError::new(file, &el, format!("{what} has {} bytes, but byteLength is {need}", data.len())));
        }
        out.push(data);
    }
    Ok(out)
}

/// A checked byte range of a buffer view.
pub(super) fn view_bytes(ctx: &Ctx, view: usize) -> SceneResult<(&[u8], Option<usize>)> {
    let el = format!("bufferViews[{view}]");
    let v = ctx.root.buffer_views.get(view).ok_or_else(|| ctx.err(&el, "does not exist"))?;
    let bi = v.buffer.value();
    let data = ctx.buffers.get(bi).ok_or_else(|| ctx.err(&el, format!("buffers[{bi}] does not exist")))?;
    let declared = ctx.root.buffers[bi].byte_length.0;
    let off = v.byte_offset.map_or(0, |o| o.0);
    let len = v.byte_length.0;
    let end = off.checked_add(len).ok_or_else(|| ctx.err(&el, "byteOffset + byteLength overflows"))?;
    if end > declared || end > data.len() as u64 {
        return Err(ctx.err(&el, format!("runs past the end of buffers[{bi}]: byteOffset {off} + byteLength {len} > {declared} bytes")));
    }
    let stride = v.byte_stride.map(|s| s.0);
    Ok((&data[off as usize..end as usize], stride))
}

/// An accessor decoded to raw component values (not yet normalized), sparse data applied.
pub(super) struct Decoded {
    pub ty: Type,
    pub ct: ComponentType,
    pub normalized: bool,
    pub count: usize,
    /// `count × comps` values.
    pub data: Vec<f64>,
}

impl Decoded {
    pub fn comps(&self) -> usize {
        self.ty.multiplicity()
    }
}

fn type_name(t: Type) -> &'static str {
    match t {
        Type::Scalar => "SCALAR",
        Type::Vec2 => "VEC2",
        Type::Vec3 => "VEC3",
        Type::Vec4 => "VEC4",
        Type::Mat2 => "MAT2",
        Type::Mat3 => "MAT3",
        Type::Mat4 => "MAT4",
    }
}

pub(super) fn ct_name(c: ComponentType) -> &'static str {
    match c {
        ComponentType::I8 => "BYTE",
        ComponentType::U8 => "UNSIGNED_BYTE",
        ComponentType::I16 => "SHORT",
        ComponentType::U16 => "UNSIGNED_SHORT",
        ComponentType::U32 => "UNSIGNED_INT",
        ComponentType::F32 => "FLOAT",
    }
}

#[inline]
fn read_component(b: &[u8], ct: ComponentType) -> f64 {
    match ct {
        ComponentType::I8 => b[0] as i8 as f64,
        ComponentType::U8 => b[0] as f64,
        ComponentType::I16 => i16::from_le_bytes([b[0], b[1]]) as f64,
        ComponentType::U16 => u16::from_le_bytes([b[0], b[1]]) as f64,
        ComponentType::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
        ComponentType::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
    }
}

/// Where an accessor's elements (or its sparse indices or values) lie in a buffer view.
struct Span {
    view: usize,
    offset: u64,
    count: usize,
    comps: usize,
    ct: ComponentType,
    /// Tightly packed data (sparse arrays) ignore the view's byteStride.
    stride: Option<usize>,
}

/// Reads the elements of a span after checking that they lie inside the view.
fn read_elements(ctx: &Ctx, el: &str, usage: &str, span: Span) -> SceneResult<Vec<f64>> {
    let Span { view, offset, count, comps, ct, stride: stride_override } = span;
    let (bytes, view_stride) = view_bytes(ctx, view)?;
    let csize = ct.size();
    let esize = comps * csize;
    let stride = stride_override.or(view_stride).unwrap_or(esize);
    if stride < esize {
        return Err(ctx.err(el, format!("byteStride {stride} of bufferViews[{view}] is smaller than the element size {esize}{usage}")));
    }
    if count > 0 {
        let need = (count as u64 - 1)
            .checked_mul(stride as u64)
            .and_then(|x| x.checked_add(esize as u64))
            .and_then(|x| x.checked_add(offset))
            .ok_or_else(|| ctx.err(el, format!("size overflows{usage}")))?;
        if need > bytes.len() as u64 {
            return Err(ctx.err(
                el,
                format!("runs past the end of bufferViews[{view}]: {count} elements of {esize} bytes at byteOffset {offset} (stride {stride}) need {need} bytes, the view has {}{usage}", bytes.len()),
            ));
        }
    }
    let mut out = Vec::with_capacity(count * comps);
    for i in 0..count {
        let base = offset as usize + i * stride;
        for c in 0..comps {
            let o = base + c * csize;
            out.push(read_component(&bytes[o..o + csize], ct));
        }
    }
    Ok(out)
}

/// Decodes accessor `idx`, which must have one of the `types`. `usage` says what it is used for.
pub(super) fn decode(ctx: &Ctx, idx: usize, types: &[Type], usage: &str) -> SceneResult<Decoded> {
    let el = format!("accessors[{idx}]");
    let usage = if usage.is_empty() { String::new() } else { format!(" ({usage})") };
    let a = ctx.root.accessors.get(idx).ok_or_else(|| ctx.err(&el, format!("does not exist{usage}")))?;
    let ty = match a.type_ {
        Checked::Valid(t) => t,
        Checked::Invalid => return Err(ctx.err(&el, format!("invalid type{usage}"))),
    };
    let ct = match a.component_type {
        Checked::Valid(c) => c.0,
        Checked::Invalid => return Err(ctx.err(&el, format!("invalid componentType{usage}"))),
    };
    if !types.contains(&ty) {
        let want: Vec<&str> = types.iter().map(|t| type_name(*t)).collect();
        return Err(ctx.err(&el, format!("type is {}, expected {}{usage}", type_name(ty), want.join(" or "))));
    }
    if matches!(ty, Type::Mat2 | Type::Mat3 | Type::Mat4) && ct.size() < 4 {
        return Err(ctx.err(&el, format!("matrices of {} are not supported{usage}", ct_name(ct))));
    }
    let count = a.count.0 as usize;
    if a.count.0 > usize::MAX as u64 / 64 {
        return Err(ctx.err(&el, format!("count {} is too large{usage}", a.count.0)));
    }
    let comps = ty.multiplicity();
    let offset = a.byte_offset.map_or(0, |o| o.0);
    let mut data = match a.buffer_view {
        Some(v) => read_elements(ctx, &el, &usage, Span { view: v.value(), offset, count, comps, ct, stride: None })?,
        None => {
            // No buffer view: all zeros, which sparse data may override (spec 3.6.2.3). Nothing
            // in the file backs the size, so it is bounded here.
            if count.saturating_mul(comps) > (1 << 24) {
                return Err(ctx.err(&el, format!("count {count} is too large{usage}")));
            }
            vec![0.0; count * comps]
        }
    };
    if let Some(sp) = &a.sparse {
        let n = sp.count.0 as usize;
        if n > count {
            return Err(ctx.err(&el, format!("sparse.count {n} exceeds count {count}{usage}")));
        }
        let ict = match sp.indices.component_type {
            Checked::Valid(c) => c.0,
            Checked::Invalid => return Err(ctx.err(&el, format!("invalid sparse.indices.componentType{usage}"))),
        };
        let idx_vals = read_elements(
            ctx,
            &el,
            &usage,
            Span {
                view: sp.indices.buffer_view.value(),
                offset: sp.indices.byte_offset.0,
                count: n,
                comps: 1,
                ct: ict,
                stride: Some(ict.size()),
            },
        )?;
        let vals = read_elements(
            ctx,
            &el,
            &usage,
            Span {
                view: sp.values.buffer_view.value(),
                offset: sp.values.byte_offset.0,
                count: n,
                comps,
                ct,
                stride: Some(comps * ct.size()),
            },
        )?;
        let mut prev: Option<usize> = None;
        for (k, &iv) in idx_vals.iter().enumerate() {
            let i = iv as usize;
            if i >= count || prev.is_some_and(|p| i <= p) {
                return Err(ctx.err(&el, format!("sparse index {i} at position {k} is out of range or not increasing{usage}")));
            }
            prev = Some(i);
            data[i * comps..(i + 1) * comps].copy_from_slice(&vals[k * comps..(k + 1) * comps]);
        }
    }
    Ok(Decoded { ty, ct, normalized: a.normalized, count, data })
}

/// Float values of an accessor: floats as they are, normalized integers mapped to [0, 1] or
/// [-1, 1] as the spec defines, other integers as their value (KHR_mesh_quantization).
/// `allow_int` false rejects integer component types.
pub(super) fn read_floats(ctx: &Ctx, idx: usize, types: &[Type], allow_int: bool, usage: &str) -> SceneResult<Decoded> {
    let mut d = decode(ctx, idx, types, usage)?;
    if d.ct != ComponentType::F32 {
        if !allow_int {
            let u = if usage.is_empty() { String::new() } else { format!(" ({usage})") };
            return Err(ctx.err(format!("accessors[{idx}]"), format!("componentType is {}, expected FLOAT{u}", ct_name(d.ct))));
        }
        if d.normalized {
            let f = |v: f64| -> f64 {
                match d.ct {
                    ComponentType::I8 => (v / 127.0).max(-1.0),
                    ComponentType::U8 => v / 255.0,
                    ComponentType::I16 => (v / 32767.0).max(-1.0),
                    ComponentType::U16 => v / 65535.0,
                    ComponentType::U32 => v / 4294967295.0,
                    ComponentType::F32 => v,
                }
            };
            for v in d.data.iter_mut() {
                *v = f(*v);
            }
        }
    }
    Ok(d)
}

/// Index of the first non-finite value, if any.
pub(super) fn first_non_finite(d: &Decoded) -> Option<(usize, f64)> {
    let c = d.comps().max(1);
    d.data.iter().position(|v| !(*v as f32).is_finite()).map(|i| (i / c, d.data[i]))
}

/// Indices of a primitive (UNSIGNED_BYTE / SHORT / INT scalars).
pub(super) fn read_indices(ctx: &Ctx, idx: usize, usage: &str) -> SceneResult<Vec<u32>> {
    let d = decode(ctx, idx, &[Type::Scalar], usage)?;
    if !matches!(d.ct, ComponentType::U8 | ComponentType::U16 | ComponentType::U32) {
        return Err(ctx
            .err(format!("accessors[{idx}]"), format!("componentType is {}; indices must be unsigned integers ({usage})", ct_name(d.ct))));
    }
    Ok(d.data.iter().map(|&v| v as u32).collect())
}
