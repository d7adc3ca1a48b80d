"""Accuracy of skeletons against ground truth, as the paper measures it.

Average precision of a joint at distance D (paper, VI.B, after Shotton et al.): the share
of frames whose estimated joint lies within D of the truth; a joint reported missing
counts as a miss. mAP is its mean over the 13 joints. Frames whose true joint is unknown
are left out for that joint. Also: mean per-joint position error (MPJPE, over the frames
where the joint was found), the per-voxel confusion matrix (paper, Table II), and the
subject's orientation to a sensor (facing, side, back) to split results by view.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from voxmocap.skeleton import JOINT_NAMES, NUM_JOINTS, NUM_PARTS

STANDARD_D_M = 0.10
CURVE_D_M = np.round(np.linspace(0.0, 0.20, 41), 4)
ORIENTATIONS = ("facing", "side", "back")


def joint_errors(estimated_m: np.ndarray, truth_m: np.ndarray) -> np.ndarray:
    """(F, 13) distances in metres; +inf where the estimate is missing, NaN where the truth is."""
    estimated_m = np.asarray(estimated_m, dtype=np.float64)
    truth_m = np.asarray(truth_m, dtype=np.float64)
    if estimated_m.shape != truth_m.shape or estimated_m.shape[-2:] != (NUM_JOINTS, 3):
        raise ValueError(f"joint_errors: expected matching (F, {NUM_JOINTS}, 3) arrays, "
                         f"got {estimated_m.shape} and {truth_m.shape}")
    err = np.linalg.norm(estimated_m - truth_m, axis=-1)
    err[np.isnan(err)] = np.inf
    err[np.any(np.isnan(truth_m), axis=-1)] = np.nan
    return err


def average_precision(errors_m: np.ndarray, d_m: float = STANDARD_D_M) -> np.ndarray:
    """(13,) share of frames within d_m, per joint (NaN for a joint never known)."""
    known = ~np.isnan(errors_m)
    hits = np.where(known, errors_m <= d_m, False).sum(axis=0)
    n = known.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n > 0, hits / np.maximum(n, 1), np.nan)


def mean_average_precision(errors_m: np.ndarray, d_m: float = STANDARD_D_M) -> float:
    ap = average_precision(errors_m, d_m)
    return float(np.nanmean(ap)) if np.any(~np.isnan(ap)) else float("nan")


def map_curve(errors_m: np.ndarray, d_values_m: np.ndarray = CURVE_D_M) -> np.ndarray:
    """mAP at each distance threshold (paper, Figure 9)."""
    return np.array([mean_average_precision(errors_m, d) for d in d_values_m])


def mpjpe_m(errors_m: np.ndarray) -> np.ndarray:
    """(13,) mean error over the frames where the joint was found and known."""
    finite = np.isfinite(errors_m)
    total = np.where(finite, errors_m, 0.0).sum(axis=0)
    n = finite.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n > 0, total / np.maximum(n, 1), np.nan)


def found_rate(errors_m: np.ndarray) -> np.ndarray:
    known = ~np.isnan(errors_m)
    return np.isfinite(errors_m).sum(axis=0) / np.maximum(known.sum(axis=0), 1)


def confusion_matrix(truth_parts: np.ndarray, predicted_parts: np.ndarray, num_parts: int = NUM_PARTS) -> np.ndarray:
    """(num_parts, num_parts) counts: row = true part, column = predicted part."""
    t = np.asarray(truth_parts, dtype=np.int64).ravel()
    p = np.asarray(predicted_parts, dtype=np.int64).ravel()
    if t.shape != p.shape:
        raise ValueError("confusion_matrix: truth and prediction differ in length")
    return np.bincount(t * num_parts + p, minlength=num_parts * num_parts).reshape(num_parts, num_parts)


def facing_direction(joints_m: np.ndarray) -> np.ndarray:
    """(F, 2) unit horizontal direction the subject faces, from the hips and shoulders.

    The subject's left is +X when facing -Y, so facing = (left - right) x up."""
    j = np.asarray(joints_m, dtype=np.float64)
    left = (j[:, JOINT_NAMES.index("l_hip")] + j[:, JOINT_NAMES.index("l_shoulder")]) / 2
    right = (j[:, JOINT_NAMES.index("r_hip")] + j[:, JOINT_NAMES.index("r_shoulder")]) / 2
    across = left - right
    facing = np.stack([across[:, 1], -across[:, 0]], axis=1)
    norm = np.linalg.norm(facing, axis=1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return facing / norm


def angle_to_sensor_deg(joints_m: np.ndarray, sensor_centre_m: np.ndarray) -> np.ndarray:
    """(F,) degrees between where the subject faces and the direction to the sensor (0 =
    facing it, 180 = back to it); NaN where the skeleton has no facing direction."""
    j = np.asarray(joints_m, dtype=np.float64)
    pelvis = (j[:, JOINT_NAMES.index("l_hip")] + j[:, JOINT_NAMES.index("r_hip")]) / 2
    to_sensor = np.asarray(sensor_centre_m)[None, :2] - pelvis[:, :2]
    to_sensor /= np.linalg.norm(to_sensor, axis=1, keepdims=True)
    cos = np.sum(facing_direction(j) * to_sensor, axis=1)
    return np.degrees(np.arccos(np.clip(cos, -1, 1)))


def orientation_to_sensor(joints_m: np.ndarray, sensor_centre_m: np.ndarray) -> np.ndarray:
    """(F,) 'facing', 'side' or 'back': the angle between where the subject faces and the
    direction to the sensor, under 45 degrees, 45 to 135, or beyond."""
    angle = angle_to_sensor_deg(joints_m, sensor_centre_m)
    out = np.full(len(angle), "side", dtype=object)
    out[angle < 45] = "facing"
    out[angle > 135] = "back"
    out[np.isnan(angle)] = "unknown"
    return out


@dataclass
class Summary:
    """The figures of one set of frames."""

    frames: int
    map_10cm: float
    ap_10cm: np.ndarray
    mpjpe_mm: np.ndarray
    found: np.ndarray
    curve: np.ndarray
    extra: dict = field(default_factory=dict)

    @classmethod
    def of(cls, errors_m: np.ndarray) -> "Summary":
        return cls(frames=int(errors_m.shape[0]), map_10cm=mean_average_precision(errors_m),
                   ap_10cm=average_precision(errors_m), mpjpe_mm=1000 * mpjpe_m(errors_m),
                   found=found_rate(errors_m), curve=map_curve(errors_m))

    def to_dict(self) -> dict:
        def clean(a):
            return [None if not np.isfinite(v) else round(float(v), 4) for v in np.asarray(a, dtype=float)]
        return {"frames": self.frames, "map_10cm": round(self.map_10cm, 4) if np.isfinite(self.map_10cm) else None,
                "ap_10cm": dict(zip(JOINT_NAMES, clean(self.ap_10cm))),
                "mpjpe_mm": dict(zip(JOINT_NAMES, clean(self.mpjpe_mm))),
                "found_rate": dict(zip(JOINT_NAMES, clean(self.found))),
                "map_curve": {"d_m": [float(d) for d in CURVE_D_M], "map": clean(self.curve)}, **self.extra}
