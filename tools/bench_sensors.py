"""Benchmark of the sensor layer: simulated Xtions streaming through real OpenNI2 at 30 Hz
in real time, read by the capture layer (one reader thread a sensor, bounded queues, the
synchroniser) for a while.

Reports frames delivered against expected, complete frame sets, the sync spread (latest
minus earliest timestamp within a set) and the layer's CPU time per frame set (its
reader threads plus the consumer inside next(); the driver's own PNG decoding is not the
layer's and is left out).

    python tools/bench_sensors.py [--seconds 60] [--sensors 3] [--frames 30]

It uses the driver OpenNI2 finds: the build tree's when voxmocap._core is the build
tree's, the system's (tools/setup.sh installs it) otherwise.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from voxmocap import _core


def write_dataset(path: Path, num_sensors: int, num_frames: int, seed: int = 0) -> _core.Rig:
    """Sensors 2 ms apart in time, seeded depth (a box of noise over a flat wall)."""
    rng = np.random.default_rng(seed)
    k = _core.Intrinsics.xtion_default()
    sensors = []
    for s in range(num_sensors):
        pose = np.eye(4)
        pose[0, 3] = s
        sensors.append(_core.Sensor(f"xtion{s + 1}", k, pose))
    rig = _core.Rig(sensors)
    path.mkdir(parents=True, exist_ok=True)
    rig.save(str(path / "rig.json"))
    rows = ["frame,sensor,timestamp_us"]
    for s in range(num_sensors):
        folder = path / "seq" / "depth" / f"xtion{s + 1}"
        folder.mkdir(parents=True, exist_ok=True)
        for f in range(num_frames):
            depth = np.full((480, 640), 3000, np.uint16)
            depth[100:380, 200 + f:440 + f] = rng.integers(1500, 2500, (280, 240), dtype=np.uint16)
            _core.write_png16(str(folder / f"{f:06d}.png"), depth)
            rows.append(f"{f},xtion{s + 1},{f * 33333 + 2000 * s}")
    (path / "seq" / "timestamps.csv").write_text("\n".join(rows) + "\n")
    meta = {"format": "voxmocap-dataset", "format_version": 1,
            "sensors": [f"xtion{s + 1}" for s in range(num_sensors)], "frame_rate_hz": 30.0,
            "sequences": [{"name": "seq", "num_frames": num_frames}]}
    (path / "dataset.json").write_text(json.dumps(meta))
    return rig


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--sensors", type=int, default=3)
    parser.add_argument("--frames", type=int, default=30, help="distinct frames a sensor (looped)")
    args = parser.parse_args()
    if not hasattr(_core, "open_devices"):
        print("voxmocap._core was built without OpenNI2", file=sys.stderr)
        return 1

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        rig = write_dataset(tmp / "dataset", args.sensors, args.frames)
        config = {"dataset": str(tmp / "dataset"), "sequence": "seq", "pacing": "realtime", "loop": True}
        (tmp / "simxtion.json").write_text(json.dumps(config))
        os.environ["VOXMOCAP_SIMXTION_CONFIG"] = str(tmp / "simxtion.json")

        spreads, complete, sets = [], 0, 0
        with _core.open_devices(rig, _core.SourceOptions(playback_speed=math.nan)) as source:
            cpu0 = source.cpu_seconds
            start = time.monotonic()
            while time.monotonic() - start < args.seconds:
                fs = source.next(timeout_ms=1000)
                if fs is None:
                    continue
                sets += 1
                complete += fs.complete
                spreads.append(fs.spread_us)
            elapsed = time.monotonic() - start
            cpu = source.cpu_seconds - cpu0
            counters = source.counters()
            events = source.events()

    expected = elapsed * 30.0
    spreads = np.array(spreads or [0])
    print(f"{args.sensors} simulated sensors, 30 Hz, {elapsed:.1f} s")
    for name, c in zip([s.name for s in rig.sensors], counters):
        print(f"  {name}: delivered {c['delivered']} of ~{expected:.0f} expected ({100 * c['delivered'] / expected:.1f}%), "
              f"dropped {c['dropped_queue']}, late {c['late']}, duplicate {c['duplicate']}, "
              f"missing {c['missing']}, corrupt {c['corrupt']}")
    print(f"  frame sets: {sets} ({complete} complete, {100 * complete / max(sets, 1):.1f}%)")
    print(f"  sync spread: mean {spreads.mean() / 1000:.2f} ms, p99 {np.percentile(spreads, 99) / 1000:.2f} ms, "
          f"max {spreads.max() / 1000:.2f} ms")
    print(f"  layer CPU: {1000 * cpu / max(sets, 1):.3f} ms per frame set ({100 * cpu / elapsed:.1f}% of one core)")
    if events:
        print(f"  events: {[(e['sensor'], e['kind']) for e in events]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
