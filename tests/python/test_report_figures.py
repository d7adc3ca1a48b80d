"""The report's per-frame figures: the reliability of joint confidence, error over time,
the worst frames; and `voxmocap evaluate --save-skeletons` feeding `voxmocap export`."""

import json

import numpy as np
import pytest
from PIL import Image

from stand_in_dataset import FRAMES, FRAME_US, write_any_model, write_stand_in_dataset
from voxmocap.cli import main
from voxmocap.evaluation.report import (plot_joint_error_over_time, plot_reliability, plot_worst_frames,
                                        reliability_table)
from voxmocap.export import read_skeleton_stream
from voxmocap.skeleton import JOINT_NAMES


def test_the_reliability_table_bins_confidence_against_the_share_within_10cm():
    rng = np.random.default_rng(0)
    conf = rng.uniform(0, 1, (2000, 13))
    # A joint is within 10 cm with probability equal to its confidence: a reliable measure.
    errors = np.where(rng.uniform(0, 1, conf.shape) < conf, 0.05, 0.3)
    errors[:10, 0] = np.inf                                  # not found
    errors[10:15, 0] = np.nan                                # no truth
    table = reliability_table(conf, errors, bins=5)
    assert table["not_found"] == 10 and table["found"] == 2000 * 13 - 15
    assert [r["from"] for r in table["bins"]] == [0.0, 0.2, 0.4, 0.6, 0.8]
    assert sum(r["joints"] for r in table["bins"]) == table["found"]
    for r in table["bins"]:
        assert r["from"] <= r["mean_confidence"] <= r["to"]
        assert r["share_within_10cm"] == pytest.approx(r["mean_confidence"], abs=0.03)
    assert table["expected_calibration_error"] < 0.02
    overconfident = reliability_table(np.full((100, 13), 0.95), np.where(rng.uniform(0, 1, (100, 13)) < 0.5, 0.05, 0.3))
    assert overconfident["expected_calibration_error"] == pytest.approx(0.45, abs=0.05)
    empty = reliability_table(np.full((3, 13), 0.95), np.full((3, 13), 0.01), bins=4)
    assert [r["joints"] for r in empty["bins"]] == [0, 0, 0, 39] and empty["bins"][0]["share_within_10cm"] is None


def _coloured_pixels(path):
    with Image.open(path) as image:
        rgb = np.asarray(image.convert("RGB")).astype(int)
    return int((np.ptp(rgb, axis=2) > 60).sum())


def test_the_figures_are_drawn(tmp_path):
    rng = np.random.default_rng(1)
    table = reliability_table(rng.uniform(0, 1, (50, 13)), rng.uniform(0, 0.2, (50, 13)))
    plot_reliability(table, tmp_path / "rel.png")
    errors = rng.uniform(0, 0.2, (30, 13))
    errors[5:8, 3] = np.inf
    plot_joint_error_over_time(np.arange(30), errors, tmp_path / "time.png", "seq0000")
    voxels = rng.uniform(-0.2, 0.2, (500, 3)) + [0, 0, 1]
    frame = {"voxels_m": voxels, "parts": rng.integers(1, 20, 500), "estimate_m": voxels[:13],
             "truth_m": voxels[13:26], "title": "seq0000 frame 3: 120 mm"}
    plot_worst_frames([frame, frame], tmp_path / "worst.png")
    for name in ("rel.png", "time.png", "worst.png"):
        assert _coloured_pixels(tmp_path / name) > 500
    with Image.open(tmp_path / "worst.png") as strip:
        assert strip.size[0] > 1.5 * strip.size[1]


@pytest.fixture(scope="module")
def evaluated(tmp_path_factory, rig3):
    root = tmp_path_factory.mktemp("evaluate")
    data = write_stand_in_dataset(root / "ds", rig3)
    model = write_any_model(root / "m.vxf")
    assert main(["evaluate", str(model), str(data), "--report", str(root / "report"), "--quiet",
                 "--save-skeletons", str(root / "skeletons.jsonl")]) == 0
    return root


def test_evaluate_writes_the_skeleton_stream_and_the_new_figures(evaluated):
    stream = read_skeleton_stream(evaluated / "skeletons.jsonl")
    assert not stream.truncated and len(stream.frames) == FRAMES
    f = stream.frames[1]
    assert (f.frame, f.timestamp_us, f.sequence) == (1, FRAME_US, "seq0000")
    assert f.sensors == ["xtion1", "xtion2", "xtion3"]
    assert len(f.persons) == 2                                # both stand-ins
    assert all(p.found.any() for p in f.persons)
    results = json.loads((evaluated / "report" / "results.json").read_text())
    rel = results["fused"]["reliability"]
    assert rel["found"] + rel["not_found"] == FRAMES * len(JOINT_NAMES)
    index = (evaluated / "report" / "index.md").read_text()
    for png in ("reliability.png", "worst_frames.png", "joint_error_seq0000.png"):
        assert f"]({png})" in index and (evaluated / "report" / png).stat().st_size > 1000


def test_export_from_the_command_line(evaluated, tmp_path, capsys):
    src = str(evaluated / "skeletons.jsonl")
    for fmt in ("bvh", "c3d", "csv", "jsonl"):
        assert main(["export", src, "--format", fmt, "--out", str(tmp_path / f"out.{fmt}")]) == 0
        assert (tmp_path / f"out.{fmt}").stat().st_size > 0
    out = capsys.readouterr().out
    assert "bvh written" in out and "BVH holds one person" in out and "c3d written" in out
    assert main(["export", src, "--format", "fbx", "--out", str(tmp_path / "x.fbx")]) == 2
    assert "unknown format 'fbx'" in capsys.readouterr().err
    # A cut file: every complete frame set, and a word about the cut.
    text = (evaluated / "skeletons.jsonl").read_text()
    (tmp_path / "cut.jsonl").write_text(text[:-25])
    assert main(["export", str(tmp_path / "cut.jsonl"), "--format", "csv", "--out", str(tmp_path / "cut.csv")]) == 0
    assert "cut short" in capsys.readouterr().out
