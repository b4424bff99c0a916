"""A furnished room lit by daylight through one window: a ball rolls across the floor, the camera tracks.

Scene (1 unit = 1 m, +Y up): a 5 x 2.7 x 4 m room (x -2.5..2.5, y 0..2.7, z -2..2) with off-white
walls and ceiling and a glossy wooden floor (GGX, roughness 0.45). The only opening is a window in
the left wall (x = -2.5, 20 cm deep, with a cross-shaped frame). Outside it, 2 m beyond the wall,
a one-sided emissive sky quad faces the room; a small bright sun disc (0.7 degree radius, 40 m
away) shines in at about 33 degrees elevation through a hole in the sky quad (an opaque sky would
block it; the hole is placed where the camera never looks through the window), throwing a patch of
sunlight and the shadow of the window frame onto the floor and the back wall. Furniture: a table
with a vase and two chairs on a rug, a bookshelf with books, a picture on the back wall. A glossy
red ball (GGX, roughness 0.3) rolls along the back of the room through the sunlit patch (0..3 s),
and the camera tracks sideways and turns over the same 3 s. Everything else is pure Lambert.

What it stresses: light that reaches most of the room only through a small aperture (the sky and
sun are outside), a sharp sun patch and its bounce light, glossy interreflection on the floor, and
motion of both an object and the camera.

Usage::

    python scenes/room.py --out scenes/room.gltf
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from gltf_writer import (  # noqa: E402
    Document,
    Track,
    add_sky_and_sun,
    box,
    diffuse,
    glossy,
    lathe,
    merge,
    opening_reveal,
    quat_axis_angle,
    run_generator,
    uv_sphere,
    wall,
)

# Room extents.
X0, X1, Y0, Y1, Z0, Z1 = -2.5, 2.5, 0.0, 2.7, -2.0, 2.0
WALL_THICKNESS = 0.2
#: Window in the left wall: (y range, z range).
WINDOW = ((0.9, 2.1), (-1.3, 0.1))
FRAME_HALF = 0.025  # half width of the window frame bars
TABLE = (-0.7, -0.6)  # table centre (x, z)
CHAIRS = ((-1.0, 0.05, -1.0), (-0.3, -1.25, 1.0))  # (x, z, facing)

SKY_RADIANCE = (2.2, 2.6, 3.2)  # bluish daylight
SUN_RADIANCE = (24000.0, 21500.0, 17500.0)  # warm; the writer's sun disc: ~0.7 deg radius, 40 m away
SUN_DIRECTION = (1.0, -0.85, -0.8)  # the way sunlight travels: into the room, down, towards the back wall

DURATION_S = 3.0

BALL_RADIUS = 0.12
#: Ball centre keys: it rolls in a straight line over the floor.
BALL_START = (0.55, BALL_RADIUS, -1.64)
BALL_END = (-1.95, BALL_RADIUS, -1.52)

CAMERA_YFOV = math.radians(62.0)
CAMERA_KEY_TIMES = (0.0, 1.0, 2.0, 3.0)
CAMERA_KEY_EYES = ((2.2, 1.6, 1.85), (1.95, 1.57, 1.87), (1.7, 1.53, 1.88), (1.45, 1.5, 1.9))
CAMERA_KEY_TARGETS = ((-0.6, 0.7, -1.2), (-0.75, 0.67, -1.15), (-0.9, 0.63, -1.1), (-1.05, 0.6, -1.05))

WALL = diffuse("wall", (0.72, 0.70, 0.66))
CEILING = diffuse("ceiling", (0.80, 0.80, 0.78))
FLOOR = glossy("wood_floor", (0.42, 0.26, 0.14), roughness=0.45)
WOOD = diffuse("wood", (0.48, 0.32, 0.18))
DARK_WOOD = diffuse("dark_wood", (0.18, 0.11, 0.07))
FRAME = diffuse("window_frame", (0.85, 0.85, 0.85))
RUG = diffuse("rug", (0.45, 0.12, 0.10))
FABRIC = diffuse("chair_fabric", (0.16, 0.28, 0.42))
CERAMIC = diffuse("vase", (0.75, 0.72, 0.55))
PICTURE = diffuse("picture", (0.25, 0.45, 0.35))
BALL = glossy("red_ball", (0.75, 0.05, 0.04), roughness=0.3)
BOOK_COLORS = (
    (0.55, 0.10, 0.08), (0.10, 0.25, 0.45), (0.65, 0.55, 0.20), (0.15, 0.35, 0.15),
    (0.60, 0.60, 0.55), (0.30, 0.15, 0.30),
)  # fmt: skip
BOOKS = [diffuse(f"book_{i}", c) for i, c in enumerate(BOOK_COLORS)]


def _lcg(seed: int):
    """A tiny deterministic pseudo-random sequence in [0, 1) (independent of numpy's generators)."""
    state = seed
    while True:
        state = (1103515245 * state + 12345) % (1 << 31)
        yield state / float(1 << 31)


def shell():
    """Walls, floor, ceiling and the window opening (every face towards the interior)."""
    x, y, z = np.eye(3)
    walls = [
        wall((X0, 0, 0), y, z, (Y0, Y1), (Z0, Z1), holes=[WINDOW]),  # left, faces +x
        opening_reveal((X0, 0, 0), y, z, WINDOW, WALL_THICKNESS),
        wall((X1, 0, 0), z, y, (Z0, Z1), (Y0, Y1)),  # right, faces -x
        wall((0, 0, Z0), x, y, (X0, X1), (Y0, Y1)),  # back, faces +z
        wall((0, 0, Z1), y, x, (Y0, Y1), (X0, X1)),  # front, faces -z
    ]
    floor = wall((0, Y0, 0), z, x, (Z0, Z1), (X0, X1))
    ceiling = wall((0, Y1, 0), x, z, (X0, X1), (Z0, Z1))
    # Window frame: one vertical and one horizontal bar in the middle of the opening, and a sill.
    (wy0, wy1), (wz0, wz1) = WINDOW
    xm0, xm1 = X0 - 0.5 * WALL_THICKNESS - 0.03, X0 - 0.5 * WALL_THICKNESS + 0.03
    ym, zm = 0.5 * (wy0 + wy1), 0.5 * (wz0 + wz1)
    frame = merge(
        [
            box((xm0, wy0, zm - FRAME_HALF), (xm1, wy1, zm + FRAME_HALF), "+x-x+z-z"),
            box((xm0, ym - FRAME_HALF, wz0), (xm1, ym + FRAME_HALF, zm - FRAME_HALF), "+x-x+y-y"),
            box((xm0, ym - FRAME_HALF, zm + FRAME_HALF), (xm1, ym + FRAME_HALF, wz1), "+x-x+y-y"),
            box((X0 - 0.02, wy0 - 0.04, wz0 - 0.08), (X0 + 0.06, wy0, wz1 + 0.08), "+x+y-y+z-z"),  # sill
        ]
    )
    return merge(walls), floor, ceiling, frame


def table(cx: float, cz: float):
    top = box((cx - 0.7, 0.72, cz - 0.4), (cx + 0.7, 0.76, cz + 0.4))
    legs = [
        box((lx - 0.03, 0.0, lz - 0.03), (lx + 0.03, 0.72, lz + 0.03), "+x-x+z-z")
        for lx in (cx - 0.63, cx + 0.63)
        for lz in (cz - 0.33, cz + 0.33)
    ]
    return merge([top, *legs])


def chair(cx: float, cz: float, facing: float):
    """A chair centred at (cx, cz); its back is on the side away from ``facing`` (+1: faces +z)."""
    parts_wood, parts_fabric = [], []
    s = 0.21
    for lx in (cx - s + 0.02, cx + s - 0.02):
        for lz in (cz - s + 0.02, cz + s - 0.02):
            back_leg = (lz - cz) * facing < 0.0
            parts_wood.append(box((lx - 0.02, 0.0, lz - 0.02), (lx + 0.02, 0.95 if back_leg else 0.43, lz + 0.02)))
    parts_fabric.append(box((cx - s, 0.43, cz - s), (cx + s, 0.48, cz + s)))
    bz = cz - facing * (s - 0.02)
    parts_wood.append(box((cx - s + 0.02, 0.62, bz - 0.015), (cx + s - 0.02, 0.9, bz + 0.015)))
    return merge(parts_wood), merge(parts_fabric)


def bookshelf():
    """Against the back wall, x 0.7..1.9; returns (frame, [books per colour])."""
    xa, xb, za, zb, h = 0.7, 1.9, Z0, Z0 + 0.32, 1.9
    t = 0.025
    parts = [
        box((xa, 0.0, za), (xa + t, h, zb), "+x-x+y+z"),
        box((xb - t, 0.0, za), (xb, h, zb), "+x-x+y+z"),
        box((xa, h - t, za), (xb, h, zb), "+y-y+z"),
    ]
    shelf_y = [0.05, 0.5, 0.95, 1.4]
    for yy in shelf_y:
        parts.append(box((xa + t, yy, za), (xb - t, yy + t, zb), "+y-y+z"))
    books: list[list] = [[] for _ in BOOKS]
    rnd = _lcg(7)
    for yy in shelf_y[:3] + [shelf_y[3]]:
        xcur = xa + t + 0.01
        limit = xb - t - (0.25 if yy == shelf_y[1] else 0.02)
        while True:
            w = 0.025 + 0.03 * next(rnd)
            hgt = 0.22 + 0.14 * next(rnd)
            depth = 0.17 + 0.07 * next(rnd)
            colour = int(next(rnd) * len(BOOKS)) % len(BOOKS)
            if xcur + w > limit:
                break
            books[colour].append(
                box((xcur, yy + t, za + 0.02), (xcur + w, yy + t + hgt, za + 0.02 + depth), "+x-x+y+z")
            )
            xcur += w + 0.004
    return merge(parts), [merge(b) if b else None for b in books]


def vase(x: float, y: float, z: float):
    profile = [
        (0.0, 0.0), (0.05, 0.0), (0.07, 0.05), (0.08, 0.12), (0.065, 0.2), (0.035, 0.26),
        (0.03, 0.3), (0.04, 0.33), (0.0, 0.33),
    ]  # fmt: skip
    return lathe(profile, segments=20).moved(translation=(x, y, z))


def build() -> Document:
    doc = Document("room", "pathsweep scenes/room.py")
    walls, floor, ceiling, frame = shell()
    doc.static("walls", walls, WALL)
    doc.static("floor", floor, FLOOR)
    doc.static("ceiling", ceiling, CEILING)
    doc.static("window_frame", frame, FRAME)
    doc.static("rug", box((-1.75, 0.0, -1.45), (0.45, 0.012, 0.4), "+x-x+y+z-z"), RUG)
    doc.static("table", table(TABLE[0], TABLE[1]), WOOD)
    chairs_wood, chairs_fabric = [], []
    for cx, cz, facing in CHAIRS:
        w, f = chair(cx, cz, facing)
        chairs_wood.append(w)
        chairs_fabric.append(f)
    doc.static("chairs", merge(chairs_wood), DARK_WOOD)
    doc.static("chair_seats", merge(chairs_fabric), FABRIC)
    shelf, books = bookshelf()
    doc.static("bookshelf", shelf, WOOD)
    for mat, g in zip(BOOKS, books, strict=True):
        if g is not None:
            doc.static(mat.name, g, mat)
    doc.static("vase", vase(TABLE[0] + 0.35, 0.76, TABLE[1] - 0.15), CERAMIC)
    doc.static("picture_frame", box((-0.45, 1.2, Z0), (0.45, 1.85, Z0 + 0.03), "+x-x+y-y+z"), DARK_WOOD)
    doc.static("picture", box((-0.4, 1.25, Z0 + 0.03), (0.4, 1.8, Z0 + 0.035), "+z"), PICTURE)

    x, y, z = np.eye(3)
    add_sky_and_sun(
        doc, (X0, 0, 0), y, z, WINDOW, WALL_THICKNESS, sky_extent=((-4.0, 8.0), (-8.0, 7.0)),
        sky_radiance=SKY_RADIANCE, sun_radiance=SUN_RADIANCE, sun_direction=SUN_DIRECTION,
    )  # fmt: skip

    # The rolling ball: translation along a line, rotation about the horizontal axis normal to it.
    times = np.linspace(0.0, DURATION_S, 7)
    start, end = np.asarray(BALL_START), np.asarray(BALL_END)
    path = end - start
    axis = np.cross(y, path)
    roll = np.linalg.norm(path) / BALL_RADIUS  # total angle, radians
    translations = [tuple(start + (t / DURATION_S) * path) for t in times]
    # Keys every 0.5 s; each step turns the ball by roll / 6 (< pi, so slerp takes the right way).
    rotations = [quat_axis_angle(axis, roll * t / DURATION_S) for t in times]
    doc.geometry("ball", uv_sphere(BALL_RADIUS, rings=16, segments=32))
    doc.instance(
        "ball", "ball", BALL, translation=translations[0], rotation=rotations[0],
        translation_track=Track(tuple(times), tuple(translations)),
        rotation_track=Track(tuple(times), tuple(rotations)),
    )  # fmt: skip

    doc.look_at_camera("camera", CAMERA_YFOV, CAMERA_KEY_TIMES, CAMERA_KEY_EYES, CAMERA_KEY_TARGETS)
    return doc


def main(argv: list[str] | None = None) -> None:
    run_generator(build, __doc__, argv)


if __name__ == "__main__":
    main()
