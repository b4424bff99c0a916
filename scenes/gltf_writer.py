"""Small helpers shared by the scene generators: geometry, materials, a glTF 2.0 writer and the command line.

The generators in ``scenes/`` (``room.py``, ``chess.py``, ``basement.py``) describe a scene as data
with these helpers and write it as one ``.gltf`` file with an embedded (base64) buffer
(:func:`run_generator`: ``python scenes/NAME.py --out FILE``). Output is
deterministic: the same script gives the same bytes (arrays are packed in the order they are
added, JSON numbers outside the buffer are rounded to 6 decimals).

Conventions (those of ``docs/conventions.md`` and of pathsweep's glTF importer):

* metres, +Y up, right-handed; glTF cameras look down their local -Z;
* a triangle's front face is counter-clockwise seen from the front; every mesh is checked so that
  its winding agrees with its vertex normals;
* materials map onto single models: ``diffuse`` (pure Lambert: metallic 0, roughness 1,
  ``KHR_materials_specular.specularFactor`` 0), ``glossy`` (metallic-roughness GGX, alpha =
  roughness^2), ``mirror`` (metallic 1, roughness 0, base colour 1), ``glass`` (closed smooth
  dielectric: transmission 1, ior, volume thickness > 0) and ``emitter`` (black Lambert with
  radiance ``emissiveFactor x KHR_materials_emissive_strength`` from the front face, or both faces
  when ``double_sided``).

``scenes/cornell.py`` predates this module and keeps its own writer (its output is referenced by
the Mitsuba comparison and must not change).
"""

from __future__ import annotations

import argparse
import base64
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

# ---------------------------------------------------------------------------------------------
# Math
# ---------------------------------------------------------------------------------------------


def normalize(v) -> np.ndarray:
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v)


def quat_axis_angle(axis, angle_rad: float) -> tuple[float, float, float, float]:
    """Unit quaternion (x, y, z, w) for a rotation of ``angle_rad`` about ``axis``."""
    a = normalize(axis)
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


def matrix_to_quat(m) -> tuple[float, float, float, float]:
    """Unit quaternion (x, y, z, w) of a 3x3 rotation matrix (w >= 0)."""
    m = np.asarray(m, np.float64)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0.0:
        s = 2.0 * math.sqrt(1.0 + tr)
        q = ((m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s)
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = (0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s)
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = ((m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = ((m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s)
    q = np.asarray(q) / np.linalg.norm(q)
    if q[3] < 0.0:
        q = -q
    return tuple(float(c) for c in q)


def look_at(eye, target, up=(0.0, 1.0, 0.0)) -> tuple[float, float, float, float]:
    """Rotation of a glTF camera at ``eye`` looking at ``target`` (its -Z towards the target)."""
    forward = normalize(np.asarray(target, np.float64) - np.asarray(eye, np.float64))
    right = normalize(np.cross(forward, up))
    true_up = np.cross(right, forward)
    return matrix_to_quat(np.column_stack([right, true_up, -forward]))


def trs_matrix(translation=(0.0, 0.0, 0.0), rotation=(0.0, 0.0, 0.0, 1.0), scale=(1.0, 1.0, 1.0)) -> np.ndarray:
    """glTF node matrix T * R * S (float64, 4x4)."""
    m = np.eye(4)
    m[:3, :3] = quat_to_matrix(rotation) @ np.diag(np.asarray(scale, np.float64))
    m[:3, 3] = np.asarray(translation, np.float64)
    return m


def continuous_quats(quats) -> np.ndarray:
    """Quaternion keys with signs flipped so that consecutive keys lie in one hemisphere."""
    out = [np.asarray(quats[0], np.float64)]
    for q in quats[1:]:
        q = np.asarray(q, np.float64)
        out.append(-q if float(np.dot(out[-1], q)) < 0.0 else q)
    return np.array(out)


# ---------------------------------------------------------------------------------------------
# Geometry: (positions (N, 3) float64, normals (N, 3) float64, indices (M, 3) int64)
# ---------------------------------------------------------------------------------------------


@dataclass
class Geometry:
    positions: np.ndarray
    normals: np.ndarray
    indices: np.ndarray
    #: TEXCOORD_0 per vertex (v down the image, as glTF), or None.
    uvs: np.ndarray | None = None

    @property
    def triangles(self) -> int:
        return int(len(self.indices))

    def transformed(self, matrix) -> Geometry:
        """This geometry under a 4x4 affine ``matrix`` (normals by the inverse transpose)."""
        m = np.asarray(matrix, np.float64)
        p = self.positions @ m[:3, :3].T + m[:3, 3]
        n = self.normals @ np.linalg.inv(m[:3, :3])
        n = n / np.linalg.norm(n, axis=1, keepdims=True)
        idx = self.indices if np.linalg.det(m[:3, :3]) > 0.0 else self.indices[:, ::-1]
        return Geometry(p, n, idx.copy(), self.uvs)

    def moved(self, translation=(0.0, 0.0, 0.0), rotation=(0.0, 0.0, 0.0, 1.0), scale=(1.0, 1.0, 1.0)) -> Geometry:
        return self.transformed(trs_matrix(translation, rotation, scale))

    def flipped(self) -> Geometry:
        """The same surface facing the other way."""
        return Geometry(self.positions.copy(), -self.normals, self.indices[:, ::-1].copy(), self.uvs)

    def check_winding(self, name: str) -> None:
        """Every face's winding normal must agree with its vertex normals (front face = CCW)."""
        p = self.positions[self.indices]
        face_n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        area2 = np.linalg.norm(face_n, axis=1)
        assert np.all(area2 > 1e-12), f"{name}: degenerate triangle"
        vert_n = self.normals[self.indices].sum(axis=1)
        assert np.all(np.einsum("ij,ij->i", face_n, vert_n) > 0.0), f"{name}: winding disagrees with normals"


def merge(parts) -> Geometry:
    """Concatenate geometries into one."""
    parts = list(parts)
    positions, normals, indices, offset = [], [], [], 0
    for g in parts:
        positions.append(g.positions)
        normals.append(g.normals)
        indices.append(g.indices + offset)
        offset += len(g.positions)
    uvs = np.concatenate([g.uvs for g in parts]) if all(g.uvs is not None for g in parts) else None
    return Geometry(np.concatenate(positions), np.concatenate(normals), np.concatenate(indices), uvs)


def quad(center, u, v, with_uvs: bool = False) -> Geometry:
    """Rectangle ``center ± u ± v`` whose front face (CCW winding) points along cross(u, v).

    ``with_uvs``: texture coordinates with u along ``u`` and the image's top row at ``center + v``.
    """
    c, u, v = (np.asarray(a, np.float64) for a in (center, u, v))
    positions = np.array([c - u - v, c + u - v, c + u + v, c - u + v])
    n = normalize(np.cross(u, v))
    uvs = np.array([[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]]) if with_uvs else None
    return Geometry(positions, np.tile(n, (4, 1)), np.array([[0, 1, 2], [0, 2, 3]], np.int64), uvs)


def box(lo, hi, faces: str = "+x-x+y-y+z-z") -> Geometry:
    """Axis-aligned box [lo, hi] with outward front faces; ``faces`` picks which of the six."""
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    c, h = 0.5 * (lo + hi), 0.5 * (hi - lo)
    x, y, z = np.eye(3)
    hx, hy, hz = h[0] * x, h[1] * y, h[2] * z
    table = {
        "+x": quad(c + hx, hy, hz),
        "-x": quad(c - hx, hz, hy),
        "+y": quad(c + hy, hz, hx),
        "-y": quad(c - hy, hx, hz),
        "+z": quad(c + hz, hx, hy),
        "-z": quad(c - hz, hy, hx),
    }
    keys = [faces[i : i + 2] for i in range(0, len(faces), 2)]
    return merge(table[k] for k in keys)


def wall(origin, u_axis, v_axis, extent_u, extent_v, holes=()) -> Geometry:
    """A planar rectangle with rectangular holes, as quads on the grid the hole edges make.

    The wall spans ``origin + s * u_axis + t * v_axis`` for s in ``extent_u`` = (s0, s1), t in
    ``extent_v`` = (t0, t1); each hole is ((s0, s1), (t0, t1)). ``u_axis`` and ``v_axis`` are unit
    vectors; the front face points along cross(u_axis, v_axis).
    """
    o, u, v = (np.asarray(a, np.float64) for a in (origin, u_axis, v_axis))
    ss = sorted({extent_u[0], extent_u[1], *(c for h in holes for c in h[0])})
    ts = sorted({extent_v[0], extent_v[1], *(c for h in holes for c in h[1])})
    parts = []
    for s0, s1 in zip(ss[:-1], ss[1:], strict=True):
        for t0, t1 in zip(ts[:-1], ts[1:], strict=True):
            sm, tm = 0.5 * (s0 + s1), 0.5 * (t0 + t1)
            if any(h[0][0] <= sm <= h[0][1] and h[1][0] <= tm <= h[1][1] for h in holes):
                continue
            parts.append(quad(o + sm * u + tm * v, 0.5 * (s1 - s0) * u, 0.5 * (t1 - t0) * v))
    return merge(parts)


def opening_reveal(origin, u_axis, v_axis, hole, depth: float) -> Geometry:
    """The four inner faces of a rectangular opening through a wall of thickness ``depth``.

    The wall's inner face is the plane through ``origin`` spanned by ``u_axis``, ``v_axis`` (front
    along their cross product, into the room); the opening goes ``depth`` behind it. The faces
    point into the opening.
    """
    o, u, v = (np.asarray(a, np.float64) for a in (origin, u_axis, v_axis))
    n = normalize(np.cross(u, v))
    (s0, s1), (t0, t1) = hole
    back = -0.5 * depth * n
    sm, tm, hs, ht = 0.5 * (s0 + s1), 0.5 * (t0 + t1), 0.5 * (s1 - s0), 0.5 * (t1 - t0)
    d = 0.5 * depth * n
    faces = [
        quad(o + s0 * u + tm * v + back, ht * v, d),  # left side faces +u
        quad(o + s1 * u + tm * v + back, d, ht * v),  # right side faces -u
        quad(o + sm * u + t0 * v + back, d, hs * u),  # sill faces +v
        quad(o + sm * u + t1 * v + back, hs * u, d),  # lintel faces -v
    ]
    return merge(faces)


def disc(center, normal, radius: float, segments: int = 24) -> Geometry:
    """A flat disc (triangle fan around its centre) whose front face points along ``normal``."""
    c, n = np.asarray(center, np.float64), normalize(normal)
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    a = normalize(np.cross(helper, n))
    b = np.cross(n, a)  # (a, b, n) right-handed: CCW around n
    ang = 2.0 * np.pi * np.arange(segments) / segments
    ring = c + radius * (np.cos(ang)[:, None] * a + np.sin(ang)[:, None] * b)
    positions = np.vstack([c, ring])
    idx = np.array([[0, 1 + i, 1 + (i + 1) % segments] for i in range(segments)], np.int64)
    return Geometry(positions, np.tile(n, (segments + 1, 1)), idx)


def lathe(profile, segments: int = 24, crease_deg: float = 40.0) -> Geometry:
    """Surface of revolution about +Y of a profile [(r, y), ...] listed from bottom to top.

    The outside (front) is to the right of the profile's direction of travel in the (r, y)
    half-plane, i.e. away from the axis for a profile going up at r > 0. Points with r = 0 close
    the surface on the axis (a triangle fan). Vertex normals are smooth around the axis and
    across profile points whose turn is at most ``crease_deg``; sharper corners stay creased.
    """
    prof = np.asarray(profile, np.float64)
    seg_dir = prof[1:] - prof[:-1]
    seg_n = np.column_stack([seg_dir[:, 1], -seg_dir[:, 0]])
    seg_n /= np.linalg.norm(seg_n, axis=1, keepdims=True)
    # A turn of exactly crease_deg (the 40-degree steps of a 4-segment arc) must not be decided by
    # the last bit of np.linalg.norm, which differs between CPUs' vector paths: it is smooth.
    cos_crease = math.cos(math.radians(crease_deg)) - 1e-9
    ang = 2.0 * np.pi * np.arange(segments) / segments
    cos_a, sin_a = np.cos(ang), np.sin(ang)
    positions, normals, indices = [], [], []
    count = 0
    for s in range(len(prof) - 1):
        ends = []
        for k, i in ((0, s), (1, s + 1)):
            n = seg_n[s]
            other = s - 1 if k == 0 else s + 1
            if 0 <= other < len(seg_n) and float(np.dot(seg_n[other], n)) >= cos_crease:
                n = normalize(n + seg_n[other])
            ends.append((prof[i], n))
        rings = []
        for (r, y), (nr, ny) in ends:
            if r == 0.0:
                rings.append([count])
                positions.append([0.0, y, 0.0])
                normals.append([0.0, 1.0 if ny >= 0.0 else -1.0, 0.0])
                count += 1
            else:
                ids = list(range(count, count + segments))
                positions += [[r * c, y, r * sn] for c, sn in zip(cos_a, sin_a, strict=True)]
                normals += [[nr * c, ny, nr * sn] for c, sn in zip(cos_a, sin_a, strict=True)]
                count += segments
                rings.append(ids)
        lo, hi = rings
        for j in range(segments):
            j1 = (j + 1) % segments
            if len(lo) == 1 and len(hi) == 1:
                raise ValueError("profile segment on the axis")
            if len(lo) == 1:
                indices.append([lo[0], hi[j], hi[j1]])
            elif len(hi) == 1:
                indices.append([lo[j], hi[0], lo[j1]])
            else:
                indices.append([lo[j], hi[j1], lo[j1]])
                indices.append([lo[j], hi[j], hi[j1]])
    n = np.asarray(normals, np.float64)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return Geometry(np.asarray(positions, np.float64), n, np.asarray(indices, np.int64))


def cylinder(radius: float, y0: float, y1: float, segments: int = 24) -> Geometry:
    """Closed cylinder about +Y from ``y0`` to ``y1`` (flat caps, creased edges)."""
    return lathe([(0.0, y0), (radius, y0), (radius, y1), (0.0, y1)], segments)


def uv_sphere(radius: float, rings: int = 12, segments: int = 24) -> Geometry:
    """Sphere at the origin (lathe of a semicircle, smooth normals)."""
    th = np.linspace(-0.5 * np.pi, 0.5 * np.pi, rings + 1)
    profile = [(0.0 if i in (0, rings) else radius * math.cos(t), radius * math.sin(t)) for i, t in enumerate(th)]
    return lathe(profile, segments, crease_deg=90.0)


# ---------------------------------------------------------------------------------------------
# Materials
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Material:
    name: str
    kind: str  # diffuse | glossy | mirror | glass | emitter
    base_color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    metallic: float = 0.0
    roughness: float = 1.0
    ior: float = 1.5
    thickness: float = 0.0
    radiance: tuple[float, float, float] = (0.0, 0.0, 0.0)
    double_sided: bool = False
    #: glass: KHR_materials_volume attenuation (Beer's law inside), None for clear glass.
    attenuation: tuple[tuple[float, float, float], float] | None = None
    #: diffuse, glossy: a PNG image (bytes) as baseColorTexture, read through TEXCOORD_0.
    base_color_png: bytes | None = None
    #: glossy: a PNG image as metallicRoughnessTexture (G roughness, B metallic, linear).
    metallic_roughness_png: bytes | None = None
    #: emitter: a PNG image (sRGB) as emissiveTexture, times the radiance.
    emissive_png: bytes | None = None
    #: glossy: KHR_materials_specular's factors (written when not 1 and white) and the ior
    #: (KHR_materials_ior, written when not 1.5).
    specular: float = 1.0
    specular_color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    #: glossy: KHR_materials_specular's specularTexture (a PNG whose alpha is the weight) and
    #: specularColorTexture (an sRGB PNG).
    specular_png: bytes | None = None
    specular_color_png: bytes | None = None
    #: diffuse, glossy: a PNG image (linear) as normalTexture, and its scale.
    normal_png: bytes | None = None
    normal_scale: float = 1.0
    #: the texture's wrap mode (glTF sampler wrapS = wrapT).
    wrap: int = 10497
    #: KHR_texture_transform of the base colour texture: (offset (u, v), rotation (rad), scale (u, v)).
    texture_transform: tuple[tuple[float, float], float, tuple[float, float]] | None = None

    def to_json(self) -> dict:
        pbr = {"baseColorFactor": [*(_r(c) for c in self.base_color), 1.0]}
        ext: dict = {}
        if self.kind in ("diffuse", "emitter"):
            pbr.update(metallicFactor=0.0, roughnessFactor=1.0)
            ext["KHR_materials_specular"] = {"specularFactor": 0.0}
        elif self.kind == "glossy":
            assert 0.0 < self.roughness <= 1.0, self.name
            pbr.update(metallicFactor=_r(self.metallic), roughnessFactor=_r(self.roughness))
            if self.specular != 1.0 or self.specular_color != (1.0, 1.0, 1.0):
                ext["KHR_materials_specular"] = {
                    "specularFactor": _r(self.specular),
                    "specularColorFactor": [_r(c) for c in self.specular_color],
                }
            if self.ior != 1.5:
                ext["KHR_materials_ior"] = {"ior": _r(self.ior)}
        elif self.kind == "mirror":
            pbr.update(baseColorFactor=[1.0, 1.0, 1.0, 1.0], metallicFactor=1.0, roughnessFactor=0.0)
        elif self.kind == "glass":  # a closed solid with a thickness, a thin wall without
            assert self.thickness > 0.0 or self.attenuation is None, self.name
            pbr.update(metallicFactor=0.0, roughnessFactor=_r(self.roughness))
            ext["KHR_materials_transmission"] = {"transmissionFactor": 1.0}
            ext["KHR_materials_ior"] = {"ior": _r(self.ior)}
            if self.thickness > 0.0:
                ext["KHR_materials_volume"] = {"thicknessFactor": _r(self.thickness)}
            if self.attenuation is not None:
                colour, distance = self.attenuation
                ext["KHR_materials_volume"].update(
                    attenuationColor=[_r(c) for c in colour], attenuationDistance=_r(distance)
                )
        else:
            raise ValueError(f"unknown material kind {self.kind!r}")
        out: dict = {"name": self.name, "pbrMetallicRoughness": pbr}
        if self.kind == "emitter":
            strength = max(self.radiance)
            assert strength > 0.0, self.name
            out["emissiveFactor"] = [float(c) / strength for c in self.radiance]  # exact: factor x strength = radiance
            ext["KHR_materials_emissive_strength"] = {"emissiveStrength": _r(strength)}
        if self.double_sided:
            out["doubleSided"] = True
        if ext:
            out["extensions"] = ext
        return out


def diffuse(name: str, color) -> Material:
    return Material(name, "diffuse", base_color=tuple(float(c) for c in color))


def glossy(name: str, color, roughness: float, metallic: float = 0.0) -> Material:
    return Material(name, "glossy", base_color=tuple(float(c) for c in color), metallic=metallic, roughness=roughness)


def mirror(name: str) -> Material:
    return Material(name, "mirror", metallic=1.0, roughness=0.0)


def glass(name: str, ior: float, thickness: float, roughness: float = 0.0, attenuation=None) -> Material:
    """Closed glass; ``attenuation`` = (colour, distance) of KHR_materials_volume, or None."""
    return Material(name, "glass", roughness=roughness, ior=ior, thickness=thickness, attenuation=attenuation)


def textured(name: str, png: bytes, wrap: int = 10497, transform=None) -> Material:
    """Pure Lambert whose base colour is the sRGB ``png`` image (TEXCOORD_0, linear filtering).

    ``transform``: a KHR_texture_transform (offset (u, v), rotation in radians, scale (u, v)).
    """
    return Material(name, "diffuse", base_color_png=png, wrap=wrap, texture_transform=transform)


def emitter(name: str, radiance, double_sided: bool = False, texture_png: bytes | None = None) -> Material:
    """Black Lambert surface emitting ``radiance`` (W sr^-1 m^-2 per channel), times the sRGB
    ``texture_png`` (emissiveTexture, TEXCOORD_0) when given."""
    return Material(
        name, "emitter", base_color=(0.0, 0.0, 0.0), radiance=tuple(float(c) for c in radiance),
        double_sided=double_sided, emissive_png=texture_png,
    )  # fmt: skip


# ---------------------------------------------------------------------------------------------
# glTF document
# ---------------------------------------------------------------------------------------------

FLOAT, UINT32 = 5126, 5125
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963


def _r(x: float) -> float:
    """A JSON number: rounded to 6 decimals, no negative zero."""
    v = round(float(x), 6)
    return 0.0 if v == 0.0 else v


@dataclass
class Track:
    """LINEAR keys of one node property: translation/scale (K, 3) or rotation xyzw (K, 4)."""

    times: tuple
    values: tuple


class Document:
    """Collects materials, meshes, nodes, a camera, lights and animation; writes glTF 2.0."""

    def __init__(self, name: str, generator: str) -> None:
        self.name = name
        self.generator = generator
        self.data = bytearray()
        self.buffer_views: list[dict] = []
        self.accessors: list[dict] = []
        self.materials: list[Material] = []
        self.meshes: list[dict] = []
        self.nodes: list[dict] = []
        self.cameras: list[dict] = []
        self.lights: list[dict] = []
        self.samplers: list[dict] = []
        self.channels: list[dict] = []
        self._geometry: dict[str, tuple[int, int, int, int]] = {}
        self._uvs: dict[str, int] = {}
        self._mesh: dict[tuple[str, str], int] = {}
        self.triangles = 0  # rendered triangles (instances counted)
        self.emitters: list[str] = []

    # -- buffer ---------------------------------------------------------------------------

    def _accessor(self, array: np.ndarray, accessor_type: str, target: int | None, min_max: bool) -> int:
        component = UINT32 if array.dtype.kind in "iu" else FLOAT
        array = np.ascontiguousarray(array, dtype="<u4" if component == UINT32 else "<f4")
        while len(self.data) % 4:
            self.data.append(0)
        view = {"buffer": 0, "byteOffset": len(self.data), "byteLength": array.nbytes}
        if target is not None:
            view["target"] = target
        self.data += array.tobytes()
        self.buffer_views.append(view)
        count = array.size if accessor_type == "SCALAR" else array.shape[0]
        acc = {"bufferView": len(self.buffer_views) - 1, "componentType": component, "count": int(count)}
        acc["type"] = accessor_type
        if min_max:
            flat = array.reshape(int(count), -1)
            cast = int if component == UINT32 else float
            acc["min"] = [cast(v) for v in flat.min(axis=0)]
            acc["max"] = [cast(v) for v in flat.max(axis=0)]
        self.accessors.append(acc)
        return len(self.accessors) - 1

    # -- content --------------------------------------------------------------------------

    def material(self, m: Material) -> int:
        for i, other in enumerate(self.materials):
            if other.name == m.name:
                assert other == m, f"two materials named {m.name!r}"
                return i
        self.materials.append(m)
        return len(self.materials) - 1

    def geometry(self, key: str, g: Geometry) -> str:
        """Store ``g`` in the buffer once under ``key`` (meshes with any material can share it)."""
        if key not in self._geometry:
            g.check_winding(key)
            pos = self._accessor(g.positions, "VEC3", ARRAY_BUFFER, True)
            nrm = self._accessor(g.normals, "VEC3", ARRAY_BUFFER, False)
            idx = self._accessor(g.indices.reshape(-1), "SCALAR", ELEMENT_ARRAY_BUFFER, False)
            self._geometry[key] = (pos, nrm, idx, g.triangles)
            if g.uvs is not None:
                self._uvs[key] = self._accessor(g.uvs, "VEC2", ARRAY_BUFFER, False)
        return key

    def _mesh_index(self, geometry_key: str, material: Material) -> int:
        key = (geometry_key, material.name)
        if key not in self._mesh:
            pos, nrm, idx, _ = self._geometry[geometry_key]
            prim = {"attributes": {"POSITION": pos, "NORMAL": nrm}, "indices": idx}
            if geometry_key in self._uvs:
                prim["attributes"]["TEXCOORD_0"] = self._uvs[geometry_key]
            m = material
            pngs = (m.base_color_png, m.metallic_roughness_png, m.emissive_png, m.normal_png, m.specular_png,
                    m.specular_color_png)  # fmt: skip
            textured = any(png is not None for png in pngs)
            assert not textured or geometry_key in self._uvs, f"{geometry_key}: no uvs"
            prim.update(material=self.material(material), mode=4)
            name = geometry_key if geometry_key == material.name else f"{geometry_key}:{material.name}"
            self.meshes.append({"name": name, "primitives": [prim]})
            self._mesh[key] = len(self.meshes) - 1
        return self._mesh[key]

    def _node(self, name: str, translation, rotation, scale) -> dict:
        node: dict = {"name": name}
        if translation is not None and tuple(translation) != (0.0, 0.0, 0.0):
            node["translation"] = [_r(c) for c in translation]
        if rotation is not None and tuple(rotation) != (0.0, 0.0, 0.0, 1.0):
            node["rotation"] = [_r(c) for c in rotation]
        if scale is not None and tuple(scale) != (1.0, 1.0, 1.0):
            node["scale"] = [_r(c) for c in scale]
        return node

    def instance(
        self,
        name: str,
        geometry_key: str,
        material: Material,
        translation=None,
        rotation=None,
        scale=None,
        translation_track: Track | None = None,
        rotation_track: Track | None = None,
    ) -> int:
        """A node drawing stored geometry with ``material``; returns the node index."""
        node = self._node(name, translation, rotation, scale)
        node["mesh"] = self._mesh_index(geometry_key, material)
        self.nodes.append(node)
        i = len(self.nodes) - 1
        self.triangles += self._geometry[geometry_key][3]
        if material.kind == "emitter":
            self.emitters.append(name)
        self._animate(i, "translation", translation_track)
        self._animate(i, "rotation", rotation_track)
        return i

    def static(self, name: str, g: Geometry, material: Material) -> int:
        """World-space geometry with its own mesh and an identity node."""
        return self.instance(name, self.geometry(name, g), material)

    def camera(
        self,
        name: str,
        yfov: float,
        translation,
        rotation,
        aspect_ratio: float = 1.0,
        znear: float = 0.01,
        zfar: float = 100.0,
        translation_track: Track | None = None,
        rotation_track: Track | None = None,
    ) -> int:
        persp = {"yfov": _r(yfov), "aspectRatio": _r(aspect_ratio), "znear": _r(znear), "zfar": _r(zfar)}
        self.cameras.append({"name": name, "type": "perspective", "perspective": persp})
        node = self._node(name, translation, rotation, None)
        node["camera"] = len(self.cameras) - 1
        self.nodes.append(node)
        i = len(self.nodes) - 1
        self._animate(i, "translation", translation_track)
        self._animate(i, "rotation", rotation_track)
        return i

    def light(self, name: str, kind: str, color, intensity: float, translation=None, rotation=None, cone=None) -> int:
        """A KHR_lights_punctual ``point``, ``directional`` or ``spot`` light (down its local -Z) on its
        own node; ``cone``: a spot's (inner, outer) cone angles in radians."""
        assert kind in ("point", "directional", "spot") and (cone is not None) == (kind == "spot"), kind
        light = {"name": name, "type": kind, "color": [_r(c) for c in color], "intensity": _r(intensity)}
        if cone is not None:
            light["spot"] = {"innerConeAngle": _r(cone[0]), "outerConeAngle": _r(cone[1])}
        self.lights.append(light)
        node = self._node(name, translation, rotation, None)
        node["extensions"] = {"KHR_lights_punctual": {"light": len(self.lights) - 1}}
        self.nodes.append(node)
        return len(self.nodes) - 1

    def look_at_camera(self, name: str, yfov: float, times, eyes, targets) -> int:
        """A camera keyed (LINEAR) at ``times``: at ``eyes[k]``, looking at ``targets[k]``."""
        rotations = tuple(look_at(e, t) for e, t in zip(eyes, targets, strict=True))
        return self.camera(
            name, yfov, eyes[0], rotations[0],
            translation_track=Track(tuple(times), tuple(eyes)), rotation_track=Track(tuple(times), rotations),
        )  # fmt: skip

    def _animate(self, node: int, path: str, track: Track | None) -> None:
        if track is None:
            return
        times = np.asarray(track.times, np.float64)
        values = np.asarray(track.values, np.float64)
        if path == "rotation":
            values = continuous_quats(values)
        assert len(times) == len(values) and np.all(np.diff(times) > 0.0)
        t_acc = self._accessor(times, "SCALAR", None, True)
        v_acc = self._accessor(values, "VEC4" if path == "rotation" else "VEC3", None, False)
        self.samplers.append({"input": t_acc, "output": v_acc, "interpolation": "LINEAR"})
        self.channels.append({"sampler": len(self.samplers) - 1, "target": {"node": node, "path": path}})

    # -- output ---------------------------------------------------------------------------

    @property
    def duration(self) -> float:
        ends = [self.accessors[s["input"]]["max"][0] for s in self.samplers]
        return float(max(ends)) if ends else 0.0

    def to_gltf(self) -> dict:
        materials = [m.to_json() for m in self.materials]
        images, textures, samplers = [], [], []

        def texture(png: bytes, wrap: int) -> dict:
            images.append({"uri": "data:image/png;base64," + base64.b64encode(png).decode("ascii")})
            samplers.append({"magFilter": 9729, "minFilter": 9729, "wrapS": wrap, "wrapT": wrap})
            textures.append({"source": len(images) - 1, "sampler": len(samplers) - 1})
            return {"index": len(textures) - 1}

        for m, out in zip(self.materials, materials, strict=True):
            if m.emissive_png is not None:
                out["emissiveTexture"] = texture(m.emissive_png, m.wrap)
            if m.metallic_roughness_png is not None:
                out["pbrMetallicRoughness"]["metallicRoughnessTexture"] = texture(m.metallic_roughness_png, m.wrap)
            for png, key in ((m.specular_png, "specularTexture"), (m.specular_color_png, "specularColorTexture")):
                if png is not None:
                    specular = out.setdefault("extensions", {}).setdefault("KHR_materials_specular", {})
                    specular[key] = texture(png, m.wrap)
            if m.normal_png is not None:
                out["normalTexture"] = texture(m.normal_png, m.wrap)
                if m.normal_scale != 1.0:
                    out["normalTexture"]["scale"] = _r(m.normal_scale)
            if m.base_color_png is not None:
                info = texture(m.base_color_png, m.wrap)
                if m.texture_transform is not None:
                    offset, rotation, scale = m.texture_transform
                    transform = {
                        "offset": [_r(c) for c in offset],
                        "rotation": _r(rotation),
                        "scale": [_r(c) for c in scale],
                    }
                    info["extensions"] = {"KHR_texture_transform": transform}
                out["pbrMetallicRoughness"]["baseColorTexture"] = info
        used = sorted(
            {e for m in materials for e in m.get("extensions", {})}
            | ({"KHR_lights_punctual"} if self.lights else set())
            | ({"KHR_texture_transform"} if any(m.texture_transform for m in self.materials) else set())
        )
        doc: dict = {
            "asset": {"version": "2.0", "generator": self.generator},
            "extensionsUsed": used,
            "scene": 0,
            "scenes": [{"name": self.name, "nodes": list(range(len(self.nodes)))}],
            "nodes": self.nodes,
            "cameras": self.cameras,
            "meshes": self.meshes,
            "materials": materials,
        }
        if not used:
            del doc["extensionsUsed"]
        if self.lights:
            doc["extensions"] = {"KHR_lights_punctual": {"lights": self.lights}}
        if images:
            doc.update(images=images, samplers=samplers, textures=textures)
        if self.channels:
            doc["animations"] = [{"name": "motion", "samplers": self.samplers, "channels": self.channels}]
        doc["accessors"] = self.accessors
        doc["bufferViews"] = self.buffer_views
        blob = bytes(self.data)
        uri = "data:application/octet-stream;base64," + base64.b64encode(blob).decode("ascii")
        doc["buffers"] = [{"byteLength": len(blob), "uri": uri}]
        return doc

    def write(self, path: str | Path) -> None:
        text = json.dumps(self.to_gltf(), indent=1)
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text(text + "\n", encoding="utf-8")

    def summary(self, path) -> str:
        return (
            f"wrote {path}: {len(self.nodes)} nodes, {len(self.meshes)} meshes, {self.triangles} triangles, "
            f"{len(self.emitters)} emissive nodes, {len(self.channels)} channels, {self.duration:g} s"
        )


# ---------------------------------------------------------------------------------------------
# Daylight through an opening
# ---------------------------------------------------------------------------------------------

#: The sun disc of the daylight scenes: how far it is from the opening, and its angular radius.
SUN_DISTANCE = 40.0
SUN_ANGULAR_RADIUS = math.radians(0.7)


def sky_and_sun(
    origin,
    u_axis,
    v_axis,
    opening,
    thickness: float,
    sky_gap: float,
    sky_extent,
    sun_direction,
    sun_distance: float,
    sun_angular_radius: float,
    margin: float = 0.25,
) -> tuple[Geometry, Geometry]:
    """An emissive sky quad outside a wall opening, with a hole that lets a sun disc shine in.

    The wall's inner face is the plane through ``origin`` spanned by the unit vectors ``u_axis``,
    ``v_axis``; its front, cross(u_axis, v_axis), faces into the room, and the wall is
    ``thickness`` thick. ``opening`` = ((s0, s1), (t0, t1)) in those axes. The sky is a one-sided
    quad ``sky_gap`` behind the outer face, facing the room, spanning ``sky_extent`` = ((s0, s1),
    (t0, t1)). The sun is a disc ``sun_distance`` away from the opening against
    ``sun_direction`` (the direction sunlight travels, into the room), of angular radius
    ``sun_angular_radius`` (rad), facing along ``sun_direction``. Since an opaque sky quad would
    block it, the quad has a hole where the sunlit lines through the opening cross it: the
    opening's inner and outer outlines projected along the sun direction, plus ``margin``.
    Returns (sky geometry, sun geometry).
    """
    o, u, v = (np.asarray(a, np.float64) for a in (origin, u_axis, v_axis))
    n = normalize(np.cross(u, v))
    d = normalize(sun_direction)
    dn = float(np.dot(d, n))
    assert dn > 0.0, "the sun must shine into the room"
    sky_level = -(thickness + sky_gap)  # along n, relative to the inner face
    (s0, s1), (t0, t1) = opening
    ss, ts = [], []
    for depth in (0.0, -thickness):
        for s in (s0, s1):
            for t in (t0, t1):
                p = o + s * u + t * v + depth * n
                lam = (depth - sky_level) / dn  # p - lam * d lies on the sky plane
                q = p - lam * d - o
                ss.append(float(np.dot(q, u)))
                ts.append(float(np.dot(q, v)))
    hole = ((min(ss) - margin, max(ss) + margin), (min(ts) - margin, max(ts) + margin))
    (e0, e1), (f0, f1) = sky_extent
    assert e0 < hole[0][0] and hole[0][1] < e1 and f0 < hole[1][0] and hole[1][1] < f1, "sun hole leaves the sky"
    sky = wall(o + sky_level * n, u, v, sky_extent[0], sky_extent[1], holes=[hole])
    centre = o + 0.5 * (s0 + s1) * u + 0.5 * (t0 + t1) * v - thickness * n
    sun = disc(centre - sun_distance * d, d, sun_distance * math.tan(sun_angular_radius), segments=16)
    return sky, sun


def add_sky_and_sun(
    doc: Document,
    origin,
    u_axis,
    v_axis,
    opening,
    thickness: float,
    *,
    sky_extent,
    sky_radiance,
    sun_radiance,
    sun_direction,
    sky_gap: float = 2.0,
    sun_distance: float = SUN_DISTANCE,
    sun_angular_radius: float = SUN_ANGULAR_RADIUS,
) -> None:
    """The sky quad and sun disc of :func:`sky_and_sun` as static emitters "sky" and "sun" of ``doc``."""
    sky, sun = sky_and_sun(
        origin, u_axis, v_axis, opening, thickness, sky_gap=sky_gap, sky_extent=sky_extent,
        sun_direction=sun_direction, sun_distance=sun_distance, sun_angular_radius=sun_angular_radius,
    )  # fmt: skip
    doc.static("sky", sky, emitter("sky", sky_radiance))
    doc.static("sun", sun, emitter("sun", sun_radiance))


# ---------------------------------------------------------------------------------------------
# Command line
# ---------------------------------------------------------------------------------------------


def run_generator(build: Callable[[], Document], doc_string: str, argv: Sequence[str] | None = None) -> None:
    """The command line of a generator, ``python scenes/NAME.py --out FILE``: write ``build()`` to FILE.

    The first paragraph of ``doc_string`` (the script's docstring) is the ``--help`` description.
    """
    parser = argparse.ArgumentParser(description=doc_string.split("\n\n")[0])
    parser.add_argument("--out", required=True, help="output .gltf path")
    args = parser.parse_args(argv)
    doc = build()
    doc.write(args.out)
    print(doc.summary(args.out))
