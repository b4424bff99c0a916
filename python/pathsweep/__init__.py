"""pathsweep: a physically based animation renderer (Rust core, Python front end).

The public API::

    scene = pathsweep.load_scene("scenes/cornell.gltf")
    images = pathsweep.render(scene, frames=range(0, 61, 10), resolution=(128, 128), spp=64)

``images`` is linear RGB float32 of shape (frames, H, W, 3), row 0 at the top. The command line
``pathsweep render`` wraps the same calls and writes EXR/PNG/MP4 files and a ``render.json``.
"""

from __future__ import annotations

from importlib import metadata as _metadata

try:
    __version__ = _metadata.version("pathsweep")
except _metadata.PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.1.0+source"

from .api import RayHits, Scene, load_scene, occluded, render, trace_rays
from .errors import CoreNotBuiltError, SceneError
from .framespec import FrameRange
from .render_job import RenderJob, RenderSettings

__all__ = [
    "CoreNotBuiltError",
    "FrameRange",
    "RayHits",
    "RenderJob",
    "RenderSettings",
    "Scene",
    "SceneError",
    "__version__",
    "load_scene",
    "occluded",
    "render",
    "trace_rays",
]
