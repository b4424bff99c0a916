#!/usr/bin/env python3
"""Writes the small hand-made glTF files used by crates/core/tests/gltf_*.rs.

Run from anywhere: `python3 tests/data/gltf/make_files.py`. The output is committed; this
script only documents how each file was made. Key values and the expected results the tests
check are chosen so they can be worked out by hand (see the comments in the tests).
"""

import base64
import json
import math
import os
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))


class Buf:
    """One binary buffer with 4-byte aligned views and accessors."""

    def __init__(self):
        self.data = bytearray()
        self.views = []
        self.accessors = []

    def view(self, raw, stride=None):
        while len(self.data) % 4:
            self.data += b"\0"
        v = {"buffer": 0, "byteOffset": len(self.data), "byteLength": len(raw)}
        if stride:
            v["byteStride"] = stride
        self.data += raw
        self.views.append(v)
        return len(self.views) - 1

    def acc(self, values, fmt, ctype, atype, ncomp, minmax=False, normalized=False):
        flat = [x for v in values for x in (v if isinstance(v, (list, tuple)) else [v])]
        raw = struct.pack("<" + fmt * len(flat), *flat)
        a = {"bufferView": self.view(raw), "componentType": ctype, "count": len(values), "type": atype}
        if normalized:
            a["normalized"] = True
        if minmax:
            cols = [[v[i] for v in values] for i in range(ncomp)]
            a["min"] = [min(c) for c in cols]
            a["max"] = [max(c) for c in cols]
        self.accessors.append(a)
        return len(self.accessors) - 1

    def vec3(self, values):
        return self.acc(values, "f", 5126, "VEC3", 3, minmax=True)

    def vec4(self, values):
        return self.acc(values, "f", 5126, "VEC4", 4)

    def scalars(self, values):
        return self.acc(values, "f", 5126, "SCALAR", 1)

    def indices(self, values):
        return self.acc(values, "H", 5123, "SCALAR", 1)

    def ubytes(self, values):
        return self.acc(values, "B", 5121, "SCALAR", 1)

    def uri(self):
        return "data:application/octet-stream;base64," + base64.b64encode(bytes(self.data)).decode()


def doc(buf, **parts):
    d = {"asset": {"version": "2.0", "generator": "pathsweep tests/data/gltf/make_files.py"}}
    d.update(parts)
    if buf is not None:
        d["buffers"] = [{"byteLength": len(buf.data), "uri": buf.uri()}]
        d["bufferViews"] = buf.views
        d["accessors"] = buf.accessors
    return d


def write(name, d):
    with open(os.path.join(HERE, name), "w") as f:
        json.dump(d, f, indent=1)
        f.write("\n")


TRI = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)]


def triangle_mesh(buf, name="triangle", normals=True):
    pos = buf.vec3(TRI)
    attrs = {"POSITION": pos}
    if normals:
        attrs["NORMAL"] = buf.vec3([(0.0, 0.0, 1.0)] * 3)
    return {"name": name, "primitives": [{"attributes": attrs, "indices": buf.indices([0, 1, 2])}]}


def translated_triangle(times, values, interpolation=None):
    """A triangle whose node's translation has keys ``values`` at ``times`` (the sampler states
    ``interpolation`` only when one is given)."""
    b = Buf()
    mesh = triangle_mesh(b, normals=False)
    sampler = {"input": b.scalars(times), "output": b.vec3(values)}
    if interpolation:
        sampler["interpolation"] = interpolation
    channel = {"sampler": 0, "target": {"node": 0, "path": "translation"}}
    return doc(b, nodes=[{"mesh": 0}], meshes=[mesh], animations=[{"samplers": [sampler], "channels": [channel]}])


def q_axis(axis, deg):
    s = math.sin(math.radians(deg) / 2)
    c = math.cos(math.radians(deg) / 2)
    return [axis[0] * s, axis[1] * s, axis[2] * s, c]


# --- interpolation.gltf: STEP, CUBICSPLINE (translation and rotation), normalized-short rotation.
def interpolation():
    b = Buf()
    mesh = triangle_mesh(b)
    t3 = b.scalars([0.0, 1.0, 2.0])
    step_vals = b.vec3([(0, 0, 0), (1, 0, 0), (2, 5, 0)])
    t2 = b.scalars([0.0, 2.0])
    # CUBICSPLINE: (in-tangent, value, out-tangent) per key.
    # key 0: p0 = (0,0,0), out m0 = (1,0,1); key 1: in m1 = (3,0,-1), p1 = (4,2,0).
    cubic_vals = b.vec3([(9, 9, 9), (0, 0, 0), (1, 0, 1), (3, 0, -1), (4, 2, 0), (9, 9, 9)])
    t01 = b.scalars([0.0, 1.0])
    # Zero tangents, identity -> 90 degrees about Z.
    cubic_rot = b.vec4(
        [(0, 0, 0, 0), (0, 0, 0, 1), (0, 0, 0, 0), (0, 0, 0, 0), tuple(q_axis((0, 0, 1), 90)), (0, 0, 0, 0)]
    )
    # Normalized SHORT rotation keys: identity and 90 degrees about Z (23170/32767 = 0.7071).
    short_rot = b.acc([(0, 0, 0, 32767), (0, 0, 23170, 23170)], "h", 5122, "VEC4", 4, normalized=True)
    d = doc(
        b,
        scene=0,
        scenes=[{"nodes": [0, 1, 2, 3]}],
        nodes=[
            {"name": "step", "mesh": 0},
            {"name": "cubic", "mesh": 0},
            {"name": "cubic_rot", "mesh": 0},
            {"name": "short_rot", "mesh": 0},
        ],
        meshes=[mesh],
        animations=[
            {
                "name": "steps",
                "samplers": [{"input": t3, "output": step_vals, "interpolation": "STEP"}],
                "channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}}],
            },
            {
                "name": "cubics",
                "samplers": [
                    {"input": t2, "output": cubic_vals, "interpolation": "CUBICSPLINE"},
                    {"input": t01, "output": cubic_rot, "interpolation": "CUBICSPLINE"},
                    {"input": t01, "output": short_rot, "interpolation": "LINEAR"},
                ],
                "channels": [
                    {"sampler": 0, "target": {"node": 1, "path": "translation"}},
                    {"sampler": 1, "target": {"node": 2, "path": "rotation"}},
                    {"sampler": 2, "target": {"node": 3, "path": "rotation"}},
                ],
            },
        ],
    )
    write("interpolation.gltf", d)


# --- hierarchy.gltf: parent with a static translation and an animated rotation, child with an
# animated translation; plus mirrored instances of one triangle.
def hierarchy():
    b = Buf()
    mesh = triangle_mesh(b)
    t01 = b.scalars([0.0, 1.0])
    rot = b.vec4([(0, 0, 0, 1), tuple(q_axis((0, 0, 1), 90))])
    tr = b.vec3([(1, 0, 0), (2, 0, 0)])
    d = doc(
        b,
        scenes=[{"nodes": [0, 2, 3, 4]}],
        nodes=[
            {"name": "parent", "translation": [0, 0, -2], "children": [1]},
            {"name": "child", "mesh": 0},
            {"name": "plain", "mesh": 0},
            {"name": "mirrored", "mesh": 0, "scale": [-1, 1, 1]},
            {"name": "mirrored_matrix", "mesh": 0, "matrix": [1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]},
        ],
        meshes=[mesh],
        animations=[
            {
                "samplers": [
                    {"input": t01, "output": rot},
                    {"input": t01, "output": tr},
                ],
                "channels": [
                    {"sampler": 0, "target": {"node": 0, "path": "rotation"}},
                    {"sampler": 1, "target": {"node": 1, "path": "translation"}},
                    # No node and no extension that names a target: ignored with a warning.
                    {"sampler": 0, "target": {"path": "translation"}},
                ],
            }
        ],
    )
    write("hierarchy.gltf", d)


# --- modes.gltf: a strip, a fan, a non-indexed list, a line primitive; a material-less mesh.
def modes():
    b = Buf()
    quad = b.vec3([(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0)])
    strip_idx = b.indices([0, 1, 2, 3])
    fan_pos = b.vec3([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)])
    fan_idx = b.indices([0, 1, 2, 3])
    soup = b.vec3([(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (0, 1, 1)])
    d = doc(
        b,
        scenes=[{"nodes": [0, 1]}],
        nodes=[{"name": "shapes", "mesh": 0}, {"name": "shapes again", "mesh": 0, "translation": [5, 0, 0]}],
        meshes=[
            {
                "name": "shapes",
                "primitives": [
                    {"attributes": {"POSITION": quad}, "indices": strip_idx, "mode": 5, "material": 0},
                    {"attributes": {"POSITION": fan_pos}, "indices": fan_idx, "mode": 6},
                    {"attributes": {"POSITION": soup}, "mode": 4},
                    {"attributes": {"POSITION": quad}, "indices": strip_idx, "mode": 1},
                ],
            }
        ],
        materials=[
            {
                "name": "glass",
                "alphaMode": "BLEND",
                "doubleSided": True,
                "pbrMetallicRoughness": {
                    "baseColorFactor": [0.5, 0.25, 1.0, 0.5],
                    "metallicFactor": 0.0,
                    "roughnessFactor": 0.0,
                },
                "emissiveFactor": [1.0, 0.5, 0.25],
                "extensions": {
                    "KHR_materials_emissive_strength": {"emissiveStrength": 4.0},
                    "KHR_materials_transmission": {"transmissionFactor": 1.0},
                    "KHR_materials_volume": {
                        "thicknessFactor": 0.5,
                        "attenuationColor": [0.5, 0.8, 1.0],
                        "attenuationDistance": 2.0,
                    },
                    "KHR_materials_specular": {"specularFactor": 0.5, "specularColorFactor": [1.0, 0.9, 0.8]},
                    "KHR_materials_ior": {"ior": 1.33},
                    "KHR_materials_clearcoat": {"clearcoatFactor": 1.0},
                },
            }
        ],
        extensionsUsed=[
            "KHR_materials_emissive_strength",
            "KHR_materials_transmission",
            "KHR_materials_volume",
            "KHR_materials_specular",
            "KHR_materials_ior",
            "KHR_materials_clearcoat",
        ],
        extensionsRequired=["KHR_draco_mesh_compression"],
    )
    write("modes.gltf", d)


# --- lights.gltf: a spot light (range 10) on a rotated, translated node, a point light, a
# directional light turned to shine straight down.
def lights():
    d = doc(
        None,
        scenes=[{"nodes": [0, 1, 2]}],
        nodes=[
            {"name": "spot node", "translation": [1, 2, 3], "extensions": {"KHR_lights_punctual": {"light": 0}}},
            {"name": "bulb node", "translation": [0, 4, 0], "extensions": {"KHR_lights_punctual": {"light": 1}}},
            {"name": "sun node", "rotation": q_axis((1, 0, 0), -90), "extensions": {"KHR_lights_punctual": {"light": 2}}},
        ],
        extensionsUsed=["KHR_lights_punctual"],
        extensions={
            "KHR_lights_punctual": {
                "lights": [
                    {
                        "name": "spot",
                        "type": "spot",
                        "color": [1.0, 0.5, 0.25],
                        "intensity": 8.0,
                        "range": 10.0,
                        "spot": {"innerConeAngle": 0.25, "outerConeAngle": 0.5},
                    },
                    {"type": "point", "intensity": 3.0},
                    {"name": "sun", "type": "directional", "intensity": 2.0},
                ]
            }
        },
    )
    write("lights.gltf", d)


def png_bytes(width, height, rows):
    """A minimal 8-bit PNG; rows is a list of lists of (r, g, b), or of (r, g, b, a) for RGBA."""
    raw = b"".join(b"\0" + bytes(c for px in row for c in px) for row in rows)

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    colour_type = 6 if len(rows[0][0]) == 4 else 2
    ihdr = struct.pack(">IIBBBBB", width, height, 8, colour_type, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")


# --- external.gltf + external.bin + checker.png: external buffer and image files, sampler wraps.
def external():
    b = Buf()
    pos = b.vec3(TRI)
    uv = b.acc([(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)], "f", 5126, "VEC2", 2)
    idx = b.indices([0, 1, 2])
    with open(os.path.join(HERE, "external.bin"), "wb") as f:
        f.write(bytes(b.data))
    # Top row: red, grey 128; bottom row: black, white.
    with open(os.path.join(HERE, "checker.png"), "wb") as f:
        f.write(png_bytes(2, 2, [[(255, 0, 0), (128, 128, 128)], [(0, 0, 0), (255, 255, 255)]]))
    d = {
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": len(b.data), "uri": "external.bin"}],
        "bufferViews": b.views,
        "accessors": b.accessors,
        "images": [{"uri": "checker.png"}],
        "samplers": [{"wrapS": 33071, "wrapT": 33648}],
        # textures[1] has no image (valid glTF; ignored with a warning).
        "textures": [{"source": 0, "sampler": 0}, {}],
        "materials": [
            {
                "name": "textured",
                "pbrMetallicRoughness": {
                    "baseColorTexture": {"index": 0, "extensions": {"KHR_texture_transform": {"scale": [2, 2]}}},
                    "metallicRoughnessTexture": {"index": 0},
                },
            },
            {"name": "no image", "pbrMetallicRoughness": {"baseColorTexture": {"index": 1}}},
        ],
        "meshes": [
            {"primitives": [{"attributes": {"POSITION": pos, "TEXCOORD_0": uv}, "indices": idx, "material": 0}]}
        ],
        "nodes": [{"mesh": 0}],
        "extensionsUsed": ["KHR_texture_transform"],
    }
    write("external.gltf", d)


# --- triangle.glb: a binary container with a BIN chunk.
def glb():
    b = Buf()
    mesh = triangle_mesh(b)
    d = {
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": len(b.data)}],
        "bufferViews": b.views,
        "accessors": b.accessors,
        "meshes": [mesh],
        "nodes": [{"mesh": 0, "translation": [0, 0, 1]}],
        "scenes": [{"nodes": [0]}],
    }
    js = json.dumps(d).encode()
    while len(js) % 4:
        js += b" "
    binary = bytes(b.data)
    while len(binary) % 4:
        binary += b"\0"
    body = struct.pack("<II", len(js), 0x4E4F534A) + js + struct.pack("<II", len(binary), 0x004E4942) + binary
    out = struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body
    with open(os.path.join(HERE, "triangle.glb"), "wb") as f:
        f.write(out)
    with open(os.path.join(HERE, "bad_truncated.glb"), "wb") as f:
        f.write(out[: len(out) - 20])


# --- sparse_quantized.gltf: a sparse POSITION accessor and KHR_mesh_quantization attributes.
def sparse_quantized():
    b = Buf()
    base = b.vec3(TRI)
    # Sparse: vertex 1 becomes (2, 0, 0), on top of the base triangle.
    sp_idx = b.view(struct.pack("<B", 1))
    sp_val = b.view(struct.pack("<3f", 2.0, 0.0, 0.0))
    sparse = dict(b.accessors[base])
    sparse.update(
        {
            "min": [0, 0, 0],
            "max": [2, 1, 0],
            "sparse": {
                "count": 1,
                "indices": {"bufferView": sp_idx, "componentType": 5121},
                "values": {"bufferView": sp_val},
            },
        }
    )
    b.accessors.append(sparse)
    sparse_acc = len(b.accessors) - 1
    # Zeros with a sparse override and no bufferView at all: vertex 2 becomes (0, 3, 0).
    sp_val2 = b.view(struct.pack("<3f", 0.0, 3.0, 0.0))
    sp_idx2 = b.view(struct.pack("<B", 2))
    b.accessors.append(
        {
            "componentType": 5126,
            "count": 3,
            "type": "VEC3",
            "min": [0, 0, 0],
            "max": [0, 3, 0],
            "sparse": {
                "count": 1,
                "indices": {"bufferView": sp_idx2, "componentType": 5121},
                "values": {"bufferView": sp_val2},
            },
        }
    )
    zeros_acc = len(b.accessors) - 1
    # Quantized: SHORT positions (not normalized) and normalized UNSIGNED_BYTE texture coordinates,
    # padded to 4-byte elements as the spec requires (byteStride 8 and 4).
    qpos = b.view(b"".join(struct.pack("<3hxx", *v) for v in [(0, 0, 0), (4, 0, 0), (0, 0, 4)]), stride=8)
    b.accessors.append(
        {"bufferView": qpos, "componentType": 5122, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [4, 0, 4]}
    )
    qpos_acc = len(b.accessors) - 1
    quv = b.view(b"".join(struct.pack("<2Bxx", *v) for v in [(0, 0), (255, 0), (0, 255)]), stride=4)
    b.accessors.append({"bufferView": quv, "componentType": 5121, "count": 3, "type": "VEC2", "normalized": True})
    quv_acc = len(b.accessors) - 1
    idx = b.indices([0, 1, 2])
    d = doc(
        b,
        scenes=[{"nodes": [0, 1, 2]}],
        nodes=[
            {"name": "sparse", "mesh": 0},
            {"name": "zeros", "mesh": 1},
            {"name": "quantized", "mesh": 2, "scale": [0.25, 0.25, 0.25]},
        ],
        meshes=[
            {"primitives": [{"attributes": {"POSITION": sparse_acc}, "indices": idx}]},
            {"primitives": [{"attributes": {"POSITION": zeros_acc}, "indices": idx}]},
            {"primitives": [{"attributes": {"POSITION": qpos_acc, "TEXCOORD_0": quv_acc}, "indices": idx}]},
        ],
        extensionsUsed=["KHR_mesh_quantization"],
        extensionsRequired=["KHR_mesh_quantization"],
    )
    write("sparse_quantized.gltf", d)


# --- optional_properties.gltf: what the spec leaves optional and the `gltf` crate's types do not.
def optional_properties():
    b = Buf()
    pos = b.vec3(TRI)
    idx = b.indices([0, 1, 2])
    # TEXCOORD_0 with no bufferView (and not sparse): all zeros (spec 3.6.2.3).
    b.accessors.append({"componentType": 5126, "count": 3, "type": "VEC2"})
    uv_zeros = len(b.accessors) - 1
    times = b.scalars([0.0, 1.0])
    moves = b.vec3([(0, 0, 0), (2, 0, 0)])
    other = b.vec3([(0, 0, 0), (0, 5, 0)])
    pointer = {
        "sampler": 0,
        "target": {"path": "pointer", "extensions": {"KHR_animation_pointer": {"pointer": "/meshes/0/weights"}}},
    }
    d = doc(
        b,
        scene=0,
        # Scene 1 has no `nodes` (optional: a scene may be empty).
        scenes=[{"nodes": [0, 1]}, {"name": "empty"}],
        nodes=[{"name": "still", "mesh": 0}, {"name": "moving", "mesh": 0}],
        meshes=[{"primitives": [{"attributes": {"POSITION": pos, "TEXCOORD_0": uv_zeros}, "indices": idx}]}],
        animations=[
            {
                "samplers": [{"input": times, "output": moves}, {"input": times, "output": other}],
                # Channel 0 names no node (a KHR_animation_pointer channel to a property that is
                # not read): ignored. Channel 2 animates what channel 1 does: ignored with a
                # warning that must name the file's indices.
                "channels": [
                    pointer,
                    {"sampler": 0, "target": {"node": 1, "path": "translation"}},
                    {"sampler": 1, "target": {"node": 1, "path": "translation"}},
                    # No node and no extension that names a target: ignored with a warning.
                    {"sampler": 0, "target": {"path": "translation"}},
                ],
            }
        ],
        extensionsUsed=["KHR_animation_pointer"],
    )
    write("optional_properties.gltf", d)


# --- vertex_colors.gltf: COLOR_0 as float RGBA and as normalized unsigned-byte RGB, on a
# Lambertian floor (specularFactor 0, base colour 0.5) lit by a point light, seen by a camera.
def vertex_colors():
    b = Buf()
    quad = [(-1.0, 0.0, -1.0), (1.0, 0.0, -1.0), (1.0, 0.0, 1.0), (-1.0, 0.0, 1.0)]
    pos = b.vec3(quad)
    idx = b.indices([0, 2, 1, 0, 3, 2])  # counter-clockwise seen from +Y
    rgba = b.vec4([(1.0, 0.0, 0.0, 1.0), (0.0, 1.0, 0.0, 0.5), (0.0, 0.0, 1.0, 1.0), (1.0, 1.0, 1.0, 1.0)])
    ubytes = [(255, 0, 0), (0, 255, 0), (0, 0, 255), (51, 102, 255)]
    view = b.view(b"".join(struct.pack("<3Bx", *c) for c in ubytes), stride=4)
    b.accessors.append({"bufferView": view, "componentType": 5121, "count": 4, "type": "VEC3", "normalized": True})
    rgb_ubyte = len(b.accessors) - 1
    floor = {"baseColorFactor": [0.5, 0.5, 0.5, 1.0], "roughnessFactor": 1.0, "metallicFactor": 0.0}
    d = doc(
        b,
        scenes=[{"nodes": [0, 1, 2, 3]}],
        nodes=[
            {"name": "float_rgba", "mesh": 0, "translation": [-1.1, 0, 0]},
            {"name": "ubyte_rgb", "mesh": 1, "translation": [1.1, 0, 0]},
            {"name": "light", "translation": [0, 2, 0], "extensions": {"KHR_lights_punctual": {"light": 0}}},
            {"name": "camera", "camera": 0, "translation": [0, 4, 0], "rotation": q_axis((1, 0, 0), -90)},
        ],
        meshes=[
            {"primitives": [{"attributes": {"POSITION": pos, "COLOR_0": rgba}, "indices": idx, "material": 0}]},
            {"primitives": [{"attributes": {"POSITION": pos, "COLOR_0": rgb_ubyte}, "indices": idx, "material": 0}]},
        ],
        materials=[
            {"name": "floor", "pbrMetallicRoughness": floor, "extensions": {"KHR_materials_specular": {"specularFactor": 0.0}}}
        ],
        cameras=[{"type": "perspective", "perspective": {"yfov": 1.2, "znear": 0.01, "aspectRatio": 1.0}}],
        extensionsUsed=["KHR_lights_punctual", "KHR_materials_specular"],
        extensions={"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 10.0}]}},
    )
    write("vertex_colors.gltf", d)


# --- framing.gltf: no camera; a triangle 10 micrometres wide that moves a metre away over 1 s.
def framing():
    d = translated_triangle([0.0, 1.0], [(0, 0, 0), (1e5, 0, 0)])
    d["nodes"] = [{"children": [1], "scale": [1e-5, 1e-5, 1e-5]}, {"mesh": 0}]
    d["animations"][0]["channels"][0]["target"]["node"] = 1
    d["scenes"] = [{"nodes": [0]}]
    write("framing.gltf", d)


# --- normal_map.gltf: a 1x1 normal map tilting the normal 30 degrees towards the map's +Y, on a
# Lambertian floor facing +Y whose texture v runs along +Z (so the map's +Y, up the image, is
# world -Z): with TANGENT, with tangents left to MikkTSpace, both also mirrored (scale x -1),
# and once without TEXCOORD_0 (the map cannot apply). A point light 45 degrees towards -Z from
# the origin and a narrow camera looking straight down at it.
NORMAL_TEXEL = (128, 191, 238)  # (0, sin 30, cos 30) * 0.5 + 0.5, in bytes


def normal_map():
    b = Buf()
    quad = [(-1.0, 0.0, -1.0), (1.0, 0.0, -1.0), (1.0, 0.0, 1.0), (-1.0, 0.0, 1.0)]
    pos = b.vec3(quad)
    nrm = b.vec3([(0.0, 1.0, 0.0)] * 4)
    uv = b.acc([((x + 1) / 2, (z + 1) / 2) for x, _, z in quad], "f", 5126, "VEC2", 2)
    tangent = b.vec4([(1.0, 0.0, 0.0, 1.0)] * 4)
    idx = b.indices([0, 2, 1, 0, 3, 2])  # counter-clockwise seen from +Y
    png = png_bytes(1, 1, [[NORMAL_TEXEL]])
    floor = {"baseColorFactor": [1.0, 1.0, 1.0, 1.0], "roughnessFactor": 1.0, "metallicFactor": 0.0}
    d = doc(
        b,
        scenes=[{"nodes": list(range(7))}],
        nodes=[
            {"name": "authored", "mesh": 0, "translation": [-3, 0, 0]},
            {"name": "generated", "mesh": 1},
            {"name": "authored_mirrored", "mesh": 0, "translation": [3, 0, 0], "scale": [-1, 1, 1]},
            {"name": "generated_mirrored", "mesh": 1, "translation": [6, 0, 0], "scale": [-1, 1, 1]},
            {"name": "no_uv", "mesh": 2, "translation": [9, 0, 0]},
            {"name": "light", "translation": [0, 4, -4], "extensions": {"KHR_lights_punctual": {"light": 0}}},
            {"name": "camera", "camera": 0, "translation": [0, 1, 0], "rotation": q_axis((1, 0, 0), -90)},
        ],
        meshes=[
            {"name": "authored", "primitives": [{"attributes": {"POSITION": pos, "NORMAL": nrm, "TEXCOORD_0": uv, "TANGENT": tangent}, "indices": idx, "material": 0}]},
            {"name": "generated", "primitives": [{"attributes": {"POSITION": pos, "NORMAL": nrm, "TEXCOORD_0": uv}, "indices": idx, "material": 0}]},
            {"name": "no_uv", "primitives": [{"attributes": {"POSITION": pos, "NORMAL": nrm}, "indices": idx, "material": 0}]},
        ],
        materials=[
            {
                "name": "bumpy",
                "pbrMetallicRoughness": floor,
                "normalTexture": {"index": 0},
                "extensions": {"KHR_materials_specular": {"specularFactor": 0.0}},
            }
        ],
        textures=[{"source": 0}],
        images=[{"uri": "data:image/png;base64," + base64.b64encode(png).decode()}],
        cameras=[{"type": "perspective", "perspective": {"yfov": 0.05, "znear": 0.01, "aspectRatio": 1.0}}],
        extensionsUsed=["KHR_lights_punctual", "KHR_materials_specular"],
        extensions={"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 10.0}]}},
    )
    write("normal_map.gltf", d)


# --- texture_transform.gltf: KHR_texture_transform on a 2x2 texture (red, green / blue, white,
# top row first) read at texel centres: an offset, a quarter turn, a scale, a texCoord override
# and a malformed rotation (on a normalTexture). No geometry: the tests look the materials up directly.
def texture_transform():
    png = png_bytes(2, 2, [[(255, 0, 0), (0, 255, 0)], [(0, 0, 255), (255, 255, 255)]])

    def material(name, transform):
        info = {"index": 0, "extensions": {"KHR_texture_transform": transform}}
        return {
            "name": name,
            "pbrMetallicRoughness": {"baseColorTexture": info, "metallicFactor": 0.0},
            "extensions": {"KHR_materials_specular": {"specularFactor": 0.0}},
        }

    d = doc(
        None,
        materials=[
            material("offset", {"offset": [0.5, 0.0]}),
            material("quarter_turn", {"offset": [0.0, 1.0], "rotation": math.pi / 2}),
            material("scale", {"scale": [0.5, 0.5]}),
            material("tex_coord", {"texCoord": 1}),
            # The gltf crate's types refuse a malformed transform on the infos it types; the
            # normalTexture's extensions are read here.
            dict(material("bad_rotation", {}), normalTexture={"index": 0, "extensions": {"KHR_texture_transform": {"rotation": "quarter"}}}),
        ],
        textures=[{"source": 0, "sampler": 0}],
        samplers=[{"wrapS": 33071, "wrapT": 33071}],
        images=[{"uri": "data:image/png;base64," + base64.b64encode(png).decode()}],
        extensionsUsed=["KHR_texture_transform", "KHR_materials_specular"],
    )
    write("texture_transform.gltf", d)


def quad(y, half):
    """A horizontal square of half side `half` at height `y`."""
    return [(-half, y, -half), (half, y, -half), (half, y, half), (-half, y, half)]


def lambert(name, colour, alpha=1.0, **extra):
    """A grey Lambertian material (no specular layer) with the given alpha."""
    m = {"name": name, "pbrMetallicRoughness": {"baseColorFactor": [colour, colour, colour, alpha], "metallicFactor": 0.0}}
    m["extensions"] = {"KHR_materials_specular": {"specularFactor": 0.0}}
    m.update(extra)
    return m


def screens_under_a_sun(png):
    """What cutout.gltf and blend.gltf share besides their screens: the screens' texture
    (clamped), a camera and a sun of 2 W/m2 straight down."""
    return dict(
        textures=[{"source": 0, "sampler": 0}],
        samplers=[{"wrapS": 33071, "wrapT": 33071}],
        images=[{"uri": "data:image/png;base64," + base64.b64encode(png).decode()}],
        cameras=[{"type": "perspective", "perspective": {"yfov": 0.5, "znear": 0.01, "aspectRatio": 1.0}}],
        extensionsUsed=["KHR_lights_punctual", "KHR_materials_specular"],
        extensions={"KHR_lights_punctual": {"lights": [{"type": "directional", "intensity": 2.0}]}},
    )


# --- cutout.gltf: alphaMode MASK. A 2 x 2 m screen 1 m above a Lambertian floor, its texture
# (clamped, white) transparent on the left half (alpha 0) and opaque on the right; two
# more screens cut out or kept by their factor alone (alpha 0.3 and 0.7, cutoff 0.5); a sun
# straight down and a camera above.
def cutout():
    b = Buf()

    idx = b.indices([0, 2, 1, 0, 3, 2])  # counter-clockwise seen from +Y
    floor = b.vec3(quad(0.0, 10.0))
    screen = b.vec3(quad(1.0, 1.0))
    uv = b.acc([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)], "f", 5126, "VEC2", 2)
    png = png_bytes(2, 1, [[(255, 255, 255, 0), (255, 255, 255, 255)]])

    def lambert(name, **extra):
        m = {"name": name, "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, extra.pop("alpha", 1.0)], "metallicFactor": 0.0}}
        m["extensions"] = {"KHR_materials_specular": {"specularFactor": 0.0}}
        m.update(extra)
        return m

    textured = lambert("textured_mask", alphaMode="MASK")
    textured["pbrMetallicRoughness"]["baseColorTexture"] = {"index": 0}
    textured["pbrMetallicRoughness"]["baseColorFactor"] = [1.0, 1.0, 1.0, 1.0]
    d = doc(
        b,
        scenes=[{"nodes": list(range(6))}],
        nodes=[
            {"name": "floor", "mesh": 0},
            {"name": "textured", "mesh": 1},
            {"name": "faint", "mesh": 2, "translation": [4, 0, 0]},
            {"name": "solid", "mesh": 3, "translation": [-4, 0, 0]},
            {"name": "sun", "rotation": q_axis((1, 0, 0), -90), "extensions": {"KHR_lights_punctual": {"light": 0}}},
            {"name": "camera", "camera": 0, "translation": [0, 3, 0], "rotation": q_axis((1, 0, 0), -90)},
        ],
        meshes=[
            {"name": "floor", "primitives": [{"attributes": {"POSITION": floor}, "indices": idx, "material": 0}]},
            {"name": "textured", "primitives": [{"attributes": {"POSITION": screen, "TEXCOORD_0": uv}, "indices": idx, "material": 1}]},
            {"name": "faint", "primitives": [{"attributes": {"POSITION": screen}, "indices": idx, "material": 2}]},
            {"name": "solid", "primitives": [{"attributes": {"POSITION": screen}, "indices": idx, "material": 3}]},
        ],
        materials=[
            lambert("floor"),
            textured,
            lambert("faint_mask", alphaMode="MASK", alpha=0.3),
            lambert("solid_mask", alphaMode="MASK", alpha=0.7, alphaCutoff=0.5),
        ],
        **screens_under_a_sun(png),
    )
    write("cutout.gltf", d)


# --- blend.gltf: alphaMode BLEND. Black (pure Lambert) veils 1 m above a Lambertian floor:
# "veil" covers 0.3 of each point by its factor, "textured" 0.8 x its texture's 0.5 = 0.4;
# "clear" has alpha 1 and is opaque; "stack_low" and "stack_high" are two copies of "veil", one
# above the other. A sun straight down and a camera above, as in cutout.gltf.
def blend():
    b = Buf()

    idx = b.indices([0, 2, 1, 0, 3, 2])  # counter-clockwise seen from +Y
    floor = b.vec3(quad(0.0, 10.0))
    screen = b.vec3(quad(1.0, 1.0))
    uv = b.acc([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)], "f", 5126, "VEC2", 2)
    png = png_bytes(2, 2, [[(255, 255, 255, 128)] * 2] * 2)

    textured = lambert("textured_blend", 0.0, 0.8, alphaMode="BLEND")
    textured["pbrMetallicRoughness"]["baseColorTexture"] = {"index": 0}
    d = doc(
        b,
        scenes=[{"nodes": list(range(8))}],
        nodes=[
            {"name": "floor", "mesh": 0},
            {"name": "veil", "mesh": 1},
            {"name": "stack_low", "mesh": 1, "translation": [8, 0, 0]},
            {"name": "stack_high", "mesh": 1, "translation": [8, 0.5, 0]},
            {"name": "textured", "mesh": 2, "translation": [4, 0, 0]},
            {"name": "clear", "mesh": 3, "translation": [-4, 0, 0]},
            {"name": "sun", "rotation": q_axis((1, 0, 0), -90), "extensions": {"KHR_lights_punctual": {"light": 0}}},
            {"name": "camera", "camera": 0, "translation": [0, 3, 0], "rotation": q_axis((1, 0, 0), -90)},
        ],
        meshes=[
            {"name": "floor", "primitives": [{"attributes": {"POSITION": floor}, "indices": idx, "material": 0}]},
            {"name": "veil", "primitives": [{"attributes": {"POSITION": screen}, "indices": idx, "material": 1}]},
            {"name": "textured", "primitives": [{"attributes": {"POSITION": screen, "TEXCOORD_0": uv}, "indices": idx, "material": 2}]},
            {"name": "clear", "primitives": [{"attributes": {"POSITION": screen}, "indices": idx, "material": 3}]},
        ],
        materials=[
            lambert("floor", 0.5),
            lambert("veil_blend", 0.0, 0.3, alphaMode="BLEND"),
            textured,
            lambert("clear_blend", 0.0, 1.0, alphaMode="BLEND"),
        ],
        **screens_under_a_sun(png),
    )
    write("blend.gltf", d)


# --- fading.gltf: baseColorFactor's alpha animated through KHR_animation_pointer, in
# blend.gltf's layout (a floor, 2 x 2 m screens 1 m above it, a sun of 2 W/m2 straight down, a
# camera above that sees only "veil"). "veil" (BLEND, black) fades out: alpha LINEAR 1 -> 0 over
# 1 s, its RGB keys repeating the static colour. "stencil" (MASK, cutoff 0.5, at x = 4) goes
# the same way and is cut out from 0.5 s. "solid" (OPAQUE, at x = -4) has alpha keys too, which
# its alphaMode ignores (one warning).
def fading():
    b = Buf()
    idx = b.indices([0, 2, 1, 0, 3, 2])  # counter-clockwise seen from +Y
    floor = b.vec3(quad(0.0, 10.0))
    screen = b.vec3(quad(1.0, 1.0))
    out = [(0, 0, 0, 1), (0, 0, 0, 0)]
    keys = [
        ("/materials/1/pbrMetallicRoughness/baseColorFactor", [0.0, 1.0], out, b.vec4, "LINEAR"),
        ("/materials/2/pbrMetallicRoughness/baseColorFactor", [0.0, 1.0], out, b.vec4, "LINEAR"),
        ("/materials/3/pbrMetallicRoughness/baseColorFactor", [0.0, 1.0], out, b.vec4, "LINEAR"),
    ]
    d = doc(
        b,
        scenes=[{"nodes": list(range(6))}],
        nodes=[
            {"name": "floor", "mesh": 0},
            {"name": "veil", "mesh": 1},
            {"name": "stencil", "mesh": 2, "translation": [4, 0, 0]},
            {"name": "solid", "mesh": 3, "translation": [-4, 0, 0]},
            {"name": "sun", "rotation": q_axis((1, 0, 0), -90), "extensions": {"KHR_lights_punctual": {"light": 0}}},
            {"name": "camera", "camera": 0, "translation": [0, 3, 0], "rotation": q_axis((1, 0, 0), -90)},
        ],
        meshes=[
            {"name": "floor", "primitives": [{"attributes": {"POSITION": floor}, "indices": idx, "material": 0}]},
            {"name": "veil", "primitives": [{"attributes": {"POSITION": screen}, "indices": idx, "material": 1}]},
            {"name": "stencil", "primitives": [{"attributes": {"POSITION": screen}, "indices": idx, "material": 2}]},
            {"name": "solid", "primitives": [{"attributes": {"POSITION": screen}, "indices": idx, "material": 3}]},
        ],
        materials=[
            lambert("floor", 0.5),
            lambert("veil_fading", 0.0, alphaMode="BLEND"),
            lambert("stencil_fading", 0.0, alphaMode="MASK"),
            lambert("solid_fading", 0.0),
        ],
        animations=[animated_pointers(b, keys)],
        cameras=[{"type": "perspective", "perspective": {"yfov": 0.5, "znear": 0.01, "aspectRatio": 1.0}}],
        extensionsUsed=["KHR_lights_punctual", "KHR_materials_specular", "KHR_animation_pointer"],
        extensions={"KHR_lights_punctual": {"lights": [{"type": "directional", "intensity": 2.0}]}},
    )
    write("fading.gltf", d)


# The floor of the layered-material files: a 20 x 20 quad facing +Y with TEXCOORD_0 across it
# (a primitive without its material), the camera that looks down at it at about 45 degrees, and
# one texture from PNG rows.
def textured_floor(b):
    half = 10.0
    idx = b.indices([0, 2, 1, 0, 3, 2])  # counter-clockwise seen from +Y
    floor = b.vec3([(-half, 0.0, -half), (half, 0.0, -half), (half, 0.0, half), (-half, 0.0, half)])
    uv = b.acc([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)], "f", 5126, "VEC2", 2)
    return {"attributes": {"POSITION": floor, "TEXCOORD_0": uv}, "indices": idx}


def floor_under_camera(floor):
    """The scene, nodes and meshes of the floor (material 0) under the camera."""
    camera = {"name": "camera", "camera": 0, "translation": [0, 1, 1], "rotation": q_axis((1, 0, 0), -45)}
    return {
        "scenes": [{"nodes": [0, 1]}],
        "nodes": [{"name": "floor", "mesh": 0}, camera],
        "meshes": [{"name": "floor", "primitives": [{**floor, "material": 0}]}],
    }


NARROW_CAMERA = {"type": "perspective", "perspective": {"yfov": 0.2, "znear": 0.01, "aspectRatio": 1.0}}


def one_texture(rows):
    png = png_bytes(len(rows[0]), len(rows), rows)
    return {
        "textures": [{"source": 0, "sampler": 0}],
        "samplers": [{"wrapS": 33071, "wrapT": 33071}],
        "images": [{"uri": "data:image/png;base64," + base64.b64encode(png).decode()}],
    }


# --- clearcoat.gltf: KHR_materials_clearcoat. A black (pure Lambert) floor under a smooth coat,
# seen at about 45 degrees by a narrow camera, with no light (so the default environment of
# radiance 1 lights it); a satin material whose coat weight and roughness come from a texture
# (R 0.25 ... 1 across, G 0.5); a coated glass (not supported: warned) and a coat factor that
# is not a number.
def clearcoat():
    b = Buf()
    floor = textured_floor(b)

    def coat(**c):
        return {"KHR_materials_clearcoat": c, "KHR_materials_specular": {"specularFactor": 0.0}}

    d = doc(
        b,
        **floor_under_camera(floor),
        materials=[
            {
                "name": "varnished_black",
                "pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1], "metallicFactor": 0.0},
                "extensions": coat(clearcoatFactor=0.8),
            },
            {
                "name": "satin",
                "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1], "metallicFactor": 0.0},
                "extensions": coat(
                    clearcoatFactor=1.0,
                    clearcoatTexture={"index": 0},
                    clearcoatRoughnessFactor=0.6,
                    clearcoatRoughnessTexture={"index": 0},
                ),
            },
            {
                "name": "coated_glass",
                "pbrMetallicRoughness": {"metallicFactor": 0.0},
                "extensions": {"KHR_materials_clearcoat": {"clearcoatFactor": 1.0}, "KHR_materials_transmission": {"transmissionFactor": 1.0}},
            },
            {"name": "bad_coat", "extensions": {"KHR_materials_clearcoat": {"clearcoatFactor": "thick"}}},
        ],
        **one_texture([[(64, 128, 0, 255), (255, 128, 0, 255)]]),
        cameras=[NARROW_CAMERA],
        extensionsUsed=["KHR_materials_clearcoat", "KHR_materials_specular", "KHR_materials_transmission"],
    )
    write("clearcoat.gltf", d)


# --- sheen.gltf: KHR_materials_sheen. The clearcoat file's floor and camera with a black
# (pure Lambert) base under an orange sheen of roughness 0.5, lit by the default environment of
# radiance 1; a cushion whose sheen colour (sRGB) and roughness (alpha) come from a 2 x 1
# texture; the velvet under a clear coat; a sheen on glass (not supported: warned) and a sheen
# colour that is not three numbers.
def sheen():
    b = Buf()
    floor = textured_floor(b)
    black_lambert = {"baseColorFactor": [0, 0, 0, 1], "metallicFactor": 0.0}
    no_specular = {"KHR_materials_specular": {"specularFactor": 0.0}}
    velvet = {"sheenColorFactor": [1.0, 0.5, 0.25], "sheenRoughnessFactor": 0.5}
    d = doc(
        b,
        **floor_under_camera(floor),
        materials=[
            {"name": "velvet", "pbrMetallicRoughness": black_lambert, "extensions": {"KHR_materials_sheen": velvet, **no_specular}},
            {
                "name": "cushion",
                "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1], "metallicFactor": 0.0},
                "extensions": {
                    "KHR_materials_sheen": {
                        "sheenColorFactor": [1.0, 1.0, 0.5],
                        "sheenColorTexture": {"index": 0},
                        "sheenRoughnessFactor": 0.8,
                        "sheenRoughnessTexture": {"index": 0},
                    }
                },
            },
            {
                "name": "varnished_velvet",
                "pbrMetallicRoughness": black_lambert,
                "extensions": {"KHR_materials_sheen": velvet, "KHR_materials_clearcoat": {"clearcoatFactor": 1.0}},
            },
            {
                "name": "sheer_glass",
                "pbrMetallicRoughness": {"metallicFactor": 0.0},
                "extensions": {"KHR_materials_sheen": velvet, "KHR_materials_transmission": {"transmissionFactor": 1.0}},
            },
            {"name": "bad_sheen", "extensions": {"KHR_materials_sheen": {"sheenColorFactor": "red"}}},
        ],
        **one_texture([[(188, 64, 0, 128), (255, 255, 255, 255)]]),
        cameras=[NARROW_CAMERA],
        extensionsUsed=["KHR_materials_sheen", "KHR_materials_clearcoat", "KHR_materials_specular", "KHR_materials_transmission"],
    )
    write("sheen.gltf", d)


# --- diffuse_transmission.gltf: KHR_materials_diffuse_transmission. The clearcoat file's floor
# and camera: a leaf (no specular layer) whose diffuse base transmits 0.4 of its light in colour
# (0.3, 0.6, 0.9), lit from both sides by the default environment of radiance 1; a paper whose
# strength (alpha) and colour (sRGB) come from a 2 x 1 texture; diffuse transmission under a
# partial transmission and under a clear coat (not supported: warned) and under a full
# transmission (which overrides it, as the extension says: no warning).
def diffuse_transmission():
    b = Buf()
    floor = textured_floor(b)
    no_specular = {"KHR_materials_specular": {"specularFactor": 0.0}}
    leaf = {"diffuseTransmissionFactor": 0.4, "diffuseTransmissionColorFactor": [0.3, 0.6, 0.9]}
    d = doc(
        b,
        **floor_under_camera(floor),
        materials=[
            {
                "name": "leaf",
                "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.6, 0.3, 1], "metallicFactor": 0.0},
                "extensions": {"KHR_materials_diffuse_transmission": leaf, **no_specular},
            },
            {
                "name": "paper",
                "pbrMetallicRoughness": {"metallicFactor": 0.0},
                "extensions": {
                    "KHR_materials_diffuse_transmission": {
                        "diffuseTransmissionFactor": 0.8,
                        "diffuseTransmissionTexture": {"index": 0},
                        "diffuseTransmissionColorFactor": [1.0, 1.0, 0.5],
                        "diffuseTransmissionColorTexture": {"index": 0},
                    }
                },
            },
            {
                "name": "frosted_glass",
                "pbrMetallicRoughness": {"metallicFactor": 0.0},
                "extensions": {"KHR_materials_diffuse_transmission": leaf, "KHR_materials_transmission": {"transmissionFactor": 0.5}},
            },
            {
                "name": "varnished_leaf",
                "pbrMetallicRoughness": {"metallicFactor": 0.0},
                "extensions": {"KHR_materials_diffuse_transmission": leaf, "KHR_materials_clearcoat": {"clearcoatFactor": 1.0}},
            },
            {
                "name": "glass_leaf",
                "pbrMetallicRoughness": {"metallicFactor": 0.0},
                "extensions": {"KHR_materials_diffuse_transmission": leaf, "KHR_materials_transmission": {"transmissionFactor": 1.0}},
            },
        ],
        **one_texture([[(188, 64, 0, 128), (255, 255, 255, 255)]]),
        cameras=[NARROW_CAMERA],
        extensionsUsed=[
            "KHR_materials_diffuse_transmission",
            "KHR_materials_specular",
            "KHR_materials_transmission",
            "KHR_materials_clearcoat",
        ],
    )
    write("diffuse_transmission.gltf", d)


# --- iridescence.gltf: KHR_materials_iridescence. The clearcoat file's floor and camera: a
# soap film (strength 1, ior 1.33, 450 nm) on a black dielectric; an oil film whose strength
# (red) and thickness (green, between 100 and 400 nm) come from a 2 x 1 texture; a film on glass
# and a film under a clear coat (not supported: warned).
def iridescence():
    b = Buf()
    floor = textured_floor(b)
    soap = {"iridescenceFactor": 1.0, "iridescenceIor": 1.33, "iridescenceThicknessMaximum": 450.0}
    d = doc(
        b,
        **floor_under_camera(floor),
        materials=[
            {"name": "soap", "pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1], "metallicFactor": 0.0, "roughnessFactor": 0.2}, "extensions": {"KHR_materials_iridescence": soap}},
            {
                "name": "oil",
                "pbrMetallicRoughness": {"metallicFactor": 0.0, "roughnessFactor": 0.3},
                "extensions": {
                    "KHR_materials_iridescence": {
                        "iridescenceFactor": 0.8,
                        "iridescenceTexture": {"index": 0},
                        "iridescenceThicknessTexture": {"index": 0},
                    }
                },
            },
            {
                "name": "film_on_glass",
                "pbrMetallicRoughness": {"metallicFactor": 0.0},
                "extensions": {"KHR_materials_iridescence": soap, "KHR_materials_transmission": {"transmissionFactor": 1.0}},
            },
            {
                "name": "coated_film",
                "pbrMetallicRoughness": {"metallicFactor": 0.0},
                "extensions": {"KHR_materials_iridescence": soap, "KHR_materials_clearcoat": {"clearcoatFactor": 1.0}},
            },
        ],
        **one_texture([[(188, 64, 0, 128), (255, 255, 255, 255)]]),
        cameras=[NARROW_CAMERA],
        extensionsUsed=["KHR_materials_iridescence", "KHR_materials_transmission", "KHR_materials_clearcoat"],
    )
    write("iridescence.gltf", d)


# --- webp.gltf: EXT_texture_webp, as Blender's exporter writes it. The clearcoat file's floor
# in two Lambert materials whose base colour texture is the 2 x 1 RGBA image (188, 64, 0, 128),
# white as lossless WebP: the first texture has only the WebP source (the file requires the
# extension), the second a black 1 x 1 PNG fallback as its source, which must not be used.
# The WebP bytes were written once by Pillow (Image.save(format="WEBP", lossless=True,
# exact=True)) and are kept here, so the file does not depend on an encoder.
WEBP_2X1 = "UklGRiIAAABXRUJQVlA4TBUAAAAvAQAAEA/woP/3/u//A//jARnR/wAA"


def webp():
    b = Buf()
    floor = textured_floor(b)
    lambert = {"KHR_materials_specular": {"specularFactor": 0.0}}
    webp_only = {"extensions": {"EXT_texture_webp": {"source": 0}}, "sampler": 0}
    with_fallback = {"source": 1, "extensions": {"EXT_texture_webp": {"source": 0}}, "sampler": 0}
    black_png = png_bytes(1, 1, [[(0, 0, 0)]])
    d = doc(
        b,
        **floor_under_camera(floor),
        materials=[
            {"name": "webp_only", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 0.0}, "extensions": lambert},
            {"name": "webp_with_fallback", "pbrMetallicRoughness": {"baseColorTexture": {"index": 1}, "metallicFactor": 0.0}, "extensions": lambert},
        ],
        textures=[webp_only, with_fallback],
        samplers=[{"wrapS": 33071, "wrapT": 33071}],
        images=[
            {"uri": "data:image/webp;base64," + WEBP_2X1, "mimeType": "image/webp"},
            {"uri": "data:image/png;base64," + base64.b64encode(black_png).decode(), "mimeType": "image/png"},
        ],
        cameras=[NARROW_CAMERA],
        extensionsUsed=["EXT_texture_webp", "KHR_materials_specular"],
        extensionsRequired=["EXT_texture_webp"],
    )
    write("webp.gltf", d)


# --- factor_textures.gltf: the textures of KHR_materials_specular (specularTexture's alpha,
# specularColorTexture in sRGB) and KHR_materials_transmission (transmissionTexture's red) on
# the clearcoat file's floor, and a brushed metal plate above it (KHR_materials_anisotropy,
# turned by -90 degrees, its direction and strength from the texture; no TANGENT, so the
# importer makes them), all from one 2 x 1 texture: RGBA (188, 64, 0, 128), then white. An
# anisotropic glass is not supported (warned).
def factor_textures():
    b = Buf()
    floor = textured_floor(b)
    d = doc(
        b,
        scenes=[{"nodes": [0, 1]}],
        nodes=[{"name": "floor", "mesh": 0}, {"name": "brushed plate", "mesh": 1, "translation": [0, 1, 0]}],
        meshes=[
            {"name": "floor", "primitives": [{**floor, "material": 0}]},
            {"name": "plate", "primitives": [{**floor, "material": 1}]},
        ],
        materials=[
            {
                "name": "tinted_specular",
                "pbrMetallicRoughness": {"metallicFactor": 0.0, "roughnessFactor": 0.5},
                "extensions": {
                    "KHR_materials_specular": {
                        "specularFactor": 0.8,
                        "specularTexture": {"index": 0},
                        "specularColorFactor": [1.0, 1.0, 2.0],
                        "specularColorTexture": {"index": 0},
                    }
                },
            },
            {
                "name": "brushed",
                "pbrMetallicRoughness": {"metallicFactor": 1.0, "roughnessFactor": 0.5},
                "extensions": {"KHR_materials_anisotropy": {"anisotropyStrength": 0.6, "anisotropyRotation": -1.5707963, "anisotropyTexture": {"index": 0}}},
            },
            {
                "name": "brushed_glass",
                "pbrMetallicRoughness": {"metallicFactor": 0.0},
                "extensions": {"KHR_materials_anisotropy": {"anisotropyStrength": 0.6}, "KHR_materials_transmission": {"transmissionFactor": 1.0}},
            },
            {
                "name": "stained_glass",
                "pbrMetallicRoughness": {"metallicFactor": 0.0, "roughnessFactor": 0.0},
                "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1.0, "transmissionTexture": {"index": 0}}},
            },
        ],
        **one_texture([[(188, 64, 0, 128), (255, 255, 255, 255)]]),
        extensionsUsed=["KHR_materials_specular", "KHR_materials_transmission", "KHR_materials_anisotropy"],
    )
    write("factor_textures.gltf", d)


# --- tex_coord_1.gltf: a baseColorTexture read through TEXCOORD_1 (a 2 x 1 texture, red then
# green). The first quad's TEXCOORD_1 runs the other way across it from its TEXCOORD_0; the
# second quad has no TEXCOORD_1 (warned; TEXCOORD_0 is read).
def tex_coord_1():
    b = Buf()
    idx = b.indices([0, 2, 1, 0, 3, 2])
    corners = b.vec3([(-1.0, 0.0, -1.0), (1.0, 0.0, -1.0), (1.0, 0.0, 1.0), (-1.0, 0.0, 1.0)])
    uv0 = b.acc([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)], "f", 5126, "VEC2", 2)
    uv1 = b.acc([(1.0, 0.0), (0.0, 0.0), (0.0, 1.0), (1.0, 1.0)], "f", 5126, "VEC2", 2)
    two_sets = {"attributes": {"POSITION": corners, "TEXCOORD_0": uv0, "TEXCOORD_1": uv1}, "indices": idx, "material": 0}
    one_set = {"attributes": {"POSITION": corners, "TEXCOORD_0": uv0}, "indices": idx, "material": 0}
    d = doc(
        b,
        scenes=[{"nodes": [0, 1]}],
        nodes=[{"name": "two sets", "mesh": 0}, {"name": "one set", "mesh": 1, "translation": [0, 1, 0]}],
        meshes=[{"name": "two sets", "primitives": [two_sets]}, {"name": "one set", "primitives": [one_set]}],
        materials=[
            {
                "name": "second_set",
                "pbrMetallicRoughness": {"baseColorTexture": {"index": 0, "texCoord": 1}, "metallicFactor": 0.0},
                "extensions": {"KHR_materials_specular": {"specularFactor": 0.0}},
            }
        ],
        **one_texture([[(255, 0, 0), (0, 255, 0)]]),
        extensionsUsed=["KHR_materials_specular"],
    )
    write("tex_coord_1.gltf", d)


# --- morph.gltf: morph targets at their default weights. A 2 x 2 quad in the XZ plane facing
# +Y; target 0 lifts corner 0 by 1 and tips every normal by +X, target 1 moves corner 2 by 2
# along +Z. The mesh's weights are (0.5, 0.25); node "override" gives (1, 0), node "short"
# gives one weight (2) for two targets.
def morph():
    b = Buf()
    quad = [(-1.0, 0.0, -1.0), (1.0, 0.0, -1.0), (1.0, 0.0, 1.0), (-1.0, 0.0, 1.0)]
    pos = b.vec3(quad)
    nrm = b.vec3([(0.0, 1.0, 0.0)] * 4)
    idx = b.indices([0, 2, 1, 0, 3, 2])
    lift = b.vec3([(0.0, 1.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)])
    tip = b.vec3([(1.0, 0.0, 0.0)] * 4)
    push = b.vec3([(0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 2.0), (0.0, 0.0, 0.0)])
    mesh = {
        "name": "quad",
        "primitives": [{"attributes": {"POSITION": pos, "NORMAL": nrm}, "indices": idx, "targets": [{"POSITION": lift, "NORMAL": tip}, {"POSITION": push}]}],
        "weights": [0.5, 0.25],
    }
    d = doc(
        b,
        nodes=[
            {"name": "default", "mesh": 0},
            {"name": "override", "mesh": 0, "weights": [1.0, 0.0], "translation": [5, 0, 0]},
            {"name": "short", "mesh": 0, "weights": [2.0], "translation": [-5, 0, 0]},
        ],
        meshes=[mesh],
    )
    write("morph.gltf", d)


# --- deforming.gltf: a skinned strip and two triangles with animated morph weights.
def strip(buf):
    """SimpleSkin's layout, shorter: rows y = 0, 1, 2 of x = -0.5, 0.5 (vertex 2 r + c)."""
    pos = buf.vec3([(x, float(y), 0.0) for y in range(3) for x in (-0.5, 0.5)])
    nrm = buf.vec3([(0.0, 0.0, 1.0)] * 6)
    idx = buf.indices([0, 1, 3, 0, 3, 2, 2, 3, 5, 2, 5, 4])
    return pos, nrm, idx


def deforming():
    b = Buf()
    pos, nrm, idx = strip(b)
    # Bytes: row 0 on "base", row 1 0.2 base + 0.8 "arm" (51 and 204 of 255), row 2 on the arm,
    # except vertex 5, which the second set shares half with "lifter".
    joints0 = b.acc([(0, 0, 0, 0)] * 2 + [(0, 1, 0, 0)] * 2 + [(1, 0, 0, 0)] * 2, "B", 5121, "VEC4", 4)
    weights0 = b.acc([(255, 0, 0, 0)] * 2 + [(51, 204, 0, 0)] * 2 + [(255, 0, 0, 0), (128, 0, 0, 0)], "B", 5121, "VEC4", 4, normalized=True)
    joints1 = b.acc([(0, 0, 0, 0)] * 5 + [(2, 0, 0, 0)], "B", 5121, "VEC4", 4)
    weights1 = b.acc([(0, 0, 0, 0)] * 5 + [(127, 0, 0, 0)], "B", 5121, "VEC4", 4, normalized=True)
    # Column-major: base at the origin (identity), the arm bound at (0, 1, 0), the lifter at
    # (0, 0, 1) bound at the origin (identity), so it carries its vertices up by 1.
    ident = [1.0, 0, 0, 0, 0, 1.0, 0, 0, 0, 0, 1.0, 0, 0, 0, 0, 1.0]
    arm_bind = [1.0, 0, 0, 0, 0, 1.0, 0, 0, 0, 0, 1.0, 0, 0, -1.0, 0, 1.0]
    ibm = b.acc([ident, arm_bind, ident], "f", 5126, "MAT4", 16)
    skinned = {"attributes": {"POSITION": pos, "NORMAL": nrm, "JOINTS_0": joints0, "WEIGHTS_0": weights0, "JOINTS_1": joints1, "WEIGHTS_1": weights1}, "indices": idx}
    # A triangle whose two targets move its corners: target 0 vertex 2 by +x (and its normal
    # towards +x), target 1 vertex 1 by -2 y.
    tri = b.vec3(TRI)
    tri_n = b.vec3([(0.0, 0.0, 1.0)] * 3)
    push = b.vec3([(0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0)])
    tilt = b.vec3([(0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0)])
    drop = b.vec3([(0.0, 0.0, 0.0), (0.0, -2.0, 0.0), (0.0, 0.0, 0.0)])
    morphing = {"attributes": {"POSITION": tri, "NORMAL": tri_n}, "indices": b.indices([0, 1, 2]), "targets": [{"POSITION": push, "NORMAL": tilt}, {"POSITION": drop}]}
    turn = {"input": b.scalars([0.0, 1.0]), "output": b.vec4([q_axis((0, 0, 1), 0), q_axis((0, 0, 1), 90)]), "interpolation": "LINEAR"}
    # STEP: (0, 0) until 1 s, then (1, 0.5).
    step = {"input": b.scalars([0.0, 1.0]), "output": b.scalars([0.0, 0.0, 1.0, 0.5]), "interpolation": "STEP"}
    # CUBICSPLINE over [0, 2] s, per key in-tangents, values, out-tangents of both targets:
    # key 0 value (0, 0) leaving with slope (1, 0); key 1 value (1, 1), flat.
    cubic = {"input": b.scalars([0.0, 2.0]), "output": b.scalars([0, 0, 0, 0, 1, 0, 0, 0, 1, 1, 0, 0]), "interpolation": "CUBICSPLINE"}
    plain = {"attributes": {"POSITION": pos}, "indices": idx}
    d = doc(
        b,
        scenes=[{"nodes": [0, 1, 3, 4, 5, 7, 8]}],
        nodes=[
            # Its own transform is ignored: the joints place a skinned mesh.
            {"name": "skinned", "mesh": 0, "skin": 0, "translation": [100.0, 0.0, 0.0]},
            {"name": "base", "children": [2]},
            {"name": "arm", "translation": [0.0, 1.0, 0.0]},
            {"name": "lifter", "translation": [0.0, 0.0, 1.0]},
            {"name": "morph_step", "mesh": 1, "translation": [0.0, 0.0, 5.0]},
            {"name": "morph_cubic", "mesh": 1, "translation": [0.0, 0.0, -5.0]},
            # Skins that cannot apply: a joint outside the scene, a mesh without joint weights.
            {"name": "orphan_joint"},
            {"name": "unplaced", "mesh": 0, "skin": 1, "translation": [0.0, 0.0, 7.0]},
            {"name": "unweighted", "mesh": 2, "skin": 0, "translation": [0.0, 0.0, 9.0]},
        ],
        meshes=[
            {"name": "strip", "primitives": [skinned]},
            {"name": "morphing", "primitives": [morphing], "weights": [0.3, 0.3]},
            {"name": "plain strip", "primitives": [plain]},
        ],
        skins=[{"joints": [1, 2, 3], "inverseBindMatrices": ibm}, {"joints": [6]}],
        animations=[
            {
                "samplers": [turn, step, cubic],
                "channels": [
                    {"sampler": 0, "target": {"node": 2, "path": "rotation"}},
                    {"sampler": 1, "target": {"node": 4, "path": "weights"}},
                    {"sampler": 2, "target": {"node": 5, "path": "weights"}},
                ],
            }
        ],
    )
    write("deforming.gltf", d)


# --- bad inputs: each must give an error naming the element, never a panic.
def pointer_channel(sampler, pointer):
    return {"sampler": sampler, "target": {"path": "pointer", "extensions": {"KHR_animation_pointer": {"pointer": pointer}}}}


def animated_pointers(b, keys):
    """One animation whose channels are KHR_animation_pointer channels: ``keys`` lists
    (pointer, times, values, accessor writer, interpolation)."""
    samplers, channels = [], []
    for i, (pointer, times, values, writer, interp) in enumerate(keys):
        samplers.append({"input": b.scalars(times), "output": writer(values), "interpolation": interp})
        channels.append(pointer_channel(i, pointer))
    return {"name": "pointers", "samplers": samplers, "channels": channels}


# --- animation_pointer.gltf: KHR_animation_pointer channels on a node's translation, a
# perspective camera's yfov (CUBICSPLINE), an orthographic camera's ymag, a spot light's
# intensity, colour and outer cone, an emissive material's strength and factor, and another
# material's base colour and roughness; two pointers that are not read (a normal texture's
# scale and a camera's znear, whose keys run to 3 s).
def animation_pointer():
    b = Buf()
    mesh = triangle_mesh(b)
    keys = [
        ("/nodes/0/translation", [0.0, 2.0], [(0, 0, 0), (4, 0, 0)], b.vec3, "LINEAR"),
        # in-tangent, value, out-tangent per key: at t = 1 (s = 1/2, dt = 2) the spline gives
        # 0.4·½ + 0.2·⅛·2 (key 0's out-tangent) + 0.8·½ + 0.2·(−⅛)·2 (key 1's in-tangent) = 0.6.
        ("/cameras/0/perspective/yfov", [0.0, 2.0], [0.0, 0.4, 0.2, 0.2, 0.8, 0.0], b.scalars, "CUBICSPLINE"),
        ("/cameras/1/orthographic/ymag", [0.0, 1.0], [1.0, 3.0], b.scalars, "LINEAR"),
        ("/extensions/KHR_lights_punctual/lights/0/intensity", [0.0, 1.0], [10.0, 30.0], b.scalars, "LINEAR"),
        ("/extensions/KHR_lights_punctual/lights/0/color", [0.0, 1.0], [(1, 1, 1), (1, 0.5, 0)], b.vec3, "STEP"),
        ("/extensions/KHR_lights_punctual/lights/0/spot/outerConeAngle", [0.0, 2.0], [0.4, 0.8], b.scalars, "LINEAR"),
        ("/materials/0/normalTexture/scale", [0.0, 1.0], [1.0, 0.5], b.scalars, "LINEAR"),
        ("/cameras/0/perspective/znear", [0.0, 3.0], [0.1, 0.2], b.scalars, "LINEAR"),
        # The lamp's emission: strength LINEAR 0 → 4 over 1 s, factor white until 1 s, then green.
        ("/materials/1/extensions/KHR_materials_emissive_strength/emissiveStrength", [0.0, 1.0], [0.0, 4.0], b.scalars, "LINEAR"),
        ("/materials/1/emissiveFactor", [0.0, 1.0], [(1, 1, 1), (0, 1, 0)], b.vec3, "STEP"),
        # The plain material (metallic 1, roughness 1 by default) turns red and smooth over 1 s;
        # its alpha keys (1) are the static alpha.
        ("/materials/0/pbrMetallicRoughness/baseColorFactor", [0.0, 1.0], [(1, 1, 1, 1), (1, 0, 0, 1)], b.vec4, "LINEAR"),
        ("/materials/0/pbrMetallicRoughness/roughnessFactor", [0.0, 1.0], [1.0, 0.0], b.scalars, "LINEAR"),
    ]
    d = doc(
        b,
        scenes=[{"nodes": [0, 1, 2, 3, 4]}],
        nodes=[
            {"name": "mover", "mesh": 0},
            {"name": "zoom node", "camera": 0, "translation": [0, 0, 5]},
            {"name": "plan node", "camera": 1, "translation": [0, 0, 5]},
            # Pointing straight down from 2 units up.
            {"name": "spot node", "translation": [0, 2, 0], "rotation": q_axis((1, 0, 0), -90), "extensions": {"KHR_lights_punctual": {"light": 0}}},
            {"name": "lamp", "mesh": 1, "translation": [0, 0, -1]},
        ],
        meshes=[mesh, {"name": "lamp", "primitives": [dict(mesh["primitives"][0], material=1)]}],
        materials=[
            {"name": "plain"},
            # Emits nothing at t = 0 (strength key 0), though the static strength is 2.
            {"name": "glow", "emissiveFactor": [1.0, 0.5, 0.25], "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 2.0}}},
        ],
        cameras=[
            {"name": "zoom", "type": "perspective", "perspective": {"yfov": 0.3, "znear": 0.1, "aspectRatio": 1.0}},
            {"name": "plan", "type": "orthographic", "orthographic": {"xmag": 1.0, "ymag": 1.0, "znear": 0.0, "zfar": 10.0}},
        ],
        animations=[animated_pointers(b, keys)],
        extensionsUsed=["KHR_lights_punctual", "KHR_animation_pointer", "KHR_materials_emissive_strength"],
        extensions={
            "KHR_lights_punctual": {
                "lights": [{"name": "spot", "type": "spot", "color": [1, 1, 1], "intensity": 10.0, "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.4}}]
            }
        },
    )
    write("animation_pointer.gltf", d)


# --- gpu_instancing.gltf: EXT_mesh_gpu_instancing on a moving node: three instances of a
# triangle (the second turned 90° about Z, the third scaled by 2) and a fourth with a zero
# scale, which is not rendered.
def gpu_instancing():
    b = Buf()
    mesh = triangle_mesh(b)
    attributes = {
        "TRANSLATION": b.vec3([(0, 0, 0), (2, 0, 0), (0, 3, 0), (5, 5, 5)]),
        "ROTATION": b.vec4([(0, 0, 0, 1), q_axis((0, 0, 1), 90), (0, 0, 0, 1), (0, 0, 0, 1)]),
        "SCALE": b.vec3([(1, 1, 1), (1, 1, 1), (2, 2, 2), (0, 0, 0)]),
    }
    sampler = {"input": b.scalars([0.0, 1.0]), "output": b.vec3([(0, 0, -2), (1, 0, -2)])}
    d = doc(
        b,
        nodes=[{"name": "forest", "mesh": 0, "translation": [0, 0, -2], "extensions": {"EXT_mesh_gpu_instancing": {"attributes": attributes}}}],
        meshes=[mesh],
        animations=[{"samplers": [sampler], "channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}}]}],
        extensionsUsed=["EXT_mesh_gpu_instancing"],
    )
    write("gpu_instancing.gltf", d)


# --- node_visibility.gltf: KHR_node_visibility. "hidden" is not visible, and neither is its
# child "shown anyway" (visible true) nor the point light on "hidden bulb"; the camera under
# "hidden" still counts. "plain" (no extension) and "explicit" (visible true) are rendered.
def node_visibility():
    b = Buf()
    mesh = triangle_mesh(b)
    hide = {"KHR_node_visibility": {"visible": False}}
    show = {"KHR_node_visibility": {"visible": True}}
    d = doc(
        b,
        scenes=[{"nodes": [0, 1, 2]}],
        nodes=[
            {"name": "hidden", "mesh": 0, "children": [3, 4, 5], "extensions": hide},
            {"name": "plain", "mesh": 0},
            {"name": "explicit", "mesh": 0, "extensions": show},
            {"name": "shown anyway", "mesh": 0, "extensions": show},
            {"name": "hidden bulb", "extensions": {"KHR_lights_punctual": {"light": 0}}},
            {"name": "camera node", "camera": 0},
        ],
        meshes=[mesh],
        cameras=[{"name": "cam", "type": "perspective", "perspective": {"yfov": 0.5, "znear": 0.1}}],
        extensionsUsed=["KHR_node_visibility", "KHR_lights_punctual"],
        extensions={"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 1.0}]}},
    )
    write("node_visibility.gltf", d)


# --- node_visibility_animated.gltf: KHR_node_visibility animated by KHR_animation_pointer.
# "blinker" is shown, hidden from 1 s, shown again from 2 s (UNSIGNED_BYTE, STEP); its child
# "follower" (no extension) and the point light on its child "lamp" come and go with it; its
# child "late" is hidden until 1.5 s by its own keys, so it is there only from 2 s. "dormant" is
# hidden in the file but its keys show it from 0.5 s; they are floats interpolated LINEARly
# (each is read as a boolean, with one warning each). "always" has no visibility at all. The
# triangles are stacked along Z: blinker at 0, follower 0.1, late 0.2, dormant 0.3, always −1.
def node_visibility_animated():
    b = Buf()
    mesh = triangle_mesh(b)
    keys = [
        ("/nodes/0/extensions/KHR_node_visibility/visible", [0.0, 1.0, 2.0], [1, 0, 1], b.ubytes, "STEP"),
        ("/nodes/2/extensions/KHR_node_visibility/visible", [0.0, 1.5], [0, 1], b.ubytes, "STEP"),
        ("/nodes/4/extensions/KHR_node_visibility/visible", [0.0, 0.5], [0.0, 1.0], b.scalars, "LINEAR"),
    ]
    d = doc(
        b,
        scenes=[{"nodes": [0, 4, 5]}],
        nodes=[
            {"name": "blinker", "mesh": 0, "children": [1, 2, 3], "extensions": {"KHR_node_visibility": {"visible": True}}},
            {"name": "follower", "mesh": 0, "translation": [0, 0, 0.1]},
            {"name": "late", "mesh": 0, "translation": [0, 0, 0.2], "extensions": {"KHR_node_visibility": {"visible": False}}},
            {"name": "lamp", "extensions": {"KHR_lights_punctual": {"light": 0}}},
            {"name": "dormant", "mesh": 0, "translation": [0, 0, 0.3], "extensions": {"KHR_node_visibility": {"visible": False}}},
            {"name": "always", "mesh": 0, "translation": [0, 0, -1]},
        ],
        meshes=[mesh],
        animations=[animated_pointers(b, keys)],
        extensionsUsed=["KHR_node_visibility", "KHR_animation_pointer", "KHR_lights_punctual"],
        extensions={"KHR_lights_punctual": {"lights": [{"name": "bulb", "type": "point", "intensity": 2.0}]}},
    )
    write("node_visibility_animated.gltf", d)


def bad():
    with open(os.path.join(HERE, "bad_json.gltf"), "w") as f:
        f.write('{"asset": {"version": "2.0"}, "nodes": [ {"mesh": 0 ]\n')

    # A buffer file that does not exist.
    b = Buf()
    mesh = triangle_mesh(b)
    d = doc(b, nodes=[{"mesh": 0}], meshes=[mesh])
    d["buffers"][0]["uri"] = "does_not_exist.bin"
    write("bad_missing_bin.gltf", d)

    # A data: URI that holds fewer bytes than byteLength.
    b = Buf()
    mesh = triangle_mesh(b)
    d = doc(b, nodes=[{"mesh": 0}], meshes=[mesh])
    d["buffers"][0]["byteLength"] += 64
    d["buffers"][0]["uri"] = b.uri()
    write("bad_short_buffer.gltf", d)

    # POSITION (accessors[1]) claims 30 vertices; its view holds 3.
    b = Buf()
    mesh = triangle_mesh(b, normals=False)
    d = doc(b, nodes=[{"mesh": 0}], meshes=[mesh])
    d["accessors"][0]["count"] = 30
    write("bad_accessor_past_end.gltf", d)

    # A buffer view that runs past its buffer.
    b = Buf()
    mesh = triangle_mesh(b, normals=False)
    d = doc(b, nodes=[{"mesh": 0}], meshes=[mesh])
    d["bufferViews"][0]["byteLength"] += 1000
    write("bad_view_past_buffer.gltf", d)

    # Index 5 with 3 vertices.
    b = Buf()
    pos = b.vec3(TRI)
    idx = b.indices([0, 1, 5])
    d = doc(b, nodes=[{"mesh": 0}], meshes=[{"primitives": [{"attributes": {"POSITION": pos}, "indices": idx}]}])
    write("bad_index_out_of_range.gltf", d)

    # POSITION refers to an accessor that does not exist (this makes the gltf crate's own
    # validation panic).
    b = Buf()
    mesh = triangle_mesh(b, normals=False)
    mesh["primitives"][0]["attributes"]["POSITION"] = 99
    d = doc(b, nodes=[{"mesh": 0}], meshes=[mesh])
    write("bad_position_index.gltf", d)

    # A NaN in a morph target's displacements.
    b = Buf()
    pos = b.vec3(TRI)
    target = b.acc([(0.0, 0.0, 0.0), (float("nan"), 0.0, 0.0), (0.0, 0.0, 0.0)], "f", 5126, "VEC3", 3)
    prim = {"attributes": {"POSITION": pos}, "targets": [{"POSITION": target}]}
    write("bad_morph_nan.gltf", doc(b, nodes=[{"mesh": 0}], meshes=[{"primitives": [prim], "weights": [0.0]}]))

    # A NaN in the keyframe values.
    write("bad_nan_keyframe.gltf", translated_triangle([0.0, 1.0], [(0, 0, 0), (float("nan"), 0, 0)]))

    # Key times out of order.
    write("bad_unsorted_times.gltf", translated_triangle([0.0, 2.0, 1.0], [(0, 0, 0), (1, 0, 0), (2, 0, 0)]))

    # CUBICSPLINE output with one value per key instead of three.
    write("bad_cubic_count.gltf", translated_triangle([0.0, 1.0], [(0, 0, 0), (1, 0, 0)], "CUBICSPLINE"))

    # A node with two parents.
    d = doc(None, nodes=[{"children": [2]}, {"children": [2]}, {}], scenes=[{"nodes": [0, 1]}])
    write("bad_two_parents.gltf", d)
    # Draco-compressed meshes, required: nothing here can decode them.
    b = Buf()
    d = doc(b, nodes=[{"mesh": 0}], meshes=[{"primitives": [{"attributes": {"POSITION": 0}}]}])
    d["accessors"] = [{"componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}]
    draco = {"bufferView": 0, "attributes": {"POSITION": 0}}
    d["meshes"][0]["primitives"][0]["extensions"] = {"KHR_draco_mesh_compression": draco}
    d["extensionsUsed"] = d["extensionsRequired"] = ["KHR_draco_mesh_compression"]
    write("bad_draco_required.gltf", d)

    # A vertex weighted to joint 5 of a skin with two joints.
    b = Buf()
    pos, nrm, idx = strip(b)
    joints = b.acc([(0, 0, 0, 0)] * 3 + [(5, 0, 0, 0)] + [(1, 0, 0, 0)] * 2, "B", 5121, "VEC4", 4)
    weights = b.vec4([(1.0, 0.0, 0.0, 0.0)] * 6)
    prim = {"attributes": {"POSITION": pos, "JOINTS_0": joints, "WEIGHTS_0": weights}, "indices": idx}
    nodes = [{"mesh": 0, "skin": 0}, {"children": [2]}, {"translation": [0.0, 1.0, 0.0]}]
    write("bad_joint_index.gltf", doc(b, nodes=nodes, scenes=[{"nodes": [0, 1]}], meshes=[{"primitives": [prim]}], skins=[{"joints": [1, 2]}]))

    # A weights channel with three weights per key for a mesh with two morph targets.
    b = Buf()
    pos = b.vec3(TRI)
    lift = b.vec3([(0.0, 0.0, 1.0)] * 3)
    prim = {"attributes": {"POSITION": pos}, "targets": [{"POSITION": lift}, {"POSITION": lift}]}
    sampler = {"input": b.scalars([0.0, 1.0]), "output": b.scalars([0.0] * 6)}
    channel = {"sampler": 0, "target": {"node": 0, "path": "weights"}}
    anim = [{"samplers": [sampler], "channels": [channel]}]
    write("bad_weight_count.gltf", doc(b, nodes=[{"mesh": 0}], meshes=[{"primitives": [prim]}], animations=anim))

    # KHR_animation_pointer: a pointer to a camera that does not exist, and a yfov key of 4 rad.
    cams = [{"type": "perspective", "perspective": {"yfov": 0.5, "znear": 0.1}}]
    for name, pointer, values in [
        ("bad_pointer_target.gltf", "/cameras/3/perspective/yfov", [0.5, 0.6]),
        ("bad_pointer_yfov.gltf", "/cameras/0/perspective/yfov", [0.5, 4.0]),
    ]:
        b = Buf()
        anim = animated_pointers(b, [(pointer, [0.0, 1.0], values, b.scalars, "LINEAR")])
        write(name, doc(b, nodes=[{"camera": 0}], cameras=cams, animations=[anim], extensionsUsed=["KHR_animation_pointer"]))

    # EXT_mesh_gpu_instancing whose TRANSLATION and SCALE disagree on the number of instances.
    b = Buf()
    mesh = triangle_mesh(b)
    attributes = {"TRANSLATION": b.vec3([(0, 0, 0), (1, 0, 0)]), "SCALE": b.vec3([(1, 1, 1)] * 3)}
    d = doc(b, nodes=[{"mesh": 0, "extensions": {"EXT_mesh_gpu_instancing": {"attributes": attributes}}}], meshes=[mesh])
    write("bad_instancing_counts.gltf", d)

    # KHR_node_visibility whose visible is not a boolean.
    b = Buf()
    mesh = triangle_mesh(b)
    d = doc(b, nodes=[{"mesh": 0, "extensions": {"KHR_node_visibility": {"visible": "no"}}}], meshes=[mesh])
    write("bad_visibility.gltf", d)


if __name__ == "__main__":
    interpolation()
    hierarchy()
    modes()
    lights()
    external()
    glb()
    sparse_quantized()
    optional_properties()
    vertex_colors()
    framing()
    normal_map()
    texture_transform()
    cutout()
    blend()
    fading()
    clearcoat()
    sheen()
    diffuse_transmission()
    webp()
    iridescence()
    factor_textures()
    tex_coord_1()
    morph()
    deforming()
    animation_pointer()
    gpu_instancing()
    node_visibility()
    node_visibility_animated()
    bad()
