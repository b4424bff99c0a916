"""``pathsweep reference SCENE --out DIR --spp N``: a high-sample reference with its variance.

The frames are path traced exactly as ``pathsweep render`` would (same :class:`RenderJob`
machinery, same core calls), but each frame's ``N`` samples are taken in ``K`` passes over
disjoint, contiguous sample-index ranges. Samples are addressed by (seed, frame, pixel, sample
index), so the passes are independent estimates of the same pixel values, and the spread of the
pass means gives the variance of the final mean:

    M = sum_i n_i m_i / N                                 (= the render's image, all N samples)
    Var[M] ~= sum_i n_i (m_i - M)^2 / ((K - 1) N)

(an unbiased estimate; with equal pass sizes it is the sample variance of the K pass means
divided by K). Writes ``DIR/frames/NNNN.exr`` (the mean, as ``render`` writes it, plus a PNG
preview), ``DIR/variance/NNNN.exr`` (per pixel and channel, the variance of the mean) and
``DIR/render.json`` (``render``'s report plus ``"reference": true``). See docs/metrics.md.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from .. import __version__, metrics, output
from .._native import core
from ..cli import (
    EXIT_OK,
    UsageError,
    _check_out,
    _check_settings,
    _environment_setting,
    _load_scene,
    _settings_report,
    _totals,
    _wrote,
    add_scene_flags,
    integer,
    peak_memory_bytes,
)
from ..progress import Progress
from ..render_job import FrameResult, RenderJob, RenderSettings

DEFAULT_PASSES = 8
MIN_PASSES = 8  # fewer make the variance estimate too rough: its relative error is about sqrt(2 / (K - 1))


def add_parser(subparsers) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "reference",
        help="render a high-sample reference with its per-pixel variance",
        description=(
            "Path trace frames of SCENE with --spp samples per pixel, in --passes independent passes, into "
            "--out DIR: frames/NNNN.exr (the mean, as `pathsweep render` writes it), variance/NNNN.exr (the "
            "per-pixel, per-channel variance of that mean, estimated from the passes) and render.json. "
            "An existing output folder is replaced only when the render succeeds."
        ),
        allow_abbrev=False,
    )
    add_scene_flags(parser, after={"--out": _add_sample_flags})
    # What `render` has and a reference does not vary: always path tracing with NEE, no budget.
    parser.set_defaults(method="pt", nee=True, time_budget=None)
    return parser


def _add_sample_flags(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--spp", type=integer, metavar="N", required=True, help="samples per pixel (>= --passes)")
    parser.add_argument(
        "--passes",
        type=integer,
        metavar="K",
        default=DEFAULT_PASSES,
        help=f"independent passes the samples are split into for the variance estimate (>= {MIN_PASSES}, "
        f"default {DEFAULT_PASSES})",
    )


# ---------------------------------------------------------------------------------------------
# The pass loop


def pass_sizes(spp: int, passes: int) -> list[int]:
    """Split ``spp`` samples into ``passes`` contiguous ranges whose sizes differ by at most one."""
    base, extra = divmod(spp, passes)
    return [base + (1 if i < extra else 0) for i in range(passes)]


@dataclass
class ReferenceFrame:
    result: FrameResult  # the mean over all samples, as RenderJob gives it
    variance: np.ndarray  # float32 (H, W, 3): estimated variance of result.image


class ReferenceJob(RenderJob):
    """A :class:`RenderJob` that renders each frame in ``passes`` independent passes.

    Every core call goes through :meth:`RenderJob._render_pass`, so timing, statistics and
    progress are the render's. The passes are merged with a weighted Welford update (no
    cancellation: a pixel whose samples are all equal gets a variance of exactly 0).
    """

    def __init__(self, native_scene, frames, settings: RenderSettings, *, passes: int, core, on_samples=None):
        if settings.spp is None or passes < 2 or settings.spp < passes:
            raise ValueError(f"passes: need 2 <= passes <= spp, got {passes} passes for spp {settings.spp}")
        super().__init__(native_scene, frames, settings, core=core, on_samples=on_samples)
        self.passes = passes

    def run(self) -> Iterator[ReferenceFrame]:  # type: ignore[override]
        sizes = pass_sizes(int(self.settings.spp), self.passes)
        for frame in self.frames:
            total = self._new_accumulator(frame)
            mean = np.zeros_like(total.sums)
            m2 = np.zeros_like(total.sums)
            for n in sizes:
                part = self._new_accumulator(frame)
                part.spp = total.spp  # this pass takes sample indices [total.spp, total.spp + n)
                self._render_pass(part, n)
                total.sums += part.sums
                total.spp += n
                total.samples += part.samples
                total.rays += part.rays
                total.invalid += part.invalid
                total.wall_time_s += part.wall_time_s
                pass_mean = part.sums / n
                delta = pass_mean - mean
                mean += delta * (n / total.spp)
                m2 += n * delta * (pass_mean - mean)
            variance = np.maximum(m2, 0.0) / ((self.passes - 1) * total.spp)
            yield ReferenceFrame(self._result(total), variance.astype(np.float32))
        self.stats.passes = self.passes
        self.stats.pass_spp = sizes
        self.stats.stopped_by = "spp"


def expected_relmse(image: np.ndarray, variance: np.ndarray) -> float:
    """About the relmse of this reference against the converged image: mean of Var / (mean^2 + eps)."""
    image = np.asarray(image, dtype=np.float64)
    return float(np.mean(np.asarray(variance, dtype=np.float64) / (image * image + metrics.EPS)))


# ---------------------------------------------------------------------------------------------
# The command


def run(args: argparse.Namespace) -> int:
    started = time.monotonic()
    _check_out(args)
    settings = _check_settings(args)
    if args.passes < MIN_PASSES:
        raise UsageError(f"argument --passes: must be >= {MIN_PASSES}, got {args.passes}")
    if args.spp < args.passes:
        raise UsageError(f"argument --spp: must be >= --passes ({args.passes}), got {args.spp}")

    scene, settings, frame_range = _load_scene(args, settings)
    frames = frame_range.frames()

    with Progress(len(frames) * args.spp, desc="reference") as progress:
        job = ReferenceJob(scene.native, frames, settings, passes=args.passes, core=core(), on_samples=progress.update)
        with output.StagedDirectory(args.out) as stage:
            records = []
            invalid = 0
            (stage.path / "frames").mkdir()
            (stage.path / "variance").mkdir()
            for item in job.run():
                result = item.result
                output.write_exr(stage.path / "frames" / output.frame_name(result.frame, "exr"), result.image)
                output.write_png(stage.path / "frames" / output.frame_name(result.frame, "png"), result.image)
                output.write_exr(stage.path / "variance" / output.frame_name(result.frame, "exr"), item.variance)
                records.append(
                    {
                        **result.stats(),
                        "variance_mean": float(np.mean(item.variance, dtype=np.float64)),
                        "expected_relmse": expected_relmse(result.image, item.variance),
                    }
                )
                invalid += result.invalid
            report = {
                "version": __version__,
                "command": _command(args, settings, frame_range),
                "scene": str(args.scene),
                "reference": True,
                "settings": {**_settings_report(args, settings, frame_range), "passes": args.passes},
                "camera": scene.info().get("camera"),
                "warnings": scene.warnings,
                "frames": records,
                **_totals(job, records, started),
                "variance": (
                    "variance/NNNN.exr: per pixel and channel, the variance of the mean in frames/NNNN.exr, "
                    "estimated from the independent passes"
                ),
                "expected_relmse": float(np.mean([r["expected_relmse"] for r in records])),
                "invalid_samples": invalid,
                "peak_memory_bytes": peak_memory_bytes(),
            }
            output.write_json(stage.path / "render.json", report)
            stage.commit()

    print(
        f"{_wrote(args, records, settings)}, {args.spp} spp in {args.passes} passes, "
        f"expected relmse {report['expected_relmse']:.3g}, {report['total_wall_time_s']:.1f} s"
    )
    return EXIT_OK


def _command(args: argparse.Namespace, settings: RenderSettings, frame_range) -> list[str]:
    """An equivalent command line, with every setting spelled out."""
    command = ["pathsweep", "reference", str(args.scene), "--out", str(args.out)]
    command += ["--spp", str(args.spp), "--passes", str(args.passes), "--frames", str(frame_range)]
    command += ["--fps", repr(settings.fps), "--resolution", f"{settings.width}x{settings.height}"]
    command += ["--max-depth", str(settings.max_depth), "--shutter", repr(settings.shutter)]
    command += ["--seed", str(settings.seed)]
    if args.threads is not None:
        command += ["--threads", str(args.threads)]
    if args.camera is not None:
        command += ["--camera", args.camera]
    env = _environment_setting(args.environment)
    if env is not None:
        command += ["--environment", ",".join(repr(float(v)) for v in env) if isinstance(env, list) else env]
        command += ["--environment-rotation", repr(args.environment_rotation)]
    return command
