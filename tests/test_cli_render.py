"""``pathsweep render`` and ``pathsweep info`` end to end, against the fake core."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pathsweep import output

FRAME_KEYS = {"frame", "time_s", "wall_time_s", "samples", "spp", "rays"}
REPORT_KEYS = {
    "version",
    "settings",
    "frames",
    "total_wall_time_s",
    "samples",
    "rays",
    "samples_per_second",
    "peak_memory_bytes",
}


@pytest.fixture
def animated(fake_core, make_scene):
    return make_scene(duration=0.1, aspect=2.0, warnings=["material 'Skin': KHR_materials_sheen ignored"])


def test_render_writes_frames_json_and_mp4(run_cli, fake_core, animated, tmp_path):
    out = tmp_path / "out"
    result = run_cli(
        "render",
        animated,
        "--out",
        out,
        "--resolution",
        "9x5",
        "--spp",
        "5",
        "--fps",
        "20",
        "--frames",
        "1:8:3",
        "--seed",
        "7",
        "--threads",
        "3",
    )
    assert result.status == 0, result.err
    assert result.err_lines == ["warning: material 'Skin': KHR_materials_sheen ignored"]
    assert result.out.startswith(f"wrote {out}: 3 frames 9x5, 5 spp")

    names = sorted(p.name for p in (out / "frames").iterdir())
    assert names == ["0001.exr", "0001.png", "0004.exr", "0004.png", "0007.exr", "0007.png"]
    assert sorted(p.name for p in out.iterdir()) == ["animation.mp4", "frames", "render.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "scene.gltf"]  # no staging left

    for frame in (1, 4, 7):
        image = output.read_exr(out / "frames" / f"{frame:04d}.exr")
        np.testing.assert_allclose(image, fake_core.expected_image(frame, 9, 5, 5), rtol=1e-6)

    report = json.loads((out / "render.json").read_text())
    assert REPORT_KEYS <= set(report)
    assert [f["frame"] for f in report["frames"]] == [1, 4, 7]
    for f in report["frames"]:
        assert set(f) == FRAME_KEYS
        assert f["spp"] == 5 and f["samples"] == 9 * 5 * 5 and f["rays"] == 3 * f["samples"]
        assert f["time_s"] == pytest.approx(f["frame"] / 20)
        assert f["wall_time_s"] >= 0
    assert report["samples"] == 3 * 9 * 5 * 5 and report["rays"] == 3 * report["samples"]
    assert report["peak_memory_bytes"] > 1 << 20
    s = report["settings"]
    assert s["resolution"] == [9, 5] and s["spp"] == 5 and s["fps"] == 20 and s["seed"] == 7
    assert s["threads"] == 3 and s["max_depth"] == 8 and s["shutter"] == 0 and s["nee"] is True
    assert s["frames"] == {"start": 1, "stop": 8, "step": 3} and s["method"] == "pt"
    assert report["stopped_by"] == "spp"

    # The core saw exactly the requested settings, and every sample index once per frame.
    for frame in (1, 4, 7):
        calls = [c for c in fake_core.calls if c["frame"] == frame]
        starts = [(c["spp_start"], c["spp_count"]) for c in calls]
        assert sum(n for _, n in starts) == 5 and starts[0][0] == 0
        assert all(a + n == b for (a, n), (b, _) in zip(starts, starts[1:], strict=False))
    c = fake_core.calls[0]
    assert (c["width"], c["height"], c["fps"], c["seed"], c["threads"], c["max_depth"], c["nee"]) == (
        9,
        5,
        20.0,
        7,
        3,
        8,
        True,
    )


def test_png_matches_exr(run_cli, animated, tmp_path):
    from PIL import Image

    out = tmp_path / "out"
    assert run_cli("render", animated, "--out", out, "--resolution", "4x3", "--spp", "2", "--frames", "2:3").status == 0
    exr = output.read_exr(out / "frames" / "0002.exr")
    with Image.open(out / "frames" / "0002.png") as im:
        np.testing.assert_array_equal(np.asarray(im), output.srgb_encode(exr))


def test_single_frame_has_no_mp4(run_cli, fake_core, make_scene, tmp_path):
    still = make_scene(duration=0.0)
    out = tmp_path / "out"
    result = run_cli("render", still, "--out", out, "--resolution", "4x4", "--spp", "1")
    assert result.status == 0, result.err
    assert sorted(p.name for p in out.iterdir()) == ["frames", "render.json"]
    assert sorted(p.name for p in (out / "frames").iterdir()) == ["0000.exr", "0000.png"]


def test_mp4_has_every_frame_and_even_size(run_cli, animated, tmp_path):
    import imageio_ffmpeg

    out = tmp_path / "out"
    assert run_cli("render", animated, "--out", out, "--resolution", "7x5", "--spp", "1").status == 0
    reader = imageio_ffmpeg.read_frames(str(out / "animation.mp4"))
    meta = next(reader)
    assert tuple(meta["size"]) == (8, 6)
    assert sum(1 for _ in reader) == 4  # duration 0.1 s at 30 fps: frames 0..3


def test_defaults(run_cli, fake_core, animated, tmp_path):
    out = tmp_path / "out"
    assert run_cli("render", animated, "--out", out).status == 0
    report = json.loads((out / "render.json").read_text())
    s = report["settings"]
    assert s["resolution"] == [256, 128]  # 256 wide at aspect 2
    assert s["spp"] == 16 and s["fps"] == 30 and s["max_depth"] == 8 and s["shutter"] == 0 and s["seed"] == 0
    assert s["threads"] >= 1 and s["time_budget_s"] is None and s["environment"] is None
    assert [f["frame"] for f in report["frames"]] == [0, 1, 2, 3]
    assert all(f["spp"] == 16 for f in report["frames"])


def test_flags_reach_the_core(run_cli, fake_core, animated, tmp_path):
    env = tmp_path / "sky.hdr"
    env.write_bytes(b"#?RADIANCE\n")
    args = [
        "render",
        animated,
        "--out",
        tmp_path / "o",
        "--resolution",
        "2x2",
        "--spp",
        "1",
        "--frames",
        "0:1",
        "--shutter",
        "0.5",
        "--max-depth",
        "3",
        "--no-nee",
        "--environment",
        env,
        "--environment-rotation",
        "90",
        "--method",
        "lt",
    ]
    assert run_cli(*args).status == 0
    c = fake_core.calls[0]
    assert (c["shutter"], c["max_depth"], c["nee"], c["method"]) == (0.5, 3, False, "lt")
    report = json.loads((tmp_path / "o" / "render.json").read_text())
    assert report["settings"]["environment"] == str(env) and report["settings"]["environment_rotation_deg"] == 90
    assert report["settings"]["method"] == "lt"


def test_existing_output_is_overwritten(run_cli, animated, tmp_path):
    out = tmp_path / "out"
    assert run_cli("render", animated, "--out", out, "--resolution", "2x2", "--spp", "1").status == 0
    assert (out / "animation.mp4").exists()
    assert run_cli("render", animated, "--out", out, "--resolution", "2x2", "--spp", "1", "--frames", "3:4").status == 0
    assert sorted(p.name for p in (out / "frames").iterdir()) == ["0003.exr", "0003.png"]
    assert not (out / "animation.mp4").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "scene.gltf"]


def test_failing_render_leaves_no_output(run_cli, fake_core, animated, tmp_path):
    fake_core.fail_on_frame = 2
    out = tmp_path / "out"
    result = run_cli("render", animated, "--out", out, "--resolution", "2x2", "--spp", "1")
    assert result.status == 1
    assert result.err_lines[-1] == f"pathsweep: error: {animated}: frame 2: simulated failure"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.gltf"]


def test_failing_render_keeps_the_old_output(run_cli, fake_core, animated, tmp_path):
    out = tmp_path / "out"
    assert run_cli("render", animated, "--out", out, "--resolution", "2x2", "--spp", "1").status == 0
    before = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    fake_core.fail_on_frame = 3
    assert run_cli("render", animated, "--out", out, "--resolution", "3x3", "--spp", "2").status == 1
    after = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    assert after == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "scene.gltf"]


def test_interrupt_leaves_no_output(run_cli, fake_core, animated, tmp_path):
    def interrupt(call):
        if call["frame"] == 1:
            raise KeyboardInterrupt

    fake_core.on_call = interrupt
    result = run_cli("render", animated, "--out", tmp_path / "out", "--resolution", "2x2", "--spp", "1")
    assert result.status == 130 and result.err_lines[-1] == "pathsweep: error: interrupted"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.gltf"]


def test_time_budget_stops_and_records_samples(run_cli, fake_core, animated, tmp_path):
    fake_core.delay_s = 0.01  # each core call takes 10 ms; a pass over 4 frames at least 40 ms
    out = tmp_path / "out"
    result = run_cli("render", animated, "--out", out, "--resolution", "4x2", "--time-budget", "0.5")
    assert result.status == 0, result.err
    report = json.loads((out / "render.json").read_text())
    assert report["stopped_by"] == "time_budget" and report["settings"]["spp"] is None
    assert report["settings"]["time_budget_s"] == 0.5
    spps = {f["spp"] for f in report["frames"]}
    assert len(spps) == 1  # whole passes: every frame has the same number of samples
    spp = spps.pop()
    assert spp >= 2 and spp == sum(report["pass_spp"])
    assert report["samples"] == 4 * 4 * 2 * spp
    assert report["total_wall_time_s"] < 0.5 + 0.3
    for frame in range(4):
        image = output.read_exr(out / "frames" / f"{frame:04d}.exr")
        np.testing.assert_allclose(image, fake_core.expected_image(frame, 4, 2, spp), rtol=1e-6)


def test_spp_reached_before_time_budget(run_cli, fake_core, animated, tmp_path):
    out = tmp_path / "out"
    result = run_cli("render", animated, "--out", out, "--resolution", "4x2", "--time-budget", "60", "--spp", "6")
    assert result.status == 0, result.err
    report = json.loads((out / "render.json").read_text())
    assert report["stopped_by"] == "spp"
    assert [f["spp"] for f in report["frames"]] == [6, 6, 6, 6]
    assert sum(report["pass_spp"]) == 6


def test_time_budget_reached_before_spp(run_cli, fake_core, animated, tmp_path):
    fake_core.delay_s = 0.02
    out = tmp_path / "out"
    result = run_cli("render", animated, "--out", out, "--resolution", "4x2", "--time-budget", "0.3", "--spp", "100000")
    assert result.status == 0, result.err
    report = json.loads((out / "render.json").read_text())
    assert report["stopped_by"] == "time_budget"
    assert 1 <= report["frames"][0]["spp"] < 100000


def test_info(run_cli, fake_core, make_scene):
    scene = make_scene(
        duration=2.0,
        cameras=[
            {"name": "Wide", "yfov": 0.5, "aspect": 1.5, "animated": False},
            {"name": "Tele", "yfov": 0.2, "aspect": 1.0, "animated": True},
            {"name": "Free", "yfov": 0.9, "aspect": None, "animated": False},
        ],
        meshes=[
            {"name": "Floor", "triangles": 2, "deformation": ""},
            {"name": "Sphere", "triangles": 960},
            {"name": "Arm", "triangles": 40, "deformation": "skinned by 3 joints"},
        ],
        materials=[{"name": "Glass", "mapping": "dielectric (transmission 1, ior 1.5)"}],
        lights=[{"kind": "point", "name": "Bulb", "description": "100 W/sr"}],
        channels=[
            {
                "animation": "Move",
                "node": "Sphere",
                "path": "translation",
                "interpolation": "LINEAR",
                "keys": 3,
                "start": 0.0,
                "end": 2.0,
            },
            {
                "animation": "Move",
                "node": "node 2",  # an unnamed node, as the importer names it
                "path": "rotation",
                "interpolation": "STEP",
                "keys": 2,
                "start": 0.0,
                "end": 1.0,
            },
        ],
        warnings=["node 'Rig': skinning ignored", "texture 2: missing image"],
    )
    result = run_cli("info", scene, "--camera", "Tele")
    assert result.status == 0, result.err
    assert result.err_lines == ["warning: node 'Rig': skinning ignored", "warning: texture 2: missing image"]
    out = result.out
    for text in (
        "Wide",
        "* Tele",
        ", animated",
        "Free: yfov 51.57 deg, aspect unspecified",
        "Floor: 2 triangles\n",
        "Sphere: 960 triangles\n",
        "Arm: 40 triangles, skinned by 3 joints\n",
        "1002 triangles",
        "Glass: dielectric (transmission 1, ior 1.5)",
        "point Bulb: 100 W/sr",
        "Move: node Sphere translation, LINEAR, 3 keys, 0.000..2.000 s",
        "Move: node 2 rotation, STEP, 2 keys, 0.000..1.000 s",
        "2.000 s",
    ):
        assert text in out, text

    as_json = run_cli("info", scene, "--json")
    info = json.loads(as_json.out)
    assert info["camera"] == "Wide" and info["meshes"][1]["triangles"] == 960
