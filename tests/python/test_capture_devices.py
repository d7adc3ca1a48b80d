"""The sensor layer from Python with real OpenNI2 and the simulated Xtion driver: devices
listed, frame sets equal to the dataset's frames bit for bit, recording and playback,
faults, and the errors Python sees."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

from voxmocap import _core

pytestmark = pytest.mark.skipif(not hasattr(_core, "open_devices"), reason="built without OpenNI2")

NAN = math.nan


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


@pytest.fixture
def sim(tmp_path, monkeypatch):
    """Writes a dataset and points the simulated driver at it; returns a configure(faults, pacing)."""
    rig, depth, stamps = write_dataset(tmp_path / "dataset")

    def configure(faults=None, pacing="manual"):
        config = {"dataset": str(tmp_path / "dataset"), "sequence": "seq", "pacing": pacing, "faults": faults or {}}
        (tmp_path / "simxtion.json").write_text(json.dumps(config))
        monkeypatch.setenv("VOXMOCAP_SIMXTION_CONFIG", str(tmp_path / "simxtion.json"))
        return rig, depth, stamps

    return configure


def test_devices_listed_and_frame_sets_bit_exact(sim):
    rig, depth, stamps = sim()
    devices = [d for d in _core.list_capture_devices() if d.uri.startswith("simxtion://")]
    assert [(d.uri, d.serial, d.vendor) for d in devices] == [
        (f"simxtion://xtion{s}", f"xtion{s}", "voxmocap") for s in (1, 2, 3)]
    with _core.open_devices(rig, playback_speed=NAN) as source:
        sets = list(source)
        assert [b["how"] for b in source.bindings()] == ["enumeration order"] * 3
        counters = source.counters()
    assert len(sets) == 6
    for f, fs in enumerate(sets):
        assert fs.complete and fs.index == f
        for s in range(3):
            assert fs.depth[s].dtype == np.uint16 and fs.depth[s].shape == (480, 640)
            np.testing.assert_array_equal(fs.depth[s], depth[s, f])
            assert fs.timestamps_us[s] == stamps[s, f]
            assert fs.frame_indices[s] == f + 1
        assert fs.spread_us == 2000
    assert all(c["delivered"] == 6 and c["dropped_queue"] == 0 for c in counters)


def test_unknown_serial_is_a_value_error_naming_it(sim):
    rig, _, _ = sim()
    data = json.loads(rig.to_json())
    data["sensors"][1]["device"] = "XTION-404"
    bad = _core.Rig.from_json(json.dumps(data))
    assert bad.sensors[1].device == "XTION-404"
    with pytest.raises(ValueError, match="'XTION-404'"):
        _core.open_devices(bad)


def test_lost_device_and_corrupt_frame_are_reported(sim):
    rig, depth, _ = sim({"xtion2": {"disconnect_after_frames": 2}, "xtion3": {"corrupt_frames": [4]}})
    with _core.open_devices(rig, playback_speed=NAN, reconnect=False) as source:
        sets = [source.next(timeout_ms=5000) for _ in range(6)]
        events = source.events()
        counters = source.counters()
    assert all(fs is not None for fs in sets)
    assert [fs.present[1] for fs in sets] == [True, True, False, False, False, False]
    assert [fs.present[2] for fs in sets] == [True, True, True, True, False, True]
    for f, fs in enumerate(sets):
        np.testing.assert_array_equal(fs.depth[0], depth[0, f])
        assert fs.depth[1] is None or np.array_equal(fs.depth[1], depth[1, f])
    lost = [e for e in events if e["kind"] == "lost"]
    assert lost and lost[0]["sensor"] == "xtion2" and lost[0]["detail"] == "device unplugged"
    assert counters[2]["corrupt"] == 1


def test_record_and_play_back(sim, tmp_path):
    """Recorded while read (the frames read are exact), played back with the devices' own
    timestamps in order. (Depth after playback is not compared: tests/cpp/capture's
    disabled RecordedOniFilesPlayBackBitForBit says why.)"""
    rig, depth, stamps = sim()
    folder = tmp_path / "recording"
    with _core.open_devices(rig, playback_speed=NAN) as source:
        recording = source.record(str(folder))
        live = list(source)
        info = recording.stop()
    assert len(live) == 6
    for f, fs in enumerate(live):
        for s in range(3):
            np.testing.assert_array_equal(fs.depth[s], depth[s, f])
    frames = [s["frames"] for s in info["sensors"]]
    assert info["complete"] and all(4 <= n <= 6 for n in frames)
    meta = json.loads((folder / "recording.json").read_text())
    assert meta["complete"] and [s["serial"] for s in meta["sensors"]] == ["xtion1", "xtion2", "xtion3"]
    with _core.open_recording(str(folder)) as playback:
        sets = list(playback)
    assert len(sets) == max(frames)
    seen = [[] for _ in range(3)]
    for fs in sets:
        for s in range(3):
            if fs.present[s]:
                seen[s].append(fs.timestamps_us[s])
    for s in range(3):
        assert seen[s] == list(stamps[s, 6 - frames[s]:])


def test_truncated_oni_is_refused_with_what_it_holds(sim, tmp_path):
    rig, _, _ = sim()
    folder = tmp_path / "recording"
    with _core.open_devices(rig, playback_speed=NAN) as source:
        recording = source.record(str(folder))
        list(source)
        recording.stop()
    oni = folder / "xtion1.oni"
    whole = _core.inspect_oni_file(str(oni))
    assert whole["sound"] and whole["frames"] >= 4
    cut = tmp_path / "cut.oni"
    cut.write_bytes(oni.read_bytes()[: whole["sound_bytes"] * 2 // 3])
    check = _core.inspect_oni_file(str(cut))
    assert not check["sound"] and 1 <= check["frames"] < whole["frames"]
    one = _core.Rig([rig.sensors[0]])
    with pytest.raises(RuntimeError, match=f"cut.oni.*{check['frames']} whole frames"):
        _core.open_oni_files(one, [str(cut)])


def test_dataset_source_and_bad_options(sim, tmp_path):
    rig, depth, _ = sim()
    with _core.open_dataset_source(str(tmp_path / "dataset")) as source:
        sets = list(source)
    assert len(sets) == 6 and all(fs.complete for fs in sets)
    np.testing.assert_array_equal(sets[5].depth[2], depth[2, 5])
    with pytest.raises(ValueError, match="queue_capacity"):
        _core.open_devices(rig, queue_capacity=0)
    with pytest.raises(ValueError, match="no dataset.json"):
        _core.open_dataset_source(str(tmp_path))
