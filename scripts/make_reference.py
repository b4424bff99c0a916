"""Render a Mitsuba 3 reference: mean, variance of the mean, noise level.

Of the static Cornell box by default (built by ``scripts/mitsuba_scene.py``), or of any glTF file
that ``scripts/mitsuba_gltf.py`` maps (``--gltf FILE``, at ``--frame`` / ``--fps``, with pathsweep's
``--environment`` and ``--environment-rotation``).

Writes into ``references/cornell_static_64/`` (by default):

* ``mean.exr``      the reference image, RGB float32, row 0 at the top;
* ``variance.exr``  per pixel and channel, the variance OF THE MEAN in ``mean.exr``:
                    the sample variance of the independent batch means divided by the number of
                    batches (the per-sample variance is ``variance * spp``);
* ``meta.json``     how it was made (spp, batches, seeds, depth, variant, versions, scene file and
                    its sha256, wall time, per-channel means);
* ``noise_64spp.json``  Mitsuba's noise at 64 spp, measured from independent 64 spp renders: per
                    channel, the mean over pixels of the per-pixel variance of a 64 spp estimate,
                    next to the same quantity predicted from the reference variance
                    (``--noise-renders 0`` leaves it out).

Each batch is one ``mi.render(scene, spp=spp_per_batch, seed=seed + b)`` call; the independent
sampler hashes the seed, so different seeds give independent streams. Runs with llvm_ad_rgb when it
works, else scalar_rgb. The default (131072 spp in 256 batches at 64x64) takes about 6 minutes on
2 cores with llvm_ad_rgb.

Usage::

    python scripts/make_reference.py                       # the committed reference
    python scripts/make_reference.py --spp 4096 --batches 16 --out-dir /tmp/ref   # a quick one
    python scripts/make_reference.py --gltf scenes/features/punctual.gltf --frame 10 \
        --resolution 64x64 --spp 65536 --batches 64 --noise-renders 0 --out-dir references/features/punctual
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import mitsuba_gltf
import mitsuba_scene
from exr_io import write_rgb

REPO_ROOT = mitsuba_scene.REPO_ROOT


def _channel_dict(values) -> dict:
    return {c: float(v) for c, v in zip("RGB", values, strict=True)}


def _repo_relative(path: Path) -> str:
    try:
        return path.resolve().relative_to(REPO_ROOT).as_posix()
    except ValueError:
        return str(path)


def _integrator_name(scene) -> str:
    """The plugin name (``path``, ``volpath``) of the scene's integrator, from its class name."""
    class_name = str(scene.integrator()).split("[")[0].strip()
    return {"PathIntegrator": "path", "VolumetricSimplePathIntegrator": "volpath"}.get(class_name, class_name)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out-dir", default=str(REPO_ROOT / "references" / "cornell_static_64"))
    parser.add_argument("--resolution", default="64", help="N (square) or WxH")
    parser.add_argument("--gltf", default=None, help="a glTF file to render instead of the Cornell box")
    parser.add_argument("--frame", type=int, default=0, help="with --gltf: the frame (t = frame / fps)")
    parser.add_argument("--fps", type=float, default=30.0)
    parser.add_argument("--environment", default=None, help="with --gltf: R,G,B or an equirectangular image")
    parser.add_argument("--environment-rotation", type=float, default=0.0)
    parser.add_argument("--spp", type=int, default=131072, help="total samples per pixel")
    parser.add_argument("--batches", type=int, default=256, help="independent batches (>= 2)")
    parser.add_argument("--max-depth", type=int, default=8)
    parser.add_argument("--rr-depth", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0, help="batch b uses seed + b")
    parser.add_argument("--noise-spp", type=int, default=64)
    parser.add_argument("--noise-renders", type=int, default=32)
    parser.add_argument("--noise-seed", type=int, default=1_000_000, help="noise render i uses noise-seed + i")
    parser.add_argument("--variant", default=None, help="Mitsuba variant (default: llvm_ad_rgb, else scalar_rgb)")
    args = parser.parse_args(argv)
    if args.batches < 2 or args.spp % args.batches:
        parser.error("--batches must be >= 2 and divide --spp")
    spp_per_batch = args.spp // args.batches
    width, height = (
        (int(v) for v in args.resolution.lower().split("x"))
        if "x" in args.resolution.lower()
        else (int(args.resolution),) * 2
    )

    mi = mitsuba_scene.set_variant((args.variant,) if args.variant else ("llvm_ad_rgb", "scalar_rgb"))
    import drjit as dr

    out_dir = Path(args.out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if args.gltf:
        scene_path = Path(args.gltf).resolve()
        environment = mitsuba_gltf.parse_environment(args.environment)

        def load_scene(spp: int):
            return mitsuba_gltf.load(
                scene_path, resolution=(width, height), spp=spp, max_depth=args.max_depth,
                rr_depth=args.rr_depth, time_s=args.frame / args.fps, environment=environment,
                environment_rotation_deg=args.environment_rotation,
            )  # fmt: skip
    else:
        scene_path = REPO_ROOT / mitsuba_scene.SCENE_FILE

        def load_scene(spp: int):
            return mitsuba_scene.load((width, height), spp, args.max_depth, args.rr_depth)

    scene = load_scene(spp_per_batch)
    print(
        f"variant {mi.variant()}, {width}x{height}, {args.spp} spp in "
        f"{args.batches} batches of {spp_per_batch}, max_depth {args.max_depth}",
        flush=True,
    )

    # Warm-up (JIT compilation for llvm); not part of the estimate.
    mi.render(scene, spp=1, seed=2**31 - 1)

    # ---- Reference mean and variance of the mean ----------------------------------------------
    mean, m2, seconds = mitsuba_scene.render_batches(mi, scene, args.batches, spp_per_batch, args.seed, "reference")
    batch_var = m2 / (args.batches - 1)  # variance of one batch mean
    var_of_mean = batch_var / args.batches
    write_rgb(out_dir / "mean.exr", mean.astype(np.float32))
    write_rgb(out_dir / "variance.exr", var_of_mean.astype(np.float32))
    channel_means = mean.reshape(-1, 3).mean(axis=0)
    print(
        f"reference: {seconds:.1f} s, {args.spp * width * height / seconds / 1e6:.2f} Msamples/s, "
        f"mean RGB {channel_means}",
        flush=True,
    )

    # ---- Noise at low spp ----------------------------------------------------------------------
    noise = None
    if args.noise_renders > 0:
        noise_scene = load_scene(args.noise_spp)
        n_mean, n_m2, n_seconds = mitsuba_scene.render_batches(
            mi, noise_scene, args.noise_renders, args.noise_spp, args.noise_seed, f"noise {args.noise_spp} spp"
        )
        per_pixel_var = n_m2 / (args.noise_renders - 1)
        predicted = var_of_mean * args.spp / args.noise_spp  # per-sample variance / noise spp
        # Pixels that see the light (or partly cover its edge) dominate a plain mean over pixels; the
        # masked figures leave out every pixel whose reference mean reaches 1 in any channel.
        dim = (mean.max(axis=2) < 1.0).reshape(-1)
        noise = {
            "spp": args.noise_spp,
            "renders": args.noise_renders,
            "seeds": [args.noise_seed, args.noise_seed + args.noise_renders - 1],
            "definition": (
                "per pixel and channel, the sample variance (ddof=1) over the independent renders of a "
                f"{args.noise_spp} spp estimate; then the mean (and median) over all pixels; "
                "predicted_* = reference variance of the mean * reference spp / noise spp"
            ),
            "mean_pixel_variance": _channel_dict(per_pixel_var.reshape(-1, 3).mean(axis=0)),
            "median_pixel_variance": _channel_dict(np.median(per_pixel_var.reshape(-1, 3), axis=0)),
            "predicted_mean_pixel_variance_from_reference": _channel_dict(predicted.reshape(-1, 3).mean(axis=0)),
            "dim_pixels": {
                "definition": "pixels whose reference mean (mean.exr) is below 1.0 in every channel",
                "count": int(dim.sum()),
                "mean_pixel_variance": _channel_dict(per_pixel_var.reshape(-1, 3)[dim].mean(axis=0)),
                "predicted_mean_pixel_variance_from_reference": _channel_dict(
                    predicted.reshape(-1, 3)[dim].mean(axis=0)
                ),
            },
            "mean_of_renders": _channel_dict(n_mean.reshape(-1, 3).mean(axis=0)),
            "resolution": [width, height],
            "max_depth": args.max_depth,
            "rr_depth": args.rr_depth,
            "variant": mi.variant(),
            "wall_time_s": n_seconds,
        }
        (
            out_dir / "noise_64spp.json" if args.noise_spp == 64 else out_dir / f"noise_{args.noise_spp}spp.json"
        ).write_text(json.dumps(noise, indent=2) + "\n")

    meta = {
        "renderer": "mitsuba",
        "mitsuba_version": mi.__version__,
        "drjit_version": dr.__version__,
        "variant": mi.variant(),
        "threads": dr.thread_count(),
        "scene_file": _repo_relative(scene_path),
        "scene_file_sha256": hashlib.sha256(scene_path.read_bytes()).hexdigest() if scene_path.exists() else None,
        "scene_generator": (
            "the glTF file, via scripts/mitsuba_gltf.py"
            if args.gltf
            else "scenes/cornell.py (build_scene(static=True)), via scripts/mitsuba_scene.py"
        ),  # fmt: skip
        "resolution": [width, height],
        "spp": args.spp,
        "batches": args.batches,
        "spp_per_batch": spp_per_batch,
        "seed": args.seed,
        "batch_seeds": [args.seed, args.seed + args.batches - 1],
        "max_depth": args.max_depth,
        "rr_depth": args.rr_depth,
        "integrator": _integrator_name(scene),
        "sampler": "independent",
        "rfilter": "box",
        "image_orientation": "row 0 at the top",
        "mean": "mean.exr: mean over all samples (RGB float32)",
        "variance": (
            "variance.exr: variance of the mean per pixel and channel = sample variance (ddof=1) of the "
            "batch means / batches; per-sample variance = variance * spp"
        ),
        "channel_means": _channel_dict(channel_means),
        "wall_time_s": seconds,
        "samples_per_second": args.spp * width * height / seconds,
        "command": " ".join(["python scripts/make_reference.py", *(argv if argv is not None else sys.argv[1:])]),
    }
    if args.gltf:
        # What `pathsweep render` needs to render the same image (tests read these).
        meta.update(
            frame=args.frame, fps=args.fps, time_s=args.frame / args.fps, environment=args.environment,
            environment_rotation_deg=args.environment_rotation,
        )  # fmt: skip
    (out_dir / "meta.json").write_text(json.dumps(meta, indent=2) + "\n")
    for key in ("mean_pixel_variance", "predicted_mean_pixel_variance_from_reference") if noise else ():
        print(f"noise {key}: all {noise[key]}, dim {noise['dim_pixels'][key]}")
    print(f"wrote {out_dir}")


if __name__ == "__main__":
    main()
