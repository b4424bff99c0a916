"""The animated Cornell box, defined once as data and written as glTF 2.0.

This module is the single source of truth for the demo and comparison scene: the glTF files under
``scenes/`` are generated from it, and ``scripts/mitsuba_scene.py`` builds the Mitsuba 3 reference
scene from the very same triangles, materials and camera.

Scene (1 unit = 1 m, right-handed, +Y up):

* a box spanning -1..1 on every axis, open towards +Z; white floor, ceiling and back wall, red wall
  at x = -1 and green wall at x = +1 (Mitsuba's ``cornell_box()`` reflectances), every wall
  single-sided with its front face (counter-clockwise winding) towards the interior;
* a rectangular area light 1 cm below the ceiling whose front face points down (-Y);
* a tall white block (a cube without its bottom face, placed by a node transform with rotation and
  non-uniform scale);
* a smooth glass sphere (icosphere, 1280 triangles, per-vertex normals) that moves from left to
  right along an arc over 0..2 s, so its caustic sweeps across the floor;
* a perspective camera at +Z looking down -Z, with a small dolly and yaw over 0..2 s.

Materials map exactly onto simple models: diffuse is pure Lambert (metallic 0, roughness 1,
``KHR_materials_specular.specularFactor`` 0); glass is a closed smooth dielectric (transmission 1,
ior 1.5, volume thickness > 0, roughness 0); the light is a Lambert surface with
``emissiveFactor`` x ``KHR_materials_emissive_strength`` radiance.

Usage::

    python scenes/cornell.py --out scenes/cornell.gltf            # animated
    python scenes/cornell.py --out scenes/cornell_static.gltf --static
"""

from __future__ import annotations

import argparse
import base64
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

# ---------------------------------------------------------------------------------------------
# Scene numbers
# ---------------------------------------------------------------------------------------------

WHITE = (0.885809, 0.698859, 0.666422)
RED = (0.570068, 0.0430135, 0.0443706)
GREEN = (0.105421, 0.37798, 0.076425)

#: Radiance of the light, W / (m^2 sr) per RGB channel (Mitsuba's Cornell box value).
LIGHT_RADIANCE = (18.387, 13.9873, 6.75357)
#: Half extents of the light rectangle along X and Z, and its centre.
LIGHT_HALF_X = 0.23
LIGHT_HALF_Z = 0.19
LIGHT_CENTER = (0.0, 0.99, 0.01)

GLASS_IOR = 1.5
SPHERE_RADIUS = 0.3
SPHERE_SUBDIVISIONS = 3  # 20 * 4**3 = 1280 triangles

#: Tall block: unit cube [-1, 1]^3 placed by this node transform.
BLOCK_TRANSLATION = (-0.33, -0.4, -0.28)
BLOCK_YAW_DEG = 18.25
BLOCK_SCALE = (0.3, 0.6, 0.3)

#: Sphere centre keys (LINEAR), seconds -> metres. An arc from left to right in front of the block.
SPHERE_KEY_TIMES = (0.0, 0.5, 1.0, 1.5, 2.0)
SPHERE_KEY_TRANSLATIONS = (
    (-0.5, -0.55, 0.5),
    (-0.25, -0.45, 0.5),
    (0.0, -0.4, 0.5),
    (0.25, -0.45, 0.5),
    (0.5, -0.55, 0.5),
)

CAMERA_YFOV = 0.686058  # rad, 39.3077 degrees
CAMERA_ASPECT = 1.0
CAMERA_ZNEAR = 0.01
CAMERA_ZFAR = 100.0
#: Camera keys (LINEAR): a small dolly towards the box with a sideways drift and matching yaw.
CAMERA_KEY_TIMES = (0.0, 1.0, 2.0)
CAMERA_KEY_TRANSLATIONS = (
    (0.0, 0.0, 3.9),
    (0.05, 0.0, 3.75),
    (0.1, 0.0, 3.6),
)
CAMERA_KEY_YAW_DEG = (0.0, 0.76, 1.59)  # rotation about +Y; turns the view towards -X

DURATION_S = 2.0


# ---------------------------------------------------------------------------------------------
# Data model
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Material:
    """A material that maps onto one simple model: ``diffuse`` (Lambert) or ``dielectric``."""

    name: str
    kind: str  # "diffuse" or "dielectric"
    base_color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    emissive_factor: tuple[float, float, float] = (0.0, 0.0, 0.0)
    emissive_strength: float = 1.0
    ior: float = 1.5
    thickness: float = 0.0

    @property
    def radiance(self) -> tuple[float, float, float]:
        """Emitted radiance, emissiveFactor times emissive strength."""
        return tuple(float(c) * self.emissive_strength for c in self.emissive_factor)

    @property
    def is_emissive(self) -> bool:
        return any(c > 0.0 for c in self.emissive_factor)


@dataclass
class Track:
    """LINEAR keyframes of one node property (translation xyz or rotation quaternion xyzw)."""

    times: np.ndarray  # (K,) float64 seconds (written as float32)
    values: np.ndarray  # (K, 3) or (K, 4) float64 (written as float32)

    def sample(self, t: float) -> np.ndarray:
        """Value at time ``t`` (clamped outside the key range), as glTF LINEAR defines it."""
        times = self.times.astype(np.float64)
        values = self.values.astype(np.float64)
        if t <= times[0]:
            return values[0]
        if t >= times[-1]:
            return values[-1]
        i = int(np.searchsorted(times, t, side="right")) - 1
        u = (t - times[i]) / (times[i + 1] - times[i])
        if values.shape[1] == 4:
            return _slerp(values[i], values[i + 1], u)
        return (1.0 - u) * values[i] + u * values[i + 1]


@dataclass
class MeshObject:
    """A triangle mesh in object space, its material and its node transform."""

    name: str
    positions: np.ndarray  # (N, 3) float32
    normals: np.ndarray  # (N, 3) float32
    indices: np.ndarray  # (M, 3) uint32, counter-clockwise = front face
    material: Material
    translation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)  # x, y, z, w
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    translation_track: Track | None = None

    def matrix(self, t: float = 0.0) -> np.ndarray:
        """Object-to-world 4x4 matrix (float64) at time ``t``."""
        translation = self.translation_track.sample(t) if self.translation_track else self.translation
        return trs_matrix(translation, self.rotation, self.scale)

    def world_positions(self, t: float = 0.0) -> np.ndarray:
        """Vertex positions in world space at time ``t`` (float64)."""
        m = self.matrix(t)
        return self.positions.astype(np.float64) @ m[:3, :3].T + m[:3, 3]

    def world_normals(self, t: float = 0.0) -> np.ndarray:
        """Unit vertex normals in world space at time ``t`` (inverse transpose, float64)."""
        m = self.matrix(t)
        n = self.normals.astype(np.float64) @ np.linalg.inv(m[:3, :3])
        return n / np.linalg.norm(n, axis=1, keepdims=True)


@dataclass
class Camera:
    """A glTF perspective camera: looks down its local -Z with +Y up."""

    yfov: float
    aspect_ratio: float
    znear: float
    zfar: float
    translation: tuple[float, float, float]
    rotation: tuple[float, float, float, float]
    translation_track: Track | None = None
    rotation_track: Track | None = None

    def pose(self, t: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World-space (origin, forward, up) unit vectors at time ``t``."""
        translation = self.translation_track.sample(t) if self.translation_track else self.translation
        rotation = self.rotation_track.sample(t) if self.rotation_track else self.rotation
        r = quat_to_matrix(rotation)
        return np.asarray(translation, np.float64), r @ np.array([0.0, 0.0, -1.0]), r @ np.array([0.0, 1.0, 0.0])


@dataclass
class Scene:
    materials: list[Material]
    objects: list[MeshObject]
    camera: Camera
    duration_s: float
    static: bool
    extras: dict = field(default_factory=dict)


# ---------------------------------------------------------------------------------------------
# Math helpers
# ---------------------------------------------------------------------------------------------


def quat_axis_angle(axis, angle_rad: float) -> tuple[float, float, float, float]:
    """Unit quaternion (x, y, z, w) for a rotation of ``angle_rad`` about ``axis``."""
    a = np.asarray(axis, np.float64)
    a = a / np.linalg.norm(a)
    s = math.sin(0.5 * angle_rad)
    return (float(a[0] * s), float(a[1] * s), float(a[2] * s), math.cos(0.5 * angle_rad))


def quat_to_matrix(q) -> np.ndarray:
    x, y, z, w = (float(c) for c in q)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def trs_matrix(translation, rotation, scale) -> np.ndarray:
    """glTF node matrix T * R * S (float64)."""
    m = np.eye(4)
    m[:3, :3] = quat_to_matrix(rotation) @ np.diag(np.asarray(scale, np.float64))
    m[:3, 3] = np.asarray(translation, np.float64)
    return m


def _slerp(q0: np.ndarray, q1: np.ndarray, u: float) -> np.ndarray:
    """Shortest-arc spherical interpolation of unit quaternions (x, y, z, w)."""
    d = float(np.dot(q0, q1))
    if d < 0.0:
        q1, d = -q1, -d
    if d > 0.9995:
        q = (1.0 - u) * q0 + u * q1
    else:
        theta = math.acos(d)
        q = (math.sin((1.0 - u) * theta) * q0 + math.sin(u * theta) * q1) / math.sin(theta)
    return q / np.linalg.norm(q)


# ---------------------------------------------------------------------------------------------
# Geometry
# ---------------------------------------------------------------------------------------------


def quad(center, u, v) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rectangle ``center ± u ± v`` whose front face (CCW winding) points along cross(u, v)."""
    c, u, v = (np.asarray(a, np.float64) for a in (center, u, v))
    positions = np.array([c - u - v, c + u - v, c + u + v, c - u + v])
    n = np.cross(u, v)
    n /= np.linalg.norm(n)
    normals = np.tile(n, (4, 1))
    indices = np.array([[0, 1, 2], [0, 2, 3]], np.uint32)
    return positions.astype(np.float32), normals.astype(np.float32), indices


def merge(parts) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Concatenate (positions, normals, indices) parts into one mesh."""
    positions, normals, indices, offset = [], [], [], 0
    for p, n, i in parts:
        positions.append(p)
        normals.append(n)
        indices.append(i + offset)
        offset += len(p)
    return (
        np.concatenate(positions).astype(np.float32),
        np.concatenate(normals).astype(np.float32),
        np.concatenate(indices).astype(np.uint32),
    )


def open_cube() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit cube [-1, 1]^3 with outward front faces, without its bottom (-Y) face."""
    x, y, z = np.eye(3)
    return merge(
        [
            quad(+x, y, z),  # +X
            quad(-x, z, y),  # -X
            quad(+y, z, x),  # +Y (top)
            quad(+z, x, y),  # +Z
            quad(-z, y, x),  # -Z
        ]
    )


def _midpoint(points: list, midpoints: dict, a: int, b: int) -> int:
    """Index of the (cached) unit-sphere midpoint of edge (a, b), appending it to ``points``."""
    key = (min(a, b), max(a, b))
    if key not in midpoints:
        m = points[a] + points[b]
        points.append(m / np.linalg.norm(m))
        midpoints[key] = len(points) - 1
    return midpoints[key]


def icosphere(subdivisions: int, radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Icosphere centred at the origin with outward CCW winding and exact unit vertex normals."""
    t = (1.0 + math.sqrt(5.0)) / 2.0
    verts = [
        (-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0),
        (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
        (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1),
    ]  # fmt: skip
    faces = [
        (0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11),
        (1, 5, 9), (5, 11, 4), (11, 10, 2), (10, 7, 6), (7, 1, 8),
        (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9),
        (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1),
    ]  # fmt: skip
    points = [np.asarray(v, np.float64) / np.linalg.norm(v) for v in verts]
    for _ in range(subdivisions):
        midpoints: dict[tuple[int, int], int] = {}
        new_faces = []
        for a, b, c in faces:
            ab, bc, ca = (_midpoint(points, midpoints, i, j) for i, j in ((a, b), (b, c), (c, a)))
            new_faces += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = new_faces
    unit = np.array(points)
    indices = np.array(faces, np.uint32)
    # Every face must wind counter-clockwise seen from outside.
    p = unit[indices]
    outward = np.einsum("ij,ij->i", np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), p.sum(axis=1))
    assert np.all(outward > 0.0), "icosphere winding is not outward"
    return (radius * unit).astype(np.float32), unit.astype(np.float32), indices


# ---------------------------------------------------------------------------------------------
# The scene
# ---------------------------------------------------------------------------------------------


def _check_winding(obj: MeshObject) -> None:
    """Every face's winding normal must agree with its vertex normals (front face = CCW)."""
    p = obj.positions.astype(np.float64)[obj.indices]
    face_n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    vert_n = obj.normals.astype(np.float64)[obj.indices].sum(axis=1)
    assert np.all(np.einsum("ij,ij->i", face_n, vert_n) > 0.0), f"{obj.name}: winding disagrees with normals"


def diffuse(name: str, color) -> Material:
    return Material(name=name, kind="diffuse", base_color=tuple(color))


def build_scene(static: bool = False) -> Scene:
    """The Cornell box; with ``static`` every animated property is frozen at t = 0."""
    white, red, green = diffuse("white", WHITE), diffuse("red", RED), diffuse("green", GREEN)
    strength = max(LIGHT_RADIANCE)
    light_mat = Material(
        name="light",
        kind="diffuse",
        base_color=WHITE,
        emissive_factor=tuple(c / strength for c in LIGHT_RADIANCE),
        emissive_strength=strength,
    )
    glass = Material(
        name="glass", kind="dielectric", base_color=(1.0, 1.0, 1.0), ior=GLASS_IOR, thickness=2.0 * SPHERE_RADIUS
    )

    x, y, z = np.eye(3)
    objects = [
        MeshObject("floor", *quad(-y, z, x), white),
        MeshObject("ceiling", *quad(+y, x, z), white),
        MeshObject("back_wall", *quad(-z, x, y), white),
        MeshObject("red_wall", *quad(-x, y, z), red),
        MeshObject("green_wall", *quad(+x, z, y), green),
        MeshObject("light", *quad(LIGHT_CENTER, LIGHT_HALF_X * x, LIGHT_HALF_Z * z), light_mat),
        MeshObject(
            "tall_block",
            *open_cube(),
            white,
            translation=BLOCK_TRANSLATION,
            rotation=quat_axis_angle(y, math.radians(BLOCK_YAW_DEG)),
            scale=BLOCK_SCALE,
        ),
    ]

    sphere_track = Track(np.asarray(SPHERE_KEY_TIMES, np.float64), np.asarray(SPHERE_KEY_TRANSLATIONS, np.float64))
    sphere = MeshObject(
        "glass_sphere",
        *icosphere(SPHERE_SUBDIVISIONS, SPHERE_RADIUS),
        glass,
        translation=tuple(float(c) for c in sphere_track.values[0]),
    )
    if not static:
        sphere.translation_track = sphere_track
    objects.append(sphere)

    cam_t = Track(np.asarray(CAMERA_KEY_TIMES, np.float64), np.asarray(CAMERA_KEY_TRANSLATIONS, np.float64))
    cam_r = Track(
        np.asarray(CAMERA_KEY_TIMES, np.float64),
        np.asarray([quat_axis_angle(y, math.radians(a)) for a in CAMERA_KEY_YAW_DEG], np.float64),
    )
    camera = Camera(
        yfov=CAMERA_YFOV,
        aspect_ratio=CAMERA_ASPECT,
        znear=CAMERA_ZNEAR,
        zfar=CAMERA_ZFAR,
        translation=tuple(float(c) for c in cam_t.values[0]),
        rotation=tuple(float(c) for c in cam_r.values[0]),
    )
    if not static:
        camera.translation_track, camera.rotation_track = cam_t, cam_r

    for obj in objects:
        _check_winding(obj)
    materials = [white, red, green, light_mat, glass]
    return Scene(materials, objects, camera, 0.0 if static else DURATION_S, static)


# ---------------------------------------------------------------------------------------------
# glTF writer
# ---------------------------------------------------------------------------------------------

FLOAT, UINT32 = 5126, 5125
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963


class _BufferBuilder:
    """Packs arrays into one binary buffer with 4-byte aligned buffer views."""

    def __init__(self) -> None:
        self.data = bytearray()
        self.buffer_views: list[dict] = []
        self.accessors: list[dict] = []

    def add(self, array: np.ndarray, accessor_type: str, target: int | None, min_max: bool) -> int:
        component = UINT32 if array.dtype == np.uint32 else FLOAT
        array = np.ascontiguousarray(array, dtype=np.uint32 if component == UINT32 else np.float32)
        while len(self.data) % 4:
            self.data.append(0)
        view = {"buffer": 0, "byteOffset": len(self.data), "byteLength": array.nbytes}
        if target is not None:
            view["target"] = target
        self.data += array.astype(array.dtype.newbyteorder("<")).tobytes()
        self.buffer_views.append(view)
        count = array.size if accessor_type == "SCALAR" else array.shape[0]
        accessor = {
            "bufferView": len(self.buffer_views) - 1,
            "componentType": component,
            "count": int(count),
            "type": accessor_type,
        }
        if min_max:
            flat = array.reshape(accessor["count"], -1)
            cast = int if component == UINT32 else float
            accessor["min"] = [cast(v) for v in flat.min(axis=0)]
            accessor["max"] = [cast(v) for v in flat.max(axis=0)]
        self.accessors.append(accessor)
        return len(self.accessors) - 1


def _material_json(m: Material) -> dict:
    out: dict = {
        "name": m.name,
        "pbrMetallicRoughness": {
            "baseColorFactor": [*map(float, m.base_color), 1.0],
            "metallicFactor": 0.0,
            "roughnessFactor": 1.0 if m.kind == "diffuse" else 0.0,
        },
        "extensions": {},
    }
    if m.kind == "diffuse":
        out["extensions"]["KHR_materials_specular"] = {"specularFactor": 0.0}
    elif m.kind == "dielectric":
        out["extensions"]["KHR_materials_transmission"] = {"transmissionFactor": 1.0}
        out["extensions"]["KHR_materials_ior"] = {"ior": m.ior}
        out["extensions"]["KHR_materials_volume"] = {"thicknessFactor": m.thickness}
    else:
        raise ValueError(f"unknown material kind {m.kind!r}")
    if m.is_emissive:
        out["emissiveFactor"] = [float(c) for c in m.emissive_factor]
        out["extensions"]["KHR_materials_emissive_strength"] = {"emissiveStrength": m.emissive_strength}
    return out


def to_gltf(scene: Scene) -> dict:
    """The scene as a glTF 2.0 document with one embedded (base64) buffer."""
    buf = _BufferBuilder()
    material_index = {m.name: i for i, m in enumerate(scene.materials)}
    meshes, nodes = [], []
    node_index = {}
    for obj in scene.objects:
        pos = buf.add(obj.positions, "VEC3", ARRAY_BUFFER, min_max=True)
        nrm = buf.add(obj.normals, "VEC3", ARRAY_BUFFER, min_max=False)
        idx = buf.add(obj.indices.reshape(-1), "SCALAR", ELEMENT_ARRAY_BUFFER, min_max=False)
        meshes.append(
            {
                "name": obj.name,
                "primitives": [
                    {
                        "attributes": {"POSITION": pos, "NORMAL": nrm},
                        "indices": idx,
                        "material": material_index[obj.material.name],
                        "mode": 4,
                    }
                ],
            }
        )
        node: dict = {"name": obj.name, "mesh": len(meshes) - 1}
        if obj.translation != (0.0, 0.0, 0.0):
            node["translation"] = [float(c) for c in obj.translation]
        if obj.rotation != (0.0, 0.0, 0.0, 1.0):
            node["rotation"] = [float(c) for c in obj.rotation]
        if obj.scale != (1.0, 1.0, 1.0):
            node["scale"] = [float(c) for c in obj.scale]
        node_index[obj.name] = len(nodes)
        nodes.append(node)

    cam = scene.camera
    camera_node = {
        "name": "camera",
        "camera": 0,
        "translation": [float(c) for c in cam.translation],
        "rotation": [float(c) for c in cam.rotation],
    }
    node_index["camera"] = len(nodes)
    nodes.append(camera_node)

    samplers, channels = [], []

    def animate(node_name: str, path: str, track: Track | None) -> None:
        if track is None:
            return
        t_acc = buf.add(track.times, "SCALAR", None, min_max=True)
        v_acc = buf.add(track.values, "VEC4" if path == "rotation" else "VEC3", None, min_max=False)
        samplers.append({"input": t_acc, "output": v_acc, "interpolation": "LINEAR"})
        channels.append({"sampler": len(samplers) - 1, "target": {"node": node_index[node_name], "path": path}})

    for obj in scene.objects:
        animate(obj.name, "translation", obj.translation_track)
    animate("camera", "translation", cam.translation_track)
    animate("camera", "rotation", cam.rotation_track)

    used = sorted({ext for m in scene.materials for ext in _material_json(m)["extensions"]})
    doc: dict = {
        "asset": {"version": "2.0", "generator": "pathsweep scenes/cornell.py"},
        "extensionsUsed": used,
        "scene": 0,
        "scenes": [{"name": "cornell_static" if scene.static else "cornell", "nodes": list(range(len(nodes)))}],
        "nodes": nodes,
        "cameras": [
            {
                "name": "camera",
                "type": "perspective",
                "perspective": {
                    "yfov": cam.yfov,
                    "aspectRatio": cam.aspect_ratio,
                    "znear": cam.znear,
                    "zfar": cam.zfar,
                },
            }
        ],
        "meshes": meshes,
        "materials": [_material_json(m) for m in scene.materials],
    }
    if channels:
        doc["animations"] = [{"name": "motion", "samplers": samplers, "channels": channels}]
    doc["accessors"] = buf.accessors
    doc["bufferViews"] = buf.buffer_views
    doc["buffers"] = [
        {
            "byteLength": len(buf.data),
            "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(buf.data)).decode("ascii"),
        }
    ]
    return doc


def write_gltf(path: str | Path, static: bool = False) -> Scene:
    """Build the scene and write it to ``path``; returns the scene that was written."""
    scene = build_scene(static=static)
    text = json.dumps(to_gltf(scene), indent=1)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(text + "\n", encoding="utf-8")
    return scene


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", required=True, help="output .gltf path")
    parser.add_argument("--static", action="store_true", help="no animation (t = 0 pose)")
    args = parser.parse_args(argv)
    scene = write_gltf(args.out, static=args.static)
    tris = sum(len(o.indices) for o in scene.objects)
    print(f"wrote {args.out}: {len(scene.objects)} meshes, {tris} triangles, static={scene.static}")


if __name__ == "__main__":
    main()
