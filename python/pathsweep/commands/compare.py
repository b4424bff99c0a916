"""``pathsweep compare CANDIDATE_DIR REFERENCE_DIR``: error and flicker metrics of a render.

Both arguments are run folders holding ``frames/NNNN.exr`` (a ``pathsweep render`` or
``pathsweep reference`` output; the reference needs nothing else). Every candidate frame is
compared with the reference frame of the same number; reference frames the candidate lacks are
ignored. Writes ``CANDIDATE_DIR/metrics.json`` and ``CANDIDATE_DIR/plots/{error,flicker}.png``
(each file atomically, metrics.json last) and prints a summary table. The metrics are defined in
:mod:`pathsweep.metrics` and explained in docs/metrics.md.
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

import numpy as np

from .. import __version__, metrics, output
from ..cli import EXIT_OK, UsageError

FRAME_FILE = re.compile(r"^(\d{4,})\.exr$")
METRICS_FILE = "metrics.json"
PLOTS = "plots"


def add_parser(subparsers) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "compare",
        help="compare a render with a reference: MSE, relative MSE, FLIP and temporal flicker",
        description=(
            "Compare the frames of CANDIDATE_DIR (frames/NNNN.exr) with the frames of the same number in "
            "REFERENCE_DIR. Writes CANDIDATE_DIR/metrics.json (per frame and for the whole animation: mse, "
            "relmse, flip, flicker, flicker_flip), CANDIDATE_DIR/plots/error.png and plots/flicker.png, and "
            "prints a summary. See docs/metrics.md for the definitions."
        ),
        allow_abbrev=False,
    )
    parser.add_argument("candidate", metavar="CANDIDATE_DIR", type=Path, help="run folder to evaluate (written to)")
    parser.add_argument("reference", metavar="REFERENCE_DIR", type=Path, help="run folder of the reference")
    return parser


# ---------------------------------------------------------------------------------------------
# Reading run folders


def list_frames(folder: Path, what: str) -> dict[int, Path]:
    """The ``frames/NNNN.exr`` files of a run folder, by frame number; a bad folder is a usage error."""
    if not folder.exists():
        raise UsageError(f"argument {what}: no such folder: {folder}")
    if not folder.is_dir():
        raise UsageError(f"argument {what}: not a folder: {folder}")
    frames_dir = folder / "frames"
    if not frames_dir.is_dir():
        raise UsageError(f"argument {what}: {folder} is not a run folder (it has no frames/ folder)")
    found: dict[int, Path] = {}
    for path in frames_dir.iterdir():
        match = FRAME_FILE.match(path.name)
        if match and path.is_file():
            number = int(match.group(1))
            if number in found:
                raise ValueError(f"{frames_dir}: frame {number} appears twice ({found[number].name}, {path.name})")
            found[number] = path
    if not found:
        raise UsageError(f"argument {what}: {frames_dir} holds no NNNN.exr frames")
    return dict(sorted(found.items()))


def load_frame(path: Path) -> np.ndarray:
    try:
        image = output.read_exr(path)
    except ValueError:
        raise
    except Exception as exc:  # noqa: BLE001 - OpenEXR raises RuntimeError/OSError for a damaged file
        raise ValueError(f"{path}: cannot read the EXR file: {exc}") from None
    bad = int(np.count_nonzero(~np.isfinite(image)))
    if bad:
        raise ValueError(f"{path}: {bad} non-finite (NaN or infinite) values")
    return image


def _fps(folder: Path) -> float | None:
    """The frame rate recorded in a run folder's render.json, if any."""
    try:
        fps = json.loads((folder / "render.json").read_text())["settings"]["fps"]
        fps = float(fps)
        return fps if fps > 0 else None
    except (OSError, ValueError, KeyError, TypeError):
        return None


def match_frames(candidate: dict[int, Path], reference: dict[int, Path], reference_dir: Path) -> list[int]:
    missing = [n for n in candidate if n not in reference]
    if missing:
        more = f" (and {len(missing) - 1} more)" if len(missing) > 1 else ""
        raise ValueError(
            f"{reference_dir / 'frames' / output.frame_name(missing[0], 'exr')}: the reference has no frame "
            f"{missing[0]}, which the candidate has{more}"
        )
    return list(candidate)


# ---------------------------------------------------------------------------------------------
# The command


def run(args: argparse.Namespace) -> int:
    candidate_dir: Path = args.candidate
    reference_dir: Path = args.reference
    candidate = list_frames(candidate_dir, "CANDIDATE_DIR")
    reference = list_frames(reference_dir, "REFERENCE_DIR")
    numbers = match_frames(candidate, reference, reference_dir)

    shape: list[int] = []

    def pairs():
        for n in numbers:
            c = load_frame(candidate[n])
            r = load_frame(reference[n])
            if c.shape != r.shape:
                raise ValueError(
                    f"frame {n}: {candidate[n]} is {c.shape[1]}x{c.shape[0]} but {reference[n]} is "
                    f"{r.shape[1]}x{r.shape[0]}; resolutions must match"
                )
            shape[:] = c.shape
            yield n, c, r

    result = metrics.sequence_metrics(pairs())
    report = {
        "version": __version__,
        "candidate": str(candidate_dir),
        "reference": str(reference_dir),
        "resolution": [int(shape[1]), int(shape[0])],
        "frames_compared": len(numbers),
        "pairs": len(numbers) - 1,
        "epsilon": metrics.EPS,
        "flip_settings": metrics.flip_parameters(),
        **{name: result[name] for name in metrics.METRICS},
        "frames": result["frames"],
    }

    plots = candidate_dir / PLOTS
    plots.mkdir(exist_ok=True)
    fps = _fps(candidate_dir)
    write_error_plot(plots / "error.png", result["frames"], fps)
    write_flicker_plot(plots / "flicker.png", result["frames"], fps)
    output.write_json(candidate_dir / METRICS_FILE, report)

    print(summary(report))
    print(f"wrote {candidate_dir / METRICS_FILE}, {plots / 'error.png'}, {plots / 'flicker.png'}")
    return EXIT_OK


# ---------------------------------------------------------------------------------------------
# Summary and plots


def _fmt(value: float | None) -> str:
    return f"{value:11.4e}" if value is not None else f"{'-':>11}"


def summary(report: dict) -> str:
    frames = report["frames"]
    n = report["frames_compared"]
    lines = [
        f"compared {n} frame{'s' if n != 1 else ''} ({report['pairs']} pair{'s' if report['pairs'] != 1 else ''}) "
        f"of {report['candidate']} with {report['reference']}",
        f"{'metric':<13}{'mean':>11}  {'max':>11}  at",
    ]
    for name in metrics.METRICS:
        values = [(f[name], f["frame"]) for f in frames if f[name] is not None]
        if values:
            worst, at = max(values)
            if name in metrics.PAIR_METRICS:
                following = frames[[f["frame"] for f in frames].index(at) + 1]["frame"]
                where = f"frames {at}-{following}"
            else:
                where = f"frame {at}"
        else:
            worst, where = None, ""
        lines.append(f"{name:<13}{_fmt(report[name])}  {_fmt(worst)}  {where}".rstrip())
    return "\n".join(lines)


def _figure(rows: int):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 2.6 * rows), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]
    return fig, axes


def _time_axis(ax, fps: float | None) -> None:
    if fps:
        secondary = ax.secondary_xaxis("top", functions=(lambda f: f / fps, lambda t: t * fps))
        secondary.set_xlabel("time (s)")


def _save(fig, path: Path) -> None:
    with output.atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=100)


def _series(ax, x, y, label: str, mean: float | None) -> None:
    ax.plot(x, y, marker="o", markersize=3, linewidth=1)
    if mean is not None:
        ax.axhline(mean, color="grey", linestyle="--", linewidth=0.8, label=f"mean {mean:.3g}")
        ax.legend(loc="upper right", fontsize="small")
    from matplotlib.ticker import MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_ylabel(label)
    ax.set_ylim(bottom=0)
    ax.grid(True, alpha=0.3)


def write_error_plot(path: Path, frames: list[dict], fps: float | None) -> None:
    """relmse and FLIP per frame."""
    fig, (top, bottom) = _figure(2)
    x = [f["frame"] for f in frames]
    for ax, name in ((top, "relmse"), (bottom, "flip")):
        y = [f[name] for f in frames]
        _series(ax, x, y, name, float(np.mean(y)) if y else None)
    _time_axis(top, fps)
    top.set_title("error per frame")
    bottom.set_xlabel("frame")
    _save(fig, path)


def write_flicker_plot(path: Path, frames: list[dict], fps: float | None) -> None:
    """flicker and flicker_flip per pair of consecutive compared frames, at the pair's first frame."""
    fig, (top, bottom) = _figure(2)
    pairs = frames[:-1]
    x = [f["frame"] for f in pairs]
    for ax, name in ((top, "flicker"), (bottom, "flicker_flip")):
        y = [f[name] for f in pairs]
        if y:
            _series(ax, x, y, name, float(np.mean(y)))
        else:
            ax.set_ylabel(name)
            ax.text(0.5, 0.5, "one frame: no consecutive pairs", ha="center", va="center", transform=ax.transAxes)
    _time_axis(top, fps)
    top.set_title("temporal flicker per pair of consecutive frames (k, next)")
    bottom.set_xlabel("frame k")
    _save(fig, path)
