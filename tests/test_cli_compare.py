"""``pathsweep compare`` on small EXR folders written here (no core needed)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pathsweep import metrics, output

TOP_KEYS = {"relmse", "flicker", "flip", "mse", "flicker_flip", "reference", "frames"}
FRAME_KEYS = {"frame", "mse", "relmse", "flip", "flicker", "flicker_flip"}
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def reference_frame(k: int, size=(6, 8)) -> np.ndarray:
    h, w = size
    y, x = np.mgrid[0:h, 0:w]
    base = 0.3 + 0.2 * np.sin(0.5 * x + 0.3 * y + 0.4 * k)
    return np.stack([base, 0.5 * base, 1.2 * base], axis=-1).astype(np.float32)


def write_run(folder: Path, images: dict[int, np.ndarray], render_json: dict | None = None) -> Path:
    (folder / "frames").mkdir(parents=True)
    for k, image in images.items():
        output.write_exr(folder / "frames" / output.frame_name(k, "exr"), image)
        output.write_png(folder / "frames" / output.frame_name(k, "png"), image)  # ignored by compare
    if render_json is not None:
        output.write_json(folder / "render.json", render_json)
    return folder


@pytest.fixture
def runs(tmp_path):
    rng = np.random.default_rng(11)
    ref = {k: reference_frame(k) for k in range(4)}
    cand = {k: (ref[k] + rng.normal(0, 0.03, ref[k].shape)).astype(np.float32) for k in range(3)}
    ref_dir = write_run(tmp_path / "ref", ref)  # frame 3 only in the reference: ignored
    cand_dir = write_run(tmp_path / "cand", cand, {"settings": {"fps": 24.0}})
    return cand_dir, ref_dir, cand, ref


def test_compare_writes_metrics_plots_and_summary(run_cli, runs):
    cand_dir, ref_dir, cand, ref = runs
    result = run_cli("compare", cand_dir, ref_dir)
    assert result.status == 0, result.err
    assert result.err == ""

    report = json.loads((cand_dir / "metrics.json").read_text())
    assert TOP_KEYS <= set(report)
    assert report["reference"] == str(ref_dir)
    assert report["frames_compared"] == 3 and report["pairs"] == 2 and report["resolution"] == [8, 6]
    assert [f["frame"] for f in report["frames"]] == [0, 1, 2]
    assert all(set(f) == FRAME_KEYS for f in report["frames"])
    assert report["frames"][-1]["flicker"] is None and report["frames"][-1]["flicker_flip"] is None

    expected = metrics.sequence_metrics((k, cand[k].astype(np.float64), ref[k].astype(np.float64)) for k in range(3))
    for name in metrics.METRICS:
        assert report[name] == pytest.approx(expected[name], rel=1e-6), name
        assert report[name] > 0
    for got, want in zip(report["frames"], expected["frames"], strict=True):
        for name in FRAME_KEYS - {"frame"}:
            assert got[name] == pytest.approx(want[name], rel=1e-6) if want[name] is not None else got[name] is None

    for name in ("error.png", "flicker.png"):
        path = cand_dir / "plots" / name
        assert path.read_bytes()[:8] == PNG_MAGIC
    assert sorted(p.name for p in (cand_dir / "plots").iterdir()) == ["error.png", "flicker.png"]  # no temp files
    assert sorted(p.name for p in cand_dir.iterdir()) == ["frames", "metrics.json", "plots", "render.json"]

    lines = result.out.splitlines()
    assert lines[0].startswith("compared 3 frames (2 pairs)")
    for name in metrics.METRICS:
        assert any(line.split()[:1] == [name] for line in lines), name
    assert "metrics.json" in lines[-1]


def test_identical_runs_give_zero(run_cli, runs, tmp_path):
    _, ref_dir, _, ref = runs
    same = write_run(tmp_path / "same", {k: ref[k] for k in (1, 2)})
    result = run_cli("compare", same, ref_dir)
    assert result.status == 0, result.err
    report = json.loads((same / "metrics.json").read_text())
    assert all(report[name] == 0.0 for name in metrics.METRICS)


def test_single_frame_has_no_flicker(run_cli, runs, tmp_path):
    _, ref_dir, cand, _ = runs
    one = write_run(tmp_path / "one", {2: cand[2]})
    result = run_cli("compare", one, ref_dir)
    assert result.status == 0, result.err
    report = json.loads((one / "metrics.json").read_text())
    assert report["flicker"] is None and report["flicker_flip"] is None and report["relmse"] > 0
    assert (one / "plots" / "flicker.png").is_file()


def test_pairs_are_consecutive_compared_frames(run_cli, runs, tmp_path):
    _, ref_dir, cand, ref = runs
    stepped = write_run(tmp_path / "stepped", {0: cand[0], 2: cand[2]})
    assert run_cli("compare", stepped, ref_dir).status == 0
    frames = json.loads((stepped / "metrics.json").read_text())["frames"]
    assert [f["frame"] for f in frames] == [0, 2]
    want = metrics.flicker(cand[0], cand[2], ref[0], ref[2])
    assert frames[0]["flicker"] == pytest.approx(want, rel=1e-6)


def test_frame_missing_from_reference_is_one_line_error(run_cli, runs, tmp_path):
    _, ref_dir, cand, _ = runs
    extra = write_run(tmp_path / "extra", {1: cand[1], 7: cand[1]})
    result = run_cli("compare", extra, ref_dir)
    assert result.status == 1
    assert len(result.err_lines) == 1 and result.err_lines[0].startswith("pathsweep: error: ")
    assert "0007.exr" in result.err and "frame 7" in result.err
    assert not (extra / "metrics.json").exists() and not (extra / "plots").exists()


def test_mismatched_resolution_is_one_line_error(run_cli, runs, tmp_path):
    _, ref_dir, _, _ = runs
    small = write_run(tmp_path / "small", {0: reference_frame(0, size=(3, 4))})
    result = run_cli("compare", small, ref_dir)
    assert result.status == 1
    assert len(result.err_lines) == 1 and result.err_lines[0].startswith("pathsweep: error: ")
    assert "resolution" in result.err and "4x3" in result.err and "8x6" in result.err
    assert "Traceback" not in result.err
    assert not (small / "metrics.json").exists()


@pytest.mark.parametrize("which", ["candidate", "reference"])
def test_missing_folder_is_a_usage_error(run_cli, runs, tmp_path, which):
    cand_dir, ref_dir, _, _ = runs
    missing = tmp_path / "nowhere"
    args = (missing, ref_dir) if which == "candidate" else (cand_dir, missing)
    result = run_cli("compare", *args)
    assert result.status == 2
    assert len(result.err_lines) == 1 and result.err_lines[0].startswith("pathsweep: error: ")
    assert "nowhere" in result.err


def test_folder_without_frames_is_a_usage_error(run_cli, runs, tmp_path):
    cand_dir, _, _, _ = runs
    bare = tmp_path / "bare"
    bare.mkdir()
    result = run_cli("compare", cand_dir, bare)
    assert result.status == 2 and len(result.err_lines) == 1 and "frames" in result.err
    (bare / "frames").mkdir()
    result = run_cli("compare", cand_dir, bare)
    assert result.status == 2 and len(result.err_lines) == 1 and "NNNN.exr" in result.err


def test_non_finite_frame_is_rejected(run_cli, runs, tmp_path):
    _, ref_dir, cand, _ = runs
    bad = cand[0].copy()
    bad[0, 0, 0] = np.nan
    folder = write_run(tmp_path / "nan", {0: bad})
    result = run_cli("compare", folder, ref_dir)
    assert result.status == 1 and len(result.err_lines) == 1 and "non-finite" in result.err


def test_unreadable_frame_is_one_line_error(run_cli, runs, tmp_path):
    _, ref_dir, _, _ = runs
    folder = tmp_path / "broken"
    (folder / "frames").mkdir(parents=True)
    (folder / "frames" / "0000.exr").write_bytes(b"not an exr")
    result = run_cli("compare", folder, ref_dir)
    assert result.status == 1 and len(result.err_lines) == 1 and "0000.exr" in result.err
