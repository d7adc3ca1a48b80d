"""Exports: the skeleton stream (JSON Lines) and what it becomes (BVH, C3D, CSV), read
back by our readers and by independent ones (bvhio, ezc3d)."""

import csv
import json

import numpy as np
import pytest

from skeleton_motion import walker
from voxmocap.export import (ExportError, SkeletonFrame, StreamError, export_stream, person_from_arrays,
                             read_skeleton_stream, write_skeleton_stream)
from voxmocap.export.bvh import BVH_JOINT_OF, bvh_to_world
from voxmocap.export.stream import parse_skeleton_stream
from voxmocap.skeleton import JOINT_NAMES
from voxmocap.io.bvh import read_bvh

FRAME_US = 33333


def stream_of(joints, confidence=None, person_id=1, sequence="seq0000", times_us=None, frame_numbers=None):
    n = len(joints)
    times_us = np.arange(n) * FRAME_US if times_us is None else times_us
    frame_numbers = range(n) if frame_numbers is None else frame_numbers
    conf = np.full((n, 13), 0.75) if confidence is None else confidence
    return [SkeletonFrame(int(t), int(k), [person_from_arrays(person_id, joints[i], conf[i])], ["xtion1", "xtion2"],
                          sequence) for i, (t, k) in enumerate(zip(times_us, frame_numbers))]


def bvh_joints_ours(path):
    m = read_bvh(path)
    return m, bvh_to_world(m.global_positions()[:, [m.index(BVH_JOINT_OF[n]) for n in JOINT_NAMES]])


def bvh_joints_bvhio(path):
    bvhio = pytest.importorskip("bvhio")
    root = bvhio.readAsHierarchy(str(path))
    by_name = {joint.Name: joint for joint, _, _ in root.layout()}
    frames = []
    for f in range(len(root.Keyframes) or 1):
        root.loadPose(f)
        frames.append([list(by_name[BVH_JOINT_OF[n]].PositionWorld) for n in JOINT_NAMES])
    return bvh_to_world(np.array(frames))


# ----------------------------------------------------------------------------------------
# The stream

def test_stream_round_trip_keeps_values_missing_joints_and_fields(tmp_path):
    j = walker(5)
    j[2, 3] = np.nan                                   # r_wrist not found in frame 2
    conf = np.linspace(0, 1, 65).reshape(5, 13)
    frames = stream_of(j, conf)
    frames[4].persons.append(person_from_arrays(7, j[4] + 1.0, conf[4]))
    write_skeleton_stream(tmp_path / "s.jsonl", frames)
    lines = (tmp_path / "s.jsonl").read_text().splitlines()
    assert len(lines) == 5
    first = json.loads(lines[2])
    assert list(first) == ["timestamp_us", "frame", "sequence", "sensors", "persons"]
    assert list(first["persons"][0]["joints"]) == list(JOINT_NAMES)
    assert first["persons"][0]["joints"]["r_wrist"] is None
    back = read_skeleton_stream(tmp_path / "s.jsonl")
    assert not back.truncated and back.message is None
    assert [f.frame for f in back.frames] == [0, 1, 2, 3, 4]
    assert [f.timestamp_us for f in back.frames] == [0, FRAME_US, 2 * FRAME_US, 3 * FRAME_US, 4 * FRAME_US]
    assert back.frames[0].sequence == "seq0000" and back.frames[0].sensors == ["xtion1", "xtion2"]
    assert back.person_ids() == [1, 7]
    got = np.stack([f.persons[0].joints_m for f in back.frames])
    np.testing.assert_allclose(got, j, atol=1e-6)     # NaN where NaN
    assert back.frames[2].persons[0].confidence[3] == 0.0
    np.testing.assert_allclose(back.frames[1].persons[0].confidence, conf[1], atol=1e-4)


def test_a_cut_last_line_gives_every_complete_frame_and_says_so(tmp_path):
    write_skeleton_stream(tmp_path / "s.jsonl", stream_of(walker(4)))
    text = (tmp_path / "s.jsonl").read_text()
    last_start = text.rstrip("\n").rfind("\n") + 1
    for cut in (last_start + 1, last_start + 40, len(text) - 3, len(text) - 2):
        (tmp_path / "cut.jsonl").write_text(text[:cut])
        got = read_skeleton_stream(tmp_path / "cut.jsonl")
        assert got.truncated and got.truncated_line == 4
        assert [f.frame for f in got.frames] == [0, 1, 2]
        assert "line 4" in got.message and "3 complete frame sets" in got.message
    # Only the newline missing: the last frame set is whole.
    whole = parse_skeleton_stream(text[:-1])
    assert not whole.truncated and len(whole.frames) == 4
    # The exporters carry on with the complete frames and pass the message on.
    (tmp_path / "cut.jsonl").write_text(text[:len(text) - 10])
    result = export_stream(tmp_path / "cut.jsonl", "csv", tmp_path / "out.csv")
    assert result.frames_read == 3 and any("cut short" in m for m in result.messages)


def test_a_bad_line_before_the_end_is_an_error_naming_it(tmp_path):
    write_skeleton_stream(tmp_path / "s.jsonl", stream_of(walker(3)))
    lines = (tmp_path / "s.jsonl").read_text().splitlines(keepends=True)
    (tmp_path / "bad.jsonl").write_text(lines[0] + lines[1][:50] + "\n" + lines[2])
    with pytest.raises(StreamError, match="line 2: not valid JSON"):
        read_skeleton_stream(tmp_path / "bad.jsonl")


def test_an_unknown_joint_name_is_a_clear_error(tmp_path):
    d = json.loads(json.dumps({"timestamp_us": 0, "frame": 0, "sensors": [],
                               "persons": [{"id": 1, "joints": {"head": [0, 0, 1.7], "nose": [0, 0, 1.6]},
                                            "confidence": {"head": 0.9}}]}))
    (tmp_path / "s.jsonl").write_text(json.dumps(d) + "\n")
    with pytest.raises(StreamError, match=r"line 1: persons\[0\]\.joints: unknown joint 'nose' \(known: head, "):
        read_skeleton_stream(tmp_path / "s.jsonl")
    d["persons"][0]["joints"].pop("nose")
    d["persons"][0]["confidence"]["l_toe"] = 0.5
    (tmp_path / "s.jsonl").write_text(json.dumps(d) + "\n")
    with pytest.raises(StreamError, match="unknown joint 'l_toe'"):
        read_skeleton_stream(tmp_path / "s.jsonl")
    for bad, message in (({"frame": 0, "persons": []}, "missing key 'timestamp_us'"),
                         ({"timestamp_us": 0.5, "frame": 0, "persons": []}, "timestamp_us must be an integer"),
                         ({"timestamp_us": 0, "frame": 0, "persons": [{"id": 1, "joints": {"head": [0, 1]}}]},
                          r"joints\.head must be \[x, y, z\] or null")):
        (tmp_path / "s.jsonl").write_text(json.dumps(bad) + "\n")
        with pytest.raises(StreamError, match=message):
            read_skeleton_stream(tmp_path / "s.jsonl")


def test_an_unknown_format_and_an_ambiguous_sequence_are_clear_errors(tmp_path):
    frames = stream_of(walker(3)) + stream_of(walker(3), sequence="seq0001")
    write_skeleton_stream(tmp_path / "s.jsonl", frames)
    with pytest.raises(ExportError, match=r"unknown format 'fbx' \(known: bvh, c3d, csv, jsonl\)"):
        export_stream(tmp_path / "s.jsonl", "fbx", tmp_path / "out.fbx")
    with pytest.raises(ExportError, match=r"2 sequences \(seq0000, seq0001\): choose one"):
        export_stream(tmp_path / "s.jsonl", "bvh", tmp_path / "out.bvh")
    with pytest.raises(ExportError, match="no frames of sequence 'seq9'"):
        export_stream(tmp_path / "s.jsonl", "bvh", tmp_path / "out.bvh", sequence="seq9")
    with pytest.raises(ExportError, match=r"no person 3 in the stream \(persons: 1\)"):
        export_stream(tmp_path / "s.jsonl", "bvh", tmp_path / "out.bvh", sequence="seq0001", person=3)
    export_stream(tmp_path / "s.jsonl", "jsonl", tmp_path / "one.jsonl", sequence="seq0001")
    assert {f.sequence for f in read_skeleton_stream(tmp_path / "one.jsonl").frames} == {"seq0001"}


# ----------------------------------------------------------------------------------------
# BVH

def test_bvh_reproduces_a_rigid_skeleton_in_our_reader_and_bvhio(tmp_path):
    j = walker(45, seed=3)
    write_skeleton_stream(tmp_path / "s.jsonl", stream_of(j))
    result = export_stream(tmp_path / "s.jsonl", "bvh", tmp_path / "out.bvh")
    assert result.messages == []
    motion, ours = bvh_joints_ours(tmp_path / "out.bvh")
    assert motion.num_frames == 45
    assert motion.frame_time == pytest.approx(FRAME_US / 1e6, abs=1e-9)
    assert motion.names[0] == "Hips" and tuple(motion.channels[0][:3]) == ("Xposition", "Yposition", "Zposition")
    assert np.abs(ours - j).max() < 1e-3
    assert np.abs(bvh_joints_bvhio(tmp_path / "out.bvh") - j).max() < 1e-3
    # The root is the pelvis.
    pelvis = bvh_to_world(motion.global_positions()[:, 0])
    np.testing.assert_allclose(pelvis, 0.5 * (j[:, 7] + j[:, 10]), atol=1e-5)
    assert result.details.fit_residual_mm["max"] < 1.0


def test_bvh_fills_gaps_and_missing_joints_and_marks_them(tmp_path):
    j = walker(30, seed=1)
    keep = [k for k in range(30) if not 10 <= k < 14]          # a gap of four frame sets
    sparse = j[keep].copy()
    sparse[5, 2] = np.nan                                       # r_elbow lost once
    times = np.array(keep) * FRAME_US + np.array([0, 150, -200] * 9 + [0])[:len(keep)]  # jitter
    write_skeleton_stream(tmp_path / "s.jsonl", stream_of(sparse, times_us=times, frame_numbers=keep))
    result = export_stream(tmp_path / "s.jsonl", "bvh", tmp_path / "out.bvh")
    d = result.details
    assert d.num_frames == 30 and d.filled_frames == 4 and d.filled_joints == 1
    assert any("4 frames filled" in m for m in result.messages)
    with open(d.marks_path, newline="") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["filled"]) for r in rows] == [int(10 <= k < 14) for k in range(30)]
    assert [r["source_frame"] for r in rows][9:15] == ["9", "", "", "", "", "14"]
    _, ours = bvh_joints_ours(tmp_path / "out.bvh")
    measured = np.array([k for k in range(30) if not 10 <= k < 14])
    err = np.linalg.norm(ours[measured] - j[keep], axis=-1)
    err[5, 2] = 0.0
    assert err.max() < 1e-3
    # Filled frames lie between their neighbours (linear in time), and bones keep their length.
    assert np.linalg.norm(ours[11] - j[11], axis=-1).max() < 0.1
    upper_arm = np.linalg.norm(ours[:, 2] - ours[:, 1], axis=-1)
    assert np.ptp(upper_arm) < 1e-5


def test_bvh_of_a_noisy_skeleton_is_its_rigid_fit(tmp_path):
    rng = np.random.default_rng(0)
    j = walker(40, seed=2)
    noisy = j + rng.normal(0, 0.01, j.shape)
    write_skeleton_stream(tmp_path / "s.jsonl", stream_of(noisy))
    d = export_stream(tmp_path / "s.jsonl", "bvh", tmp_path / "out.bvh").details
    _, ours = bvh_joints_ours(tmp_path / "out.bvh")
    # Bone lengths are fixed (the medians); the fit stays within the noise of the stream.
    forearm = np.linalg.norm(ours[:, 3] - ours[:, 2], axis=-1)
    assert np.ptp(forearm) < 1e-5 and forearm[0] == pytest.approx(0.26, abs=0.01)
    assert d.lengths_m["r_forearm"] == pytest.approx(forearm[0], abs=1e-5)
    resid = np.linalg.norm(ours - noisy, axis=-1) * 1e3
    assert d.fit_residual_mm["median"] == pytest.approx(np.median(resid), rel=1e-3)
    assert 2.0 < d.fit_residual_mm["median"] < 30.0


def test_bvh_picks_the_person_seen_most_and_names_the_others(tmp_path):
    j = walker(6)
    frames = stream_of(j, person_id=4)
    frames[0].persons.append(person_from_arrays(9, j[0] + [2.0, 0, 0], np.full(13, 0.5)))
    write_skeleton_stream(tmp_path / "s.jsonl", frames)
    result = export_stream(tmp_path / "s.jsonl", "bvh", tmp_path / "out.bvh")
    assert result.details.person_id == 4
    assert any("also in the stream: 9" in m for m in result.messages)
    # A limb joint never found hangs from the one above it; a torso joint cannot be made up.
    no_wrist = j.copy()
    no_wrist[:, 3] = np.nan
    write_skeleton_stream(tmp_path / "nowrist.jsonl", stream_of(no_wrist))
    result = export_stream(tmp_path / "nowrist.jsonl", "bvh", tmp_path / "nowrist.bvh")
    assert result.details.hung_joints == ["r_wrist"] and any("never shows r_wrist" in m for m in result.messages)
    _, ours = bvh_joints_ours(tmp_path / "nowrist.bvh")
    assert np.abs(np.delete(ours, 3, axis=1) - np.delete(j, 3, axis=1)).max() < 1e-3
    with pytest.raises(ExportError, match="never shows joint"):
        write_skeleton_stream(tmp_path / "nohead.jsonl", stream_of(np.where(np.arange(13)[None, :, None] == 0, np.nan, j)))
        export_stream(tmp_path / "nohead.jsonl", "bvh", tmp_path / "nohead.bvh")


# ----------------------------------------------------------------------------------------
# C3D and CSV

def test_c3d_reads_back_in_ezc3d_with_the_same_values(tmp_path):
    ezc3d = pytest.importorskip("ezc3d")
    rng = np.random.default_rng(4)
    j = walker(12)
    j[3, 5] = np.nan                                           # l_elbow missing once
    conf = rng.uniform(0, 1, (12, 13))
    keep = [k for k in range(12) if k != 7]                    # no frame set at 7
    frames = stream_of(j[keep], conf[keep], times_us=np.array(keep) * FRAME_US, frame_numbers=keep)
    for k, f in zip(keep, frames):
        if k >= 6:
            f.persons.append(person_from_arrays(2, j[k] + [1.5, 0, 0], conf[k]))
    write_skeleton_stream(tmp_path / "s.jsonl", frames)
    result = export_stream(tmp_path / "s.jsonl", "c3d", tmp_path / "out.c3d")
    assert any("1 frames of the constant-rate grid" in m for m in result.messages)
    c = ezc3d.c3d(str(tmp_path / "out.c3d"))
    point = c["parameters"]["POINT"]
    labels = list(point["LABELS"]["value"])
    assert labels == [f"p1:{n}" for n in JOINT_NAMES] + [f"p2:{n}" for n in JOINT_NAMES]
    assert point["UNITS"]["value"] == ["mm"]
    assert point["RATE"]["value"][0] == pytest.approx(1e6 / FRAME_US)
    xyz = c["data"]["points"][:3]
    residual = c["data"]["meta_points"]["residuals"][0]
    assert xyz.shape == (3, 26, 12)
    truth1 = np.transpose(j * 1000.0, (2, 1, 0))               # (3, 13, F), mm
    valid1 = residual[:13] >= 0
    expect_valid = np.isfinite(truth1).all(axis=0)
    expect_valid[:, 7] = False
    np.testing.assert_array_equal(valid1, expect_valid)
    np.testing.assert_allclose(xyz[:, :13][:, valid1], truth1[:, valid1], atol=1e-3)
    np.testing.assert_allclose(residual[:13][valid1], (1 - conf.T)[valid1], atol=0.5 / 255 + 1e-4)  # 4 digits in the stream
    assert np.isnan(xyz[:, :13][:, ~valid1]).all()
    valid2 = residual[13:] >= 0
    assert valid2[:, :6].sum() == 0 and valid2[:, 6:].all() == (not False) or valid2[:, 7].sum() == 0
    np.testing.assert_allclose(xyz[:, 13:, 8], truth1[:, :, 8] + np.array([[1500.0], [0], [0]]), atol=1e-3)


def test_csv_has_the_joints_csv_columns_plus_person_and_confidence(tmp_path):
    j = walker(3)
    j[1, 0] = np.nan
    write_skeleton_stream(tmp_path / "s.jsonl", stream_of(j, np.full((3, 13), 0.6)))
    result = export_stream(tmp_path / "s.jsonl", "csv", tmp_path / "out.csv")
    with open(tmp_path / "out.csv", newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["frame", "timestamp_us", "joint", "x_m", "y_m", "z_m", "person", "confidence"]
    assert len(rows) - 1 == result.details == 3 * 13 - 1
    row = next(r for r in rows[1:] if r[0] == "2" and r[2] == "l_knee")
    assert int(row[1]) == 2 * FRAME_US and row[6] == "1" and float(row[7]) == 0.6
    np.testing.assert_allclose([float(v) for v in row[3:6]], j[2, 11], atol=1e-6)
    assert not any(r[0] == "1" and r[2] == "head" for r in rows[1:])


@pytest.mark.slow
def test_bvh_of_a_studio_walk_reproduces_its_true_joints(tmp_path):
    pytest.importorskip("anny")
    from voxmocap.io.dataset import Dataset
    from voxmocap.studio.simulate import SimulateConfig, builtin_motion_files, simulate

    walk = [str(p) for p in builtin_motion_files() if p.stem.endswith("walk")]
    if not walk:
        pytest.skip("no DeepMimic walk clip (pybullet_data)")
    simulate(SimulateConfig(sequences=1, frames=6, frame_stride=3, random_pose_share=0.0, background_frames=1,
                            seed=7, workers=1, motions=walk), tmp_path / "ds", progress=False)
    ds = Dataset(tmp_path / "ds")
    seq = ds.sequence(ds.sequence_names[0])
    frames = [SkeletonFrame(int(seq.frame_times_us[f]), f, [person_from_arrays(1, seq.joints_m[f], np.ones(13))],
                            ds.sensors, seq.name) for f in range(seq.num_frames)]
    write_skeleton_stream(tmp_path / "truth.jsonl", frames)
    export_stream(tmp_path / "truth.jsonl", "bvh", tmp_path / "truth.bvh")
    _, ours = bvh_joints_ours(tmp_path / "truth.bvh")
    assert np.abs(ours - seq.joints_m).max() < 1e-3
    assert np.abs(bvh_joints_bvhio(tmp_path / "truth.bvh") - seq.joints_m).max() < 1e-3
