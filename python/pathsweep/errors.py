"""Exceptions raised by the Python front end.

The compiled core reports bad scenes as ``ValueError("FILE: ELEMENT: message")``. The API wraps
those in :class:`SceneError` (still a ``ValueError``) so callers can tell a scene problem from a
bad argument, and the command line prints either as one line.
"""

from __future__ import annotations


class SceneError(ValueError):
    """A scene, camera or environment map could not be loaded or used.

    The message is already located: ``"FILE: ELEMENT: message"``.
    """


class CoreNotBuiltError(ImportError):
    """The compiled module ``pathsweep._core`` is missing (the package was not built)."""

    def __init__(self) -> None:
        super().__init__("the compiled core pathsweep._core is not built; install the package with `pip install .`")


def one_line(message: object) -> str:
    """Collapse a message onto one line: user errors are always printed as a single line."""
    text = " ".join(str(message).split())
    return text or "unknown error"
