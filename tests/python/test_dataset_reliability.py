"""Datasets, rigs and motion files as a careless or hostile user writes them: names that
leave the folder, counts that allocate terabytes, duplicated lines, files that are not what
they claim, and corrupt frames in a long evaluation. Each case failed (a file read from
outside the dataset, a MemoryError or AttributeError traceback, a silent last-wins, a wrong
score, a dead run) before it was refused or survived."""

from __future__ import annotations

import json
import os
import shutil
import tracemalloc

import numpy as np
import pytest

from voxmocap import _core
from voxmocap.evaluation.evaluate import evaluate_fused
from voxmocap.io.bvh import BvhError, parse_bvh, read_bvh
from voxmocap.io.dataset import Dataset, DatasetError, DatasetWriter, SequenceInfo, SequenceWriter
from voxmocap.io.deepmimic import DeepMimicError, parse_deepmimic
from voxmocap.io.files import check_plain_name, write_json_atomic, write_text_atomic
from voxmocap.io.model_file import load_forest
from voxmocap.io.rig import load_rig, ring_rig
from voxmocap.studio.scenes import render_rig, room, stand_in_person
from voxmocap.skeleton import JOINT_NAMES, NUM_JOINTS, NUM_PARTS
from voxmocap.training.forest import ForestConfig
from voxmocap.training.train import label_frames, train_on_frames

W, H = 160, 120


def small_rig(num_sensors=3):
    rig = json.loads(ring_rig(num_sensors=num_sensors, radius_m=2.6, height_m=1.3, seed=0).to_json())
    for s in rig["sensors"]:
        scale = W / s["width"]
        s.update(width=W, height=H, fx=s["fx"] * scale, fy=s["fy"] * scale, cx=(W - 1) / 2, cy=(H - 1) / 2)
    from voxmocap.io.rig import rig_from_dict
    return rig_from_dict(rig)


def stand_in_joints(x, y, height=1.75):
    """Plausible joints of a stand-in (scenes.stand_in_person): what the labels propagate from."""
    legs, torso, head = 0.47 * height, 0.33 * height, 0.065 * height
    top = legs + torso
    j = {"head": (0, 0, top + head + 0.01), "r_shoulder": (0.17, 0, top - 0.05), "r_elbow": (0.2, 0, top - 0.3),
         "r_wrist": (0.2, 0, top - 0.5), "l_shoulder": (-0.17, 0, top - 0.05), "l_elbow": (-0.2, 0, top - 0.3),
         "l_wrist": (-0.2, 0, top - 0.5), "r_hip": (0.08, 0, legs), "r_knee": (0.08, 0, legs / 2),
         "r_foot": (0.08, 0, 0.05), "l_hip": (-0.08, 0, legs), "l_knee": (-0.08, 0, legs / 2),
         "l_foot": (-0.08, 0, 0.05)}
    return np.array([np.add(j[n], (x, y, 0)) for n in JOINT_NAMES])


def write_dataset(path, frames_per_sequence=(3,), rig=None):
    rig = rig or small_rig()
    writer = DatasetWriter(path, rig, frame_rate_hz=30.0)
    backgrounds = [d for d, _ in render_rig(rig, room())]
    for f in range(2):
        writer.write_background(f, backgrounds)
    for k, n in enumerate(frames_per_sequence):
        name = f"seq{k}"
        seq = SequenceWriter(path, name, [s.name for s in rig.sensors], with_labels=False)
        for f in range(n):
            x, y = 0.3 * np.cos(0.2 * f + k), 0.3 * np.sin(0.2 * f + k)
            depths = [d for d, _ in render_rig(rig, room() + stand_in_person(x, y, 20).solids)]
            seq.write_frame(f, depths, None, stand_in_joints(x, y), 33333 * f)
        writer.add_sequence(seq.close())
    writer.close()
    return path


@pytest.fixture(scope="module")
def small_dataset(tmp_path_factory):
    return write_dataset(tmp_path_factory.mktemp("ds") / "data")


@pytest.fixture
def dataset_copy(small_dataset, tmp_path):
    path = tmp_path / "data"
    shutil.copytree(small_dataset, path)
    return path


def _edit_meta(path, edit):
    meta = json.loads((path / "dataset.json").read_text())
    meta = edit(meta)
    (path / "dataset.json").write_text(json.dumps(meta))


# --- names that become paths ---------------------------------------------------------------

@pytest.mark.parametrize("name", ["../outside", "/tmp", "a/b", "..", ".", "", "x\\y"])
def test_sequence_names_cannot_leave_the_dataset(dataset_copy, name):
    outside = dataset_copy.parent / "outside"
    shutil.copytree(dataset_copy / "seq0", outside, dirs_exist_ok=True)

    def edit(meta):
        meta["sequences"][0]["name"] = name
        return meta
    _edit_meta(dataset_copy, edit)
    with pytest.raises(DatasetError, match=r"sequences\[0\]"):
        Dataset(dataset_copy)
    with pytest.raises(ValueError, match="sequence name"):
        SequenceWriter(dataset_copy, name, ["cam0"], with_labels=False)


def test_plain_names():
    assert check_plain_name("walk 2.take-3", "n") == "walk 2.take-3"
    for bad in ("..", "a/b", "/abs", "c:\\x", "nul\x00", "x" * 256, 3, None):
        with pytest.raises(ValueError):
            check_plain_name(bad, "n")


# --- counts and types in dataset.json ------------------------------------------------------

@pytest.mark.parametrize("value, match", [(10**12, "outside 0.."), (12.7, "expected an integer"),
                                          ("13", "expected an integer"), (True, "expected an integer"),
                                          (-1, "outside 0.."), (20, "20 frames declared")])
def test_num_frames_is_an_integer_bounded_by_the_files(dataset_copy, value, match):
    def edit(meta):
        meta["sequences"][0]["num_frames"] = value
        return meta
    _edit_meta(dataset_copy, edit)
    with pytest.raises(DatasetError, match=match) as info:
        Dataset(dataset_copy)
    assert "dataset.json" in str(info.value)


@pytest.mark.parametrize("content", ["[]", "null", "3", '"x"'])
def test_dataset_json_that_is_not_an_object(dataset_copy, content):
    (dataset_copy / "dataset.json").write_text(content)
    with pytest.raises(DatasetError, match="dataset.json: expected a JSON object"):
        Dataset(dataset_copy)


def test_dataset_json_not_utf8_or_huge_integer(dataset_copy):
    (dataset_copy / "dataset.json").write_bytes(b'{"format": "\xff"}')
    with pytest.raises(DatasetError, match="dataset.json.*UTF-8"):
        Dataset(dataset_copy)
    (dataset_copy / "dataset.json").write_text('{"format": ' + "9" * 5000 + "}")
    with pytest.raises(DatasetError, match="dataset.json"):
        Dataset(dataset_copy)


def test_a_sequence_listed_twice_is_refused(dataset_copy):
    def edit(meta):
        meta["sequences"].append(dict(meta["sequences"][0]))
        return meta
    _edit_meta(dataset_copy, edit)
    with pytest.raises(DatasetError, match="listed twice"):
        Dataset(dataset_copy)
    writer = DatasetWriter(dataset_copy / "w", small_rig())
    writer.add_sequence(SequenceInfo("a", 1))
    with pytest.raises(ValueError, match="added twice"):
        writer.add_sequence(SequenceInfo("a", 1))


def test_duplicated_joint_and_timestamp_lines_are_refused(dataset_copy):
    joints = dataset_copy / "seq0" / "joints.csv"
    lines = joints.read_text().splitlines()
    joints.write_text("\n".join(lines + [lines[3]]) + "\n")
    with pytest.raises(DatasetError, match=r"joints.csv: line \d+: joint '\w+' of frame \d given twice"):
        Dataset(dataset_copy).sequence("seq0")
    joints.write_text("\n".join(lines) + "\n")
    stamps = dataset_copy / "seq0" / "timestamps.csv"
    lines = stamps.read_text().splitlines()
    stamps.write_text("\n".join(lines + [lines[1]]) + "\n")
    with pytest.raises(DatasetError, match=r"timestamps.csv: line \d+: frame 0 of sensor '\w+' given twice"):
        Dataset(dataset_copy).sequence("seq0")
    stamps.write_bytes(b"frame,sensor,timestamp_us\n0,\xff\xfe,1\n")
    with pytest.raises(DatasetError, match="timestamps.csv: not UTF-8"):
        Dataset(dataset_copy).sequence("seq0")
    stamps.write_bytes(b"frame,sensor,timestamp_us\n0,a\x00b,1\n")
    with pytest.raises(DatasetError, match="timestamps.csv"):
        Dataset(dataset_copy).sequence("seq0")


# --- errors name their file ----------------------------------------------------------------

def test_errors_name_their_file(dataset_copy, tmp_path):
    with pytest.raises((ValueError, RuntimeError), match=f"{tmp_path}.* is a directory"):
        load_forest(tmp_path)
    rig = dataset_copy / "rig.json"
    rig.write_bytes(rig.read_bytes().replace(b'"name": "', b'"name": "\xe9', 1))
    with pytest.raises(ValueError, match="rig.json: not UTF-8"):
        load_rig(rig)


def test_a_background_of_the_wrong_size_names_the_file(dataset_copy):
    name = Dataset(dataset_copy).sensors[1]
    png = dataset_copy / "background" / name / "000001.png"
    _core.write_png16(str(png), np.zeros((H // 2, W // 2), np.uint16))
    with pytest.raises(DatasetError, match=f"{png}.*expected {W} x {H}"):
        Dataset(dataset_copy).backgrounds()


def test_a_frame_of_the_wrong_size_names_the_file(dataset_copy):
    ds = Dataset(dataset_copy)
    png = dataset_copy / "seq0" / "depth" / ds.sensors[0] / "000001.png"
    _core.write_png16(str(png), np.zeros((10, 10), np.uint16))
    with pytest.raises(DatasetError, match=f"{png}.*is 10 x 10, expected {W} x {H}"):
        ds.sequence("seq0").depth(1)


# --- motion files --------------------------------------------------------------------------

BVH = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  End Site
  {
    OFFSET 0 10 0
  }
}
MOTION
Frames: 2
Frame Time: {ft}
0 90 0 0 0 0
1 90 0 0 0 0
"""


def test_bvh_frame_time_is_bounded():
    for ft in ("1e9", "2", "0", "-1", "nan"):
        with pytest.raises(BvhError, match="Frame Time must be in"):
            parse_bvh(BVH.replace("{ft}", ft), source="t.bvh")
    assert parse_bvh(BVH.replace("{ft}", "0.0083333")).num_frames == 2


def test_bvh_of_tokens_takes_memory_in_proportion(tmp_path):
    """Frames as a list of every token took ~50 bytes a byte of file (a 100 MB file, 5 GB)."""
    header = BVH.split("MOTION")[0] + "MOTION\nFrames: 200000\nFrame Time: 0.01\n"
    path = tmp_path / "tokens.bvh"
    path.write_text(header + "1 2 3 4 5 6\n" * 200000)
    size = path.stat().st_size
    tracemalloc.start()
    motion = read_bvh(path)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert motion.num_frames == 200000
    # The text, its lines and the (F, channels) array, plus the rotations: not 50x the file.
    assert peak < 25 * size + 200000 * 2 * 12 * 8 * 2, (peak, size)


def test_deepmimic_frames_of_the_wrong_type():
    for frames in ("x", [["a"]], [[True] * 44], {"0": 1}, [[1e400] * 44]):
        with pytest.raises(DeepMimicError):
            parse_deepmimic({"Frames": frames}, source="c.txt")


# --- writes are atomic ---------------------------------------------------------------------

def test_atomic_writes_leave_the_old_file_or_the_new_one(tmp_path, monkeypatch):
    target = tmp_path / "results.json"
    write_json_atomic(target, {"a": 1})
    def fail(*args):
        raise OSError("disk full")
    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError):
        write_text_atomic(target, "half")
    monkeypatch.undo()
    assert json.loads(target.read_text()) == {"a": 1}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.json"]


def test_model_and_rig_saves_are_atomic(tmp_path):
    rig = small_rig()
    rig.save(str(tmp_path / "rig.json"))
    (tmp_path / "blocked").mkdir()
    (tmp_path / "blocked" / "x").write_text("")
    with pytest.raises(RuntimeError, match="blocked"):
        rig.save(str(tmp_path / "blocked"))  # a non-empty directory cannot be replaced
    assert sorted(p.name for p in tmp_path.iterdir()) == ["blocked", "rig.json"]


# --- degrade, don't die --------------------------------------------------------------------

@pytest.fixture(scope="module")
def evaluated(tmp_path_factory):
    """A dataset of 100 frames and a small model trained on it."""
    path = write_dataset(tmp_path_factory.mktemp("eval") / "data", frames_per_sequence=(50, 50))
    ds = Dataset(path)
    frames = label_frames(ds, frame_step=5, progress=False)
    model = train_on_frames(frames, ForestConfig(num_trees=2, max_depth=8, num_candidates=20,
                                                 subsample_fraction=0.2, num_classes=NUM_PARTS, seed=1),
                            progress=False)
    return path, model


@pytest.mark.slow
def test_one_missing_true_joint_leaves_the_other_twelve_scored(evaluated, tmp_path):
    path, model = evaluated
    data = tmp_path / "data"
    shutil.copytree(path, data)
    full = evaluate_fused(model, Dataset(data), sequences=["seq0"], frame_step=5, progress=False,
                          with_confusion=False)
    joints = data / "seq0" / "joints.csv"
    lines = joints.read_text().splitlines()
    joints.write_text("\n".join(l for l in lines if not l.startswith("10,") or ",head," not in l) + "\n")
    cut = evaluate_fused(model, Dataset(data), sequences=["seq0"], frame_step=5, progress=False,
                         with_confusion=False)
    before, after = full.errors(), cut.errors()
    k = [r.frame for r in cut.records].index(10)
    head = JOINT_NAMES.index("head")
    assert np.isnan(after[k, head])
    others = [j for j in range(NUM_JOINTS) if j != head]
    np.testing.assert_array_equal(after[k, others], before[k, others])
    assert np.isfinite(after[k, others]).sum() == np.isfinite(before[k, others]).sum() > 0


@pytest.mark.slow
def test_evaluation_with_1_percent_corrupt_frames_completes_and_lists_them(evaluated, tmp_path):
    path, model = evaluated
    data = tmp_path / "data"
    shutil.copytree(path, data)
    ds = Dataset(data)
    png = data / "seq1" / "depth" / ds.sensors[1] / "000012.png"
    png.write_bytes(png.read_bytes()[:200])  # truncated
    result = evaluate_fused(model, ds, progress=False, with_confusion=False)
    assert [(k.sequence, k.frame) for k in result.skipped] == [("seq1", 12)]
    assert "000012.png" in result.skipped[0].error
    summary = result.summary()
    assert summary["overall"]["frames"] == 99
    assert summary["skipped_frames"]["count"] == 1
    assert summary["skipped_frames"]["frames"][0]["frame"] == 12
    with pytest.raises(DatasetError, match="000012.png"):
        evaluate_fused(model, ds, progress=False, with_confusion=False, strict=True)
    skipped = []
    labelled = label_frames(ds, sequences=["seq1"], frame_step=4, progress=False, skipped=skipped)
    assert [(k["sequence"], k["frame"]) for k in skipped] == [("seq1", 12)]
    assert 12 not in [f.frame for f in labelled]
    with pytest.raises(DatasetError):
        label_frames(ds, sequences=["seq1"], frame_step=4, progress=False, strict=True)


@pytest.mark.slow
def test_cli_evaluate_reports_skipped_frames_and_strict_stops(evaluated, tmp_path):
    from voxmocap.cli import main

    path, model = evaluated
    data = tmp_path / "data"
    shutil.copytree(path, data)
    (data / "seq0" / "depth" / Dataset(data).sensors[0] / "000007.png").unlink()
    model_path = tmp_path / "m.vxf"
    model.save(model_path)
    report = tmp_path / "report"
    assert main(["evaluate", str(model_path), str(data), "--report", str(report), "--frame-step", "7",
                 "--quiet"]) == 0
    results = json.loads((report / "results.json").read_text())
    assert results["fused"]["skipped_frames"]["count"] == 1
    assert "000007.png" in (report / "index.md").read_text()
    assert main(["evaluate", str(model_path), str(data), "--report", str(tmp_path / "r2"), "--frame-step", "7",
                 "--strict", "--quiet"]) == 2
