"""A chess board with mirror (chrome) and glossy (gold) pieces; three pieces move, the camera orbits.

Scene (1 unit = 1 m, +Y up): a board of 6 cm squares (Lambert, light and dark) in a glossy wooden
frame on a table, inside a grey studio box (walls, floor and ceiling face inwards, so the mirror
pieces reflect a surrounding instead of black). Light comes from a square softbox above the board
(front face down) and a narrow strip light behind it, both one-sided emissive quads. The pieces
are surfaces of revolution (lathe profiles of pawn, rook, bishop, queen and king; the king has a
cross of two boxes): the chrome side is a perfect mirror (metallic 1, roughness 0), the gold side
glossy metal (metallic 1, roughness 0.3, GGX alpha 0.09). Each piece type is stored once and
instanced by its nodes. Over 0..3 s the chrome pawn plays e2-e4, the gold pawn e7-e5, then the
chrome queen glides d1-h5 (each lifted a little while it moves), and the camera orbits the board.

What it stresses: specular paths -- light reflected by mirror and glossy curved surfaces onto the
diffuse board (caustics seen through diffuse bounces) and reflections of reflections between
neighbouring pieces, with specular objects in motion.

Usage::

    python scenes/chess.py --out scenes/chess.gltf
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
    box,
    diffuse,
    emitter,
    glossy,
    lathe,
    merge,
    mirror,
    quad,
    run_generator,
    wall,
)

SQUARE = 0.06  # m
BOARD_TOP = 0.02  # height of the playing surface above the table top (y = 0)
BORDER = 0.03  # wooden frame around the squares
SEGMENTS = 20  # around the axis of each piece

DURATION_S = 3.0

SOFTBOX_RADIANCE = (9.0, 8.7, 8.0)
STRIP_RADIANCE = (14.0, 14.0, 15.0)

LIGHT_SQUARE = diffuse("light_square", (0.78, 0.70, 0.55))
DARK_SQUARE = diffuse("dark_square", (0.09, 0.06, 0.045))
FRAME = glossy("board_frame", (0.30, 0.16, 0.07), roughness=0.35)
TABLE = diffuse("table", (0.22, 0.26, 0.30))
STUDIO = diffuse("studio", (0.5, 0.5, 0.5))
CHROME = mirror("chrome")
GOLD = glossy("gold", (1.0, 0.78, 0.34), roughness=0.3, metallic=1.0)
SOFTBOX = emitter("softbox", SOFTBOX_RADIANCE)
STRIP = emitter("strip_light", STRIP_RADIANCE)

CAMERA_YFOV = math.radians(38.0)
CAMERA_RADIUS = 0.72
CAMERA_HEIGHT = 0.46
CAMERA_AZIMUTH_DEG = (24.0, -4.0)  # from +z towards +x, at 0 s and at 3 s
CAMERA_TARGET = (0.02, 0.02, 0.0)


# ---------------------------------------------------------------------------------------------
# Pieces: (r, y) profiles from the bottom up, in metres
# ---------------------------------------------------------------------------------------------


def _arc(cx: float, cy: float, radius: float, a0_deg: float, a1_deg: float, n: int) -> list[tuple[float, float]]:
    """Points of a circular arc in the (r, y) plane, angles from +r towards +y."""
    out = []
    for i in range(n + 1):
        a = math.radians(a0_deg + (a1_deg - a0_deg) * i / n)
        r = cx + radius * math.cos(a)
        out.append((0.0 if abs(r) < 1e-9 else r, cy + radius * math.sin(a)))
    return out


def _base(radius: float) -> list[tuple[float, float]]:
    """A stepped, rounded foot common to every piece."""
    return [
        (0.0, 0.0), (radius, 0.0), (radius, 0.003), (radius * 0.93, 0.006), (radius * 0.86, 0.0075),
        (radius * 0.8, 0.0095),
    ]  # fmt: skip


PROFILES = {
    "pawn": _base(0.02)
    + [(0.011, 0.016), (0.0078, 0.026), (0.0115, 0.0275), (0.0115, 0.0295), (0.0055, 0.031)]
    + _arc(0.0, 0.0395, 0.0095, -65.0, 90.0, 8),
    "rook": _base(0.021)
    + [(0.0135, 0.016), (0.012, 0.04), (0.0155, 0.046), (0.0155, 0.055), (0.0105, 0.055), (0.0105, 0.051),
       (0.0, 0.051)],
    "bishop": _base(0.02)
    + [(0.0105, 0.016), (0.0068, 0.043), (0.011, 0.0445), (0.011, 0.0465), (0.006, 0.048)]
    + _arc(0.0, 0.058, 0.0095, -60.0, 75.0, 7)
    + _arc(0.0, 0.0705, 0.0028, -70.0, 90.0, 4),
    "queen": _base(0.022)
    + [(0.012, 0.017), (0.0078, 0.055), (0.0125, 0.057), (0.0125, 0.059), (0.008, 0.061), (0.0135, 0.074),
       (0.0115, 0.076)]
    + _arc(0.0, 0.0745, 0.007, 20.0, 70.0, 3)
    + _arc(0.0, 0.0848, 0.0034, -70.0, 90.0, 4),
    "king": _base(0.023)
    + [(0.0125, 0.017), (0.0082, 0.06), (0.013, 0.062), (0.013, 0.064), (0.0085, 0.066), (0.0125, 0.078),
       (0.0125, 0.0805), (0.0, 0.0805)],
}  # fmt: skip


def piece_geometry(kind: str):
    g = lathe(PROFILES[kind], SEGMENTS)
    if kind == "king":  # a cross on top
        g = merge(
            [
                g,
                box((-0.0022, 0.0805, -0.0022), (0.0022, 0.0985, 0.0022), "+x-x+y+z-z"),
                box((-0.0075, 0.0895 - 0.0022, -0.0022), (-0.0022, 0.0895 + 0.0022, 0.0022), "-x+y-y+z-z"),
                box((0.0022, 0.0895 - 0.0022, -0.0022), (0.0075, 0.0895 + 0.0022, 0.0022), "+x+y-y+z-z"),
            ]
        )
    return g


def square_center(name: str) -> tuple[float, float, float]:
    """World position of a square's centre on the playing surface ("e4" -> (x, BOARD_TOP, z))."""
    f = "abcdefgh".index(name[0])
    r = int(name[1])
    return ((f - 3.5) * SQUARE, BOARD_TOP, (4.5 - r) * SQUARE)


CHROME_PIECES = {"king": ["g1"], "rook": ["f1"], "bishop": ["c4"], "pawn": ["a2", "b2", "c2", "f2", "g2", "h2"]}
GOLD_PIECES = {
    "king": ["g8"],
    "rook": ["f8"],
    "queen": ["d8"],
    "bishop": ["c5"],
    "pawn": ["a7", "b7", "c7", "f7", "g7", "h7"],
}
#: Moving pieces: (name, kind, material, from, to, start time, end time).
MOVES = (
    ("chrome_pawn_e", "pawn", CHROME, "e2", "e4", 0.0, 1.0),
    ("gold_pawn_e", "pawn", GOLD, "e7", "e5", 1.0, 2.0),
    ("chrome_queen", "queen", CHROME, "d1", "h5", 2.0, 3.0),
)
LIFT = 0.012  # m, how high a moving piece rises


def move_track(start: str, end: str, t0: float, t1: float) -> Track:
    """Lift, glide, set down: keys at t0, t0 + 20 %, t1 - 20 %, t1 (and held at 0 and 3 s)."""
    a, b = np.asarray(square_center(start)), np.asarray(square_center(end))
    up = np.array([0.0, LIFT, 0.0])
    dt = 0.2 * (t1 - t0)
    times = [t0, t0 + dt, t1 - dt, t1]
    values = [a, a + up, b + up, b]
    if t0 > 0.0:
        times, values = [0.0, *times], [a, *values]
    if t1 < DURATION_S:
        times, values = [*times, DURATION_S], [*values, b]
    return Track(tuple(times), tuple(tuple(float(c) for c in v) for v in values))


# ---------------------------------------------------------------------------------------------
# Scene
# ---------------------------------------------------------------------------------------------


def board():
    half = 4 * SQUARE
    x, y, z = np.eye(3)
    light, dark = [], []
    for f in range(8):
        for r in range(8):
            c = ((f - 3.5) * SQUARE, BOARD_TOP, (3.5 - r) * SQUARE)
            # a1 (f = 0, rank 1 at r = 0 -> z = +3.5 squares) is dark.
            (dark if (f + r) % 2 == 0 else light).append(quad(c, 0.5 * SQUARE * z, 0.5 * SQUARE * x))
    outer = half + BORDER
    frame = merge(
        [
            wall((0, BOARD_TOP, 0), z, x, (-outer, outer), (-outer, outer), holes=[((-half, half), (-half, half))]),
            box((-outer, 0.0, -outer), (outer, BOARD_TOP, outer), "+x-x+z-z"),
        ]
    )
    return merge(light), merge(dark), frame


def studio():
    """Inward-facing box around the table, and the table top."""
    x, y, z = np.eye(3)
    X, YB, YT, Z = 2.0, -0.75, 1.6, 2.0
    shell = merge(
        [
            wall((0, YB, 0), z, x, (-Z, Z), (-X, X)),  # floor, faces +y
            wall((0, YT, 0), x, z, (-X, X), (-Z, Z)),  # ceiling, faces -y
            wall((-X, 0, 0), y, z, (YB, YT), (-Z, Z)),  # faces +x
            wall((X, 0, 0), z, y, (-Z, Z), (YB, YT)),  # faces -x
            wall((0, 0, -Z), x, y, (-X, X), (YB, YT)),  # faces +z
            wall((0, 0, Z), y, x, (YB, YT), (-X, X)),  # faces -z
        ]
    )
    table = box((-0.7, -0.04, -0.55), (0.7, 0.0, 0.55), "+x-x+y+z-z")
    legs = [
        box((lx - 0.03, YB, lz - 0.03), (lx + 0.03, -0.04, lz + 0.03), "+x-x+z-z")
        for lx in (-0.62, 0.62)
        for lz in (-0.47, 0.47)
    ]
    return shell, merge([table, *legs])


def build() -> Document:
    doc = Document("chess", "pathsweep scenes/chess.py")
    shell, table = studio()
    doc.static("studio", shell, STUDIO)
    doc.static("table", table, TABLE)
    light, dark, frame = board()
    doc.static("light_squares", light, LIGHT_SQUARE)
    doc.static("dark_squares", dark, DARK_SQUARE)
    doc.static("board_frame", frame, FRAME)
    x, y, z = np.eye(3)
    # Softbox: 0.6 m square, 1.1 m above the board, a little behind and to the left; faces down.
    doc.static("softbox", quad((-0.15, 1.1, -0.2), 0.3 * x, 0.3 * z), SOFTBOX)
    # Strip light behind the board, facing it (towards +z and slightly down).
    tilt = np.array([0.0, -0.45, 1.0]) / np.linalg.norm([0.0, -0.45, 1.0])
    up_in_plane = np.cross(tilt, x)
    doc.static("strip_light", quad((0.2, 0.5, -1.2), 0.5 * x, 0.06 * up_in_plane), STRIP)

    for kind in PROFILES:
        doc.geometry(kind, piece_geometry(kind))
    for material, side, pieces in ((CHROME, "chrome", CHROME_PIECES), (GOLD, "gold", GOLD_PIECES)):
        for kind, squares in pieces.items():
            for sq in squares:
                doc.instance(f"{side}_{kind}_{sq}", kind, material, translation=square_center(sq))
    for name, kind, material, start, end, t0, t1 in MOVES:
        track = move_track(start, end, t0, t1)
        doc.instance(name, kind, material, translation=track.values[0], translation_track=track)

    times = np.linspace(0.0, DURATION_S, 7)
    eyes = []
    for t in times:
        az = math.radians(CAMERA_AZIMUTH_DEG[0] + (CAMERA_AZIMUTH_DEG[1] - CAMERA_AZIMUTH_DEG[0]) * t / DURATION_S)
        eyes.append((CAMERA_RADIUS * math.sin(az), CAMERA_HEIGHT, CAMERA_RADIUS * math.cos(az)))
    doc.look_at_camera("camera", CAMERA_YFOV, times, eyes, [CAMERA_TARGET] * len(eyes))
    return doc


def main(argv: list[str] | None = None) -> None:
    run_generator(build, __doc__, argv)


if __name__ == "__main__":
    main()
