"""The frame and pass loop: how samples are scheduled onto ``_core.render_frame`` calls.

``render_frame`` returns the *sum* of the radiance estimates of a range of sample indices, and a
sample is addressed by (seed, frame, pixel, sample index). So any split of a frame's samples
into passes, merged by addition, gives the same image, and the loop below is free to choose the
split for progress reporting and for the time budget:

* Without a time budget, frames are rendered one after the other (each in a few passes so the
  progress bar moves and Ctrl-C is honoured); each frame is handed on as soon as it is done, so
  only one frame's sums are held in memory.
* With a time budget, every frame is held and rendered one *pass* at a time (all frames get the
  same number of samples). The first pass is 1 sample per pixel and always runs. Each later
  pass is sized from the measured cost of the passes so far to take about a quarter of the time
  that is left, and starts only if it is predicted to end before the deadline. The loop stops
  when the sample target (``spp``, if given) is reached or when no further pass fits.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass, field

import numpy as np

from .framespec import check_resolution

# pt: path tracing (next-event estimation + MIS); lt: light tracing (paths from the lights,
# each smooth vertex connected to the camera).
METHODS = ("pt", "lt")
# A frame without a budget is split into about this many passes (for progress and Ctrl-C).
PASSES_PER_FRAME = 8
# With a budget, a pass is sized to take about this fraction of the remaining time.
BUDGET_PASS_FRACTION = 0.25
MAX_SEED = 2**64 - 1


def available_cores() -> int:
    """The number of cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


@dataclass(frozen=True)
class RenderSettings:
    """Everything that determines the rendered images (plus scheduling: threads, budget).

    ``spp`` is the target number of samples per pixel; ``None`` means unlimited, which is only
    allowed with a ``time_budget_s``. ``threads=None`` uses every available core.
    """

    resolution: tuple[int, int]
    spp: int | None = 16
    max_depth: int = 8
    fps: float = 30.0
    shutter: float = 0.0
    seed: int = 0
    nee: bool = True
    threads: int | None = None
    method: str = "pt"
    time_budget_s: float | None = None

    def __post_init__(self) -> None:
        # Each message starts with the field name; the command line maps it to the flag.
        object.__setattr__(self, "resolution", _check("resolution", check_resolution, self.resolution))
        if self.spp is None:
            if self.time_budget_s is None:
                raise ValueError("spp: unlimited samples (None) need a time_budget_s")
        else:
            _check_int("spp", self.spp, minimum=1)
        _check_int("max_depth", self.max_depth, minimum=1)
        _check_int("seed", self.seed, minimum=0, maximum=MAX_SEED)
        if self.threads is not None:
            _check_int("threads", self.threads, minimum=1)
        if not _is_real(self.fps) or not math.isfinite(self.fps) or self.fps <= 0.0:
            raise ValueError(f"fps: must be a finite number > 0, got {self.fps!r}")
        if not _is_real(self.shutter) or not 0.0 <= self.shutter <= 1.0:
            raise ValueError(f"shutter: must be in [0, 1], got {self.shutter!r}")
        if self.time_budget_s is not None and (
            not _is_real(self.time_budget_s) or not math.isfinite(self.time_budget_s) or self.time_budget_s <= 0.0
        ):
            raise ValueError(f"time_budget_s: must be a finite number of seconds > 0, got {self.time_budget_s!r}")
        if self.method not in METHODS:
            raise ValueError(f"method: must be one of {', '.join(METHODS)}, got {self.method!r}")
        if not isinstance(self.nee, bool):
            raise ValueError(f"nee: must be a bool, got {self.nee!r}")

    @property
    def width(self) -> int:
        return self.resolution[0]

    @property
    def height(self) -> int:
        return self.resolution[1]

    def resolved_threads(self) -> int:
        return self.threads if self.threads is not None else available_cores()

    def to_dict(self) -> dict:
        d = asdict(self)
        d["resolution"] = list(self.resolution)
        d["threads"] = self.resolved_threads()
        return d


def _is_real(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _check(name: str, fn: Callable, value):
    try:
        return fn(value)
    except ValueError as exc:
        raise ValueError(f"{name}: {exc}") from None


def _check_int(name: str, value: object, *, minimum: int, maximum: int | None = None) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name}: must be an integer, got {value!r}")
    if value < minimum or (maximum is not None and value > maximum):
        bound = f">= {minimum}" if maximum is None else f"in {minimum}..{maximum}"
        raise ValueError(f"{name}: must be {bound}, got {value}")


@dataclass
class FrameAccumulator:
    """Running sums of one frame: mergeable by addition, divided by ``spp`` at the end."""

    frame: int
    time_s: float
    sums: np.ndarray
    spp: int = 0
    samples: int = 0
    rays: int = 0
    invalid: int = 0
    wall_time_s: float = 0.0

    def image(self) -> np.ndarray:
        """The frame as linear RGB float32 (H, W, 3), row 0 at the top."""
        if self.spp == 0:
            return np.zeros(self.sums.shape, dtype=np.float32)
        return (self.sums / self.spp).astype(np.float32)


@dataclass
class FrameResult:
    frame: int
    time_s: float
    image: np.ndarray
    spp: int
    samples: int
    rays: int
    wall_time_s: float
    invalid: int = 0  # samples the core discarded as NaN/inf, if it reports them

    def stats(self) -> dict:
        return {
            "frame": self.frame,
            "time_s": self.time_s,
            "wall_time_s": self.wall_time_s,
            "samples": self.samples,
            "spp": self.spp,
            "rays": self.rays,
        }


@dataclass
class JobStats:
    passes: int = 0
    render_wall_time_s: float = 0.0
    stopped_by: str | None = None  # "spp" or "time_budget"
    pass_spp: list[int] = field(default_factory=list)


class RenderJob:
    """Renders ``frames`` of a compiled scene; iterate :meth:`run` for the finished frames.

    ``deadline`` is a value of ``clock`` (default ``time.monotonic``) by which a budgeted render
    should end; without it, the deadline is ``time_budget_s`` after :meth:`run` starts.
    ``on_samples(n)`` is called after each core call with the number of frame-samples done
    (``n`` samples per pixel of one frame).
    """

    def __init__(
        self,
        native_scene,
        frames: Sequence[int],
        settings: RenderSettings,
        *,
        core,
        deadline: float | None = None,
        clock: Callable[[], float] = time.monotonic,
        on_samples: Callable[[int], None] | None = None,
    ) -> None:
        frames = [int(f) for f in frames]
        if not frames:
            raise ValueError("frames: no frames to render")
        if any(f < 0 for f in frames):
            raise ValueError("frames: frame numbers must be >= 0")
        if len(set(frames)) != len(frames):
            raise ValueError("frames: each frame may appear only once")
        self.scene = native_scene
        self.frames = frames
        self.settings = settings
        self.core = core
        self.deadline = deadline
        self.clock = clock
        self.on_samples = on_samples or (lambda n: None)
        self.stats = JobStats()

    # -- one core call ------------------------------------------------------------------------
    def _render_pass(self, acc: FrameAccumulator, spp_count: int) -> None:
        s = self.settings
        start = self.clock()
        sums, stats = self.core.render_frame(
            self.scene,
            int(acc.frame),
            int(s.width),
            int(s.height),
            int(acc.spp),
            int(spp_count),
            float(s.fps),
            float(s.shutter),
            int(s.max_depth),
            int(s.seed),
            bool(s.nee),
            int(s.resolved_threads()),
            method=s.method,
        )
        elapsed = self.clock() - start
        sums = np.asarray(sums)
        if sums.shape != acc.sums.shape:
            raise RuntimeError(f"render_frame returned an array of shape {sums.shape}, expected {acc.sums.shape}")
        acc.sums += sums
        acc.spp += spp_count
        acc.samples += int(stats.get("samples", 0))
        acc.rays += int(stats.get("rays", 0))
        acc.invalid += int(stats.get("invalid", 0))
        acc.wall_time_s += elapsed
        self.stats.render_wall_time_s += elapsed
        self.on_samples(spp_count)

    def _new_accumulator(self, frame: int) -> FrameAccumulator:
        s = self.settings
        return FrameAccumulator(
            frame=frame,
            time_s=frame / s.fps,
            sums=np.zeros((s.height, s.width, 3), dtype=np.float64),
        )

    @staticmethod
    def _result(acc: FrameAccumulator) -> FrameResult:
        return FrameResult(
            frame=acc.frame,
            time_s=acc.time_s,
            image=acc.image(),
            spp=acc.spp,
            samples=acc.samples,
            rays=acc.rays,
            wall_time_s=acc.wall_time_s,
            invalid=acc.invalid,
        )

    # -- scheduling ---------------------------------------------------------------------------
    def run(self) -> Iterator[FrameResult]:
        """Yield the finished frames in the order given."""
        if self.settings.time_budget_s is None:
            yield from self._run_frame_major()
        else:
            yield from self._run_budgeted()

    def _run_frame_major(self) -> Iterator[FrameResult]:
        spp = self.settings.spp
        assert spp is not None
        chunk = max(1, math.ceil(spp / PASSES_PER_FRAME))
        for frame in self.frames:
            acc = self._new_accumulator(frame)
            while acc.spp < spp:
                self._render_pass(acc, min(chunk, spp - acc.spp))
            yield self._result(acc)
        self.stats.passes = math.ceil(spp / chunk)
        self.stats.pass_spp = [min(chunk, spp - i) for i in range(0, spp, chunk)]
        self.stats.stopped_by = "spp"

    def _run_budgeted(self) -> Iterator[FrameResult]:
        s = self.settings
        deadline = self.deadline
        if deadline is None:
            deadline = self.clock() + float(s.time_budget_s)
        accs = [self._new_accumulator(f) for f in self.frames]
        done = 0  # samples per pixel completed in every frame
        pass_spp = 1
        spent = 0.0  # wall time of the passes so far
        while True:
            start = self.clock()
            for acc in accs:
                self._render_pass(acc, pass_spp)
            spent += self.clock() - start
            done += pass_spp
            self.stats.passes += 1
            self.stats.pass_spp.append(pass_spp)
            if s.spp is not None and done >= s.spp:
                self.stats.stopped_by = "spp"
                break
            # The floor keeps a clock that did not visibly advance from looping for ever.
            seconds_per_spp = max(spent / done, 1e-9)
            remaining = deadline - self.clock()
            # Grow at most geometrically: early estimates include start-up costs.
            n = max(1, min(math.floor(remaining * BUDGET_PASS_FRACTION / seconds_per_spp), 2 * done))
            if s.spp is not None:
                n = min(n, s.spp - done)
            if n * seconds_per_spp > remaining:
                self.stats.stopped_by = "time_budget"
                break
            pass_spp = n
        for acc in accs:
            yield self._result(acc)
