"""Live capture end to end, as a lab runs it: the voxmocap-capture executable reading the
simulated Xtions through real OpenNI2 (the driver tools/setup.sh installs), its lines
scored against the dataset the sensors play, and `voxmocap capture` (the same loop from
Python). The live and the offline paths must agree frame for frame."""

import json
import os
import shutil
import signal
import socket
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from stand_in_dataset import write_any_model, write_stand_in_dataset

from voxmocap import _core
from voxmocap.evaluation.evaluate import evaluate_fused
from voxmocap.evaluation.stream_score import score_stream
from voxmocap.export.stream import read_skeleton_stream
from voxmocap.io.dataset import Dataset
from voxmocap.io.model_file import load_forest

FRAMES = 12
EXECUTABLE = shutil.which("voxmocap-capture")


@pytest.fixture(scope="module")
def scene(tmp_path_factory, rig3):
    root = tmp_path_factory.mktemp("live")
    ds = write_stand_in_dataset(root / "ds", rig3, frames=FRAMES)
    return {"root": root, "ds": ds, "model": write_any_model(root / "m.vxf"),
            "forest_heading_model": write_any_model(root / "forest_heading.vxf", heading_sign="forest")}


def simulated_sensors(scene, tmp_path, monkeypatch, **config) -> None:
    """Points the simulated Xtion driver (for this test's subprocesses) at the stand-in dataset."""
    path = tmp_path / "simxtion.json"
    path.write_text(json.dumps({"dataset": str(scene["ds"]), "pacing": "realtime", **config}))
    monkeypatch.setenv("VOXMOCAP_SIMXTION_CONFIG", str(path))


def capture(scene, out, *extra, timeout=120, model="model"):
    assert EXECUTABLE, "voxmocap-capture is not on PATH: tools/setup.sh installs it with the package"
    cmd = [EXECUTABLE, "--model", str(scene[model]), "--rig", str(scene["ds"] / "rig.json"), "--source", "devices",
           "--background", str(scene["ds"]), "--out", str(out), "--summary-json", str(out) + ".summary.json", *extra]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    assert run.returncode == 0, run.stderr
    return json.loads(Path(str(out) + ".summary.json").read_text()), run.stderr


@pytest.mark.parametrize("model,workers", [("model", 2), ("forest_heading_model", 2), ("forest_heading_model", 1)])
def test_live_lines_score_as_the_offline_evaluation(scene, tmp_path, monkeypatch, model, workers):
    """Also where each frame set follows the headings of the one before (the forest's
    heading rule): live capture and evaluation follow alike, with two frame sets in flight
    (the later waits for the earlier's headings) as with one."""
    simulated_sensors(scene, tmp_path, monkeypatch)
    out = tmp_path / "skeletons.jsonl"
    summary, stderr = capture(scene, out, "--as-fast-as-possible", "--pipeline-workers", str(workers), model=model)
    assert summary["processed"] == FRAMES and summary["skipped"] == 0 and summary["incomplete"] == 0
    assert "xtion1 <- simxtion://xtion1" in stderr  # the device mapping is shown

    ds = Dataset(scene["ds"])
    stream = read_skeleton_stream(out)
    assert len(stream.frames) == FRAMES and not stream.truncated
    live = score_stream(stream, ds)
    assert live.unmatched == 0 and sum(live.coverage()["frames_without_line"].values()) == 0
    offline = evaluate_fused(load_forest(scene[model]), ds, progress=False, with_confusion=False)
    assert live.evaluation.summary()["overall"]["map_10cm"] == offline.summary()["overall"]["map_10cm"]
    for a, b in zip(sorted(live.evaluation.records, key=lambda r: r.frame), offline.records):
        assert a.frame == b.frame
        np.testing.assert_allclose(a.estimate_m, b.estimate_m, atol=1e-6, equal_nan=True)


def test_at_the_sensors_pace_skipped_sets_are_counted_and_kept_lines_agree(scene, tmp_path, monkeypatch):
    simulated_sensors(scene, tmp_path, monkeypatch)
    out = tmp_path / "realtime.jsonl"
    summary, _ = capture(scene, out, "--realtime")
    assert summary["frame_sets"] == FRAMES
    assert summary["processed"] + summary["skipped"] == FRAMES
    assert summary["lines_written"] == summary["processed"] > 0
    offline = {r.frame: r for r in evaluate_fused(load_forest(scene["model"]), Dataset(scene["ds"]),
                                                  progress=False, with_confusion=False).records}
    for r in score_stream(read_skeleton_stream(out), Dataset(scene["ds"])).evaluation.records:
        np.testing.assert_allclose(r.estimate_m, offline[r.frame].estimate_m, atol=1e-6, equal_nan=True)


def test_sigterm_mid_capture_closes_every_file_whole_and_exits_0(scene, tmp_path, monkeypatch):
    simulated_sensors(scene, tmp_path, monkeypatch, loop=True)
    out = tmp_path / "stopped.jsonl"
    cmd = [EXECUTABLE, "--model", str(scene["model"]), "--rig", str(scene["ds"] / "rig.json"), "--background",
           str(scene["ds"]), "--out", str(out), "--record", str(tmp_path / "rec")]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and (not out.exists() or out.stat().st_size < 2000):
        time.sleep(0.1)
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 0, stderr
    assert "capture stopped (stop requested)" in stderr
    stream = read_skeleton_stream(out)
    assert len(stream.frames) > 0 and not stream.truncated
    recording = json.loads((tmp_path / "rec" / "recording.json").read_text())
    assert recording["complete"] and all(s["frames"] > 0 for s in recording["sensors"])
    for s in recording["sensors"]:
        check = _core.inspect_oni_file(str(tmp_path / "rec" / s["file"]))
        assert check["sound"] and check["frames"] == s["frames"], check


def test_a_lost_sensor_flags_its_lines_and_the_others_go_on(scene, tmp_path, monkeypatch):
    # At the sensors' pace, the scene looping, xtion2 unplugged after 3 frames and back 1 s later.
    simulated_sensors(scene, tmp_path, monkeypatch, loop=True,
                      faults={"xtion2": {"disconnect_after_frames": 3, "reconnect_after_ms": 1000}})
    out = tmp_path / "lost.jsonl"
    summary, _ = capture(scene, out, "--realtime", "--seconds", "4", "--threads", "1")
    assert summary["stop_reason"] == "time limit"
    lines = [json.loads(x) for x in out.read_text().splitlines()]
    flagged = [i for i, x in enumerate(lines) if x["missing_sensors"] == ["xtion2"]]
    assert flagged and all(lines[i]["sensors"] == ["xtion1", "xtion3"] for i in flagged)
    assert any(not x["missing_sensors"] for x in lines[flagged[-1] + 1:]), "xtion2 rejoined"
    by_name = {s["name"]: s for s in summary["sensors"]}
    assert by_name["xtion2"]["losses"] >= 1 and by_name["xtion2"]["reconnects"] >= 1
    assert by_name["xtion1"]["losses"] == by_name["xtion3"]["losses"] == 0
    assert summary["incomplete"] == sum(1 for x in lines if x["missing_sensors"])
    assert any(e["sensor"] == "xtion2" and e["kind"] == "lost" for e in summary["events"])


def test_a_rig_whose_other_sensors_ended_stops_though_one_stays_lost(scene, tmp_path, monkeypatch):
    simulated_sensors(scene, tmp_path, monkeypatch, faults={"xtion2": {"disconnect_after_frames": 3}})
    summary, _ = capture(scene, tmp_path / "ended.jsonl", "--realtime", timeout=60)
    assert summary["stop_reason"] == "source ended"
    assert {s["name"]: s["losses"] for s in summary["sensors"]}["xtion2"] == 1


def test_a_corrupt_model_is_refused_before_capture(scene, tmp_path):
    bad = tmp_path / "bad.vxf"
    data = bytearray(Path(scene["model"]).read_bytes())
    data[len(data) // 2] ^= 0xFF
    bad.write_bytes(bytes(data))
    out = tmp_path / "never.jsonl"
    run = subprocess.run([EXECUTABLE, "--model", str(bad), "--source", str(scene["ds"]), "--out", str(out)],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 1 and "bad.vxf" in run.stderr and "checksum" in run.stderr
    assert not out.exists()
    run = subprocess.run([EXECUTABLE, "--source", str(scene["ds"])], capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and "--model is required" in run.stderr


def test_python_capture_is_the_same_loop_and_sends_udp_on_request(scene, tmp_path):
    py_out, exe_out = tmp_path / "py.jsonl", tmp_path / "exe.jsonl"
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as rx:
        rx.bind(("127.0.0.1", 0))
        rx.settimeout(10)
        port = rx.getsockname()[1]
        run = subprocess.run([shutil.which("voxmocap") or "voxmocap", "capture", "--model", str(scene["model"]),
                              "--source", str(scene["ds"]), "--as-fast-as-possible", "--out", str(py_out),
                              "--udp", f"127.0.0.1:{port}"], capture_output=True, text=True, timeout=120)
        assert run.returncode == 0, run.stderr
        datagrams = [rx.recv(65536).decode() for _ in range(FRAMES)]
    assert "".join(datagrams) == py_out.read_text()
    assert "capture stopped (source ended)" in run.stderr
    run = subprocess.run([EXECUTABLE, "--model", str(scene["model"]), "--source", str(scene["ds"]),
                          "--as-fast-as-possible", "--out", str(exe_out)], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert exe_out.read_text() == py_out.read_text()
    assert len(py_out.read_text().splitlines()) == FRAMES
    # Two pipeline threads, from Python too: the same lines, in order.
    two_out = tmp_path / "two.jsonl"
    run = subprocess.run([shutil.which("voxmocap") or "voxmocap", "capture", "--model", str(scene["model"]),
                          "--source", str(scene["ds"]), "--as-fast-as-possible", "--out", str(two_out),
                          "--pipeline-workers", "2"], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert two_out.read_text() == py_out.read_text()


def test_the_light_heading_search_is_chosen_by_name_and_counted(scene, tmp_path):
    """--heading-search light: every frame set followed on the earlier axis alone, counted in
    the summary, the same lines from the executable and from Python; a wrong name is refused."""
    model = str(scene["forest_heading_model"])
    base = ["--model", model, "--source", str(scene["ds"]), "--as-fast-as-possible", "--heading-search", "light"]
    exe_out, py_out = tmp_path / "exe.jsonl", tmp_path / "py.jsonl"
    run = subprocess.run([EXECUTABLE, *base, "--out", str(exe_out), "--summary-json", str(tmp_path / "exe.json")],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert json.loads((tmp_path / "exe.json").read_text())["light_heading"] == FRAMES
    assert f"heading: {FRAMES} frame sets followed on the earlier axis alone" in run.stderr
    run = subprocess.run([shutil.which("voxmocap") or "voxmocap", "capture", *base, "--out", str(py_out)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert f"heading: {FRAMES} frame sets followed on the earlier axis alone" in run.stderr
    assert py_out.read_text() == exe_out.read_text() and len(py_out.read_text().splitlines()) == FRAMES
    run = subprocess.run([EXECUTABLE, "--model", model, "--source", str(scene["ds"]), "--heading-search", "fast"],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and "expected adaptive, full or light, got 'fast'" in run.stderr


def test_the_python_tracker_reads_the_settings_the_engine_reads(scene):
    model = load_forest(scene["model"])
    c = _core.pipeline_config_of_model(model.to_bytes())
    assert c.canonical_heading is True and c.voxel_size_m == model.config.voxel_size_m
    from voxmocap.tracking.skeleton_tracker import SkeletonTracker

    ds = Dataset(scene["ds"])
    tracker = SkeletonTracker(ds.rig, ds.backgrounds(), model)
    assert tracker.canonical_heading and tracker.heading_sign == c.heading_sign
    assert tracker.mean_shift.target_radius_m == c.mean_shift.target_radius_m


def test_python_capture_shows_its_skeletons_in_rerun(scene, tmp_path):
    pytest.importorskip("rerun")
    from voxmocap.viewer import read_recording

    out, rrd = tmp_path / "py.jsonl", tmp_path / "live.rrd"
    run = subprocess.run([shutil.which("voxmocap") or "voxmocap", "capture", "--model", str(scene["model"]),
                          "--source", str(scene["ds"]), "--as-fast-as-possible", "--out", str(out),
                          "--save-rrd", str(rrd)], capture_output=True, text=True, timeout=180)
    assert run.returncode == 0, run.stderr
    lines = [json.loads(t) for t in out.read_text().splitlines()]
    assert len(lines) == FRAMES
    seen = read_recording(rrd)
    persons = {p["id"] for line in lines for p in line["persons"]}
    assert persons, "the stand-in person is found in some frame sets"
    for pid in persons:
        shown = [line for line in lines if any(p["id"] == pid for p in line["persons"])]
        assert seen[f"/world/skeleton/p{pid}"]["rows"] == len(shown)
        assert seen[f"/world/skeleton/p{pid}/bones"]["rows"] == len(shown)
    assert seen["/world/status"]["rows"] == FRAMES
    for sensor in Dataset(scene["ds"]).rig.sensors:
        assert seen[f"/world/sensors/{sensor.name}"]["static"]
        # Each frame set's depth, as a cloud of every 4th pixel's point.
        depth = seen[f"/world/depth/{sensor.name}"]
        assert depth["rows"] == FRAMES and 100 < depth["instances"]["Points3D:positions"]
    assert "frame" in seen["/world/status"]["timelines"]
    # Each person's carved voxels, one box a voxel coloured by its part, where it was found.
    for pid in persons:
        shown = [line for line in lines if any(p["id"] == pid for p in line["persons"])]
        voxels = seen[f"/world/voxels/p{pid}"]
        assert voxels["rows"] == len(shown)
        assert voxels["instances"]["Boxes3D:centers"] == voxels["instances"]["Boxes3D:colors"] > 100 * len(shown)
    # Fewer details a frame set: depths and voxels of every 4th, skeletons of each.
    sparse = tmp_path / "sparse.rrd"
    run = subprocess.run([shutil.which("voxmocap") or "voxmocap", "capture", "--model", str(scene["model"]),
                          "--source", str(scene["ds"]), "--as-fast-as-possible", "--out", str(tmp_path / "s.jsonl"),
                          "--save-rrd", str(sparse), "--view-every", "4"], capture_output=True, text=True, timeout=180)
    assert run.returncode == 0, run.stderr
    thin = read_recording(sparse)
    sensor = Dataset(scene["ds"]).rig.sensors[0].name
    assert thin[f"/world/depth/{sensor}"]["rows"] == (FRAMES + 3) // 4
    assert thin["/world/status"]["rows"] == FRAMES


def test_the_executable_shows_its_skeletons_through_the_python_viewer(scene, tmp_path):
    """voxmocap-capture --save hands the command to `voxmocap capture`, the same loop with
    rerun's SDK: the same lines as without a viewer, and the .rrd holds what they say."""
    pytest.importorskip("rerun")
    from voxmocap.viewer import read_recording

    out, rrd = tmp_path / "exe.jsonl", tmp_path / "exe.rrd"
    run = subprocess.run([EXECUTABLE, "--model", str(scene["model"]), "--source", str(scene["ds"]),
                          "--as-fast-as-possible", "--out", str(out), "--save", str(rrd), "--view-every", "3",
                          "--quiet"], capture_output=True, text=True, timeout=180)
    assert run.returncode == 0, run.stderr
    lines = [json.loads(t) for t in out.read_text().splitlines()]
    assert len(lines) == FRAMES
    seen = read_recording(rrd)
    sensor = Dataset(scene["ds"]).rig.sensors[0].name
    assert seen[f"/world/depth/{sensor}"]["rows"] == (FRAMES + 2) // 3
    assert seen["/world/status"]["rows"] == FRAMES
    for pid in {p["id"] for line in lines for p in line["persons"]}:
        shown = sum(any(p["id"] == pid for p in line["persons"]) for line in lines)
        assert seen[f"/world/skeleton/p{pid}"]["rows"] == shown


def test_the_executable_says_why_it_cannot_start_the_viewer(scene, tmp_path):
    env = dict(os.environ, VOXMOCAP_PYTHON=str(tmp_path / "no-such-python"))
    run = subprocess.run([EXECUTABLE, "--model", str(scene["model"]), "--source", str(scene["ds"]),
                          "--save", str(tmp_path / "x.rrd")], capture_output=True, text=True, timeout=60, env=env)
    assert run.returncode == 1
    assert "no-such-python" in run.stderr and "VOXMOCAP_PYTHON" in run.stderr
    assert not (tmp_path / "x.rrd").exists()
    for bad, says in ((["--view-every", "2"], "needs --rerun or --save"),
                      (["--rerun", "--save", "y.rrd"], "exclude each other"),
                      (["--save", "y.rrd", "--view-every", "0"], "at least 1")):
        run = subprocess.run([EXECUTABLE, "--model", str(scene["model"]), *bad], capture_output=True, text=True,
                             timeout=60, env=env)
        assert run.returncode == 2 and says in run.stderr


def test_frame_sets_reach_a_callback_with_their_depths_and_voxels(scene):
    seen = []

    def on_frame_set(frame, timestamp_us, depths, persons):
        seen.append((frame, timestamp_us, [d is not None for d in depths], persons))
        if len(seen) == 4:
            raise ValueError("enough")

    with pytest.raises(ValueError, match="enough"):
        _core.run_capture(str(scene["model"]), source=str(scene["ds"]), realtime=False, on_frame_set=on_frame_set,
                          keep_voxels=True)
    ds = Dataset(scene["ds"])
    assert [f for f, *_ in seen] == [0, 1, 2, 3]
    for frame, timestamp_us, present, persons in seen:
        assert all(present) and len(present) == len(ds.rig.sensors)
        for p in persons:
            n = len(p["voxel_centres_m"])
            assert n > 100 and p["voxel_parts"].shape == (n,) and p["voxel_parts"].max() < _core.NUM_PARTS
            assert p["voxel_size_m"] == pytest.approx(0.01)
            # The voxels lie around the found joints, in world coordinates.
            found = p["joints_m"][p["found"]]
            centre = p["voxel_centres_m"].mean(axis=0)
            assert np.linalg.norm(found.mean(axis=0)[:2] - centre[:2]) < 0.3
    assert any(persons for *_, persons in seen), "the stand-in person is found"
    # Without keep_voxels the voxels are not handed over.
    plain = []
    _core.run_capture(str(scene["model"]), source=str(scene["ds"]), realtime=False, max_frame_sets=2,
                      on_frame_set=lambda *a: plain.append(a[3]))
    assert plain and all(p["voxel_centres_m"] is None for persons in plain for p in persons)


def test_a_line_callback_that_raises_stops_capture_with_its_error(scene, tmp_path):
    seen = []

    def on_line(text):
        seen.append(json.loads(text))
        if len(seen) == 3:
            raise ValueError("the viewer went away")

    with pytest.raises(ValueError, match="the viewer went away"):
        _core.run_capture(str(scene["model"]), source=str(scene["ds"]), realtime=False, on_line=on_line)
    assert 3 <= len(seen) < FRAMES and [line["frame"] for line in seen[:3]] == [0, 1, 2]
