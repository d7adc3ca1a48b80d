"""Fitting a model's mode-to-joint corrections (tracking/joint_corrections.py) on held-out
dataset folders: frames the forest never saw, of motions like its training motions.

On its own training frames the forest labels nearly every voxel right, so the modes sit
where a well-labelled part puts them; on frames it never saw its labels are noisier and the
modes drift (an elbow further into its bend, a wrist further out along the hand). Fitted on
held-out frames the corrections match what capture meets. The model's forest, mean shift
and limb repairs are kept; only its offsets change."""

from __future__ import annotations

import numpy as np

from voxmocap.evaluation.calibrate_confidence import refuse_training_datasets
from voxmocap.io.dataset import Dataset
from voxmocap.tracking.confidence_calibration import PROVENANCE_KEY as CONFIDENCE_KEY
from voxmocap.tracking.joint_corrections import (PROVENANCE_KEY, fit_joint_offsets, limb_repair_of_model,
                                                 mean_shift_of_model, modes_of_frames, pull_matrix)
from voxmocap.training.train import label_frames

FITTED_ON_KEY = "joint_offsets_fitted_on"
# Frames the fit uses at most, spread evenly over the folders' frames (the demo's 20 held-out
# sequences carve ~300; twice as many gave the same benchmark figures within 0.2 mm).
MAX_FRAMES = 400


def fit_offsets_on_held_out(model, datasets: list[Dataset], description: str, max_frames: int = MAX_FRAMES,
                            progress: bool = False) -> dict:
    """Refits `model`'s joint offsets on dataset folders with true joints that it was not
    trained on, and records `description` beside them. Returns {frames, joints (corrected),
    moved_m: the largest change of any joint's constant or pull, stale_confidence: whether
    the model carries a confidence calibration fitted with the old offsets}."""
    if not model.provenance.get("canonical_heading", False):
        raise ValueError("fit offsets: the model was trained without the canonical heading; its corrections "
                         "are defined in the turned frame of a canonical-heading model")
    refuse_training_datasets(model, datasets, "fit its corrections on frames the forest never saw (on its training "
                             "frames the modes sit where well-labelled parts put them, not where capture finds them)")
    frames = []
    for ds in datasets:
        frames += label_frames(ds, progress=progress)
    if not frames:
        raise ValueError("fit offsets: the datasets have no frames with a carved person at true joints")
    modes, truths = modes_of_frames(model, frames, mean_shift_of_model(model), max_frames=max_frames,
                                    limb_repair=limb_repair_of_model(model))
    old = model.provenance.get(PROVENANCE_KEY) or {}
    new = fit_joint_offsets(modes, truths)
    model.update_provenance({PROVENANCE_KEY: new, FITTED_ON_KEY: description})
    return {"frames": int(len(modes)), "joints": len(new), "moved_m": _largest_change(old, new),
            "stale_confidence": CONFIDENCE_KEY in model.provenance}


def _terms(o: dict | None) -> np.ndarray:
    o = o or {}
    return np.concatenate([np.asarray(o.get("constant_m", (0.0, 0.0, 0.0)), dtype=np.float64),
                           pull_matrix(o.get("pull_m", 0.0)).ravel(), pull_matrix(o.get("child_pull_m", 0.0)).ravel()])


def _largest_change(old: dict, new: dict) -> float:
    names = set(old) | set(new)
    return max((float(np.abs(_terms(new.get(n)) - _terms(old.get(n))).max()) for n in names), default=0.0)
