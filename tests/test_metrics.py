"""The metrics of ``pathsweep compare`` (pathsweep.metrics) on synthetic arrays."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pathsweep import metrics

EPS = metrics.EPS


def smooth_sequence(frames: int = 5, size: int = 16) -> list[np.ndarray]:
    """A moving gradient in [0.1, 0.9]: a reference that changes from frame to frame."""
    y, x = np.mgrid[0:size, 0:size] / (size - 1)
    seq = []
    for k in range(frames):
        base = 0.5 + 0.4 * np.sin(2.0 * x + 1.5 * y + 0.3 * k)
        seq.append(np.stack([base, 0.8 * base + 0.1, 1.0 - base], axis=-1))
    return seq


def triples(candidate, reference, numbers=None):
    numbers = numbers if numbers is not None else range(len(reference))
    return list(zip(numbers, candidate, reference, strict=True))


def test_identical_sequences_give_zero_everything():
    ref = smooth_sequence(frames=3)
    result = metrics.sequence_metrics(triples([f.copy() for f in ref], ref))
    for name in metrics.METRICS:
        assert result[name] == 0.0, name
    assert [f["frame"] for f in result["frames"]] == [0, 1, 2]
    for f in result["frames"][:-1]:
        assert all(f[name] == 0.0 for name in metrics.METRICS)
    assert result["frames"][-1]["flicker"] is None and result["frames"][-1]["flicker_flip"] is None


def test_constant_offset_gives_zero_flicker_but_nonzero_error():
    ref = smooth_sequence(frames=3)
    offset = np.zeros_like(ref[0])
    offset[..., 0] = 0.05
    offset[4:8, 4:8, :] = 0.2  # an offset image, the same in every frame
    cand = [f + offset for f in ref]
    result = metrics.sequence_metrics(triples(cand, ref))
    assert result["flicker"] == pytest.approx(0.0, abs=1e-25)
    assert result["mse"] == pytest.approx(float(np.mean(offset**2)), rel=1e-9)
    assert result["relmse"] == pytest.approx(np.mean([np.mean(offset**2 / (r * r + EPS)) for r in ref]), rel=1e-9)
    assert result["relmse"] > 0 and result["flip"] > 0
    for k in range(2):
        assert metrics.flicker(cand[k], cand[k + 1], ref[k], ref[k + 1]) == pytest.approx(0.0, abs=1e-25)


def test_static_scene_with_static_offset_has_no_perceptual_flicker():
    ref = smooth_sequence(frames=1)[0]
    cand = ref + 0.1
    assert metrics.flicker_flip(cand, cand, ref, ref) == 0.0
    assert metrics.flicker(cand, cand, ref, ref) == 0.0


def noisy_flicker(sigma: float, ref: list[np.ndarray], seed: int = 1234) -> tuple[float, float, float]:
    """flicker of ref + independent noise: (observed, expected from the formula, standard error)."""
    rng = np.random.default_rng(seed)
    noise = [rng.normal(0.0, sigma, f.shape) for f in ref]
    cand = [f + n for f, n in zip(ref, noise, strict=True)]
    result = metrics.sequence_metrics(triples(cand, ref), with_flip=False)
    expected = np.mean(
        [metrics.expected_flicker_independent(sigma**2, a, b) for a, b in zip(ref, ref[1:], strict=False)]
    )
    # Standard error of the mean of the per-element terms. Adjacent pairs share a frame (their terms
    # correlate with rho = 1/4), which inflates the variance of the mean by 1 + 2 rho = 1.5 at most.
    terms = np.concatenate(
        [
            (((c1 - c0) - (r1 - r0)) ** 2 / (r0 * r0 + r1 * r1 + EPS)).ravel()
            for c0, c1, r0, r1 in zip(cand, cand[1:], ref, ref[1:], strict=False)
        ]
    )
    stderr = float(np.std(terms) / math.sqrt(terms.size) * math.sqrt(1.5))
    return result["flicker"], expected, stderr


def test_independent_noise_flicker_grows_with_sigma_and_matches_formula():
    ref = smooth_sequence(frames=6, size=24)
    sigmas = [0.005, 0.01, 0.02, 0.05, 0.1]
    observed = []
    for i, sigma in enumerate(sigmas):
        value, expected, stderr = noisy_flicker(sigma, ref, seed=1234 + i)  # fresh noise for each sigma
        assert abs(value - expected) < 4.0 * stderr, (sigma, value, expected, stderr)
        assert value == pytest.approx(expected, rel=0.1)
        observed.append(value)
    assert all(a < b for a, b in zip(observed, observed[1:], strict=False)), observed


def test_independent_noise_on_a_static_scene_gives_the_closed_form():
    r = np.full((32, 32, 3), 0.3)
    sigma = 0.02
    value, _, stderr = noisy_flicker(sigma, [r] * 8, seed=7)
    closed = 2 * sigma**2 / (2 * 0.3**2 + EPS)
    assert abs(value - closed) < 4.0 * stderr
    # For bright pixels independent noise gives flicker close to relmse.
    assert closed == pytest.approx(sigma**2 / (0.3**2 + EPS), rel=0.06)


def test_flip_of_identical_images_is_zero():
    rng = np.random.default_rng(0)
    image = rng.random((12, 10, 3)) * 2.0  # values above 1 are clipped before FLIP
    assert metrics.flip(image, image.copy()) == 0.0
    assert metrics.flip(np.zeros((4, 4, 3)), np.zeros((4, 4, 3))) == 0.0
    other = np.clip(image + rng.normal(0, 0.2, image.shape), 0, None)
    value = metrics.flip(other, image)
    assert 0.0 < value <= 1.0


def test_relmse_and_mse_hand_computed():
    r = np.array([[[0.0, 0.1, 1.0], [0.5, 0.5, 0.5]]])  # 1x2 pixels
    c = np.array([[[0.1, 0.1, 0.0], [0.6, 0.4, 0.5]]])
    # per element: 0.01/0.01, 0, 1/1.01, 0.01/0.26, 0.01/0.26, 0
    expected = (1.0 + 0.0 + 1.0 / 1.01 + 2 * 0.01 / 0.26 + 0.0) / 6
    assert metrics.relmse(c, r) == pytest.approx(expected, rel=1e-12)
    assert metrics.mse(c, r) == pytest.approx((0.01 + 0 + 1 + 0.01 + 0.01 + 0) / 6, rel=1e-12)


def test_flicker_hand_computed():
    r0 = np.array([[[0.1, 0.5, 1.0]]])
    r1 = np.array([[[0.2, 0.5, 1.0]]])
    c0 = np.array([[[0.1, 0.4, 1.0]]])
    c1 = np.array([[[0.3, 0.6, 1.0]]])
    # dc - dr: 0.2 - 0.1, 0.2 - 0, 0 - 0; denominators 0.01 + 0.04 + 0.01, 0.25 + 0.25 + 0.01, 2.01
    expected = (0.01 / 0.06 + 0.04 / 0.51 + 0.0) / 3
    assert metrics.flicker(c0, c1, r0, r1) == pytest.approx(expected, rel=1e-12)


def test_flicker_flip_sees_flicker_on_a_static_scene():
    rng = np.random.default_rng(3)
    r = np.full((16, 16, 3), 0.4)
    small = [r + rng.normal(0, 0.01, r.shape) for _ in range(2)]
    large = [r + rng.normal(0, 0.1, r.shape) for _ in range(2)]
    low = metrics.flicker_flip(small[0], small[1], r, r)
    high = metrics.flicker_flip(large[0], large[1], r, r)
    assert 0.0 < low < high <= 1.0


def test_difference_image_is_mid_grey_without_change():
    image = smooth_sequence(frames=1)[0]
    np.testing.assert_array_equal(metrics.difference_image(image, image), np.full(image.shape, 0.5))
    d = metrics.difference_image(np.zeros((1, 1, 3)), np.ones((1, 1, 3)))
    np.testing.assert_allclose(d, 1.0)


def test_sequence_aggregation_and_pairs_follow_the_given_frames():
    ref = smooth_sequence(frames=3)
    rng = np.random.default_rng(5)
    cand = [f + rng.normal(0, 0.05, f.shape) for f in ref]
    result = metrics.sequence_metrics(triples(cand, ref, numbers=[0, 2, 4]))
    frames = result["frames"]
    assert [f["frame"] for f in frames] == [0, 2, 4]
    assert frames[0]["flicker"] == pytest.approx(metrics.flicker(cand[0], cand[1], ref[0], ref[1]))
    assert frames[1]["flicker_flip"] == pytest.approx(metrics.flicker_flip(cand[1], cand[2], ref[1], ref[2]))
    assert frames[2]["flicker"] is None
    assert result["relmse"] == pytest.approx(np.mean([f["relmse"] for f in frames]))
    assert result["flip"] == pytest.approx(np.mean([f["flip"] for f in frames]))
    assert result["flicker"] == pytest.approx(np.mean([f["flicker"] for f in frames[:2]]))
    assert result["flicker_flip"] == pytest.approx(np.mean([f["flicker_flip"] for f in frames[:2]]))

    single = metrics.sequence_metrics(triples(cand[:1], ref[:1]))
    assert single["flicker"] is None and single["flicker_flip"] is None and single["mse"] > 0


def test_bad_inputs_raise_value_error():
    a = np.zeros((4, 4, 3))
    with pytest.raises(ValueError, match="shape"):
        metrics.mse(a, np.zeros((4, 5, 3)))
    with pytest.raises(ValueError, match="H, W, 3"):
        metrics.relmse(np.zeros((4, 4)), np.zeros((4, 4)))
    with pytest.raises(ValueError, match="no frames"):
        metrics.sequence_metrics([])
    with pytest.raises(ValueError, match="differs"):
        metrics.sequence_metrics([(0, a, a), (1, np.zeros((2, 2, 3)), np.zeros((2, 2, 3)))])
    with pytest.raises(ValueError, match="increasing"):
        metrics.sequence_metrics([(1, a, a), (0, a, a)])
