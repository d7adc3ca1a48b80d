"""The benchmarks under tools/ that rank settings: they run, and they refuse what they cannot run."""

import sys
from pathlib import Path

import numpy as np
import pytest

from stand_in_dataset import write_any_model, write_stand_in_dataset

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tools"))
import bench_pipeline_settings  # noqa: E402


def test_bench_pipeline_settings_times_and_scores_each_variant(tmp_path, rig3, capsys):
    ds = write_stand_in_dataset(tmp_path / "ds", rig3, frames=4)
    model = write_any_model(tmp_path / "model.vxf")
    args = ["--dataset", str(ds), "--model", str(model), "--sequences", "0", "--frame-step", "2",
            "--variant", "every tree: heading_trees=0", "--variant", "one tree: heading_trees=1, refine_heading_passes=2",
            "--variant", "no carving: carve.free_space_tolerance_m=100.0"]
    assert bench_pipeline_settings.main(args) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("2 frame sets of ") and "2 with true joints" in out[0]
    rows = {line[:24].strip(): line[24:].split() for line in out[2:]}
    assert set(rows) == {"every tree", "one tree", "no carving"}
    for cells in rows.values():
        # six stage medians, the ratio, mAP@10cm, mAP@5cm, MPJPE
        assert len(cells) == 10 and cells[6].endswith("x")
        assert 0.0 <= float(cells[7]) <= 1.0 and 0.0 <= float(cells[8]) <= float(cells[7])
    assert rows["every tree"][6] == "1.00x"
    # A dotted field reaches the nested config; one that is not there is refused by name.
    bad = args[:8] + ["--variant", "typo: carve.free_space_tolerance=0.1"]
    with pytest.raises(SystemExit, match="carve.free_space_tolerance'"):
        bench_pipeline_settings.main(bad)


def test_bench_pipeline_settings_pools_several_datasets(tmp_path, rig3, capsys):
    first = write_stand_in_dataset(tmp_path / "a", rig3, frames=2)
    second = write_stand_in_dataset(tmp_path / "b", rig3, frames=4)
    model = write_any_model(tmp_path / "model.vxf")
    args = ["--dataset", str(first), "--dataset", str(second), "--model", str(model), "--sequences", "0",
            "--frame-step", "1", "--variant", "model", "--variant", "sparser: sign_sample_every=16"]
    assert bench_pipeline_settings.main(args) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("6 frame sets of 2 datasets") and "6 with true joints" in out[0]
    by_dataset = out[out.index("mAP@10cm by dataset: model, sparser") + 1:]
    assert [line.split(" (")[0].strip() for line in by_dataset] == [str(first), str(second)]
    assert "(2 frames)" in by_dataset[0] and "(4 frames)" in by_dataset[1]
    for line in by_dataset:
        cells = [float(c) for c in line.split(": ")[1].split(", ")]
        assert len(cells) == 2 and all(0.0 <= c <= 1.0 for c in cells)


def test_bench_pipeline_settings_refuses_unknown_fields_and_bad_variants(tmp_path, rig3):
    ds = write_stand_in_dataset(tmp_path / "ds", rig3, frames=1)
    model = write_any_model(tmp_path / "model.vxf")
    base = ["--dataset", str(ds), "--model", str(model)]
    with pytest.raises(SystemExit, match="PipelineConfig has no field 'no_such_field'"):
        bench_pipeline_settings.main(base + ["--variant", "a: no_such_field=1"])
    with pytest.raises(SystemExit, match="'heading_trees' is not field=value"):
        bench_pipeline_settings.main(base + ["--variant", "a: heading_trees"])
    with pytest.raises(SystemExit, match="variant names must differ"):
        bench_pipeline_settings.main(base + ["--variant", "a", "--variant", "a"])


def test_bench_pipeline_settings_reads_list_values_with_commas():
    name, settings = bench_pipeline_settings.parse_variant("blocks: classify_block_vox=[2, 2, 2], heading_trees=1")
    assert name == "blocks" and settings == {"classify_block_vox": [2, 2, 2], "heading_trees": 1}
    assert bench_pipeline_settings.parse_variant("model") == ("model", {})


def test_bench_pipeline_settings_per_joint_gives_each_joint_an_ap_per_variant(tmp_path, rig3, capsys):
    from voxmocap.skeleton import JOINT_NAMES

    ds = write_stand_in_dataset(tmp_path / "ds", rig3, frames=2)
    model = write_any_model(tmp_path / "model.vxf")
    assert bench_pipeline_settings.main(["--dataset", str(ds), "--model", str(model), "--sequences", "0",
                                         "--frame-step", "1", "--variant", "model", "--variant",
                                         "one tree: heading_trees=1", "--per-joint"]) == 0
    out = capsys.readouterr().out.splitlines()
    start = out.index("AP@10cm by joint: model, one tree") + 1
    rows = out[start:start + len(JOINT_NAMES)]
    assert [r.split()[0] for r in rows] == list(JOINT_NAMES)
    for r in rows:
        cells = [float(c) for c in r.split(None, 1)[1].split(", ")]
        assert len(cells) == 2 and all(0.0 <= c <= 1.0 for c in cells)


def test_error_sources_accounts_for_every_joint_error(tmp_path, rig3, capsys):
    import json

    import error_sources
    from voxmocap.skeleton import JOINT_NAMES

    ds = write_stand_in_dataset(tmp_path / "ds", rig3, frames=3)
    model = write_any_model(tmp_path / "model.vxf", heading_sign="forest")
    out_json = tmp_path / "errors.json"
    assert error_sources.main(["--dataset", str(ds), "--model", str(model), "--json", str(out_json)]) == 0
    text = capsys.readouterr().out
    report = json.loads(out_json.read_text())
    assert report["frame_sets"] == 3 and text.startswith("3 frame sets (0 unreadable, skipped); joints found")
    # The bands partition the found joints and their summed error.
    bands = report["bands"]
    assert [b["from_cm"] for b in bands] == [0, 5, 10, 20, 40] and bands[-1]["to_cm"] is None
    assert sum(b["share_of_joints"] for b in bands) == pytest.approx(1.0)
    assert sum(b["share_of_error"] for b in bands) == pytest.approx(1.0)
    assert report["capped_mpjpe_mm"] <= report["mpjpe_mm"] + 1e-9
    assert list(report["joints"]) == list(JOINT_NAMES)
    assert report["in_every_view"]["frame_sets"] + report["partly_out_of_view"]["frame_sets"] == 3
    assert 0 <= report["heading_off_45deg"]["frame_sets"] <= 3
    assert 0.0 <= report["gross"]["share_of_error"] <= 1.0 + 1e-9
    with pytest.raises(SystemExit, match="must be positive"):
        error_sources.main(["--dataset", str(ds), "--model", str(model), "--cap-cm", "0"])
    # A frame whose depth cannot be read is left out and counted, the others still reported.
    png = sorted(ds.glob("seq*/depth/*/*.png"))[0]
    png.write_bytes(png.read_bytes()[:40])
    assert error_sources.main(["--dataset", str(ds), "--model", str(model), "--json", str(out_json)]) == 0
    report = json.loads(out_json.read_text())
    assert report["skipped_frames"] == 1 and report["frame_sets"] == 2


def test_error_sources_measures_errors_in_the_body_frame():
    import error_sources

    # A skeleton facing -y (left side on +x) and one turned a quarter turn: the same error
    # along the body's left reads as +x in both.
    from voxmocap.skeleton import JOINT_NAMES

    truth = np.zeros((len(JOINT_NAMES), 3))
    for name, x in (("l_shoulder", 0.2), ("r_shoulder", -0.2), ("l_hip", 0.1), ("r_hip", -0.1)):
        truth[JOINT_NAMES.index(name)] = [x, 0.0, 1.0]
    left = np.array([0.03, 0.0, 0.0])
    assert error_sources.body_frame(truth) @ left == pytest.approx(left)
    turn = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # +90 degrees about z
    turned = truth @ turn.T
    assert error_sources.body_frame(turned) @ (turn @ left) == pytest.approx(left)
    assert error_sources.heading_error_deg(turned, truth) == pytest.approx(90.0)
    assert np.isnan(error_sources.heading_error_deg(np.full_like(truth, np.nan), truth))


def test_bench_generalization_reports_how_far_the_confidence_means_what_it_says():
    """The unseen pool's joint confidence against its share within 10 cm: a confidence that
    means what it says scores an expected calibration error near 0, one that says 0.5 where
    nine in ten are right about 0.4."""
    import bench_generalization

    rng = np.random.default_rng(3)
    conf = rng.uniform(0, 1, (400, 13))
    honest = np.where(rng.uniform(0, 1, conf.shape) < conf, 0.03, 0.4)
    modest = np.where(rng.uniform(0, 1, conf.shape) < 0.9, 0.03, 0.4)
    blocks = [bench_generalization.Block("rig_ring3", "ring3", "changed", honest, ["walk"] * 400, ["facing"] * 400, conf),
              bench_generalization.Block("studio", "ring3", "training", modest, ["dance"] * 400, ["side"] * 400,
                                         np.full_like(conf, 0.5))]
    summary = bench_generalization.summarise(blocks)
    assert summary["reliability_unseen"]["expected_calibration_error"] < 0.03
    assert summary["reliability_studio"]["expected_calibration_error"] == pytest.approx(0.4, abs=0.03)
    assert summary["reliability_unseen"]["found"] == 400 * 13
    text = bench_generalization.markdown(summary, {"command": "c", "model": "m", "changed_sensor": {}})
    assert "## Reliability of the joint confidence (unseen)" in text
    assert f"unseen: expected calibration error {summary['reliability_unseen']['expected_calibration_error']:.3f}" in text
    assert "| 0.9-1.0 |" in text
