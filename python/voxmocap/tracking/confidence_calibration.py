"""What a joint's confidence means: a curve per joint from mean shift's confidence to the share
of joints found within 10 cm of the truth, fitted on held-out frames with true joints.

Mean shift's confidence is the share of a joint's cloud inside its final window: it ranks
joints well but is no probability (on motion the demo never trained on, joints at 0.5 are
within 10 cm about 72% of the time, at 0.75 94%), and what it means differs by joint (a wrist's
cloud spreads over the hand). A curve is the isotonic (non-decreasing) fit of "within 10 cm"
on the confidence, by pooling adjacent violators, kept at KNOTS knots placed at quantiles of
the confidences; the one-call pipeline interpolates between them
(joints/confidence_calibration.h) and holds the end values beyond them. A joint found at
least MIN_JOINTS times gets a curve of its own; with fewer, every joint takes the curve of all
joints pooled (on the demo's 188 calibration frames, curves of their own were noisier than
the shared one on unseen motion: docs/decisions.md).

The frames must be held out from the forest: on its own training frames nearly every joint is
right and every confidence would map to about 0.95. The curve fits the material it is fitted
on (its rigs and sensors): calibrate on frames like those the model will capture.

The curves travel in the model's provenance (key "confidence_calibration", with
"confidence_calibration_fitted_on" saying on what)."""

from __future__ import annotations

import numpy as np

from voxmocap.skeleton import JOINT_NAMES

PROVENANCE_KEY = "confidence_calibration"
FITTED_ON_KEY = "confidence_calibration_fitted_on"
WITHIN_M = 0.10
KNOTS = 11
# A joint found fewer times than this takes the curve of every joint's confidences pooled.
MIN_JOINTS = 2000


def isotonic(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The non-decreasing least-squares fit of 0/1 outcomes y on x (pool adjacent violators):
    x sorted and the fitted share at each."""
    order = np.argsort(x, kind="stable")
    x, y = np.asarray(x, dtype=np.float64)[order], np.asarray(y, dtype=np.float64)[order]
    means, weights = [], []
    for v in y:
        means.append(v)
        weights.append(1)
        while len(means) > 1 and means[-2] > means[-1]:
            w = weights[-2] + weights[-1]
            means[-2:] = [(means[-2] * weights[-2] + means[-1] * weights[-1]) / w]
            weights[-2:] = [w]
    # Each pooled block's share with one right and one wrong joint added (Laplace): a block of
    # a few joints all wrong says "unlikely", not "never".
    sums = np.array(means) * np.array(weights)
    return x, np.repeat((sums + 1.0) / (np.array(weights) + 2.0), weights)


def _curve(confidence: np.ndarray, right: np.ndarray) -> dict:
    x, fitted = isotonic(confidence, right)
    knots = np.unique(np.quantile(x, np.linspace(0.0, 1.0, KNOTS)))
    if len(knots) < 2:  # every confidence alike: a flat curve at the share right
        knots = np.array([0.0, 1.0])
        p = np.full(2, right.mean())
    else:
        p = np.maximum.accumulate(np.interp(knots, x, fitted))
    return {"confidence": [round(float(v), 5) for v in knots], "probability": [round(float(v), 5) for v in p]}


def fit_confidence_calibration(confidence: np.ndarray, errors_m: np.ndarray) -> dict:
    """The curves {joint name: {confidence: [...], probability: [...]}} of (F, 13) confidences
    and joint errors as evaluation gives them (+inf: not found, NaN: no truth; both left out).
    ValueError when no joint was found at all."""
    confidence = np.asarray(confidence, dtype=np.float64)
    errors_m = np.asarray(errors_m, dtype=np.float64)
    if confidence.shape != errors_m.shape or confidence.shape[-1:] != (len(JOINT_NAMES),):
        raise ValueError(f"fit_confidence_calibration: expected matching (F, {len(JOINT_NAMES)}) arrays, "
                         f"got {confidence.shape} and {errors_m.shape}")
    found = np.isfinite(errors_m) & np.isfinite(confidence)
    if not found.any():
        raise ValueError("fit_confidence_calibration: no joint was found in these frames")
    pooled = _curve(confidence[found], errors_m[found] <= WITHIN_M)
    curves = {}
    for j, name in enumerate(JOINT_NAMES):
        sel = found[:, j]
        curves[name] = _curve(confidence[sel, j], errors_m[sel, j] <= WITHIN_M) if sel.sum() >= MIN_JOINTS else pooled
    return curves


def apply_confidence_calibration(confidence: np.ndarray, curves: dict | None) -> np.ndarray:
    """(..., 13) confidences through the curves (a joint without one unchanged), as the
    one-call pipeline maps them."""
    out = np.array(confidence, dtype=np.float64, copy=True)
    for j, name in enumerate(JOINT_NAMES):
        c = (curves or {}).get(name)
        if c:
            out[..., j] = np.interp(out[..., j], c["confidence"], c["probability"])
    return out
