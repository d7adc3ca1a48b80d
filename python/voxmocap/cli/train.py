"""`voxmocap train DATASET... --out model.vxf`: the voxel forest from dataset folders."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

# `voxmocap train`'s share of position tests when neither the flag nor --forest-config sets
# one (the raw ForestConfig keeps 0, the paper's feature alone, for frames without references).
TRAIN_POSITION_SHARE = 0.1


def add_parser(sub) -> None:
    p = sub.add_parser("train", help="train the voxel forest on dataset folders")
    p.add_argument("datasets", nargs="+")
    p.add_argument("--out", default="model.vxf", help="model file to write")
    p.add_argument("--forest-config", help="JSON file of ForestConfig fields")
    p.add_argument("--trees", type=int, dest="num_trees")
    p.add_argument("--depth", type=int, dest="max_depth")
    p.add_argument("--candidates", type=int, dest="num_candidates")
    p.add_argument("--test-family", choices=["subset", "threshold"])
    p.add_argument("--subsample", type=float, dest="subsample_fraction",
                   help="share of each frame's voxels a tree trains on (paper: 0.15)")
    p.add_argument("--min-samples-leaf", type=int, dest="min_samples_leaf")
    p.add_argument("--position-share", type=float, dest="position_share",
                   help="share of candidates that test the voxel's place in the person's frame "
                        f"(default {TRAIN_POSITION_SHARE}; 0 = the paper's occupancy feature alone)")
    p.add_argument("--mirror", action="store_true",
                   help="also train on every frame reflected left to right (twice the poses)")
    p.add_argument("--seed", type=int)
    p.add_argument("--frame-step", type=int, default=1, help="use every k-th frame")
    p.add_argument("--folds", type=int, default=1, help="k-fold cross-validation by sequence first")
    p.add_argument("--offsets-on", nargs="+", metavar="DATASET",
                   help="fit the mode-to-joint corrections on these held-out folders (other sequences of the "
                        "training motions) instead of the training frames: closer to what capture meets")
    p.add_argument("--strict", action="store_true",
                   help="stop at the first frame that cannot be read (default: skip it, count it and list it)")
    p.set_defaults(func=run)


def forest_config(args: argparse.Namespace):
    """The ForestConfig of --forest-config, with the flags given on top."""
    from voxmocap.training.forest import ForestConfig

    given = json.loads(Path(args.forest_config).read_text()) if args.forest_config else {}
    config = ForestConfig.from_json(json.dumps(given))
    if "position_share" not in given:
        config.position_share = TRAIN_POSITION_SHARE
    for key in ("num_trees", "max_depth", "num_candidates", "seed", "subsample_fraction", "min_samples_leaf",
                "position_share"):
        value = getattr(args, key, None)
        if value is not None:
            setattr(config, key, value)
    if getattr(args, "test_family", None):
        config.test_family = args.test_family
    return config


def run(args: argparse.Namespace) -> int:
    from voxmocap.io.dataset import Dataset
    from voxmocap.training.train import cross_validate, label_frames, train_on_frames

    config = forest_config(args)
    overlap = {str(Path(d).resolve()) for d in args.offsets_on or []} & {str(Path(d).resolve()) for d in args.datasets}
    if overlap:  # before training, not after it
        raise ValueError(f"--offsets-on {', '.join(sorted(overlap))}: also a training dataset; the corrections must "
                         "be fitted on frames the forest never saw")
    frames = []
    sources = []
    skipped: list[dict] = []
    for path in args.datasets:
        ds = Dataset(path)
        frames += label_frames(ds, frame_step=args.frame_step, progress=not args.quiet, strict=args.strict,
                               skipped=skipped)
        sources.append({"dataset": str(Path(path).resolve()), "sequences": ds.sequence_names})
    if args.folds > 1:
        cv = cross_validate(frames, config, folds=args.folds, progress=not args.quiet, mirror=args.mirror)
        print(json.dumps(cv, indent=2))
    provenance = {"datasets": sources, "frame_step": args.frame_step, "frames": len(frames),
                  "command": args.command_line}
    if skipped:
        provenance["skipped_frames"] = skipped
        print(f"skipped {len(skipped)} frames that could not be read (listed in the model's provenance)")
    held_out = [Dataset(d) for d in args.offsets_on or []]
    model = train_on_frames(frames, config, provenance, progress=not args.quiet, mirror=args.mirror,
                            fit_offsets=not held_out)
    if held_out:
        from voxmocap.cli.fit_offsets import fit_and_report

        fit_and_report(model, held_out, "voxmocap train --offsets-on " + " ".join(args.offsets_on),
                       progress=not args.quiet)
    model.save(args.out)
    print(f"model written: {args.out} ({model})")
    return 0
