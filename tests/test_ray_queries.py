"""Ray queries in bulk (pathsweep.trace_rays / occluded) against geometry with known answers."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import pathsweep

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "scenes"))
import gltf_writer as gw  # noqa: E402

RNG = np.random.default_rng(5)


@pytest.fixture
def two_quads(tmp_path, real_core) -> pathsweep.Scene:
    """A fixed 2 x 2 quad in the plane z = 0 and a 1 x 1 quad that moves from z = 1 (t = 0 s) to
    z = 3 (t = 1 s) above x, y in [2, 3]."""
    doc = gw.Document("two quads", "test_ray_queries")
    white = gw.diffuse("white", (0.5, 0.5, 0.5))
    doc.static("fixed", gw.quad((0, 0, 0), (1, 0, 0), (0, 1, 0)), white)
    key = doc.geometry("small", gw.quad((0, 0, 0), (0.5, 0, 0), (0, 0.5, 0)))
    doc.instance(
        "moving", key, white, translation_track=gw.Track(times=(0.0, 1.0), values=((2.5, 2.5, 1.0), (2.5, 2.5, 3.0)))
    )
    doc.camera("camera", 0.8, translation=(0, 0, 5), rotation=(0, 0, 0, 1))
    path = tmp_path / "two_quads.gltf"
    doc.write(path)
    return pathsweep.load_scene(path)


def test_closest_hits_have_the_known_distances(two_quads):
    n = 20000
    xy = RNG.uniform(-1.5, 3.5, (n, 2)).astype(np.float32)
    origins = np.column_stack([xy, np.full(n, 4.0, np.float32)])
    # Directions of length 2 straight down: t is in units of the direction.
    directions = np.tile(np.array([0, 0, -2], np.float32), (n, 1))
    on_fixed = (np.abs(xy) <= 1).all(axis=1)
    on_moving = (np.abs(xy - 2.5) <= 0.5).all(axis=1)
    for time, z_moving in [(0.0, 1.0), (0.5, 2.0), (1.0, 3.0)]:
        hits = pathsweep.trace_rays(two_quads, origins, directions, time=time, threads=2)
        # Away from the edges, where float rounding decides.
        inside = ((np.abs(xy) < 0.999).all(axis=1)) | ((np.abs(xy - 2.5) < 0.499).all(axis=1))
        edge_free = inside | ~((np.abs(xy) <= 1.001).all(axis=1) | (np.abs(xy - 2.5) <= 0.501).all(axis=1))
        want_t = np.where(on_fixed, 2.0, np.where(on_moving, (4.0 - z_moving) / 2.0, np.inf))
        np.testing.assert_allclose(hits.t[edge_free], want_t[edge_free], rtol=1e-5)
        want_instance = np.where(on_fixed, 0, np.where(on_moving, 1, -1))
        assert (hits.instance[edge_free] == want_instance[edge_free]).all()
        # A quad's two triangles split it along its diagonal from (-, -) to (+, +).
        below = xy[:, 1] - np.where(on_fixed, 0.0, 2.5) < xy[:, 0] - np.where(on_fixed, 0.0, 2.5)
        hit = hits.instance >= 0
        sure = edge_free & hit & (np.abs((xy[:, 1] - xy[:, 0])) > 1e-3)
        assert (hits.primitive[sure] == np.where(below[sure], 0, 1)).all()
        assert (hits.primitive[~hit] == -1).all()
        assert on_fixed.sum() > 1000 and on_moving.sum() > 300


def test_occlusion_is_the_open_segment(two_quads):
    n = 5000
    xy = RNG.uniform(-0.9, 0.9, (n, 2)).astype(np.float32)
    origins = np.column_stack([xy, np.full(n, 2.0, np.float32)])
    directions = np.tile(np.array([0, 0, -1], np.float32), (n, 1))
    t_max = RNG.uniform(1.0, 3.0, n).astype(np.float32)
    blocked = pathsweep.occluded(two_quads, origins, directions, t_max=t_max)
    assert blocked.dtype == bool
    clear = np.abs(t_max - 2.0) > 1e-4
    assert (blocked[clear] == (t_max[clear] > 2.0)).all()
    # One t_max for all; the moving quad is elsewhere at every time.
    assert pathsweep.occluded(two_quads, origins, directions, t_max=2.5, time=0.7).all()
    assert not pathsweep.occluded(two_quads, origins, directions, t_max=1.5).any()


def test_queries_agree_with_a_renderer_s_view_of_the_sample_scene(real_core):
    """Rays from the camera's side into the Cornell box: every one hits (the box is closed but
    for its front), and the same rays give the same answers on one thread and on two."""
    scene = pathsweep.load_scene(Path(__file__).resolve().parent.parent / "scenes" / "cornell_static.gltf")
    n = 10000
    # They all enter the box through its open front (|x|, |y| < 0.9 at z = 1).
    origins = np.column_stack([RNG.uniform(-0.5, 0.5, (n, 2)), np.full(n, 3.0)]).astype(np.float32)
    directions = np.column_stack([RNG.uniform(-0.2, 0.2, (n, 2)), -np.ones(n)]).astype(np.float32)
    one = pathsweep.trace_rays(scene, origins, directions, threads=1)
    two = pathsweep.trace_rays(scene, origins, directions, threads=2)
    for a, b in zip(one, two, strict=True):
        np.testing.assert_array_equal(a, b)
    assert np.isfinite(one.t).all() and (one.t > 2.0).all() and (one.t < 6.0).all()
    # Whatever is hit first blocks the segment up to just past it, and nothing blocks short of it.
    assert pathsweep.occluded(scene, origins, directions, t_max=one.t * 1.001).all()
    assert not pathsweep.occluded(scene, origins, directions, t_max=one.t * 0.999).any()


def test_bad_ray_arrays_are_refused(two_quads):
    with pytest.raises(ValueError, match="expected two"):
        pathsweep.trace_rays(two_quads, np.zeros((4, 3)), np.zeros((5, 3)))
    with pytest.raises(ValueError, match="expected two"):
        pathsweep.occluded(two_quads, np.zeros((4, 2)), np.zeros((4, 2)))
    with pytest.raises(ValueError, match="t_max: expected one value or one per ray"):
        pathsweep.occluded(two_quads, np.zeros((4, 3)), np.zeros((4, 3)), t_max=[1.0, 2.0])
    with pytest.raises(ValueError, match="threads"):
        pathsweep.trace_rays(two_quads, np.zeros((4, 3)), np.zeros((4, 3)), threads=0)
