"""The ``pathsweep`` command line: ``pathsweep info`` and ``pathsweep render``.

User errors are printed as one line, ``pathsweep: error: ...``, on stderr: exit status 2 for a
bad command line, 1 for a scene that cannot be loaded or rendered or an output that cannot be
written. Scene warnings are printed one per line as ``warning: ...``. No traceback reaches the
user unless ``PATHSWEEP_DEBUG=1`` is set.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import re
import resource
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from contextlib import nullcontext
from pathlib import Path

from . import __version__, framespec, output
from ._native import core
from .api import Scene, load_scene
from .errors import CoreNotBuiltError, SceneError, one_line
from .progress import Progress
from .render_job import METHODS, RenderJob, RenderSettings

EXIT_OK = 0
EXIT_FAILURE = 1  # scene, render or output error
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130

DEFAULT_SPP = 16


class UsageError(Exception):
    """A bad command line; printed as one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line (no usage dump) and do not exit by themselves."""

    def error(self, message: str):  # type: ignore[override]
        raise UsageError(message)


# ---------------------------------------------------------------------------------------------
# Argument types: each raises ArgumentTypeError, which argparse prefixes with "argument --flag:".
# Ranges are checked once, by RenderSettings (see _check_settings).


def _spec(parser):
    def parse(text: str):
        try:
            return parser(text)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    parse.__name__ = parser.__name__
    return parse


integer = _spec(framespec.parse_int)
number = _spec(framespec.parse_float)

# RenderSettings field -> the flag that sets it.
SETTING_FLAGS = {
    "resolution": "--resolution",
    "spp": "--spp",
    "max_depth": "--max-depth",
    "fps": "--fps",
    "shutter": "--shutter",
    "seed": "--seed",
    "nee": "--no-nee",
    "threads": "--threads",
    "method": "--method",
    "time_budget_s": "--time-budget",
}


# ---------------------------------------------------------------------------------------------
# The parser


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="pathsweep",
        description="Physically based animation renderer: render glTF 2.0 animations with a path tracer.",
        allow_abbrev=False,
    )
    parser.add_argument("--version", action="version", version=f"pathsweep {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    for module in _command_modules():
        module.add_parser(commands)

    info = commands.add_parser(
        "info",
        help="describe a scene: cameras, meshes, materials, lights, animation channels",
        description="Print what pathsweep makes of a scene; warnings go to stderr.",
        allow_abbrev=False,
    )
    info.add_argument("scene", metavar="SCENE", help="glTF 2.0 file (.gltf or .glb)")
    info.add_argument("--camera", metavar="NAME", help="camera to select (default: the first)")
    info.add_argument("--json", action="store_true", help="print the description as JSON")

    render = commands.add_parser(
        "render",
        help="render frames of a scene into a folder",
        description=(
            "Render frames of SCENE into --out DIR: frames/NNNN.exr (linear RGB), frames/NNNN.png "
            "(sRGB), animation.mp4 (more than one frame) and render.json (settings and statistics). "
            "An existing output folder is replaced only when the render succeeds."
        ),
        allow_abbrev=False,
    )
    add_scene_flags(
        render,
        after={"--resolution": _add_spp_flag, "--seed": _add_method_flag, "--threads": _add_time_budget_flag},
    )
    render.add_argument(
        "--no-nee",
        dest="nee",
        action="store_false",
        help="turn off next-event estimation (light sampling); for testing",
    )
    return parser


def add_scene_flags(
    parser: argparse.ArgumentParser,
    *,
    after: Mapping[str, Callable[[argparse.ArgumentParser], object]] | None = None,
) -> None:
    """Add the arguments ``render`` and ``reference`` share: the scene, the output folder, which
    frames, their size and timing, the path depth, the seed, the threads, the camera and the
    environment.

    ``after`` maps one of these flags to a function that adds the caller's own flags right after it,
    so that each command's ``--help`` lists its flags in its own order.
    """
    after = dict(after or {})

    def add(flag: str, **kwargs) -> None:
        parser.add_argument(flag, **kwargs)
        if flag in after:
            after.pop(flag)(parser)

    add("scene", metavar="SCENE", help="glTF 2.0 file (.gltf or .glb)")
    add("--out", metavar="DIR", required=True, type=Path, help="output folder (replaced)")
    add(
        "--frames",
        metavar="A:B[:STEP]",
        type=_spec(framespec.parse_frames),
        help="half-open frame range, every STEP-th frame (default: the whole animation, 0:floor(duration*fps)+1)",
    )
    add("--fps", type=number, default=30.0, help="frames per second (default 30)")
    add(
        "--resolution",
        metavar="WxH",
        type=_spec(framespec.parse_resolution),
        help="image size (default 256 wide at the camera's aspect)",
    )
    add(
        "--max-depth",
        type=integer,
        default=8,
        metavar="D",
        help="maximum number of path segments from the camera; 1 sees emitters only (default 8)",
    )
    add(
        "--shutter",
        type=number,
        default=0.0,
        metavar="S",
        help="shutter open time as a fraction of the frame interval, 0..1 (default 0: no motion blur)",
    )
    add("--seed", type=integer, default=0, metavar="S", help="random seed (default 0)")
    add("--threads", type=integer, metavar="N", help="render threads (default: all cores)")
    add("--camera", metavar="NAME", help="camera to render through (default: the first)")
    add(
        "--environment",
        metavar="R,G,B|FILE",
        type=_spec(framespec.parse_environment),
        help="constant environment radiance R,G,B, or a latitude-longitude environment map file",
    )
    add(
        "--environment-rotation",
        type=number,
        default=0.0,
        metavar="DEG",
        help="rotation of the environment map about the vertical axis, degrees (default 0)",
    )
    if after:
        raise ValueError(f"add_scene_flags: no shared flag {', '.join(after)} to add after")


def _add_spp_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--spp",
        type=integer,
        metavar="N",
        help=f"samples per pixel (default {DEFAULT_SPP}; unlimited with --time-budget alone)",
    )


def _add_method_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--method",
        choices=METHODS,
        default="pt",
        help="light transport: pt, path tracing with next-event estimation (default); lt, light tracing "
        "(--spp light paths per pixel; sees caustics, not mirrors or glass seen directly, nor the environment behind)",
    )


def _add_time_budget_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--time-budget",
        type=number,
        metavar="SECONDS",
        help="wall-clock budget of the command; renders whole passes over all frames until it is spent",
    )


# ---------------------------------------------------------------------------------------------
# Commands


def _print_warnings(scene: Scene) -> None:
    for warning in scene.warnings:
        print(f"warning: {one_line(warning)}", file=sys.stderr)


def cmd_info(args: argparse.Namespace) -> int:
    scene = load_scene(args.scene, camera=args.camera)
    info = scene.info()
    _print_warnings(scene)
    if args.json:
        print(json.dumps(info, indent=2, default=str))
    else:
        print(format_info(args.scene, info))
    return EXIT_OK


def format_info(path: str, info: dict) -> str:
    lines = [f"scene: {path}"]
    duration = float(info.get("duration", 0.0))
    lines.append(f"animation duration: {duration:.3f} s" if duration > 0 else "animation: none (still scene)")

    cameras = info.get("cameras", [])
    selected = info.get("camera")
    lines.append(f"cameras ({len(cameras)}):")
    for cam in cameras:
        mark = "*" if cam.get("name") == selected else " "
        if cam.get("type") == "orthographic":
            extent = f"orthographic, ymag {float(cam.get('ymag')):.4g}"
        else:
            yfov = cam.get("yfov")
            extent = f"yfov {math.degrees(float(yfov)):.2f} deg" if yfov is not None else "yfov unspecified"
        aspect = cam.get("aspect")
        aspect = f"{float(aspect):.4g}" if aspect is not None else "unspecified (1)"
        animated = ", animated" if cam.get("animated") else ""
        lines.append(f"  {mark} {cam.get('name')!s}: {extent}, aspect {aspect}{animated}")

    meshes = info.get("meshes", [])
    total = sum(int(m.get("triangles", 0)) for m in meshes)
    lines.append(f"meshes ({len(meshes)}, {total} triangles):")
    for mesh in meshes:
        deformation = f", {mesh['deformation']}" if mesh.get("deformation") else ""
        # A mesh drawn more than once (several nodes, EXT_mesh_gpu_instancing) says how often.
        count = int(mesh.get("instances", 1))
        instances = f", {count} instances" if count > 1 else ""
        lines.append(f"    {mesh.get('name')!s}: {int(mesh.get('triangles', 0))} triangles{instances}{deformation}")

    materials = info.get("materials", [])
    lines.append(f"materials ({len(materials)}):")
    for mat in materials:
        lines.append(f"    {mat.get('name')!s}: {mat.get('mapping')!s}")

    lights = info.get("lights", [])
    bins = int(info.get("light_selection_bins", 1))
    # Selection that changes over time: lights that come and go or whose emission is keyed.
    selection = f", chosen by their power in each of {bins} time bins" if bins > 1 else ""
    lines.append(f"lights ({len(lights)}{selection}):")
    for light in lights:
        desc = light.get("description")
        lines.append(f"    {light.get('kind')!s} {light.get('name')!s}" + (f": {desc}" if desc else ""))

    channels = info.get("channels", [])
    lines.append(f"animation channels ({len(channels)}):")
    for ch in channels:
        node = str(ch.get("node"))
        # What the channel animates: a node, or through KHR_animation_pointer a camera or a
        # light. Unnamed ones come named "node N" ("camera N", ...) already.
        kind = str(ch.get("target", "node"))
        node = node if re.fullmatch(rf"{kind} \d+", node) else f"{kind} {node}"
        lines.append(
            f"    {ch.get('animation')!s}: {node} {ch.get('path')!s}, {ch.get('interpolation')!s}, "
            f"{int(ch.get('keys', 0))} keys, {float(ch.get('start', 0.0)):.3f}..{float(ch.get('end', 0.0)):.3f} s"
        )
    return "\n".join(lines)


def _environment_setting(env) -> object:
    if isinstance(env, framespec.ConstantEnvironment):
        return list(env.rgb)
    if isinstance(env, framespec.EnvironmentMap):
        return str(env.path)
    return None


def peak_memory_bytes() -> int:
    """Peak resident set size of this process (ru_maxrss is KiB on Linux, bytes on macOS)."""
    maxrss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return int(maxrss if sys.platform == "darwin" else maxrss * 1024)


def _check_out(args: argparse.Namespace) -> None:
    """``--out`` must be a folder that may be replaced (a usage error otherwise)."""
    try:
        output.check_output_folder(args.out)
    except output.OutputFolderError as exc:
        raise UsageError(f"argument --out: {exc}") from None


def _load_scene(
    args: argparse.Namespace, settings: RenderSettings
) -> tuple[Scene, RenderSettings, framespec.FrameRange]:
    """Load the scene of the scene flags and print its warnings.

    Returns the scene, ``settings`` with the camera's default resolution where ``--resolution`` is
    not given, and the frame range (``--frames``, or the whole animation).
    """
    scene = load_scene(
        args.scene, camera=args.camera, environment=args.environment, environment_rotation=args.environment_rotation
    )
    _print_warnings(scene)
    if args.resolution is None:
        settings = dataclasses.replace(settings, resolution=scene.default_resolution())
    frame_range = args.frames or scene.default_frames(settings.fps)
    return scene, settings, frame_range


def _settings_report(args: argparse.Namespace, settings: RenderSettings, frame_range: framespec.FrameRange) -> dict:
    """The ``settings`` of render.json: the render settings and what the scene flags chose."""
    return {
        **settings.to_dict(),
        "frames": {"start": frame_range.start, "stop": frame_range.stop, "step": frame_range.step},
        "camera": args.camera,
        "environment": _environment_setting(args.environment),
        "environment_rotation_deg": args.environment_rotation,
    }


def cmd_render(args: argparse.Namespace, started: float, argv: Sequence[str]) -> int:
    _check_out(args)
    # Check the settings before loading the scene; the resolution may depend on the camera.
    settings = _check_settings(args)
    scene, settings, frame_range = _load_scene(args, settings)
    frames = frame_range.frames()
    spp = settings.spp
    deadline = started + args.time_budget if args.time_budget is not None else None

    with Progress(len(frames) * spp if spp is not None else None, desc="render") as progress:
        job = RenderJob(scene.native, frames, settings, core=core(), deadline=deadline, on_samples=progress.update)
        with output.StagedDirectory(args.out) as stage:
            records, invalid = _write_frames(stage.path, job, settings, video=len(frames) > 1)
            report = {
                "version": __version__,
                "command": ["pathsweep", *argv],
                "scene": str(args.scene),
                "settings": _settings_report(args, settings, frame_range),
                "camera": scene.info().get("camera"),
                "warnings": scene.warnings,
                "frames": records,
                **_totals(job, records, started),
                "invalid_samples": invalid,
                "peak_memory_bytes": peak_memory_bytes(),
            }
            output.write_json(stage.path / "render.json", report)
            stage.commit()

    print(
        f"{_wrote(args, records, settings)}, {min(r['spp'] for r in records)} spp, {report['total_wall_time_s']:.1f} s"
    )
    return EXIT_OK


def _wrote(args: argparse.Namespace, records: list[dict], settings: RenderSettings) -> str:
    """The start of the line a command prints when it has written its folder."""
    frames = f"{len(records)} frame{'s' if len(records) != 1 else ''}"
    return f"wrote {args.out}: {frames} {settings.width}x{settings.height}"


def _check_settings(args: argparse.Namespace) -> RenderSettings:
    """The render settings from the flags; a range error names its flag (exit status 2)."""
    try:
        return RenderSettings(
            resolution=args.resolution or (1, 1),
            spp=args.spp if args.spp is not None else (None if args.time_budget is not None else DEFAULT_SPP),
            max_depth=args.max_depth,
            fps=args.fps,
            shutter=args.shutter,
            seed=args.seed,
            nee=args.nee,
            threads=args.threads,
            method=args.method,
            time_budget_s=args.time_budget,
        )
    except ValueError as exc:
        field, _, message = str(exc).partition(": ")
        raise UsageError(f"argument {SETTING_FLAGS.get(field, field)}: {message}") from None


def _write_frames(folder: Path, job: RenderJob, settings: RenderSettings, *, video: bool) -> tuple[list[dict], int]:
    """Write frames/NNNN.exr, frames/NNNN.png and (if ``video``) animation.mp4 as frames finish.

    Returns the per-frame statistics and the number of invalid samples the core reported.
    """
    frames_dir = folder / "frames"
    frames_dir.mkdir()
    records: list[dict] = []
    invalid = 0
    mp4 = output.Mp4Writer(folder / "animation.mp4", settings.width, settings.height, settings.fps) if video else None
    with mp4 if mp4 is not None else nullcontext():
        for result in job.run():
            rgb8 = output.srgb_encode(result.image)
            output.write_exr(frames_dir / output.frame_name(result.frame, "exr"), result.image)
            output.write_png8(frames_dir / output.frame_name(result.frame, "png"), rgb8)
            if mp4 is not None:
                mp4.append(rgb8)
            records.append(result.stats())
            invalid += result.invalid
    return records, invalid


def _totals(job: RenderJob, records: list[dict], started: float) -> dict:
    samples = sum(r["samples"] for r in records)
    rays = sum(r["rays"] for r in records)
    render_s = job.stats.render_wall_time_s
    return {
        "passes": job.stats.passes,
        "pass_spp": job.stats.pass_spp,
        "stopped_by": job.stats.stopped_by,
        "total_wall_time_s": time.monotonic() - started,
        "render_wall_time_s": render_s,
        "samples": samples,
        "rays": rays,
        "samples_per_second": samples / render_s if render_s > 0 else None,
        "rays_per_second": rays / render_s if render_s > 0 else None,
    }


# ---------------------------------------------------------------------------------------------
# Entry point


# Commands that live in their own modules (pathsweep/commands/NAME.py), each with
# `add_parser(subparsers)` and `run(args) -> int`. A module that is absent is simply not offered.
COMMAND_MODULES = ("reference", "compare", "report")


def _command_modules():
    import importlib

    found = []
    for name in COMMAND_MODULES:
        try:
            found.append(importlib.import_module(f"pathsweep.commands.{name}"))
        except ModuleNotFoundError as exc:
            if exc.name != f"pathsweep.commands.{name}":
                raise
    return found


def _fail(message: object, status: int) -> int:
    print(f"pathsweep: error: {one_line(message)}", file=sys.stderr)
    return status


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (the console script exits with it)."""
    started = time.monotonic()
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = os.environ.get("PATHSWEEP_DEBUG") == "1"
    try:
        try:
            args = build_parser().parse_args(argv)
        except SystemExit as exc:  # --help and --version
            return int(exc.code or 0) if not isinstance(exc.code, str) else _fail(exc.code, EXIT_USAGE)
        if args.command == "info":
            return cmd_info(args)
        if args.command == "render":
            return cmd_render(args, started, argv)
        module = next(m for m in _command_modules() if m.__name__.rsplit(".", 1)[1] == args.command)
        return module.run(args)
    except UsageError as exc:
        return _fail(exc, EXIT_USAGE)
    except (SceneError, CoreNotBuiltError) as exc:
        if debug:
            raise
        return _fail(exc, EXIT_FAILURE)
    except ValueError as exc:
        # The core raises ValueError("FILE: ELEMENT: message") for scene problems found at render time.
        if debug:
            raise
        return _fail(exc, EXIT_FAILURE)
    except OSError as exc:
        if debug:
            raise
        where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
        return _fail(f"{where}{exc.strerror or exc}", EXIT_FAILURE)
    except KeyboardInterrupt:
        return _fail("interrupted", EXIT_INTERRUPTED)
    except BaseException as exc:  # noqa: BLE001 - includes pyo3's PanicException (a BaseException)
        if debug or isinstance(exc, (SystemExit, GeneratorExit)):
            raise
        return _fail(
            f"internal error: {type(exc).__name__}: {exc} (run with PATHSWEEP_DEBUG=1 for a traceback)",
            EXIT_FAILURE,
        )


def console_main() -> None:
    sys.exit(main())


if __name__ == "__main__":
    console_main()
