"""``pathsweep report``: the HTML page, without a browser (see test_report_browser.py for one).

The run folders are synthetic: frames written with pathsweep.output, an MP4 from its Mp4Writer,
render.json / metrics.json in the documented schema, and stand-in plots.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from pathsweep import output, report

# ---------------------------------------------------------------------------------------------
# Synthetic run folders (also used by test_report_browser.py)


def scene_image(frame: int, width: int, height: int) -> np.ndarray:
    """A smooth colour ramp with a bright square moving right by 2 px per frame (linear RGB)."""
    y, x = np.mgrid[0:height, 0:width].astype(np.float32)
    image = np.stack([x / width, y / height, np.full_like(x, 0.25)], axis=-1) * 0.8
    x0 = (4 + 2 * frame) % max(1, width - 8)
    image[height // 3 : height // 3 + 8, x0 : x0 + 8] = (1.0, 0.9, 0.2)
    return image


def make_run(
    folder: Path,
    *,
    frames: int = 20,
    size: tuple[int, int] = (64, 48),
    method: str = "pt",
    spp: int = 4,
    fps: float = 10.0,
    noise: float = 0.05,
    seed: int = 0,
    mp4: bool = True,
    render_json: bool = True,
    pngs: bool = True,
    reference_of: Path | None = None,
    metrics: bool = True,
    plots: bool = True,
    passes: int | None = 2,
    is_reference: bool = False,
) -> Path:
    """Write a run folder like `pathsweep render` / `compare` would; returns ``folder``."""
    width, height = size
    rng = np.random.default_rng(seed)
    (folder / "frames").mkdir(parents=True)
    records = []
    writer = output.Mp4Writer(folder / "animation.mp4", width, height, fps).__enter__() if mp4 and frames > 1 else None
    for k in range(frames):
        image = scene_image(k, width, height) + rng.normal(0.0, noise, (height, width, 3)).astype(np.float32)
        image = np.clip(image, 0.0, None)
        output.write_exr(folder / "frames" / output.frame_name(k, "exr"), image)
        rgb8 = output.srgb_encode(image)
        if pngs:
            output.write_png8(folder / "frames" / output.frame_name(k, "png"), rgb8)
        if writer is not None:
            writer.append(rgb8)
        records.append(
            {
                "frame": k,
                "time_s": k / fps,
                "wall_time_s": 0.5 if k == 0 else 0.1,
                "samples": width * height * spp,
                "spp": spp,
                "rays": width * height * spp * 3,
            }
        )
    if writer is not None:
        writer.__exit__(None, None, None)
    if render_json:
        data = {
            "version": "0.1.0",
            "settings": {"method": method, "spp": spp, "resolution": [width, height], "fps": fps, "max_depth": 8},
            "frames": records,
            "total_wall_time_s": 0.5 + 0.1 * (frames - 1) + 0.2,
            "render_wall_time_s": 0.5 + 0.1 * (frames - 1),
            "samples": sum(r["samples"] for r in records),
            "samples_per_second": 1e6,
            "peak_memory_bytes": 123 * 2**20,
        }
        if passes is not None:
            data["passes"] = passes
        if is_reference:
            data["reference"] = True
        output.write_json(folder / "render.json", data)
    if reference_of is not None and metrics:
        per_frame = []
        for k in range(frames):
            err = noise**2 * (1.0 + 0.2 * np.sin(k))
            per_frame.append(
                {
                    "frame": k,
                    "mse": err,
                    "relmse": err * 4,
                    "flip": 0.02 + noise * 0.5,
                    "flicker": None if k == 0 else err * 2,
                    "flicker_flip": None if k == 0 else noise,
                }
            )
        output.write_json(
            folder / "metrics.json",
            {
                "reference": str(reference_of),
                "relmse": noise**2 * 4,
                "mse": noise**2,
                "flip": 0.02 + noise * 0.5,
                "flicker": noise**2 * 2,
                "flicker_flip": noise,
                "frames": per_frame,
            },
        )
        if plots:
            (folder / "plots").mkdir()
            for name, colour in (("error", (200, 60, 60)), ("flicker", (60, 60, 200))):
                plot = np.full((60, 100, 3), 255, np.uint8)
                plot[20:40, 10:90] = colour
                output.write_png8(folder / "plots" / f"{name}.png", plot)
    return folder


@pytest.fixture
def two_runs(tmp_path):
    """Two runs with metrics and plots against a reference (named in their metrics.json)."""
    ref = make_run(tmp_path / "ref", method="pt", spp=256, noise=0.0, seed=9, is_reference=True, passes=None)
    a = make_run(tmp_path / "pt16", method="pt", spp=16, noise=0.08, seed=1, reference_of=ref)
    b = make_run(tmp_path / "tp16", method="tp", spp=16, noise=0.04, seed=2, reference_of=ref, passes=5)
    return a, b, ref


def table_rows(page: str) -> list[tuple[str, str, str]]:
    """(kind, label, method) of each row of the summary table."""
    body = re.search(r'<table class="t1" id="summary-table">.*?<tbody>(.*?)</tbody>', page, re.S).group(1)
    rows = re.findall(r'<tr data-kind="(\w+)" data-label="([^"]*)">(.*?)</tr>', body, re.S)
    return [(kind, label, re.search(r'<td class="l method">(.*?)</td>', cells).group(1)) for kind, label, cells in rows]


def table_cells(page: str, label: str) -> list[str]:
    body = re.search(r'<tr data-kind="\w+" data-label="' + re.escape(label) + r'">(.*?)</tr>', page, re.S).group(1)
    return [re.sub(r"<[^>]+>", "", c).strip() for c in re.findall(r"<td[^>]*>(.*?)</td>", body, re.S)]


def crop_data(page: str) -> dict:
    text = re.search(r'<script type="application/json" id="crop-data">(.*?)</script>', page, re.S).group(1)
    return json.loads(text)


def assert_self_contained(page: str) -> None:
    assert "http://" not in page and "https://" not in page
    for attr in re.findall(r'\b(?:src|href)="([^"]*)"', page):
        assert attr.startswith("data:") or attr.startswith("#"), attr[:80]
    assert "url(" not in page.split("<style>")[1].split("</style>")[0]  # no CSS fetches
    assert "@import" not in page


# ---------------------------------------------------------------------------------------------
# Tests


def test_two_runs_with_reference_from_metrics(run_cli, two_runs, tmp_path):
    a, b, ref = two_runs
    out = tmp_path / "report.html"
    result = run_cli("report", a, b, "--out", out, "--title", "Cornell <test>")
    assert result.status == 0, result.err
    assert result.err == ""
    assert "wrote" in result.out and "reference" in result.out
    page = out.read_text(encoding="utf-8")
    assert_self_contained(page)
    assert "<title>Cornell &lt;test&gt;</title>" in page

    assert table_rows(page) == [("run", "pt16", "pt"), ("run", "tp16", "tp"), ("reference", "ref", "pt")]
    a_cells = table_cells(page, "pt16")
    # run, method, iterations, samples, first frame, update, disk/frame, peak, relMSE, FLIP, flicker, flicker FLIP
    assert a_cells[2] == "2"
    assert a_cells[3] == f"{report.fmt_count(64 * 48 * 16 * 20)} (16 spp)"
    assert a_cells[4] == "500 ms" and a_cells[5] == "100 ms / frame"
    assert a_cells[7] == "123 MiB"
    assert a_cells[8] == f"{0.08**2 * 4:.3g}" and a_cells[10] == f"{0.08**2 * 2:.3g}"
    assert table_cells(page, "tp16")[2] == "5"
    ref_cells = table_cells(page, "ref")
    assert ref_cells[2] == "–" and ref_cells[8:] == ["–"] * 4

    assert page.count("<video ") == 3
    assert page.count('src="data:video/mp4;base64,') == 3
    data = crop_data(page)
    assert [c["label"] for c in data["columns"]] == ["pt16", "tp16", "ref"]
    assert data["frames"] == list(range(20))
    assert all(img.startswith("data:image/png;base64,") for c in data["columns"] for img in c["images"])
    assert data["columns"][0]["metrics"][3]["relmse"] > 0 and data["columns"][2]["metrics"][3] is None
    assert 'id="overlay-plot"' in page
    assert page.count('alt="pt16: error"') == 1 and page.count('alt="tp16: flicker"') == 1


def test_single_run_without_metrics_or_mp4(run_cli, tmp_path):
    run = make_run(tmp_path / "still", frames=1, mp4=False, passes=1)
    out = tmp_path / "sub" / "still.html"
    result = run_cli("report", run, "--out", out)
    assert result.status == 0, result.err
    page = out.read_text(encoding="utf-8")
    assert_self_contained(page)
    assert table_rows(page) == [("run", "still", "pt")]
    cells = table_cells(page, "still")
    assert cells[5] == "–"  # no update time for one frame in one pass
    assert cells[8:] == ["–"] * 4
    assert "<video" not in page
    assert 'src="data:image/png;base64,' in page  # the frame instead of a video
    assert 'id="plots"' not in page and "no reference" in page
    assert len(crop_data(page)["columns"]) == 1


def test_disk_per_frame_and_missing_render_json(tmp_path):
    run = make_run(tmp_path / "r", frames=3, render_json=False, mp4=False)
    folder = report.load_folder(run, label="r")
    s = report.summary(folder)
    size = sum(p.stat().st_size for p in (run / "frames").iterdir())
    assert s["frames"] == 3 and s["disk_per_frame"] == pytest.approx(size / 3)
    assert s["method"] == "–" and s["iterations"] is None and s["first_frame_s"] is None
    assert s["peak_memory_bytes"] is None and s["samples"] is None


def test_update_time_per_pass_for_a_single_frame(tmp_path):
    run = make_run(tmp_path / "r", frames=1, passes=4, mp4=False)
    s = report.summary(report.load_folder(run, label="r"))
    assert s["update_per"] == "pass" and s["update_s"] == pytest.approx(0.5 / 4)


def test_reference_flag_with_frames_only(run_cli, tmp_path):
    """A reference holding nothing but frames/ (EXR only) gets an MP4 and PNGs made by the report."""
    ref = make_run(tmp_path / "refonly", frames=6, mp4=False, render_json=False, pngs=False, noise=0.0)
    run = make_run(tmp_path / "run", frames=6, mp4=True)
    out = tmp_path / "r.html"
    result = run_cli("report", run, "--reference", ref, "--out", out)
    assert result.status == 0, result.err
    page = out.read_text(encoding="utf-8")
    assert table_rows(page) == [("run", "run", "pt"), ("reference", "refonly", "reference")]
    assert page.count('src="data:video/mp4;base64,') == 2
    assert "MP4 encoded by the report" in page
    data = crop_data(page)
    assert all(img and img.startswith("data:image/png;base64,") for img in data["columns"][1]["images"])


def test_reference_named_in_metrics_that_does_not_exist(run_cli, tmp_path):
    ghost = tmp_path / "gone"
    run = make_run(tmp_path / "run", frames=3, reference_of=ghost)
    out = tmp_path / "r.html"
    result = run_cli("report", run, "--out", out)
    assert result.status == 0
    assert result.err_lines and all(line.startswith("warning: ") for line in result.err_lines)
    assert "gone" in result.err
    page = out.read_text(encoding="utf-8")
    assert [r[0] for r in table_rows(page)] == ["run"]
    assert 'id="overlay-plot"' in page  # the run's metrics are still plotted


def test_relative_reference_in_metrics(run_cli, tmp_path, monkeypatch):
    ref = make_run(tmp_path / "ref", frames=3, noise=0.0)
    run = make_run(tmp_path / "run", frames=3, reference_of=Path("ref"))  # relative to the run's parent
    monkeypatch.chdir(tmp_path / "run")
    result = run_cli("report", run, "--out", tmp_path / "r.html")
    assert result.status == 0, result.err
    assert [r[:2] for r in table_rows((tmp_path / "r.html").read_text())] == [("run", "run"), ("reference", "ref")]
    assert ref.is_dir()


def test_replaces_output_atomically(run_cli, tmp_path):
    run = make_run(tmp_path / "run", frames=2)
    out = tmp_path / "report.html"
    out.write_text("old")
    assert run_cli("report", run, "--out", out).status == 0
    assert out.read_text().startswith("<!DOCTYPE html>")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.html", "run"]


@pytest.mark.parametrize(
    "args, flag",
    [
        (["{missing}", "--out", "{out}"], "RUN_DIR"),
        (["{run}", "--out", "{out}", "--reference", "{missing}"], "--reference"),
        (["{run}", "--out", "{tmp}"], "--out"),
        (["{run}"], "--out"),
        (["{empty}", "--out", "{out}"], "RUN_DIR"),
        (["{run}", "--out", "{out}", "--title", " "], "--title"),
    ],
)
def test_usage_errors(run_cli, tmp_path, args, flag):
    run = make_run(tmp_path / "run", frames=1, mp4=False)
    (tmp_path / "empty").mkdir()
    names = {
        "missing": tmp_path / "nope",
        "out": tmp_path / "r.html",
        "run": run,
        "tmp": tmp_path,
        "empty": tmp_path / "empty",
    }
    result = run_cli("report", *[a.format(**names) for a in args])
    assert result.status == 2
    assert len(result.err_lines) == 1 and result.err_lines[0].startswith("pathsweep: error: ")
    assert flag in result.err
    assert not (tmp_path / "r.html").exists()


def test_crop_frames_are_subsampled(tmp_path):
    folder = report.Folder(path=tmp_path, label="x", pngs={k: tmp_path / f"{k:04d}.png" for k in range(300)})
    frames, total = report._crop_frames([folder])
    assert total == 300 and len(frames) == report.MAX_CROP_FRAMES
    assert frames[0] == 0 and frames[-1] == 299 and frames == sorted(set(frames))


def test_labels_are_distinct(tmp_path):
    assert report._labels([tmp_path / "a" / "run", tmp_path / "b" / "run"]) == ["a/run", "b/run"]
    assert report._labels([tmp_path / "x", tmp_path / "y"]) == ["x", "y"]


def test_formatting():
    assert report.fmt_seconds(None) == "–"
    assert report.fmt_seconds(0.0123) == "12.3 ms"
    assert report.fmt_seconds(75) == "1 min 15 s"
    assert report.fmt_bytes(1536) == "1.5 KiB"
    assert report.fmt_bytes(12) == "12 B"
    assert report.fmt_count(1_234_567) == "1.23 M"
    assert report.fmt_metric(1.234e-5) == "1.23e-05"
