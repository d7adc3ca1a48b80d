"""Benchmark of live capture: simulated Xtions streaming a dataset through real OpenNI2 at
30 Hz (looped), turned into skeleton lines by `voxmocap-capture` for a while.

Reports what the capture summary measures (frame sets formed, processed, skipped because
the pipeline was busy, output fps, per-stage ms, latency from a set's last frame in to its
line written, median and p99) against the target of the live-capture issue: every frame
set at 30 Hz processed (0 skipped) with median latency under 50 ms. Beside it, in the same
run, the alternative a user would write with the bindings: a Python loop that reads frame
sets (voxmocap._core.open_devices) and runs SkeletonTracker.process on each, writing the
same lines; its output fps is the ratio's other side.

    python tools/bench_capture.py [--seconds 60] [--demo-out DIR] [--soak 600] [--json FILE]

--demo-out: the folder of `voxmocap demo` (its model.vxf and held-out test set), the
realistic case; without it, a stand-in dataset (analytic solids) and a small model are
made (quick, and the pipeline's figures then say little about a trained model).
--soak N: instead, run as fast as possible for N seconds and compare the resident memory
of the capture process at the end with its value after the first minute.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def cpu_name() -> str:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return platform.processor()


def rss_mb(pid: int) -> float | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


def material(args, work: Path) -> tuple[Path, Path]:
    """(model file, dataset folder)."""
    if args.demo_out:
        out = Path(args.demo_out)
        model = out / "model.vxf"
        test = out / "test"
        if not model.exists() or not (test / "dataset.json").exists():
            sys.exit(f"{out}: expected model.vxf and test/ from `voxmocap demo --out {out}`")
        return model, test
    from voxmocap.io.rig import ring_rig
    from voxmocap.studio.stand_in_dataset import write_stand_in_dataset
    from voxmocap.training.forest import ForestConfig, train_forest
    from voxmocap import _core

    ds = write_stand_in_dataset(work / "ds", ring_rig(num_sensors=3, radius_m=2.6, height_m=1.3), frames=60)
    frames = [_core.forest_body_scene(40 + i) for i in range(2)]
    config = ForestConfig(num_trees=2, max_depth=10, num_candidates=20, window_vox=30, subsample_fraction=0.3,
                          num_classes=int(_core.NUM_PARTS), voxel_size_m=0.01, seed=5)
    model = work / "model.vxf"
    train_forest(frames, config, provenance={"canonical_heading": True}).save(model)
    return model, Path(ds)


def simulated_sensors(dataset: Path, work: Path) -> None:
    from voxmocap.io.dataset import Dataset

    first = Dataset(dataset).sequence_names[0]
    path = work / "simxtion.json"
    path.write_text(json.dumps({"dataset": str(dataset), "sequence": first, "pacing": "realtime", "loop": True}))
    os.environ["VOXMOCAP_SIMXTION_CONFIG"] = str(path)


def run_executable(model: Path, dataset: Path, work: Path, seconds: float, fast: bool, sample_rss_at: float = 60.0,
                   exe: str | None = None, workers: int = 1, heading_search: str = "adaptive"):
    exe = exe or shutil.which("voxmocap-capture")
    if exe is None:
        sys.exit("voxmocap-capture is not on PATH (bash tools/setup.sh installs it)")
    summary = work / "summary.json"
    cmd = [exe, "--model", str(model), "--rig", str(dataset / "rig.json"), "--source", "devices", "--background",
           str(dataset), "--out", str(work / "skeletons.jsonl"), "--seconds", str(seconds), "--quiet",
           "--summary-json", str(summary), "--as-fast-as-possible" if fast else "--realtime",
           "--pipeline-workers", str(workers), "--heading-search", heading_search]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    start, rss_early, rss_last = time.monotonic(), None, None
    while proc.poll() is None:
        time.sleep(0.5)
        r = rss_mb(proc.pid)
        if r is not None:
            rss_last = r
            if rss_early is None and time.monotonic() - start >= sample_rss_at:
                rss_early = r
    stderr = proc.stderr.read()
    if proc.returncode != 0:
        sys.exit(f"voxmocap-capture failed ({proc.returncode}):\n{stderr}")
    return json.loads(summary.read_text()), rss_early, rss_last


def run_python_loop(model_path: Path, dataset: Path, seconds: float) -> dict:
    """The loop a user would write on the bindings: read a frame set, track it, write a line."""
    from voxmocap import _core
    from voxmocap.export.stream import SkeletonFrame, frame_to_line, person_from_arrays
    from voxmocap.io.dataset import Dataset
    from voxmocap.io.model_file import load_forest
    from voxmocap.tracking.skeleton_tracker import SkeletonTracker

    ds = Dataset(dataset)
    tracker = SkeletonTracker(ds.rig, ds.backgrounds(), load_forest(model_path))
    names = [s.name for s in ds.rig.sensors]
    processed, latencies, out = 0, [], []
    with _core.open_devices(ds.rig) as source:
        start = time.monotonic()
        while time.monotonic() - start < seconds:
            fs = source.next(100)
            if fs is None or not fs.complete:
                continue
            t0 = time.perf_counter()
            result = tracker.process(fs.depth)
            persons = [person_from_arrays(s.person_id, s.joints_m, s.confidence, s.found) for s in result.skeletons]
            out.append(frame_to_line(SkeletonFrame(fs.timestamp_us, fs.index, persons, names)))
            latencies.append(1e3 * (time.perf_counter() - t0))
            processed += 1
        elapsed = time.monotonic() - start
        counters = source.counters()
    dropped = sum(c["dropped_queue"] + c["gaps"] for c in counters)
    return {"processed": processed, "output_fps": processed / elapsed, "frames_dropped": int(dropped),
            "processing_ms_median": float(np.median(latencies)) if latencies else None}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--demo-out", help="folder of `voxmocap demo` (model.vxf, test/)")
    ap.add_argument("--soak", type=float, default=0.0, help="seconds of as-fast-as-possible capture (memory check)")
    ap.add_argument("--no-python", action="store_true", help="skip the Python-loop comparison")
    ap.add_argument("--json", help="write the figures here")
    ap.add_argument("--executable", help="the voxmocap-capture to run (default: the one on PATH; a build tree's "
                                         "bin/voxmocap-capture loads that tree's simulated driver)")
    ap.add_argument("--pipeline-workers", type=int, nargs="+", default=[2], metavar="N",
                    help="voxmocap-capture's --pipeline-workers; several values run one after another, "
                         "--rounds times, alternated")
    ap.add_argument("--heading-search", nargs="+", default=["adaptive"], choices=["adaptive", "full", "light"],
                    help="voxmocap-capture's --heading-search; several values are alternated as workers are")
    ap.add_argument("--rounds", type=int, default=1, help="rounds of the --pipeline-workers (and --heading-search) "
                                                          "values")
    args = ap.parse_args()
    work = Path(tempfile.mkdtemp(prefix="bench_capture_"))
    model, dataset = material(args, work)
    simulated_sensors(dataset, work)
    report = {"machine": f"{cpu_name()}, {os.cpu_count()} cores", "model": str(model), "dataset": str(dataset)}
    if args.soak:
        s, early, last = run_executable(model, dataset, work, args.soak, fast=True, exe=args.executable)
        growth = None if early is None or last is None else 100.0 * (last - early) / early
        report["soak"] = {"seconds": args.soak, "processed": s["processed"], "output_fps": s["output_fps"],
                          "rss_mb_after_60s": early, "rss_mb_end": last, "growth_percent": growth,
                          "target": "within 5% of the value after the first minute"}
        print(f"soak {args.soak:.0f} s as fast as possible: {s['processed']} frame sets ({s['output_fps']:.1f}/s); "
              f"resident memory {early:.1f} MB after 60 s, {last:.1f} MB at the end ({growth:+.2f}%)")
    else:
        print(f"{report['machine']}")
        report["voxmocap_capture"] = []
        for _ in range(args.rounds):
            for workers, search in [(w, h) for w in args.pipeline_workers for h in args.heading_search]:
                s, _, _ = run_executable(model, dataset, work, args.seconds, fast=False, exe=args.executable,
                                         workers=workers, heading_search=search)
                s["pipeline_workers"], s["heading_search"] = workers, search
                report["voxmocap_capture"].append(s)
                lat, st = s["latency_ms"], s["stage_ms"]
                print(f"voxmocap-capture --pipeline-workers {workers} --heading-search {search}, 3 simulated Xtions "
                      f"at 30 Hz for {args.seconds:.0f} s: {s['frame_sets']} frame sets, {s['processed']} processed "
                      f"({s['output_fps']:.1f}/s), {s['skipped']} skipped, {s.get('light_heading', 0)} on the light "
                      f"heading search; latency median {lat['median']:.1f} ms, "
                      f"p99 {lat['p99']:.1f} ms; per frame set " + ", ".join(f"{k} {v:.1f}" for k, v in st.items()) +
                      " ms")
                met = s["skipped"] == 0 and lat["median"] is not None and lat["median"] < 50
                print(f"target (0 skipped, median latency < 50 ms): {'met' if met else 'not met'}")
        if not args.no_python:
            p = run_python_loop(model, dataset, args.seconds)
            report["python_loop"] = p
            ratio = s["output_fps"] / p["output_fps"] if p["output_fps"] else float("inf")
            report["output_fps_ratio"] = ratio
            print(f"Python loop on the bindings, same sensors: {p['processed']} processed ({p['output_fps']:.1f}/s), "
                  f"{p['frames_dropped']} frames dropped by the sensor queues; voxmocap-capture/Python output fps "
                  f"= {ratio:.2f}")
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2))
    shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
