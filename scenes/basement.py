"""A dim cellar lit from a small high window and through the crack of a door left ajar.

Scene (1 unit = 1 m, +Y up): a 6 x 2.5 x 5 m basement (x -3..3, y 0..2.5, z -2.5..2.5) with
concrete walls (30 cm thick openings), a concrete floor, ceiling joists, two square pillars,
stacked crates, a barrel and a shelf with jars. Light enters only from outside: through a small
window high up in the back wall (an emissive sky quad outside it, facing in, and a low sun disc
shining in through a hole in that quad, which throws one bright patch on the floor) and through
the crack of a door at the top of a staircase along the right wall (a warm emissive quad behind
the door; the door opens into the cellar and swings slowly from 4 to 12 degrees over 4 s, so the
crack widens; there is also a 1.5 cm gap under it). Everything is pure Lambert. The camera
drifts slowly across the room over the same 4 s.

What it stresses: mostly indirect illumination -- almost everything the camera sees is lit by
light that came through a 1.4 x 0.45 m window or a door crack a few centimetres wide and bounced
at least once -- at low light levels (noise in the dark), and light through a narrow, widening slit.

Usage::

    python scenes/basement.py --out scenes/basement.gltf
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
    cylinder,
    diffuse,
    emitter,
    lathe,
    merge,
    opening_reveal,
    quad,
    quat_axis_angle,
    run_generator,
    wall,
)

X0, X1, Y0, Y1, Z0, Z1 = -3.0, 3.0, 0.0, 2.5, -2.5, 2.5
WALL_THICKNESS = 0.3
#: Openings in the back wall (z = Z0), as ((x0, x1), (y0, y1)).
WINDOW = ((-2.0, -0.6), (1.85, 2.3))
LANDING_Y = 0.9
DOOR = ((2.12, 2.92), (LANDING_Y, 2.4))
DOOR_GAP = 0.015  # under the door
PILLARS = ((-1.0, -0.9), (0.8, -0.4))  # centres (x, z), 30 cm square
DOOR_ANGLE_DEG = (4.0, 12.0)  # opening angle at 0 s and at the end

SKY_RADIANCE = (6.3, 7.0, 8.4)
SUN_RADIANCE = (67000.0, 61000.0, 48000.0)
SUN_DIRECTION = (0.3, -0.8, 1.0)  # the way sunlight travels, into the cellar
HALL_RADIANCE = (20.0, 15.0, 9.0)  # warm light beyond the door

DURATION_S = 4.0

CAMERA_YFOV = math.radians(64.0)
CAMERA_KEY_TIMES = (0.0, 2.0, 4.0)
CAMERA_KEY_EYES = ((-2.45, 1.55, 2.2), (-2.2, 1.5, 2.15), (-1.95, 1.45, 2.1))
CAMERA_KEY_TARGETS = ((0.55, 0.85, -1.7), (0.65, 0.8, -1.75), (0.75, 0.75, -1.8))

CONCRETE = diffuse("concrete_wall", (0.60, 0.58, 0.55))
FLOOR = diffuse("concrete_floor", (0.42, 0.40, 0.37))
TIMBER = diffuse("timber", (0.45, 0.32, 0.2))
DOOR_PAINT = diffuse("door", (0.35, 0.42, 0.38))
CARDBOARD = diffuse("cardboard", (0.50, 0.37, 0.22))
CRATE = diffuse("crate", (0.45, 0.34, 0.20))
BARREL = diffuse("barrel", (0.28, 0.17, 0.10))
GLASS_JAR = diffuse("jars", (0.55, 0.60, 0.45))
HALL = emitter("hall_light", HALL_RADIANCE)


def shell():
    x, y, z = np.eye(3)
    walls = merge(
        [
            wall((0, 0, Z0), x, y, (X0, X1), (Y0, Y1), holes=[WINDOW, DOOR]),  # back, faces +z
            opening_reveal((0, 0, Z0), x, y, WINDOW, WALL_THICKNESS),
            opening_reveal((0, 0, Z0), x, y, DOOR, WALL_THICKNESS),
            wall((0, 0, Z1), y, x, (Y0, Y1), (X0, X1)),  # front, faces -z
            wall((X0, 0, 0), y, z, (Y0, Y1), (Z0, Z1)),  # left, faces +x
            wall((X1, 0, 0), z, y, (Z0, Z1), (Y0, Y1)),  # right, faces -x
            wall((0, Y1, 0), x, z, (X0, X1), (Z0, Z1)),  # ceiling, faces -y
        ]
    )
    floor = wall((0, Y0, 0), z, x, (Z0, Z1), (X0, X1))
    pillars = merge(box((px - 0.15, 0.0, pz - 0.15), (px + 0.15, Y1, pz + 0.15), "+x-x+z-z") for px, pz in PILLARS)
    return walls, floor, pillars


def timber():
    """Ceiling joists, the stair treads' nosing-free blocks, a hand rail."""
    joists = [box((X0, 2.32, jz - 0.07), (X1, Y1, jz + 0.07), "-y+z-z") for jz in (-1.6, -0.55, 0.5, 1.55)]
    # Stairs along the right wall: four steps up to a landing in front of the door.
    steps = []
    rise, run = LANDING_Y / 5.0, 0.28
    z_landing = Z0 + 1.0
    for k in range(4):
        za = z_landing + (3 - k) * run
        steps.append(box((2.1, 0.0, za), (X1, (k + 1) * rise, za + run), "-x+y+z"))
    steps.append(box((2.1, 0.0, Z0), (X1, LANDING_Y, z_landing), "-x+y+z"))
    # Hand rail on the open side of the stairs: two posts and a sloped rail.
    z_bottom = z_landing + 4 * run
    posts = [
        box((2.12, rise, z_bottom - 0.2), (2.17, rise + 0.95, z_bottom - 0.15), "+x-x+y+z-z"),
        box((2.12, LANDING_Y, z_landing - 0.05), (2.17, LANDING_Y + 0.95, z_landing), "+x-x+y+z-z"),
    ]
    p0 = np.array([2.145, rise + 0.95, z_bottom - 0.175])
    p1 = np.array([2.145, LANDING_Y + 0.95, z_landing - 0.025])
    length = float(np.linalg.norm(p1 - p0))
    pitch = math.atan2(p1[1] - p0[1], p0[2] - p1[2])  # rail rises towards -z
    rail = box((-0.03, -0.025, -0.5 * length), (0.03, 0.025, 0.5 * length)).moved(
        translation=tuple(0.5 * (p0 + p1)), rotation=quat_axis_angle((1.0, 0.0, 0.0), pitch)
    )
    return merge([*joists, *steps, *posts, rail])


def storage():
    """Crates, boxes, a barrel and a shelf with jars."""
    crates = merge(
        [
            box((-2.95, 0.0, -2.45), (-2.25, 0.6, -1.75), "+x+y+z-z"),
            box((-2.9, 0.6, -2.4), (-2.35, 1.1, -1.85), "+x+y+z-z"),
            box((-2.2, 0.0, -2.45), (-1.6, 0.5, -1.95), "+x-x+y+z"),
            box((-2.95, 0.0, -1.6), (-2.4, 0.45, -1.05), "+x+y+z-z"),
            box((0.0, 0.0, -2.45), (0.6, 0.55, -1.85), "+x-x+y+z"),
            box((0.65, 0.0, -2.45), (1.1, 0.45, -2.0), "+x-x+y+z"),
        ]
    )
    cartons = merge(
        [
            box((-2.85, 1.1, -2.3), (-2.45, 1.4, -1.95), "+x+y+z-z"),
            box((-2.1, 0.5, -2.4), (-1.7, 0.78, -2.05), "+x-x+y+z"),
            box((0.05, 0.55, -2.4), (0.5, 0.85, -2.0), "+x-x+y+z"),
            box((-1.45, 0.0, -1.55), (-1.05, 0.3, -1.2), "+x-x+y+z-z"),
        ]
    )
    barrel = lathe(
        [(0.0, 0.0), (0.26, 0.0), (0.3, 0.2), (0.31, 0.42), (0.3, 0.64), (0.26, 0.84), (0.0, 0.84)], segments=24
    ).moved(translation=(1.6, 0.0, -2.1))
    # Shelf on the right wall, in front of the stairs.
    shelf = [
        box((2.65, 0.0, 0.25), (X1, 1.6, 0.28), "+x-x+y+z-z"),
        box((2.65, 0.0, 1.62), (X1, 1.6, 1.65), "+x-x+y+z-z"),
    ]
    shelf += [box((2.65, sy, 0.28), (X1, sy + 0.025, 1.62), "-x+y-y") for sy in (0.35, 0.8, 1.25)]
    jars = []
    jar = cylinder(0.06, 0.0, 0.16, segments=14)
    for k, sy in enumerate((0.375, 0.825, 1.275)):
        for j in range(5 - k):
            jars.append(jar.moved(translation=(2.83, sy, 0.42 + 0.26 * j + 0.07 * k)))
    return crates, cartons, barrel, merge(shelf), merge(jars)


def door_leaf():
    """The door in its own frame: hinge line at the origin, closed it lies along -x."""
    (dx0, dx1), (dy0, dy1) = DOOR
    return box((-(dx1 - dx0) + 0.01, dy0 + DOOR_GAP, -0.045), (-0.005, dy1 - 0.005, -0.005))


def build() -> Document:
    doc = Document("basement", "pathsweep scenes/basement.py")
    walls, floor, pillars = shell()
    doc.static("walls", walls, CONCRETE)
    doc.static("floor", floor, FLOOR)
    doc.static("pillars", pillars, CONCRETE)
    doc.static("timber", timber(), TIMBER)
    crates, cartons, barrel, shelf, jars = storage()
    doc.static("crates", crates, CRATE)
    doc.static("cartons", cartons, CARDBOARD)
    doc.static("barrel", barrel, BARREL)
    doc.static("shelf", shelf, TIMBER)
    doc.static("jars", jars, GLASS_JAR)

    x, y, z = np.eye(3)
    add_sky_and_sun(
        doc, (0, 0, Z0), x, y, WINDOW, WALL_THICKNESS, sky_extent=((-6.0, 3.0), (-2.0, 7.0)),
        sky_radiance=SKY_RADIANCE, sun_radiance=SUN_RADIANCE, sun_direction=SUN_DIRECTION,
    )  # fmt: skip
    # The lit stairwell beyond the door: one quad facing the door, 0.5 m behind the wall.
    doc.static("hall_light", quad((2.5, 1.7, Z0 - WALL_THICKNESS - 0.5), 1.0 * x, 1.1 * y), HALL)

    times = np.linspace(0.0, DURATION_S, 5)
    a0, a1 = DOOR_ANGLE_DEG
    rots = [quat_axis_angle(y, math.radians(a0 + (a1 - a0) * t / DURATION_S)) for t in times]
    doc.geometry("door", door_leaf())
    doc.instance(
        "door", "door", DOOR_PAINT, translation=(DOOR[0][1], 0.0, Z0), rotation=rots[0],
        rotation_track=Track(tuple(times), tuple(rots)),
    )  # fmt: skip

    doc.look_at_camera("camera", CAMERA_YFOV, CAMERA_KEY_TIMES, CAMERA_KEY_EYES, CAMERA_KEY_TARGETS)
    return doc


def main(argv: list[str] | None = None) -> None:
    run_generator(build, __doc__, argv)


if __name__ == "__main__":
    main()
