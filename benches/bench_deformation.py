#!/usr/bin/env python3
"""What a deforming mesh costs: the same cylinder rendered static and skinned.

Writes a capped cylinder of RINGS x SEGMENTS quads (2 x RINGS x SEGMENTS triangles) as glTF
twice, once static and once bound to two joints whose upper one turns 90 degrees over 2 s,
under a directional light, and renders frames 0, 6, .., 54 (30 fps) through the Python API.
It prints, for each, the load time, the first render (which poses each frame's key and
builds its BVH) and a second render of the same frames (posed blocks cached), without and
with motion blur. Mitsuba 3 has no skinning, so there is no peer row; the static cylinder is
the baseline. A benchmark, not a test: it asserts nothing.

    .venv/bin/python benches/bench_deformation.py [--rings 200] [--segments 125] [--spp 32]
"""

from __future__ import annotations

import argparse
import base64
import json
import math
import struct
import sys
import tempfile
import time
from pathlib import Path

import pathsweep

from bench_common import machine_line


def quarter_turn_z(deg: float) -> list[float]:
    return [0.0, 0.0, math.sin(math.radians(deg) / 2), math.cos(math.radians(deg) / 2)]


def cylinder(rings: int, segments: int, skinned: bool) -> dict:
    positions, joints, weights, indices = [], [], [], []
    for r in range(rings + 1):
        y = 2.0 * r / rings
        w = min(max(y - 0.5, 0.0), 1.0)
        for s in range(segments):
            a = 2 * math.pi * s / segments
            positions += [0.3 * math.cos(a), y, 0.3 * math.sin(a)]
            joints += [0, 1, 0, 0]
            weights += [1 - w, w, 0.0, 0.0]
    for r in range(rings):
        for s in range(segments):
            a, c = r * segments + s, r * segments + (s + 1) % segments
            indices += [a, a + segments, c, c, a + segments, c + segments]
    blobs, views, accessors = [], [], []

    def accessor(fmt: str, values: list, ctype: int, atype: str, count: int, **extra) -> int:
        raw = struct.pack("<" + fmt * len(values), *values)
        offset = sum(len(b) for b in blobs)
        blobs.append(raw + b"\0" * (-len(raw) % 4))
        views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(raw)})
        accessors.append({"bufferView": len(views) - 1, "componentType": ctype, "count": count, "type": atype, **extra})
        return len(accessors) - 1

    n = len(positions) // 3
    xs, ys, zs = positions[0::3], positions[1::3], positions[2::3]
    bounds = {"min": [min(xs), min(ys), min(zs)], "max": [max(xs), max(ys), max(zs)]}
    attributes = {"POSITION": accessor("f", positions, 5126, "VEC3", n, **bounds)}
    index = accessor("I", indices, 5125, "SCALAR", len(indices))
    nodes = [
        {"mesh": 0},
        {"children": [2]},
        {"translation": [0.0, 1.0, 0.0]},
        {"translation": [0.0, 1.0, 4.0], "camera": 0},
        {"rotation": [-0.5, 0.0, 0.0, math.sqrt(0.75)], "extensions": {"KHR_lights_punctual": {"light": 0}}},
    ]
    d = {"asset": {"version": "2.0"}, "scenes": [{"nodes": [0, 1, 3, 4]}], "nodes": nodes}
    if skinned:
        attributes["JOINTS_0"] = accessor("H", joints, 5123, "VEC4", n)
        attributes["WEIGHTS_0"] = accessor("f", weights, 5126, "VEC4", n)
        identity = [1.0, 0, 0, 0, 0, 1.0, 0, 0, 0, 0, 1.0, 0, 0, 0, 0, 1.0]
        arm_bind = identity[:13] + [-1.0] + identity[14:]
        nodes[0]["skin"] = 0
        d["skins"] = [{"joints": [1, 2], "inverseBindMatrices": accessor("f", identity + arm_bind, 5126, "MAT4", 2)}]
        times = accessor("f", [0.0, 2.0], 5126, "SCALAR", 2)
        turn = accessor("f", quarter_turn_z(0) + quarter_turn_z(90), 5126, "VEC4", 2)
        d["animations"] = [{"samplers": [{"input": times, "output": turn}], "channels": [{"sampler": 0, "target": {"node": 2, "path": "rotation"}}]}]
    blob = b"".join(blobs)
    d.update(
        meshes=[{"primitives": [{"attributes": attributes, "indices": index}]}],
        cameras=[{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.01}}],
        extensions={"KHR_lights_punctual": {"lights": [{"type": "directional", "intensity": 3.0}]}},
        extensionsUsed=["KHR_lights_punctual"],
        buffers=[{"byteLength": len(blob), "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode()}],
        bufferViews=views,
        accessors=accessors,
    )
    return d


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rings", type=int, default=200)
    ap.add_argument("--segments", type=int, default=125)
    ap.add_argument("--spp", type=int, default=32)
    ap.add_argument("--resolution", type=int, default=128)
    ap.add_argument("--threads", type=int, default=None)
    args = ap.parse_args()
    frames = list(range(0, 60, 6))
    print(machine_line())
    print(f"cylinder of {2 * args.rings * args.segments} triangles, {len(frames)} frames at {args.resolution}², {args.spp} spp")
    print("| mesh | shutter | load s | first render s | second render s | second / static |")
    print("|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        baseline = {}
        for skinned in (False, True):
            path = Path(tmp) / f"cylinder_{int(skinned)}.gltf"
            path.write_text(json.dumps(cylinder(args.rings, args.segments, skinned)))
            for shutter in (0.0, 0.5):
                start = time.perf_counter()
                scene = pathsweep.load_scene(path)
                loaded = time.perf_counter()
                times = []
                for _ in range(2):
                    t = time.perf_counter()
                    pathsweep.render(scene, frames, resolution=(args.resolution, args.resolution), spp=args.spp, shutter=shutter, threads=args.threads)
                    times.append(time.perf_counter() - t)
                if not skinned:
                    baseline[shutter] = times[1]
                ratio = times[1] / baseline[shutter]
                name = "skinned" if skinned else "static"
                print(f"| {name} | {shutter} | {loaded - start:.2f} | {times[0]:.2f} | {times[1]:.2f} | {ratio:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
