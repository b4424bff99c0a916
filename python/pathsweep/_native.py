"""Access to the compiled module ``pathsweep._core``.

Everything in the package goes through :func:`core` instead of importing ``_core`` at import
time, so ``import pathsweep`` works without the Rust build (``--help``, docs, tests with a
stand-in module placed in ``sys.modules``).
"""

from __future__ import annotations

import importlib
from types import ModuleType

from .errors import CoreNotBuiltError


def core() -> ModuleType:
    """Return the compiled core module, or raise :class:`CoreNotBuiltError`."""
    try:
        return importlib.import_module("pathsweep._core")
    except ModuleNotFoundError as exc:
        if exc.name not in ("pathsweep._core", "pathsweep"):
            raise
        raise CoreNotBuiltError() from None
