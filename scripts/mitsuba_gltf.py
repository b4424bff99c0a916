"""A glTF 2.0 scene as a Mitsuba 3 scene, for references: only what Mitsuba renders the same way.

Reads a ``.gltf`` or ``.glb`` file (embedded or external buffers, external or embedded PNG/JPEG
images) and builds a Mitsuba scene dictionary of its pose at one time, so that a Mitsuba render is
a reference for ``pathsweep render`` of the same file: same camera, resolution, depth and
environment. It maps only the features whose Mitsuba counterpart computes the same integral, and
refuses anything else with :class:`Unsupported` (one line naming the file and the element),
rather than making a reference that differs for a reason nobody sees:

* node hierarchy (TRS or matrix) and node animation (translation, rotation, scale; STEP, LINEAR
  with shortest-arc slerp, CUBICSPLINE), evaluated at ``time_s`` as pathsweep does: per node,
  then composed, clamped outside the keys; several animations share one clock;
* triangle primitives with POSITION, NORMAL (smooth shading; without it the face normal) and
  TEXCOORD_0, baked to world space (a mirroring transform keeps the front face, as in glTF);
* materials:
  - Lambert (metallic 0, ``KHR_materials_specular.specularFactor`` 0) -> ``diffuse``, with
    ``baseColorTexture`` -> ``bitmap`` (sRGB decoded, bilinear, the sampler's wrap mode, a
    KHR_texture_transform as its ``to_uv``);
  - white metal (metallic 1, base colour 1: the Fresnel term is 1 in both) -> ``conductor``
    (roughness 0) or ``roughconductor`` GGX with alpha = roughness^2, ``material`` none.
    Mitsuba's microfacet models use Smith's *separable* masking-shadowing, glTF's (and
    pathsweep's) the height-correlated one: they agree for small roughness only (at roughness
    0.25 the albedos differ by under 0.03 % up to 75 degrees from the normal, 0.65 % at 85; at
    roughness 0.5, 1.3 % at 75 degrees), so a rougher white metal goes to the plugin below;
  - closed glass (transmission 1, metallic 0, ``KHR_materials_volume`` thickness > 0) ->
    ``dielectric`` (roughness 0) or ``roughdielectric`` (GGX, same remark) with int_ior = ior;
    an attenuation colour and distance become an absorbing ``homogeneous`` interior medium
    (sigma_t = -ln(colour) / distance, albedo 0) under ``volpath``;
  - smooth thin walls (transmission 1 without a volume, roughness 0) -> ``thindielectric``
    (internal reflections summed, as pbrt-v4's and pathsweep's), baseColorFactor as its
    ``specular_transmittance``;
  - the rest of the metallic-roughness model (the dielectric layer of metallic 0 materials,
    tinted and very rough metals, metallic in between; with baseColorTexture and
    metallicRoughnessTexture, KHR_materials_ior and KHR_materials_specular's factors and
    textures), with a roughness factor > 0 ->
    ``gltf_metallic_roughness``, a Python plugin written from the specification's appendix B
    (``scripts/mitsuba_gltf_bsdf.py``): Mitsuba has no BSDF of its own for it;
  - a ``normalTexture`` -> ``normalmap`` around the BSDF (its scale baked into the texels;
    ``flip_invalid_normals`` and ``use_shadowing_function`` off, which glTF's model has not), on
    flat primitives without TANGENT and with a layout that is not mirrored: there Mitsuba's
    frame (dp/du, n x dp/du) is glTF's (MikkTSpace; the bitangent up the image);
  - ``doubleSided`` opaque materials -> ``twosided``;
  - emissiveFactor x ``KHR_materials_emissive_strength`` (x emissiveTexture, baked into a linear
    ``bitmap``) -> an ``area`` emitter (front face only);
* KHR_lights_punctual point lights -> ``point`` (intensity in candela = W/sr, as pathsweep reads
  it), spot lights -> ``gltf_spot``, a plugin with the extension's falloff
  (``scripts/mitsuba_gltf_spot.py``; Mitsuba's ``spot`` falls off linearly in the angle), and
  directional lights -> ``directional`` (irradiance = intensity);
* the first perspective camera met depth first (or the one named), ``fov_axis`` y;
* the environment as pathsweep's ``--environment``: none by default, a constant radiance, or an
  equirectangular map with its rotation; a scene without any light gets the uniform radiance 1
  pathsweep gives it.

Not mapped (refused): normal maps on curved, mirrored or TANGENT-carrying primitives or on
transmission, other extension textures, KHR_materials_specular on transmission, roughness 0 on
a tinted metal or a dielectric layer (a delta lobe), rough glass above roughness 0.3, rough
thin-walled transmission, alpha modes, doubleSided emitters, skins, morph targets, pointer
animations and scenes without a camera.

Usage from Python::

    import mitsuba_gltf                       # with scripts/ on sys.path
    mi = mitsuba_gltf.set_variant()           # llvm_ad_rgb if it works, else scalar_rgb
    scene = mitsuba_gltf.load("scene.gltf", resolution=(64, 64), spp=64, max_depth=8, time_s=0.0)
    image = mi.render(scene, seed=0)          # (H, W, 3), row 0 at the top

As a script: ``python scripts/mitsuba_gltf.py SCENE.gltf --exr out.exr [--frame K --fps F]``, or
``... SCENE.gltf --out DIR --frames A:B --spp N`` for a run folder of the animation (frames/,
variance/, render.json, as ``pathsweep reference`` writes it) that ``pathsweep compare`` takes
as its reference.
"""

from __future__ import annotations

import argparse
import base64
import json
import math
import struct
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import mitsuba_gltf_bsdf  # noqa: E402
import mitsuba_gltf_spot  # noqa: E402
from mitsuba_scene import render_batches, set_variant, write_ply  # noqa: E402,F401  (set_variant: for callers)


class Unsupported(ValueError):
    """The file uses something this converter cannot render the way pathsweep does."""


#: Above this roughness Mitsuba's separable Smith term and glTF's height-correlated one differ by
#: more than 0.1 % of the albedo up to 75 degrees from the normal (1.3 % at roughness 0.5).
MAX_GGX_ROUGHNESS = 0.3


# ---------------------------------------------------------------------------------------------
# Reading the file
# ---------------------------------------------------------------------------------------------

_COMPONENTS = {5120: "i1", 5121: "u1", 5122: "<i2", 5123: "<u2", 5125: "<u4", 5126: "<f4"}
_NORMALIZED_SCALE = {5120: 127.0, 5121: 255.0, 5122: 32767.0, 5123: 65535.0}
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


@dataclass
class Gltf:
    path: Path
    doc: dict
    buffers: list[bytes]

    def fail(self, element: str, why: str) -> Unsupported:
        return Unsupported(f"{self.path}: {element}: {why}")

    def list(self, key: str) -> list:
        return self.doc.get(key, [])

    def view_bytes(self, index: int) -> tuple[bytes, int | None]:
        view = self.list("bufferViews")[index]
        data = self.buffers[view["buffer"]]
        start = view.get("byteOffset", 0)
        return data[start : start + view["byteLength"]], view.get("byteStride")

    def accessor(self, index: int) -> np.ndarray:
        """The accessor's elements as float64 (normalized integers scaled to [0, 1] / [-1, 1])."""
        acc = self.list("accessors")[index]
        if "sparse" in acc:
            raise self.fail(f"accessors[{index}]", "sparse accessors are not read")
        width = _WIDTH[acc["type"]]
        dtype = np.dtype(_COMPONENTS[acc["componentType"]])
        count = acc["count"]
        if "bufferView" not in acc:
            return np.zeros((count, width))
        data, stride = self.view_bytes(acc["bufferView"])
        offset = acc.get("byteOffset", 0)
        stride = stride or dtype.itemsize * width
        rows = np.lib.stride_tricks.as_strided(
            np.frombuffer(data, np.uint8, len(data) - offset, offset),
            shape=(count, dtype.itemsize * width), strides=(stride, 1),
        )  # fmt: skip
        out = np.ascontiguousarray(rows).view(dtype).reshape(count, width).astype(np.float64)
        if acc.get("normalized"):
            out = np.maximum(out / _NORMALIZED_SCALE[acc["componentType"]], -1.0)
        return out


def read_gltf(path: str | Path) -> Gltf:
    path = Path(path)
    raw = path.read_bytes()
    bin_chunk = None
    if raw[:4] == b"glTF":
        _, _, length = struct.unpack_from("<III", raw, 0)
        offset, doc = 12, None
        while offset < length:
            chunk_length, chunk_type = struct.unpack_from("<II", raw, offset)
            body = raw[offset + 8 : offset + 8 + chunk_length]
            if chunk_type == 0x4E4F534A:
                doc = json.loads(body.decode("utf-8"))
            elif chunk_type == 0x004E4942:
                bin_chunk = body
            offset += 8 + chunk_length
        if doc is None:
            raise Unsupported(f"{path}: GLB without a JSON chunk")
    else:
        doc = json.loads(raw.decode("utf-8"))
    gltf = Gltf(path, doc, [])
    for i, buf in enumerate(doc.get("buffers", [])):
        uri = buf.get("uri")
        gltf.buffers.append(bin_chunk if uri is None else _read_uri(gltf, uri, f"buffers[{i}]"))
    return gltf


def _read_uri(gltf: Gltf, uri: str, element: str) -> bytes:
    if uri.startswith("data:"):
        return base64.b64decode(uri.split(",", 1)[1])
    from urllib.parse import unquote

    file = gltf.path.parent / unquote(uri)
    if not file.exists():
        raise gltf.fail(element, f"{file} does not exist")
    return file.read_bytes()


# ---------------------------------------------------------------------------------------------
# Node transforms at a time
# ---------------------------------------------------------------------------------------------


def _quat_matrix(q) -> np.ndarray:
    x, y, z, w = np.asarray(q, np.float64) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _slerp(a: np.ndarray, b: np.ndarray, s: float) -> np.ndarray:
    if np.dot(a, b) < 0.0:
        b = -b
    d = min(float(np.dot(a, b)), 1.0)
    theta = math.acos(d)
    if theta < 1e-6:
        q = a + s * (b - a)
    else:
        q = (math.sin((1 - s) * theta) * a + math.sin(s * theta) * b) / math.sin(theta)
    return q / np.linalg.norm(q)


def _sample(times: np.ndarray, values: np.ndarray, interpolation: str, rotation: bool, t: float) -> np.ndarray:
    """A glTF sampler at time t: values (K, n), or (3K, n) triples for CUBICSPLINE."""
    cubic = interpolation == "CUBICSPLINE"
    key = (lambda k: values[3 * k + 1]) if cubic else (lambda k: values[k])
    if t <= times[0] or len(times) == 1:
        out = key(0)
    elif t >= times[-1]:
        out = key(len(times) - 1)
    else:
        k = int(np.searchsorted(times, t, side="right")) - 1
        dt = times[k + 1] - times[k]
        s = (t - times[k]) / dt
        if interpolation == "STEP":
            out = key(k)
        elif cubic:
            p0, m0 = values[3 * k + 1], values[3 * k + 2] * dt
            p1, m1 = values[3 * (k + 1) + 1], values[3 * (k + 1)] * dt
            s2, s3 = s * s, s * s * s
            out = (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * m0 + (-2 * s3 + 3 * s2) * p1 + (s3 - s2) * m1
        elif rotation:
            out = _slerp(values[k], values[k + 1], s)
        else:
            out = (1 - s) * values[k] + s * values[k + 1]
    return out / np.linalg.norm(out) if rotation else out


def _node_tracks(gltf: Gltf) -> dict[tuple[int, str], tuple[np.ndarray, np.ndarray, str]]:
    tracks = {}
    for a, anim in enumerate(gltf.list("animations")):
        for c, channel in enumerate(anim["channels"]):
            target = channel["target"]
            element = f"animations[{a}].channels[{c}]"
            path = target.get("path")
            if path == "pointer" or "node" not in target:
                raise gltf.fail(element, "pointer animations are not mapped")
            if path == "weights":
                raise gltf.fail(element, "morph target weights are not mapped")
            sampler = anim["samplers"][channel["sampler"]]
            times = gltf.accessor(sampler["input"])[:, 0]
            values = gltf.accessor(sampler["output"])
            tracks[(target["node"], path)] = (times, values, sampler.get("interpolation", "LINEAR"))
    return tracks


def _local_matrix(gltf: Gltf, index: int, tracks, t: float) -> np.ndarray:
    node = gltf.list("nodes")[index]
    if "matrix" in node:
        return np.asarray(node["matrix"], np.float64).reshape(4, 4).T  # column-major in the file
    trs = {
        "translation": np.asarray(node.get("translation", [0, 0, 0]), np.float64),
        "rotation": np.asarray(node.get("rotation", [0, 0, 0, 1]), np.float64),
        "scale": np.asarray(node.get("scale", [1, 1, 1]), np.float64),
    }
    for path in trs:
        if (index, path) in tracks:
            times, values, interpolation = tracks[(index, path)]
            trs[path] = _sample(times, values, interpolation, path == "rotation", t)
    m = np.eye(4)
    m[:3, :3] = _quat_matrix(trs["rotation"]) * trs["scale"]
    m[:3, 3] = trs["translation"]
    return m


def world_matrices(gltf: Gltf, t: float) -> list[tuple[int, np.ndarray]]:
    """(node, world matrix) for every node of the default scene, depth first in file order."""
    tracks = _node_tracks(gltf)
    scenes = gltf.list("scenes")
    roots = scenes[gltf.doc.get("scene", 0)]["nodes"] if scenes else []
    out: list[tuple[int, np.ndarray]] = []

    def visit(index: int, parent: np.ndarray) -> None:
        world = parent @ _local_matrix(gltf, index, tracks, t)
        out.append((index, world))
        for child in gltf.list("nodes")[index].get("children", []):
            visit(child, world)

    for root in roots:
        visit(root, np.eye(4))
    return out


# ---------------------------------------------------------------------------------------------
# Materials
# ---------------------------------------------------------------------------------------------


def _rgb(value) -> dict:
    return {"type": "rgb", "value": [float(c) for c in value]}


_WRAP = {33071: "clamp", 33648: "mirror", 10497: "repeat"}


def _texture(gltf: Gltf, info: dict, element: str, image_dir: Path, srgb: bool) -> dict:
    """A glTF texture reference as a Mitsuba ``bitmap`` (sRGB decoded when ``srgb``)."""
    transform = info.get("extensions", {}).get("KHR_texture_transform")
    if info.get("texCoord", 0) != 0 or (transform or {}).get("texCoord", 0) != 0:
        raise gltf.fail(element, "a texture read through TEXCOORD_1 is not mapped")
    if set(info.get("extensions", {})) - {"KHR_texture_transform"}:
        raise gltf.fail(element, f"texture extensions {sorted(info['extensions'])} are not mapped")
    texture = gltf.list("textures")[info["index"]]
    image_index = texture.get("source")
    if image_index is None:
        raise gltf.fail(element, "texture without an image")
    image = gltf.list("images")[image_index]
    if "uri" in image:
        data = _read_uri(gltf, image["uri"], f"images[{image_index}]")
    else:
        data = gltf.view_bytes(image["bufferView"])[0]
    suffix = ".jpg" if data[:2] == b"\xff\xd8" else ".png"
    file = image_dir / f"image{image_index}{suffix}"
    file.write_bytes(data)
    sampler = gltf.list("samplers")[texture["sampler"]] if "sampler" in texture else {}
    wrap_s, wrap_t = (_WRAP[sampler.get(k, 10497)] for k in ("wrapS", "wrapT"))
    if wrap_s != wrap_t:
        raise gltf.fail(element, "different wrap modes along u and v are not mapped")
    bitmap = {"type": "bitmap", "filename": str(file), "raw": not srgb, "filter_type": "bilinear", "wrap_mode": wrap_s}
    if transform is not None:
        bitmap["to_uv"] = _texture_transform(transform)
    return bitmap


def _texture_transform(transform: dict):
    """KHR_texture_transform as pathsweep reads it: uv' = T(offset) R(rotation) S(scale) uv, where R
    has the rows (cos, sin) and (-sin, cos) (docs/conventions.md)."""
    import mitsuba as mi

    ox, oy = transform.get("offset", [0.0, 0.0])
    angle = float(transform.get("rotation", 0.0))
    sx, sy = transform.get("scale", [1.0, 1.0])
    c, s = math.cos(angle), math.sin(angle)
    t = np.array([[1.0, 0.0, ox], [0.0, 1.0, oy], [0.0, 0.0, 1.0]])
    r = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    m = t @ r @ np.diag([sx, sy, 1.0])
    return mi.ScalarTransform3f(mi.ScalarMatrix3f(m.tolist()))


def _texels(bitmap: dict, mode: str = "RGB") -> np.ndarray:
    """A ``bitmap``'s 8-bit image as floats in [0, 1] (H, W, channels of ``mode``), undecoded."""
    from PIL import Image

    return np.asarray(Image.open(bitmap["filename"]).convert(mode), np.float64) / 255.0


def _baked(bitmap: dict, suffix: str, texels: np.ndarray) -> dict:
    """``bitmap`` (its sampler, wrap mode and transform) reading the linear float ``texels``
    (H, W, 3) instead, written beside its image.

    Mitsuba's textures take no factor or scale, so what glTF applies to a texel goes into a copy
    of the image; that is exact wherever the operation is affine in the texel, since it then
    commutes with the bilinear filter.
    """
    from exr_io import write_rgb

    baked = Path(bitmap["filename"]).with_suffix(suffix)
    write_rgb(baked, texels.astype(np.float32))
    return {**bitmap, "filename": str(baked), "raw": True}


def _emission_texture(gltf: Gltf, info: dict, element: str, image_dir: Path, radiance: np.ndarray) -> dict:
    """emissiveTexture x emissiveFactor x strength as a linear Mitsuba ``bitmap`` (Mitsuba's
    ``area`` emitter takes a texture but no factor): the factor times the sRGB-decoded texels."""
    bitmap = _texture(gltf, info, element, image_dir, srgb=True)
    srgb = _texels(bitmap)
    linear = np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)
    return _baked(bitmap, ".emission.exr", linear * radiance)


def _normal_texture(gltf: Gltf, info: dict, element: str, image_dir: Path) -> dict:
    """normalTexture as the linear ``bitmap`` of Mitsuba's ``normalmap`` BSDF, which has no scale:
    glTF's multiplies the decoded X and Y, (2 t - 1) s, which is the texel t' = (2 t - 1) s / 2 + 1/2."""
    bitmap = _texture(gltf, info, element, image_dir, srgb=False)
    scale = float(info.get("scale", 1.0))
    if scale == 1.0:
        return bitmap
    texels = _texels(bitmap)
    texels[..., :2] = (2.0 * texels[..., :2] - 1.0) * scale / 2.0 + 0.5
    return _baked(bitmap, f".normal{scale:g}.exr", texels)


def _alpha_texture(gltf: Gltf, info: dict, element: str, image_dir: Path) -> dict:
    """A texture's alpha channel (linear, as KHR_materials_specular's specularTexture is read) as
    a float ``bitmap`` with the alpha in every channel."""
    bitmap = _texture(gltf, info, element, image_dir, srgb=False)
    alpha = _texels(bitmap, "RGBA")[..., 3:]
    return _baked(bitmap, ".alpha.exr", np.repeat(alpha, 3, axis=-1))


def _check_tangent_frame(gltf: Gltf, element: str, attrs: dict, positions, normals, uvs, indices) -> None:
    """Refuses a normal-mapped primitive whose tangent frame Mitsuba would build otherwise.

    Mitsuba bends the shading frame (s = dp/du made orthogonal to the shading normal, t = n x s),
    pathsweep the glTF one (MikkTSpace, the bitangent up the image, or the file's TANGENT). They
    agree where the layout is not mirrored (n x dp/du points up the image) and the tangent does
    not vary across the primitive (flat shading normals, as on the feature scene's quads).
    """
    if "TANGENT" in attrs:
        raise gltf.fail(element, "TANGENT attributes are not mapped (Mitsuba builds its frame from the uvs)")
    if normals is None or np.ptp(normals, axis=0).max() > 1e-6:
        raise gltf.fail(element, "a normal map on a curved primitive is not mapped (the tangent frames differ)")
    p0, p1, p2 = (positions[indices[:, k]] for k in range(3))
    t0, t1, t2 = (uvs[indices[:, k]] for k in range(3))
    # Up the image is -v in glTF: the layout is mirrored where the uv winding seen with v turned up
    # disagrees with the face's winding about its normal.
    uv_winding = (t1[:, 0] - t0[:, 0]) * (t0[:, 1] - t2[:, 1]) - (t0[:, 1] - t1[:, 1]) * (t2[:, 0] - t0[:, 0])
    face_winding = np.einsum("ij,ij->i", np.cross(p1 - p0, p2 - p0), normals[indices[:, 0]])
    if np.any(uv_winding * face_winding <= 0.0):
        raise gltf.fail(element, "a normal map on mirrored (or degenerate) uvs is not mapped")


def _ggx_alpha(gltf: Gltf, element: str, roughness: float) -> float:
    """Mitsuba's own rough dielectric's alpha, where its Smith term agrees with glTF's."""
    if roughness > MAX_GGX_ROUGHNESS:
        raise gltf.fail(
            element,
            f"roughness {roughness:g}: above {MAX_GGX_ROUGHNESS} Mitsuba's separable Smith masking differs "
            "from glTF's height-correlated one",
        )
    return roughness * roughness


@dataclass
class MappedMaterial:
    bsdf: dict
    radiance: dict | None  # area emitter radiance (RGB or a bitmap), front face only
    interior: dict | None  # interior medium of a closed dielectric
    textured: bool  # needs TEXCOORD_0
    normal_mapped: bool  # needs a tangent frame that Mitsuba's dp/du gives too


def map_material(gltf: Gltf, index: int | None, image_dir: Path) -> MappedMaterial:
    element = "the default material" if index is None else f"materials[{index}]"
    mat = {} if index is None else gltf.list("materials")[index]
    pbr = mat.get("pbrMetallicRoughness", {})
    ext = mat.get("extensions", {})
    known = {
        "KHR_materials_specular", "KHR_materials_emissive_strength", "KHR_materials_transmission",
        "KHR_materials_ior", "KHR_materials_volume",
    }  # fmt: skip
    for name in ext:
        if name not in known:
            raise gltf.fail(element, f"{name} is not mapped")
    if mat.get("alphaMode", "OPAQUE") != "OPAQUE":
        raise gltf.fail(element, f"alphaMode {mat['alphaMode']} is not mapped")
    normal_map = mat.get("normalTexture")  # (occlusionTexture: a path tracer ignores it)
    base = np.asarray(pbr.get("baseColorFactor", [1, 1, 1, 1]), np.float64)[:3]
    metallic = float(pbr.get("metallicFactor", 1.0))
    roughness = float(pbr.get("roughnessFactor", 1.0))
    specular_ext = ext.get("KHR_materials_specular", {})
    specular = float(specular_ext.get("specularFactor", 1.0))
    specular_color = np.asarray(specular_ext.get("specularColorFactor", [1, 1, 1]), np.float64)
    specular_textured = "specularTexture" in specular_ext or "specularColorTexture" in specular_ext
    transmission = float(ext.get("KHR_materials_transmission", {}).get("transmissionFactor", 0.0))
    ior = float(ext.get("KHR_materials_ior", {}).get("ior", 1.5))
    volume = ext.get("KHR_materials_volume")
    strength = float(ext.get("KHR_materials_emissive_strength", {}).get("emissiveStrength", 1.0))
    radiance = np.asarray(mat.get("emissiveFactor", [0, 0, 0]), np.float64) * strength
    textured = "baseColorTexture" in pbr
    mr_textured = "metallicRoughnessTexture" in pbr
    interior = None

    if transmission > 0.0:
        if transmission != 1.0 or metallic != 0.0 or textured or mr_textured:
            raise gltf.fail(element, "only full, untextured transmission with metallic 0 is mapped")
        if specular != 1.0 or np.any(specular_color != 1.0) or specular_textured:
            raise gltf.fail(element, "KHR_materials_specular on transmission is not mapped")
        if not volume or float(volume.get("thicknessFactor", 0.0)) <= 0.0:
            # A thin wall: pathsweep's smooth one is pbrt-v4's thin dielectric (internal
            # reflections summed, straight-through transmission tinted once), as Mitsuba's is.
            if roughness > 0.0:
                raise gltf.fail(element, "rough thin-walled transmission is not mapped (Mitsuba has none)")
            bsdf = {"type": "thindielectric", "int_ior": ior, "ext_ior": 1.0, "specular_transmittance": _rgb(base)}
        else:
            if np.any(base != 1.0):
                raise gltf.fail(element, "tinted transmission (baseColorFactor) is not mapped")
            alpha = _ggx_alpha(gltf, element, roughness)
            bsdf = {"type": "dielectric", "int_ior": ior, "ext_ior": 1.0}
            if alpha > 0.0:
                bsdf.update(type="roughdielectric", distribution="ggx", alpha=alpha)
            colour = np.asarray(volume.get("attenuationColor", [1, 1, 1]), np.float64)
            distance = float(volume.get("attenuationDistance", math.inf))
            if math.isfinite(distance) and np.any(colour < 1.0):
                sigma_t = -np.log(np.maximum(colour, 1e-30)) / distance
                # Mitsuba reads an RGB sigma_t as a reflectance (at most 1): give it in units of its largest.
                scale = float(sigma_t.max())
                interior = {"type": "homogeneous", "albedo": 0.0, "sigma_t": _rgb(sigma_t / scale), "scale": scale}
    elif metallic == 1.0 and not (textured or mr_textured) and np.all(base == 1.0) and roughness <= MAX_GGX_ROUGHNESS:
        bsdf = {"type": "conductor", "material": "none"}
        if roughness > 0.0:
            bsdf = {"type": "roughconductor", "distribution": "ggx", "alpha": roughness**2, "material": "none"}
    elif metallic == 0.0 and specular == 0.0:  # Lambert, whatever the roughness texture says
        if textured and np.any(base != 1.0):
            raise gltf.fail(element, "a baseColorTexture scaled by baseColorFactor is not mapped")
        reflectance = _texture(gltf, pbr["baseColorTexture"], element, image_dir, srgb=True) if textured else _rgb(base)
        bsdf = {"type": "diffuse", "reflectance": reflectance}
    else:
        # The glTF model itself, as a Python plugin written from the specification.
        if roughness <= 0.0:
            raise gltf.fail(element, "the glTF model (a dielectric layer or tinted metal) needs roughness > 0")
        base_texture = _texture(gltf, pbr["baseColorTexture"], element, image_dir, srgb=True) if textured else None
        mr = pbr.get("metallicRoughnessTexture")
        mr_texture = _texture(gltf, mr, element, image_dir, srgb=False) if mr_textured else None
        weight, tint = specular_ext.get("specularTexture"), specular_ext.get("specularColorTexture")
        specular_textures = {
            "specular_texture": _alpha_texture(gltf, weight, element, image_dir) if weight else None,
            "specular_color_texture": _texture(gltf, tint, element, image_dir, srgb=True) if tint else None,
        }
        bsdf = mitsuba_gltf_bsdf.bsdf_dict(
            base, metallic, roughness, ior, base_texture, mr_texture, specular=specular, specular_color=specular_color,
            **specular_textures,
        )  # fmt: skip
    if normal_map is not None:
        if transmission > 0.0:
            raise gltf.fail(element, "a normalTexture on transmission is not mapped")
        # Mitsuba's two defaults that are not the glTF normal map (and not reciprocal) are off:
        # flipping a bent normal that faces away from the viewer, and Estevez et al.'s shadow
        # terminator term.
        texture = _normal_texture(gltf, normal_map, element, image_dir)
        bsdf = {
            "type": "normalmap", "normalmap": texture, "bsdf": bsdf,
            "flip_invalid_normals": False, "use_shadowing_function": False,
        }  # fmt: skip
    if mat.get("doubleSided", False):
        if np.any(radiance > 0.0):
            raise gltf.fail(element, "doubleSided emitters are not mapped (Mitsuba's area emitters are one-sided)")
        if transmission == 0.0:
            bsdf = {"type": "twosided", "bsdf": bsdf}
    emits = None
    if np.any(radiance > 0.0):
        emits = _rgb(radiance)
        if "emissiveTexture" in mat:
            emits = _emission_texture(gltf, mat["emissiveTexture"], element, image_dir, radiance)
    uses_uvs = textured or mr_textured or specular_textured or "emissiveTexture" in mat or normal_map is not None
    return MappedMaterial(bsdf, emits, interior, uses_uvs, normal_map is not None)


# ---------------------------------------------------------------------------------------------
# The scene
# ---------------------------------------------------------------------------------------------


def _look(world: np.ndarray):
    """Mitsuba look_at arguments of a glTF camera or light node (it looks down its local -Z)."""
    origin = world[:3, 3]
    forward = world[:3, :3] @ np.array([0.0, 0.0, -1.0])
    up = world[:3, :3] @ np.array([0.0, 1.0, 0.0])
    return origin, forward / np.linalg.norm(forward), up / np.linalg.norm(up)


def scene_dict(
    path: str | Path,
    work_dir: str | Path,
    resolution: tuple[int, int] = (64, 64),
    spp: int = 64,
    max_depth: int = 8,
    rr_depth: int = 5,
    time_s: float = 0.0,
    environment: tuple[float, float, float] | str | Path | None = None,
    environment_rotation_deg: float = 0.0,
    camera: str | None = None,
) -> dict:
    """Mitsuba scene dictionary of the glTF file at ``time_s``; meshes and images go to ``work_dir``.

    ``environment``: None (none, or radiance 1 when the file has no light), an RGB radiance, or an
    equirectangular image file, turned by ``environment_rotation_deg`` about +Y as pathsweep's
    ``--environment-rotation``. The files must exist until ``mi.load_dict`` has returned.
    """
    import mitsuba as mi

    gltf = read_gltf(path)
    work_dir = Path(work_dir)
    mitsuba_gltf_bsdf.register()
    mitsuba_gltf_spot.register()
    for key in ("skins",):
        if gltf.list(key):
            raise gltf.fail(f"{key}[0]", "skins are not mapped")
    width, height = resolution
    shapes: dict = {}
    materials: dict[int | None, MappedMaterial] = {}
    sensor = None
    has_light = False
    lights = gltf.doc.get("extensions", {}).get("KHR_lights_punctual", {}).get("lights", [])
    for node_index, world in world_matrices(gltf, time_s):
        node = gltf.list("nodes")[node_index]
        if "camera" in node and sensor is None:
            cam = gltf.list("cameras")[node["camera"]]
            if cam.get("type") == "perspective" and (camera is None or cam.get("name", node.get("name")) == camera):
                origin, forward, up = _look(world)
                sensor = {
                    "type": "perspective",
                    "fov_axis": "y",
                    "fov": math.degrees(cam["perspective"]["yfov"]),
                    "near_clip": 1e-4,
                    "far_clip": 1e7,
                    "to_world": mi.ScalarTransform4f().look_at(
                        origin=origin.tolist(), target=(origin + forward).tolist(), up=up.tolist()
                    ),
                }
        light_ref = node.get("extensions", {}).get("KHR_lights_punctual")
        if light_ref is not None:
            light = lights[light_ref["light"]]
            element = f"KHR_lights_punctual.lights[{light_ref['light']}]"
            power = np.asarray(light.get("color", [1, 1, 1]), np.float64) * float(light.get("intensity", 1.0))
            origin, forward, _ = _look(world)
            kind = light["type"]
            if kind == "point":
                shapes[f"light{node_index}"] = {"type": "point", "position": origin.tolist(), "intensity": _rgb(power)}
            elif kind == "directional":
                shapes[f"light{node_index}"] = {
                    "type": "directional",
                    "direction": forward.tolist(),
                    "irradiance": _rgb(power),
                }
            elif kind == "spot":
                cone = light.get("spot", {})
                inner, outer = float(cone.get("innerConeAngle", 0.0)), float(cone.get("outerConeAngle", math.pi / 4))
                shapes[f"light{node_index}"] = mitsuba_gltf_spot.emitter_dict(origin, forward, power, inner, outer)
            else:
                raise gltf.fail(element, f"{kind} lights are not mapped")
            has_light = True
        if "mesh" not in node:
            continue
        mesh = gltf.list("meshes")[node["mesh"]]
        for p, prim in enumerate(mesh["primitives"]):
            element = f"meshes[{node['mesh']}].primitives[{p}]"
            if prim.get("mode", 4) != 4:
                raise gltf.fail(element, f"mode {prim['mode']} is not triangles")
            if prim.get("targets"):
                raise gltf.fail(element, "morph targets are not mapped")
            mat_index = prim.get("material")
            if mat_index not in materials:
                materials[mat_index] = map_material(gltf, mat_index, work_dir)
            mapped = materials[mat_index]
            attrs = prim["attributes"]
            positions = gltf.accessor(attrs["POSITION"])
            indices = (
                gltf.accessor(prim["indices"])[:, 0].astype(np.int64)
                if "indices" in prim
                else np.arange(len(positions))
            )
            indices = indices.reshape(-1, 3)
            m3 = world[:3, :3]
            world_positions = positions @ m3.T + world[:3, 3]
            normals = None
            if "NORMAL" in attrs:
                normals = gltf.accessor(attrs["NORMAL"]) @ np.linalg.inv(m3)
                normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-30)
            if np.linalg.det(m3) < 0.0:
                indices = indices[:, [0, 2, 1]]  # the front face stays where the normals point
            uvs = None
            if mapped.textured:
                if "TEXCOORD_0" not in attrs:
                    raise gltf.fail(element, "a textured material on a primitive without TEXCOORD_0")
                uvs = gltf.accessor(attrs["TEXCOORD_0"])
            if mapped.normal_mapped:
                _check_tangent_frame(gltf, element, attrs, world_positions, normals, uvs, indices)
            ply = work_dir / f"node{node_index}_{p}.ply"
            write_ply(ply, world_positions, indices, normals, uvs)
            shape: dict = {"type": "ply", "filename": str(ply), "bsdf": mapped.bsdf}
            if normals is None:
                shape["face_normals"] = True
            if mapped.radiance is not None:
                shape["emitter"] = {"type": "area", "radiance": mapped.radiance}
                has_light = True
            if mapped.interior is not None:
                shape["interior"] = mapped.interior
            shapes[f"node{node_index}_{p}"] = shape
    if sensor is None:
        raise Unsupported(f"{gltf.path}: no perspective camera" + (f" named {camera!r}" if camera else ""))
    sensor["film"] = {
        "type": "hdrfilm", "width": int(width), "height": int(height), "pixel_format": "rgb",
        "component_format": "float32", "rfilter": {"type": "box"},
    }  # fmt: skip
    sensor["sampler"] = {"type": "independent", "sample_count": int(spp)}
    if environment is None and not has_light:
        environment = (1.0, 1.0, 1.0)
    if isinstance(environment, (str, Path)):
        # pathsweep's map: u = 0.5 looks down -Z, u grows towards +X; Mitsuba's u = 0 looks down
        # -Z, u = 0.25 down +X. Half a turn about +Y takes one to the other.
        turn = mi.ScalarTransform4f().rotate(axis=[0, 1, 0], angle=180.0 + float(environment_rotation_deg))
        shapes["environment"] = {"type": "envmap", "filename": str(environment), "to_world": turn}
    elif environment is not None:
        shapes["environment"] = {"type": "constant", "radiance": _rgb(environment)}
    media = any(m.interior is not None for m in materials.values())
    integrator = {"type": "volpath" if media else "path", "max_depth": int(max_depth), "rr_depth": int(rr_depth)}
    return {"type": "scene", "integrator": integrator, "sensor": sensor, **shapes}


def load(path: str | Path, **kwargs):
    """The glTF file as a ``mi.Scene`` (call :func:`set_variant` first); see :func:`scene_dict`."""
    import mitsuba as mi

    with tempfile.TemporaryDirectory(prefix="pathsweep-mitsuba-") as tmp:
        return mi.load_dict(scene_dict(path, tmp, **kwargs))


def parse_environment(text: str | None):
    """pathsweep's ``--environment`` value, read as its command line reads it: None, an RGB
    tuple or a file's path."""
    if text is None:
        return None
    from pathsweep.framespec import ConstantEnvironment
    from pathsweep.framespec import parse_environment as parse

    parsed = parse(text)
    return parsed.rgb if isinstance(parsed, ConstantEnvironment) else parsed.path


def write_run_folder(args, width: int, height: int, mi) -> None:
    """Frames ``--frames`` as a ``pathsweep reference`` run folder: frames/, variance/, render.json."""
    from pathsweep import output
    from pathsweep.framespec import parse_frames

    frames = parse_frames(args.frames).frames()
    with output.StagedDirectory(args.out) as stage:  # nothing half-written if a frame fails
        _write_frames(args, width, height, mi, frames, stage.path)
        stage.commit()
    print(f"wrote {args.out}")


def _write_frames(args, width: int, height: int, mi, frames: list[int], out: Path) -> None:
    from pathsweep import output

    written = []
    for folder in ("frames", "variance"):
        (out / folder).mkdir()
    environment = parse_environment(args.environment)
    per = args.spp // args.passes
    for frame in frames:
        scene = load(
            args.scene, resolution=(width, height), spp=per, max_depth=args.max_depth,
            time_s=frame / args.fps, environment=environment,
            environment_rotation_deg=args.environment_rotation, camera=args.camera,
        )  # fmt: skip
        mean, m2, _ = render_batches(mi, scene, args.passes, per, args.seed + 1000 * frame, f"frame {frame}")
        variance = m2 / ((args.passes - 1) * args.passes)  # of the mean
        output.write_exr(out / "frames" / output.frame_name(frame, "exr"), mean.astype(np.float32))
        output.write_png(out / "frames" / output.frame_name(frame, "png"), mean.astype(np.float32))
        output.write_exr(out / "variance" / output.frame_name(frame, "exr"), variance.astype(np.float32))
        written.append({"frame": frame, "time_s": frame / args.fps, "spp": args.spp})
        print(f"frame {frame}: mean RGB {mean.reshape(-1, 3).mean(axis=0)}", flush=True)
    settings = {
        "scene": str(args.scene), "frames": args.frames, "fps": args.fps, "resolution": [width, height],
        "spp": args.spp, "passes": args.passes, "max_depth": args.max_depth, "shutter": 0.0, "seed": args.seed,
        "environment": args.environment, "environment_rotation_deg": args.environment_rotation,
        "camera": args.camera,
    }  # fmt: skip
    report = {"renderer": "mitsuba", "variant": mi.variant(), "mitsuba_version": mi.__version__,
              "reference": True, "settings": settings, "frames": written}  # fmt: skip
    output.write_json(out / "render.json", report)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scene")
    parser.add_argument("--resolution", default="64x64", help="WxH")
    parser.add_argument("--spp", type=int, default=64)
    parser.add_argument("--max-depth", type=int, default=8)
    parser.add_argument("--frame", type=int, default=0, help="with --exr: the frame (t = frame / fps)")
    parser.add_argument("--fps", type=float, default=30.0)
    parser.add_argument("--environment", default=None, help="R,G,B or an equirectangular image, as pathsweep's")
    parser.add_argument("--environment-rotation", type=float, default=0.0)
    parser.add_argument("--camera", default=None)
    parser.add_argument("--variant", default=None, help="Mitsuba variant (default: llvm_ad_rgb, else scalar_rgb)")
    parser.add_argument("--seed", type=int, default=0)
    what = parser.add_mutually_exclusive_group(required=True)
    what.add_argument("--exr", help="write the linear RGB image of --frame here")
    what.add_argument(
        "--out",
        help="write --frames as a run folder (frames/NNNN.exr, variance/NNNN.exr, render.json) that "
        "`pathsweep compare CANDIDATE_DIR OUT` takes as its reference",
    )
    parser.add_argument("--frames", default="0:1", help="with --out: A:B[:STEP], half-open, as pathsweep's")
    parser.add_argument("--passes", type=int, default=16, help="with --out: independent passes per frame (>= 2)")
    args = parser.parse_args(argv)
    width, height = (int(v) for v in args.resolution.lower().split("x"))
    if args.out and (args.passes < 2 or args.spp % args.passes):
        parser.error("--passes must be >= 2 and divide --spp")
    mi = set_variant((args.variant,) if args.variant else ("llvm_ad_rgb", "scalar_rgb"))
    try:
        if args.out:
            write_run_folder(args, width, height, mi)
            return
        scene = load(
            args.scene, resolution=(width, height), spp=args.spp, max_depth=args.max_depth,
            time_s=args.frame / args.fps, environment=parse_environment(args.environment),
            environment_rotation_deg=args.environment_rotation, camera=args.camera,
        )  # fmt: skip
    except ValueError as exc:  # Unsupported, a bad --frames, an output folder that is not a run folder
        sys.exit(f"error: {exc}")
    image = np.array(mi.render(scene, seed=args.seed), dtype=np.float32)
    from exr_io import write_rgb

    write_rgb(args.exr, image)
    print(f"{mi.variant()}: mean RGB {image.reshape(-1, 3).mean(axis=0)}; wrote {args.exr}")


if __name__ == "__main__":
    main()
