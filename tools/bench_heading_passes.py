#!/usr/bin/env python3
"""What the heading's refinement passes cost: the one-call pipeline with each number of
passes (PipelineConfig.refine_heading_passes) on the same frame sets, alternated frame by
frame in one run, and the median turn and total milliseconds of each.

    python tools/bench_heading_passes.py --dataset voxmocap-demo/test --model voxmocap-demo/model.vxf \\
        [--passes 1 3] [--sequences 3] [--frame-step 2]
"""

from __future__ import annotations

import argparse

import numpy as np


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--dataset", required=True)
    parser.add_argument("--model", required=True)
    parser.add_argument("--passes", type=int, nargs="+", default=[1, 3])
    parser.add_argument("--sequences", type=int, default=3)
    parser.add_argument("--frame-step", type=int, default=2)
    args = parser.parse_args(argv)

    from voxmocap import _core
    from voxmocap.io.dataset import Dataset
    from voxmocap.io.model_file import load_forest
    from voxmocap.tracking.skeleton_tracker import SkeletonTracker

    model, ds = load_forest(args.model), Dataset(args.dataset)
    tracker = SkeletonTracker(ds.rig, ds.backgrounds(), model)
    pipelines = {}
    for passes in args.passes:
        config = tracker._pipeline_config()
        config.refine_heading_passes = passes
        pipelines[passes] = _core.SkeletonPipeline(ds.rig, list(ds.backgrounds()), model.to_bytes(), config)
    turn = {p: [] for p in args.passes}
    total = {p: [] for p in args.passes}
    n = 0
    for name in ds.sequence_names[: args.sequences]:
        seq = ds.sequence(name)
        for f in range(0, seq.num_frames, args.frame_step):
            depths = list(seq.depth(f))
            order = args.passes if n % 2 == 0 else args.passes[::-1]   # neither always goes first
            for p in order:
                t = pipelines[p].process(depths).timings_ms
                turn[p].append(t["turn"])
                total[p].append(t["total"])
            n += 1
    base = args.passes[0]
    for p in args.passes:
        print(f"passes {p}: turn median {np.median(turn[p]):.1f} ms, total median {np.median(total[p]):.1f} ms "
              f"({np.median(total[p]) / np.median(total[base]):.2f}x passes {base}) over {n} frame sets")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
