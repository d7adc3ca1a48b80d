"""Calibration from a ball: the studio's calibration sessions, calibrated and scored against
the true rig they were rendered from (rig_true.json)."""

import json
import shutil

import numpy as np
import pytest

from voxmocap import _core
from voxmocap.calibration import CalibrationError, calibrate, compare_rigs
from voxmocap.io.dataset import Dataset
from voxmocap.io.rig import load_rig, look_at
from voxmocap.studio.calibration_session import TRUE_RIG_FILE, parse_target
from voxmocap.studio.simulate import SimulateConfig, simulate


def session(folder, **kw):
    base = dict(sensors=3, frames=60, background_frames=5, seed=3, workers=1, calibration_target="sphere:0.20")
    base.update(kw)
    simulate(SimulateConfig(**base), folder, progress=False)
    return folder


@pytest.fixture(scope="module")
def three_sensors(tmp_path_factory):
    return session(tmp_path_factory.mktemp("calib3") / "ds")


@pytest.fixture(scope="module")
def three_sensors_calibrated(three_sensors, tmp_path_factory):
    out = tmp_path_factory.mktemp("calib3_out")
    result = calibrate(three_sensors, 0.20, out=out / "rig.json", report_dir=out / "report")
    return result, out


def test_parse_target():
    assert parse_target("sphere:0.20") == pytest.approx(0.20)
    for bad in ("cube:0.2", "sphere", "sphere:x", "sphere:5"):
        with pytest.raises(ValueError):
            parse_target(bad)


def test_session_writes_nominal_and_true_rigs(three_sensors):
    ds = Dataset(three_sensors)
    nominal, true = ds.rig, load_rig(three_sensors / TRUE_RIG_FILE)
    assert [s.name for s in nominal.sensors] == [s.name for s in true.sensors]
    for n, t in zip(nominal.sensors, true.sensors):
        a, b = np.array(n.world_from_camera), np.array(t.world_from_camera)
        shift = np.linalg.norm(a[:3, 3] - b[:3, 3])
        angle = np.degrees(np.arccos(np.clip((np.trace(a[:3, :3].T @ b[:3, :3]) - 1) / 2, -1, 1)))
        assert 0.01 < shift <= 0.04 + 1e-9 and 0.5 < angle <= 1.5 + 1e-9
        assert n.time_offset_us == 0
    assert true.sensors[0].time_offset_us == 0
    assert any(abs(s.time_offset_us) > 1000 for s in true.sensors[1:])
    seq = ds.sequences()[0]
    # Device clocks: every sensor stamps frame f at f * period.
    assert np.array_equal(seq.timestamps_us[:, 0], seq.timestamps_us[:, 2])
    assert ds.num_background_frames == 5


def test_calibration_recovers_the_true_rig(three_sensors, three_sensors_calibrated):
    result, out = three_sensors_calibrated
    errors = compare_rigs(result.rig, load_rig(three_sensors / TRUE_RIG_FILE))
    print(json.dumps(errors, indent=1))
    assert errors["max_relative_rotation_deg"] < 0.3
    assert errors["max_relative_translation_mm"] < 10
    assert errors["max_world_rotation_deg"] < 0.3
    assert errors["max_world_translation_mm"] < 10
    assert errors["max_floor_angle_deg"] < 0.2
    assert errors["max_height_error_mm"] < 5
    assert errors["max_time_offset_error_us"] < 2000
    assert result.warnings == []
    for s in result.report["sensors"]:
        assert s["frames_used"] >= 40 and s["residual_rms_mm"] < 10


def test_calibration_writes_rig_and_report(three_sensors_calibrated):
    result, out = three_sensors_calibrated
    rig = load_rig(out / "rig.json")
    assert rig.to_json() == result.rig.to_json()
    report = json.loads((out / "report" / "report.json").read_text())
    assert [s["sensor"] for s in report["sensors"]] == ["xtion1", "xtion2", "xtion3"]
    png = (out / "report" / "tracks_top.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    assert not list(out.glob(".*tmp"))


def _copy_blinding(src, dst, sensor):
    """A copy of the session in which `sensor` sees only the empty room."""
    shutil.copytree(src, dst)
    empty = dst / "background" / sensor / "000000.png"
    for png in (dst / "calib0000" / "depth" / sensor).glob("*.png"):
        shutil.copyfile(empty, png)
    return dst


def test_a_sensor_that_never_saw_the_ball_is_named(three_sensors, tmp_path):
    blind = _copy_blinding(three_sensors, tmp_path / "blind", "xtion2")
    with pytest.raises(CalibrationError, match=r"sensor 'xtion2' found the ball in 0 of 60 frames"):
        calibrate(blind, 0.20, out=tmp_path / "rig.json")
    assert not (tmp_path / "rig.json").exists()


def test_frames_a_sensor_lacks_are_left_out_and_said(three_sensors, three_sensors_calibrated, tmp_path):
    """A sensor that dropped out for a moment of the take (its frames missing, one damaged):
    calibrated from the others' frames and its own remaining ones, with a warning."""
    damaged = tmp_path / "dropout"
    shutil.copytree(three_sensors, damaged)
    frames = sorted((damaged / "calib0000" / "depth" / "xtion2").glob("*.png"))
    for png in frames[20:24]:
        png.unlink()
    frames[30].write_bytes(frames[30].read_bytes()[:100])
    result = calibrate(damaged, 0.20, out=tmp_path / "rig.json")
    assert result.warnings == ["sensor 'xtion2': 5 of 60 frames missing or unreadable (left out)"]
    errors = compare_rigs(result.rig, three_sensors_calibrated[0].rig)
    assert errors["max_relative_rotation_deg"] < 0.1 and errors["max_relative_translation_mm"] < 3


def test_the_wrong_radius_is_refused(three_sensors, tmp_path):
    with pytest.raises(CalibrationError, match=r"radius .*0\.100 m"):
        calibrate(three_sensors, 0.10, out=tmp_path / "rig.json")
    assert not (tmp_path / "rig.json").exists()


def test_unknown_reference(three_sensors):
    with pytest.raises(CalibrationError, match="reference sensor 'kinect'"):
        calibrate(three_sensors, 0.20, reference="kinect")


def test_cli_calibrate(three_sensors, tmp_path, capsys):
    from voxmocap.cli import main

    code = main(["calibrate", str(three_sensors), "--out", str(tmp_path / "rig.json"), "--target", "sphere:0.20",
                 "--reference", "xtion2", "--report", str(tmp_path / "report")])
    assert code == 0
    printed = capsys.readouterr().out
    assert "xtion3" in printed and "wrote" in printed
    rig = load_rig(tmp_path / "rig.json")
    errors = compare_rigs(rig, load_rig(three_sensors / TRUE_RIG_FILE), reference="xtion2")
    assert errors["max_relative_rotation_deg"] < 0.3
    # The reference keeps its clock: its offset is the nominal one.
    assert rig.sensors[rig.index_of("xtion2")].time_offset_us == 0
    assert main(["calibrate", str(three_sensors), "--out", str(tmp_path / "x.json"), "--target", "cube:1"]) == 2


def _uneven_rig(path, n=4):
    heights = [0.9, 1.3, 1.8, 2.2][:n]
    sensors = []
    for i in range(n):
        a = -np.pi / 2 + 2 * np.pi * i / n
        eye = np.array([2.7 * np.cos(a), 2.7 * np.sin(a), heights[i]])
        sensors.append(_core.Sensor(f"xtion{i + 1}", _core.Intrinsics.xtion_default(),
                                    look_at(eye, np.array([0.0, 0.0, 1.0])), 0))
    _core.Rig(sensors).save(str(path))
    return path


@pytest.mark.slow
def test_four_sensors_of_uneven_heights(tmp_path):
    ds = session(tmp_path / "ds", sensors=4, frames=90, seed=11, rig=str(_uneven_rig(tmp_path / "rig_nominal.json")))
    result = calibrate(ds, 0.20)
    errors = compare_rigs(result.rig, load_rig(ds / TRUE_RIG_FILE))
    print(json.dumps(errors, indent=1))
    assert errors["max_relative_rotation_deg"] < 0.3
    assert errors["max_relative_translation_mm"] < 10
    assert errors["max_floor_angle_deg"] < 0.2
    assert errors["max_height_error_mm"] < 5
    assert errors["max_time_offset_error_us"] < 2000


def test_engine_border_checks():
    k = _core.Intrinsics.xtion_default()
    background = np.zeros((480, 640), np.uint16)
    with pytest.raises(TypeError, match="depths"):
        _core.detect_balls(k, np.zeros((2, 480, 640), np.float32), background)
    with pytest.raises(ValueError, match="depths"):
        _core.detect_balls(k, np.zeros((2, 480, 641), np.uint16), background)
    bad = _core.BallDetectorConfig()
    bad.radius_m = -1.0
    with pytest.raises(ValueError, match="radius_m"):
        _core.detect_balls(k, np.zeros((1, 480, 640), np.uint16), background, bad)
    found = _core.detect_balls(k, np.zeros((3, 480, 640), np.uint16), background)
    assert found["found"].tolist() == [False, False, False] and found["centre_m"].shape == (3, 3)
    t = np.arange(20, dtype=np.int64) * 33333
    c = np.column_stack([np.sin(np.arange(20.0)), np.cos(np.arange(20.0)), 2 + 0.1 * np.arange(20.0)])
    with pytest.raises(ValueError, match="sensor 'b': the ball was found in 0 frames"):
        _core.register_tracks([("a", t, c), ("b", np.zeros(0, np.int64), np.zeros((0, 3)))])


def test_cli_simulate_calibration_session(tmp_path):
    from voxmocap.cli import main

    assert main(["simulate", str(tmp_path / "s"), "--calibration-target", "sphere:0.15", "--frames", "2",
                 "--sensors", "2", "--seed", "1", "--quiet"]) == 0
    ds = Dataset(tmp_path / "s")
    assert ds.sequence_names == ["calib0000"] and len(ds.sequences()[0]) == 2
    assert ds.provenance["calibration"]["radius_m"] == pytest.approx(0.15)
    assert load_rig(tmp_path / "s" / TRUE_RIG_FILE).sensors[1].time_offset_us != 0


def test_the_route_through_oni_recordings_calibrates_as_the_dataset_does(three_sensors, three_sensors_calibrated,
                                                                        tmp_path, capsys):
    # record (the simulated Xtions playing the session's empty room, then its take) -> calibrate
    # the recording: the same rig as calibrating the session's dataset, since the recorded
    # frames and their times are the dataset's.
    pytest.importorskip("voxmocap._core").open_devices
    from voxmocap.cli import main

    assert main(["record", "--play-dataset", str(three_sensors), "--background", "--out", str(tmp_path / "empty")]) == 0
    assert main(["record", "--play-dataset", str(three_sensors), "--out", str(tmp_path / "take")]) == 0
    capsys.readouterr()
    assert main(["calibrate", str(tmp_path / "take"), "--out", str(tmp_path / "rig.json")]) == 2
    assert "needs --background" in capsys.readouterr().err
    assert main(["calibrate", str(tmp_path / "take"), "--background", str(tmp_path / "empty"),
                 "--out", str(tmp_path / "rig.json")]) == 0
    from_recording = load_rig(tmp_path / "rig.json")
    from_dataset = load_rig(three_sensors_calibrated[1] / "rig.json")
    for a, b in zip(from_recording.sensors, from_dataset.sensors):
        assert a.name == b.name and a.time_offset_us == b.time_offset_us
        np.testing.assert_allclose(a.world_from_camera, b.world_from_camera, atol=1e-9)
    assert main(["calibrate", str(three_sensors), "--background", "3", "--out", str(tmp_path / "x.json")]) == 2
