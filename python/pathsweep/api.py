"""The Python API: load a glTF scene and render frames of it into numpy arrays.

>>> import pathsweep
>>> scene = pathsweep.load_scene("scenes/cornell.gltf", environment=(0.1, 0.1, 0.1))  # doctest: +SKIP
>>> images = pathsweep.render(scene, range(0, 60, 10), resolution=(128, 128), spp=16)  # doctest: +SKIP
>>> images.shape, images.dtype  # doctest: +SKIP
((6, 128, 128, 3), dtype('float32'))

Rendering happens in the compiled core, which releases the GIL.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable
from pathlib import Path
from typing import NamedTuple

import numpy as np

from . import framespec
from ._native import core
from .errors import SceneError, one_line
from .framespec import ConstantEnvironment, EnvironmentMap, FrameRange
from .render_job import RenderJob, RenderSettings, _check_int, available_cores


class Scene:
    """A loaded scene: a thin handle on the compiled ``_core.Scene``."""

    def __init__(self, native, path: str | os.PathLike) -> None:
        self.native = native
        self.path = Path(path)

    @property
    def duration(self) -> float:
        """Length of the animation in seconds (0 for a still scene)."""
        return float(self.native.duration)

    @property
    def aspect(self) -> float:
        """Aspect ratio (width / height) of the selected camera; 1.0 if it has none."""
        return float(self.native.aspect)

    @property
    def warnings(self) -> list[str]:
        return [str(w) for w in self.native.warnings]

    def info(self) -> dict:
        """Cameras, meshes, materials (with how each was mapped), lights and animation channels."""
        return dict(self.native.info())

    def default_frames(self, fps: float = 30.0) -> FrameRange:
        """Every frame of the animation at ``fps`` (frames 0..floor(duration·fps)), or frame 0."""
        return framespec.default_frames(self.duration, fps)

    def default_resolution(self, width: int = 256) -> tuple[int, int]:
        return framespec.default_resolution(self.aspect, width)

    def __repr__(self) -> str:
        return f"Scene({str(self.path)!r})"


def load_scene(
    path: str | os.PathLike,
    camera: str | None = None,
    environment: str | os.PathLike | tuple[float, float, float] | None = None,
    environment_rotation: float = 0.0,
) -> Scene:
    """Load a glTF 2.0 scene.

    ``camera`` names the camera to render through (default: the scene's first camera).
    ``environment`` is a constant linear RGB radiance ``(r, g, b)``, the path of an environment
    map (latitude-longitude), or a string in the command line's ``R,G,B``/file form.
    ``environment_rotation`` turns the map about the vertical axis, in degrees.

    Raises :class:`~pathsweep.errors.SceneError` (a ``ValueError``) with a message of the form
    ``"FILE: ELEMENT: message"``.
    """
    path = Path(path)
    if not path.is_file():
        raise SceneError(f"{path}: no such file" if not path.exists() else f"{path}: not a file")
    if not isinstance(environment_rotation, (int, float)) or not math.isfinite(environment_rotation):
        raise ValueError(f"environment_rotation: must be a finite number of degrees, got {environment_rotation!r}")
    env = _environment(environment)
    _core = core()
    try:
        native = _core.Scene.load(str(path), camera)
        if isinstance(env, ConstantEnvironment):
            native.set_environment_constant(*env.rgb)
        elif isinstance(env, EnvironmentMap):
            native.set_environment_map(str(env.path), float(environment_rotation))
    except ValueError as exc:
        raise SceneError(one_line(exc)) from None
    return Scene(native, path)


def _environment(environment) -> ConstantEnvironment | EnvironmentMap | None:
    if environment is None or isinstance(environment, (ConstantEnvironment, EnvironmentMap)):
        return environment
    if isinstance(environment, (str, os.PathLike)):
        try:
            return framespec.parse_environment(os.fspath(environment))
        except ValueError as exc:
            raise ValueError(f"environment: {exc}") from None
    try:
        rgb = tuple(float(c) for c in environment)
        return ConstantEnvironment(framespec.check_rgb(rgb))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"environment: expected (r, g, b) or a file, got {environment!r} ({exc})") from None


def frame_list(frames: int | str | FrameRange | Iterable[int] | None, scene: Scene, fps: float) -> list[int]:
    """Normalise the ways frames can be given: an int, ``"A:B[:STEP]"``, a range, an iterable."""
    if frames is None:
        return scene.default_frames(fps).frames()
    if isinstance(frames, FrameRange):
        return frames.frames()
    if isinstance(frames, str):
        try:
            return framespec.parse_frames(frames).frames()
        except ValueError as exc:
            raise ValueError(f"frames: {exc}") from None
    if isinstance(frames, (int, np.integer)) and not isinstance(frames, bool):
        return [int(frames)]
    return [int(f) for f in frames]


def render(
    scene: Scene,
    frames: int | str | Iterable[int] | None = None,
    resolution: tuple[int, int] | None = None,
    spp: int = 16,
    max_depth: int = 8,
    fps: float = 30.0,
    shutter: float = 0.0,
    seed: int = 0,
    nee: bool = True,
    threads: int | None = None,
    method: str = "pt",
) -> np.ndarray:
    """Render ``frames`` of ``scene``; returns linear RGB float32 of shape (frames, H, W, 3).

    ``method`` is ``"pt"`` (path tracing, next-event estimation with MIS) or ``"lt"`` (light
    tracing: ``spp`` light paths per pixel, each smooth vertex connected to the camera).

    ``frames``: one frame number, an iterable of them, or ``"A:B[:STEP]"`` (half-open);
    ``None`` renders the whole animation at ``fps``. Frame ``k`` is seen at time ``k / fps``
    (its shutter spans ``shutter / fps`` seconds from there). ``resolution`` is ``(width,
    height)``, by default 256 pixels wide at the camera's aspect. ``max_depth`` counts path
    segments from the camera (1 sees emitters only). ``threads=None`` uses every core.
    Row 0 of each image is the top of the picture.
    """
    if not isinstance(scene, Scene):
        if type(scene).__name__ == "Scene" and hasattr(scene, "info"):  # a bare _core.Scene
            scene = Scene(scene, "<scene>")
        else:
            raise TypeError(f"scene: expected a pathsweep.Scene (from load_scene), got {type(scene).__name__}")
    settings = RenderSettings(
        resolution=resolution if resolution is not None else scene.default_resolution(),
        spp=spp,
        max_depth=max_depth,
        fps=fps,
        shutter=shutter,
        seed=seed,
        nee=nee,
        threads=threads,
        method=method,
    )
    job = RenderJob(scene.native, frame_list(frames, scene, settings.fps), settings, core=core())
    out = np.empty((len(job.frames), settings.height, settings.width, 3), dtype=np.float32)
    for i, result in enumerate(job.run()):
        out[i] = result.image
    return out


class RayHits(NamedTuple):
    """Closest hits of N rays: distance ``t`` in units of each ray's direction (inf: no hit), and
    the instance and primitive hit (-1: none). Instances are numbered in scene order."""

    t: np.ndarray
    instance: np.ndarray
    primitive: np.ndarray


def _ray_arrays(origins, directions) -> tuple[np.ndarray, np.ndarray]:
    o = np.ascontiguousarray(origins, dtype=np.float32)
    d = np.ascontiguousarray(directions, dtype=np.float32)
    if o.ndim != 2 or o.shape[1] != 3 or d.shape != o.shape:
        raise ValueError(f"origins {o.shape} and directions {d.shape}: expected two (N, 3) arrays")
    return o, d


def _threads(threads: int | None) -> int:
    if threads is None:
        return available_cores()
    _check_int("threads", threads, minimum=1)
    return int(threads)


def trace_rays(scene: Scene, origins, directions, time: float = 0.0, threads: int | None = None) -> RayHits:
    """Closest hits of the rays ``origins[i] + t * directions[i]`` (t > 0) at ``time`` seconds.

    The acceleration structure alone (no shading), on ``threads`` cores (``None``: all); both
    faces of every triangle count. Releases the GIL.
    """
    o, d = _ray_arrays(origins, directions)
    t, instance, primitive = core().trace_rays(scene.native, o, d, float(time), _threads(threads))
    return RayHits(t, instance, primitive)


def occluded(
    scene: Scene, origins, directions, t_max=np.inf, time: float = 0.0, threads: int | None = None
) -> np.ndarray:
    """Whether anything blocks each open segment ``origins[i] + t * directions[i]``, 0 < t <
    ``t_max`` (one value or one per ray), at ``time`` seconds: a bool array. Releases the GIL."""
    o, d = _ray_arrays(origins, directions)
    limit = np.asarray(t_max, dtype=np.float32)
    if limit.shape not in ((), (1,), (len(o),)):
        raise ValueError(f"t_max: expected one value or one per ray ({len(o)}), got shape {limit.shape}")
    limit = np.ascontiguousarray(np.broadcast_to(limit, (len(o),)))
    return core().occluded_rays(scene.native, o, d, limit, float(time), _threads(threads))
