"""Output writers: EXR round trip, sRGB encoding, PNG, MP4, atomic files and the staged folder."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pathsweep import output


def test_exr_round_trip_channels_dtype_and_orientation(tmp_path):
    import OpenEXR

    h, w = 5, 7
    image = np.zeros((h, w, 3), dtype=np.float32)
    image[0, :, 0] = 1.0  # top row red
    image[-1, :, 2] = 2.5  # bottom row blue (HDR)
    image[2, 3] = (0.125, 1e-6, 1234.5)
    path = tmp_path / "img.exr"
    output.write_exr(path, image)

    back = output.read_exr(path)
    assert back.dtype == np.float32 and back.shape == (h, w, 3)
    np.testing.assert_array_equal(back, image)

    with OpenEXR.File(str(path), separate_channels=True) as f:
        header = f.header()
        channels = f.channels()
        assert sorted(channels) == ["B", "G", "R"]
        for c in "RGB":
            assert channels[c].pixels.dtype == np.float32
        # Data window is (0,0)-(w-1,h-1) and lines are stored top to bottom.
        assert header["dataWindow"][1].tolist() == [w - 1, h - 1]
        assert header["lineOrder"] == OpenEXR.INCREASING_Y
        assert channels["R"].pixels[0].tolist() == [1.0] * w
    assert sorted(p.name for p in tmp_path.iterdir()) == ["img.exr"]  # no temporary left


def test_srgb_encoding_values():
    linear = np.array([0.0, 0.0031308, 0.002, 0.18, 0.2158605, 0.5, 1.0, 1.5, -0.2, np.nan, np.inf])
    got = output.srgb_encode(linear.reshape(1, -1, 1).repeat(3, axis=2))[0, :, 0]
    # Reference values of the IEC 61966-2-1 curve, rounded to the nearest code.
    expected = [0, 10, 7, 118, 128, 188, 255, 255, 0, 0, 255]
    assert got.dtype == np.uint8
    assert got.tolist() == expected


def test_srgb_is_monotonic_and_hits_every_code():
    codes = output.srgb_encode(np.linspace(0, 1, 100001).reshape(1, -1, 1).repeat(3, axis=2))[0, :, 0]
    assert np.all(np.diff(codes.astype(int)) >= 0)
    assert set(codes.tolist()) == set(range(256))


def test_png_is_srgb_8bit(tmp_path):
    from PIL import Image

    image = np.zeros((2, 3, 3), dtype=np.float32)
    image[0, 0] = (0.18, 0.5, 1.0)
    image[1, 2] = (2.0, 0.0031308, 0.0)
    path = tmp_path / "img.png"
    output.write_png(path, image)
    with Image.open(path) as im:
        assert im.mode == "RGB" and im.size == (3, 2)
        px = np.asarray(im)
    assert px[0, 0].tolist() == [118, 188, 255]
    assert px[1, 2].tolist() == [255, 10, 0]
    assert px[1, 0].tolist() == [0, 0, 0]


def test_pad_even():
    img = np.arange(3 * 5 * 3, dtype=np.uint8).reshape(3, 5, 3)
    padded = output.pad_even(img)
    assert padded.shape == (4, 6, 3)
    np.testing.assert_array_equal(padded[:3, :5], img)
    np.testing.assert_array_equal(padded[3, :5], img[2])
    np.testing.assert_array_equal(padded[:3, 5], img[:, 4])
    even = np.zeros((4, 6, 3), dtype=np.uint8)
    assert output.pad_even(even) is even


@pytest.mark.parametrize("size", [(16, 8), (15, 9)])
def test_mp4_written_with_even_size(tmp_path, size):
    import imageio_ffmpeg

    w, h = size
    path = tmp_path / "anim.mp4"
    with output.Mp4Writer(path, w, h, fps=24.0) as mp4:
        for k in range(5):
            mp4.append(np.full((h, w, 3), 40 * k, dtype=np.uint8))
    assert path.is_file() and path.stat().st_size > 0
    assert [p.name for p in tmp_path.iterdir()] == ["anim.mp4"]
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    assert tuple(meta["size"]) == (w + w % 2, h + h % 2)
    assert meta["codec"] == "h264" and abs(meta["fps"] - 24.0) < 1e-6
    assert sum(1 for _ in reader) == 5


def test_mp4_failure_leaves_no_file(tmp_path):
    path = tmp_path / "anim.mp4"
    with pytest.raises(RuntimeError):
        with output.Mp4Writer(path, 8, 8, fps=30.0) as mp4:
            mp4.append(np.zeros((8, 8, 3), dtype=np.uint8))
            raise RuntimeError("render failed")
    assert list(tmp_path.iterdir()) == []


def test_atomic_path_replaces_only_on_success(tmp_path):
    path = tmp_path / "data.json"
    output.write_json(path, {"a": 1})
    with pytest.raises(RuntimeError):
        with output.atomic_path(path) as tmp:
            assert tmp.parent == tmp_path and tmp.suffix == ".json" and tmp != path
            tmp.write_text("half")
            raise RuntimeError
    assert json.loads(path.read_text()) == {"a": 1}
    assert [p.name for p in tmp_path.iterdir()] == ["data.json"]


def test_json_refuses_nan(tmp_path):
    with pytest.raises(ValueError):
        output.write_json(tmp_path / "x.json", {"x": float("nan")})
    assert list(tmp_path.iterdir()) == []


def test_staged_directory_commit_replaces_old(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "render.json").write_text("{}")
    (out / "stale.png").write_text("old")
    with output.StagedDirectory(out) as stage:
        assert stage.path.parent == tmp_path and stage.path.name.startswith(".out.staging-")
        (stage.path / "render.json").write_text('{"new": true}')
        assert (out / "stale.png").exists()  # old folder untouched until commit
        stage.commit()
    assert sorted(p.name for p in out.iterdir()) == ["render.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no staging or old folder left


def test_staged_directory_failure_keeps_old(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "render.json").write_text("old")
    with pytest.raises(RuntimeError):
        with output.StagedDirectory(out) as stage:
            (stage.path / "render.json").write_text("new")
            raise RuntimeError
    assert (out / "render.json").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_staged_directory_creates_parents(tmp_path):
    out = tmp_path / "a" / "b" / "out"
    with output.StagedDirectory(out) as stage:
        (stage.path / "render.json").write_text("{}")
        stage.commit()
    assert (out / "render.json").is_file()


def test_check_output_folder(tmp_path):
    assert output.check_output_folder(tmp_path / "absent") == tmp_path / "absent"
    empty = tmp_path / "empty"
    empty.mkdir()
    output.check_output_folder(empty)
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("x")
    with pytest.raises(output.OutputFolderError):
        output.check_output_folder(other)
    (tmp_path / "file").write_text("x")
    with pytest.raises(output.OutputFolderError):
        output.check_output_folder(tmp_path / "file")


def test_frame_name():
    assert output.frame_name(7, "exr") == "0007.exr"
    assert output.frame_name(1234, "png") == "1234.png"
    assert output.frame_name(12345, "png") == "12345.png"
