"""Trains the single-sensor baseline (Shotton et al.) on one simulated dataset and measures
it on another: mAP at 10 cm per sensor and per orientation (facing, side, back), pooled
over the sensors (each (frame, sensor) pair is one single-sensor estimate).

    PYTHONPATH=... python tools/bench_baseline.py TRAIN_DATASET TEST_DATASET [--trees 3 ...]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from voxmocap.evaluation.baseline import PixelConfig, add_baseline_to_results, load_pixel_model, train_pixel_forest
from voxmocap.io.dataset import Dataset
from voxmocap.evaluation.metrics import ORIENTATIONS


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("train")
    ap.add_argument("test")
    ap.add_argument("--trees", type=int, default=3)
    ap.add_argument("--depth", type=int, default=20)
    ap.add_argument("--candidates", type=int, default=200)
    ap.add_argument("--pixels-per-image", type=int, default=1000)
    ap.add_argument("--max-offset", type=float, default=200.0)
    ap.add_argument("--model", help="load this model instead of training")
    ap.add_argument("--save", help="write the trained model here")
    ap.add_argument("--frame-step", type=int, default=1)
    ap.add_argument("--json", help="write the results here")
    args = ap.parse_args()
    t0 = time.perf_counter()
    if args.model:
        model = load_pixel_model(args.model)
    else:
        cfg = PixelConfig(num_trees=args.trees, max_depth=args.depth, num_candidates=args.candidates,
                          pixels_per_image=args.pixels_per_image, max_offset_px_m=args.max_offset, seed=1)
        model = train_pixel_forest([args.train], cfg, progress=False)
        if args.save:
            model.save(args.save)
    t1 = time.perf_counter()
    print(f"model: {model}, {model.provenance.get('images')} images, {model.provenance.get('pixels')} pixels, "
          f"train {model.provenance.get('train_s')} s (total {t1 - t0:.0f} s)")
    print("joint offsets (m):", np.round(model.joint_offsets_m, 3).tolist())
    results: dict = {}
    add_baseline_to_results(results, model, Dataset(args.test), None, frame_step=args.frame_step, progress=False)
    t2 = time.perf_counter()
    b = results["baseline"]
    print(f"evaluate: {t2 - t1:.0f} s")
    print(f"{'sensor':<8} {'frames':>6} {'mAP':>6} " + " ".join(f"{o:>12}" for o in ORIENTATIONS))
    for name, s in b["per_sensor"].items():
        by = s["by_orientation"]
        cells = [f"{by[o]['map_10cm']:.3f} ({by[o]['frames']:>3})" if o in by else f"{'-':>12}" for o in ORIENTATIONS]
        print(f"{name:<8} {s['overall']['frames']:>6} {s['overall']['map_10cm']:>6.3f} " + " ".join(cells))
    # Pooled over sensors: the frame-weighted mean of the sensors' mAP of that view.
    pooled = {}
    for o in ORIENTATIONS:
        rows = [x for x in (b["per_sensor"][n]["by_orientation"].get(o) for n in b["per_sensor"]) if x]
        if rows:
            pooled[o] = round(sum(x["map_10cm"] * x["frames"] for x in rows) / sum(x["frames"] for x in rows), 3)
    print("pooled over sensors, by orientation:", pooled)
    print("by occlusion:", {n: {k: (v["frames"], v["map_10cm"]) for k, v in s["by_occlusion"].items()}
                            for n, s in b["per_sensor"].items()})
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=2, sort_keys=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
