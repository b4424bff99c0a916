"""Benchmark: the static Cornell box in Mitsuba 3 (scalar_rgb, llvm_ad_rgb) and in pathsweep.

Renders ``scenes/cornell_static.gltf`` (Mitsuba: the same scene built by
``scripts/mitsuba_scene.py``) at 256x256, 64 spp, max depth 8, on all cores, and prints a table:
renderer, variant, threads, wall seconds, samples per second, and wall time relative to
llvm_ad_rgb (warm). This is a benchmark, not a test: it asserts nothing.

Each renderer runs in its own subprocess, so Mitsuba variants and pathsweep do not share a
process. Mitsuba's timed figure is the render call alone, after a warm-up render (for llvm_ad_rgb
that warm-up compiles the kernels; its time is reported as the "incl. JIT" row). pathsweep runs
through its Python API (``pathsweep.load_scene`` + ``pathsweep.render``) if its compiled core is
importable, otherwise through the ``pathsweep render`` command line, whose ``render.json`` gives
the render time; if neither works the Mitsuba rows are printed with a note.

Usage::

    .venv/bin/python benches/bench_mitsuba.py [--resolution 256] [--spp 64] [--max-depth 8]
        [--repeats 3] [--threads N] [--pathsweep auto|api|cli|none] [--json results.json]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench_common import REPO_ROOT, import_pathsweep, machine, machine_line, run_worker, start_mitsuba, text_table

SCENE_FILE = REPO_ROOT / "scenes" / "cornell_static.gltf"


# ---------------------------------------------------------------------------------------------
# Workers (run in a subprocess; print one JSON object on the last stdout line)
# ---------------------------------------------------------------------------------------------


def worker_mitsuba(args) -> dict:
    mi, dr, mitsuba_scene = start_mitsuba(args.variant, args.threads)
    t0 = time.perf_counter()
    scene = mitsuba_scene.load(args.resolution, args.spp, args.max_depth)
    load_s = time.perf_counter() - t0

    def timed_render(seed: int) -> float:
        start = time.perf_counter()
        image = mi.render(scene, spp=args.spp, seed=seed)
        dr.eval(image)
        dr.sync_thread()
        return time.perf_counter() - start

    first_s = timed_render(0)  # llvm: includes tracing and compiling the kernels
    times = [timed_render(1 + i) for i in range(args.repeats)]
    return {
        "renderer": "mitsuba",
        "variant": mi.variant(),
        "version": mi.__version__,
        "threads": dr.thread_count(),
        "load_s": load_s,
        "first_render_s": first_s,
        "render_s": times,
    }


def worker_pathsweep_api(args) -> dict:
    pathsweep = import_pathsweep()
    t0 = time.perf_counter()
    scene = pathsweep.load_scene(SCENE_FILE)
    load_s = time.perf_counter() - t0
    times = []
    for i in range(args.repeats + 1):  # the first one is the warm-up, as for Mitsuba
        start = time.perf_counter()
        pathsweep.render(
            scene, frames=[0], resolution=(args.resolution, args.resolution), spp=args.spp,
            max_depth=args.max_depth, seed=i, threads=args.threads,
        )  # fmt: skip
        times.append(time.perf_counter() - start)
    return {
        "renderer": "pathsweep",
        "variant": "api",
        "version": getattr(pathsweep, "__version__", "?"),
        "threads": args.threads,
        "load_s": load_s,
        "first_render_s": times[0],
        "render_s": times[1:],
    }


def _pathsweep_cli() -> list[str]:
    exe = shutil.which(
        "pathsweep", path=os.pathsep.join([str(Path(sys.executable).parent), os.environ.get("PATH", "")])
    )
    return [exe] if exe else [sys.executable, "-m", "pathsweep.cli"]


def run_pathsweep_cli(args) -> dict:
    """``pathsweep render`` once per repeat; the render time is read from ``render.json``."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO_ROOT / "python"), env.get("PYTHONPATH")]))
    times, process_times, samples_per_s = [], [], []
    for i in range(args.repeats + 1):
        with tempfile.TemporaryDirectory(prefix="pathsweep-bench-") as tmp:
            out = Path(tmp) / "out"
            cmd = _pathsweep_cli() + [
                "render", str(SCENE_FILE), "--out", str(out),
                "--resolution", f"{args.resolution}x{args.resolution}", "--spp", str(args.spp),
                "--max-depth", str(args.max_depth), "--frames", "0:1", "--seed", str(i),
                "--threads", str(args.threads),
            ]  # fmt: skip
            start = time.perf_counter()
            proc = subprocess.run(cmd, check=False, capture_output=True, text=True, env=env, cwd=REPO_ROOT)
            process_times.append(time.perf_counter() - start)
            if proc.returncode != 0:
                tail = (proc.stderr.strip() or proc.stdout.strip()).splitlines()[-1:] or ["no output"]
                raise RuntimeError(f"`pathsweep render` failed ({proc.returncode}): {tail[0]}")
            report = json.loads((out / "render.json").read_text())
            frames = report.get("frames") or []
            wall = sum(float(f["wall_time_s"]) for f in frames) if frames else float(report["total_wall_time_s"])
            times.append(wall)
            samples_per_s.append(report.get("samples_per_second"))
    return {
        "renderer": "pathsweep",
        "variant": "cli",
        "version": "?",
        "threads": args.threads,
        "load_s": statistics.median(process_times) - statistics.median(times[1:] or times),
        "first_render_s": times[0],
        "render_s": times[1:] or times,
        "reported_samples_per_second": samples_per_s,
        "process_s": process_times,
    }


# ---------------------------------------------------------------------------------------------
# Driver
# ---------------------------------------------------------------------------------------------


def spawn_worker(kind: str, args, variant: str = "") -> dict:
    cmd = [
        sys.executable, str(Path(__file__).resolve()), "--worker", kind, "--variant", variant,
        "--resolution", str(args.resolution), "--spp", str(args.spp), "--max-depth", str(args.max_depth),
        "--repeats", str(args.repeats), "--threads", str(args.threads),
    ]  # fmt: skip
    return run_worker(cmd, " ".join(filter(None, [kind, variant])), variant)


def table(results: list[dict], pixels_x_spp: int) -> str:
    base = next((r for r in results if r["variant"] == "llvm_ad_rgb" and not r.get("incl_jit")), None)
    rows = [("renderer", "variant", "threads", "wall s", "samples/s", "wall / llvm_ad_rgb")]
    for r in results:
        wall = r["wall_s"]
        ratio = f"{wall / base['wall_s']:.2f}" if base else "-"
        rows.append((r["renderer"], r["label"], str(r["threads"]), f"{wall:.3f}", f"{pixels_x_spp / wall:.3e}", ratio))
    return text_table(rows)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--resolution", type=int, default=256)
    parser.add_argument("--spp", type=int, default=64)
    parser.add_argument("--max-depth", type=int, default=8)
    parser.add_argument("--repeats", type=int, default=3, help="timed renders after the warm-up (median is shown)")
    parser.add_argument("--threads", type=int, default=os.cpu_count(), help="threads for every renderer")
    parser.add_argument("--pathsweep", choices=("auto", "api", "cli", "none"), default="auto")
    parser.add_argument("--json", default=None, help="also write the raw results here")
    parser.add_argument("--worker", default=None, help=argparse.SUPPRESS)
    parser.add_argument("--variant", default="", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)

    if args.worker:
        worker = {"mitsuba": worker_mitsuba, "pathsweep-api": worker_pathsweep_api}[args.worker]
        print(json.dumps(worker(args)))
        return

    print(
        f"Cornell box (static), {args.resolution}x{args.resolution}, {args.spp} spp, max depth {args.max_depth}, "
        f"{args.threads} threads, median of {args.repeats} timed renders after one warm-up",
        flush=True,
    )
    print(machine_line(), flush=True)
    raw, results, notes = [], [], []
    for variant in ("scalar_rgb", "llvm_ad_rgb"):
        try:
            r = spawn_worker("mitsuba", args, variant)
        except RuntimeError as exc:
            notes.append(f"mitsuba {variant}: {exc}")
            continue
        raw.append(r)
        results.append({**r, "label": variant, "wall_s": statistics.median(r["render_s"])})
        if variant.startswith("llvm"):
            results.append({**r, "label": f"{variant} incl. JIT", "incl_jit": True, "wall_s": r["first_render_s"]})

    if args.pathsweep != "none":
        attempts = {"auto": ("api", "cli"), "api": ("api",), "cli": ("cli",)}[args.pathsweep]
        for how in attempts:
            try:
                r = spawn_worker("pathsweep-api", args) if how == "api" else run_pathsweep_cli(args)
            except (RuntimeError, OSError, KeyError, ValueError) as exc:
                notes.append(f"pathsweep ({how}): {exc}")
                continue
            raw.append(r)
            results.append({**r, "label": r["variant"], "wall_s": statistics.median(r["render_s"])})
            break
        else:
            notes.append("pathsweep: not benchmarked (package or compiled core not available)")

    print(table(results, args.resolution**2 * args.spp))
    for note in notes:
        print(f"note: {note}")
    if args.json:
        Path(args.json).write_text(json.dumps({"settings": vars(args), "machine": machine(), "results": raw, "notes": notes}, indent=2))


if __name__ == "__main__":
    main()
