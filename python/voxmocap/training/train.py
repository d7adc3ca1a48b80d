"""Training the voxel forest from dataset folders: carve every frame, label its voxels by
propagation from the true joints (paper, section V), and train; k-fold cross-validation."""

from __future__ import annotations

import json
import logging
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from voxmocap import _core
from voxmocap.io.dataset import Dataset, DatasetError, Sequence
from voxmocap.io.files import write_json_atomic
from voxmocap.io.model_file import ForestModel
from voxmocap.training.forest import ForestConfig, train_forest
from voxmocap.terminal import Progress
from voxmocap.tracking.heading import FOREST_SIGN, HEADING_SIGN_KEY, turn_with_truth
from voxmocap.tracking.joint_corrections import (LIMB_REPAIR_KEY, MEAN_SHIFT_KEY, PROVENANCE_KEY as OFFSETS_KEY, fit_joint_offsets,
                                    fused_mean_shift, limb_repair_to_dict, mean_shift_to_dict, modes_of_frames)
from voxmocap.tracking.reconstruction import ReconstructionConfig, person_nearest, pelvis, reconstruct, to_turned
from voxmocap.skeleton import MIRRORED_PART

log = logging.getLogger("voxmocap.training.train")


@dataclass
class LabelledFrame:
    """A carved person with propagated part labels: one training (or test) frame."""

    sequence: str
    frame: int
    carved: _core.CarveResult
    labels: np.ndarray           # (N,) part per occupied voxel, 0 = unreached
    joints_m: np.ndarray         # (13, 3) truth

    @property
    def occupancy(self) -> np.ndarray:
        return self.carved.occupancy

    @property
    def indices(self) -> np.ndarray:
        return self.carved.indices

    @property
    def position_reference(self) -> tuple[int, int, int]:
        return tuple(int(v) for v in _core.position_reference(self.carved))


def label_frame(dataset: Dataset, sequence: Sequence, frame: int,
                config: ReconstructionConfig | None = None, canonical_heading: bool = True) -> LabelledFrame | None:
    """Carves one frame set and labels the person at the true pelvis; None when the frame
    has no true skeleton or nobody was carved there. With canonical_heading the person is
    first turned to its canonical heading, facing -y by the true joints (heading.py), and
    the joints with it."""
    if sequence.joints_m is None:
        return None
    truth = sequence.joints_m[frame]
    if np.isnan(truth).any():
        return None
    rec = reconstruct(dataset.rig, dataset.backgrounds(), sequence.depth(frame), config)
    person = person_nearest(rec.persons, pelvis(truth))
    if person is None:
        return None
    carved = person.carved
    if canonical_heading:
        carved, yaw, pivot = turn_with_truth(carved, truth)
        truth = to_turned(truth, yaw, pivot)
    parts, _, _ = _core.propagate_labels(carved, np.ascontiguousarray(truth))
    return LabelledFrame(sequence.name, frame, carved, parts, truth)


def label_frames(dataset: Dataset, sequences: list[str] | None = None, frame_step: int = 1,
                 config: ReconstructionConfig | None = None, progress: bool = True,
                 threads: int = 2, canonical_heading: bool = True, strict: bool = False,
                 skipped: list[dict] | None = None) -> list[LabelledFrame]:
    """Every frame_step-th frame of the sequences, carved and labelled, on both cores
    (the engine releases the GIL). A frame whose depth cannot be read (missing, truncated,
    corrupt) is left out and appended to `skipped` as {sequence, frame, error}; strict=True
    raises the DatasetError instead."""
    seqs = [dataset.sequence(n) for n in (sequences or dataset.sequence_names)]
    dataset.backgrounds()  # once, before the threads
    jobs = [(s, f) for s in seqs for f in range(0, s.num_frames, frame_step)]
    bar = Progress(len(jobs), "carve + label", enabled=progress)
    out: list[LabelledFrame | None] = []

    def one(job):
        try:
            return label_frame(dataset, job[0], job[1], config, canonical_heading)
        except DatasetError as e:
            if strict:
                raise
            return {"sequence": job[0].name, "frame": job[1], "error": str(e)}

    bad = []
    with ThreadPoolExecutor(max_workers=threads) as pool:
        for result in pool.map(one, jobs):
            (bad if isinstance(result, dict) else out).append(result)
            bar.update()
    bar.close()
    for k in bad:
        log.warning("skipped %s frame %d: %s", k["sequence"], k["frame"], k["error"])
    if skipped is not None:
        skipped.extend(bad)
    jobs = [j for j in jobs if not any(k["sequence"] == j[0].name and k["frame"] == j[1] for k in bad)]
    frames = [f for f in out if f is not None and f.labels.size > 0]
    if len(frames) < len(jobs):
        log.info("label_frames: %d of %d frames had no carved person at the truth", len(jobs) - len(frames), len(jobs))
    return frames


def mirrored(occupancy: np.ndarray, indices: np.ndarray, labels: np.ndarray, position_reference=None):
    """A training frame of the turned frame reflected left to right: x -> -x (the body faces
    -y there, so x runs from its right to its left), each label swapped for its mirror part
    (and the position reference reflected with the grid). The reflection of a carving is the
    carving of the reflected scene, so this doubles the poses without rendering and gives
    each side the other's."""
    nx = occupancy.shape[0]
    occ = np.ascontiguousarray(occupancy[::-1])
    idx = np.array(indices, dtype=np.int32, copy=True)
    idx[:, 0] = nx - 1 - idx[:, 0]
    out = (occ, idx, _mirrored_labels(labels))
    if position_reference is None:
        return out
    return out + (_mirrored_reference(nx, position_reference),)


def _mirrored_labels(labels: np.ndarray) -> np.ndarray:
    return np.asarray(MIRRORED_PART, dtype=np.uint8)[labels]


def _mirrored_reference(nx: int, reference):
    rx, ry, rz = reference
    return (nx - 1 - int(rx), int(ry), int(rz))


def mirrored_view(occupancy: np.ndarray, indices: np.ndarray, labels: np.ndarray, position_reference):
    """`mirrored` as the trainer takes it without copying the grid and the indices (the
    engine reflects them; only the labels are new): (occupancy, indices, labels, reference,
    True). Trains the same forest, to the byte, as the copies `mirrored` makes."""
    return (occupancy, indices, _mirrored_labels(labels), _mirrored_reference(occupancy.shape[0], position_reference),
            True)


def train_on_frames(frames: list[LabelledFrame], config: ForestConfig, provenance: dict | None = None,
                    progress: bool = True, canonical_heading: bool = True, mirror: bool = False,
                    fit_offsets: bool = True) -> ForestModel:
    """mirror: also train on every frame reflected left to right (`mirrored`); only in the
    canonical heading, where x is the body's left-right axis. fit_offsets=False leaves the
    joint corrections to a fit on held-out frames (held_out_offsets.py), which is better."""
    if not frames:
        raise ValueError("train: no labelled frames (no skeletons in the data, or nobody carved)")
    if mirror and not canonical_heading:
        raise ValueError("train: mirroring needs the canonical heading (x must be the body's left-right axis)")
    usable = [(f.occupancy, f.indices[f.labels > 0], f.labels[f.labels > 0], f.position_reference) for f in frames]
    usable = [u for u in usable if len(u[2]) > 0]
    if mirror:
        usable += [mirrored_view(*u) for u in usable]
    bar = Progress(config.num_trees * (config.max_depth + 1), "train", enabled=progress)  # levels 0..max_depth

    def report(p):
        bar.update(0 if getattr(p, "message", "") == "" else 1, getattr(p, "message", "")[:60])

    # The capture must turn people the way training did: the model carries it.
    provenance = {**(provenance or {}), "canonical_heading": canonical_heading, "mirrored": mirror}
    if canonical_heading:
        provenance[HEADING_SIGN_KEY] = FOREST_SIGN
    model = train_forest(usable, config, progress=report, provenance=provenance)
    bar.close()
    if canonical_heading:
        # The mode-to-joint corrections, on the training frames (joint_corrections.py), with the
        # mean shift and limb repairs that capture will then use (the model carries all three).
        mean_shift, limb_repair = fused_mean_shift(), _core.LimbRepairConfig()
        if fit_offsets:
            modes, truths = modes_of_frames(model, frames, mean_shift, limb_repair=limb_repair)
            provenance[OFFSETS_KEY] = fit_joint_offsets(modes, truths)
        provenance[MEAN_SHIFT_KEY] = mean_shift_to_dict(mean_shift)
        provenance[LIMB_REPAIR_KEY] = limb_repair_to_dict(limb_repair)
        model._core.provenance_json = json.dumps(provenance, sort_keys=True)
    return model


def train_dataset(dataset_paths: list[str | Path], config: ForestConfig | None = None,
                  frame_step: int = 1, progress: bool = True,
                  reconstruction: ReconstructionConfig | None = None) -> tuple[ForestModel, list[LabelledFrame]]:
    """Trains on every sequence of the given datasets."""
    config = config or ForestConfig()
    frames = []
    sources = []
    for path in dataset_paths:
        ds = Dataset(path)
        frames += label_frames(ds, frame_step=frame_step, config=reconstruction, progress=progress)
        sources.append({"dataset": str(Path(path).resolve()), "sequences": ds.sequence_names,
                        "provenance": ds.provenance.get("generator", "external")})
    provenance = {"datasets": sources, "frame_step": frame_step, "frames": len(frames),
                  "voxels": int(sum(int((f.labels > 0).sum()) for f in frames))}
    return train_on_frames(frames, config, provenance, progress), frames


def voxel_accuracy(model: ForestModel, frames: list[LabelledFrame]) -> tuple[float, np.ndarray]:
    """Share of labelled voxels whose predicted part is the propagated one, and the
    confusion matrix (rows truth, columns prediction)."""
    from voxmocap.evaluation.metrics import confusion_matrix

    total = np.zeros((_core.NUM_PARTS, _core.NUM_PARTS), dtype=np.int64)
    for f in frames:
        keep = f.labels > 0
        _, predicted = model.predict_carved(f.carved, np.ascontiguousarray(f.indices[keep]))
        total += confusion_matrix(f.labels[keep], predicted)
    return float(np.trace(total) / max(1, total.sum())), total


def cross_validate(frames: list[LabelledFrame], config: ForestConfig, folds: int = 3,
                   progress: bool = True, mirror: bool = False) -> dict:
    """k-fold cross-validation by sequence (the paper used 3 folds): each fold trains on
    the other sequences and tests on its own; returns per-fold accuracy and the best fold."""
    sequences = sorted({f.sequence for f in frames})
    if len(sequences) < folds:
        raise ValueError(f"cross_validate: {folds} folds need at least {folds} sequences, got {len(sequences)}")
    groups = [sequences[i::folds] for i in range(folds)]
    results = []
    for k, held_out in enumerate(groups):
        train = [f for f in frames if f.sequence not in held_out]
        test = [f for f in frames if f.sequence in held_out]
        model = train_on_frames(train, config, {"fold": k, "held_out": held_out}, progress, mirror=mirror)
        accuracy, _ = voxel_accuracy(model, test)
        results.append({"fold": k, "held_out": held_out, "voxel_accuracy": accuracy})
        log.info("fold %d: voxel accuracy %.4f on %s", k, accuracy, held_out)
    best = max(results, key=lambda r: r["voxel_accuracy"])
    return {"folds": results, "best_fold": best["fold"],
            "mean_voxel_accuracy": float(np.mean([r["voxel_accuracy"] for r in results]))}


def save_json(path: str | Path, data: dict) -> None:
    write_json_atomic(path, data)
