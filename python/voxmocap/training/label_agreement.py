"""How well the propagative voxel labels (from joints alone) agree with the studio's
mesh-derived labels (from the skin weights), on the surface voxels that a sensor saw.

A surface voxel takes the part label of the pixels it projects on, in every sensor whose
measured depth there lies within a tolerance of the voxel (so the pixel shows that very
surface); the majority over sensors is its mesh label."""

from __future__ import annotations

import numpy as np

from voxmocap import _core
from voxmocap.io.dataset import Dataset
from voxmocap.evaluation.metrics import confusion_matrix
from voxmocap.skeleton import NUM_PARTS
from voxmocap.training.train import label_frame


def mesh_labels_of_voxels(rig: _core.Rig, centres_m: np.ndarray, depths: list[np.ndarray],
                          pixel_parts: list[np.ndarray], tolerance_m: float = 0.015) -> np.ndarray:
    """(N,) mesh-derived part of each voxel centre, 0 where no sensor saw it at its surface."""
    votes = np.zeros((len(centres_m), NUM_PARTS), dtype=np.int32)
    homogeneous = np.concatenate([centres_m.astype(np.float64), np.ones((len(centres_m), 1))], axis=1)
    for sensor, depth, parts in zip(rig.sensors, depths, pixel_parts):
        k = sensor.intrinsics
        p = homogeneous @ np.asarray(sensor.camera_from_world).T
        z = p[:, 2]
        ok = z > 0.1
        u = np.full(len(p), -1.0)
        v = np.full(len(p), -1.0)
        u[ok] = k.fx * p[ok, 0] / z[ok] + k.cx
        v[ok] = k.fy * p[ok, 1] / z[ok] + k.cy
        col, row = np.floor(u + 0.5).astype(int), np.floor(v + 0.5).astype(int)
        ok &= (col >= 0) & (col < k.width) & (row >= 0) & (row < k.height)
        idx = np.flatnonzero(ok)
        measured = depth[row[idx], col[idx]] * 1e-3
        label = parts[row[idx], col[idx]]
        seen = (measured > 0) & (np.abs(measured - z[idx]) < tolerance_m) & (label > 0)
        np.add.at(votes, (idx[seen], label[seen]), 1)
    out = votes.argmax(axis=1).astype(np.uint8)
    out[votes.sum(axis=1) == 0] = 0
    return out


def label_agreement(dataset: Dataset, frame_step: int = 5, max_frames: int = 60) -> dict:
    """Share of surface voxels whose propagated and mesh labels agree, overall and per
    true (mesh) part, with the confusion matrix (rows mesh, columns propagated)."""
    total = np.zeros((NUM_PARTS, NUM_PARTS), dtype=np.int64)
    frames = 0
    for seq in dataset.sequences():
        if not seq.info.has_labels:
            continue
        for f in range(0, seq.num_frames, frame_step):
            if frames >= max_frames:
                break
            lf = label_frame(dataset, seq, f, canonical_heading=False)
            if lf is None:
                continue
            mesh = mesh_labels_of_voxels(dataset.rig, lf.carved.centres_m, seq.depth(f), seq.labels(f))
            both = (mesh > 0) & (lf.labels > 0)
            total += confusion_matrix(mesh[both], lf.labels[both], NUM_PARTS)
            frames += 1
    rows = total.sum(axis=1)
    per_part = {int(p): round(float(total[p, p] / rows[p]), 4) for p in range(1, NUM_PARTS) if rows[p] > 0}
    return {"frames": frames, "surface_voxels": int(total.sum()),
            "agreement": round(float(np.trace(total) / max(1, total.sum())), 4),
            "per_part": per_part, "confusion": total.tolist()}
