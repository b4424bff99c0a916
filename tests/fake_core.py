"""A pure-Python stand-in for the compiled ``pathsweep._core``, following the binding contract.

A fake scene file is JSON (any extension), for example::

    {"duration": 2.0, "aspect": 2.0, "warnings": ["material 'x': ..."],
     "cameras": [{"name": "Camera", "yfov": 0.7, "aspect": 2.0, "animated": false}]}

``{"error": "mesh 'Box': bad"}`` makes ``Scene.load`` raise ``ValueError("FILE: mesh 'Box': bad")``.

``render_frame`` returns sums of a known per-sample radiance, so tests can check the merged
image exactly: sample ``s`` of pixel (x, y) in frame ``f`` has radiance
``((x + 0.5) / W, (y + 0.5) / H, f / 100) * (1 + (s % 4) / 10)``.

Module state for tests (reset by the ``fake_core`` fixture): ``calls`` records every
``render_frame`` call; ``delay_s`` sleeps in each call; ``fail_on_frame`` raises a
``ValueError`` when that frame is rendered; ``on_call`` is called with each call's arguments.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

calls: list[dict] = []
delay_s = 0.0
fail_on_frame: int | None = None
on_call = None
RAYS_PER_SAMPLE = 3


def reset() -> None:
    global delay_s, fail_on_frame, on_call
    calls.clear()
    delay_s = 0.0
    fail_on_frame = None
    on_call = None


class Scene:
    def __init__(self, path: str, desc: dict, camera: str | None) -> None:
        self.path = path
        self.desc = desc
        cameras = desc.get(
            "cameras", [{"name": "Camera", "yfov": 0.7, "aspect": desc.get("aspect", 1.0), "animated": False}]
        )
        if camera is not None and camera not in [c["name"] for c in cameras]:
            raise ValueError(f"{path}: camera '{camera}': no camera of that name")
        self.camera = camera or (cameras[0]["name"] if cameras else "default")
        self.cameras = cameras
        self.environment = None

    @staticmethod
    def load(path: str, camera: str | None = None) -> Scene:
        try:
            desc = json.loads(Path(path).read_text())
        except (OSError, ValueError) as exc:
            raise ValueError(f"{path}: file: cannot read: {exc}") from None
        if "error" in desc:
            raise ValueError(f"{path}: {desc['error']}")
        return Scene(path, desc, camera)

    def set_environment_constant(self, r: float, g: float, b: float) -> None:
        self.environment = ("constant", (r, g, b))

    def set_environment_map(self, path: str, rotation_deg: float) -> None:
        if not Path(path).read_bytes().startswith(b"#?RADIANCE"):
            raise ValueError(f"{path}: environment map: not a Radiance HDR file")
        self.environment = ("map", path, rotation_deg)

    def info(self) -> dict:
        return {
            "cameras": self.cameras,
            "meshes": self.desc.get("meshes", [{"name": "Box", "triangles": 12}]),
            "materials": self.desc.get("materials", [{"name": "White", "mapping": "diffuse (base colour 0.8)"}]),
            "lights": self.desc.get(
                "lights", [{"kind": "area", "name": "Lamp", "description": "emissive mesh, 2 triangles"}]
            ),
            "channels": self.desc.get("channels", []),
            "duration": self.duration,
            "camera": self.camera,
            "warnings": self.warnings,
        }

    @property
    def duration(self) -> float:
        return float(self.desc.get("duration", 0.0))

    @property
    def aspect(self) -> float:
        return float(self.desc.get("aspect", 1.0))

    @property
    def warnings(self) -> list[str]:
        return list(self.desc.get("warnings", []))


def expected_image(frame: int, width: int, height: int, spp: int) -> np.ndarray:
    """The mean over samples 0..spp-1, which a correct front end must reproduce."""
    weight = np.mean([1.0 + (s % 4) / 10.0 for s in range(spp)])
    return _base(frame, width, height) * weight


def _base(frame: int, width: int, height: int) -> np.ndarray:
    x = (np.arange(width) + 0.5) / width
    y = (np.arange(height) + 0.5) / height
    img = np.empty((height, width, 3))
    img[:, :, 0] = x[None, :]
    img[:, :, 1] = y[:, None]
    img[:, :, 2] = frame / 100.0
    return img


def render_frame(scene, frame, width, height, spp_start, spp_count, fps, shutter, max_depth, seed, nee, threads, method="pt"):
    assert isinstance(scene, Scene)
    for name, value in (
        ("frame", frame),
        ("width", width),
        ("height", height),
        ("spp_start", spp_start),
        ("spp_count", spp_count),
        ("max_depth", max_depth),
        ("seed", seed),
        ("threads", threads),
    ):
        if not isinstance(value, int) or isinstance(value, bool):
            raise TypeError(f"{name} must be an int, got {value!r}")
    assert width >= 1 and height >= 1 and spp_count >= 1 and spp_start >= 0 and threads >= 1
    assert isinstance(fps, float) and isinstance(shutter, float) and isinstance(nee, bool)
    call = dict(
        frame=frame,
        width=width,
        height=height,
        spp_start=spp_start,
        spp_count=spp_count,
        fps=fps,
        shutter=shutter,
        max_depth=max_depth,
        seed=seed,
        nee=nee,
        threads=threads,
        method=method,
    )
    calls.append(call)
    if on_call is not None:
        on_call(call)
    if delay_s:
        time.sleep(delay_s)
    if fail_on_frame is not None and frame == fail_on_frame:
        raise ValueError(f"{scene.path}: frame {frame}: simulated failure")
    weight = sum(1.0 + (s % 4) / 10.0 for s in range(spp_start, spp_start + spp_count))
    sums = _base(frame, width, height) * weight
    samples = width * height * spp_count
    return sums, {"rays": samples * RAYS_PER_SAMPLE, "samples": samples}
