"""EXR output for the scripts, on the ``OpenEXR`` Python package: RGB float32 images, row 0 at the top.

To read an EXR, use ``pathsweep.output.read_exr``.
"""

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
