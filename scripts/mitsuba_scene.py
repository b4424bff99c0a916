"""The Cornell box of ``scenes/cornell.py`` as a Mitsuba 3 scene (static, or the animation at one time).

Every triangle, material and camera parameter comes from ``scenes/cornell.build_scene(static=True)``;
nothing about the scene is restated here. The meshes are baked to world space at t = 0 and written
as binary PLY files, then loaded by Mitsuba:

* diffuse materials -> ``diffuse`` with the glTF base colour as reflectance (pure Lambert);
* glass -> ``dielectric`` with ``int_ior`` = glTF ior and ``ext_ior`` 1.0;
* emissive materials -> an ``area`` emitter with radiance = emissiveFactor x emissive strength on
  top of their diffuse BSDF (Mitsuba emits on the side of the face normal cross(p1-p0, p2-p0),
  which is glTF's front face);
* the glTF camera (looks down local -Z, +Y up) -> ``perspective`` with ``fov_axis`` 'y' and
  ``to_world = look_at(origin, origin + forward, up)``;
* ``hdrfilm`` (RGB, float32, box filter), ``independent`` sampler, ``path`` integrator.

Only the sphere keeps its vertex normals (smooth shading, as in the glTF); the flat meshes are
given none, so Mitsuba uses the geometric normal, which equals their glTF normals.

Usage from Python::

    import mitsuba_scene                  # with scripts/ on sys.path
    mi = mitsuba_scene.set_variant()      # llvm_ad_rgb if it works, else scalar_rgb
    scene = mitsuba_scene.load(resolution=64, spp=64, max_depth=8)
    image = mi.render(scene, seed=0)      # (H, W, 3), row 0 at the top

Run as a script to render a quick preview: ``python scripts/mitsuba_scene.py --spp 64 --png /tmp/x.png``.
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO_ROOT = Path(__file__).resolve().parent.parent
SCENE_MODULE_PATH = REPO_ROOT / "scenes" / "cornell.py"
SCENE_FILE = "scenes/cornell_static.gltf"

#: Where Debian and LLVM's own packages put the shared LLVM library Dr.Jit's LLVM backend needs.
LLVM_CANDIDATES = (
    "/usr/lib/llvm-19/lib/libLLVM-19.so",
    "/usr/lib/llvm-19/lib/libLLVM.so.19.1",
    "/usr/lib/llvm-19/lib/libLLVM.so",
    "/usr/lib/x86_64-linux-gnu/libLLVM-19.so",
    "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1",
    "/usr/lib/llvm-18/lib/libLLVM-18.so",
    "/usr/lib/x86_64-linux-gnu/libLLVM-18.so",
    "/usr/lib/llvm-15/lib/libLLVM-15.so",
    "/usr/lib/x86_64-linux-gnu/libLLVM-15.so",
    "/usr/lib/llvm-14/lib/libLLVM-14.so",
    "/usr/lib/x86_64-linux-gnu/libLLVM-14.so",
)


def load_cornell_module():
    """Import ``scenes/cornell.py`` (not a package) by path."""
    name = "pathsweep_scene_cornell"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, SCENE_MODULE_PATH)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses look their module up while the class is built
    spec.loader.exec_module(module)
    return module


def find_libllvm() -> str | None:
    """Path of a shared LLVM library for Dr.Jit, honouring an existing DRJIT_LIBLLVM_PATH."""
    env = os.environ.get("DRJIT_LIBLLVM_PATH")
    if env and Path(env).exists():
        return env
    for candidate in LLVM_CANDIDATES:
        if Path(candidate).exists():
            return candidate
    return None


def set_variant(preferred: tuple[str, ...] = ("llvm_ad_rgb", "scalar_rgb")):
    """Import Mitsuba and select the first variant of ``preferred`` that works; returns ``mi``.

    DRJIT_LIBLLVM_PATH must be set before Dr.Jit initialises its LLVM backend, so this sets it
    (from :func:`find_libllvm`) before importing Mitsuba.
    """
    lib = find_libllvm()
    if lib and "DRJIT_LIBLLVM_PATH" not in os.environ:
        os.environ["DRJIT_LIBLLVM_PATH"] = lib
    import mitsuba as mi

    errors = []
    for variant in preferred:
        try:
            mi.set_variant(variant)
            if variant.startswith("llvm"):
                import drjit as dr

                dr.eval(dr.arange(mi.Float, 4) * 2)  # fails here if LLVM cannot be loaded
            return mi
        except Exception as exc:  # noqa: BLE001 - try the next variant
            errors.append(f"{variant}: {exc}")
    raise RuntimeError("no usable Mitsuba variant: " + "; ".join(errors))


def write_ply(
    path: Path, positions: np.ndarray, indices: np.ndarray, normals: np.ndarray | None, uvs: np.ndarray | None = None
) -> None:
    """Binary little-endian PLY with float32 vertices (normals, texture coordinates) and uint32 triangles."""
    n_v, n_f = len(positions), len(indices)
    header = ["ply", "format binary_little_endian 1.0", f"element vertex {n_v}"]
    header += [f"property float {c}" for c in "xyz"]
    columns = [positions.astype("<f4")]
    if normals is not None:
        header += [f"property float {c}" for c in ("nx", "ny", "nz")]
        columns.append(normals.astype("<f4"))
    if uvs is not None:
        header += ["property float u", "property float v"]
        columns.append(uvs.astype("<f4"))
    header += [f"element face {n_f}", "property list uchar uint vertex_indices", "end_header"]
    vertex_data = np.ascontiguousarray(np.concatenate(columns, axis=1), dtype="<f4")
    face_dtype = np.dtype([("n", "u1"), ("i", "<u4", (3,))])
    faces = np.empty(n_f, face_dtype)
    faces["n"] = 3
    faces["i"] = indices.astype("<u4")
    with open(path, "wb") as f:
        f.write(("\n".join(header) + "\n").encode("ascii"))
        f.write(vertex_data.tobytes())
        f.write(faces.tobytes())


def _bsdf(material) -> dict:
    if material.kind == "diffuse":
        return {"type": "diffuse", "reflectance": {"type": "rgb", "value": [float(c) for c in material.base_color]}}
    if material.kind == "dielectric":
        return {"type": "dielectric", "int_ior": float(material.ior), "ext_ior": 1.0}
    raise ValueError(f"no Mitsuba mapping for material kind {material.kind!r}")


def render_batches(mi, scene, batches: int, spp: int, seed: int, label: str):
    """Welford mean and M2 (float64) over ``batches`` independent renders; returns (mean, m2, seconds)."""
    mean = m2 = None
    start = time.perf_counter()
    for b in range(batches):
        image = np.array(mi.render(scene, spp=spp, seed=seed + b), dtype=np.float64)
        if mean is None:
            mean, m2 = np.zeros_like(image), np.zeros_like(image)
        delta = image - mean
        mean += delta / (b + 1)
        m2 += delta * (image - mean)
        if (b + 1) % max(1, batches // 16) == 0 or b + 1 == batches:
            elapsed = time.perf_counter() - start
            eta = elapsed / (b + 1) * (batches - b - 1)
            print(f"  {label}: {b + 1}/{batches} batches, {elapsed:.0f} s, eta {eta:.0f} s", flush=True)
    return mean, m2, time.perf_counter() - start


def camera_to_world(camera, t: float = 0.0):
    """Mitsuba ``to_world`` of the glTF camera at time ``t``, and the fov in degrees (y axis)."""
    import mitsuba as mi

    origin, forward, up = camera.pose(t)
    to_world = mi.ScalarTransform4f().look_at(
        origin=[float(c) for c in origin],
        target=[float(c) for c in origin + forward],
        up=[float(c) for c in up],
    )
    return to_world, math.degrees(camera.yfov)


def scene_dict(
    mesh_dir: str | Path,
    resolution: int | tuple[int, int] = 64,
    spp: int = 64,
    max_depth: int = 8,
    rr_depth: int = 5,
    time_s: float | None = None,
) -> dict:
    """Mitsuba scene dictionary of the Cornell box; PLY files go to ``mesh_dir``.

    ``time_s`` None gives the static scene (``scenes/cornell_static.gltf``); a time gives the
    animated scene (``scenes/cornell.gltf``) frozen at that time. ``resolution`` is an int
    (square) or (width, height). The files must exist until ``mi.load_dict`` has returned.
    """
    cornell = load_cornell_module()
    scene = cornell.build_scene(static=time_s is None)
    t = 0.0 if time_s is None else float(time_s)
    width, height = (resolution, resolution) if isinstance(resolution, int) else resolution
    to_world, fov_deg = camera_to_world(scene.camera, t)

    out: dict = {
        "type": "scene",
        "integrator": {"type": "path", "max_depth": int(max_depth), "rr_depth": int(rr_depth)},
        "sensor": {
            "type": "perspective",
            "fov_axis": "y",
            "fov": fov_deg,
            "near_clip": float(scene.camera.znear),
            "far_clip": float(scene.camera.zfar),
            "to_world": to_world,
            "film": {
                "type": "hdrfilm",
                "width": int(width),
                "height": int(height),
                "pixel_format": "rgb",
                "component_format": "float32",
                "rfilter": {"type": "box"},
            },
            "sampler": {"type": "independent", "sample_count": int(spp)},
        },
    }
    mesh_dir = Path(mesh_dir)
    for obj in scene.objects:
        path = mesh_dir / f"{obj.name}.ply"
        smooth = obj.material.kind == "dielectric"
        write_ply(path, obj.world_positions(t), obj.indices, obj.world_normals(t) if smooth else None)
        shape: dict = {"type": "ply", "filename": str(path), "bsdf": _bsdf(obj.material)}
        if not smooth:
            shape["face_normals"] = True
        if obj.material.is_emissive:
            shape["emitter"] = {"type": "area", "radiance": {"type": "rgb", "value": list(obj.material.radiance)}}
        out[obj.name] = shape
    return out


def load(
    resolution: int | tuple[int, int] = 64,
    spp: int = 64,
    max_depth: int = 8,
    rr_depth: int = 5,
    time_s: float | None = None,
):
    """Load the Cornell box as a ``mi.Scene`` (call :func:`set_variant` first); see :func:`scene_dict`."""
    import mitsuba as mi

    with tempfile.TemporaryDirectory(prefix="pathsweep-mitsuba-") as tmp:
        return mi.load_dict(scene_dict(tmp, resolution, spp, max_depth, rr_depth, time_s))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="Render a quick Mitsuba preview of the static Cornell box.")
    parser.add_argument("--resolution", type=int, default=128)
    parser.add_argument("--spp", type=int, default=64)
    parser.add_argument("--max-depth", type=int, default=8)
    parser.add_argument("--time", type=float, default=None, help="animated scene at this time (s); default static")
    parser.add_argument("--variant", default=None, help="Mitsuba variant (default: llvm_ad_rgb, else scalar_rgb)")
    parser.add_argument("--png", default=None, help="write a tone-mapped (sRGB, clipped) PNG here")
    parser.add_argument("--exr", default=None, help="write the linear RGB image as EXR here")
    args = parser.parse_args(argv)

    mi = set_variant((args.variant,) if args.variant else ("llvm_ad_rgb", "scalar_rgb"))
    scene = load(args.resolution, args.spp, args.max_depth, time_s=args.time)
    image = np.array(mi.render(scene, seed=0), dtype=np.float32)
    print(f"variant {mi.variant()}: mean RGB {image.reshape(-1, 3).mean(axis=0)}")
    if args.exr:
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        from exr_io import write_rgb

        write_rgb(args.exr, image)
    if args.png:
        import matplotlib.image

        srgb = np.where(image <= 0.0031308, 12.92 * image, 1.055 * np.power(np.maximum(image, 0), 1 / 2.4) - 0.055)
        matplotlib.image.imsave(args.png, np.clip(srgb, 0.0, 1.0))


if __name__ == "__main__":
    main()
