"""Core types: JSON forms, loaders that validate, round trips, the tables."""

import json

import numpy as np
import pytest

from voxmocap import _core, skeleton
from voxmocap.io.rig import load_rig, look_at, rig_from_dict, ring_rig


def rig_dict(**sensor_overrides):
    sensor = {"name": "xtion1", "width": 640, "height": 480, "fx": 570.3, "fy": 570.3, "cx": 319.5,
              "cy": 239.5, "distortion": [0, 0, 0, 0, 0],
              "world_from_camera": look_at([2, 0, 1.2], [0, 0, 1]).tolist()}
    sensor.update(sensor_overrides)
    return {"format_version": 1, "sensors": [sensor]}


def test_rig_file_round_trip(tmp_path):
    rig = ring_rig(num_sensors=4, jitter_m=0.05, seed=3)
    path = tmp_path / "rig.json"
    rig.save(str(path))
    back = load_rig(path)
    assert [s.name for s in back.sensors] == ["xtion1", "xtion2", "xtion3", "xtion4"]
    for a, b in zip(rig.sensors, back.sensors):
        assert a.intrinsics == b.intrinsics
        np.testing.assert_array_equal(a.world_from_camera, b.world_from_camera)
    assert back.to_json() == rig.to_json()


def test_ring_rig_is_seeded_and_looks_at_the_target():
    a, b = ring_rig(3, jitter_m=0.1, seed=5), ring_rig(3, jitter_m=0.1, seed=5)
    assert a.to_json() == b.to_json()
    assert a.to_json() != ring_rig(3, jitter_m=0.1, seed=6).to_json()
    rig = ring_rig(3, target_m=(0, 0, 0.9))
    for s in rig.sensors:
        target_camera = s.camera_from_world @ np.array([0, 0, 0.9, 1.0])
        uv = s.intrinsics.project(np.ascontiguousarray(target_camera[None, :3]))
        np.testing.assert_allclose(uv[0], [s.intrinsics.cx, s.intrinsics.cy], atol=1e-6)


@pytest.mark.parametrize(
    "overrides, field",
    [
        ({"fx": 0}, "sensors[0].fx"),
        ({"fy": -3}, "sensors[0].fy"),
        ({"width": 0}, "sensors[0].width"),
        ({"world_from_camera": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}, "sensors[0].world_from_camera"),
        ({"world_from_camera": (np.diag([1.1, 1, 1, 1])).tolist()}, "not a rigid transform"),
        ({"world_from_camera": (np.diag([1, -1, 1, 1])).tolist()}, "reflection"),
        ({"cx": float("nan")}, "rig.sensors[0].cx: must be finite"),
        ({"distortion": [0.1, float("inf"), 0, 0, 0]}, "rig.sensors[0].distortion[1]"),
        ({"name": 7}, "sensors[0].name"),
        ({"distortion": [1, 2, 3]}, "sensors[0].distortion"),
    ],
)
def test_rig_loader_names_the_bad_field(overrides, field):
    with pytest.raises(ValueError, match=field.replace("[", r"\[").replace("]", r"\]")):
        rig_from_dict(rig_dict(**overrides))


def test_rig_loader_missing_keys_and_files(tmp_path):
    d = rig_dict()
    del d["sensors"][0]["cy"]
    with pytest.raises(ValueError, match=r"sensors\[0\]: missing key 'cy'"):
        rig_from_dict(d)
    with pytest.raises(ValueError, match="missing key 'sensors'"):
        rig_from_dict({"format_version": 1})
    bad = tmp_path / "rig.json"
    bad.write_text('{"sensors": [')
    with pytest.raises(ValueError, match="not valid JSON"):
        load_rig(bad)
    nan = tmp_path / "nan.json"
    nan.write_text(json.dumps(rig_dict(fx=float("nan"))))
    with pytest.raises(ValueError, match=r"nan.json: rig.sensors\[0\].fx: must be finite"):
        load_rig(nan)
    with pytest.raises(FileNotFoundError):
        load_rig(tmp_path / "absent.json")
    with pytest.raises(RuntimeError, match="cannot open"):
        _core.Rig.load(str(tmp_path / "absent.json"))


def test_intrinsics_json_round_trip_and_validation():
    k = _core.Intrinsics(640, 480, 571.0, 569.0, 320.1, 240.2, [0.01, -0.02, 0.001, 0.0, 0.003])
    assert _core.Intrinsics.from_json(k.to_json()) == k
    with pytest.raises(ValueError, match="intrinsics.fx"):
        _core.Intrinsics(640, 480, 0.0, 569.0, 320.0, 240.0)
    with pytest.raises(ValueError, match="intrinsics.fy"):
        _core.Intrinsics.from_json('{"width": 640, "height": 480, "fx": 5, "fy": 0, "cx": 1, "cy": 1}')


def test_sensor_rejects_a_non_rigid_pose():
    m = np.eye(4)
    m[0, 1] = 0.2
    with pytest.raises(ValueError, match="world_from_camera"):
        _core.Sensor("a", _core.Intrinsics(), m)


def test_depth_frame_json_round_trip():
    depth = np.random.default_rng(0).integers(0, 65535, size=(48, 64), dtype=np.uint16)
    frame = _core.DepthFrame("xtion2", 33_366, depth)
    back = _core.DepthFrame.from_json(frame.to_json())
    assert back.sensor == "xtion2" and back.timestamp_us == 33_366
    np.testing.assert_array_equal(back.depth_mm, depth)
    assert not back.depth_mm.flags.writeable
    text = json.loads(frame.to_json())
    text["height"] = 47
    with pytest.raises(ValueError, match="depth_frame.depth_mm"):
        _core.DepthFrame.from_json(json.dumps(text))
    del text["encoding"]
    with pytest.raises(ValueError, match="missing key 'encoding'"):
        _core.DepthFrame.from_json(json.dumps(text))


def test_back_projection_inverts_projection(rig3):
    sensor = rig3.sensors[0]
    depth = np.zeros((480, 640), np.uint16)
    depth[100, 200] = 2000
    points = _core.back_project(sensor, depth)
    assert points.shape == (1, 3) and points.dtype == np.float32
    p_camera = sensor.camera_from_world @ np.append(points[0].astype(np.float64), 1.0)
    assert p_camera[2] == pytest.approx(2.0, abs=1e-5)
    uv = sensor.intrinsics.project(np.ascontiguousarray(p_camera[None, :3]))
    np.testing.assert_allclose(uv[0], [200, 100], atol=1e-3)


def test_tables_are_mirrored_from_the_engine():
    assert skeleton.JOINT_NAMES == ("head", "r_shoulder", "r_elbow", "r_wrist", "l_shoulder", "l_elbow",
                                    "l_wrist", "r_hip", "r_knee", "r_foot", "l_hip", "l_knee", "l_foot")
    assert skeleton.NUM_PARTS == _core.NUM_PARTS == 27
    assert skeleton.BODY_PARTS[0].name == "background"
    fed = [p.feeds_joint for p in skeleton.BODY_PARTS if p.feeds_joint]
    assert sorted(fed) == sorted(skeleton.JOINT_NAMES)
    names = {p.name for p in skeleton.BODY_PARTS}
    for part in ("neck", "torso_upper_left", "torso_lower_right", "r_upper_arm", "l_forearm", "r_thigh", "l_shin"):
        assert part in names
    assert json.loads(skeleton.tables_json())["joints"] == list(skeleton.JOINT_NAMES)
