"""Small scenes that each exercise a few features against Mitsuba 3 (references/features/).

Every scene is an open "studio" (floor, back wall, a red left and a green right wall, 2.4 m
wide, 2 m high) with a camera looking in, and only materials and lights that
``scripts/mitsuba_gltf.py`` maps onto Mitsuba exactly:

* ``metal``: a rough white metal sphere (GGX, roughness 0.25) and a mirror sphere under a
  ceiling area light, in a constant environment (given as ``--environment 0.2,0.25,0.3``);
* ``gltf_model``: the glTF metallic-roughness model itself (a red dielectric at roughness 0.4,
  gold at 0.35, a half-metal at 0.6, a glossy floor at 0.7), which Mitsuba renders through the
  ``gltf_metallic_roughness`` plugin of ``scripts/mitsuba_gltf_bsdf.py``;
* ``gltf_textured``: the same model with textures: a back wall whose base colour is the checker
  and whose roughness and metallic come from a metallicRoughnessTexture (G, B) in patches, a
  floor with roughness stripes;
* ``glass``: a rough glass sphere (roughness 0.2, ior 1.5) and a smooth absorbing one (ior
  1.33, attenuation colour (0.8, 0.45, 0.2) at 0.4 m: Beer's law inside), under the area light;
* ``thin_glass``: smooth thin-walled transmission (KHR_materials_transmission without a
  volume): a tinted pane in front of a ball and a clear bubble, under the ceiling light;
* ``punctual``: a point light and a directional light on diffuse spheres and a box, with the
  box, a sphere and the camera animated (LINEAR): compared at frame 10 (t = 1/3 s at 30 fps);
* ``spot``: two KHR_lights_punctual spot lights (a soft and a nearly hard cone edge) on a
  diffuse ball, the floor and the back wall; Mitsuba renders them through the ``gltf_spot``
  plugin of ``scripts/mitsuba_gltf_spot.py`` (its own spot falls off in another curve);
* ``textured``: a textured back wall (an sRGB PNG with an asymmetric pattern, bilinear), a
  doubleSided panel seen from behind and a one-sided one seen from behind (black), rendered at
  96x64 (the horizontal field of view follows the film);
* ``texture_transform``: the checker repeated on the back wall through a KHR_texture_transform
  (offset, rotation, scale);
* ``emissive_texture``: the only light is a ceiling panel whose emission is the checker
  (emissiveTexture x emissiveFactor x strength), seen and lighting a sphere and the walls;
* ``normal_map``: normal maps (normalTexture) on flat quads: domes on a Lambertian floor and
  ridges (scale 0.7) on a glossy dielectric back wall, under the ceiling light;
* ``specular``: KHR_materials_specular's factors on the glTF model's dielectric layer (a floor at
  specularFactor 0.5, a tinted specularColorFactor, F0 clamped to 1 at ior 3.5, a faint layer at
  ior 1.33), under the ceiling light;
* ``specular_textured``: KHR_materials_specular's textures: a floor whose specularTexture's
  alpha weighs the layer in stripes, a back wall whose specularColorTexture is the checker;
* ``envmap``: a diffuse and a mirror sphere on a floor, lit only by an equirectangular map
  (``features_sky.exr``, written here: a smooth sky with a warm sun patch and a green band)
  turned by 30 degrees (``--environment scenes/features/sky.exr --environment-rotation 30``).

``references/features/README.md`` lists how each reference is rendered.

Usage::

    python scenes/features.py --out-dir scenes/features
"""

from __future__ import annotations

import argparse
import math
import struct
import sys
import zlib
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from gltf_writer import (  # noqa: E402
    Document,
    Material,
    Track,
    box,
    diffuse,
    emitter,
    glass,
    glossy,
    look_at,
    mirror,
    quad,
    quat_axis_angle,
    textured,
    uv_sphere,
)

HALF_WIDTH, HEIGHT, DEPTH = 1.2, 2.0, 1.2
EYE, TARGET, YFOV = (0.0, 1.0, 3.4), (0.0, 0.75, 0.0), math.radians(40.0)


def studio(doc: Document, light: bool = True, floor: Material | None = None, floor_uvs: bool = False) -> None:
    w, h, d = HALF_WIDTH, HEIGHT, DEPTH
    floor_quad = quad((0, 0, 0), (0, 0, d), (w, 0, 0), with_uvs=floor_uvs)
    doc.static("floor", floor_quad, floor or diffuse("floor", (0.7, 0.7, 0.7)))
    doc.static("left", quad((-w, h / 2, 0), (0, h / 2, 0), (0, 0, d)), diffuse("red", (0.63, 0.07, 0.05)))
    doc.static("right", quad((w, h / 2, 0), (0, 0, d), (0, h / 2, 0)), diffuse("green", (0.12, 0.45, 0.09)))
    doc.static("ceiling", quad((0, h, 0), (w, 0, 0), (0, 0, d)), diffuse("white", (0.75, 0.75, 0.75)))
    if light:
        doc.static("light", quad((0, h - 0.01, 0), (0.35, 0, 0), (0, 0, 0.3)), emitter("light", (14.0, 12.0, 9.0)))


def back_wall(doc: Document, material: Material | None = None, with_uvs: bool = False) -> None:
    w, h, d = HALF_WIDTH, HEIGHT, DEPTH
    g = quad((0, h / 2, -d), (w, 0, 0), (0, h / 2, 0), with_uvs=with_uvs)
    doc.static("back", g, material or diffuse("white", (0.75, 0.75, 0.75)))


def camera(doc: Document, track: tuple | None = None) -> None:
    if track is None:
        doc.camera("camera", YFOV, EYE, look_at(EYE, TARGET))
    else:
        times, eyes = track
        doc.look_at_camera("camera", YFOV, times, eyes, [TARGET] * len(eyes))


def sphere(doc: Document, name: str, centre, radius: float, material: Material, **tracks) -> None:
    key = f"sphere{radius:g}"
    doc.geometry(key, uv_sphere(radius, rings=24, segments=48))
    doc.instance(name, key, material, translation=centre, **tracks)


def metal() -> Document:
    doc = Document("metal", "scenes/features.py")
    studio(doc)
    back_wall(doc)
    sphere(doc, "rough", (-0.5, 0.42, -0.2), 0.42, glossy("rough_white_metal", (1, 1, 1), 0.25, metallic=1.0))
    sphere(doc, "mirror", (0.55, 0.35, 0.15), 0.35, mirror("mirror"))
    camera(doc)
    return doc


def gltf_model() -> Document:
    doc = Document("gltf_model", "scenes/features.py")
    studio(doc, floor=glossy("glossy_floor", (0.6, 0.6, 0.55), 0.7))
    back_wall(doc)
    sphere(doc, "plastic", (-0.6, 0.32, -0.1), 0.32, glossy("red_plastic", (0.8, 0.15, 0.08), 0.4))
    sphere(doc, "gold", (0.05, 0.32, -0.35), 0.32, glossy("gold", (1.0, 0.78, 0.34), 0.35, metallic=1.0))
    sphere(doc, "half", (0.6, 0.32, 0.15), 0.32, glossy("half_metal", (0.3, 0.5, 0.9), 0.6, metallic=0.5))
    camera(doc)
    return doc


def metallic_roughness_png(rows) -> bytes:
    """A linear PNG whose texels carry (roughness, metallic) in G and B, as glTF reads them."""
    rgb = np.array([[(0, round(255 * r), round(255 * m)) for r, m in row] for row in rows], np.uint8)
    return png_bytes(rgb)


def gltf_textured() -> Document:
    doc = Document("gltf_textured", "scenes/features.py")
    stripes = metallic_roughness_png([[(0.35, 0.0), (0.8, 0.0), (0.35, 0.0), (0.8, 0.0)]] * 2)
    floor = Material("striped_floor", "glossy", base_color=(0.7, 0.7, 0.65), metallic=1.0, roughness=1.0,
                     metallic_roughness_png=stripes)  # fmt: skip
    studio(doc, floor=floor, floor_uvs=True)
    patches = metallic_roughness_png(
        [[(0.3, 1.0), (0.6, 0.0), (0.9, 1.0), (0.3, 0.0)], [(0.6, 1.0), (0.9, 0.0), (0.3, 1.0), (0.6, 0.0)]]
    )
    wall = Material("checker_glossy", "glossy", base_color=(1.0, 1.0, 1.0), metallic=1.0, roughness=1.0,
                    base_color_png=checker_png(), metallic_roughness_png=patches, wrap=33071)  # fmt: skip
    back_wall(doc, wall, with_uvs=True)
    sphere(doc, "plastic", (0.3, 0.32, -0.2), 0.32, glossy("blue_plastic", (0.1, 0.2, 0.7), 0.3))
    camera(doc)
    return doc


def glass_scene() -> Document:
    doc = Document("glass", "scenes/features.py")
    studio(doc)
    back_wall(doc)
    sphere(doc, "rough", (-0.5, 0.42, -0.1), 0.42, glass("rough_glass", 1.5, 1.0, roughness=0.2))
    amber = glass("amber", 1.33, 1.0, attenuation=((0.8, 0.45, 0.2), 0.4))
    sphere(doc, "amber", (0.55, 0.35, 0.2), 0.35, amber)
    camera(doc)
    return doc


def thin_glass_scene() -> Document:
    doc = Document("thin_glass", "scenes/features.py")
    studio(doc)
    back_wall(doc)
    sphere(doc, "ball", (0.35, 0.3, -0.5), 0.3, diffuse("ball", (0.7, 0.6, 0.3)))
    # A tinted pane in front of the ball and a clear bubble (a closed sphere, but thin-walled:
    # no KHR_materials_volume), both smooth.
    pane = Material("green_pane", "glass", base_color=(0.6, 0.9, 0.7), roughness=0.0, ior=1.5)
    doc.static("pane", quad((0.3, 0.55, -0.05), (0.45, 0.0, 0.1), (0.0, 0.5, 0.0)), pane)
    sphere(doc, "bubble", (-0.45, 0.45, -0.1), 0.42, glass("bubble", 1.33, 0.0))
    camera(doc)
    return doc


def punctual() -> Document:
    doc = Document("punctual", "scenes/features.py")
    studio(doc, light=False)
    back_wall(doc)
    times = (0.0, 0.5, 1.0)
    sphere(
        doc, "ball", (-0.6, 0.3, 0.0), 0.3, diffuse("ball", (0.8, 0.8, 0.3)),
        translation_track=Track(times, ((-0.6, 0.3, 0.0), (-0.2, 0.3, 0.3), (0.3, 0.3, 0.2))),
    )  # fmt: skip
    doc.geometry("cube", box((-0.25, 0.0, -0.25), (0.25, 0.5, 0.25)))
    turns = tuple(quat_axis_angle((0, 1, 0), a) for a in (0.0, 0.6, 1.4))
    doc.instance(
        "cube", "cube", diffuse("cube", (0.3, 0.5, 0.8)), translation=(0.5, 0.0, -0.4), rotation=turns[0],
        rotation_track=Track(times, turns),
    )  # fmt: skip
    doc.light("bulb", "point", (1.0, 0.85, 0.7), 2.5, translation=(0.2, 1.6, 0.6))
    doc.light("sun", "directional", (0.9, 0.95, 1.0), 1.8, rotation=look_at((0, 0, 0), (-0.5, -1.0, -0.6)))
    camera(doc, track=(times, (EYE, (0.3, 1.1, 3.3), (0.5, 1.2, 3.2))))
    return doc


def spot_scene() -> Document:
    doc = Document("spot", "scenes/features.py")
    studio(doc, light=False)
    back_wall(doc)
    sphere(doc, "ball", (-0.3, 0.3, 0.0), 0.3, diffuse("ball", (0.7, 0.7, 0.7)))
    # One spot slanting down onto the floor and the ball (a soft edge from 20 to 35 degrees), one
    # onto the back wall (a nearly hard edge: 24 to 25 degrees).
    for name, colour, intensity, at, target, cone_deg in (
        ("floor_spot", (1.0, 0.9, 0.8), 6.0, (0.6, 1.8, 0.8), (-0.3, 0.0, 0.0), (20.0, 35.0)),
        ("wall_spot", (0.7, 0.8, 1.0), 4.0, (-0.5, 1.2, 0.9), (0.4, 1.1, -1.2), (24.0, 25.0)),
    ):
        cone = tuple(math.radians(a) for a in cone_deg)
        doc.light(name, "spot", colour, intensity, translation=at, rotation=look_at(at, target), cone=cone)
    camera(doc)
    return doc


def png_bytes(rgb: np.ndarray) -> bytes:
    """An 8-bit RGB (or RGBA) PNG of ``rgb`` (H, W, 3 or 4), stored uncompressed so the bytes never
    depend on zlib."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    h, w, channels = rgb.shape
    raw = b"".join(b"\x00" + rgb[y].astype(np.uint8).tobytes() for y in range(h))  # filter 0 per row
    header = struct.pack(">IIBBBBB", w, h, 8, {3: 2, 4: 6}[channels], 0, 0, 0)  # RGB or RGBA
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw, 0)) + chunk(b"IEND", b"")


def checker_png() -> bytes:
    """An 8x8 sRGB checker with a red top-left corner and a blue bottom-right one (orientation)."""
    n = 8
    img = np.zeros((n, n, 3), np.uint8)
    for y in range(n):
        for x in range(n):
            img[y, x] = (230, 230, 230) if (x + y) % 2 == 0 else (40, 40, 40)
    img[:2, :2] = (220, 30, 30)
    img[-2:, -2:] = (30, 60, 220)
    img[0, -1] = (40, 200, 40)
    return png_bytes(img)


def textured_scene() -> Document:
    doc = Document("textured", "scenes/features.py")
    studio(doc)
    back_wall(doc, textured("checker", checker_png(), wrap=33071), with_uvs=True)
    # Two panels facing the back wall, seen from behind by the camera.
    two = Material("two_sided", "diffuse", base_color=(0.8, 0.6, 0.3), double_sided=True)
    doc.static("two_sided", quad((-0.55, 0.45, 0.3), (0.35, 0, 0), (0, -0.45, 0)), two)
    doc.static("one_sided", quad((0.55, 0.45, 0.3), (0.35, 0, 0), (0, -0.45, 0)), diffuse("one_sided", (0.8, 0.6, 0.3)))
    camera(doc)
    return doc


def texture_transform_scene() -> Document:
    doc = Document("texture_transform", "scenes/features.py")
    studio(doc)
    transform = ((0.1, 0.25), 0.4, (2.0, 1.5))
    back_wall(doc, textured("checker_turned", checker_png(), wrap=10497, transform=transform), with_uvs=True)
    camera(doc)
    return doc


def emissive_texture_scene() -> Document:
    doc = Document("emissive_texture", "scenes/features.py")
    studio(doc, light=False)
    back_wall(doc)
    glow = emitter("checker_light", (9.0, 8.0, 7.0), texture_png=checker_png())
    doc.static("panel", quad((0, HEIGHT - 0.01, -0.3), (0.6, 0, 0), (0, 0, 0.45), with_uvs=True), glow)
    sphere(doc, "ball", (0.1, 0.35, 0.0), 0.35, diffuse("ball", (0.7, 0.7, 0.7)))
    camera(doc)
    return doc


def sky_exr(path: Path, width: int = 1024, height: int = 512) -> None:
    """A smooth sky: blue above, brown below, a warm sun patch at u = 0.8, v = 0.3, a green band.

    Smooth in v on purpose: Mitsuba's ``envmap`` puts its first and last rows at the poles
    (row j at v = j / (height - 1)), pathsweep (like Blender) at the texel centres (j + 1/2) /
    height. The two differ by (v - 1/2) rows, which a smooth map at this height makes negligible,
    while the sharp band in u checks the orientation and the rotation.
    """
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "scripts"))
    from exr_io import write_rgb

    u = (np.arange(width) + 0.5) / width
    v = (np.arange(height) + 0.5) / height
    uu, vv = np.meshgrid(u, v)
    up = np.cos(np.pi * vv)[..., None]
    above = np.clip((up + 0.15) / 0.3, 0.0, 1.0)
    above = above * above * (3 - 2 * above)
    sky = above * np.array([0.35, 0.55, 1.0]) * (0.4 + 0.6 * np.maximum(up, 0)) + (1 - above) * np.array(
        [0.25, 0.18, 0.1]
    ) * (1 + np.minimum(up, 0))
    du = np.minimum(np.abs(uu - 0.8), 1 - np.abs(uu - 0.8))
    sun = np.exp(-((du / 0.04) ** 2 + ((vv - 0.3) / 0.06) ** 2))[..., None] * np.array([40.0, 32.0, 22.0])
    band = np.exp(-(((uu - 0.15) / 0.02) ** 2))[..., None] * above * np.array([0.1, 1.2, 0.2])
    write_rgb(path, (sky + sun + band).astype(np.float32))


def normal_png(normals: np.ndarray) -> bytes:
    """A linear PNG of tangent-space normals (H, W, 3): x to the image's right, y up it, z out."""
    n = normals / np.linalg.norm(normals, axis=-1, keepdims=True)
    return png_bytes(np.round((n * 0.5 + 0.5) * 255.0))


def domes_png(cells: int = 4, size: int = 16) -> bytes:
    """cells x cells domes (caps of a sphere, tilting up to 53 degrees at their rims) on a flat ground."""
    centres = (np.arange(size) + 0.5) / size * 2.0 - 1.0
    x, y_down = np.meshgrid(centres, centres)
    y = -y_down  # +y up the image
    inside = x * x + y * y < 0.64
    dome = np.stack([x, y, np.sqrt(np.maximum(1.0 - x * x - y * y, 0.0))], axis=-1)
    cell = np.where(inside[..., None], dome, np.array([0.0, 0.0, 1.0]))
    return normal_png(np.tile(cell, (cells, cells, 1)))


def ridges_png(rows: int = 6, size: int = 12) -> bytes:
    """Horizontal ridges, asymmetric up and down the image: the upper two thirds of each face 30
    degrees up, the lower third 60 degrees down."""
    tilt = np.where(np.arange(size) < size * 2 // 3, math.radians(30.0), -math.radians(60.0))
    profile = np.stack([np.zeros(size), np.sin(tilt), np.cos(tilt)], axis=-1)
    return normal_png(np.tile(profile[:, None, :], (rows, 8, 1)))


def normal_map_scene() -> Document:
    doc = Document("normal_map", "scenes/features.py")
    bumpy = Material("domed_floor", "diffuse", base_color=(0.7, 0.7, 0.7), normal_png=domes_png())
    studio(doc, floor=bumpy, floor_uvs=True)
    ridged = Material("ridged_plastic", "glossy", base_color=(0.7, 0.2, 0.1), roughness=0.4,
                      normal_png=ridges_png(), normal_scale=0.7)  # fmt: skip
    back_wall(doc, ridged, with_uvs=True)
    camera(doc)
    return doc


def specular_scene() -> Document:
    doc = Document("specular", "scenes/features.py")
    floor = Material("half_specular_floor", "glossy", base_color=(0.6, 0.6, 0.55), roughness=0.5, specular=0.5)
    studio(doc, floor=floor)
    back_wall(doc)
    tinted = Material("tinted_specular", "glossy", base_color=(0.1, 0.3, 0.6), roughness=0.3,
                      specular_color=(1.0, 0.6, 0.2))  # fmt: skip
    sphere(doc, "tinted", (-0.6, 0.32, -0.1), 0.32, tinted)
    # F0 = 0.309 x 4 > 1 in red and green: clamped to 1 there (the extension's min(F0, 1)).
    bright = Material("clamped_specular", "glossy", base_color=(0.5, 0.5, 0.5), roughness=0.4, ior=3.5,
                      specular=0.8, specular_color=(4.0, 4.0, 1.0))  # fmt: skip
    sphere(doc, "clamped", (0.05, 0.32, -0.35), 0.32, bright)
    faint = Material("faint_specular", "glossy", base_color=(0.8, 0.2, 0.2), roughness=0.2, ior=1.33, specular=0.2)
    sphere(doc, "faint", (0.6, 0.32, 0.15), 0.32, faint)
    camera(doc)
    return doc


def specular_textured_scene() -> Document:
    doc = Document("specular_textured", "scenes/features.py")
    weights = np.zeros((2, 6, 4))
    weights[..., :3] = 255
    weights[..., 3] = [[0, 64, 128, 191, 255, 128], [255, 191, 128, 64, 0, 32]]  # the weight is the alpha
    floor = Material("weighted_floor", "glossy", base_color=(0.15, 0.15, 0.15), roughness=0.25, ior=2.5,
                     specular_png=png_bytes(weights))  # fmt: skip
    studio(doc, floor=floor, floor_uvs=True)
    tints = Material("tinted_wall", "glossy", base_color=(0.05, 0.05, 0.06), roughness=0.3, ior=3.0,
                     specular_color_png=checker_png(), wrap=33071)  # fmt: skip
    back_wall(doc, tints, with_uvs=True)
    sphere(doc, "ball", (0.3, 0.32, -0.2), 0.32, diffuse("ball", (0.7, 0.7, 0.7)))
    camera(doc)
    return doc


def envmap_scene() -> Document:
    doc = Document("envmap", "scenes/features.py")
    doc.static("floor", quad((0, 0, 0), (0, 0, 1.2), (1.2, 0, 0)), diffuse("floor", (0.5, 0.5, 0.5)))
    sphere(doc, "ball", (-0.5, 0.4, -0.1), 0.4, diffuse("ball", (0.7, 0.7, 0.7)))
    sphere(doc, "mirror", (0.5, 0.35, 0.2), 0.35, mirror("mirror"))
    camera(doc)
    return doc


SCENES = {
    "metal": metal,
    "glass": glass_scene,
    "gltf_model": gltf_model,
    "gltf_textured": gltf_textured,
    "thin_glass": thin_glass_scene,
    "punctual": punctual,
    "textured": textured_scene,
    "texture_transform": texture_transform_scene,
    "emissive_texture": emissive_texture_scene,
    "envmap": envmap_scene,
    "normal_map": normal_map_scene,
    "specular": specular_scene,
    "spot": spot_scene,
    "specular_textured": specular_textured_scene,
}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out-dir", default=str(Path(__file__).resolve().parent / "features"))
    args = parser.parse_args(argv)
    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for name, build in SCENES.items():
        doc = build()
        doc.write(out / f"{name}.gltf")
        print(doc.summary(out / f"{name}.gltf"))
    sky_exr(out / "sky.exr")
    print(f"wrote {out / 'sky.exr'}")


if __name__ == "__main__":
    main()
