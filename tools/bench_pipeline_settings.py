#!/usr/bin/env python3
"""The one-call pipeline under several settings (fields of PipelineConfig) on the same frame
sets, alternated frame by frame in one run: per-stage medians, each total's ratio to the
first variant's, and the accuracy of each against the dataset's joints (mAP@10cm, mAP@5cm,
MPJPE; each frame scored on the skeleton nearest the true one). Alternating is what makes the
ratios worth quoting on a machine whose load changes; the accuracy is what says whether a
faster setting may be the default.

    python tools/bench_pipeline_settings.py --dataset voxmocap-demo/test --model voxmocap-demo/model.vxf \\
        --variant "every tree: heading_trees=0" --variant "two trees: heading_trees=2" \\
        [--sequences 3] [--frame-step 2] [--per-joint]

Each sequence's frames run in order and each frame set follows the headings and legs of the one before
(as evaluation and live capture do: tracking.skeleton_tracker.follows); --afresh decides every
frame set alone.

--dataset may be repeated (the unseen-motion folders of tools/bench_generalization.py, each
with its own rig): the figures pool every frame set of every folder, and a line a folder
gives each variant's mAP@10cm there.

A variant is "NAME: field=value, field=value" (values are Python literals; a dotted field such
as carve.free_space_tolerance_m reaches into a nested config; NAME alone runs the model's
settings).
"""

from __future__ import annotations

import argparse
import ast

import numpy as np

STAGES = ("segment", "carve", "turn", "classify", "joints", "total")


def split_top_level(fields: str) -> list[str]:
    """The comma-separated items of a variant, commas inside brackets kept (a list value)."""
    items, depth, start = [], 0, 0
    for i, ch in enumerate(fields):
        depth += ch in "([{"
        depth -= ch in ")]}"
        if ch == "," and depth == 0:
            items.append(fields[start:i])
            start = i + 1
    items.append(fields[start:])
    return items


def parse_variant(text: str) -> tuple[str, dict]:
    name, _, fields = text.partition(":")
    settings = {}
    for item in filter(None, (f.strip() for f in split_top_level(fields))):
        key, sep, value = item.partition("=")
        if not sep:
            raise SystemExit(f"bench_pipeline_settings: '{item}' is not field=value")
        settings[key.strip()] = ast.literal_eval(value.strip())
    return name.strip(), settings


def nearest_estimate(skeletons, truth_m: np.ndarray) -> np.ndarray:
    """The joints of the skeleton nearest the true one (NaN rows where not found; all NaN
    when nobody was found)."""
    known = ~np.isnan(truth_m).any(axis=1)
    centre = truth_m[known].mean(axis=0)
    best, best_d = np.full_like(truth_m, np.nan), np.inf
    for s in skeletons:
        found = np.asarray(s.found, dtype=bool)
        if not found.any():
            continue
        d = np.linalg.norm(np.asarray(s.joints_m)[found].mean(axis=0) - centre)
        if d < best_d:
            best_d = d
            best = np.where(found[:, None], np.asarray(s.joints_m), np.nan)
    return best


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--dataset", action="append", required=True, help="a dataset folder (repeat to pool several)")
    parser.add_argument("--model", required=True)
    parser.add_argument("--variant", action="append", required=True, help='"NAME: field=value, ..." (repeat)')
    parser.add_argument("--sequences", type=int, default=3, help="each dataset's first N sequences (0: all)")
    parser.add_argument("--frame-step", type=int, default=2)
    parser.add_argument("--afresh", action="store_true", help="no frame set follows the headings of the one before")
    parser.add_argument("--per-joint", action="store_true", help="also each joint's AP@10cm under each variant")
    args = parser.parse_args(argv)

    from voxmocap import _core
    from voxmocap.evaluation.metrics import average_precision, joint_errors, map_curve, mean_average_precision, mpjpe_m
    from voxmocap.io.dataset import Dataset
    from voxmocap.io.model_file import load_forest
    from voxmocap.tracking.skeleton_tracker import Skeleton, SkeletonTracker, follow_earlier_legs, follows

    model = load_forest(args.model)
    variants = [parse_variant(v) for v in args.variant]
    names = [n for n, _ in variants]
    if len(set(names)) != len(names):
        raise SystemExit("bench_pipeline_settings: variant names must differ")
    timings = {n: [] for n in names}
    estimates = {n: [] for n in names}
    truths = []
    per_dataset = []  # (folder, first truth, end truth)
    n = 0
    for folder in args.dataset:
        ds = Dataset(folder)
        pipelines, configs = {}, {}
        for name, settings in variants:
            config = SkeletonTracker(ds.rig, ds.backgrounds(), model)._pipeline_config()
            for key, value in settings.items():
                # A dotted key reaches into a nested config (carve.free_space_tolerance_m).
                *owners, field = key.split(".")
                target = config
                for part in owners + [field]:
                    if not hasattr(target, part):
                        raise SystemExit(f"bench_pipeline_settings: PipelineConfig has no field '{key}'")
                    if part != field:
                        target = getattr(target, part)
                setattr(target, field, value)
            pipelines[name] = _core.SkeletonPipeline(ds.rig, list(ds.backgrounds()), model.to_bytes(), config)
            configs[name] = config
        first = len(truths)
        sequences = ds.sequence_names[: args.sequences] if args.sequences > 0 else ds.sequence_names
        for seq_name in sequences:
            seq = ds.sequence(seq_name)
            # The headings and skeletons each variant's next frame set follows (its legs too, as
            # SkeletonTracker.process and live capture follow them).
            earlier = {name: None for name in names}
            before = {name: [] for name in names}
            previous_us = None
            for f in range(0, seq.num_frames, args.frame_step):
                depths = list(seq.depth(f))
                timestamp_us = int(seq.frame_times_us[f])
                follow = not args.afresh and follows(previous_us, timestamp_us)
                previous_us = timestamp_us
                truth = None if seq.joints_m is None else seq.joints_m[f]
                if truth is not None:
                    truths.append(truth)
                order = names if n % 2 == 0 else names[::-1]   # none always goes first
                for name in order:
                    result = pipelines[name].process(depths, earlier[name] if follow else None)
                    earlier[name] = result.headings()
                    people = [Skeleton(p.person_id, p.joints_m, p.found, p.confidence, p.num_voxels)
                              for p in result.skeletons]
                    if follow:
                        follow_earlier_legs(before[name], people, configs[name].leg_continuity)
                    before[name] = people
                    timings[name].append(result.timings_ms)
                    if truth is not None:
                        estimates[name].append(nearest_estimate(people, truth))
                n += 1
        per_dataset.append((folder, first, len(truths)))
    base = names[0]
    base_total = np.median([t["total"] for t in timings[base]])
    where = args.dataset[0] if len(args.dataset) == 1 else f"{len(args.dataset)} datasets"
    print(f"{n} frame sets of {where}, {len(truths)} with true joints; median ms a frame set")
    print(f"{'variant':24s}" + "".join(f"{k:>9s}" for k in STAGES) + "    ratio   mAP@10    mAP@5  MPJPE mm")
    for name in names:
        medians = [np.median([t[k] for t in timings[name]]) for k in STAGES]
        line = f"{name[:24]:24s}" + "".join(f"{m:9.1f}" for m in medians) + f"  {medians[-1] / base_total:6.2f}x"
        if truths:
            errors = joint_errors(np.stack(estimates[name]), np.stack(truths))
            curve = map_curve(errors, np.array([0.05]))
            line += f"  {mean_average_precision(errors):7.4f}  {float(curve[0]):7.4f}  {1000 * np.nanmean(mpjpe_m(errors)):8.1f}"
        print(line)
    if args.per_joint and truths:
        from voxmocap.skeleton import JOINT_NAMES
        print("AP@10cm by joint: " + ", ".join(names))
        aps = [average_precision(joint_errors(np.stack(estimates[name]), np.stack(truths))) for name in names]
        for j, joint in enumerate(JOINT_NAMES):
            print(f"  {joint:12s} " + ", ".join(f"{ap[j]:.4f}" for ap in aps))
    if len(per_dataset) > 1 and truths:
        print("mAP@10cm by dataset: " + ", ".join(names))
        for folder, lo, hi in per_dataset:
            if hi > lo:
                cells = [mean_average_precision(joint_errors(np.stack(estimates[name][lo:hi]), np.stack(truths[lo:hi])))
                         for name in names]
                print(f"  {folder} ({hi - lo} frames): " + ", ".join(f"{c:.4f}" for c in cells))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
