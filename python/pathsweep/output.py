"""Writers for the render outputs: EXR, PNG, MP4, JSON, and the staged output folder.

Every file is written under a temporary name in its destination folder and renamed into place,
so a reader never sees a half-written file. The whole output folder is built in a hidden sibling
folder and swapped in by :class:`StagedDirectory` only when everything succeeded: a failed render
leaves no partial output and keeps the previous folder.

Images are numpy arrays (H, W, 3), row 0 at the top, linear RGB.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np

# ---------------------------------------------------------------------------------------------
# Atomic files


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; rename it onto ``path`` if the block succeeds.

    The temporary name keeps the suffix, since some writers (ffmpeg) pick the format from it.
    """
    path = Path(path)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}", dir=path.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def write_json(path: str | os.PathLike, data: object) -> None:
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8") as f:
            json.dump(data, f, indent=2, allow_nan=False)
            f.write("\n")


# ---------------------------------------------------------------------------------------------
# Images


def _check_image(image: np.ndarray) -> np.ndarray:
    image = np.asarray(image)
    if image.ndim != 3 or image.shape[2] != 3:
        raise ValueError(f"expected an image of shape (H, W, 3), got {image.shape}")
    return image


def write_exr(path: str | os.PathLike, image: np.ndarray) -> None:
    """Write linear RGB as a scanline EXR: channels R, G, B as float32, ZIP compressed."""
    import OpenEXR

    image = _check_image(image).astype(np.float32, copy=False)
    channels = {name: np.ascontiguousarray(image[:, :, i]) for i, name in enumerate("RGB")}
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with atomic_path(path) as tmp:
        with OpenEXR.File(header, channels) as f:
            f.write(str(tmp))


def read_exr(path: str | os.PathLike) -> np.ndarray:
    """Read the R, G, B channels of an EXR as float32 (H, W, 3)."""
    import OpenEXR

    with OpenEXR.File(str(path), separate_channels=True) as f:
        channels = f.channels()
        missing = [c for c in "RGB" if c not in channels]
        if missing:
            raise ValueError(f"{path}: no channel(s) {', '.join(missing)} (has {sorted(channels)})")
        return np.stack([np.asarray(channels[c].pixels, dtype=np.float32) for c in "RGB"], axis=-1)


def srgb_encode(linear: np.ndarray) -> np.ndarray:
    """Linear RGB -> 8-bit sRGB (IEC 61966-2-1 transfer curve), clipped to [0, 1].

    NaN maps to 0 and +inf to 255, so a stray bad pixel cannot break the encoder.
    """
    x = np.nan_to_num(np.asarray(linear, dtype=np.float64), nan=0.0, posinf=1.0, neginf=0.0)
    x = np.clip(x, 0.0, 1.0)
    encoded = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1.0 / 2.4) - 0.055)
    return np.floor(encoded * 255.0 + 0.5).astype(np.uint8)


def write_png(path: str | os.PathLike, image: np.ndarray) -> None:
    """Write linear RGB as an sRGB-encoded 8-bit PNG."""
    write_png8(path, srgb_encode(_check_image(image)))


def write_png8(path: str | os.PathLike, rgb8: np.ndarray) -> None:
    """Write already encoded 8-bit RGB (H, W, 3) as a PNG."""
    from PIL import Image

    rgb8 = np.ascontiguousarray(_check_image(rgb8), dtype=np.uint8)
    with atomic_path(path) as tmp:
        Image.fromarray(rgb8).save(tmp, format="PNG")


def pad_even(rgb8: np.ndarray) -> np.ndarray:
    """Pad an (H, W, 3) image to even width and height by repeating the last row/column.

    yuv420p subsamples chroma by 2 in each direction, so H.264 needs even dimensions.
    """
    h, w = rgb8.shape[:2]
    if h % 2 == 0 and w % 2 == 0:
        return rgb8
    return np.pad(rgb8, ((0, h % 2), (0, w % 2), (0, 0)), mode="edge")


class Mp4Writer:
    """Streams 8-bit sRGB frames into an H.264 (libx264, yuv420p) MP4 via imageio-ffmpeg.

    Use as a context manager; the file appears under its name only after a clean close.
    """

    def __init__(self, path: str | os.PathLike, width: int, height: int, fps: float) -> None:
        self.path = Path(path)
        self.size = (width + width % 2, height + height % 2)
        self.fps = fps
        self._atomic = None
        self._gen = None
        self.frames = 0

    def __enter__(self) -> Mp4Writer:
        import imageio_ffmpeg

        self._atomic = atomic_path(self.path)
        tmp = self._atomic.__enter__()
        try:
            self._gen = imageio_ffmpeg.write_frames(
                str(tmp),
                self.size,
                pix_fmt_in="rgb24",
                pix_fmt_out="yuv420p",
                fps=self.fps,
                codec="libx264",
                macro_block_size=1,  # we pad to even sizes ourselves; never rescale
                ffmpeg_log_level="error",
                output_params=["-movflags", "+faststart"],
            )
            self._gen.send(None)
        except BaseException as exc:
            self._atomic.__exit__(type(exc), exc, exc.__traceback__)
            raise
        return self

    def append(self, rgb8: np.ndarray) -> None:
        frame = pad_even(rgb8)
        if frame.shape[1] != self.size[0] or frame.shape[0] != self.size[1]:
            raise ValueError(f"frame of size {frame.shape[1]}x{frame.shape[0]}, expected {self.size}")
        self._gen.send(np.ascontiguousarray(frame))
        self.frames += 1

    def __exit__(self, exc_type, exc, tb) -> bool:
        try:
            if exc_type is None:
                self._gen.close()
            else:
                with contextlib.suppress(Exception):
                    self._gen.close()
        except BaseException as close_exc:
            self._atomic.__exit__(type(close_exc), close_exc, close_exc.__traceback__)
            raise
        self._atomic.__exit__(exc_type, exc, tb)
        return False


def frame_name(frame: int, ext: str) -> str:
    """``NNNN.ext``: the absolute frame number, zero-padded to 4 digits."""
    return f"{frame:04d}.{ext}"


# ---------------------------------------------------------------------------------------------
# The output folder


class OutputFolderError(ValueError):
    """The requested output folder cannot be replaced (it is a file, or not a render output)."""


MARKER = "render.json"


def check_output_folder(out: str | os.PathLike) -> Path:
    """Check that ``out`` can be (re)written: absent, empty, or a previous pathsweep output.

    A folder with other content is refused rather than deleted, so a typo such as ``--out .``
    cannot wipe a working directory.
    """
    out = Path(out)
    if out.exists() or out.is_symlink():
        if out.is_symlink():
            raise OutputFolderError(f"{out} is a symbolic link; give the folder it points to")
        if not out.is_dir():
            raise OutputFolderError(f"{out} exists and is not a folder")
        if any(out.iterdir()) and not (out / MARKER).is_file():
            raise OutputFolderError(
                f"{out} is not empty and holds no {MARKER}; refusing to replace a folder that is not a render output"
            )
    return out


class StagedDirectory:
    """Build an output folder in a hidden sibling, then swap it in on :meth:`commit`.

    ``with StagedDirectory(out) as stage: ... write into stage.path ...; stage.commit()``.
    Leaving the block without commit (an exception) removes the staging folder and leaves
    ``out`` untouched.
    """

    def __init__(self, out: str | os.PathLike) -> None:
        self.out = check_output_folder(out)
        self.path: Path | None = None
        self.committed = False

    def __enter__(self) -> StagedDirectory:
        parent = self.out.absolute().parent
        parent.mkdir(parents=True, exist_ok=True)
        self.path = Path(tempfile.mkdtemp(prefix=f".{self.out.name}.staging-", dir=parent))
        return self

    def commit(self) -> None:
        assert self.path is not None
        check_output_folder(self.out)
        old = None
        if self.out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{self.out.name}.old-", dir=self.path.parent))
            os.replace(self.out, old / "previous")
        try:
            os.replace(self.path, self.out)
        except BaseException:
            if old is not None:
                os.replace(old / "previous", self.out)
                shutil.rmtree(old, ignore_errors=True)
            raise
        self.committed = True
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)

    def __exit__(self, exc_type, exc, tb) -> bool:
        if not self.committed and self.path is not None:
            shutil.rmtree(self.path, ignore_errors=True)
        return False


def finite_or_none(value: float) -> float | None:
    """JSON has no NaN/inf; record those as null."""
    return value if math.isfinite(value) else None
