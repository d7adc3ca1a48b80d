"""CSV and JSON Lines exports of a skeleton stream.

CSV: one row per frame set, person and found joint, the columns of a dataset's joints.csv
and the person and confidence: frame,timestamp_us,joint,x_m,y_m,z_m,person,confidence
(world metres; joints not found have no row, as in joints.csv)."""

from __future__ import annotations

import csv
import os
from pathlib import Path

import numpy as np

from voxmocap.export.stream import SkeletonFrame, write_skeleton_stream
from voxmocap.skeleton import JOINT_NAMES

CSV_COLUMNS = ["frame", "timestamp_us", "joint", "x_m", "y_m", "z_m", "person", "confidence"]


def write_csv(frames: list[SkeletonFrame], path: str | os.PathLike) -> int:
    """Writes the rows; returns how many."""
    rows = 0
    with Path(path).open("w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(CSV_COLUMNS)
        for fr in frames:
            for p in fr.persons:
                for j, name in enumerate(JOINT_NAMES):
                    xyz = p.joints_m[j]
                    if not np.all(np.isfinite(xyz)):
                        continue
                    w.writerow([fr.frame, fr.timestamp_us, name, f"{xyz[0]:.6f}", f"{xyz[1]:.6f}", f"{xyz[2]:.6f}",
                                p.id, f"{float(p.confidence[j]):.4f}"])
                    rows += 1
    return rows


def write_jsonl(frames: list[SkeletonFrame], path: str | os.PathLike) -> int:
    """The frame sets again as JSON Lines (the complete ones of a cut file, one sequence...)."""
    return write_skeleton_stream(path, frames)
