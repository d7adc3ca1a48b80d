"""A small dataset folder for the sensor layer's tests: seeded random depth (every pixel a
different value from frame to frame, so a wrong frame cannot pass for a right one) and
per-sensor timestamps 1 ms apart."""

import json

import numpy as np

from voxmocap import _core


def write_dataset(path, num_sensors=3, num_frames=6, seed=3):
    """A small dataset folder: seeded depth, per-sensor timestamps 1 ms apart."""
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
    depth = np.zeros((num_sensors, num_frames, 480, 640), np.uint16)
    stamps = np.zeros((num_sensors, num_frames), np.int64)
    rows = ["frame,sensor,timestamp_us"]
    for s in range(num_sensors):
        folder = path / "seq" / "depth" / f"xtion{s + 1}"
        folder.mkdir(parents=True)
        for f in range(num_frames):
            depth[s, f] = rng.integers(0, 9000, (480, 640), dtype=np.uint16)
            _core.write_png16(str(folder / f"{f:06d}.png"), depth[s, f])
            stamps[s, f] = f * 33333 + 1000 * s + 5000
            rows.append(f"{f},xtion{s + 1},{stamps[s, f]}")
    (path / "seq" / "timestamps.csv").write_text("\n".join(rows) + "\n")
    meta = {"format": "voxmocap-dataset", "format_version": 1, "sensors": [f"xtion{s + 1}" for s in range(num_sensors)],
            "frame_rate_hz": 30.0, "sequences": [{"name": "seq", "num_frames": num_frames}]}
    (path / "dataset.json").write_text(json.dumps(meta))
    return rig, depth, stamps
