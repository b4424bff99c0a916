"""Agreement with Mitsuba 3, feature by feature: the scenes of scenes/features.py.

Each reference in references/features/NAME/ is a Mitsuba render of scenes/features/NAME.gltf made
by ``scripts/make_reference.py --gltf`` through ``scripts/mitsuba_gltf.py`` (which maps only what
Mitsuba computes the same way); its meta.json says at which frame, resolution, depth and with
which environment. Our image is rendered in 16 independent passes, so that its own variance is
measured, and compared with the reference:

* each channel's image mean within 4 standard errors (both images' errors) and within 1 %;
* 8x8-pixel blocks by a z-test with both variances, at a family-wise level of 1 % over all
  blocks and channels (Bonferroni);
* the noise: a sample's standard deviation, in the median over blocks, at most 1.07x Mitsuba's.

Where the two renderers follow different conventions that make a known, small systematic
difference, the z-test adds that much relative error to the variance (``SYSTEMATIC``); a real
error (a missing cosine, a wrong pdf, a mirrored map, a texture upside down) is many times larger.
CI renders 1024 spp; the slow variant 8192.
"""

from __future__ import annotations

import hashlib
import json
import math
import statistics
import sys
from pathlib import Path

import numpy as np
import pytest

from pathsweep.framespec import ConstantEnvironment, Environment, parse_environment
from pathsweep.output import read_exr

ROOT = Path(__file__).resolve().parent.parent
REFERENCES = ROOT / "references" / "features"
FEATURES = sorted(p.name for p in REFERENCES.iterdir() if (p / "meta.json").exists()) if REFERENCES.exists() else []
PASSES = 16

#: Known relative differences between the two renderers' conventions, added to the z-test's error.
SYSTEMATIC = {
    # Mitsuba's envmap places its first and last rows at the poles, pathsweep (as Blender) at the
    # texel centres: the rows of the smooth test map sit (v - 1/2) rows apart, which changes the
    # noise-free sky by up to 0.2 % (with Mitsuba's rows pathsweep agrees within noise, measured).
    "envmap": 0.003,
}

pytestmark = pytest.mark.core


def _core():
    from pathsweep._native import core

    return core()


def _features():
    """scenes/features.py, the generator of the feature scenes (not a package)."""
    sys.path.insert(0, str(ROOT / "scenes"))
    import features

    return features


def _environment(meta: dict, tmp_path: Path) -> Environment | None:
    """The environment the reference used, read as pathsweep's --environment reads it."""
    spec = meta.get("environment")
    if spec is None:
        return None
    if "," in spec:
        return parse_environment(spec)
    path = ROOT / spec
    if not path.exists():  # the map is generated, not committed
        path = tmp_path / path.name
        _features().sky_exr(path)
    return parse_environment(str(path))


def render_passes(name: str, spp: int, tmp_path: Path, seed: int = 1) -> tuple[np.ndarray, dict]:
    meta = json.loads((REFERENCES / name / "meta.json").read_text())
    core = _core()
    scene = core.Scene.load(str(ROOT / meta["scene_file"]), None)
    env = _environment(meta, tmp_path)
    if isinstance(env, ConstantEnvironment):
        scene.set_environment_constant(*env.rgb)
    elif env is not None:
        scene.set_environment_map(str(env.path), float(meta.get("environment_rotation_deg", 0.0)))
    width, height = meta["resolution"]
    per = spp // PASSES
    out = []
    for k in range(PASSES):
        sums, _ = core.render_frame(
            scene, meta["frame"], width, height, k * per, per, meta["fps"], 0.0, meta["max_depth"], seed, True, 0
        )
        out.append(np.asarray(sums) / per)
    return np.stack(out), meta


def _blocks(img: np.ndarray, b: int = 8) -> np.ndarray:
    h, w, c = img.shape
    return img.reshape(h // b, b, w // b, b, c).mean(axis=(1, 3))


def check_feature(name: str, spp: int, tmp_path: Path) -> None:
    passes, meta = render_passes(name, spp, tmp_path)
    channel_var = passes.reshape(PASSES, -1, 3).mean(axis=1).var(axis=0, ddof=1) / PASSES
    our_var = passes.var(axis=0, ddof=1) / PASSES
    assert_agrees(name, passes.mean(axis=0), our_var, channel_var)
    assert_noise_close(name, our_var * spp, meta)


#: The noise (a sample's standard deviation) may exceed Mitsuba's by this factor, in the median
#: over 8x8-pixel blocks. Measured at 1024 spp: 0.81 (glass) to 1.03 (emissive_texture), varying by
#: up to 0.035 with the seed; the environment weighed as pbrt weighs it (4 pi L pi r^2, which
#: starved the studio's own light) gave 1.09 in `metal`.
NOISE_LIMIT = 1.07


def assert_noise_close(name: str, our_sample_var: np.ndarray, meta: dict) -> None:
    """Next-event estimation and MIS as good as Mitsuba's: our per-sample variance against theirs."""
    ref_sample_var = read_exr(REFERENCES / name / "variance.exr").astype(np.float64) * meta["spp"]
    ours, theirs = _blocks(our_sample_var).mean(axis=-1), _blocks(ref_sample_var).mean(axis=-1)
    live = theirs > 1e-8  # blocks where Mitsuba has noise at all (not only a noise-free sky)
    ratio = float(np.median(np.sqrt(ours[live] / theirs[live])))
    assert ratio < NOISE_LIMIT, f"{name}: noise {ratio:.3f}x Mitsuba's at the same sample count (limit {NOISE_LIMIT})"


def assert_agrees(name: str, ours: np.ndarray, our_var: np.ndarray, our_channel_var: np.ndarray) -> None:
    """Our mean image (and the variance of each pixel's and each channel's mean) against the reference."""
    ref_mean = read_exr(REFERENCES / name / "mean.exr").astype(np.float64)
    ref_var = read_exr(REFERENCES / name / "variance.exr").astype(np.float64)
    assert ours.shape == ref_mean.shape, f"{name}: {ours.shape} vs the reference's {ref_mean.shape}"

    pixels = ours.shape[0] * ours.shape[1]
    for c, channel in enumerate("RGB"):
        a, b = ours[..., c].mean(), ref_mean[..., c].mean()
        se = math.sqrt(our_channel_var[c] + ref_var[..., c].sum() / pixels**2)
        assert abs(a - b) < 4.0 * se + SYSTEMATIC.get(name, 0.0) * b, (
            f"{name}, channel {channel}: mean {a:.5f} vs Mitsuba's {b:.5f} ({(a - b) / se:+.1f} standard errors)"
        )
        assert abs(a / b - 1.0) < 0.01, f"{name}, channel {channel}: mean differs by {100 * (a / b - 1):.2f} %"

    n = 64  # pixels per block
    blocks_ref = _blocks(ref_mean)
    error = (_blocks(our_var) + _blocks(ref_var)) / n + (SYSTEMATIC.get(name, 0.0) * blocks_ref) ** 2
    z = (_blocks(ours) - blocks_ref) / np.sqrt(error + 1e-14)
    live = blocks_ref > 1e-4
    limit = statistics.NormalDist().inv_cdf(1.0 - 0.01 / (2 * live.sum()))
    worst = np.unravel_index(np.argmax(np.where(live, np.abs(z), 0.0)), z.shape)
    assert abs(z[worst]) < limit, (
        f"{name}: block (row {worst[0]}, column {worst[1]}) channel {'RGB'[worst[2]]} disagrees with Mitsuba: "
        f"z = {z[worst]:+.2f} (limit {limit:.2f}); ours {_blocks(ours)[worst]:.5f}, Mitsuba's {blocks_ref[worst]:.5f}"
    )


@pytest.mark.parametrize("name", FEATURES)
def test_feature_agrees_with_mitsuba(name, tmp_path):
    check_feature(name, 1024, tmp_path)


@pytest.mark.slow
@pytest.mark.parametrize("name", FEATURES)
def test_feature_agrees_with_mitsuba_tightly(name, tmp_path):
    check_feature(name, 8192, tmp_path)


def test_every_feature_scene_has_a_reference():
    """A scene added to scenes/features.py without a reference would silently go untested."""
    scenes = sorted(p.stem for p in (ROOT / "scenes" / "features").glob("*.gltf"))
    assert scenes and scenes == FEATURES, f"scenes {scenes}, references {FEATURES}"


def test_generator_reproduces_the_feature_scenes(tmp_path):
    """The references are of the committed files: scenes/features.py must still write them."""
    _features().main(["--out-dir", str(tmp_path)])
    for path in sorted((ROOT / "scenes" / "features").glob("*.gltf")):
        assert (tmp_path / path.name).read_bytes() == path.read_bytes(), (
            f"scenes/features.py no longer writes {path.name}: regenerate it and its reference"
        )
    for name in FEATURES:
        meta = json.loads((REFERENCES / name / "meta.json").read_text())
        scene = ROOT / meta["scene_file"]
        assert meta["scene_file_sha256"] == hashlib.sha256(scene.read_bytes()).hexdigest(), (
            f"references/features/{name} was made from another {meta['scene_file']}"
        )


@pytest.mark.parametrize("name", ["punctual", "envmap"])
def test_command_line_reference_agrees_with_mitsuba(name, run_cli, tmp_path):
    """End to end through the flags a user gives: --frames, --fps, --resolution, --environment(-rotation)."""
    meta = json.loads((REFERENCES / name / "meta.json").read_text())
    width, height = meta["resolution"]
    frame = meta["frame"]
    args = [
        "reference", ROOT / meta["scene_file"], "--out", tmp_path / "run", "--frames", f"{frame}:{frame + 1}",
        "--fps", meta["fps"], "--resolution", f"{width}x{height}", "--spp", 1024, "--passes", PASSES,
        "--max-depth", meta["max_depth"],
    ]  # fmt: skip
    env = _environment(meta, tmp_path)
    if env is not None:
        args += ["--environment", ",".join(map(str, env.rgb)) if isinstance(env, ConstantEnvironment) else env.path]
        args += ["--environment-rotation", meta.get("environment_rotation_deg", 0.0)]
    result = run_cli(*args)
    assert result.status == 0, result.err
    ours = read_exr(tmp_path / "run" / "frames" / f"{frame:04d}.exr").astype(np.float64)
    our_var = read_exr(tmp_path / "run" / "variance" / f"{frame:04d}.exr").astype(np.float64)
    assert_agrees(name, ours, our_var, our_var.reshape(-1, 3).sum(axis=0) / (width * height) ** 2)
