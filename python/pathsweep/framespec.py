"""Parsing of the small textual specs the command line takes: frames, resolution, environment.

Each parser raises ``ValueError`` with a message that does not name the flag; the command line
adds the flag name. Defaults that depend on the scene (frame range, resolution) live here too so
that the API and the command line agree.
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass
from pathlib import Path

# Frame numbers are u32 in the core; resolutions beyond this are surely typos.
MAX_FRAME = 2**31 - 1
MAX_RESOLUTION = 65536


@dataclass(frozen=True)
class FrameRange:
    """Half-open frame range ``start:stop:step`` (frames ``start, start+step, ... < stop``)."""

    start: int
    stop: int
    step: int = 1

    def __post_init__(self) -> None:
        if self.start < 0:
            raise ValueError(f"frame numbers must be >= 0, got start {self.start}")
        if self.stop <= self.start:
            raise ValueError(f"start must be < stop, got {self.start}:{self.stop}")
        if self.step < 1:
            raise ValueError(f"step must be >= 1, got {self.step}")
        if self.stop > MAX_FRAME:
            raise ValueError(f"stop must be <= {MAX_FRAME}, got {self.stop}")

    def frames(self) -> list[int]:
        return list(range(self.start, self.stop, self.step))

    def __str__(self) -> str:
        return f"{self.start}:{self.stop}:{self.step}"


def parse_int(text: str, what: str | None = None) -> int:
    """A plain decimal integer (``int()`` would also take ``1_000``)."""
    stripped = text.strip()
    digits = stripped[1:] if stripped[:1] in ("+", "-") else stripped
    if not digits.isdigit() or not digits.isascii():
        raise ValueError(f"{what} must be an integer, got {text!r}" if what else f"expected an integer, got {text!r}")
    return int(stripped)


def parse_float(text: str) -> float:
    """A finite number."""
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise ValueError(f"expected a finite number, got {text!r}")
    return value


def parse_frames(spec: str) -> FrameRange:
    """Parse ``A:B`` or ``A:B:STEP`` (half-open, like a Python slice)."""
    parts = spec.split(":")
    if len(parts) not in (2, 3):
        raise ValueError(f"expected A:B or A:B:STEP, got {spec!r}")
    start = parse_int(parts[0], "start")
    stop = parse_int(parts[1], "stop")
    step = parse_int(parts[2], "step") if len(parts) == 3 else 1
    return FrameRange(start, stop, step)


def parse_resolution(spec: str) -> tuple[int, int]:
    """Parse ``WxH`` into ``(width, height)``."""
    parts = spec.lower().split("x")
    if len(parts) != 2:
        raise ValueError(f"expected WxH, got {spec!r}")
    width = parse_int(parts[0], "width")
    height = parse_int(parts[1], "height")
    return check_resolution((width, height))


def check_resolution(resolution: tuple[int, int]) -> tuple[int, int]:
    """Check a ``(width, height)`` pair of positive integers and return it as plain ints."""
    try:
        width, height = resolution
    except (TypeError, ValueError):
        raise ValueError(f"expected (width, height), got {resolution!r}") from None
    checked = []
    for name, value in (("width", width), ("height", height)):
        if isinstance(value, bool):
            raise ValueError(f"{name} must be an integer, got {value!r}")
        try:
            value = operator.index(value)
        except TypeError:
            raise ValueError(f"{name} must be an integer, got {value!r}") from None
        if not 1 <= value <= MAX_RESOLUTION:
            raise ValueError(f"{name} must be in 1..{MAX_RESOLUTION}, got {value}")
        checked.append(value)
    return checked[0], checked[1]


@dataclass(frozen=True)
class ConstantEnvironment:
    rgb: tuple[float, float, float]


@dataclass(frozen=True)
class EnvironmentMap:
    path: Path


Environment = ConstantEnvironment | EnvironmentMap


def parse_environment(spec: str) -> Environment:
    """``R,G,B`` (linear radiance, each finite and >= 0) or the path of an environment map."""
    if "," in spec and not Path(spec).exists():
        parts = spec.split(",")
        if len(parts) != 3:
            raise ValueError(f"expected R,G,B or a file, got {spec!r}")
        try:
            rgb = tuple(float(p) for p in parts)
        except ValueError:
            raise ValueError(f"expected R,G,B with numbers, got {spec!r}") from None
        return ConstantEnvironment(check_rgb(rgb))
    path = Path(spec)
    if not path.is_file():
        raise ValueError(f"no such file: {spec!r} (give R,G,B or an environment map file)")
    return EnvironmentMap(path)


def check_rgb(rgb: tuple[float, ...]) -> tuple[float, float, float]:
    if len(rgb) != 3:
        raise ValueError(f"expected 3 components, got {len(rgb)}")
    for value in rgb:
        if not math.isfinite(value) or value < 0.0:
            raise ValueError(f"components must be finite and >= 0, got {value}")
    return (float(rgb[0]), float(rgb[1]), float(rgb[2]))


def default_frames(duration_s: float, fps: float) -> FrameRange:
    """Every frame whose time ``k / fps`` lies in ``[0, duration]``; one frame for a still scene."""
    if duration_s <= 0.0 or not math.isfinite(duration_s):
        return FrameRange(0, 1)
    # The small slack keeps 2 s at 30 fps at 61 frames despite rounding in duration * fps.
    last = math.floor(duration_s * fps + 1e-9)
    return FrameRange(0, min(last + 1, MAX_FRAME))


def default_resolution(aspect: float, width: int = 256) -> tuple[int, int]:
    """``width`` pixels wide, height from the camera aspect (width / height)."""
    if not math.isfinite(aspect) or aspect <= 0.0:
        aspect = 1.0
    height = max(1, min(MAX_RESOLUTION, round(width / aspect)))
    return width, height
