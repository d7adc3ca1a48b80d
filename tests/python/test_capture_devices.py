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

from capture_dataset import write_dataset

pytestmark = pytest.mark.skipif(not hasattr(_core, "open_devices"), reason="built without OpenNI2")

NAN = math.nan
# The simulated devices keep their configured pacing (manual: one frame a read).
PLAY_AS_READ = _core.SourceOptions(playback_speed=NAN) if hasattr(_core, "SourceOptions") else None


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
    with _core.open_devices(rig, PLAY_AS_READ) as source:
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
    with _core.open_devices(rig, _core.SourceOptions(playback_speed=NAN, reconnect=False)) as source:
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
    with _core.open_devices(rig, PLAY_AS_READ) as source:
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
    with _core.open_devices(rig, PLAY_AS_READ) as source:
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
        _core.open_devices(rig, _core.SourceOptions(queue_capacity=0))
    with pytest.raises(ValueError, match="no dataset.json"):
        _core.open_dataset_source(str(tmp_path))


def test_source_options_validate_each_attribute():
    options = _core.SourceOptions(queue_capacity=4, sync=_core.SyncConfig(tolerance_us=2000))
    assert (options.queue_capacity, options.sync.tolerance_us, options.sync.frame_rate_hz) == (4, 2000, 30.0)
    assert options.drop_oldest and options.reconnect and options.playback_speed == -1.0
    for field, bad in (("queue_capacity", 0), ("lost_timeout_ms", 0), ("reconnect_interval_ms", -5),
                       ("playback_speed", -2.0)):
        with pytest.raises(ValueError, match=field):
            setattr(options, field, bad)
    assert options.queue_capacity == 4 and options.playback_speed == -1.0  # a refused value leaves them as they were
    options.sync.max_wait_us = 70000  # sync is the options' own, not a copy
    assert options.sync.max_wait_us == 70000
    with pytest.raises(ValueError, match="tolerance_us"):
        options.sync.tolerance_us = -1
    with pytest.raises(ValueError, match="frame_rate_hz"):
        options.sync = _core.SyncConfig(frame_rate_hz=0.0)
    with pytest.raises(ValueError, match="frame_rate_hz"):
        _core.SyncConfig(frame_rate_hz=math.inf)
    options.playback_speed = NAN
    assert "playback_speed=nan" in repr(options) and "tolerance_us=2000" in repr(options)
    with pytest.raises(TypeError):
        _core.SourceOptions(4)  # keywords only: ten positional numbers would be unreadable
