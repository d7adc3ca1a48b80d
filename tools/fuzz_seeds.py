"""Writes the seed corpora of the libFuzzer targets (tests/fuzz) from the engine's own output:
trained models (voxel, with position tests and subset splits, depth-pixel; the payload after
the 24-byte header, as fuzz_model.cc takes it), rigs, intrinsics, and depth and label images
rendered from an analytic scene, .oni recordings of those images made through the simulated
Xtion driver (where it is installed: tools/setup.sh), and recording.json files. Uses
voxmocap._core (tools/setup.sh installs it).

    python tools/fuzz_seeds.py CORPUS_ROOT      (writes CORPUS_ROOT/{model,rig,png,oni,recording}/)
"""

from __future__ import annotations

import json
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

from voxmocap import _core

W, H = 80, 60


def sensor_json(name: str, angle: float, **extra) -> dict:
    eye = np.array([2.5 * math.cos(angle), 2.5 * math.sin(angle), 1.3])
    forward = np.array([0, 0, 0.9]) - eye
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0, 0, 1.0])
    right /= np.linalg.norm(right)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = right, np.cross(forward, right), forward, eye
    return {"name": name, "width": W, "height": H, "fx": 71.3, "fy": 71.3, "cx": 39.5, "cy": 29.5,
            "world_from_camera": m.tolist(), **extra}


def main(root: Path) -> None:
    for d in ("model", "rig", "png", "oni", "recording"):
        (root / d).mkdir(parents=True, exist_ok=True)
    rig_dict = {"format_version": 1, "sensors": [
        sensor_json("cam0", 0.3), sensor_json("cam1", 2.4, distortion=[0.05, -0.1, 0.001, -0.002, 0.01]),
        sensor_json("cam2", 4.5, time_offset_us=-4200)]}
    rig = _core.Rig.from_json(json.dumps(rig_dict))
    (root / "rig" / "rig3.json").write_text(rig.to_json())
    (root / "rig" / "rig1.json").write_text(json.dumps({"sensors": [rig_dict["sensors"][1]]}))
    (root / "rig" / "intrinsics.json").write_text(rig.sensors[1].intrinsics.to_json())

    solids = [_core.Solid.plane([0, 0, 0], [0, 0, 1], 100), _core.Solid.plane([4, 0, 0], [1, 0, 0], 101),
              _core.Solid.plane([-4, 0, 0], [-1, 0, 0], 102), _core.Solid.plane([0, 4, 0], [0, 1, 0], 103),
              _core.Solid.plane([0, -4, 0], [0, -1, 0], 104), _core.Solid.cylinder([0, 0, 0.1], [0, 0, 1.7], 0.2, 1),
              _core.Solid.sphere([0.1, 0.3, 1.2], 0.15, 2)]
    depth, ids = _core.AnalyticScene(solids).render(rig.sensors[0], 8.0)
    _core.write_png16(str(root / "png" / "depth.png"), depth)
    _core.write_png8(str(root / "png" / "labels.png"), ids)
    _core.write_png16(str(root / "png" / "depth_small.png"), np.ascontiguousarray(depth[:12, :16]), 9)

    occupancy, indices, labels = _core.forest_box_scene(5)
    ref = tuple(s // 2 for s in occupancy.shape)
    config = _core.ForestTrainConfig()
    config.num_trees, config.max_depth, config.num_candidates = 2, 4, 10
    config.subsample_fraction, config.num_classes = 0.02, 5
    models = {"voxel": _core.train_forest([(occupancy, indices, labels)], config, None)}
    config.position_share = 0.5
    config.test_family = _core.TestFamily.SUBSET
    models["position_subset"] = _core.train_forest([(occupancy, indices, labels, ref)], config, None)
    mask = np.isin(ids, (1, 2)).astype(np.uint8)
    rows, cols = np.nonzero(mask)
    pixels = np.ascontiguousarray(np.stack([cols, rows], axis=1).astype(np.int32))
    pixel_config = _core.ForestTrainConfig()
    pixel_config.num_trees, pixel_config.max_depth, pixel_config.num_candidates, pixel_config.num_classes = 1, 4, 10, 3
    models["pixel"] = _core.train_pixel_forest([(depth, mask, pixels, ids[rows, cols].copy())], pixel_config,
                                               _core.PixelFeatureConfig(), None)
    for name, model in models.items():
        (root / "model" / f"{name}.bin").write_bytes(bytes(model.to_bytes())[24:])
    write_oni_seeds(root / "oni", rig_dict["sensors"][0], depth)
    write_recording_seeds(root / "recording")
    print(f"fuzz seeds written under {root}")


def write_recording_seeds(out: Path) -> None:
    """recording.json of a one-sensor rig (fuzz_recording.cc's xtion1): a complete take, one cut
    off with a file that holds no frame, and one without first timestamps."""
    sensor = {"name": "xtion1", "file": "xtion1.oni", "uri": "sim://xtion1", "serial": "xtion1", "frames": 30,
              "first_timestamp_us": 1234567}
    take = {"format": "voxmocap-recording", "format_version": 1, "complete": True,
            "start_time_utc": "2026-12-17T12:00:00Z", "start_unix_us": 1797000000000000, "frame_rate_hz": 30.0,
            "sensors": [sensor]}
    (out / "complete.json").write_text(json.dumps(take, indent=2))
    cut = dict(take, complete=False, sensors=[dict(sensor, frames=0, first_timestamp_us=-1)])
    (out / "cut_off.json").write_text(json.dumps(cut, indent=2))
    bare = dict(take, sensors=[{k: v for k, v in sensor.items() if k != "first_timestamp_us"}])
    (out / "no_first_timestamp.json").write_text(json.dumps(bare))


def write_oni_seeds(out: Path, sensor: dict, depth: np.ndarray) -> None:
    """Recordings of 1 and 3 frames of `depth` (shifted a little a frame) by one sensor."""
    if not hasattr(_core, "open_devices"):
        print("no OpenNI2 in this build: no .oni seeds (the fuzzer starts from nothing)")
        return
    from voxmocap.capture.simulated import record_dataset

    for frames in (1, 3):
        with tempfile.TemporaryDirectory(prefix="voxmocap-fuzz-seeds-") as tmp:
            ds = Path(tmp) / "dataset"
            (ds / "seq" / "depth" / sensor["name"]).mkdir(parents=True)
            (ds / "rig.json").write_text(json.dumps({"format_version": 1, "sensors": [sensor]}))
            rows = ["frame,sensor,timestamp_us"]
            for f in range(frames):
                image = np.ascontiguousarray(np.roll(depth, f, axis=1))
                _core.write_png16(str(ds / "seq" / "depth" / sensor["name"] / f"{f:06d}.png"), image)
                rows.append(f"{f},{sensor['name']},{f * 33333}")
            (ds / "seq" / "timestamps.csv").write_text("\n".join(rows) + "\n")
            (ds / "dataset.json").write_text(json.dumps({
                "format": "voxmocap-dataset", "format_version": 1, "sensors": [sensor["name"]], "frame_rate_hz": 30.0,
                "sequences": [{"name": "seq", "num_frames": frames}]}))
            try:
                record_dataset(ds, Path(tmp) / "take")
            except (RuntimeError, ValueError) as e:
                print(f"no .oni seeds: the simulated driver did not record ({e})")
                return
            (out / f"frames{frames}.oni").write_bytes((Path(tmp) / "take" / f"{sensor['name']}.oni").read_bytes())


if __name__ == "__main__":
    main(Path(sys.argv[1]))
