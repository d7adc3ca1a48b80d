"""Calibrating a model's joint confidence on held-out dataset folders with true joints: they
are evaluated as `voxmocap evaluate` does and the curves of tracking/confidence_calibration.py
fitted on what they give."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from voxmocap.evaluation.evaluate import evaluate_fused
from voxmocap.evaluation.report import reliability_table
from voxmocap.tracking.confidence_calibration import (FITTED_ON_KEY, PROVENANCE_KEY, apply_confidence_calibration,
                                                      fit_confidence_calibration)
from voxmocap.tracking.joint_corrections import limb_repair_of_model


def trained_on(model) -> set[Path]:
    """The dataset folders a model's provenance says it was trained on (resolved)."""
    out = set()
    for d in model.provenance.get("datasets", []) or []:
        path = d.get("dataset") if isinstance(d, dict) else d
        if isinstance(path, str):
            out.add(Path(path).resolve())
    return out


def refuse_training_datasets(model, datasets, why: str) -> None:
    """ValueError naming the first dataset folder the model was trained on, and why not."""
    seen = trained_on(model)
    for ds in datasets:
        if Path(ds.path).resolve() in seen:
            raise ValueError(f"{ds.path}: the model was trained on this dataset; {why}")


def calibrate_model(model, datasets, description: str, progress: bool = False) -> dict:
    """Fits the curves of `model` on dataset folders with true joints (evaluated as `voxmocap
    evaluate` does, through the model's settings but with its confidences unmapped) and
    stores them in its provenance. Returns the reliability before and after on those frames
    (report.reliability_table) and how many frames it used."""
    refuse_training_datasets(model, datasets, "its confidence must be calibrated on frames the forest never saw "
                             "(on its own training frames nearly every joint is right, and every confidence would "
                             "map to about 0.95)")
    model.update_provenance({}, remove=(PROVENANCE_KEY, FITTED_ON_KEY))
    confidences, errors = [], []
    for ds in datasets:
        ev = evaluate_fused(model, ds, progress=progress, with_confusion=False, limb_repair=limb_repair_of_model(model))
        if ev.records:
            confidences.append(ev.confidences())
            errors.append(ev.errors())
    if not confidences:
        raise ValueError("calibrate_model: the datasets have no frames with true joints")
    confidence, error = np.concatenate(confidences), np.concatenate(errors)
    curves = fit_confidence_calibration(confidence, error)
    model.update_provenance({PROVENANCE_KEY: curves, FITTED_ON_KEY: description})
    return {"frames": int(len(error)), "before": reliability_table(confidence, error),
            "after": reliability_table(apply_confidence_calibration(confidence, curves), error)}
