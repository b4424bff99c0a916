"""Agreement with Mitsuba 3 on the static Cornell box (reference made by scripts/make_reference.py).

Our image is rendered in independent passes so that its own variance of the mean is measured; the
test then compares per-channel means (within 0.5 %), 8×8-pixel blocks by a z-test with the
reference's variance added, and our 64 spp noise with Mitsuba's (next-event estimation + MIS).
CI renders 1024 spp; the slow variant renders 8192.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from pathsweep.output import read_exr

ROOT = Path(__file__).resolve().parent.parent
REF = ROOT / "references" / "cornell_static_64"
SCENE = ROOT / "scenes" / "cornell_static.gltf"

pytestmark = pytest.mark.core


def _core():
    from pathsweep._native import core

    return core()


def render_passes(spp: int, passes: int, seed: int = 1):
    """Per-pass mean images (passes, H, W, 3): independent estimates, since samples are addressed."""
    core = _core()
    scene = core.Scene.load(str(SCENE), None)
    per = spp // passes
    out = []
    for k in range(passes):
        sums, _ = core.render_frame(scene, 0, 64, 64, k * per, per, 30.0, 0.0, 8, seed, True, 0)
        out.append(np.asarray(sums) / per)
    return np.stack(out)


@pytest.fixture(scope="module")
def reference():
    return read_exr(REF / "mean.exr").astype(np.float64), read_exr(REF / "variance.exr").astype(np.float64)


def _blocks(img, b=8):
    h, w, c = img.shape
    return img.reshape(h // b, b, w // b, b, c).mean(axis=(1, 3))


def check_agreement(spp: int, reference):
    ref_mean, ref_var = reference
    passes = render_passes(spp, 16)
    ours = passes.mean(axis=0)
    our_var = passes.var(axis=0, ddof=1) / passes.shape[0]

    # Per-channel means of the whole image within 0.5 %.
    for c, name in enumerate("RGB"):
        rel = ours[..., c].mean() / ref_mean[..., c].mean() - 1.0
        assert abs(rel) < 0.005, f"channel {name}: mean differs by {100 * rel:.3f} %"

    # 8×8 blocks: z-test with both variances (block mean of independent pixels).
    n_pix = 64
    z = (_blocks(ours) - _blocks(ref_mean)) / np.sqrt((_blocks(our_var) + _blocks(ref_var)) / n_pix + 1e-12)
    # Bonferroni over 64 blocks × 3 channels at a family-wise 1 %: |z| < 4.06.
    live = _blocks(ref_mean) > 1e-4
    worst = np.abs(z[live]).max()
    assert worst < 4.06, f"a block disagrees with Mitsuba: max |z| = {worst:.2f}"
    return ours


def test_agrees_with_mitsuba(reference):
    check_agreement(1024, reference)


@pytest.mark.slow
def test_agrees_with_mitsuba_tightly(reference):
    check_agreement(8192, reference)


def test_noise_close_to_mitsuba_at_64spp(reference):
    """Per-pixel variance of a 64 spp estimate, over pixels not touching the light, vs Mitsuba's."""
    ref_mean, _ = reference
    noise = json.loads((REF / "noise_64spp.json").read_text())
    passes = render_passes(64 * 16, 16, seed=7)  # 16 independent 64 spp images
    var = passes.var(axis=0, ddof=1)
    dim = (ref_mean < 1.0).all(axis=-1)
    for c, name in enumerate("RGB"):
        ours = var[..., c][dim].mean()
        theirs = noise["dim_pixels"]["mean_pixel_variance"][name]
        ratio = ours / theirs
        # 16 renders give the variance estimate about ±35 % per pixel, far less over 4000 pixels.
        assert 0.8 < ratio < 1.25, f"channel {name}: our 64 spp variance is {ratio:.2f}× Mitsuba's"
        assert math.isfinite(ratio)
