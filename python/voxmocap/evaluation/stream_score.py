"""A skeleton stream (what live capture writes, or `voxmocap evaluate --save-skeletons`)
scored against a dataset's true joints: `voxmocap score SKELETONS DATASET`.

Each line is matched to the dataset frame of its time: the frame whose frame set would
carry that timestamp (the earliest sensor timestamp plus that sensor's time offset, as
synchronisation stamps a set), within half a frame period. A line that names its sequence
is looked up there; otherwise in the sequence given (default: the first, which is what a
capture from the dataset or the simulated sensors plays). The person nearest the true one
is scored, as `voxmocap evaluate` does, so a stream written from a dataset scores as the
evaluation that wrote it."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from voxmocap.evaluation.evaluate import Evaluation, FrameRecord, _distance_to, _truth_centre
from voxmocap.export.stream import StreamContents
from voxmocap.io.dataset import Dataset, Sequence
from voxmocap.skeleton import NUM_JOINTS


@dataclass
class StreamScore:
    evaluation: Evaluation
    lines: int                       # lines read
    unmatched: int                   # lines with no dataset frame at their time
    frames_without_line: dict = field(default_factory=dict)   # per sequence, frames no line matched

    def coverage(self) -> dict:
        return {"lines": self.lines, "scored": len(self.evaluation.records), "unmatched_lines": self.unmatched,
                "frames_without_line": {k: len(v) for k, v in self.frames_without_line.items()}}


def frame_set_times_us(sequence: Sequence) -> np.ndarray:
    """(F,) each frame's frame-set timestamp on the rig clock."""
    offsets = np.array([s.time_offset_us for s in sequence.dataset.rig.sensors], dtype=np.int64)
    return (sequence.timestamps_us + offsets[None, :]).min(axis=1)


def score_stream(stream: StreamContents, dataset: Dataset, sequence: str | None = None) -> StreamScore:
    default = dataset.sequence(sequence or dataset.sequence_names[0])
    half_period_us = 0.5e6 / dataset.frame_rate_hz
    cache: dict[str, tuple[Sequence, np.ndarray]] = {}

    def lookup(name: str) -> tuple[Sequence, np.ndarray]:
        if name not in cache:
            seq = default if name == default.name else dataset.sequence(name)
            cache[name] = (seq, frame_set_times_us(seq))
        return cache[name]

    records, unmatched, used = [], 0, {}
    for line in stream.frames:
        seq, times = lookup(line.sequence or default.name)
        if seq.joints_m is None or not len(times):
            unmatched += 1
            continue
        f = int(np.argmin(np.abs(times - line.timestamp_us)))
        if abs(int(times[f]) - line.timestamp_us) > half_period_us or f in used.setdefault(seq.name, set()):
            unmatched += 1
            continue
        used[seq.name].add(f)
        truth = seq.joints_m[f]
        known = ~np.isnan(truth).any(axis=1)
        estimate, confidence = np.full((NUM_JOINTS, 3), np.nan), np.zeros(NUM_JOINTS)
        if line.persons and known.any():
            target = _truth_centre(truth, known)
            best = min(line.persons, key=lambda p: _distance_to(p, target))
            estimate, confidence = best.joints_m, best.confidence
        records.append(FrameRecord(seq.name, f, truth, estimate, {}, None, confidence, line.timestamp_us,
                                   list(line.persons)))
    missing = {}
    for name, (seq, _) in cache.items():
        if seq.joints_m is not None:
            missing[name] = sorted(set(range(seq.num_frames)) - used.get(name, set()))
    centres = {s.name: np.asarray(s.centre_m) for s in dataset.rig.sensors}
    evaluation = Evaluation("skeleton stream", records, dataset.sensors[0], centres)
    return StreamScore(evaluation, len(stream.frames), unmatched, missing)
