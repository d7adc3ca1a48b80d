"""The demos: carving on analytic solids, and the whole job on built-in defaults."""

import pytest

from voxmocap.cli import main
from voxmocap.studio.solids_demo import run_solids_demo


def test_demo_finds_both_stand_ins():
    lines = []
    found = run_solids_demo(print_fn=lines.append)
    assert len(found) == 2
    for person in found:
        assert person.covered_fraction > 0.95
        # The visual hull of three views is larger than the solid, but not wildly.
        assert 1.0 < person.volume_m3 / person.true_volume_m3 < 1.5
    assert any("2 person(s) in view" in line for line in lines)


def test_cli_demo_and_errors(capsys):
    assert main(["demo", "--solids", "--sensors", "4"]) == 0
    assert "person" in capsys.readouterr().out
    assert main(["demo", "--solids", "--sensors", "0"]) == 2
    assert "num_sensors must be >= 1" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["no-such-command"])


@pytest.mark.slow
def test_quick_main_demo_runs_end_to_end(tmp_path):
    from voxmocap.cli.demo import run_main_demo

    lines = []
    results = run_main_demo(tmp_path / "demo", quick=True, print_fn=lines.append)
    overall = results["fused"]["overall"]
    assert overall["frames"] > 0
    # A quick run trains on little data: it must produce skeletons, not yet good ones.
    assert overall["map_curve"]["map"][-1] > 0.2
    assert (tmp_path / "demo" / "report" / "index.md").exists()
    assert (tmp_path / "demo" / "report" / "map_curve.png").exists()
    assert any("report:" in line for line in lines)
    # The model's joint confidence is calibrated on held-out sequences of the training motions,
    # which the demo's summary and the model file both carry.
    calibration = results["context"]["confidence_calibration"]
    assert calibration["frames"] > 0 and 0 <= calibration["expected_calibration_error_after"] <= 1
    from voxmocap.io.model_file import load_forest
    from voxmocap.skeleton import JOINT_NAMES
    curves = load_forest(tmp_path / "demo" / "model.vxf").provenance["confidence_calibration"]
    assert set(curves) == set(JOINT_NAMES)
    assert any(line.startswith("joint confidence: expected calibration error") for line in lines)
    # The joint corrections are fitted on held-out sequences of the training motions too.
    provenance = load_forest(tmp_path / "demo" / "model.vxf").provenance
    assert "held-out sequences of the training motions" in provenance["joint_offsets_fitted_on"]
    assert results["context"]["joint_corrections"].startswith("fitted on ")
    # The harder test: rigs of 3 and 2 sensors placed otherwise than the ring, another sensor model.
    unseen = results["unseen_rigs"]
    assert [len(s["rig"]) for s in unseen.values()] == [3, 2]
    from voxmocap.io.dataset import Dataset
    from voxmocap.studio.simulate import CHANGED_SENSOR_MODEL
    for label, s in unseen.items():
        assert s["overall"]["frames"] > 0
        assert any(line.startswith(f"harder test, {label}: mAP at 10 cm") for line in lines)
    ring = Dataset(tmp_path / "demo" / "test").rig
    for folder in ("test_rig3", "test_rig2"):
        ds = Dataset(tmp_path / "demo" / folder)
        assert ds.rig.to_json() != ring.to_json()
        used = ds.provenance["sensor_model"]
        assert {k: used[k] for k in CHANGED_SENSOR_MODEL} == pytest.approx(CHANGED_SENSOR_MODEL)
    index = (tmp_path / "demo" / "report" / "index.md").read_text()
    assert "## Harder test: rigs and a sensor model the model never saw" in index
    assert "random rig of 2 sensors, changed sensor model" in index
