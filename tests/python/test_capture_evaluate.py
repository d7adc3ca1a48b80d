"""A dataset recorded through the simulated Xtion driver and imported back evaluates to the
same mAP as the dataset itself: exactly, since the round trip is bit for bit (one recorder
at a time: voxmocap.capture.simulated says why), and every skeleton equal too."""

from __future__ import annotations

import json

import pytest

from voxmocap import _core
from voxmocap.cli import main
from voxmocap.io.rig import ring_rig

from stand_in_dataset import write_any_model, write_stand_in_dataset

pytestmark = pytest.mark.skipif(not hasattr(_core, "open_devices"), reason="built without OpenNI2")


def evaluate(model, dataset, out):
    assert main(["evaluate", str(model), str(dataset), "--report", str(out / "report"), "--worst-frames", "0",
                 "--save-skeletons", str(out / "skeletons.jsonl"), "--quiet"]) == 0
    results = json.loads((out / "report" / "results.json").read_text())
    skeletons = [json.loads(line) for line in (out / "skeletons.jsonl").read_text().splitlines()]
    return results["fused"], skeletons


def test_recorded_and_imported_dataset_evaluates_the_same(tmp_path):
    rig = ring_rig(num_sensors=3, radius_m=2.6, height_m=1.3, seed=0)
    original = write_stand_in_dataset(tmp_path / "original", rig)
    model = write_any_model(tmp_path / "model.vxf")
    assert main(["record", "--play-dataset", str(original), "--out", str(tmp_path / "take")]) == 0
    assert main(["record", "--play-dataset", str(original), "--background", "--out", str(tmp_path / "empty")]) == 0
    assert main(["import", str(tmp_path / "take"), "--out", str(tmp_path / "imported"), "--sequence", "seq0000",
                 "--background", str(tmp_path / "empty"), "--joints", str(original / "seq0000" / "joints.csv")]) == 0
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    want, want_skeletons = evaluate(model, original, tmp_path / "a")
    got, got_skeletons = evaluate(model, tmp_path / "imported", tmp_path / "b")
    assert want["overall"]["frames"] == 3
    # Tolerance 0: the imported depth, timestamps and joints are the original's bytes.
    assert got["overall"]["map_10cm"] == want["overall"]["map_10cm"]
    timings = "timings_ms_median"  # wall time, the one thing that may differ
    assert {k: v for k, v in got.items() if k != timings} == {k: v for k, v in want.items() if k != timings}
    assert got_skeletons == want_skeletons
