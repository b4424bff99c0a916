"""Command-line parsing: every bad flag is one line on stderr naming the flag, exit status 2."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from pathsweep import framespec
from pathsweep.framespec import FrameRange


@pytest.fixture
def scene(fake_core, make_scene):
    return make_scene(duration=1.0)


BAD_FLAGS = [
    (["--fps", "0"], "--fps"),
    (["--fps", "-30"], "--fps"),
    (["--fps", "nan"], "--fps"),
    (["--fps", "inf"], "--fps"),
    (["--fps", "fast"], "--fps"),
    (["--shutter", "-0.1"], "--shutter"),
    (["--shutter", "1.5"], "--shutter"),
    (["--shutter", "x"], "--shutter"),
    (["--spp", "0"], "--spp"),
    (["--spp", "-4"], "--spp"),
    (["--spp", "1.5"], "--spp"),
    (["--max-depth", "0"], "--max-depth"),
    (["--max-depth", "two"], "--max-depth"),
    (["--resolution", "0x10"], "--resolution"),
    (["--resolution", "10x-3"], "--resolution"),
    (["--resolution", "10"], "--resolution"),
    (["--resolution", "10x10x10"], "--resolution"),
    (["--resolution", "axb"], "--resolution"),
    (["--resolution", "1.5x2"], "--resolution"),
    (["--frames", "5:5"], "--frames"),
    (["--frames", "6:5"], "--frames"),
    (["--frames", "0:10:0"], "--frames"),
    (["--frames", "0:10:-1"], "--frames"),
    (["--frames", "a:b"], "--frames"),
    (["--frames", "3"], "--frames"),
    (["--frames", "1:2:3:4"], "--frames"),
    (["--frames", "-1:5"], "--frames"),
    (["--frames", ":5"], "--frames"),
    (["--time-budget", "0"], "--time-budget"),
    (["--time-budget", "-1"], "--time-budget"),
    (["--time-budget", "soon"], "--time-budget"),
    (["--threads", "0"], "--threads"),
    (["--threads", "many"], "--threads"),
    (["--method", "mlt"], "--method"),
    (["--seed", "-1"], "--seed"),
    (["--seed", "1e3"], "--seed"),
    (["--environment", "1,2"], "--environment"),
    (["--environment", "1,x,2"], "--environment"),
    (["--environment", "1,-1,1"], "--environment"),
    (["--environment", "no-such-map.hdr"], "--environment"),
    (["--environment-rotation", "nan"], "--environment-rotation"),
    (["--spp"], "--spp"),
    (["--bogus", "1"], "--bogus"),
]


@pytest.mark.parametrize("flags,flag", BAD_FLAGS, ids=[" ".join(f) for f, _ in BAD_FLAGS])
def test_bad_flag_is_one_line_naming_the_flag(run_cli, scene, tmp_path, flags, flag):
    result = run_cli("render", scene, "--out", tmp_path / "out", *flags)
    assert result.status == 2
    assert len(result.err_lines) == 1, result.err
    line = result.err_lines[0]
    assert line.startswith("pathsweep: error: ")
    assert flag in line
    assert "Traceback" not in result.err and "usage:" not in result.err
    assert result.out == ""
    assert not (tmp_path / "out").exists()


def test_missing_out_and_missing_command(run_cli, scene):
    for args in (["render", scene], [], ["paint", scene], ["info"]):
        result = run_cli(*args)
        assert result.status == 2
        assert len(result.err_lines) == 1 and result.err.startswith("pathsweep: error: ")


def test_out_is_a_file(run_cli, scene, tmp_path):
    out = tmp_path / "file"
    out.write_text("keep me")
    result = run_cli("render", scene, "--out", out)
    assert result.status == 2 and "--out" in result.err and len(result.err_lines) == 1
    assert out.read_text() == "keep me"


def test_out_refuses_a_folder_that_is_not_a_render(run_cli, scene, tmp_path):
    out = tmp_path / "precious"
    out.mkdir()
    (out / "thesis.tex").write_text("...")
    result = run_cli("render", scene, "--out", out)
    assert result.status == 2 and "--out" in result.err and len(result.err_lines) == 1
    assert (out / "thesis.tex").read_text() == "..."


def test_help_works(run_cli):
    for args in (["--help"], ["render", "--help"], ["info", "--help"]):
        result = run_cli(*args)
        assert result.status == 0
        assert "usage: pathsweep" in result.out
    result = run_cli("render", "--help")
    for flag in ("--frames", "--time-budget", "--environment-rotation", "--no-nee", "--max-depth"):
        assert flag in result.out


def test_version(run_cli):
    result = run_cli("--version")
    assert result.status == 0 and result.out.startswith("pathsweep ")


def test_scene_errors_exit_1_on_one_line(run_cli, fake_core, make_scene, tmp_path):
    broken = make_scene("broken.gltf", error="mesh 'Box': accessor 3 runs past its buffer")
    for command in (["info", broken], ["render", broken, "--out", tmp_path / "o"]):
        result = run_cli(*command)
        assert result.status == 1
        assert result.err_lines == [f"pathsweep: error: {broken}: mesh 'Box': accessor 3 runs past its buffer"]
    missing = tmp_path / "missing.gltf"
    result = run_cli("info", missing)
    assert result.status == 1 and result.err_lines == [f"pathsweep: error: {missing}: no such file"]
    result = run_cli("info", make_scene(), "--camera", "Nope")
    assert result.status == 1 and len(result.err_lines) == 1 and "Nope" in result.err


def test_bad_environment_map_content_is_a_scene_error(run_cli, fake_core, make_scene, tmp_path):
    env = tmp_path / "sky.hdr"
    env.write_bytes(b"not an hdr")
    result = run_cli("render", make_scene(), "--out", tmp_path / "o", "--environment", env)
    assert result.status == 1 and len(result.err_lines) == 1 and "sky.hdr" in result.err
    assert not (tmp_path / "o").exists()


def test_core_not_built_is_one_line(run_cli, monkeypatch, make_scene):
    import pathsweep

    monkeypatch.setitem(sys.modules, "pathsweep._core", None)  # makes the import fail
    monkeypatch.delattr(pathsweep, "_core", raising=False)
    result = run_cli("info", make_scene())
    assert result.status == 1
    assert len(result.err_lines) == 1 and "pip install" in result.err


def test_internal_errors_are_one_line(run_cli, fake_core, make_scene, tmp_path, monkeypatch):
    def boom(call):
        raise RuntimeError("multi\nline\ninternal failure")

    fake_core.on_call = boom
    result = run_cli("render", make_scene(), "--out", tmp_path / "o", "--spp", "1")
    assert result.status == 1
    assert len(result.err_lines) == 1 and "internal error" in result.err and "PATHSWEEP_DEBUG" in result.err
    assert not (tmp_path / "o").exists()


def test_console_script_subprocess_help_and_error(tmp_path):
    """The real entry point in a fresh interpreter: --help exits 0, a bad flag prints one line."""
    code = "import sys; from pathsweep.cli import main; sys.exit(main())"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    ok = subprocess.run([sys.executable, "-c", code, "render", "--help"], capture_output=True, text=True, env=env)
    assert ok.returncode == 0 and "--time-budget" in ok.stdout
    bad = subprocess.run(
        [sys.executable, "-c", code, "render", "x.gltf", "--out", str(tmp_path / "o"), "--spp", "0"],
        capture_output=True,
        text=True,
        env=env,
    )
    assert bad.returncode == 2
    assert bad.stderr.splitlines() == ["pathsweep: error: argument --spp: must be >= 1, got 0"]


# -- spec parsers ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "spec,frames",
    [
        ("0:1", [0]),
        ("0:5", [0, 1, 2, 3, 4]),
        ("2:10:3", [2, 5, 8]),
        ("10:11:5", [10]),
        (" 1 : 3 ", [1, 2]),
        ("0:60:2", list(range(0, 60, 2))),
    ],
)
def test_parse_frames(spec, frames):
    assert framespec.parse_frames(spec).frames() == frames


@pytest.mark.parametrize(
    "spec", ["", "1", "1:", ":1", "1:1", "2:1", "0:4:0", "0:4:-2", "a:4", "1.5:4", "-2:4", "0:4:1:1", "1_0:20"]
)
def test_parse_frames_rejects(spec):
    with pytest.raises(ValueError):
        framespec.parse_frames(spec)


def test_parse_resolution():
    assert framespec.parse_resolution("640x480") == (640, 480)
    assert framespec.parse_resolution("1X1") == (1, 1)
    for bad in ("640", "640x", "x480", "0x480", "640x0", "-1x2", "1.5x2", "2x3x4", "100000x1"):
        with pytest.raises(ValueError):
            framespec.parse_resolution(bad)


def test_parse_environment(tmp_path):
    assert framespec.parse_environment("0.1,0.2,3").rgb == (0.1, 0.2, 3.0)
    env = tmp_path / "a,b.hdr"  # a file name with commas is still a file
    env.write_bytes(b"#?RADIANCE\n")
    assert framespec.parse_environment(str(env)).path == env
    for bad in ("1,2", "1,2,3,4", "1,nan,1", "1,inf,1", "-1,0,0", "missing.exr"):
        with pytest.raises(ValueError):
            framespec.parse_environment(bad)


def test_default_frames_and_resolution():
    assert framespec.default_frames(0.0, 30.0) == FrameRange(0, 1)
    assert framespec.default_frames(2.0, 30.0) == FrameRange(0, 61)  # t = 0, 1/30, ..., 2
    assert framespec.default_frames(1.0, 24.0) == FrameRange(0, 25)
    assert framespec.default_frames(0.1, 30.0) == FrameRange(0, 4)  # 0.1*30 = 3.0000000000000004
    assert framespec.default_frames(1.99, 30.0) == FrameRange(0, 60)
    assert framespec.default_resolution(1.0) == (256, 256)
    assert framespec.default_resolution(16 / 9) == (256, 144)
    assert framespec.default_resolution(0.5) == (256, 512)
    assert framespec.default_resolution(float("nan")) == (256, 256)
