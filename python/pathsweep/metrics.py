"""Error metrics between a rendered animation and a reference, as pure numpy functions.

Images are linear RGB arrays (H, W, 3), row 0 at the top; a sequence is a list of such frames in
frame order. ``docs/metrics.md`` explains every metric; in short, with ``c`` the candidate, ``r``
the reference and ``EPS = 0.01``:

* ``mse``           mean over pixels and channels of (c - r)^2
* ``relmse``        mean of (c - r)^2 / (r^2 + EPS)
* ``flip``          mean LDR-FLIP error between sRGB(clip(c)) and sRGB(clip(r))
* ``flicker``       for frames k, k+1: mean of (dc - dr)^2 / (r_k^2 + r_{k+1}^2 + EPS),
                    dc = c_{k+1} - c_k, dr = r_{k+1} - r_k
* ``flicker_flip``  LDR-FLIP between the displayed-difference images 0.5 + (L(c_{k+1}) - L(c_k)) / 2
                    and 0.5 + (L(r_{k+1}) - L(r_k)) / 2, L = sRGB(clip(., 0, 1))

Whole-animation values are means over frames (mse, relmse, flip) and over consecutive pairs of the
compared frames (flicker, flicker_flip); see :func:`sequence_metrics`.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

EPS = 0.01
# LDR-FLIP at its default viewing condition (about 67 pixels per degree).
FLIP_MODE = "LDR"

FRAME_METRICS = ("mse", "relmse", "flip")
PAIR_METRICS = ("flicker", "flicker_flip")
METRICS = ("mse", "relmse", "flip", "flicker", "flicker_flip")


def _pair(c, r) -> tuple[np.ndarray, np.ndarray]:
    c = np.asarray(c, dtype=np.float64)
    r = np.asarray(r, dtype=np.float64)
    if c.shape != r.shape:
        raise ValueError(f"shape mismatch: candidate {c.shape}, reference {r.shape}")
    if c.ndim != 3 or c.shape[2] != 3:
        raise ValueError(f"expected images of shape (H, W, 3), got {c.shape}")
    return c, r


# ---------------------------------------------------------------------------------------------
# Per frame


def mse(c, r) -> float:
    """Mean squared error over pixels and channels."""
    c, r = _pair(c, r)
    return float(np.mean((c - r) ** 2))


def relmse(c, r, eps: float = EPS) -> float:
    """Relative MSE: mean over pixels and channels of (c - r)^2 / (r^2 + eps)."""
    c, r = _pair(c, r)
    return float(np.mean((c - r) ** 2 / (r * r + eps)))


def to_ldr(linear) -> np.ndarray:
    """Linear RGB -> displayed values in [0, 1]: clipped to [0, 1], sRGB transfer curve, not quantised.

    NaN maps to 0 and +inf to 1, as in :func:`pathsweep.output.srgb_encode`.
    """
    x = np.nan_to_num(np.asarray(linear, dtype=np.float64), nan=0.0, posinf=1.0, neginf=0.0)
    x = np.clip(x, 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1.0 / 2.4) - 0.055)


def flip_ldr(test_ldr, reference_ldr) -> float:
    """Mean LDR-FLIP error between two images of display values in [0, 1] (sRGB-encoded)."""
    import flip_evaluator

    test_ldr = np.ascontiguousarray(np.clip(test_ldr, 0.0, 1.0), dtype=np.float32)
    reference_ldr = np.ascontiguousarray(np.clip(reference_ldr, 0.0, 1.0), dtype=np.float32)
    if test_ldr.shape != reference_ldr.shape:
        raise ValueError(f"shape mismatch: candidate {test_ldr.shape}, reference {reference_ldr.shape}")
    _, mean, _ = flip_evaluator.evaluate(
        reference_ldr, test_ldr, FLIP_MODE, inputsRGB=True, applyMagma=False, computeMeanError=True
    )
    return float(mean)


def flip(c, r) -> float:
    """Mean LDR-FLIP error of candidate ``c`` against reference ``r`` (linear RGB), as displayed."""
    c, r = _pair(c, r)
    return flip_ldr(to_ldr(c), to_ldr(r))


def flip_parameters() -> dict:
    """The FLIP settings used (pixels per degree etc.), for the record."""
    import flip_evaluator

    one = np.zeros((8, 8, 3), dtype=np.float32)
    _, _, params = flip_evaluator.evaluate(one, one + 0.5, FLIP_MODE, inputsRGB=True, applyMagma=False)
    return {"mode": FLIP_MODE, "inputs": "sRGB-encoded, clipped to [0, 1]", "ppd": float(params["ppd"])}


# ---------------------------------------------------------------------------------------------
# Per pair of consecutive frames


def flicker(c0, c1, r0, r1, eps: float = EPS) -> float:
    """Temporal flicker of the pair (k, k+1).

    Mean over pixels and channels of (dc - dr)^2 / (r0^2 + r1^2 + eps) with dc = c1 - c0 and
    dr = r1 - r0: the error in the frame-to-frame change, relative to the reference level.
    """
    c0, r0 = _pair(c0, r0)
    c1, r1 = _pair(c1, r1)
    if c0.shape != c1.shape:
        raise ValueError(f"shape mismatch between consecutive frames: {c0.shape}, {c1.shape}")
    diff = (c1 - c0) - (r1 - r0)
    return float(np.mean(diff * diff / (r0 * r0 + r1 * r1 + eps)))


def difference_image(a0, a1) -> np.ndarray:
    """The displayed change from frame a0 to a1 (linear RGB) as an image: 0.5 + (L(a1) - L(a0)) / 2."""
    return 0.5 + (to_ldr(a1) - to_ldr(a0)) / 2.0


def flicker_flip(c0, c1, r0, r1) -> float:
    """Perceptual flicker: LDR-FLIP between the candidate's and the reference's difference images.

    Each difference image is 0.5 + (L(x_{k+1}) - L(x_k)) / 2 with L = sRGB(clip(x, 0, 1)): mid-grey
    where the displayed frame does not change. The images are given to FLIP as sRGB display values.
    """
    c0, r0 = _pair(c0, r0)
    c1, r1 = _pair(c1, r1)
    if c0.shape != c1.shape:
        raise ValueError(f"shape mismatch between consecutive frames: {c0.shape}, {c1.shape}")
    return flip_ldr(difference_image(c0, c1), difference_image(r0, r1))


def expected_flicker_independent(sigma2, r0, r1, eps: float = EPS) -> float:
    """E[flicker] when the candidate is the reference plus independent noise of variance sigma2.

    (dc - dr) = n1 - n0 has variance 2 sigma2, so E = mean of 2 sigma2 / (r0^2 + r1^2 + eps);
    for a static reference r this is 2 sigma2 / (2 r^2 + eps).
    """
    r0 = np.asarray(r0, dtype=np.float64)
    r1 = np.asarray(r1, dtype=np.float64)
    return float(np.mean(2.0 * np.asarray(sigma2, dtype=np.float64) / (r0 * r0 + r1 * r1 + eps)))


# ---------------------------------------------------------------------------------------------
# Sequences


def _mean(values: list) -> float | None:
    return float(np.mean(values)) if values else None


def sequence_metrics(frames: Iterable[tuple[int, np.ndarray, np.ndarray]], *, with_flip: bool = True) -> dict:
    """Metrics of a candidate sequence against a reference sequence.

    ``frames`` yields ``(frame_number, candidate, reference)`` in the order to compare (sorted by
    frame number); it is consumed lazily, holding only two frames of each sequence at a time.
    Consecutive entries form the pairs of the flicker metrics. ``with_flip=False`` skips FLIP
    (its values are then None).

    Returns ``{mse, relmse, flip, flicker, flicker_flip, frames: [...]}``: the whole-animation
    values (means over frames for mse/relmse/flip, over pairs for flicker/flicker_flip; None
    where there is nothing to average) and one dict per frame ``{frame, mse, relmse, flip,
    flicker, flicker_flip}``, whose flicker values are for the pair (this frame, the next
    compared frame) and None for the last frame.
    """
    records: list[dict] = []
    prev: tuple[np.ndarray, np.ndarray] | None = None
    shape = None
    for number, c, r in frames:
        c, r = _pair(c, r)
        if shape is None:
            shape = c.shape
        elif c.shape != shape:
            raise ValueError(f"frame {number}: size {c.shape[1]}x{c.shape[0]} differs from {shape[1]}x{shape[0]}")
        if records and number <= records[-1]["frame"]:
            raise ValueError(f"frame {number}: frames must be given in increasing order")
        if prev is not None:
            records[-1]["flicker"] = flicker(prev[0], c, prev[1], r)
            records[-1]["flicker_flip"] = flicker_flip(prev[0], c, prev[1], r) if with_flip else None
        records.append(
            {
                "frame": int(number),
                "mse": mse(c, r),
                "relmse": relmse(c, r),
                "flip": flip(c, r) if with_flip else None,
                "flicker": None,
                "flicker_flip": None,
            }
        )
        prev = (c, r)
    if not records:
        raise ValueError("no frames to compare")
    pairs = records[:-1]
    result: dict = {}
    for name in FRAME_METRICS:
        result[name] = _mean([f[name] for f in records if f[name] is not None])
    for name in PAIR_METRICS:
        result[name] = _mean([f[name] for f in pairs if f[name] is not None])
    result["frames"] = records
    return result
