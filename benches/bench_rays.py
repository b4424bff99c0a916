"""Benchmark: ray queries alone on the static Cornell box, Mitsuba 3 against pathsweep, same rays.

Where ``bench_mitsuba.py`` times whole renders, this times the acceleration structures by
themselves, so a gap between the renderers can be placed: in tracing or in shading. The rays
(``--rays``, fixed seed) start at uniform points of the box's bounds and go in uniform directions,
as incoherent as a path tracer's bounces. Each renderer, in its own subprocess, answers
closest-hit queries (Mitsuba: ``Scene.ray_intersect_preliminary``, no surface interaction;
pathsweep: ``trace_rays``) and occlusion queries with an unbounded segment (``Scene.ray_test``;
``occluded``), on 1 thread and on all; the figure is the best of ``--repeats`` runs after a
warm-up (which, for llvm_ad_rgb, compiles the kernels). Both renderers trace the same triangles
(``scripts/mitsuba_scene.py`` writes the scene's meshes for Mitsuba), and the table ends with how
often their answers agree. This is a benchmark, not a test: it asserts nothing.

Usage::

    .venv/bin/python benches/bench_rays.py [--rays 1048576] [--repeats 5] [--threads N]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from bench_common import REPO_ROOT, import_pathsweep, machine, machine_line, run_worker, start_mitsuba, text_table

SCENE_FILE = REPO_ROOT / "scenes" / "cornell_static.gltf"


def make_rays(n: int, seed: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """Origins uniform in 98 % of the box [-1, 1]^3, directions uniform on the sphere."""
    rng = np.random.default_rng(seed)
    origins = rng.uniform(-0.98, 0.98, (n, 3)).astype(np.float32)
    d = rng.normal(size=(n, 3))
    return origins, (d / np.linalg.norm(d, axis=1, keepdims=True)).astype(np.float32)


def best_of(repeats: int, query) -> tuple[float, np.ndarray]:
    """The fastest of a warm-up and `repeats` timed calls of `query`, and its answer."""
    answer = query()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        answer = query()
        times.append(time.perf_counter() - start)
    return min(times), answer


# ---------------------------------------------------------------------------------------------
# Workers (run in a subprocess; print one JSON object on the last stdout line)
# ---------------------------------------------------------------------------------------------


def worker_mitsuba(args, origins, directions) -> dict:
    mi, dr, mitsuba_scene = start_mitsuba(args.variant, args.threads)
    scene = mitsuba_scene.load(16, 1, 8)
    if mi.variant().startswith("scalar"):
        # One ray per call in the scalar variants, from Python: timed on the first 20 000 rays
        # only (and the figure is mostly Python's).
        count = min(len(origins), 20000)
        rays = [
            mi.Ray3f(mi.Point3f(*map(float, o)), mi.Vector3f(*map(float, d)))
            for o, d in zip(origins[:count], directions[:count], strict=True)
        ]

        def closest():
            return np.array([scene.ray_intersect_preliminary(r).t for r in rays], np.float32)

        def blocked():
            return np.array([scene.ray_test(r) for r in rays], bool)
    else:
        count = len(origins)
        ray = mi.Ray3f(
            mi.Point3f(*(origins[:, i] for i in range(3))), mi.Vector3f(*(directions[:, i] for i in range(3)))
        )
        dr.eval(ray)

        def closest():
            t = scene.ray_intersect_preliminary(ray).t
            dr.eval(t)
            dr.sync_thread()
            return np.array(t, np.float32)

        def blocked():
            m = scene.ray_test(ray)
            dr.eval(m)
            dr.sync_thread()
            return np.array(m, bool)

    closest_s, t = best_of(args.repeats, closest)
    occlusion_s, b = best_of(args.repeats, blocked)
    np.save(args.out / f"{args.variant}-{args.threads}.npy", t)
    return {
        "renderer": "mitsuba",
        "variant": mi.variant(),
        "version": mi.__version__,
        "threads": dr.thread_count(),
        "rays": count,
        "closest_s": closest_s,
        "occlusion_s": occlusion_s,
        "hit_fraction": float(np.isfinite(t).mean()),
        "blocked_fraction": float(b.mean()),
    }


def worker_pathsweep(args, origins, directions) -> dict:
    pathsweep = import_pathsweep()
    scene = pathsweep.load_scene(SCENE_FILE)
    closest_s, hits = best_of(
        args.repeats, lambda: pathsweep.trace_rays(scene, origins, directions, threads=args.threads)
    )
    occlusion_s, b = best_of(args.repeats, lambda: pathsweep.occluded(scene, origins, directions, threads=args.threads))
    np.save(args.out / f"pathsweep-{args.threads}.npy", hits.t)
    return {
        "renderer": "pathsweep",
        "variant": "trace_rays",
        "version": pathsweep.__version__,
        "threads": args.threads,
        "rays": len(origins),
        "closest_s": closest_s,
        "occlusion_s": occlusion_s,
        "hit_fraction": float(np.isfinite(hits.t).mean()),
        "blocked_fraction": float(b.mean()),
    }


# ---------------------------------------------------------------------------------------------
# Driver
# ---------------------------------------------------------------------------------------------


def spawn_worker(kind: str, variant: str, threads: int, args, out: Path) -> dict:
    cmd = [
        sys.executable, str(Path(__file__).resolve()), "--worker", kind, "--variant", variant,
        "--rays", str(args.rays), "--repeats", str(args.repeats), "--threads", str(threads), "--out", str(out),
    ]  # fmt: skip
    return run_worker(cmd, f"{kind} {variant}".strip(), variant)


def agreement(a: np.ndarray, b: np.ndarray) -> str:
    """How often two renderers' closest-hit distances agree, over the rays both traced."""
    n = min(len(a), len(b))
    a, b = a[:n], b[:n]
    same_hit = np.isfinite(a) == np.isfinite(b)
    both = np.isfinite(a) & np.isfinite(b)
    close = np.abs(a[both] - b[both]) <= 1e-4 * np.maximum(1.0, np.abs(b[both]))
    return f"hit/miss agree on {same_hit.mean():.4%} of {n} rays, t within 1e-4 on {close.mean():.4%} of the hits"


def table(results: list[dict]) -> str:
    def base(threads: int) -> dict | None:
        return next((r for r in results if r["variant"] == "llvm_ad_rgb" and r["threads"] == threads), None)

    rows = [
        (
            "renderer",
            "variant",
            "threads",
            "closest hit Mray/s",
            "occlusion Mray/s",
            "closest / llvm",
            "occlusion / llvm",
        )
    ]
    for r in results:
        closest, occlusion = r["rays"] / r["closest_s"] / 1e6, r["rays"] / r["occlusion_s"] / 1e6
        b = base(r["threads"])
        ratios = (
            (
                f"{b['closest_s'] / b['rays'] / (r['closest_s'] / r['rays']):.2f}",
                f"{b['occlusion_s'] / b['rays'] / (r['occlusion_s'] / r['rays']):.2f}",
            )
            if b
            else ("-", "-")
        )
        rows.append((r["renderer"], r["variant"], str(r["threads"]), f"{closest:.2f}", f"{occlusion:.2f}", *ratios))
    return text_table(rows)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rays", type=int, default=1 << 20)
    parser.add_argument("--repeats", type=int, default=5, help="timed runs after the warm-up (the best is shown)")
    parser.add_argument("--threads", type=int, default=os.cpu_count(), help="the second thread count (the first is 1)")
    parser.add_argument("--json", default=None, help="also write the raw results here")
    parser.add_argument("--worker", default=None, help=argparse.SUPPRESS)
    parser.add_argument("--variant", default="", help=argparse.SUPPRESS)
    parser.add_argument("--out", default=None, type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)

    if args.worker:
        origins, directions = make_rays(args.rays)
        worker = {"mitsuba": worker_mitsuba, "pathsweep": worker_pathsweep}[args.worker]
        print(json.dumps(worker(args, origins, directions)))
        return

    print(
        f"Ray queries on the static Cornell box: {args.rays} incoherent rays, best of {args.repeats} after a warm-up",
        flush=True,
    )
    print(machine_line(), flush=True)
    results, notes = [], []
    with tempfile.TemporaryDirectory(prefix="pathsweep-bench-rays-") as tmp:
        out = Path(tmp)
        for threads in sorted({1, args.threads}):
            for kind, variant in (("mitsuba", "scalar_rgb"), ("mitsuba", "llvm_ad_rgb"), ("pathsweep", "")):
                try:
                    results.append(spawn_worker(kind, variant, threads, args, out))
                except RuntimeError as exc:
                    notes.append(str(exc))
        answers = {p.stem: np.load(p) for p in out.glob("*.npy")}
    print(table(results))
    ours = answers.get(f"pathsweep-{args.threads}")
    for other in ("llvm_ad_rgb", "scalar_rgb"):
        theirs = answers.get(f"{other}-{args.threads}")
        if ours is not None and theirs is not None:
            print(f"pathsweep vs {other}: {agreement(ours, theirs)}")
    for note in notes:
        print(f"note: {note}")
    if args.json:
        Path(args.json).write_text(
            json.dumps(
                {"settings": {k: str(v) for k, v in vars(args).items()}, "machine": machine(), "results": results, "notes": notes}, indent=2
            )
        )


if __name__ == "__main__":
    main()
