"""End to end with the compiled core (skipped where it is not built; required under CI).

The scene is written here: one emissive quad that fills the view of a camera at the origin,
sliding along x over one second. With a black environment, every path that leaves the camera
hits the quad and sees exactly its emission, at any depth, so the image is known exactly.
"""

from __future__ import annotations

import base64
import json
import re
import struct
from pathlib import Path

import numpy as np
import pytest

import pathsweep
from pathsweep import output

pytestmark = pytest.mark.core

EMISSION = (1.0, 0.5, 0.25)
REPO = Path(__file__).resolve().parents[1]


def write_quad_scene(path: Path) -> Path:
    # Wide enough for any aspect used below: yfov is vertical and the width follows the film.
    positions = [(-3.0, -3.0, -2.0), (3.0, -3.0, -2.0), (3.0, 3.0, -2.0), (-3.0, 3.0, -2.0)]
    indices = [0, 1, 2, 0, 2, 3]  # counter-clockwise seen from the camera: the front faces it
    times = [0.0, 1.0]
    moves = [(0.0, 0.0, 0.0), (0.1, 0.0, 0.0)]
    blob = b"".join(struct.pack("<3f", *p) for p in positions)  # 0..48
    blob += struct.pack("<6H", *indices) + b"\0" * 4  # 48..60, padded to 64
    blob += struct.pack("<2f", *times)  # 64..72
    blob += b"".join(struct.pack("<3f", *m) for m in moves)  # 72..96
    gltf = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0, 1]}],
        "nodes": [
            {"name": "Camera", "camera": 0},
            {"name": "Lamp", "mesh": 0},
        ],
        "cameras": [
            {"name": "Camera", "type": "perspective", "perspective": {"yfov": 0.8, "aspectRatio": 1.0, "znear": 0.01}}
        ],
        "meshes": [{"name": "Quad", "primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}],
        "materials": [
            {
                "name": "Emitter",
                "emissiveFactor": list(EMISSION),
                "pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1], "metallicFactor": 0.0},
            }
        ],
        "animations": [
            {
                "name": "Slide",
                "samplers": [{"input": 2, "output": 3, "interpolation": "LINEAR"}],
                "channels": [{"sampler": 0, "target": {"node": 1, "path": "translation"}}],
            }
        ],
        "buffers": [
            {"byteLength": len(blob), "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode()}
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 48, "target": 34962},
            {"buffer": 0, "byteOffset": 48, "byteLength": 12, "target": 34963},
            {"buffer": 0, "byteOffset": 64, "byteLength": 8},
            {"buffer": 0, "byteOffset": 72, "byteLength": 24},
        ],
        "accessors": [
            {
                "bufferView": 0,
                "componentType": 5126,
                "count": 4,
                "type": "VEC3",
                "min": [-3.0, -3.0, -2.0],
                "max": [3.0, 3.0, -2.0],
            },
            {"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"},
            {"bufferView": 2, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0.0], "max": [1.0]},
            {"bufferView": 3, "componentType": 5126, "count": 2, "type": "VEC3"},
        ],
    }
    path.write_text(json.dumps(gltf))
    return path


@pytest.fixture
def quad(real_core, tmp_path):
    return write_quad_scene(tmp_path / "quad.gltf")


def test_info_with_core(run_cli, quad):
    result = run_cli("info", quad)
    assert result.status == 0, result.err
    assert "Camera" in result.out and "2 triangles" in result.out
    assert "translation" in result.out and "Emitter" in result.out
    assert all(line.startswith("warning: ") for line in result.err_lines)


def test_render_with_core(run_cli, quad, tmp_path):
    out = tmp_path / "out"
    result = run_cli(
        "render",
        quad,
        "--out",
        out,
        "--frames",
        "0:31:15",
        "--resolution",
        "8x6",
        "--spp",
        "2",
        "--threads",
        "2",
        "--environment",
        "0,0,0",
    )
    assert result.status == 0, result.err
    report = json.loads((out / "render.json").read_text())
    assert [f["frame"] for f in report["frames"]] == [0, 15, 30]
    assert all(f["spp"] == 2 and f["samples"] >= 8 * 6 * 2 and f["rays"] > 0 for f in report["frames"])
    assert (out / "animation.mp4").is_file()
    for frame in (0, 15, 30):
        image = output.read_exr(out / "frames" / f"{frame:04d}.exr")
        assert image.shape == (6, 8, 3)
        np.testing.assert_allclose(image, np.broadcast_to(EMISSION, image.shape), rtol=1e-4, atol=1e-5)


def test_default_frames_cover_the_animation(real_core, quad):
    scene = pathsweep.load_scene(quad)
    assert scene.duration == pytest.approx(1.0)
    assert scene.aspect == pytest.approx(1.0)
    assert scene.default_frames(30.0).frames() == list(range(31))


def test_passes_merge_by_addition(real_core, quad):
    scene = pathsweep.load_scene(quad, environment=(0.2, 0.3, 0.4))
    args = (8, 8)
    common = dict(fps=30.0, shutter=0.5, max_depth=4, seed=3, nee=True)

    def call(start, count, threads):
        sums, stats = real_core.render_frame(
            scene.native,
            7,
            *args,
            start,
            count,
            common["fps"],
            common["shutter"],
            common["max_depth"],
            common["seed"],
            common["nee"],
            threads,
        )
        return np.asarray(sums), stats

    whole, stats = call(0, 4, 2)
    assert whole.dtype == np.float64 and whole.shape == (8, 8, 3)
    assert stats["samples"] >= 8 * 8 * 4 and stats["rays"] >= stats["samples"]
    split = call(0, 1, 1)[0] + call(1, 3, 2)[0]
    np.testing.assert_allclose(split, whole, rtol=1e-9, atol=1e-12)


def test_max_depth_one_sees_emitters_only(real_core, quad):
    scene = pathsweep.load_scene(quad)
    image = pathsweep.render(scene, 0, resolution=(4, 4), spp=1, max_depth=1)
    np.testing.assert_allclose(image[0], np.broadcast_to(EMISSION, (4, 4, 3)), rtol=1e-4, atol=1e-5)


def test_scene_error_with_core(run_cli, real_core, tmp_path):
    bad = tmp_path / "bad.gltf"
    bad.write_text('{"asset": {"version": "2.0"}, "scenes": [{"nodes": [5]}]}')
    result = run_cli("info", bad)
    assert result.status == 1
    assert len(result.err_lines) == 1 and result.err_lines[0].startswith("pathsweep: error: ")
    assert bad.name in result.err and "Traceback" not in result.err and "panicked" not in result.err


def test_demo_scene_renders(run_cli, real_core, tmp_path):
    demo = REPO / "scenes" / "cornell.gltf"
    if not demo.is_file():
        pytest.skip("scenes/cornell.gltf is not there yet")
    result = run_cli(
        "render", demo, "--out", tmp_path / "demo", "--frames", "0:2", "--resolution", "16x16", "--spp", "1"
    )
    assert result.status == 0, result.err
    image = output.read_exr(tmp_path / "demo" / "frames" / "0001.exr")
    assert np.all(np.isfinite(image)) and np.all(image >= 0) and image.mean() > 0


def khronos_sample(name: str) -> Path:
    """A file of shared/assets/gltf-samples beside the repository (the test skips without it)."""
    scene = REPO.parent / "shared" / "assets" / "gltf-samples" / name
    if not scene.is_file():
        pytest.skip(f"{scene} is not here")
    return scene


def test_orthographic_camera_of_a_khronos_sample(run_cli, real_core, tmp_path):
    # Cameras.gltf holds a perspective camera and an orthographic one (xmag = ymag = 1), both
    # unnamed, at (0.5, 0.5, 3) looking down -Z at a unit quad turned 45 degrees about X.
    scene = khronos_sample("Cameras.gltf")
    result = run_cli("info", scene)
    assert result.status == 0, result.err
    assert "* camera 0: yfov 40.11 deg, aspect 1" in result.out
    assert "  camera 1: orthographic, ymag 1, aspect 1" in result.out
    out = tmp_path / "ortho"
    result = run_cli("render", scene, "--out", out, "--camera", "camera 1", "--resolution", "16x16", "--spp", "4")
    assert result.status == 0, result.err
    image = output.read_exr(out / "frames" / "0000.exr")
    # The film plane spans x, y in [-0.5, 1.5]: its left columns miss the quad (x in [0, 1])
    # and see the default environment of radiance 1 straight on; the centre sees the quad.
    np.testing.assert_array_equal(image[:, :3], 1.0)
    assert np.all(np.isfinite(image)) and not np.allclose(image[8, 8], 1.0)


def test_skinned_khronos_sample_bends_over_time(run_cli, real_core, tmp_path):
    # SimpleSkin: a strip x in [-0.5, 0.5], y in [0, 2] whose upper half joint 2 turns about
    # (0, 1, 0): by 90 degrees at 1 s, which lays it over x in [-1, -0.25] around y = 1.
    scene = khronos_sample("SimpleSkin.gltf")
    result = run_cli("info", scene)
    assert result.status == 0, result.err
    assert "    mesh 0: 8 triangles, skinned by 2 joints" in result.out
    assert "skin" not in result.err, result.err
    out = tmp_path / "skin"
    result = run_cli("render", scene, "--out", out, "--frames", "0:31:30", "--fps", "30", "--resolution", "32x32", "--spp", "4")
    assert result.status == 0, result.err
    rest, bent = (output.read_exr(out / "frames" / f"{k:04d}.exr") for k in (0, 30))
    # The camera that frames the rest pose (centre (0, 1), half extent 1.214 at the strip)
    # sees x = -0.8, y = 1 in column 5, rows 15 and 16: the default environment (radiance 1
    # exactly) at rest, the bent strip at 1 s.
    np.testing.assert_array_equal(rest[15:17, 5], 1.0)
    assert np.all(np.abs(bent[15:17, 5] - 1.0) > 0.05), bent[15:17, 5]
    # The lower half, on joint 1, does not move: both frames see it around (0, 0.2), and at 1 s
    # nothing is left where the upper end was, around (0.3, 1.8).
    assert np.all(np.abs(rest[26, 14:18] - 1.0) > 0.05) and np.all(np.abs(bent[26, 14:18] - 1.0) > 0.05)
    assert np.all(np.abs(rest[5, 19:21] - 1.0) > 0.05)
    np.testing.assert_array_equal(bent[5, 19:21], 1.0)


def test_light_tracing_through_the_core(real_core, quad):
    scene = pathsweep.load_scene(quad)
    # The emitter fills the view: with one segment, light tracing deposits its points where the
    # camera sees them, which averages to the emitted radiance in every pixel.
    runs = np.stack([pathsweep.render(scene, 0, resolution=(4, 4), spp=64, max_depth=1, seed=s, method="lt")[0] for s in range(8)])
    mean = runs.mean(axis=(0, 1, 2))
    se = runs.mean(axis=(1, 2)).std(axis=0, ddof=1) / np.sqrt(len(runs))
    assert np.all(np.abs(mean - EMISSION) < 4 * se + 1e-6), (mean, se)
    assert np.all(se > 0) and np.all(se < 0.05 * np.asarray(EMISSION))
    # The same image on any number of threads, and passes that add up to the whole.
    common = (scene.native, 3, 6, 5)
    settings = (30.0, 0.5, 4, 11, True)
    whole = np.asarray(real_core.render_frame(*common, 0, 4, *settings, 1, method="lt")[0])
    again = np.asarray(real_core.render_frame(*common, 0, 4, *settings, 2, method="lt")[0])
    np.testing.assert_array_equal(whole, again)
    split = np.asarray(real_core.render_frame(*common, 0, 1, *settings, 2, method="lt")[0]) + np.asarray(
        real_core.render_frame(*common, 1, 3, *settings, 2, method="lt")[0]
    )
    np.testing.assert_allclose(split, whole, rtol=1e-9, atol=1e-12)
    with pytest.raises(ValueError, match="method"):
        real_core.render_frame(*common, 0, 1, *settings, 1, method="bdpt")


def test_info_lists_pointer_channels(run_cli, real_core):
    """KHR_animation_pointer channels are listed by what they animate (tests/data/gltf/make_files.py)."""
    result = run_cli("info", REPO / "tests" / "data" / "gltf" / "animation_pointer.gltf")
    assert result.status == 0, result.err
    for line in (
        "node mover translation, LINEAR",
        "camera zoom perspective/yfov, CUBICSPLINE",
        "camera plan orthographic/ymag, LINEAR",
        "light spot intensity, LINEAR",
        "light spot spot/outerConeAngle, LINEAR",
        "material glow emissiveFactor, STEP",
        "material plain pbrMetallicRoughness/roughnessFactor, LINEAR",
    ):
        assert line in result.out, result.out
    # The camera's field of view at t = 0 is the first key's (0.4 rad), not the file's static 0.3.
    assert "yfov 22.92 deg" in result.out, result.out
    ignored = [line for line in result.err_lines if "is not supported" in line]
    assert len(ignored) == 2 and all("the channel is ignored" in line for line in ignored), result.err


def test_info_counts_gpu_instances(run_cli, real_core):
    """EXT_mesh_gpu_instancing: one mesh, three instances drawn (the fourth has a zero scale)."""
    result = run_cli("info", REPO / "tests" / "data" / "gltf" / "gpu_instancing.gltf")
    assert result.status == 0, result.err
    assert "triangle: 1 triangles, 3 instances" in result.out, result.out
    assert any("1 of its 4 EXT_mesh_gpu_instancing instances" in line for line in result.err_lines), result.err


def test_info_and_render_with_animated_visibility(run_cli, real_core, tmp_path):
    """KHR_node_visibility animated through KHR_animation_pointer: `info` says which instances
    come and go, and a render across the switches succeeds (tests/data/gltf/make_files.py)."""
    scene = REPO / "tests" / "data" / "gltf" / "node_visibility_animated.gltf"
    result = run_cli("info", scene)
    assert result.status == 0, result.err
    assert "triangle: 1 triangles, 5 instances, 4 of them hidden part of the time (KHR_node_visibility)" in result.out, result.out
    assert "node blinker extensions/KHR_node_visibility/visible, STEP, 3 keys" in result.out, result.out
    # The lamp under "follower" comes and goes with it: light selection changes at its switches.
    assert re.search(r"lights \(1, chosen by their power in each of \d+ time bins\):", result.out), result.out
    out = tmp_path / "out"
    result = run_cli("render", scene, "--out", out, "--frames", "0:3", "--fps", "1", "--resolution", "8x8", "--spp", "2")
    assert result.status == 0, result.err
    assert sorted(p.name for p in (out / "frames").glob("*.exr")) == ["0000.exr", "0001.exr", "0002.exr"]
