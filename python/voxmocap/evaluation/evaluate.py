"""`voxmocap evaluate MODEL DATASET`: skeletons of a dataset against its true joints."""

from __future__ import annotations

import json
import logging
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from voxmocap import _core
from voxmocap.tracking.skeleton_tracker import FrameSetSkeletons, SkeletonTracker, follows
from voxmocap.export.stream import person_from_arrays
from voxmocap.io.dataset import Dataset, DatasetError
from voxmocap.io.files import write_json_atomic
from voxmocap.evaluation.metrics import ORIENTATIONS, Summary, confusion_matrix, joint_errors, orientation_to_sensor
from voxmocap.io.model_file import ForestModel
from voxmocap.terminal import Progress
from voxmocap.tracking.reconstruction import from_turned, pelvis, to_turned
from voxmocap.skeleton import NUM_JOINTS, NUM_PARTS

log = logging.getLogger(__name__)


@dataclass
class FrameRecord:
    sequence: str
    frame: int
    truth_m: np.ndarray
    estimate_m: np.ndarray
    timings_ms: dict
    confusion: np.ndarray | None = None
    confidence: np.ndarray | None = None     # (13,) of the estimate, 0 where not found
    timestamp_us: int = 0
    persons: list = field(default_factory=list)   # every skeleton of the frame set (export.PersonSkeleton)
    followed: list | None = None    # the earlier headings its half turns followed (SkeletonTracker.process)


@dataclass
class SkippedFrame:
    """A frame left out because its files could not be read (missing, truncated, corrupt)."""

    sequence: str
    frame: int
    error: str

    def to_dict(self) -> dict:
        return {"sequence": self.sequence, "frame": self.frame, "error": self.error}


@dataclass
class Evaluation:
    method: str
    records: list[FrameRecord]
    reference_sensor: str
    sensor_centres: dict = field(default_factory=dict)
    skipped: list[SkippedFrame] = field(default_factory=list)

    def errors(self, mask=None) -> np.ndarray:
        recs = self.records if mask is None else [r for r, m in zip(self.records, mask) if m]
        if not recs:
            return np.zeros((0, NUM_JOINTS))
        return joint_errors(np.stack([r.estimate_m for r in recs]), np.stack([r.truth_m for r in recs]))

    def confidences(self) -> np.ndarray:
        """(F, 13) the estimates' joint confidences (0 where a frame had no estimate)."""
        if not self.records:
            return np.zeros((0, NUM_JOINTS))
        return np.stack([r.confidence if r.confidence is not None else np.zeros(NUM_JOINTS) for r in self.records])

    def orientations(self, sensor: str | None = None) -> np.ndarray:
        centre = self.sensor_centres[sensor or self.reference_sensor]
        truths = np.stack([r.truth_m for r in self.records])
        return orientation_to_sensor(truths, centre)

    def summary(self) -> dict:
        out = {"method": self.method, "overall": Summary.of(self.errors()).to_dict()}
        orient = self.orientations()
        out["by_orientation"] = {
            o: Summary.of(self.errors(orient == o)).to_dict() for o in ORIENTATIONS if np.any(orient == o)}
        out["reference_sensor"] = self.reference_sensor
        out["skipped_frames"] = {"count": len(self.skipped), "frames": [k.to_dict() for k in self.skipped]}
        seqs = sorted({r.sequence for r in self.records})
        out["by_sequence"] = {s: Summary.of(self.errors([r.sequence == s for r in self.records])).to_dict()
                              for s in seqs}
        stages = sorted({k for r in self.records for k in r.timings_ms})
        out["timings_ms_median"] = {k: round(float(np.median([r.timings_ms.get(k, 0.0) for r in self.records])), 3)
                                    for k in stages}
        conf = [r.confusion for r in self.records if r.confusion is not None]
        if conf:
            total = np.sum(conf, axis=0)
            labelled = total[1:, :]
            out["voxel_accuracy"] = round(float(np.trace(total[1:, 1:]) / max(1, labelled.sum())), 4)
            out["confusion"] = total.tolist()
        return out


def evaluate_fused(model: ForestModel, dataset: Dataset, frame_step: int = 1, sequences: list[str] | None = None,
                   progress: bool = True, threads: int = 1, with_confusion: bool = True,
                   limb_repair: _core.LimbRepairConfig | None = None, strict: bool = False) -> Evaluation:
    """The fused voxel method on every frame_step-th frame of the dataset. One frame at a time
    by default: each stage uses both cores itself, and its timings then mean something.

    A frame whose depth cannot be read (a missing, truncated or corrupt PNG) is skipped and
    listed in Evaluation.skipped (and the summary's skipped_frames); strict=True raises the
    DatasetError instead. A frame with some true joints unknown is scored on the others."""
    tracker = SkeletonTracker(dataset.rig, dataset.backgrounds(), model, keep_voxels=with_confusion,
                              limb_repair=limb_repair)
    seqs = [dataset.sequence(n) for n in (sequences or dataset.sequence_names)]
    seqs = [s for s in seqs if s.joints_m is not None]
    bar = Progress(sum(len(range(0, s.num_frames, frame_step)) for s in seqs), "evaluate", enabled=progress)
    bar_lock = threading.Lock()

    def one(seq, f: int,
            earlier: FrameSetSkeletons | None) -> tuple[FrameRecord | SkippedFrame, FrameSetSkeletons | None]:
        truth = seq.joints_m[f]
        try:
            depths = seq.depth(f)
        except DatasetError as e:
            if strict:
                raise
            return SkippedFrame(seq.name, f, str(e)), None
        result = tracker.process(depths, earlier)
        estimate = np.full((NUM_JOINTS, 3), np.nan)
        confidence = np.zeros(NUM_JOINTS)
        confusion = None
        persons = [person_from_arrays(s.person_id, s.joints_m, s.confidence, s.found) for s in result.skeletons]
        known = ~np.isnan(truth).any(axis=1)
        if result.skeletons and known.any():
            target = _truth_centre(truth, known)
            best = min(result.skeletons, key=lambda s: _distance_to(s, target))
            estimate = best.joints_m
            confidence = np.where(np.asarray(best.found, dtype=bool), best.confidence, 0.0)
            # Labels propagate from every joint: only a frame whose truth is complete has them.
            if with_confusion and best.carved is not None and known.all():
                truth_grid = to_turned(truth, best.yaw_rad, best.pivot_m) if tracker.canonical_heading else truth
                parts, _, _ = _core.propagate_labels(best.carved, np.ascontiguousarray(truth_grid))
                confusion = confusion_matrix(parts, best.posteriors.argmax(axis=1), NUM_PARTS)
        record = FrameRecord(seq.name, f, truth, estimate, result.timings_ms, confusion, confidence,
                             int(seq.frame_times_us[f]), persons, earlier.headings if earlier is not None else None)
        return record, result

    def run_sequence(seq) -> list:
        # In frame order: each frame set follows the headings and legs of the one before it,
        # as live capture does (tracking.skeleton_tracker.follows).
        out, earlier, previous_us = [], None, None
        for f in range(0, seq.num_frames, frame_step):
            timestamp_us = int(seq.frame_times_us[f])
            record, result = one(seq, f, earlier if follows(previous_us, timestamp_us) else None)
            if result is not None:
                earlier, previous_us = result, timestamp_us
            out.append(record)
            with bar_lock:
                bar.update()
        return out

    records, skipped = [], []
    with ThreadPoolExecutor(max_workers=threads) as pool:
        for rs in pool.map(run_sequence, seqs):
            for r in rs:
                (skipped if isinstance(r, SkippedFrame) else records).append(r)
    bar.close()
    for k in skipped:
        log.warning("skipped %s frame %d: %s", k.sequence, k.frame, k.error)
    centres = {s.name: np.asarray(s.centre_m) for s in dataset.rig.sensors}
    return Evaluation("fused voxels", records, dataset.sensors[0], centres, skipped)


def _truth_centre(truth_m: np.ndarray, known: np.ndarray) -> np.ndarray:
    """Where the true person stands: the pelvis, or the known joints' mean without both hips."""
    centre = pelvis(truth_m)
    return centre if np.all(np.isfinite(centre)) else np.nanmean(truth_m[known], axis=0)


def _distance_to(skeleton, point_m: np.ndarray) -> float:
    j = skeleton.joints_m
    found = ~np.isnan(j).any(axis=1)
    if not found.any():
        return float("inf")
    return float(np.linalg.norm(np.nanmean(j[found], axis=0)[:2] - point_m[:2]))


def skeleton_frames(evaluation: Evaluation) -> list:
    """Every evaluated frame set's skeletons as skeleton-stream frames (voxmocap.export)."""
    from voxmocap.export import SkeletonFrame

    sensors = list(evaluation.sensor_centres)
    return [SkeletonFrame(r.timestamp_us, r.frame, r.persons, sensors, r.sequence) for r in evaluation.records]


WORST_MISSING_M = 0.5   # a joint not found counts as this far off when ranking frames


def worst_frames(evaluation: Evaluation, model: ForestModel, dataset: Dataset, count: int = 4,
                 limb_repair: _core.LimbRepairConfig | None = None) -> list[dict]:
    """The `count` frames of largest mean joint error (a joint not found counting 0.5 m),
    tracked again with their voxels: per frame the voxel centres in the world, the predicted
    parts, the estimate, the truth and a title (the report draws them)."""
    errors = evaluation.errors()
    if not len(errors):
        return []
    score = np.nanmean(np.where(np.isinf(errors), WORST_MISSING_M, errors), axis=1)
    score = np.where(np.isnan(score), -1.0, score)
    picked = [int(i) for i in np.argsort(-score, kind="stable")[:count] if score[i] >= 0]
    tracker = SkeletonTracker(dataset.rig, dataset.backgrounds(), model, keep_voxels=True, limb_repair=limb_repair)
    out = []
    for i in picked:
        r = evaluation.records[i]
        result = tracker.process(dataset.sequence(r.sequence).depth(r.frame), r.followed)
        frame = {"estimate_m": r.estimate_m, "truth_m": r.truth_m,
                 "title": f"{r.sequence} frame {r.frame}: {1000 * score[i]:.0f} mm"}
        if result.skeletons:
            best = min(result.skeletons, key=lambda s: _distance_to(s, pelvis(r.truth_m)))
            if best.carved is not None:
                centres = best.carved.centres_m.astype(np.float64)
                if tracker.canonical_heading:
                    centres = from_turned(centres, best.yaw_rad, best.pivot_m)
                frame.update(voxels_m=centres, parts=best.posteriors.argmax(axis=1))
        out.append(frame)
    return out


def write_results(path: str | Path, summaries: dict) -> None:
    write_json_atomic(path, summaries)
