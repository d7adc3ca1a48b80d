"""Domain randomisation of the sensor model in the studio: per-sequence draws within the
ranges, seeded, off by default (the default plans are unchanged), valid sensor models."""

from __future__ import annotations

import json

import numpy as np
import pytest

from voxmocap import _core
from voxmocap.studio.simulate import (SENSOR_RANGES, SimulateConfig, draw_sensor_parameters, plan_sequences,
                                      sensor_model_config)


def test_draws_within_ranges_seeded_and_per_sequence():
    config = SimulateConfig(seed=5, randomise_sensor=True)
    draws = [draw_sensor_parameters(config, i) for i in range(40)]
    assert draws[3] == draw_sensor_parameters(SimulateConfig(seed=5, randomise_sensor=True), 3)
    assert draws[0] != draws[1]
    for d in draws:
        for key, (lo, hi) in SENSOR_RANGES.items():
            if key == "grazing_span_deg":
                assert lo - 1e-9 <= d["grazing_full_deg"] - d["grazing_start_deg"] <= hi + 1e-9
                continue
            assert lo <= d[key] <= hi, (key, d[key])
        assert isinstance(d["edge_hole_width_px"], int)
        model = sensor_model_config(config, d)      # a valid SensorModelConfig
        got = json.loads(model.to_json())
        assert got["lateral_sigma_px"] == pytest.approx(d["lateral_sigma_px"])
    # The draws spread over the ranges.
    sig = np.array([d["sigma_disparity_px"] for d in draws])
    assert sig.min() < 0.045 and sig.max() > 0.085
    assert {d["edge_hole_width_px"] for d in draws} == {1, 2}


def test_off_by_default_and_the_rest_of_the_plan_unchanged():
    files = ["a.bvh", "b.bvh", "c.bvh"]
    plain = plan_sequences(SimulateConfig(seed=3, sequences=8), files)
    assert all("sensor_model" not in p for p in plain)
    randomised = plan_sequences(SimulateConfig(seed=3, sequences=8, randomise_sensor=True), files)
    for p, r in zip(plain, randomised):
        assert {k: v for k, v in r.items() if k != "sensor_model"} == p
        assert r["sensor_model"] == draw_sensor_parameters(SimulateConfig(seed=3, randomise_sensor=True), p["index"])
    # No noise, nothing drawn.
    assert all("sensor_model" not in p for p in plan_sequences(
        SimulateConfig(seed=3, sequences=4, randomise_sensor=True, noise=False), files))


def test_ranges_are_checked_and_overridable():
    with pytest.raises(ValueError, match="cannot be randomised"):
        SimulateConfig(randomise_sensor=True, sensor_ranges={"baseline_m": [0.05, 0.1]}).validate()
    with pytest.raises(ValueError, match="low <= high"):
        SimulateConfig(randomise_sensor=True, sensor_ranges={"lateral_sigma_px": [1.0, 0.5]}).validate()
    config = SimulateConfig(seed=1, randomise_sensor=True, sensor_ranges={"lateral_sigma_px": [2.0, 2.0]})
    config.validate()
    assert draw_sensor_parameters(config, 0)["lateral_sigma_px"] == 2.0
    # The noise_config overrides stay under the drawn ones.
    config.noise_config = {"max_range_m": 3.5}
    model = json.loads(sensor_model_config(config, draw_sensor_parameters(config, 0)).to_json())
    assert model["max_range_m"] == 3.5 and model["lateral_sigma_px"] == 2.0
    assert isinstance(sensor_model_config(config), _core.SensorModelConfig)


def test_the_sensor_beyond_the_ranges_lies_outside_every_one_and_is_valid():
    """BEYOND_SENSOR_MODEL is what a model trained with randomise_sensor never saw: each of its
    parameters outside its range (the grazing start below, so the whole dropout band earlier),
    unlike CHANGED_SENSOR_MODEL, which lies inside them all."""
    from voxmocap.studio.simulate import BEYOND_SENSOR_MODEL, CHANGED_SENSOR_MODEL

    for model, inside in ((BEYOND_SENSOR_MODEL, False), (CHANGED_SENSOR_MODEL, True)):
        for key, (lo, hi) in SENSOR_RANGES.items():
            value = (model["grazing_full_deg"] - model["grazing_start_deg"] if key == "grazing_span_deg"
                     else model[key])
            if inside or key == "grazing_span_deg":
                assert lo <= value <= hi, (key, value)
            else:
                assert not lo <= value <= hi, (key, value)
        sensor_model_config(SimulateConfig(noise_config=model), {})  # a valid SensorModelConfig
