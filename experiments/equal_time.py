#!/usr/bin/env python3
"""Equal-time comparison of the rendering methods pathsweep has, on the scene suite.

For every scene: a high-sample reference (`pathsweep reference`), then each method under the same
wall-clock budget per frame sequence (`pathsweep render --time-budget`), `pathsweep compare`
against the reference, and one `pathsweep report` page per scene plus a summary table (markdown)
of error and flicker. Adding a method is adding a line to METHODS.

Default scale (256×256, 13 frames per scene over 2 s) runs in well under an hour on 2 cores:
    python experiments/equal_time.py --out experiments/out
A smoke run:  python experiments/equal_time.py --out /tmp/exp --quick
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# name, extra flags for `pathsweep render`, fraction of the scene's budget it gets.
METHODS = [
    ("pt", ["--method", "pt"], 1.0),
    ("pt-no-nee", ["--method", "pt", "--no-nee"], 1.0),
    ("pt-half-time", ["--method", "pt"], 0.5),
    ("pt-quarter-time", ["--method", "pt"], 0.25),
    ("lt", ["--method", "lt"], 1.0),
]

SCENES = ["cornell", "room", "chess", "basement"]


def pathsweep(*args: str) -> None:
    exe = Path(sys.executable).with_name("pathsweep")
    cmd = [str(exe), *args]
    print("$", " ".join(cmd), flush=True)
    subprocess.run(cmd, check=True)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--quick", action="store_true", help="64×64, 4 frames, tiny budgets (a smoke test)")
    p.add_argument("--scenes", nargs="*", default=SCENES)
    p.add_argument("--resolution", default=None)
    p.add_argument("--fps", type=float, default=6.0, help="frames per second of the compared sequence")
    p.add_argument("--frames", default="0:13", help="frames at --fps (default: 2 s at 6 fps)")
    p.add_argument("--budget", type=float, default=40.0, help="seconds for the full-time methods, per scene")
    p.add_argument("--reference-spp", type=int, default=256)
    args = p.parse_args(argv)
    if args.quick:
        args.resolution = args.resolution or "64x64"
        args.frames, args.budget, args.reference_spp = "0:4", 2.0, 64
    resolution = args.resolution or "256x256"

    rows = []
    started = time.monotonic()
    for name in args.scenes:
        scene = ROOT / "scenes" / f"{name}.gltf"
        if not scene.exists():
            print(f"skipping {name}: {scene} not found", file=sys.stderr)
            continue
        base = args.out / name
        common = ["--resolution", resolution, "--fps", str(args.fps), "--frames", args.frames]
        ref = base / "reference"
        t0 = time.monotonic()
        pathsweep("reference", str(scene), "--out", str(ref), "--spp", str(args.reference_spp), *common)
        ref_time = time.monotonic() - t0
        runs = []
        for method, flags, share in METHODS:
            out = base / method
            pathsweep(
                "render", str(scene), "--out", str(out), "--time-budget", f"{args.budget * share:g}", *common, *flags
            )
            pathsweep("compare", str(out), str(ref))
            metrics = json.loads((out / "metrics.json").read_text())
            report = json.loads((out / "render.json").read_text())
            spp = report["frames"][0].get("spp") if report.get("frames") else None
            rows.append(
                {
                    "scene": name,
                    "method": method,
                    "budget_s": args.budget * share,
                    "spp": spp,
                    "relmse": metrics["relmse"],
                    "flip": metrics["flip"],
                    "flicker": metrics["flicker"],
                    "flicker_flip": metrics["flicker_flip"],
                }
            )
            runs.append(str(out))
        pathsweep(
            "report",
            *runs,
            "--reference",
            str(ref),
            "--out",
            str(base / "report.html"),
            "--title",
            f"{name}: equal time",
        )
        print(f"{name}: reference {ref_time:.0f} s", flush=True)

    lines = [
        "| scene | method | budget s | spp reached | relMSE | FLIP | flicker | flicker (FLIP) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['scene']} | {r['method']} | {r['budget_s']:g} | {r['spp']} | {r['relmse']:.4g} | {r['flip']:.4g} | "
            f"{r['flicker']:.4g} | {r['flicker_flip']:.4g} |"
        )
    table = "\n".join(lines)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "summary.md").write_text(table + "\n")
    (args.out / "summary.json").write_text(json.dumps(rows, indent=2))
    print(table)
    print(f"total {time.monotonic() - started:.0f} s; reports in {args.out}/*/report.html")
    return 0


if __name__ == "__main__":
    sys.exit(main())
