"""The pass loop (RenderJob) with a controlled clock, RenderSettings validation, and the Python API."""

from __future__ import annotations

import numpy as np
import pytest

import pathsweep
from pathsweep import RenderJob, RenderSettings, SceneError


class FakeClock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def costed(fake_core, clock, seconds_per_spp: float, overhead_s: float = 0.0) -> None:
    """Make each fake core call advance the clock by its cost."""
    fake_core.on_call = lambda call: setattr(clock, "now", clock.now + overhead_s + seconds_per_spp * call["spp_count"])


@pytest.fixture
def scene(fake_core, make_scene):
    return pathsweep.load_scene(make_scene(duration=1.0))


def test_frame_major_splits_samples_contiguously(fake_core, scene):
    settings = RenderSettings(resolution=(3, 2), spp=20)
    job = RenderJob(scene.native, [4, 2], settings, core=fake_core)
    results = list(job.run())
    assert [r.frame for r in results] == [4, 2]
    for r in results:
        calls = [(c["spp_start"], c["spp_count"]) for c in fake_core.calls if c["frame"] == r.frame]
        assert calls == [(0, 3), (3, 3), (6, 3), (9, 3), (12, 3), (15, 3), (18, 2)]
        np.testing.assert_allclose(r.image, fake_core.expected_image(r.frame, 3, 2, 20), rtol=1e-6)
        assert r.image.dtype == np.float32 and r.spp == 20 and r.samples == 3 * 2 * 20
    # Frames are finished one at a time: all calls of frame 4 come before those of frame 2.
    frames = [c["frame"] for c in fake_core.calls]
    assert frames == sorted(frames, reverse=True)


def test_budget_stops_before_the_deadline(fake_core, scene):
    clock = FakeClock()
    costed(fake_core, clock, seconds_per_spp=0.01)  # 3 frames: 0.03 s per spp of a pass
    settings = RenderSettings(resolution=(2, 2), spp=None, time_budget_s=10.0)
    job = RenderJob(scene.native, [0, 1, 2], settings, core=fake_core, clock=clock, deadline=110.0)
    results = list(job.run())
    assert job.stats.stopped_by == "time_budget"
    assert clock.now <= 110.0 + 1e-9
    spp = results[0].spp
    assert all(r.spp == spp for r in results)
    assert spp == sum(job.stats.pass_spp)
    assert spp * 0.03 > 10.0 - 0.03 - 1e-9  # stopped only when no further pass of 1 spp fitted
    assert job.stats.pass_spp[0] == 1
    # Passes grow at most geometrically and every pass covers every frame.
    done = 0
    for n in job.stats.pass_spp:
        assert n <= max(1, 2 * done)
        done += n
    assert len(fake_core.calls) == 3 * job.stats.passes


def test_budget_first_pass_always_runs(fake_core, scene):
    clock = FakeClock()
    costed(fake_core, clock, seconds_per_spp=1.0)
    settings = RenderSettings(resolution=(2, 2), spp=None, time_budget_s=1.0)
    job = RenderJob(scene.native, [0, 1], settings, core=fake_core, clock=clock, deadline=clock.now - 5)
    results = list(job.run())
    assert [r.spp for r in results] == [1, 1] and job.stats.stopped_by == "time_budget"


def test_budget_with_spp_target(fake_core, scene):
    clock = FakeClock()
    costed(fake_core, clock, seconds_per_spp=0.001)
    settings = RenderSettings(resolution=(2, 2), spp=37, time_budget_s=1000.0)
    job = RenderJob(scene.native, [0, 5], settings, core=fake_core, clock=clock)
    results = list(job.run())
    assert [r.spp for r in results] == [37, 37] and job.stats.stopped_by == "spp"
    for r in results:
        np.testing.assert_allclose(r.image, fake_core.expected_image(r.frame, 2, 2, 37), rtol=1e-6)


def test_any_split_gives_the_same_image(fake_core, scene):
    a = list(RenderJob(scene.native, [3], RenderSettings(resolution=(4, 4), spp=9), core=fake_core).run())[0]
    clock = FakeClock()
    costed(fake_core, clock, seconds_per_spp=0.001, overhead_s=0.01)
    b = list(
        RenderJob(
            scene.native,
            [3],
            RenderSettings(resolution=(4, 4), spp=9, time_budget_s=100.0),
            core=fake_core,
            clock=clock,
        ).run()
    )[0]
    np.testing.assert_array_equal(a.image, b.image)


def test_job_rejects_bad_frame_lists(fake_core, scene):
    settings = RenderSettings(resolution=(2, 2))
    for frames in ([], [-1], [1, 1]):
        with pytest.raises(ValueError, match="frames"):
            RenderJob(scene.native, frames, settings, core=fake_core)


@pytest.mark.parametrize(
    "kwargs,field",
    [
        (dict(spp=0), "spp"),
        (dict(spp=None), "spp"),
        (dict(spp=2.5), "spp"),
        (dict(max_depth=0), "max_depth"),
        (dict(fps=0.0), "fps"),
        (dict(fps=float("inf")), "fps"),
        (dict(shutter=1.01), "shutter"),
        (dict(shutter=-0.01), "shutter"),
        (dict(seed=-1), "seed"),
        (dict(seed=2**64), "seed"),
        (dict(threads=0), "threads"),
        (dict(time_budget_s=0.0), "time_budget_s"),
        (dict(method="bdpt"), "method"),
        (dict(resolution=(0, 4)), "resolution"),
        (dict(resolution=(4.0, 4)), "resolution"),
        (dict(resolution=(4,)), "resolution"),
        (dict(nee=1), "nee"),
    ],
)
def test_settings_validation(kwargs, field):
    kwargs = {"resolution": (4, 4), **kwargs}
    with pytest.raises(ValueError, match=f"^{field}: "):
        RenderSettings(**kwargs)


def test_settings_accept_numpy_ints():
    s = RenderSettings(resolution=(np.int64(4), np.int32(2)), spp=np.int64(3), seed=np.uint64(5))
    assert s.resolution == (4, 2) and type(s.resolution[0]) is int


# -- the Python API ---------------------------------------------------------------------------


def test_render_api(fake_core, make_scene):
    scene = pathsweep.load_scene(make_scene(duration=0.1, aspect=2.0))
    assert scene.duration == 0.1 and scene.aspect == 2.0
    images = pathsweep.render(scene, range(0, 4, 2), resolution=(5, 3), spp=4, seed=1, threads=1)
    assert images.shape == (2, 3, 5, 3) and images.dtype == np.float32
    np.testing.assert_allclose(images[1], fake_core.expected_image(2, 5, 3, 4), rtol=1e-6)
    assert fake_core.calls[0]["threads"] == 1 and fake_core.calls[0]["seed"] == 1

    assert pathsweep.render(scene, 3, resolution=(2, 2), spp=1).shape == (1, 2, 2, 3)
    assert pathsweep.render(scene, "1:3", resolution=(2, 2), spp=1).shape == (2, 2, 2, 3)
    default = pathsweep.render(scene, spp=1)  # whole animation at 256 wide, aspect 2
    assert default.shape == (4, 128, 256, 3)


def test_load_scene_errors_and_environment(fake_core, make_scene, tmp_path):
    with pytest.raises(SceneError, match="no such file"):
        pathsweep.load_scene(tmp_path / "nope.gltf")
    with pytest.raises(SceneError, match="mesh 'M': bad"):
        pathsweep.load_scene(make_scene("b.gltf", error="mesh 'M': bad"))
    assert issubclass(SceneError, ValueError)

    path = make_scene()
    assert pathsweep.load_scene(path, environment=(1, 2, 3)).native.environment == ("constant", (1.0, 2.0, 3.0))
    assert pathsweep.load_scene(path, environment="0,0.5,1").native.environment == ("constant", (0.0, 0.5, 1.0))
    hdr = tmp_path / "sky.hdr"
    hdr.write_bytes(b"#?RADIANCE\n")
    assert pathsweep.load_scene(path, environment=hdr, environment_rotation=45).native.environment == (
        "map",
        str(hdr),
        45.0,
    )
    bad = tmp_path / "bad.hdr"
    bad.write_bytes(b"junk")
    with pytest.raises(SceneError, match="bad.hdr"):
        pathsweep.load_scene(path, environment=bad)
    for env in ((1, 2), (1, -1, 0), "missing.hdr"):
        with pytest.raises(ValueError, match="environment"):
            pathsweep.load_scene(path, environment=env)
    with pytest.raises(TypeError):
        pathsweep.render("not a scene", 0)
