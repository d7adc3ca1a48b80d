"""`voxmocap calibrate-confidence MODEL DATASET... --out model.vxf`: a model whose joint
confidences mean what they say, fitted on held-out dataset folders with true joints
(tracking/confidence_calibration.py)."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_parser(sub) -> None:
    p = sub.add_parser("calibrate-confidence",
                       help="map a model's joint confidences to the share within 10 cm, on held-out datasets")
    p.add_argument("model")
    p.add_argument("datasets", nargs="+",
                   help="dataset folders with true joints that the model did not train on, in rigs and "
                        "sensors like those it will capture with (voxmocap simulate --rig rig.json)")
    p.add_argument("--out", help="model file to write (default: MODEL itself)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from voxmocap.io.dataset import Dataset
    from voxmocap.io.model_file import load_forest
    from voxmocap.evaluation.calibrate_confidence import calibrate_model

    model = load_forest(args.model)
    datasets = [Dataset(Path(d)) for d in args.datasets]
    report = calibrate_model(model, datasets, "voxmocap calibrate-confidence: " + ", ".join(args.datasets))
    out = args.out or args.model
    model.save(out)
    before, after = report["before"], report["after"]
    print(f"{report['frames']} frame sets, {after['found']} joints found: expected calibration error "
          f"{before['expected_calibration_error']:.3f} -> {after['expected_calibration_error']:.3f} on them "
          f"(0: a confidence of 0.9 is right 9 times in 10); {out}")
    return 0
