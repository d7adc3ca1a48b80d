"""voxmocap.capture: a source from a string (devices, a recording folder, a dataset folder),
with errors that name the path for anything else."""

from __future__ import annotations

import json

import numpy as np
import pytest

from voxmocap import _core
from voxmocap.capture.sources import list_devices, open_source, source_kind

from capture_dataset import write_dataset

pytestmark = pytest.mark.skipif(not hasattr(_core, "open_devices"), reason="built without OpenNI2")


def test_a_folder_that_is_neither_is_a_value_error_naming_it(tmp_path):
    with pytest.raises(ValueError, match=f"{tmp_path}: neither a recording folder .* nor a dataset folder"):
        open_source(tmp_path)
    with pytest.raises(ValueError, match="no such folder"):
        open_source(tmp_path / "absent")
    (tmp_path / "file.txt").write_text("x")
    with pytest.raises(ValueError, match="not a folder"):
        open_source(tmp_path / "file.txt")
    (tmp_path / "recording.json").write_text("{}")
    (tmp_path / "dataset.json").write_text("{}")
    with pytest.raises(ValueError, match="both recording.json and dataset.json"):
        source_kind(tmp_path)
    with pytest.raises(ValueError, match="needs a rig"):
        open_source("devices")


def test_a_dataset_folder_opens_by_its_path(tmp_path):
    _, depth, stamps = write_dataset(tmp_path / "ds", num_sensors=2, num_frames=3)
    assert source_kind(tmp_path / "ds") == "dataset"
    with open_source(tmp_path / "ds", options=_core.SourceOptions(queue_capacity=2)) as source:
        sets = list(source)
    assert len(sets) == 3
    np.testing.assert_array_equal(sets[2].depth[1], depth[1, 2])
    assert sets[2].device_timestamps_us == list(stamps[:, 2])
    with pytest.raises(ValueError, match="brings its own rig.json"):
        open_source(tmp_path / "ds", rig="rig.json")


def test_a_broken_recording_folder_is_an_error_naming_its_file(tmp_path):
    (tmp_path / "recording.json").write_text(json.dumps({"format": "something else"}))
    with pytest.raises(ValueError, match="recording.json"):
        open_source(tmp_path)


def test_devices_of_the_simulated_driver_are_listed(tmp_path, monkeypatch):
    write_dataset(tmp_path / "ds", num_sensors=2, num_frames=2)
    (tmp_path / "sim.json").write_text(json.dumps({"dataset": str(tmp_path / "ds"), "pacing": "manual"}))
    monkeypatch.setenv("VOXMOCAP_SIMXTION_CONFIG", str(tmp_path / "sim.json"))
    sim = [d for d in list_devices() if d.uri.startswith("simxtion://")]
    assert [(d.uri, d.serial) for d in sim] == [("simxtion://xtion1", "xtion1"), ("simxtion://xtion2", "xtion2")]
