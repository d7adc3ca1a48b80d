"""C3D from a skeleton stream, written with ezc3d (pip `ezc3d`).

Points are the joints, labelled by joint name (`<joint>` for one person, `p<id>:<joint>`
for several), in world millimetres (POINT:UNITS "mm", Z up as the world is), at a constant
rate (POINT:RATE) from the stream's median step between frame sets. A point's residual is
1 - the joint's confidence, in steps of 1/255 (C3D keeps a residual as a byte times
|POINT:SCALE|, and the scale is -1/255 here: float coordinates, residuals in [0, 1]); a joint not found, and every joint of a grid frame that no
frame set fell on, is invalid (residual -1, coordinates NaN, as C3D marks a missing point).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from voxmocap.export.timeline import ExportError, Resampled
from voxmocap.skeleton import JOINT_NAMES

MM_PER_M = 1000.0
RESIDUAL_STEPS = 255


@dataclass
class C3dExport:
    path: Path
    num_frames: int
    rate_hz: float
    labels: list[str]
    invalid_points: int
    empty_frames: int


def _ezc3d():
    try:
        import ezc3d
    except ImportError:
        raise ExportError("C3D export needs the ezc3d package (pip install 'voxmocap[export]')") from None
    return ezc3d


def point_labels(person_ids: list[int]) -> list[str]:
    if len(person_ids) == 1:
        return list(JOINT_NAMES)
    return [f"p{pid}:{j}" for pid in person_ids for j in JOINT_NAMES]


def write_c3d(tracks: list[Resampled], path: str | os.PathLike) -> C3dExport:
    """One C3D of every person's track, all on the first track's grid (the tracks of one
    stream share its frame time; a person absent from a frame is invalid there)."""
    ezc3d = _ezc3d()
    if not tracks:
        raise ExportError("no track to write")
    grid = tracks[0]
    dt = grid.frame_time_us
    start = min(t.timestamps_us[0] for t in tracks)
    end = max(t.timestamps_us[-1] for t in tracks)
    count = int(round((end - start) / dt)) + 1
    labels = point_labels([t.track.person_id for t in tracks])
    xyz = np.full((3, len(labels), count), np.nan)
    residual = np.full((len(labels), count), -1.0)
    for i, t in enumerate(tracks):
        offset = int(round((t.timestamps_us[0] - start) / dt))
        if abs(t.frame_time_us - dt) > 1e-6 * dt:
            raise ExportError("the persons' tracks have different frame times; export them one at a time")
        joints = t.joints_m(fill=False) * MM_PER_M           # (K, 13, 3)
        conf = t.confidence()
        k = np.arange(t.num_frames) + offset
        cols = slice(i * len(JOINT_NAMES), (i + 1) * len(JOINT_NAMES))
        valid = ~np.isnan(joints).any(axis=-1)               # (K, 13)
        xyz[:, cols, k] = np.transpose(joints, (2, 1, 0))
        # Readers floor the stored residual to a step: store the nearest step plus a quarter.
        steps = np.round(np.clip(1.0 - conf, 0.0, 1.0) * RESIDUAL_STEPS)
        residual[cols, k] = np.where(valid, (steps + 0.25) / RESIDUAL_STEPS, -1.0).T
    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [1e6 / dt]
    c["parameters"]["POINT"]["LABELS"]["value"] = tuple(labels)
    c["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    c["parameters"]["POINT"]["SCALE"]["value"] = [-1.0 / RESIDUAL_STEPS]
    points = np.concatenate([xyz, np.ones((1,) + xyz.shape[1:])], axis=0)
    c["data"]["points"] = points
    c["data"]["meta_points"]["residuals"] = residual[None]
    c.write(str(path))
    invalid = int((residual < 0).sum())
    empty = int((residual < 0).all(axis=0).sum())
    return C3dExport(Path(path), count, 1e6 / dt, labels, invalid, empty)


def read_c3d_points(path: str | os.PathLike) -> tuple[list[str], float, str, np.ndarray, np.ndarray]:
    """(labels, rate_hz, units, points (3, P, F) with NaN where invalid, residuals (P, F))
    as ezc3d reads them back."""
    ezc3d = _ezc3d()
    c = ezc3d.c3d(str(path))
    p = c["parameters"]["POINT"]
    labels = list(p["LABELS"]["value"])
    rate = float(p["RATE"]["value"][0])
    units = str(p["UNITS"]["value"][0])
    pts = np.array(c["data"]["points"][:3], dtype=np.float64)
    res = np.array(c["data"]["meta_points"]["residuals"][0], dtype=np.float64)
    pts[:, res < 0] = np.nan
    return labels, rate, units, pts, res
