"""Progress reporting: a tqdm bar on a terminal, nothing otherwise."""

from __future__ import annotations

import sys
from typing import TextIO


class Progress:
    """Counts frame-samples (one sample per pixel of one frame) done.

    ``total`` is None when the number of samples is not known ahead (a time budget without
    ``--spp``). The bar is shown only when ``stream`` is a terminal, unless ``enabled`` says
    otherwise.
    """

    def __init__(
        self, total: int | None, *, desc: str = "render", stream: TextIO | None = None, enabled: bool | None = None
    ) -> None:
        stream = stream if stream is not None else sys.stderr
        if enabled is None:
            enabled = _isatty(stream)
        self._bar = None
        if enabled:
            from tqdm import tqdm

            self._bar = tqdm(
                total=total, desc=desc, unit="spp", file=stream, dynamic_ncols=True, leave=True, smoothing=0.1
            )

    def update(self, n: int) -> None:
        if self._bar is not None:
            self._bar.update(n)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _isatty(stream: TextIO) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False
