"""Skeletons from frame sets: reconstruction, the forest over every voxel, mean shift.

The offline path of the pipeline; the per-stage times it returns are what a live capture
would spend."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from voxmocap import _core
from voxmocap.forest import ForestModel
from voxmocap.reconstruction import ReconstructionConfig, canonical, from_turned, reconstruct


@dataclass
class Skeleton:
    person_id: int
    joints_m: np.ndarray      # (13, 3), NaN where missing
    found: np.ndarray         # (13,) bool
    confidence: np.ndarray    # (13,) share of the joint's weight in the final window
    num_voxels: int
    carved: _core.CarveResult | None = None   # the grid the forest saw (turned, when canonical)
    posteriors: np.ndarray | None = None
    yaw_rad: float = 0.0                     # the turn from the world to that grid
    pivot_m: np.ndarray | None = None


@dataclass
class FrameSetSkeletons:
    skeletons: list[Skeleton]
    timings_ms: dict


class SkeletonTracker:
    """The fused method: everything needed to turn a frame set into skeletons."""

    def __init__(self, rig: _core.Rig, backgrounds: list[np.ndarray], model: ForestModel,
                 reconstruction: ReconstructionConfig | None = None,
                 mean_shift: _core.MeanShiftConfig | None = None, keep_voxels: bool = False):
        if abs(model.config.voxel_size_m - (reconstruction or ReconstructionConfig()).voxel_size_m) > 1e-9:
            raise ValueError("the model was trained on another voxel size than the reconstruction's")
        self.rig = rig
        self.backgrounds = backgrounds
        self.model = model
        self.reconstruction = reconstruction or ReconstructionConfig(voxel_size_m=model.config.voxel_size_m)
        self.mean_shift = mean_shift or _core.MeanShiftConfig()
        self.keep_voxels = keep_voxels
        self.canonical_heading = bool(model.provenance.get("canonical_heading", False))

    def process(self, depths: list[np.ndarray]) -> FrameSetSkeletons:
        rec = reconstruct(self.rig, self.backgrounds, depths, self.reconstruction)
        timings = dict(rec.timings_ms)
        timings["turn"] = 0.0
        timings["classify"] = 0.0
        timings["joints"] = 0.0
        skeletons = []
        for p in rec.persons:
            t0 = time.perf_counter()
            carved, yaw, pivot = p.carved, 0.0, np.zeros(2)
            if self.canonical_heading:
                turned = canonical(carved)
                carved, yaw, pivot = turned.carved, turned.yaw_rad, turned.pivot_m
            t_turn = time.perf_counter()
            posteriors, _ = self.model.predict(carved.occupancy, carved.indices)
            t1 = time.perf_counter()
            joints = _core.estimate_joints(carved.centres_m, posteriors, self.mean_shift)
            positions = from_turned(joints["positions_m"], yaw, pivot) if self.canonical_heading else joints["positions_m"]
            t2 = time.perf_counter()
            timings["turn"] += 1e3 * (t_turn - t0)
            timings["classify"] += 1e3 * (t1 - t_turn)
            timings["joints"] += 1e3 * (t2 - t1)
            skeletons.append(Skeleton(p.person.id, positions, joints["found"], joints["confidence"],
                                      p.carved.num_occupied, carved if self.keep_voxels else None,
                                      posteriors if self.keep_voxels else None, yaw, pivot))
        timings["total"] = sum(timings[k] for k in ("segment", "carve", "turn", "classify", "joints"))
        return FrameSetSkeletons(skeletons, timings)
