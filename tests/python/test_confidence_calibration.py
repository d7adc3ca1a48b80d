"""The joint confidence's calibration: the curve's fit, its travel in the model file, and the
one-call pipeline and the composed stages mapping through it alike."""

import numpy as np
import pytest

from stand_in_dataset import write_any_model, write_stand_in_dataset
from voxmocap import _core
from voxmocap.cli import main
from voxmocap.evaluation.report import reliability_table
from voxmocap.io.dataset import Dataset
from voxmocap.io.model_file import load_forest
from voxmocap.skeleton import JOINT_NAMES
from voxmocap.tracking.confidence_calibration import (FITTED_ON_KEY, PROVENANCE_KEY, apply_confidence_calibration,
                                                      fit_confidence_calibration, isotonic)
from voxmocap.tracking.skeleton_tracker import SkeletonTracker


def test_the_curve_makes_an_under_confident_measure_mean_what_it_says():
    rng = np.random.default_rng(7)
    raw = rng.uniform(0.2, 1.0, (3000, 13))
    # Right far more often than the raw value says (as mean shift's share is): p = sqrt(raw).
    errors = np.where(rng.uniform(0, 1, raw.shape) < np.sqrt(raw), 0.04, 0.3)
    errors[:20, 2] = np.inf   # not found
    errors[20:30, 4] = np.nan  # no truth
    curves = fit_confidence_calibration(raw, errors)
    assert set(curves) == set(JOINT_NAMES)
    for c in curves.values():
        assert np.all(np.diff(c["confidence"]) > 0) and np.all(np.diff(c["probability"]) >= 0)
        assert 0 < c["probability"][0] and c["probability"][-1] < 1
    mapped = apply_confidence_calibration(raw, curves)
    before, after = reliability_table(raw, errors), reliability_table(mapped, errors)
    assert before["expected_calibration_error"] > 0.15
    assert after["expected_calibration_error"] < 0.03
    # At least MIN_JOINTS found a joint, each joint has its own curve; fewer, every joint takes
    # the pooled one.
    assert curves["head"] != curves["l_foot"]
    few = fit_confidence_calibration(raw[:500], errors[:500])
    assert few["head"] == few["l_foot"]
    # A joint without a curve keeps its confidence.
    np.testing.assert_array_equal(apply_confidence_calibration(raw, {})[:, 0], raw[:, 0])
    with pytest.raises(ValueError, match="no joint was found"):
        fit_confidence_calibration(raw[:2], np.full((2, 13), np.inf))
    with pytest.raises(ValueError, match="matching"):
        fit_confidence_calibration(raw[:, :3], errors[:, :3])


def test_isotonic_pools_violators_and_keeps_a_few_wrong_from_meaning_never():
    x, p = isotonic(np.array([0.1, 0.2, 0.3, 0.4]), np.array([0.0, 1.0, 0.0, 1.0]))
    np.testing.assert_array_equal(x, [0.1, 0.2, 0.3, 0.4])
    # (0) | (1, 0) pooled | (1), each block's share with one right and one wrong added.
    np.testing.assert_allclose(p, [1 / 3, 0.5, 0.5, 2 / 3])
    assert np.all(np.diff(p) >= 0)


def test_a_calibrated_model_maps_its_confidences_in_both_paths_and_on_the_command_line(tmp_path, rig3, capsys):
    ds_path = write_stand_in_dataset(tmp_path / "ds", rig3, frames=4)
    model_path = write_any_model(tmp_path / "model.vxf")
    out = tmp_path / "calibrated.vxf"
    assert main(["calibrate-confidence", str(model_path), str(ds_path), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "expected calibration error" in printed and str(out) in printed
    raw_model, model = load_forest(model_path), load_forest(out)
    curves = model.provenance[PROVENANCE_KEY]
    assert set(curves) == set(JOINT_NAMES) and "calibrate-confidence" in model.provenance[FITTED_ON_KEY]
    # Everything else the model carries is the same.
    assert {k: v for k, v in model.provenance.items() if k not in (PROVENANCE_KEY, FITTED_ON_KEY)} == \
        raw_model.provenance
    settings = _core.pipeline_config_of_model(model.to_bytes())
    assert settings.confidence_calibration["head"] == (curves["head"]["confidence"], curves["head"]["probability"])
    ds = Dataset(ds_path)
    seq = ds.sequence(ds.sequence_names[0])
    depths = seq.depth(0)
    raw = SkeletonTracker(ds.rig, ds.backgrounds(), raw_model).process(depths).skeletons
    tracker = SkeletonTracker(ds.rig, ds.backgrounds(), model)
    one_call, composed = tracker.process(depths).skeletons, tracker.process_by_stages(depths).skeletons
    assert raw and len(raw) == len(one_call) == len(composed)
    for r, a, b in zip(raw, one_call, composed):
        np.testing.assert_array_equal(r.joints_m, a.joints_m)   # positions untouched
        expected = np.where(r.found, apply_confidence_calibration(r.confidence, curves), r.confidence)
        np.testing.assert_allclose(a.confidence, expected, atol=1e-12)
        np.testing.assert_allclose(b.confidence, a.confidence, atol=1e-9)
    # Frames the forest trained on are refused by name (they would say every joint is right).
    trained = tmp_path / "trained.vxf"
    raw_model.update_provenance({"datasets": [{"dataset": str(ds_path.resolve()), "sequences": []}]})
    raw_model.save(trained)
    assert main(["calibrate-confidence", str(trained), str(ds_path)]) == 2
    assert "the model was trained on this dataset" in capsys.readouterr().err
    assert PROVENANCE_KEY not in load_forest(trained).provenance
    # Calibrating again starts from mean shift's own confidences, not the mapped ones.
    assert main(["calibrate-confidence", str(out), str(ds_path)]) == 0
    assert load_forest(out).provenance[PROVENANCE_KEY] == curves
