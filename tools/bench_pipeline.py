#!/usr/bin/env python3
"""Benchmark of the offline pipeline: per-stage medians (segment, carve, turn, classify, joints,
total) of the one-call C++ pipeline (SkeletonTracker.process) next to the same stages composed
from Python (SkeletonTracker.process_by_stages, the previous implementation), on the same frames
in one run, after checking that both give the same skeletons.

Without --dataset and --model it first simulates a small training set and a held-out set into
--work and trains a small model there (a few minutes; reused on the next run). The classify and
joints stages grow with the model (a full demo model averages ~18 tree levels a voxel against
~10 for a small one) and with the voxels of a person, so pass a real model to see real times.

    PYTHONPATH=<folder with voxmocap and its _core> python tools/bench_pipeline.py \\
        [--dataset DIR --model FILE] [--frames 30] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
from pathlib import Path

import numpy as np

STAGES = ("segment", "carve", "turn", "classify", "joints", "total")


def small_dataset_and_model(work: Path) -> tuple[Path, Path]:
    """A simulated held-out set and a model trained on another simulated set (cached in work)."""
    from voxmocap.io.dataset import Dataset
    from voxmocap.io.model_file import ForestConfig
    from voxmocap.studio.simulate import SimulateConfig, simulate
    from voxmocap.training.train import label_frames, train_on_frames

    test, model_path = work / "test", work / "model.vxf"
    if not model_path.exists():
        simulate(SimulateConfig(sequences=4, frames=12, frame_stride=4, seed=1), work / "train", overwrite=True)
        simulate(SimulateConfig(sequences=2, frames=15, frame_stride=3, seed=2), test, overwrite=True)
        frames = label_frames(Dataset(work / "train"))
        model = train_on_frames(frames, ForestConfig(num_trees=3, max_depth=20, num_candidates=40, seed=1))
        model.save(model_path)
    return test, model_path


def check_same(a, b) -> None:
    assert len(a.skeletons) == len(b.skeletons), "the two routes found different people"
    for x, y in zip(a.skeletons, b.skeletons):
        assert np.array_equal(x.found, y.found) and np.array_equal(x.confidence, y.confidence)
        assert np.allclose(x.joints_m, y.joints_m, rtol=0, atol=1e-12, equal_nan=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dataset", help="a dataset folder to run on (default: simulate one)")
    ap.add_argument("--model", help="a model file (default: train a small one)")
    ap.add_argument("--work", default=os.path.join(tempfile.gettempdir(), "voxmocap-bench-pipeline"),
                    help="where the simulated data and model are kept")
    ap.add_argument("--frames", type=int, default=30, help="frame sets to time (spread over the sequences)")
    ap.add_argument("--repeats", type=int, default=3, help="runs of each frame set by each route")
    args = ap.parse_args()

    from voxmocap.tracking.skeleton_tracker import SkeletonTracker
    from voxmocap.io.dataset import Dataset
    from voxmocap.io.model_file import load_forest

    if (args.dataset is None) != (args.model is None):
        ap.error("give both --dataset and --model, or neither")
    if args.dataset is None:
        dataset_path, model_path = small_dataset_and_model(Path(args.work))
    else:
        dataset_path, model_path = Path(args.dataset), Path(args.model)
    dataset, model = Dataset(dataset_path), load_forest(model_path)
    tracker = SkeletonTracker(dataset.rig, dataset.backgrounds(), model)
    jobs = [(s, f) for s in dataset.sequences() for f in range(s.num_frames)]
    jobs = [jobs[i] for i in np.linspace(0, len(jobs) - 1, min(args.frames, len(jobs))).astype(int)]
    frames = [seq.depth(f) for seq, f in jobs]

    times = {"one call": {k: [] for k in STAGES}, "Python composition": {k: [] for k in STAGES}}
    voxels = []
    load_before = os.getloadavg()[0]
    for depths in frames:
        check_same(tracker.process(depths), tracker.process_by_stages(depths))
        for r in range(args.repeats):
            # Alternate which route goes first, so that neither always meets a warm cache.
            routes = [("one call", tracker.process), ("Python composition", tracker.process_by_stages)]
            for name, run in routes[:: 1 if r % 2 == 0 else -1]:
                result = run(depths)
                for k in STAGES:
                    times[name][k].append(result.timings_ms[k])
        voxels += [s.num_voxels for s in result.skeletons]
    print(f"{model!r}, turned to the canonical heading: {tracker.canonical_heading}")
    print(f"{len(frames)} frame sets of {dataset_path} x {args.repeats} runs, {len(dataset.rig.sensors)} sensors, "
          f"median {int(np.median(voxels)) if voxels else 0} voxels a person; same skeletons by both routes")
    print(f"load average {load_before:.2f} before, {os.getloadavg()[0]:.2f} after (timings mean little above ~0.5)")
    print(f"{'median ms':20s}" + "".join(f"{k:>10s}" for k in STAGES))
    for name, t in times.items():
        print(f"{name:20s}" + "".join(f"{statistics.median(t[k]):10.2f}" for k in STAGES))
    one, composed = times["one call"], times["Python composition"]
    print(f"{'speed-up':20s}" + "".join(
        f"{statistics.median(composed[k]) / max(statistics.median(one[k]), 1e-9):9.2f}x" for k in STAGES))


if __name__ == "__main__":
    main()
