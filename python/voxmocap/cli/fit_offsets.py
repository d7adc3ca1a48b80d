"""`voxmocap fit-offsets MODEL DATASET... --out model.vxf`: a model's mode-to-joint
corrections refitted on held-out dataset folders (training/held_out_offsets.py)."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_parser(sub) -> None:
    p = sub.add_parser("fit-offsets",
                       help="refit a model's mode-to-joint corrections on held-out datasets of its training motions")
    p.add_argument("model")
    p.add_argument("datasets", nargs="+",
                   help="dataset folders with true joints that the model did not train on: other sequences of "
                        "motions like the training ones (voxmocap simulate with another --seed)")
    p.add_argument("--out", help="model file to write (default: MODEL itself)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from voxmocap.io.dataset import Dataset
    from voxmocap.io.model_file import load_forest

    model = load_forest(args.model)
    fit_and_report(model, [Dataset(Path(d)) for d in args.datasets],
                   "voxmocap fit-offsets: " + ", ".join(args.datasets), progress=not args.quiet)
    out = args.out or args.model
    model.save(out)
    print(f"model written: {out}")
    return 0


def fit_and_report(model, datasets, description: str, progress: bool, print_fn=print) -> dict:
    """The fit, and what a user needs to know of it (shared with `voxmocap train --offsets-on`)."""
    from voxmocap.training.held_out_offsets import fit_offsets_on_held_out

    report = fit_offsets_on_held_out(model, datasets, description, progress=progress)
    print_fn(f"joint corrections fitted on {report['frames']} held-out frames: {report['joints']} joints corrected, "
             f"no term moved by more than {report['moved_m'] * 1000:.0f} mm")
    if report["stale_confidence"]:
        print_fn("the model's confidence calibration was fitted with the old corrections: run voxmocap "
                 "calibrate-confidence on it again")
    return report
