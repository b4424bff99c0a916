"""Small EXR helpers on the ``OpenEXR`` Python package: RGB float32 images, row 0 at the top."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import OpenEXR


def write_rgb(path: str | Path, image: np.ndarray) -> None:
    """Write an (H, W, 3) image as a scanline EXR with float32 channels R, G, B (ZIP compressed)."""
    image = np.asarray(image)
    if image.ndim != 3 or image.shape[2] != 3:
        raise ValueError(f"expected an (H, W, 3) image, got shape {image.shape}")
    channels = {name: np.ascontiguousarray(image[:, :, i], dtype=np.float32) for i, name in enumerate("RGB")}
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    with OpenEXR.File(header, channels) as f:
        f.write(str(path))


def read_rgb(path: str | Path) -> np.ndarray:
    """Read the R, G, B channels of an EXR as an (H, W, 3) float32 array."""
    with OpenEXR.File(str(path), separate_channels=True) as f:
        channels = f.channels()
        missing = [c for c in "RGB" if c not in channels]
        if missing:
            raise ValueError(f"{path}: no channel(s) {', '.join(missing)} (has {sorted(channels)})")
        return np.stack([np.asarray(channels[c].pixels, dtype=np.float32) for c in "RGB"], axis=-1)
