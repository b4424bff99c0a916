"""``pathsweep reference``: against the fake core (exact variance), and with the compiled core."""

from __future__ import annotations

import base64
import json
import struct
from pathlib import Path

import numpy as np
import pytest

from pathsweep import output
from pathsweep.commands.reference import pass_sizes

EMISSION = (1.0, 0.5, 0.25)


# ---------------------------------------------------------------------------------------------
# The fake core: sample s of a pixel has radiance base * (1 + (s % 4) / 10), so the pass means
# and the variance estimate are known exactly.


def expected_variance(base: np.ndarray, spp: int, passes: int) -> np.ndarray:
    weights = np.array([1.0 + (s % 4) / 10.0 for s in range(spp)])
    sizes = pass_sizes(spp, passes)
    starts = np.cumsum([0, *sizes[:-1]])
    means = np.array([weights[a : a + n].mean() for a, n in zip(starts, sizes, strict=True)])
    mean = weights.mean()
    factor = np.sum(np.array(sizes) * (means - mean) ** 2) / ((passes - 1) * spp)
    return base**2 * factor


def test_pass_sizes():
    assert pass_sizes(16, 8) == [2] * 8
    assert pass_sizes(21, 8) == [3, 3, 3, 3, 3, 2, 2, 2]
    assert sum(pass_sizes(1001, 9)) == 1001


@pytest.mark.parametrize("spp", [24, 21])
def test_reference_with_fake_core(run_cli, fake_core, make_scene, tmp_path, spp):
    scene = make_scene(duration=0.1)
    out = tmp_path / "ref"
    result = run_cli(
        "reference", scene, "--out", out, "--spp", spp, "--resolution", "5x3", "--frames", "2:5:2", "--threads", 2
    )
    assert result.status == 0, result.err
    assert result.out.startswith(f"wrote {out}: 2 frames 5x3, {spp} spp in 8 passes")
    assert sorted(p.name for p in out.iterdir()) == ["frames", "render.json", "variance"]
    assert sorted(p.name for p in (out / "variance").iterdir()) == ["0002.exr", "0004.exr"]

    for frame in (2, 4):
        mean = output.read_exr(out / "frames" / f"{frame:04d}.exr")
        np.testing.assert_allclose(mean, fake_core.expected_image(frame, 5, 3, spp), rtol=1e-6)
        variance = output.read_exr(out / "variance" / f"{frame:04d}.exr")
        want = expected_variance(fake_core._base(frame, 5, 3), spp, 8)
        assert np.all(variance >= 0) and want.max() > 0
        np.testing.assert_allclose(variance, want, rtol=1e-5, atol=1e-12)
        # The passes cover sample indices 0..spp-1 once, in contiguous disjoint ranges.
        calls = [c for c in fake_core.calls if c["frame"] == frame]
        assert [c["spp_count"] for c in calls] == pass_sizes(spp, 8)
        assert [c["spp_start"] for c in calls] == list(np.cumsum([0, *pass_sizes(spp, 8)[:-1]]))
        assert all(c["threads"] == 2 and c["nee"] is True for c in calls)

    report = json.loads((out / "render.json").read_text())
    assert report["reference"] is True
    assert report["passes"] == 8 and report["pass_spp"] == pass_sizes(spp, 8) and report["stopped_by"] == "spp"
    assert report["settings"]["spp"] == spp and report["settings"]["passes"] == 8
    assert report["settings"]["frames"] == {"start": 2, "stop": 5, "step": 2}
    assert [f["frame"] for f in report["frames"]] == [2, 4]
    assert all(f["spp"] == spp and f["samples"] == 5 * 3 * spp and f["variance_mean"] > 0 for f in report["frames"])
    assert report["expected_relmse"] > 0
    assert report["command"][:3] == ["pathsweep", "reference", str(scene)]


def test_equal_passes_of_whole_periods_give_zero_variance(run_cli, fake_core, make_scene, tmp_path):
    # Passes of 4 samples each see the same weights 1.0, 1.1, 1.2, 1.3: every pass mean is equal.
    out = tmp_path / "ref"
    result = run_cli("reference", make_scene(), "--out", out, "--spp", 32, "--resolution", "4x4")
    assert result.status == 0, result.err
    assert np.all(output.read_exr(out / "variance" / "0000.exr") == 0.0)


@pytest.mark.parametrize(
    "args, flag",
    [
        (["--spp", "4"], "--spp"),
        (["--spp", "16", "--passes", "4"], "--passes"),
        (["--spp", "0"], "--spp"),
        ([], "--spp"),
        (["--spp", "16", "--shutter", "2"], "--shutter"),
        (["--spp", "16", "--time-budget", "3"], "--time-budget"),
    ],
)
def test_bad_flags_are_one_line_usage_errors(run_cli, fake_core, make_scene, tmp_path, args, flag):
    out = tmp_path / "ref"
    result = run_cli("reference", make_scene(), "--out", out, *args)
    assert result.status == 2
    assert len(result.err_lines) == 1 and result.err_lines[0].startswith("pathsweep: error: ")
    assert flag in result.err
    assert not out.exists()


def test_refuses_to_replace_a_folder_that_is_not_a_render(run_cli, fake_core, make_scene, tmp_path):
    out = tmp_path / "precious"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    result = run_cli("reference", make_scene(), "--out", out, "--spp", 8)
    assert result.status == 2 and "--out" in result.err and len(result.err_lines) == 1
    assert (out / "notes.txt").read_text() == "keep me"


# ---------------------------------------------------------------------------------------------
# The compiled core: an emissive quad (top half of the view, a black Lambertian with no specular
# layer, so its pixels are exactly EMISSION) above a diffuse floor it lights.


def write_stage_scene(path: Path) -> Path:
    positions = [
        (-3.0, 0.0, -2.0), (3.0, 0.0, -2.0), (3.0, 3.0, -2.0), (-3.0, 3.0, -2.0),  # emitter, facing +z
        (-3.0, -0.3, 0.0), (3.0, -0.3, 0.0), (3.0, -0.3, -2.0), (-3.0, -0.3, -2.0),  # floor, facing +y
    ]  # fmt: skip
    indices = [0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7]
    blob = b"".join(struct.pack("<3f", *p) for p in positions) + struct.pack("<12H", *indices)  # 96 + 24
    gltf = {
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_materials_specular"],
        "scene": 0,
        "scenes": [{"nodes": [0, 1]}],
        "nodes": [{"name": "Camera", "camera": 0}, {"name": "Stage", "mesh": 0}],
        "cameras": [
            {"name": "Camera", "type": "perspective", "perspective": {"yfov": 0.8, "aspectRatio": 1.0, "znear": 0.01}}
        ],
        "meshes": [
            {
                "name": "Stage",
                "primitives": [
                    {"attributes": {"POSITION": 0}, "indices": 1, "material": 0},
                    {"attributes": {"POSITION": 0}, "indices": 2, "material": 1},
                ],
            }
        ],
        "materials": [
            {
                "name": "Emitter",
                "emissiveFactor": list(EMISSION),
                "pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1], "metallicFactor": 0.0},
                "extensions": {"KHR_materials_specular": {"specularFactor": 0.0}},
            },
            {
                "name": "Floor",
                "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.8, 0.8, 1], "metallicFactor": 0.0},
            },
        ],
        "buffers": [
            {"byteLength": len(blob), "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode()}
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 96, "target": 34962},
            {"buffer": 0, "byteOffset": 96, "byteLength": 24, "target": 34963},
        ],
        "accessors": [
            {
                "bufferView": 0,
                "componentType": 5126,
                "count": 8,
                "type": "VEC3",
                "min": [-3.0, -0.3, -2.0],
                "max": [3.0, 3.0, 0.0],
            },
            {"bufferView": 1, "byteOffset": 0, "componentType": 5123, "count": 6, "type": "SCALAR"},
            {"bufferView": 1, "byteOffset": 12, "componentType": 5123, "count": 6, "type": "SCALAR"},
        ],
    }
    path.write_text(json.dumps(gltf))
    return path


@pytest.fixture
def stage(real_core, tmp_path):
    return write_stage_scene(tmp_path / "stage.gltf")


def reference(run_cli, scene, out, spp, seed=0):
    result = run_cli(
        "reference", scene, "--out", out, "--spp", spp, "--resolution", "8x8", "--threads", 1,
        "--environment", "0.2,0.2,0.2", "--seed", seed,
    )  # fmt: skip
    assert result.status == 0, result.err
    return output.read_exr(out / "frames" / "0000.exr"), output.read_exr(out / "variance" / "0000.exr")


@pytest.mark.core
def test_reference_with_core_variance_is_zero_on_the_emitter(run_cli, stage, tmp_path):
    out = tmp_path / "ref"
    mean, variance = reference(run_cli, stage, out, 16)
    assert mean.shape == variance.shape == (8, 8, 3)
    assert np.all(np.isfinite(variance)) and np.all(variance >= 0)
    # Rows 0-3 see only the emitter: every sample is exactly EMISSION.
    np.testing.assert_allclose(mean[:4], np.broadcast_to(EMISSION, (4, 8, 3)), rtol=1e-6)
    assert np.all(variance[:4] == 0.0)
    # The lit floor (bottom rows) is noisy.
    assert variance[5:].mean() > 0
    # The mean is the image `render --spp 16` writes.
    rendered = tmp_path / "render"
    result = run_cli(
        "render", stage, "--out", rendered, "--spp", 16, "--resolution", "8x8", "--threads", 1,
        "--environment", "0.2,0.2,0.2",
    )  # fmt: skip
    assert result.status == 0, result.err
    np.testing.assert_allclose(output.read_exr(rendered / "frames" / "0000.exr"), mean, rtol=1e-6, atol=1e-7)
    # And comparing the render with its own reference gives zero error.
    result = run_cli("compare", rendered, out)
    assert result.status == 0, result.err
    assert json.loads((rendered / "metrics.json").read_text())["relmse"] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.core
def test_variance_of_the_mean_shrinks_as_one_over_spp(run_cli, stage, tmp_path):
    _, low = reference(run_cli, stage, tmp_path / "ref16", 16)
    _, high = reference(run_cli, stage, tmp_path / "ref64", 64)
    ratio = float(low[5:].mean() / high[5:].mean())  # the floor pixels; 4 expected
    assert 4 / 1.6 < ratio < 4 * 1.6, ratio
    assert np.all(high[:4] == 0.0)
