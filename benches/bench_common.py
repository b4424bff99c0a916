"""What the benchmark scripts share: running one renderer in its own subprocess, and tables."""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
SCRIPTS = REPO_ROOT / "scripts"


def run_worker(cmd: list[str], label: str, variant: str = "") -> dict:
    """Runs a worker command, which prints one JSON object on its last line, and returns it.

    For an LLVM variant of Mitsuba, ``DRJIT_LIBLLVM_PATH`` is set to the shared libLLVM that
    ``scripts/mitsuba_scene.py`` finds, unless it is set already.
    """
    env = dict(os.environ)
    if variant.startswith("llvm") and "DRJIT_LIBLLVM_PATH" not in env:
        sys.path.insert(0, str(SCRIPTS))
        from mitsuba_scene import find_libllvm

        lib = find_libllvm()
        if lib:
            env["DRJIT_LIBLLVM_PATH"] = lib
    proc = subprocess.run(cmd, check=False, capture_output=True, text=True, env=env, cwd=REPO_ROOT)
    lines = proc.stdout.strip().splitlines()
    if proc.returncode != 0 or not lines:
        tail = (proc.stderr.strip() or proc.stdout.strip()).splitlines()[-1:] or ["no output"]
        raise RuntimeError(f"{label} worker failed ({proc.returncode}): {tail[0]}")
    return json.loads(lines[-1])


def start_mitsuba(variant: str, threads: int):
    """Mitsuba 3 with ``variant`` set, warnings only, on ``threads`` threads: (mitsuba, drjit,
    the ``scripts/mitsuba_scene`` module that builds the Cornell box)."""
    sys.path.insert(0, str(SCRIPTS))
    import mitsuba_scene

    mi = mitsuba_scene.set_variant((variant,))
    import drjit as dr

    mi.set_log_level(mi.LogLevel.Warn)
    dr.set_thread_count(threads)
    return mi, dr, mitsuba_scene


def import_pathsweep():
    """The pathsweep package: installed, or else from this checkout's ``python/`` folder."""
    try:
        import pathsweep
    except ImportError:
        sys.path.insert(0, str(REPO_ROOT / "python"))
        import pathsweep
    return pathsweep


def text_table(rows: list[tuple[str, ...]]) -> str:
    """Rows of cells as aligned columns, the first row a header underlined with dashes."""
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)) for row in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def machine() -> dict:
    """The CPU model, its logical cores and the widest vector set it has: the render
    benchmark's answer depends on these (Dr.Jit shades 16 lanes with AVX-512, 8 with AVX2)."""
    model, flags = platform.processor() or platform.machine(), set()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            if key.strip() == "model name":
                model = value.strip()
            elif key.strip() in ("flags", "Features"):
                flags = set(value.split())
                break  # the first processor describes them all
    except OSError:
        pass
    widest = (("avx512f", "AVX-512"), ("avx2", "AVX2"), ("sse4_2", "SSE4.2"), ("asimd", "NEON"))
    vectors = next((name for flag, name in widest if flag in flags), "?")
    return {"cpu": model, "logical_cores": os.cpu_count(), "vectors": vectors}


def machine_line() -> str:
    m = machine()
    return f"machine: {m['cpu']}, {m['logical_cores']} logical cores, {m['vectors']}"
