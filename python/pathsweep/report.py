"""A self-contained HTML report comparing render folders (``pathsweep report``).

The page needs nothing but itself: videos, frames and plots are embedded as ``data:`` URIs, the
style sheet and the script are inline, and there is no external URL. It shows what the folders
hold and leaves out what they do not:

* a table in the form of the paper's Table 1: method, iterations, samples, time for the first
  frame, update time, disk per frame, peak memory, whole-animation error (relMSE, FLIP) and
  flicker (relMSE and FLIP of the frame differences) -- one row per run and one for the reference;
* the animations side by side (``animation.mp4``; a single frame is shown as its PNG, and a
  folder with several frames but no MP4 gets one encoded here from its frames);
* a crop viewer: a frame slider and a region chosen by clicking or dragging on any frame; the
  region is shown magnified (nearest neighbour) for every run and the reference;
* plots: an overlay of the per-frame metrics of all runs (drawn here with matplotlib) and each
  run's own ``plots/*.png`` written by ``pathsweep compare``.

Every field of ``render.json`` and ``metrics.json`` is optional; a missing value is shown as '–'.
"""

from __future__ import annotations

import base64
import datetime
import html
import io
import json
import math
import os
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import __version__, output

# The crop viewer embeds one PNG per frame and column; longer animations are subsampled evenly.
MAX_CROP_FRAMES = 120

DASH = "–"
METRIC_KEYS = ("relmse", "flip", "flicker", "flicker_flip")
METRIC_NAMES = {"relmse": "relMSE", "flip": "FLIP", "flicker": "flicker", "flicker_flip": "flicker (FLIP)"}
# matplotlib's tab10, so the table, the videos and the overlay plot share a colour per column.
COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22")
REFERENCE_COLOR = "#222222"

Warn = Callable[[str], None]


class ReportError(ValueError):
    """A folder given to the report cannot be used (missing, not a folder, holds no render).

    ``argument`` names the command-line argument it came from: ``RUN_DIR`` or ``--reference``.
    """

    def __init__(self, message: str, argument: str = "RUN_DIR") -> None:
        super().__init__(message)
        self.argument = argument


# ---------------------------------------------------------------------------------------------
# Reading the folders


@dataclass
class Folder:
    """A run or reference folder and what could be read from it."""

    path: Path
    label: str
    is_reference: bool = False
    render: dict = field(default_factory=dict)
    metrics: dict = field(default_factory=dict)
    pngs: dict[int, Path] = field(default_factory=dict)  # frame number -> frames/NNNN.png
    exrs: dict[int, Path] = field(default_factory=dict)  # frame number -> frames/NNNN.exr
    mp4: Path | None = None
    color: str = REFERENCE_COLOR

    @property
    def settings(self) -> dict:
        s = self.render.get("settings")
        return s if isinstance(s, dict) else {}

    @property
    def method(self) -> str:
        method = self.settings.get("method")
        if isinstance(method, str) and method:
            return method
        return "reference" if self.is_reference else DASH

    @property
    def frame_records(self) -> list[dict]:
        frames = self.render.get("frames")
        return [f for f in frames if isinstance(f, dict)] if isinstance(frames, list) else []

    @property
    def frame_numbers(self) -> list[int]:
        numbers = set(self.pngs) | set(self.exrs)
        if not numbers:
            numbers = {int(f["frame"]) for f in self.frame_records if _is_int(f.get("frame"))}
        return sorted(numbers)

    @property
    def fps(self) -> float | None:
        fps = self.settings.get("fps")
        return float(fps) if _is_number(fps) and fps > 0 else None

    def time_of(self, frame: int) -> float | None:
        for record in self.frame_records:
            if record.get("frame") == frame and _is_number(record.get("time_s")):
                return float(record["time_s"])
        return frame / self.fps if self.fps else None

    def metric_frames(self) -> dict[int, dict]:
        frames = self.metrics.get("frames")
        if not isinstance(frames, list):
            return {}
        return {int(f["frame"]): f for f in frames if isinstance(f, dict) and _is_int(f.get("frame"))}


def _is_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _is_int(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _read_json(path: Path, warn: Warn) -> dict:
    if not path.is_file():
        return {}
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        warn(f"{path}: cannot be read, ignored ({exc})")
        return {}
    if not isinstance(data, dict):
        warn(f"{path}: not a JSON object, ignored")
        return {}
    return data


def load_folder(
    path: str | os.PathLike, *, label: str, is_reference: bool = False, warn: Warn = lambda _: None
) -> Folder:
    """Read a run folder (``render.json``, ``metrics.json``, ``frames/``, ``animation.mp4``)."""
    path = Path(path)
    if not path.exists():
        raise ReportError(f"{path}: no such folder")
    if not path.is_dir():
        raise ReportError(f"{path}: not a folder")
    folder = Folder(path=path, label=label, is_reference=is_reference)
    folder.render = _read_json(path / "render.json", warn)
    if not is_reference:
        folder.metrics = _read_json(path / "metrics.json", warn)
    frames_dir = path / "frames"
    if frames_dir.is_dir():
        for entry in frames_dir.iterdir():
            if entry.stem.isdigit() and entry.is_file():
                if entry.suffix.lower() == ".png":
                    folder.pngs[int(entry.stem)] = entry
                elif entry.suffix.lower() == ".exr":
                    folder.exrs[int(entry.stem)] = entry
    mp4 = path / "animation.mp4"
    folder.mp4 = mp4 if mp4.is_file() else None
    if not folder.render and not folder.pngs and not folder.exrs and folder.mp4 is None:
        raise ReportError(f"{path}: holds no render (no render.json, frames/ or animation.mp4)")
    return folder


def find_reference(runs: Sequence[Folder], warn: Warn = lambda _: None) -> Path | None:
    """The reference folder named by the runs' ``metrics.json``, if one of them exists."""
    found: Path | None = None
    for run in runs:
        name = run.metrics.get("reference")
        if not isinstance(name, str) or not name:
            continue
        given = Path(name)
        candidates = [given] if given.is_absolute() else [given, run.path / given, run.path.parent / given]
        existing = next((c for c in candidates if c.is_dir()), None)
        if existing is None:
            warn(f"{run.path / 'metrics.json'}: its reference {name} does not exist")
        elif found is None:
            found = existing
        elif existing.resolve() != found.resolve():
            warn(f"{run.path / 'metrics.json'}: its reference {name} differs from {found}; showing {found}")
    return found


def _labels(paths: Sequence[Path]) -> list[str]:
    """Short, distinct names: the folder names, with parents added where two would clash."""
    parts = [p.resolve().parts for p in paths]
    depth = 1
    while True:
        labels = ["/".join(p[-depth:]) or str(path) for p, path in zip(parts, paths, strict=True)]
        if len(set(labels)) == len(labels) or depth >= max(len(p) for p in parts):
            return labels
        depth += 1


# ---------------------------------------------------------------------------------------------
# The summary table


def _folder_bytes(path: Path) -> int:
    total = 0
    for root, _dirs, files in os.walk(path):
        for name in files:
            try:
                total += os.lstat(os.path.join(root, name)).st_size
            except OSError:
                pass
    return total


def summary(folder: Folder) -> dict:
    """The Table 1 quantities of a folder; None where the folder does not say."""
    render = folder.render
    records = folder.frame_records
    walls = [float(r["wall_time_s"]) for r in records if _is_number(r.get("wall_time_s"))]
    passes = render.get("passes") if _is_int(render.get("passes")) else None

    samples = render.get("samples") if _is_number(render.get("samples")) else None
    if samples is None and records and all(_is_number(r.get("samples")) for r in records):
        samples = sum(r["samples"] for r in records)
    spps = [int(r["spp"]) for r in records if _is_number(r.get("spp"))]
    if not spps and _is_number(folder.settings.get("spp")):
        spps = [int(folder.settings["spp"])]

    first = walls[0] if walls else None
    update, per = None, None
    if len(walls) > 1:
        update, per = sum(walls[1:]) / len(walls[1:]), "frame"
    elif passes and passes > 1:
        total = render.get("render_wall_time_s")
        total = float(total) if _is_number(total) else sum(walls) if walls else None
        if total is not None:
            update, per = total / passes, "pass"

    n_frames = len(records) or len(folder.frame_numbers)
    frames_dir = folder.path / "frames"
    disk = _folder_bytes(frames_dir) / n_frames if n_frames and frames_dir.is_dir() else None
    memory = render.get("peak_memory_bytes") if _is_number(render.get("peak_memory_bytes")) else None

    metrics = {}
    if not folder.is_reference:
        for key in METRIC_KEYS:
            value = folder.metrics.get(key)
            metrics[key] = float(value) if _is_number(value) else None
    return {
        "method": folder.method,
        "iterations": passes,
        "samples": samples,
        "spp": (min(spps), max(spps)) if spps else None,
        "first_frame_s": first,
        "update_s": update,
        "update_per": per,
        "frames": n_frames,
        "disk_per_frame": disk,
        "peak_memory_bytes": memory,
        **metrics,
    }


def fmt_seconds(s: float | None) -> str:
    if s is None:
        return DASH
    if s < 1e-3:
        return f"{s * 1e6:.3g} µs"
    if s < 1:
        return f"{s * 1e3:.3g} ms"
    if s < 60:
        return f"{s:.3g} s"
    minutes, seconds = divmod(s, 60)
    if minutes < 60:
        return f"{int(minutes)} min {seconds:02.0f} s"
    hours, minutes = divmod(minutes, 60)
    return f"{int(hours)} h {int(minutes):02d} min"


def fmt_bytes(n: float | None) -> str:
    if n is None:
        return DASH
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if abs(n) < 1024 or unit == "TiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.3g} {unit}"
        n /= 1024
    raise AssertionError


def fmt_count(n: float | None) -> str:
    if n is None:
        return DASH
    for scale, suffix in ((1e12, " T"), (1e9, " G"), (1e6, " M"), (1e3, " k")):
        if abs(n) >= scale:
            return f"{n / scale:.3g}{suffix}"
    return f"{n:.0f}"


def fmt_metric(x: float | None) -> str:
    return DASH if x is None else f"{x:.3g}"


# ---------------------------------------------------------------------------------------------
# Media


def _data_uri(mime: str, data: bytes) -> str:
    return f"data:{mime};base64,{base64.b64encode(data).decode('ascii')}"


def _png_bytes(rgb8: np.ndarray) -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(rgb8, dtype=np.uint8)).save(buf, format="PNG")
    return buf.getvalue()


def frame_rgb8(folder: Folder, frame: int) -> np.ndarray | None:
    """A frame as 8-bit sRGB: its PNG, else its EXR encoded."""
    from PIL import Image

    if frame in folder.pngs:
        with Image.open(folder.pngs[frame]) as im:
            return np.asarray(im.convert("RGB"))
    if frame in folder.exrs:
        return output.srgb_encode(output.read_exr(folder.exrs[frame]))
    return None


def frame_png(folder: Folder, frame: int, warn: Warn) -> bytes | None:
    """A frame's PNG file as is, or one made from its EXR."""
    try:
        if frame in folder.pngs:
            return folder.pngs[frame].read_bytes()
        if frame in folder.exrs:
            return _png_bytes(frame_rgb8(folder, frame))
    except (OSError, ValueError) as exc:
        warn(f"{folder.path}: frame {frame}: cannot be read ({exc})")
    return None


def video_bytes(folder: Folder, fps: float, warn: Warn) -> bytes | None:
    """``animation.mp4``, or for several frames without one, an MP4 encoded from the frames."""
    if folder.mp4 is not None:
        return folder.mp4.read_bytes()
    frames = folder.frame_numbers
    if len(frames) < 2:
        return None
    try:
        with tempfile.TemporaryDirectory(prefix="pathsweep-report-") as tmp:
            path = Path(tmp) / "animation.mp4"
            writer = None
            for frame in frames:
                rgb8 = frame_rgb8(folder, frame)
                if rgb8 is None:
                    continue
                if writer is None:
                    writer = output.Mp4Writer(path, rgb8.shape[1], rgb8.shape[0], fps).__enter__()
                writer.append(rgb8)
            if writer is None:
                return None
            writer.__exit__(None, None, None)
            return path.read_bytes()
    except Exception as exc:  # noqa: BLE001 - a video we cannot make is left out, not fatal
        warn(f"{folder.path}: no animation.mp4, and one could not be encoded from frames/ ({exc})")
        return None


def _crop_frames(columns: Sequence[Folder]) -> tuple[list[int], int]:
    """The frames the crop viewer offers (at most MAX_CROP_FRAMES, evenly spread) and how many there are."""
    frames = sorted({f for c in columns for f in (*c.pngs, *c.exrs)})
    total = len(frames)
    if total > MAX_CROP_FRAMES:
        picks = np.unique(np.round(np.linspace(0, total - 1, MAX_CROP_FRAMES)).astype(int))
        frames = [frames[i] for i in picks]
    return frames, total


# ---------------------------------------------------------------------------------------------
# The overlay plot


def overlay_plot(runs: Sequence[Folder]) -> bytes | None:
    """Per-frame relMSE, FLIP, flicker and flicker (FLIP) of every run over time, as a PNG."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    series: dict[str, list[tuple[Folder, list[float], list[float]]]] = {k: [] for k in METRIC_KEYS}
    use_time = all(run.fps or run.frame_records for run in runs)
    for run in runs:
        frames = run.metric_frames()
        for key in METRIC_KEYS:
            xs, ys = [], []
            for frame in sorted(frames):
                value = frames[frame].get(key)
                t = run.time_of(frame) if use_time else frame
                if _is_number(value) and t is not None:
                    xs.append(float(t))
                    ys.append(float(value))
            if ys:
                series[key].append((run, xs, ys))
    panels = [k for k in METRIC_KEYS if series[k]]
    if not panels:
        return None

    cols = 2 if len(panels) > 1 else 1
    rows = math.ceil(len(panels) / cols)
    fig = Figure(figsize=(5.2 * cols, 3.0 * rows), dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    for i, key in enumerate(panels):
        ax = fig.add_subplot(rows, cols, i + 1)
        for run, xs, ys in series[key]:
            ax.plot(
                xs,
                ys,
                color=run.color,
                label=run.label,
                linewidth=1.4,
                marker="o" if len(xs) < 30 else None,
                markersize=3,
            )
        if all(y > 0 for _, _, ys in series[key] for y in ys):
            ax.set_yscale("log")
        ax.set_title(METRIC_NAMES[key], fontsize=10)
        ax.set_xlabel("time (s)" if use_time else "frame", fontsize=9)
        ax.tick_params(labelsize=8)
        ax.grid(True, alpha=0.3, linewidth=0.6)
        for side in ("top", "right"):
            ax.spines[side].set_visible(False)
    handles, labels = fig.axes[0].get_legend_handles_labels()
    if len(runs) > 1 or len(handles) > 0:
        fig.legend(handles, labels, loc="outside lower center", ncols=min(len(labels), 5), fontsize=9, frameon=False)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    return buf.getvalue()


# ---------------------------------------------------------------------------------------------
# The page


@dataclass
class Report:
    html: str
    runs: list[Folder]
    reference: Folder | None


def _e(text: object) -> str:
    return html.escape(str(text), quote=True)


def _swatch(color: str) -> str:
    return f'<span class="swatch" style="background:{color}"></span>'


def _samples_cell(s: dict) -> str:
    if s["samples"] is None and s["spp"] is None:
        return DASH
    parts = [fmt_count(s["samples"])] if s["samples"] is not None else []
    if s["spp"] is not None:
        lo, hi = s["spp"]
        parts.append(
            f'<span class="dim">({lo} spp)</span>' if lo == hi else f'<span class="dim">({lo}–{hi} spp)</span>'
        )
    return " ".join(parts)


def _table(columns: Sequence[Folder]) -> str:
    sums = [summary(c) for c in columns]
    best = {}
    for key in METRIC_KEYS:
        values = [s.get(key) for s in sums if s.get(key) is not None]
        best[key] = min(values) if len(values) > 1 else None
    head = (
        "<thead><tr>"
        '<th rowspan="2" class="l">Run</th><th rowspan="2" class="l">Method</th><th rowspan="2">Iterations</th>'
        '<th rowspan="2">Samples</th><th colspan="2" class="group">Time</th><th colspan="2" class="group">Memory</th>'
        '<th colspan="2" class="group">Error</th><th colspan="2" class="group">Flicker</th></tr>'
        "<tr><th>first frame</th><th>update</th><th>disk / frame</th><th>peak</th>"
        "<th>relMSE</th><th>FLIP</th><th>relMSE</th><th>FLIP</th></tr></thead>"
    )
    rows = []
    for folder, s in zip(columns, sums, strict=True):
        update = fmt_seconds(s["update_s"])
        if s["update_per"]:
            update += f' <span class="dim">/ {s["update_per"]}</span>'
        cells = [
            f'<td class="l run">{_swatch(folder.color)}{_e(folder.label)}'
            + (' <span class="badge">reference</span>' if folder.is_reference else "")
            + "</td>",
            f'<td class="l method">{_e(s["method"])}</td>',
            f"<td>{s['iterations'] if s['iterations'] is not None else DASH}</td>",
            f"<td>{_samples_cell(s)}</td>",
            f"<td>{fmt_seconds(s['first_frame_s'])}</td>",
            f"<td>{update}</td>",
            f"<td>{fmt_bytes(s['disk_per_frame'])}</td>",
            f"<td>{fmt_bytes(s['peak_memory_bytes'])}</td>",
        ]
        for key in METRIC_KEYS:
            value = s.get(key)
            cls = ' class="best"' if value is not None and value == best[key] else ""
            cells.append(f"<td{cls}>{fmt_metric(value)}</td>")
        kind = "reference" if folder.is_reference else "run"
        rows.append(f'<tr data-kind="{kind}" data-label="{_e(folder.label)}">{"".join(cells)}</tr>')
    return f'<table class="t1" id="summary-table">{head}<tbody>{"".join(rows)}</tbody></table>'


def _describe(folder: Folder) -> str:
    """One line under a video: resolution, frames, spp, fps."""
    s = folder.settings
    bits = []
    res = s.get("resolution")
    if isinstance(res, list) and len(res) == 2:
        bits.append(f"{res[0]}×{res[1]}")
    n = len(folder.frame_records) or len(folder.frame_numbers)
    if n:
        bits.append(f"{n} frame{'s' if n != 1 else ''}")
    spp = summary(folder)["spp"]
    if spp:
        bits.append(f"{spp[0]} spp" if spp[0] == spp[1] else f"{spp[0]}–{spp[1]} spp")
    if folder.fps:
        bits.append(f"{folder.fps:g} fps")
    return " · ".join(bits)


def _caption(folder: Folder, extra: str = "") -> str:
    badge = ' <span class="badge">reference</span>' if folder.is_reference else ""
    method = f' <span class="dim">{_e(folder.method)}</span>' if folder.method != DASH else ""
    desc = _describe(folder)
    return (
        f'<figcaption><div class="name">{_swatch(folder.color)}{_e(folder.label)}{badge}{method}</div>'
        + (f'<div class="dim small">{_e(desc)}{extra}</div>' if desc or extra else "")
        + "</figcaption>"
    )


def _videos(columns: Sequence[Folder], fps: float, warn: Warn) -> str:
    figures = []
    any_video = False
    for folder in columns:
        data = video_bytes(folder, fps, warn)
        extra = ""
        if data is not None:
            any_video = True
            media = (
                f'<video controls loop muted autoplay playsinline preload="auto" '
                f'src="{_data_uri("video/mp4", data)}"></video>'
            )
            if folder.mp4 is None:
                extra = " · MP4 encoded by the report from frames/"
        else:
            frames = folder.frame_numbers
            png = frame_png(folder, frames[0], warn) if frames else None
            if png is not None:
                media = f'<img alt="frame {frames[0]} of {_e(folder.label)}" src="{_data_uri("image/png", png)}">'
                extra = f" · frame {frames[0]}"
            else:
                media = '<div class="missing">no frames</div>'
        figures.append(f'<figure class="media">{media}{_caption(folder, _e(extra))}</figure>')
    controls = (
        '<div class="controls"><button type="button" id="videos-restart">Play all from the start</button>'
        '<button type="button" id="videos-pause">Pause all</button></div>'
        if any_video
        else ""
    )
    return f'<div class="grid" style="--cols:{len(columns)}">{"".join(figures)}</div>{controls}'


def _crop_viewer(columns: Sequence[Folder], warn: Warn) -> tuple[str, dict] | None:
    frames, total = _crop_frames(columns)
    if not frames:
        return None
    data = {"frames": frames, "times": [], "columns": []}
    for frame in frames:
        t = next((c.time_of(frame) for c in columns if c.time_of(frame) is not None), None)
        data["times"].append(t)
    for folder in columns:
        mf = folder.metric_frames()
        images, metrics = [], []
        for frame in frames:
            png = frame_png(folder, frame, warn) if (frame in folder.pngs or frame in folder.exrs) else None
            images.append(_data_uri("image/png", png) if png is not None else None)
            m = mf.get(frame, {})
            metrics.append({k: float(m[k]) for k in METRIC_KEYS if _is_number(m.get(k))} or None)
        data["columns"].append({"label": folder.label, "images": images, "metrics": metrics})

    fulls, zooms = [], []
    for i, folder in enumerate(columns):
        fulls.append(
            f'<figure class="crop-full" data-col="{i}"><div class="pick">'
            f'<img alt="{_e(folder.label)}" draggable="false"><div class="rect"></div></div>'
            f"{_caption(folder)}</figure>"
        )
        zooms.append(
            f'<figure class="crop-zoom" data-col="{i}"><canvas width="1" height="1"></canvas>'
            f'<figcaption><div class="name">{_swatch(folder.color)}{_e(folder.label)}</div>'
            f'<div class="dim small crop-metrics">&nbsp;</div></figcaption></figure>'
        )
    n = len(frames)
    disabled = " disabled" if n == 1 else ""
    slider_note = f" The slider offers {n} of the {total} frames, evenly spread." if n < total else ""
    body = f"""
<div class="controls crop-controls">
  <label>Frame <input type="range" id="crop-frame" min="0" max="{n - 1}" value="0" step="1"{disabled}></label>
  <button type="button" id="crop-prev" title="previous frame">◀</button>
  <button type="button" id="crop-next" title="next frame">▶</button>
  <span id="crop-frame-label" class="mono"></span>
  <label>Region <select id="crop-size">
    <option value="8">8 px</option><option value="16">16 px</option><option value="32" selected>32 px</option>
    <option value="64">64 px</option><option value="128">128 px</option></select></label>
  <span id="crop-region-label" class="mono dim"></span>
</div>
<p class="hint">Click on any frame to centre the region there, or drag to draw it; the region is shown magnified
for every column below.{_e(slider_note)}</p>
<div class="grid" style="--cols:{len(columns)}">{"".join(fulls)}</div>
<div class="grid zooms" style="--cols:{len(columns)}">{"".join(zooms)}</div>
"""
    return body, data


def _plots(runs: Sequence[Folder]) -> str:
    parts = []
    overlay = overlay_plot(runs)
    if overlay is not None:
        parts.append(
            '<figure class="plot wide"><img alt="per-frame metrics of all runs" id="overlay-plot" '
            f'src="{_data_uri("image/png", overlay)}"><figcaption class="dim small">Per-frame metrics of every run '
            "against the reference (from each run's metrics.json).</figcaption></figure>"
        )
    cards = []
    for run in runs:
        plots_dir = run.path / "plots"
        if not plots_dir.is_dir():
            continue
        order = {"error": 0, "flicker": 1}
        pngs = sorted((p for p in plots_dir.glob("*.png") if p.is_file()), key=lambda p: (order.get(p.stem, 2), p.name))
        figs = []
        for png in pngs:
            try:
                data = png.read_bytes()
            except OSError:
                continue
            figs.append(
                f'<figure class="plot"><img alt="{_e(run.label)}: {_e(png.stem)}" src="{_data_uri("image/png", data)}">'
                f'<figcaption class="dim small">{_e(png.name)}</figcaption></figure>'
            )
        if figs:
            cards.append(
                f'<div class="card"><h3>{_swatch(run.color)}{_e(run.label)}</h3>'
                f'<div class="plotrow">{"".join(figs)}</div></div>'
            )
    parts.extend(cards)
    return "".join(parts)


def _details(columns: Sequence[Folder]) -> str:
    keys = ("resolution", "spp", "max_depth", "fps", "shutter", "seed", "nee", "time_budget_s", "threads")
    head = "".join(f"<th>{_e(k)}</th>" for k in keys)
    rows = []
    for folder in columns:
        s = folder.settings
        cells = []
        for k in keys:
            v = s.get(k)
            if isinstance(v, list):
                v = "×".join(str(x) for x in v)
            cells.append(f"<td>{_e(DASH if v is None else v)}</td>")
        stopped = folder.render.get("stopped_by")
        rows.append(
            f'<tr><td class="l">{_swatch(folder.color)}{_e(folder.label)}</td>'
            f'<td class="l mono small">{_e(folder.path)}</td>{"".join(cells)}'
            f"<td>{_e(stopped or DASH)}</td></tr>"
        )
    return (
        f'<table class="details"><thead><tr><th class="l">Run</th><th class="l">folder</th>{head}'
        f"<th>stopped_by</th></tr></thead><tbody>{''.join(rows)}</tbody></table>"
    )


def build_report(
    run_paths: Sequence[str | os.PathLike],
    *,
    reference: str | os.PathLike | None = None,
    title: str | None = None,
    warn: Warn = lambda _: None,
) -> Report:
    """Read the folders and build the page. Raises :class:`ReportError` for an unusable folder."""
    paths = [Path(p) for p in run_paths]
    if not paths:
        raise ReportError("no run folders given")
    labels = _labels(paths + ([Path(reference)] if reference is not None else []))
    runs = [load_folder(p, label=label, warn=warn) for p, label in zip(paths, labels[: len(paths)], strict=True)]
    for i, run in enumerate(runs):
        run.color = COLORS[i % len(COLORS)]

    ref_folder = None
    if reference is None:
        found = find_reference(runs, warn)
        if found is not None:
            try:
                ref_folder = load_folder(found, label=_labels(paths + [found])[-1], is_reference=True, warn=warn)
            except ReportError as exc:
                warn(f"reference named in metrics.json left out: {exc}")
    else:
        try:
            ref_folder = load_folder(reference, label=labels[-1], is_reference=True, warn=warn)
        except ReportError as exc:
            raise ReportError(str(exc), "--reference") from None
    columns = runs + ([ref_folder] if ref_folder is not None else [])

    title = title or "pathsweep report"
    fps = next((c.fps for c in columns if c.fps), 30.0)
    sections = []
    sections.append(
        '<section id="summary"><h2>Summary</h2>'
        + _table(columns)
        + '<p class="note">Iterations: passes in render.json. Samples: camera samples over all frames (samples per '
        "pixel). Update: mean wall time of each frame after the first (per pass for a single frame). Disk / frame: "
        "size of frames/ divided by the number of frames. Peak: peak resident memory of the render. Error and "
        "flicker: whole-animation relMSE and FLIP against the reference, of the frames and of the frame differences "
        "(from metrics.json); the lowest of each column is in bold.</p></section>"
    )
    sections.append(f'<section id="videos"><h2>Animation</h2>{_videos(columns, fps, warn)}</section>')
    crop = _crop_viewer(columns, warn)
    crop_data = {"frames": [], "times": [], "columns": []}
    if crop is not None:
        body, crop_data = crop
        sections.append(f'<section id="crops"><h2>Crops</h2>{body}</section>')
    plots = _plots(runs)
    if plots:
        sections.append(f'<section id="plots"><h2>Plots</h2>{plots}</section>')
    sections.append(f'<section id="details"><h2>Settings</h2>{_details(columns)}</section>')

    when = datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")
    sub = f"{len(runs)} run{'s' if len(runs) != 1 else ''}"
    sub += f" · reference: {_e(ref_folder.label)}" if ref_folder is not None else " · no reference"
    sub += f" · generated {_e(when)} by pathsweep {_e(__version__)}"
    data_json = json.dumps(crop_data, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    page = f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{_e(title)}</title>
<style>{_CSS}</style>
</head>
<body>
<header><h1>{_e(title)}</h1><p class="dim">{sub}</p></header>
<main>
{"".join(sections)}
</main>
<script type="application/json" id="crop-data">{data_json}</script>
<script>{_JS}</script>
</body>
</html>
"""
    return Report(html=page, runs=runs, reference=ref_folder)


def write_report(path: str | os.PathLike, page: str) -> None:
    """Write the page atomically (temporary name in the same folder, then renamed)."""
    with output.atomic_path(path) as tmp:
        tmp.write_text(page, encoding="utf-8")


_CSS = """
:root { --fg:#1d2330; --dim:#667085; --line:#e4e7ec; --bg:#f6f7f9; --card:#fff; --accent:#1f77b4; }
* { box-sizing: border-box; }
body { margin:0; font:14px/1.45 system-ui,-apple-system,"Segoe UI",Roboto,"Helvetica Neue",Arial,sans-serif;
       color:var(--fg); background:var(--bg); }
header { padding:22px 32px 14px; background:var(--card); border-bottom:1px solid var(--line); }
header h1 { margin:0 0 2px; font-size:22px; font-weight:650; letter-spacing:-0.01em; }
header p { margin:0; }
main { padding:8px 32px 40px; max-width:1600px; margin:0 auto; }
section { background:var(--card); border:1px solid var(--line); border-radius:10px; padding:16px 20px 18px;
          margin:18px 0; }
h2 { margin:0 0 12px; font-size:16px; font-weight:650; }
h3 { margin:0 0 8px; font-size:14px; font-weight:600; }
.dim { color:var(--dim); }
.small { font-size:12px; }
.mono { font-family:ui-monospace,SFMono-Regular,Menlo,Consolas,monospace; font-size:12px; }
.swatch { display:inline-block; width:10px; height:10px; border-radius:2px; margin-right:6px; vertical-align:baseline; }
.badge { display:inline-block; font-size:11px; padding:0 6px; border-radius:9px; background:#eef2f6; color:#475467;
         border:1px solid var(--line); margin-left:4px; vertical-align:1px; }
table { border-collapse:collapse; width:100%; font-variant-numeric:tabular-nums; }
th, td { padding:6px 10px; text-align:right; border-bottom:1px solid var(--line); white-space:nowrap; }
th { font-weight:600; font-size:12px; color:#475467; background:#fafbfc; }
th.group { text-align:center; border-bottom:1px solid #d0d5dd; }
.l { text-align:left; }
table.t1 tbody tr:hover { background:#f9fafb; }
table.t1 tr[data-kind="reference"] td { background:#fbfbfc; color:#475467; }
td.best { font-weight:700; }
.note { margin:10px 0 0; font-size:12px; color:var(--dim); max-width:1100px; }
.grid { display:grid; grid-template-columns:repeat(var(--cols), minmax(0, 560px)); gap:14px; }
@media (max-width: 900px) { .grid { grid-template-columns:repeat(auto-fill, minmax(220px, 1fr)); } }
figure { margin:0; }
figcaption { margin-top:6px; }
figcaption .name { font-weight:600; }
.media video, .media img, .pick img { display:block; width:100%; height:auto; background:#000; border-radius:4px;
         image-rendering:pixelated; }
.missing { aspect-ratio:4/3; display:flex; align-items:center; justify-content:center; background:#f2f4f7;
           color:var(--dim); border-radius:4px; }
.controls { display:flex; flex-wrap:wrap; gap:10px 14px; align-items:center; margin-top:12px; }
.crop-controls { margin-top:0; margin-bottom:6px; }
.controls label { display:flex; align-items:center; gap:6px; }
input[type=range] { width:280px; }
button { font:inherit; font-size:13px; padding:4px 10px; border:1px solid #d0d5dd; border-radius:6px;
         background:#fff; cursor:pointer; }
button:hover { background:#f2f4f7; }
select { font:inherit; font-size:13px; padding:2px 4px; }
.hint { margin:4px 0 12px; font-size:12px; color:var(--dim); }
.pick { position:relative; cursor:crosshair; user-select:none; touch-action:none; }
.pick .rect { position:absolute; border:2px solid #ffd400; box-shadow:0 0 0 1px rgba(0,0,0,.7); pointer-events:none; }
.zooms { margin-top:16px; }
.crop-zoom canvas { display:block; width:100%; height:auto; image-rendering:pixelated; background:#000;
                    border-radius:4px; }
.plot img { display:block; max-width:100%; height:auto; }
.plot.wide { margin-bottom:14px; }
.plot.wide img { max-width:min(100%, 1150px); }
.card { border-top:1px solid var(--line); padding-top:12px; margin-top:12px; }
.plotrow { display:flex; flex-wrap:wrap; gap:14px; }
.plotrow .plot img { max-width:560px; width:100%; }
table.details td, table.details th { font-size:12px; }
"""

_JS = r"""
(function () {
  "use strict";
  var restart = document.getElementById("videos-restart");
  var pause = document.getElementById("videos-pause");
  var videos = Array.prototype.slice.call(document.querySelectorAll("video"));
  if (restart) restart.addEventListener("click", function () {
    videos.forEach(function (v) { v.currentTime = 0; var p = v.play(); if (p && p.catch) p.catch(function () {}); });
  });
  if (pause) pause.addEventListener("click", function () { videos.forEach(function (v) { v.pause(); }); });

  var section = document.getElementById("crops");
  if (!section) return;
  var data = JSON.parse(document.getElementById("crop-data").textContent);
  var slider = document.getElementById("crop-frame");
  var frameLabel = document.getElementById("crop-frame-label");
  var regionLabel = document.getElementById("crop-region-label");
  var sizeSelect = document.getElementById("crop-size");
  var fulls = Array.prototype.slice.call(section.querySelectorAll(".crop-full"));
  var zooms = Array.prototype.slice.call(section.querySelectorAll(".crop-zoom"));
  var imgs = fulls.map(function (f) { return f.querySelector("img"); });
  var region = null;  // normalised [x0, y0, x1, y1] in 0..1 of each image

  function refImage() {  // the first column with a decoded image defines pixel sizes
    for (var i = 0; i < imgs.length; i++) if (imgs[i].naturalWidth) return imgs[i];
    return null;
  }
  function clamp(v, lo, hi) { return Math.min(hi, Math.max(lo, v)); }
  function squareAt(u, v) {
    var img = refImage(); if (!img) return null;
    // A square of the chosen size in pixels of that image, on its pixel grid.
    var w = img.naturalWidth, h = img.naturalHeight, s = +sizeSelect.value;
    var sw = Math.min(s, w), sh = Math.min(s, h);
    var x0 = clamp(Math.round(u * w - sw / 2), 0, w - sw), y0 = clamp(Math.round(v * h - sh / 2), 0, h - sh);
    return [x0 / w, y0 / h, (x0 + sw) / w, (y0 + sh) / h];
  }
  function pixelRect(img) {
    var w = img.naturalWidth, h = img.naturalHeight;
    var x0 = Math.floor(region[0] * w + 1e-6), y0 = Math.floor(region[1] * h + 1e-6);
    var x1 = Math.max(x0 + 1, Math.ceil(region[2] * w - 1e-6)), y1 = Math.max(y0 + 1, Math.ceil(region[3] * h - 1e-6));
    return [x0, y0, Math.min(x1, w) - x0, Math.min(y1, h) - y0];
  }
  function fmt(x) { return x < 0.001 || x >= 1000 ? x.toExponential(2) : x.toPrecision(3); }

  function draw() {
    if (!region) region = squareAt(0.5, 0.5);
    if (!region) return;
    fulls.forEach(function (f, i) {
      var r = f.querySelector(".rect");
      r.style.left = (region[0] * 100) + "%"; r.style.top = (region[1] * 100) + "%";
      r.style.width = ((region[2] - region[0]) * 100) + "%"; r.style.height = ((region[3] - region[1]) * 100) + "%";
      r.style.display = imgs[i].naturalWidth ? "block" : "none";
    });
    zooms.forEach(function (z, i) {
      var canvas = z.querySelector("canvas"), img = imgs[i];
      var ctx = canvas.getContext("2d");
      if (!img.naturalWidth) { canvas.width = 1; canvas.height = 1; ctx.clearRect(0, 0, 1, 1); return; }
      var p = pixelRect(img);
      canvas.width = p[2]; canvas.height = p[3];
      ctx.imageSmoothingEnabled = false;
      ctx.drawImage(img, p[0], p[1], p[2], p[3], 0, 0, p[2], p[3]);
    });
    var ref = refImage();
    if (ref) {
      var p = pixelRect(ref);
      regionLabel.textContent = "x " + p[0] + "–" + (p[0] + p[2]) + ", y " + p[1] + "–" + (p[1] + p[3]) +
        " (" + p[2] + "×" + p[3] + " px of " + ref.naturalWidth + "×" + ref.naturalHeight + ")";
      section.dataset.region = p.join(",");
    }
  }

  function showFrame(index) {
    var t = data.times[index];
    var when = t === null || t === undefined ? "" : " · t = " + t.toFixed(3) + " s";
    frameLabel.textContent = "frame " + data.frames[index] + when;
    section.dataset.frame = String(data.frames[index]);
    data.columns.forEach(function (col, i) {
      var src = col.images[index];
      var img = imgs[i];
      if (src) { if (img.getAttribute("src") !== src) img.src = src; }
      else { img.removeAttribute("src"); }
      var m = col.metrics[index], text = "";
      if (m) {
        var names = {relmse: "relMSE", flip: "FLIP", flicker: "flicker", flicker_flip: "flicker FLIP"};
        text = Object.keys(names).filter(function (k) { return k in m; })
          .map(function (k) { return names[k] + " " + fmt(m[k]); }).join(" · ");
      } else if (!src) { text = "no such frame"; }
      zooms[i].querySelector(".crop-metrics").textContent = text || "\u00a0";
    });
    draw();
  }

  imgs.forEach(function (img) { img.addEventListener("load", draw); });

  fulls.forEach(function (f, i) {
    var pick = f.querySelector(".pick"), start = null, startPx = null, moved = false;
    function norm(ev) {
      var b = imgs[i].getBoundingClientRect();
      return [clamp((ev.clientX - b.left) / b.width, 0, 1), clamp((ev.clientY - b.top) / b.height, 0, 1)];
    }
    pick.addEventListener("pointerdown", function (ev) {
      if (!imgs[i].naturalWidth || ev.button !== 0) return;
      start = norm(ev); startPx = [ev.clientX, ev.clientY]; moved = false;
      if (pick.setPointerCapture) { try { pick.setPointerCapture(ev.pointerId); } catch (e) {} }
      region = squareAt(start[0], start[1]) || region; draw();
      ev.preventDefault();
    });
    pick.addEventListener("pointermove", function (ev) {
      if (!start) return;
      if (Math.abs(ev.clientX - startPx[0]) + Math.abs(ev.clientY - startPx[1]) < 4 && !moved) return;
      moved = true;
      var cur = norm(ev);
      region = [Math.min(start[0], cur[0]), Math.min(start[1], cur[1]),
                Math.max(start[0], cur[0]), Math.max(start[1], cur[1])];
      draw();
    });
    function end() { start = null; }
    pick.addEventListener("pointerup", end);
    pick.addEventListener("pointercancel", end);
  });

  function go(delta) {
    var i = clamp(+slider.value + delta, 0, data.frames.length - 1);
    slider.value = String(i); showFrame(i);
  }
  slider.addEventListener("input", function () { showFrame(+slider.value); });
  document.getElementById("crop-prev").addEventListener("click", function () { go(-1); });
  document.getElementById("crop-next").addEventListener("click", function () { go(1); });
  sizeSelect.addEventListener("change", function () {
    if (region) region = squareAt((region[0] + region[2]) / 2, (region[1] + region[3]) / 2) || region;
    draw();
  });
  showFrame(0);
})();
"""
