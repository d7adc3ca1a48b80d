"""`voxmocap devices`, `record` and `import` with real OpenNI2 and the simulated Xtion
driver: a dataset played into .oni files and imported back is the same dataset bit for bit;
recordings stop cleanly on SIGTERM and Ctrl-C; damaged .oni files are refused or their whole
frames recovered, never a crash."""

from __future__ import annotations

import json
import os
import re
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from voxmocap import _core
from voxmocap.cli import main
from voxmocap.io.dataset import Dataset

from capture_dataset import write_dataset

pytestmark = pytest.mark.skipif(not hasattr(_core, "open_devices"), reason="built without OpenNI2")

BACKGROUND_FRAMES = 2


def add_background(path: Path, rig, seed=11):
    """Background frames for write_dataset's folder (seeded depth, as its frames)."""
    rng = np.random.default_rng(seed)
    frames = rng.integers(0, 9000, (len(rig.sensors), BACKGROUND_FRAMES, 480, 640), dtype=np.uint16)
    for s, sensor in enumerate(rig.sensors):
        (path / "background" / sensor.name).mkdir(parents=True)
        for f in range(BACKGROUND_FRAMES):
            _core.write_png16(str(path / "background" / sensor.name / f"{f:06d}.png"), frames[s, f])
    meta = json.loads((path / "dataset.json").read_text())
    meta["background_frames"] = BACKGROUND_FRAMES
    (path / "dataset.json").write_text(json.dumps(meta))
    return frames


@pytest.fixture
def dataset(tmp_path):
    rig, depth, stamps = write_dataset(tmp_path / "dataset")
    background = add_background(tmp_path / "dataset", rig)
    return tmp_path / "dataset", rig, depth, stamps, background


def point_driver_at(monkeypatch, tmp_path, dataset_path, **config):
    config = {"dataset": str(dataset_path), "sequence": "seq", **config}
    (tmp_path / "simxtion.json").write_text(json.dumps(config))
    monkeypatch.setenv("VOXMOCAP_SIMXTION_CONFIG", str(tmp_path / "simxtion.json"))
    return tmp_path / "simxtion.json"


def oni_records(path: Path):
    """(offset, type) of each record of an .oni file (header layout: recording.cc)."""
    data = path.read_bytes()
    pos, out = 24, []
    while pos + 28 <= len(data):
        magic, kind, _, fields, payload = struct.unpack_from("<5I", data, pos)
        if magic != 0x0052494E:
            break
        out.append((pos, kind))
        pos += fields + payload
    return out


def test_devices_lists_what_openni2_sees(dataset, tmp_path, monkeypatch, capsys):
    point_driver_at(monkeypatch, tmp_path, dataset[0], pacing="manual")
    assert main(["devices"]) == 0
    out = capsys.readouterr().out
    for s in (1, 2, 3):
        assert f"simxtion://xtion{s}" in out and f"xtion{s}" in out
    assert out.splitlines()[0].split() == ["URI", "VENDOR", "NAME", "SERIAL"]
    assert "voxmocap" in out  # the vendor


def test_devices_says_so_when_there_is_none(monkeypatch, capsys):
    monkeypatch.delenv("VOXMOCAP_SIMXTION_CONFIG", raising=False)
    if _core.list_capture_devices():
        pytest.skip("a real device is plugged in")
    assert main(["devices"]) == 0
    assert "OpenNI2 sees no device" in capsys.readouterr().out


def test_a_dataset_recorded_and_imported_is_the_same_bit_for_bit(dataset, tmp_path, capsys):
    path, rig, depth, stamps, background = dataset
    assert main(["record", "--play-dataset", str(path), "--out", str(tmp_path / "take")]) == 0
    out = capsys.readouterr().out
    assert "xtion1: 6 frames" in out and "xtion3 <- simxtion://xtion3" in out
    assert main(["record", "--play-dataset", str(path), "--background", "--out", str(tmp_path / "empty")]) == 0
    meta = json.loads((tmp_path / "take" / "recording.json").read_text())
    assert meta["complete"] and [s["frames"] for s in meta["sensors"]] == [6, 6, 6]
    assert [s["first_timestamp_us"] for s in meta["sensors"]] == list(stamps[:, 0])
    for s in range(3):
        assert _core.inspect_oni_file(str(tmp_path / "take" / f"xtion{s + 1}.oni"))["sound"]
    assert main(["import", str(tmp_path / "take"), "--out", str(tmp_path / "back"), "--sequence", "seq",
                 "--background", str(tmp_path / "empty")]) == 0
    assert "6 frame sets, 0 missing a sensor; 2 background frames; no joints.csv" in capsys.readouterr().out
    ds = Dataset(tmp_path / "back")
    seq = ds.sequence("seq")
    assert seq.num_frames == 6 and seq.joints_m is None and not (seq.path / "joints.csv").exists()
    np.testing.assert_array_equal(seq.timestamps_us, stamps.T)
    for f in range(6):
        for s, image in enumerate(seq.depth(f)):
            np.testing.assert_array_equal(image, depth[s, f], err_msg=f"frame {f} sensor {s}")
    for s, sensor in enumerate(rig.sensors):
        for f in range(BACKGROUND_FRAMES):
            image = _core.read_png16(str(ds.path / "background" / sensor.name / f"{f:06d}.png"), 640, 480)
            np.testing.assert_array_equal(image, background[s, f])
    assert ds.rig.to_json() == rig.to_json()


def test_import_takes_the_first_frame_sets_as_background_and_joints_when_given(dataset, tmp_path, capsys):
    path, rig, depth, _, _ = dataset
    assert main(["record", "--play-dataset", str(path), "--out", str(tmp_path / "take")]) == 0
    joints = tmp_path / "joints.csv"
    rows = ["frame,timestamp_us,joint,x_m,y_m,z_m"] + [f"{f},{f * 33333},head,0.1,0.2,{1.5 + f / 100}" for f in range(6)]
    joints.write_text("\n".join(rows) + "\n")
    assert main(["import", str(tmp_path / "take"), "--out", str(tmp_path / "ds"), "--background", "2",
                 "--joints", str(joints)]) == 0
    assert "4 joint rows, 2 beyond the recording dropped" in capsys.readouterr().out
    ds = Dataset(tmp_path / "ds")
    assert ds.num_background_frames == 2 and ds.sequence_names == ["take"]
    seq = ds.sequence("take")
    assert seq.num_frames == 4
    np.testing.assert_array_equal(seq.depth(0)[2], depth[2, 2])
    np.testing.assert_array_equal(seq.joints_m[:, 0, 2], [1.5, 1.51, 1.52, 1.53])
    assert main(["import", str(tmp_path / "take"), "--out", str(tmp_path / "ds2"), "--background", "9"]) == 2
    assert "fewer than the 9 background frame sets" in capsys.readouterr().err
    assert main(["import", str(tmp_path), "--out", str(tmp_path / "ds3")]) == 2
    assert f"{tmp_path}: neither a recording folder" in capsys.readouterr().err


def test_record_devices_for_seconds(dataset, tmp_path, monkeypatch, capsys):
    path, rig, _, _, _ = dataset
    point_driver_at(monkeypatch, tmp_path, path, pacing="realtime", loop=True)
    rig.save(str(tmp_path / "rig.json"))
    assert main(["record", "--rig", str(tmp_path / "rig.json"), "--out", str(tmp_path / "rec"), "--seconds", "1.5"]) == 0
    out = capsys.readouterr().out
    assert "xtion2 <- simxtion://xtion2 (serial xtion2) by enumeration order" in out and "stopped by time" in out
    meta = json.loads((tmp_path / "rec" / "recording.json").read_text())
    frames = [s["frames"] for s in meta["sensors"]]
    # 1.5 s at 30 Hz is 45; a loaded machine reads fewer (the device keeps one frame a stream),
    # and its stop may come late: the files hold at most 30 Hz over the time the recording took.
    took_s = float(re.search(r"recorded \d+ frame sets in ([\d.]+) s", out).group(1))
    assert took_s >= 1.5
    assert meta["complete"] and all(10 <= n <= 30 * (took_s + 0.1) + 3 for n in frames), (frames, took_s)
    for s in meta["sensors"]:
        assert f"{s['name']}: {s['frames']} frames" in out
        check = _core.inspect_oni_file(str(tmp_path / "rec" / s["file"]))
        assert check["sound"] and check["frames"] == s["frames"]


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_stops_a_recording_with_every_file_closed(dataset, tmp_path, monkeypatch, signum):
    path, rig, _, _, _ = dataset
    config = point_driver_at(monkeypatch, tmp_path, path, pacing="realtime", loop=True)
    rig.save(str(tmp_path / "rig.json"))
    env = {**os.environ, "VOXMOCAP_SIMXTION_CONFIG": str(config)}
    process = subprocess.Popen([sys.executable, "-m", "voxmocap", "record", "--rig", str(tmp_path / "rig.json"),
                                "--out", str(tmp_path / "rec")], env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    try:
        assert process.stdout.readline().startswith("recording (Ctrl-C stops)")
        time.sleep(1.0)
        process.send_signal(signum)
        out, err = process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()  # closes the pipes: a failure here leaves nothing open for later tests
    assert process.returncode == 0, err
    assert "stopped by signal" in out
    meta = json.loads((tmp_path / "rec" / "recording.json").read_text())
    assert meta["complete"]
    for s in meta["sensors"]:
        check = _core.inspect_oni_file(str(tmp_path / "rec" / s["file"]))
        assert check["sound"] and check["frames"] == s["frames"] >= 10, (s, check)
    with _core.open_recording(str(tmp_path / "rec")) as playback:
        assert len(list(playback)) >= 10


@pytest.fixture
def take(dataset, tmp_path):
    assert main(["record", "--play-dataset", str(dataset[0]), "--out", str(tmp_path / "take")]) == 0
    return tmp_path / "take"


def run_import(*args):
    """`voxmocap import` in a process of its own: a crash is a failed test, not a dead pytest."""
    env = dict(os.environ)
    return subprocess.run([sys.executable, "-m", "voxmocap", "import", *map(str, args)], env=env,
                          capture_output=True, text=True, timeout=120)


def test_a_cut_oni_is_refused_or_its_whole_frames_recovered(take, dataset, tmp_path):
    depth = dataset[2]
    oni = take / "xtion2.oni"
    whole = _core.inspect_oni_file(str(oni))
    oni.write_bytes(oni.read_bytes()[: whole["sound_bytes"] * 6 // 10])
    kept = _core.inspect_oni_file(str(oni))["frames"]
    assert 1 <= kept < 6
    refused = run_import(take, "--out", tmp_path / "ds")
    assert refused.returncode == 2 and not (tmp_path / "ds" / "dataset.json").exists()
    assert f"{oni}: " in refused.stderr and f"{kept} whole frames before it" in refused.stderr, refused.stderr
    recovered = run_import(take, "--out", tmp_path / "ds", "--recover", "--sequence", "seq")
    assert recovered.returncode == 0, recovered.stderr
    assert f"imported its {kept} whole frames" in recovered.stdout
    seq = Dataset(tmp_path / "ds").sequence("seq")
    assert seq.num_frames == 6
    present = [f for f in range(6) if (seq.path / "depth" / "xtion2" / f"{f:06d}.png").exists()]
    assert present == list(range(kept))
    for f in range(6):
        np.testing.assert_array_equal(_core.read_png16(str(seq.path / "depth" / "xtion1" / f"{f:06d}.png"), 640, 480),
                                      depth[0, f])
    for f in present:
        np.testing.assert_array_equal(_core.read_png16(str(seq.path / "depth" / "xtion2" / f"{f:06d}.png"), 640, 480),
                                      depth[1, f])


@pytest.mark.parametrize("where", ["record header", "file header node count", "frame payload"])
def test_a_bit_flipped_oni_never_crashes_the_import(take, dataset, tmp_path, where):
    oni = take / "xtion3.oni"
    data = bytearray(oni.read_bytes())
    frames = [pos for pos, kind in oni_records(oni) if kind == 0x0A]
    assert len(frames) == 6
    at = {"record header": frames[3] + 1, "file header node count": 20, "frame payload": frames[2] + 28 + 500}[where]
    # The node count 1 becomes 0 (a larger one would be harmless); elsewhere a high bit.
    data[at] ^= 0x01 if at == 20 else 0x10
    oni.write_bytes(bytes(data))
    result = run_import(take, "--out", tmp_path / "ds", "--sequence", "seq")
    assert result.returncode in (0, 2), result.stderr  # a negative code is a signal: a crash
    if where == "frame payload":
        # No checksum: the damage is inside compressed depth, which decodes to something; the
        # other sensors' frames are whole.
        assert result.returncode == 0, result.stderr
        seq = Dataset(tmp_path / "ds").sequence("seq")
        np.testing.assert_array_equal(seq.depth(5)[0], dataset[2][0, 5])
        return
    assert result.returncode == 2 and str(oni) in result.stderr, result.stderr
    recovered = run_import(take, "--out", tmp_path / "ds", "--recover", "--sequence", "seq")
    assert recovered.returncode == 0, recovered.stderr
    kept = 3 if where == "record header" else 6
    present = sorted(p.name for p in (tmp_path / "ds" / "seq" / "depth" / "xtion3").iterdir())
    assert present == [f"{f:06d}.png" for f in range(kept)]


@pytest.mark.parametrize("recover", [False, True])
def test_a_recording_json_naming_a_file_outside_its_folder_is_refused(take, tmp_path, recover):
    # A file name that leads out of the recording: the check, the playback and --recover's
    # repair (which writes the named file into a copy) would follow it out of their folders.
    outside = tmp_path / "outside.oni"
    (take / "xtion2.oni").rename(outside)
    meta = json.loads((take / "recording.json").read_text())
    meta["sensors"][1]["file"] = "../outside.oni"
    (take / "recording.json").write_text(json.dumps(meta))
    before = outside.read_bytes()
    result = run_import(take, "--out", tmp_path / "ds", *(["--recover"] if recover else []))
    assert result.returncode == 2, result.stderr
    assert "sensors[1].file" in result.stderr and "plain name" in result.stderr, result.stderr
    assert not (tmp_path / "ds").exists() and outside.read_bytes() == before
