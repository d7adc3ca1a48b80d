"""The sensor model at the Python border: array checks, config fields and JSON, a plane's noise."""

import json

import numpy as np
import pytest

from voxmocap import _core

K = _core.Intrinsics()


def plane_mm(z_mm=2000):
    return np.full((480, 640), z_mm, np.uint16)


@pytest.mark.parametrize(
    "bad, error, message",
    [
        (np.full((480, 640), 2000, np.float64), TypeError, "depth_mm: expected dtype uint16"),
        (np.full((480, 640), 2000, np.int32), TypeError, "depth_mm: expected dtype uint16"),
        (np.full((480, 640), 2000, np.uint16).tolist(), TypeError, "depth_mm: expected a numpy array"),
        (np.full((640, 480), 2000, np.uint16), ValueError, "depth_mm: expected size 480 on axis 0"),
        (np.full((480, 640, 1), 2000, np.uint16), ValueError, "depth_mm: expected 2 dimensions"),
        (np.full((480, 1280), 2000, np.uint16)[:, ::2], ValueError, "depth_mm: array must be C-contiguous"),
        (np.asfortranarray(np.full((480, 640), 2000, np.uint16)), ValueError, "C-contiguous"),
        (np.zeros((0, 640), np.uint16), ValueError, "depth_mm: expected size 480"),
    ],
)
def test_apply_rejects_bad_depth(bad, error, message):
    with pytest.raises(error, match=message):
        _core.apply_sensor_model(K, bad, _core.SensorModelConfig(), 0)


def test_apply_rejects_bad_mask_and_seed():
    config = _core.SensorModelConfig.all_off()
    config.interference_enabled = True
    with pytest.raises(ValueError, match="interference_enabled needs an overlap mask"):
        _core.apply_sensor_model(K, plane_mm(), config, 0)
    with pytest.raises(TypeError, match="overlap_mask: expected dtype uint8"):
        _core.apply_sensor_model(K, plane_mm(), config, 0, np.zeros((480, 640), bool))
    with pytest.raises(ValueError, match="overlap_mask: expected size 640 on axis 1"):
        _core.apply_sensor_model(K, plane_mm(), config, 0, np.zeros((480, 320), np.uint8))
    with pytest.raises(TypeError):
        _core.apply_sensor_model(K, plane_mm(), config, -1, np.zeros((480, 640), np.uint8))


def test_returns_a_new_array_and_leaves_the_input_alone():
    depth = plane_mm()
    before = depth.copy()
    out = _core.apply_sensor_model(K, depth, _core.SensorModelConfig(), 5)
    assert out.dtype == np.uint16 and out.shape == (480, 640) and out.flags.c_contiguous
    assert out.flags.writeable
    assert not np.shares_memory(out, depth)
    np.testing.assert_array_equal(depth, before)
    np.testing.assert_array_equal(out, _core.apply_sensor_model(K, depth, _core.SensorModelConfig(), 5))
    assert not np.array_equal(out, _core.apply_sensor_model(K, depth, _core.SensorModelConfig(), 6))
    identity = _core.apply_sensor_model(K, depth, _core.SensorModelConfig.all_off(), 5)
    np.testing.assert_array_equal(identity, depth)


def test_noise_on_a_plane_matches_the_model():
    config = _core.SensorModelConfig.all_off()
    config.axial_noise_enabled = True
    config.quantisation_enabled = True
    for z in (1.0, 2.0, 3.0):
        out = _core.apply_sensor_model(K, plane_mm(int(z * 1000)), config, 1).astype(np.float64)
        err_m = (out - z * 1000) * 1e-3
        mean, sigma = config.expected_depth_error(K, z)
        assert err_m.std() == pytest.approx(sigma, rel=0.02)
        assert err_m.std() == pytest.approx(config.predicted_sigma_z_m(K, z), rel=0.10)
        assert err_m.mean() == pytest.approx(mean, abs=0.05 * sigma)
    assert config.depth_step_m(K, 2.0) == pytest.approx(0.0117, abs=2e-4)


def test_config_fields_and_json_round_trip(tmp_path):
    config = _core.SensorModelConfig()
    assert config.baseline_m == pytest.approx(0.075)
    assert config.subpixel_steps == 8 and config.interference_enabled is False
    config.max_range_m = 3.5
    config.projector_side = -1
    config.grazing_enabled = False
    config.sigma_disparity_px = 0.07
    text = config.to_json()
    fields = json.loads(text)
    assert fields["max_range_m"] == 3.5 and fields["projector_side"] == -1
    assert fields["grazing_enabled"] is False
    path = tmp_path / "sensor_model.json"
    path.write_text(text)
    back = _core.SensorModelConfig.from_json(path.read_text())
    assert back == config
    assert back != _core.SensorModelConfig()
    assert _core.SensorModelConfig.from_json("{}") == _core.SensorModelConfig()
    import pickle

    assert pickle.loads(pickle.dumps(config)) == config


@pytest.mark.parametrize(
    "text, message",
    [
        ('{"max_rnage_m": 3.5}', r"sensor_model\.max_rnage_m: unknown key"),
        ('{"shadow_enabled": 1}', r"sensor_model\.shadow_enabled"),
        ('{"subpixel_steps": 8.5}', r"sensor_model\.subpixel_steps"),
        ('{"min_range_m": 5.0}', r"sensor_model\.max_range_m"),
        ('{"edge_hole_probability": 2}', r"sensor_model\.edge_hole_probability"),
        ("[1]", "sensor_model"),
        ("{", "not valid JSON"),
    ],
)
def test_from_json_errors_name_the_field(text, message):
    with pytest.raises(ValueError, match=message):
        _core.SensorModelConfig.from_json(text)


def test_bad_fields_are_caught_by_validate_and_apply():
    config = _core.SensorModelConfig()
    config.grazing_full_deg = 50.0
    with pytest.raises(ValueError, match=r"sensor_model\.grazing_full_deg"):
        config.validate()
    with pytest.raises(ValueError, match=r"sensor_model\.grazing_full_deg"):
        _core.apply_sensor_model(K, plane_mm(), config, 0)
    config = _core.SensorModelConfig()
    config.projector_side = 0
    with pytest.raises(ValueError, match=r"sensor_model\.projector_side"):
        config.validate()


def test_overlap_mask_and_interference(rig3):
    from voxmocap.studio.scenes import render_rig, room

    depths = [d for d, _ in render_rig(rig3, room())]
    mask = _core.overlap_mask(rig3, 0, depths)
    assert mask.dtype == np.uint8 and mask.shape == (480, 640)
    assert 0 < mask.sum() < mask.size
    config = _core.SensorModelConfig.all_off()
    config.interference_enabled = True
    config.interference_dropout = 1.0
    out = _core.apply_sensor_model(rig3.sensors[0].intrinsics, depths[0], config, 3, mask)
    assert np.all(out[mask > 0] == 0)
    np.testing.assert_array_equal(out[mask == 0], depths[0][mask == 0])
    with pytest.raises(ValueError, match="depth images for 3 sensors"):
        _core.overlap_mask(rig3, 0, depths[:2])
    with pytest.raises(TypeError, match=r"depths\[1\]: expected dtype uint16"):
        _core.overlap_mask(rig3, 0, [depths[0], depths[1].astype(np.float32), depths[2]])
    with pytest.raises(ValueError, match="sensor index 3"):
        _core.overlap_mask(rig3, 3, depths)
