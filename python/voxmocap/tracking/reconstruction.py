"""One frame set to carved people: segment every sensor, match people, carve a grid each.

Shared by training (which labels the voxels from true joints), evaluation and capture."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from voxmocap import _core
from voxmocap.skeleton import JOINT_NAMES


@dataclass
class ReconstructionConfig:
    voxel_size_m: float = 0.01
    padding_m: float = 0.0  # as PipelineConfig.padding_m: the points' box, unpadded
    segment: _core.SegmentConfig = field(default_factory=_core.SegmentConfig)
    carve: _core.CarveConfig = field(default_factory=_core.CarveConfig)


@dataclass
class CarvedPerson:
    person: _core.Person
    carved: _core.CarveResult


@dataclass
class ReconstructedFrameSet:
    persons: list[CarvedPerson]
    labels: list[np.ndarray]
    timings_ms: dict


def reconstruct(rig: _core.Rig, backgrounds: list[np.ndarray], depths: list[np.ndarray],
                config: ReconstructionConfig | None = None) -> ReconstructedFrameSet:
    config = config or ReconstructionConfig()
    t0 = time.perf_counter()
    seg = _core.segment_frame_set(rig, depths, backgrounds, config.segment)
    t1 = time.perf_counter()
    labels = seg.labels
    carved = _core.carve_persons(rig, depths, labels, len(seg.persons), config.voxel_size_m, config.padding_m,
                                 config.carve)
    t2 = time.perf_counter()
    persons = [CarvedPerson(p, c) for p, c in zip(seg.persons, carved) if c.num_occupied > 0]
    return ReconstructedFrameSet(persons, labels, {"segment": 1e3 * (t1 - t0), "carve": 1e3 * (t2 - t1)})


def pelvis(joints_m: np.ndarray) -> np.ndarray:
    return (joints_m[JOINT_NAMES.index("l_hip")] + joints_m[JOINT_NAMES.index("r_hip")]) / 2


def person_nearest(persons: list[CarvedPerson], point_m: np.ndarray, max_distance_m: float = 0.6) -> CarvedPerson | None:
    """The carved person whose centroid lies nearest a point on the floor plane (the true
    pelvis, when matching a reconstruction to ground truth)."""
    best, best_d = None, max_distance_m
    for p in persons:
        d = float(np.hypot(*(np.asarray(p.person.centroid_m)[:2] - np.asarray(point_m)[:2])))
        if d <= best_d:
            best, best_d = p, d
    return best


def _turn(points_m: np.ndarray, yaw_rad: float, pivot_m) -> np.ndarray:
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    p = np.array(points_m, dtype=np.float64, copy=True)
    x, y = p[..., 0] - pivot_m[0], p[..., 1] - pivot_m[1]
    p[..., 0] = c * x - s * y + pivot_m[0]
    p[..., 1] = s * x + c * y + pivot_m[1]
    return p


def to_turned(points_m: np.ndarray, yaw_rad: float, pivot_m) -> np.ndarray:
    """World points into the frame of a person turned to its canonical heading."""
    return _turn(points_m, -yaw_rad, pivot_m)


def from_turned(points_m: np.ndarray, yaw_rad: float, pivot_m) -> np.ndarray:
    """Points of the turned frame back into the world."""
    return _turn(points_m, yaw_rad, pivot_m)


@dataclass
class CanonicalPerson:
    """A carved person turned so that its shoulder axis runs along x (see heading.h)."""

    carved: _core.CarveResult
    yaw_rad: float
    pivot_m: np.ndarray


def canonical(carved: _core.CarveResult) -> CanonicalPerson:
    yaw, pivot = _core.estimate_heading(carved)
    return CanonicalPerson(_core.turn_to_heading(carved, yaw, pivot), float(yaw), np.asarray(pivot))
