"""Sweep of the paper's Table I training variables, with Figure 6-style plots.

Trains one forest per value of each swept variable (everything else at the base config),
and measures on the test dataset the per-voxel accuracy against the propagated labels
(in the truth-resolved heading) and the skeleton mAP at 10 cm (the whole capture path).
The frames are carved and labelled once for all sweeps. Writes sweep_<variable>.png and
.json per variable, and figure6.png with every swept variable side by side.

    python tools/sweep_forest.py TRAIN_DATASET TEST_DATASET \
        --sweep window_vox=10,30,50,70,100 --sweep num_trees=1,2,3,4 \
        [--candidates 100 --subsample 0.02 --depth 20 --trees 3] [--out sweeps/]

Variables: num_candidates, subsample_fraction, max_depth, window_vox, num_trees.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

from voxmocap.io.dataset import Dataset
from voxmocap.evaluation.evaluate import evaluate_fused
from voxmocap.io.model_file import ForestConfig
from voxmocap.evaluation.report import _plt
from voxmocap.training.train import label_frames, train_on_frames, voxel_accuracy

VARIABLES = {"num_candidates": int, "subsample_fraction": float, "max_depth": int, "window_vox": int, "num_trees": int}


def parse_sweep(text: str) -> tuple[str, list]:
    name, _, values = text.partition("=")
    if name not in VARIABLES or not values:
        raise argparse.ArgumentTypeError(f"--sweep VARIABLE=v1,v2,...: VARIABLE one of {sorted(VARIABLES)}, got {text!r}")
    try:
        return name, [VARIABLES[name](v) for v in values.split(",")]
    except ValueError as e:
        raise argparse.ArgumentTypeError(f"--sweep {text!r}: {e}") from None


def plot(ax, variable: str, rows: list[dict]) -> None:
    xs = [r["value"] for r in rows]
    ax.plot(xs, [r["map_10cm"] for r in rows], "b+-", label="mAP at 10 cm")
    ax.plot(xs, [r["voxel_accuracy"] for r in rows], "rx-", label="voxel classification")
    ax.set_xlabel(variable)
    ax.set_ylim(0, 1)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("train")
    parser.add_argument("test")
    parser.add_argument("--sweep", type=parse_sweep, action="append", required=True)
    parser.add_argument("--candidates", type=int, default=100)
    parser.add_argument("--subsample", type=float, default=0.02)
    parser.add_argument("--depth", type=int, default=20)
    parser.add_argument("--trees", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--frame-step", type=int, default=1)
    parser.add_argument("--out", default="sweeps")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    base = ForestConfig(num_trees=args.trees, max_depth=args.depth, num_candidates=args.candidates,
                        subsample_fraction=args.subsample, seed=args.seed)
    train_frames = label_frames(Dataset(args.train), frame_step=args.frame_step)
    test_ds = Dataset(args.test)
    test_frames = label_frames(test_ds, frame_step=args.frame_step)
    results = {}
    for variable, values in args.sweep:
        rows = []
        for value in values:
            config = replace(base, **{variable: value})
            t0 = time.perf_counter()
            model = train_on_frames(train_frames, config, progress=False)
            seconds = time.perf_counter() - t0
            accuracy, _ = voxel_accuracy(model, test_frames)
            summary = evaluate_fused(model, test_ds, frame_step=args.frame_step, progress=False,
                                     with_confusion=False).summary()
            rows.append({"value": value, "voxel_accuracy": round(accuracy, 4),
                         "map_10cm": summary["overall"]["map_10cm"], "train_seconds": round(seconds, 1)})
            print(f"{variable} = {value}: voxel accuracy {accuracy:.3f}, mAP@10cm "
                  f"{summary['overall']['map_10cm']:.3f}, trained in {seconds:.0f} s", flush=True)
        results[variable] = rows
        (out / f"sweep_{variable}.json").write_text(json.dumps({"base": base.__dict__, "rows": rows}, indent=2) + "\n")
        plt = _plt()
        fig, ax = plt.subplots(figsize=(5, 3.5), dpi=100)
        plot(ax, variable, rows)
        fig.tight_layout()
        fig.savefig(out / f"sweep_{variable}.png")
        plt.close(fig)
    plt = _plt()
    fig, axes = plt.subplots(1, len(results), figsize=(4 * len(results), 3.5), dpi=100, squeeze=False)
    for ax, (variable, rows) in zip(axes[0], results.items()):
        plot(ax, variable, rows)
    fig.suptitle(f"Table I variables ({len(train_frames)} training frames, base: {args.trees} trees, depth {args.depth}, "
                 f"{args.candidates} candidates, {args.subsample:g} subsampling)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "figure6.png")
    print(f"written: {out / 'figure6.png'} and sweep_<variable>.png/.json")


if __name__ == "__main__":
    main()
