#!/usr/bin/env python3
"""Where a model's joint errors come from, on dataset folders with true joints: what to fix
before tuning anything. Each folder is evaluated as `voxmocap evaluate` and the benchmarks
evaluate it (evaluation.evaluate_fused: every frame set following the headings of the one
before, scored on the skeleton nearest the true one, unreadable frames skipped and counted),
and the report says

- MPJPE, the median error, and the MPJPE with every error capped at --cap-cm: how much of the
  mean the gross errors make;
- each band of error (under 5 cm ... over 40 cm): its share of the joints and of the summed error;
- per joint: median and mean error, the share within 15 cm, and the bias of those within 15 cm
  in the body's frame (x towards the body's left, y towards its back, z up; from the true
  shoulders and hips), the offset a correction could still remove;
- the frame sets whose heading (the right-to-left axis of the found shoulders and hips) is
  more than 45 degrees from the true one, and their share of the summed error;
- the frame sets with every true joint inside every sensor's image, against the others
  (a person partly out of the rig's views);
- the sequences with most frame sets whose mean error passes --gross-cm.

    python tools/error_sources.py --model voxmocap-demo/model.vxf \\
        $(for d in bench-gen/test_rig_*; do echo --dataset $d; done) [--json errors.json]
"""

from __future__ import annotations

import argparse
import collections
import json
import math
import sys
from pathlib import Path

import numpy as np

BANDS_M = (0.05, 0.10, 0.20, 0.40)
INLIER_M = 0.15


def body_frame(truth_m: np.ndarray) -> np.ndarray | None:
    """The rotation (3, 3) from world into the body's frame of a true skeleton (x to its left,
    y to its back, z up), None without its shoulders and hips."""
    from voxmocap.tracking.heading import side_axis_yaw

    yaw = side_axis_yaw(truth_m)
    if yaw is None:
        return None
    c, s = math.cos(-yaw), math.sin(-yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def heading_error_deg(estimate_m: np.ndarray, truth_m: np.ndarray) -> float:
    """The angle between the estimated and true right-to-left axes (NaN when either lacks
    its shoulders or hips)."""
    from voxmocap.tracking.heading import side_axis_yaw

    est, true = side_axis_yaw(estimate_m), side_axis_yaw(truth_m)
    if est is None or true is None:
        return math.nan
    return abs(math.degrees(math.remainder(est - true, 2 * math.pi)))


def in_every_view(rig, truth_m: np.ndarray) -> bool:
    """Whether every true joint lies in front of every sensor and inside its image."""
    for sensor in rig.sensors:
        t = np.asarray(sensor.camera_from_world)
        p = truth_m @ t[:3, :3].T + t[:3, 3]
        if not (p[:, 2] > 0).all():
            return False
        uv = np.asarray(sensor.intrinsics.project(np.ascontiguousarray(p)))
        k = sensor.intrinsics
        if not ((uv[:, 0] >= 0) & (uv[:, 0] < k.width) & (uv[:, 1] >= 0) & (uv[:, 1] < k.height)).all():
            return False
    return True


def analyse(errors: np.ndarray, vectors: np.ndarray, heading_deg: np.ndarray, in_view: np.ndarray,
            where: list[str], cap_m: float, gross_m: float, top: int) -> dict:
    """The report's figures from (F, 13) errors (inf: not found, NaN: no truth), (F, 13, 3)
    error vectors in the body frame (NaN where unknown), (F,) heading errors and in-view flags,
    and each frame set's folder/sequence."""
    from voxmocap.skeleton import JOINT_NAMES

    found = np.isfinite(errors)
    e = np.where(found, errors, 0.0)
    total = float(e.sum())
    out = {"frame_sets": int(len(errors)), "joints_found": float(found.sum() / max(1, (~np.isnan(errors)).sum())),
           "mpjpe_mm": 1000 * float(e.sum() / max(1, found.sum())),
           "median_mm": 1000 * float(np.median(errors[found])) if found.any() else math.nan,
           "capped_mpjpe_mm": 1000 * float(np.minimum(e, cap_m).sum() / max(1, found.sum())), "cap_cm": 100 * cap_m}
    edges = (0.0,) + BANDS_M + (math.inf,)
    out["bands"] = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        m = found & (errors >= lo) & (errors < hi)
        out["bands"].append({"from_cm": 100 * lo, "to_cm": None if math.isinf(hi) else 100 * hi,
                             "share_of_joints": float(m.sum() / max(1, found.sum())),
                             "share_of_error": float(e[m].sum() / total) if total > 0 else 0.0})
    out["joints"] = {}
    for j, name in enumerate(JOINT_NAMES):
        fj = found[:, j]
        inl = fj & (errors[:, j] < INLIER_M) & np.isfinite(vectors[:, j]).all(axis=1)
        bias = 1000 * vectors[inl, j].mean(axis=0) if inl.any() else np.full(3, math.nan)
        out["joints"][name] = {"median_mm": 1000 * float(np.median(errors[fj, j])) if fj.any() else math.nan,
                               "mean_mm": 1000 * float(errors[fj, j].mean()) if fj.any() else math.nan,
                               "within_15cm": float(inl.sum() / max(1, fj.sum())),
                               "bias_mm": [round(float(b), 1) for b in bias]}
    row_error = e.sum(axis=1)
    flipped = np.nan_to_num(heading_deg, nan=0.0) > 45
    out["heading_off_45deg"] = {"frame_sets": int(flipped.sum()),
                                "share_of_error": float(row_error[flipped].sum() / total) if total > 0 else 0.0}
    for key, m in (("in_every_view", in_view), ("partly_out_of_view", ~in_view)):
        fm = found[m]
        out[key] = {"frame_sets": int(m.sum()),
                    "mpjpe_mm": 1000 * float(e[m].sum() / max(1, fm.sum())) if m.any() else math.nan,
                    "within_10cm": float((errors[m] < 0.10).sum() / max(1, (~np.isnan(errors[m])).sum()))}
    with np.errstate(invalid="ignore"):
        mean_per_row = row_error / np.maximum(1, found.sum(axis=1))
    gross = (mean_per_row > gross_m) | ((~found).all(axis=1) & (~np.isnan(errors)).any(axis=1))
    out["gross"] = {"threshold_cm": 100 * gross_m, "frame_sets": int(gross.sum()),
                    "share_of_error": float(row_error[gross].sum() / total) if total > 0 else 0.0,
                    "by_sequence": collections.Counter(w for w, g in zip(where, gross) if g).most_common(top)}
    return out


def markdown(r: dict) -> str:
    lines = [f"{r['frame_sets']} frame sets ({r.get('skipped_frames', 0)} unreadable, skipped); "
             f"joints found {r['joints_found']:.3f}",
             f"MPJPE {r['mpjpe_mm']:.1f} mm, median {r['median_mm']:.1f} mm, "
             f"errors capped at {r['cap_cm']:.0f} cm {r['capped_mpjpe_mm']:.1f} mm", "",
             "| error | share of joints | share of summed error |", "|---|---:|---:|"]
    for b in r["bands"]:
        span = f"{b['from_cm']:.0f}-{b['to_cm']:.0f} cm" if b["to_cm"] is not None else f"over {b['from_cm']:.0f} cm"
        lines.append(f"| {span} | {b['share_of_joints']:.3f} | {b['share_of_error']:.3f} |")
    lines += ["", "| joint | median mm | mean mm | within 15 cm | bias x / y / z mm (left, back, up) |",
              "|---|---:|---:|---:|---|"]
    for name, j in r["joints"].items():
        lines.append(f"| {name} | {j['median_mm']:.1f} | {j['mean_mm']:.1f} | {j['within_15cm']:.3f} | "
                     + " / ".join(f"{b:.1f}" for b in j["bias_mm"]) + " |")
    h, iv, ov, g = r["heading_off_45deg"], r["in_every_view"], r["partly_out_of_view"], r["gross"]
    lines += ["", f"heading more than 45 degrees off: {h['frame_sets']} frame sets, {h['share_of_error']:.3f} of the error",
              f"every true joint in every view: {iv['frame_sets']} frame sets, MPJPE {iv['mpjpe_mm']:.1f} mm, "
              f"within 10 cm {iv['within_10cm']:.3f}",
              f"partly out of view: {ov['frame_sets']} frame sets, MPJPE {ov['mpjpe_mm']:.1f} mm, "
              f"within 10 cm {ov['within_10cm']:.3f}",
              f"mean error over {g['threshold_cm']:.0f} cm (or nothing found): {g['frame_sets']} frame sets, "
              f"{g['share_of_error']:.3f} of the error; most in:"]
    lines += [f"  {w}: {n}" for w, n in g["by_sequence"]]
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--dataset", action="append", required=True, help="a dataset folder (repeat to pool several)")
    parser.add_argument("--model", required=True)
    parser.add_argument("--cap-cm", type=float, default=20.0, help="the cap of the capped MPJPE")
    parser.add_argument("--gross-cm", type=float, default=12.0, help="a frame set's mean error that counts as gross")
    parser.add_argument("--top", type=int, default=10, help="sequences listed with most gross frame sets")
    parser.add_argument("--json", help="also write the figures here")
    args = parser.parse_args(argv)
    if args.cap_cm <= 0 or args.gross_cm <= 0 or args.top < 0:
        raise SystemExit("error_sources: --cap-cm and --gross-cm must be positive, --top at least 0")

    from voxmocap.evaluation.evaluate import evaluate_fused
    from voxmocap.evaluation.metrics import joint_errors
    from voxmocap.io.dataset import Dataset
    from voxmocap.io.model_file import load_forest

    model = load_forest(args.model)
    estimates, truths, vectors, headings, in_view, where = [], [], [], [], [], []
    skipped = 0
    for folder in args.dataset:
        ds = Dataset(folder)
        evaluation = evaluate_fused(model, ds, progress=False, with_confusion=False)
        skipped += len(evaluation.skipped)
        for record in evaluation.records:
            truth = np.asarray(record.truth_m, dtype=np.float64)
            estimate = np.asarray(record.estimate_m, dtype=np.float64)
            rotation = body_frame(truth)
            vectors.append((estimate - truth) @ rotation.T if rotation is not None else np.full_like(truth, np.nan))
            estimates.append(estimate)
            truths.append(truth)
            headings.append(heading_error_deg(estimate, truth))
            in_view.append(in_every_view(ds.rig, truth))
            where.append(f"{Path(folder).name}/{record.sequence}")
    if not truths:
        raise SystemExit("error_sources: no frame set with true joints in the datasets")
    errors = joint_errors(np.stack(estimates), np.stack(truths))
    report = analyse(errors, np.stack(vectors), np.array(headings), np.array(in_view), where,
                     args.cap_cm / 100, args.gross_cm / 100, args.top)
    report["skipped_frames"] = skipped
    print(markdown(report))
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
