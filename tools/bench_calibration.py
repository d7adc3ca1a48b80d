"""Calibration from a ball on studio sessions: simulates sessions (3 sensors on a ring;
4 sensors of uneven heights), calibrates each and prints its errors against the true rig,
per sensor and worst case, with the time each step took.

With --model, what the errors cost: a held-out set of the demo's test motions is rendered
through each session's true rig and evaluated twice with the model, once with the true rig
and once with the calibrated one; the mAP@10cm of both and their difference are printed.

    python tools/bench_calibration.py [--frames 60] [--seeds 3 4] [--out DIR] [--model M.vxf]
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from voxmocap import _core
from voxmocap.calibration import calibrate, compare_rigs, in_world_of
from voxmocap.io.rig import load_rig, look_at
from voxmocap.studio.calibration_session import TRUE_RIG_FILE
from voxmocap.studio.simulate import SimulateConfig, simulate


def uneven_rig(path: Path, n: int = 4) -> Path:
    heights = [0.9, 1.3, 1.8, 2.2]
    sensors = []
    for i in range(n):
        a = -np.pi / 2 + 2 * np.pi * i / n
        eye = np.array([2.7 * np.cos(a), 2.7 * np.sin(a), heights[i % 4]])
        sensors.append(_core.Sensor(f"xtion{i + 1}", _core.Intrinsics.xtion_default(),
                                    look_at(eye, np.array([0.0, 0.0, 1.0])), 0))
    _core.Rig(sensors).save(str(path))
    return path


def run(name: str, folder: Path, frames: int, seed: int, **kw) -> dict:
    config = SimulateConfig(frames=frames, background_frames=5, seed=seed, workers=1,
                            calibration_target="sphere:0.20", **kw)
    t0 = time.perf_counter()
    simulate(config, folder / "ds", progress=False, overwrite=True)
    t1 = time.perf_counter()
    result = calibrate(folder / "ds", 0.20, out=folder / "rig.json", report_dir=folder / "report")
    t2 = time.perf_counter()
    errors = compare_rigs(result.rig, load_rig(folder / "ds" / TRUE_RIG_FILE))
    errors.update(case=name, seed=seed, frames=frames, simulate_s=round(t1 - t0, 1), calibrate_s=round(t2 - t1, 1),
                  warnings=result.warnings,
                  residual_rms_mm=[s["residual_rms_mm"] for s in result.report["sensors"]],
                  frames_used=[s["frames_used"] for s in result.report["sensors"]])
    return errors


def map_with_calibrated_rig(name: str, folder: Path, model_path: str, seed: int, test_frames: int) -> dict:
    """mAP@10cm of a held-out set rendered through the session's true rig, evaluated with the
    true rig and with the calibrated one (the same depth frames: a view of the set whose
    rig.json is the calibration's, in the true rig's world frame)."""
    from voxmocap.cli.demo import demo_configs
    from voxmocap.evaluation.evaluate import evaluate_fused
    from voxmocap.io.dataset import Dataset
    from voxmocap.io.model_file import load_forest

    _, test, _ = demo_configs(seed, False, 3)
    test.sequences, test.frames, test.workers = 2, test_frames, 1
    test.rig = str(folder / "ds" / TRUE_RIG_FILE)
    simulate(test, folder / "test", progress=False, overwrite=True)
    view = folder / "test_calibrated"
    shutil.rmtree(view, ignore_errors=True)
    view.mkdir()
    for item in (folder / "test").iterdir():
        if item.name != "rig.json":
            (view / item.name).symlink_to(item.resolve())
    # The calibration's world frame is its own (x along the reference's view): moved into the
    # true rig's by the best yaw and horizontal shift, as compare_rigs' world errors are.
    in_world_of(load_rig(folder / "rig.json"), load_rig(folder / "ds" / TRUE_RIG_FILE)).save(str(view / "rig.json"))
    model = load_forest(model_path)
    figures = {}
    for which, path in (("true", folder / "test"), ("calibrated", view)):
        summary = evaluate_fused(model, Dataset(path), progress=False, with_confusion=False).summary()
        figures[which] = summary["overall"]["map_10cm"]
    return {"case": name, "seed": seed, "frames": 2 * test_frames, **figures,
            "difference": round(figures["calibrated"] - figures["true"], 4)}


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--seeds", type=int, nargs="+", default=[3])
    ap.add_argument("--out", help="keep the sessions here (default: a temporary folder)")
    ap.add_argument("--json", action="store_true", help="print every figure as JSON")
    ap.add_argument("--model", help="also evaluate a held-out set with the true and the calibrated rig")
    ap.add_argument("--test-frames", type=int, default=8, help="with --model: frames of each of 2 test sequences")
    args = ap.parse_args()
    root = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="bench_calibration_"))
    rows = []
    for seed in args.seeds:
        rows.append(run("3 sensors ring", root / f"ring3_s{seed}", args.frames, seed, sensors=3))
        rows.append(run("4 sensors uneven", root / f"uneven4_s{seed}", args.frames, seed, sensors=4,
                        rig=str(uneven_rig(root / f"uneven4_s{seed}_nominal.json"))))
    print(f"{'case':18} {'seed':>4} {'rot deg':>8} {'trans mm':>9} {'wrot deg':>9} {'wtrans mm':>10} "
          f"{'floor deg':>9} {'height mm':>9} {'dt us':>7} {'sim s':>6} {'cal s':>6}")
    for r in rows:
        print(f"{r['case']:18} {r['seed']:4d} {r['max_relative_rotation_deg']:8.3f} "
              f"{r['max_relative_translation_mm']:9.2f} {r['max_world_rotation_deg']:9.3f} "
              f"{r['max_world_translation_mm']:10.2f} {r['max_floor_angle_deg']:9.3f} "
              f"{r['max_height_error_mm']:9.2f} {r['max_time_offset_error_us']:7.0f} {r['simulate_s']:6.1f} "
              f"{r['calibrate_s']:6.1f}")
        for w in r["warnings"]:
            print(f"    warning: {w}")
    scored = []
    if args.model:
        for r in rows:
            case = "ring3" if r["case"].startswith("3") else "uneven4"
            scored.append(map_with_calibrated_rig(r["case"], root / f"{case}_s{r['seed']}", args.model, r["seed"],
                                                  args.test_frames))
        print(f"\n{'case':18} {'seed':>4} {'frames':>6} {'mAP true':>9} {'mAP calib':>9} {'diff':>7}")
        for m in scored:
            print(f"{m['case']:18} {m['seed']:4d} {m['frames']:6d} {m['true']:9.4f} {m['calibrated']:9.4f} "
                  f"{m['difference']:+7.4f}")
    if args.json:
        print(json.dumps({"calibration": rows, "map": scored}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
