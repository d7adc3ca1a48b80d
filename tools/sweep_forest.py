"""Sweep of the paper's Table I training variables, with Figure 6-style plots.

Trains one forest per value of one variable (everything else at the given base config),
and measures on the test dataset the per-voxel accuracy against the propagated labels and
the skeleton mAP at 10 cm. Writes sweep_<variable>.png and sweep_<variable>.json.

    python tools/sweep_forest.py TRAIN_DATASET TEST_DATASET --variable window_vox \
        --values 10 30 50 70 100 [--candidates 100 --subsample 0.02 --depth 20 --trees 3] [--out sweeps/]

Variables: num_candidates, subsample_fraction, max_depth, window_vox, num_trees.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

from voxmocap.dataset import Dataset
from voxmocap.evaluate import evaluate_fused
from voxmocap.forest import ForestConfig
from voxmocap.report import _plt
from voxmocap.training import label_frames, train_on_frames, voxel_accuracy

VARIABLES = {"num_candidates": int, "subsample_fraction": float, "max_depth": int, "window_vox": int, "num_trees": int}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("train")
    parser.add_argument("test")
    parser.add_argument("--variable", required=True, choices=sorted(VARIABLES))
    parser.add_argument("--values", nargs="+", required=True)
    parser.add_argument("--candidates", type=int, default=100)
    parser.add_argument("--subsample", type=float, default=0.02)
    parser.add_argument("--depth", type=int, default=20)
    parser.add_argument("--trees", type=int, default=3)
    parser.add_argument("--frame-step", type=int, default=1)
    parser.add_argument("--out", default="sweeps")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    base = ForestConfig(num_trees=args.trees, max_depth=args.depth, num_candidates=args.candidates,
                        subsample_fraction=args.subsample)
    train_frames = label_frames(Dataset(args.train), frame_step=args.frame_step)
    test_ds = Dataset(args.test)
    test_frames = label_frames(test_ds, frame_step=args.frame_step)
    rows = []
    for raw in args.values:
        value = VARIABLES[args.variable](raw)
        config = replace(base, **{args.variable: value})
        t0 = time.perf_counter()
        model = train_on_frames(train_frames, config, progress=False)
        seconds = time.perf_counter() - t0
        accuracy, _ = voxel_accuracy(model, test_frames)
        summary = evaluate_fused(model, test_ds, frame_step=args.frame_step, progress=False).summary()
        rows.append({"value": value, "voxel_accuracy": accuracy, "map_10cm": summary["overall"]["map_10cm"],
                     "train_seconds": round(seconds, 1)})
        print(f"{args.variable} = {value}: voxel accuracy {accuracy:.3f}, mAP@10cm "
              f"{summary['overall']['map_10cm']:.3f}, trained in {seconds:.0f} s", flush=True)
    (out / f"sweep_{args.variable}.json").write_text(json.dumps(rows, indent=2) + "\n")
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5, 3.5), dpi=100)
    xs = [r["value"] for r in rows]
    ax.plot(xs, [r["map_10cm"] for r in rows], "b+-", label="mAP at 10 cm")
    ax.plot(xs, [r["voxel_accuracy"] for r in rows], "rx-", label="voxel classification")
    ax.set_xlabel(args.variable)
    ax.set_ylim(0, 1)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / f"sweep_{args.variable}.png")
    print(f"written: {out / f'sweep_{args.variable}.png'}")


if __name__ == "__main__":
    main()
