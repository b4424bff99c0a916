"""Shared fixtures: the fake core, fake scene files, and a command-line runner."""

from __future__ import annotations

import importlib
import json
import os
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

try:  # the installed package (with the compiled core) wins; a bare checkout falls back to python/
    import pathsweep  # noqa: F401
except ImportError:
    sys.path.insert(0, str(REPO / "python"))
    import pathsweep  # noqa: F401

import fake_core as _fake_core_module  # noqa: E402


@pytest.fixture
def fake_core(monkeypatch):
    """Install tests/fake_core.py as ``pathsweep._core`` for the duration of a test."""
    _fake_core_module.reset()
    monkeypatch.setitem(sys.modules, "pathsweep._core", _fake_core_module)
    monkeypatch.setattr(pathsweep, "_core", _fake_core_module, raising=False)
    yield _fake_core_module
    _fake_core_module.reset()


@pytest.fixture
def real_core():
    """The compiled core. Skips when it is not built, except under CI, where it must be."""
    try:
        return importlib.import_module("pathsweep._core")
    except ImportError as exc:
        if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
            pytest.fail(f"pathsweep._core is not built (CI must build it): {exc}")
        pytest.skip("pathsweep._core is not built; run `pip install .`")


@pytest.fixture
def make_scene(tmp_path):
    """Write a fake scene description (see fake_core.py) and return its path."""

    def make(name: str = "scene.gltf", **desc) -> Path:
        path = tmp_path / name
        path.write_text(json.dumps(desc))
        return path

    return make


@dataclass
class CliResult:
    status: int
    out: str
    err: str

    @property
    def err_lines(self) -> list[str]:
        return self.err.splitlines()


@pytest.fixture
def run_cli(capsys):
    """Run ``pathsweep ARGS...`` in-process; returns status and captured stdout/stderr."""
    from pathsweep.cli import main

    def run(*args: object) -> CliResult:
        capsys.readouterr()
        status = main([str(a) for a in args])
        captured = capsys.readouterr()
        return CliResult(status, captured.out, captured.err)

    return run
