"""The dataset folder: write, read back, refuse what is broken."""

import json

import numpy as np
import pytest

from voxmocap import _core
from voxmocap.io.dataset import Dataset, DatasetError, DatasetWriter, SequenceWriter
from voxmocap.io.rig import ring_rig
from voxmocap.skeleton import JOINT_NAMES


@pytest.fixture
def small_dataset(tmp_path):
    rig = ring_rig(2, seed=1)
    writer = DatasetWriter(tmp_path / "ds", rig, 30.0, {"generator": "test"})
    rng = np.random.default_rng(0)
    for f in range(3):
        writer.write_background(f, [np.full((480, 640), 3000 + f, np.uint16) for _ in range(2)])
    seq = SequenceWriter(writer.path, "walk", [s.name for s in rig.sensors], with_labels=True)
    joints = rng.normal(size=(4, 13, 3))
    joints[2, 5] = np.nan  # a joint the MoCap lost
    for f in range(4):
        depths = [rng.integers(0, 5000, (480, 640)).astype(np.uint16) for _ in range(2)]
        labels = [rng.integers(0, 27, (480, 640)).astype(np.uint8) for _ in range(2)]
        seq.write_frame(f, depths, labels, joints[f], f * 33333)
    writer.add_sequence(seq.close({"motion": "walk.bvh"}))
    writer.close()
    return tmp_path / "ds", joints


def test_round_trip(small_dataset):
    path, joints = small_dataset
    ds = Dataset(path)
    assert ds.sensors == ["xtion1", "xtion2"]
    assert ds.sequence_names == ["walk"]
    seq = ds.sequence("walk")
    assert seq.num_frames == 4
    np.testing.assert_allclose(seq.joints_m[~np.isnan(joints)], joints[~np.isnan(joints)], atol=1e-6)
    assert np.isnan(seq.joints_m[2, 5]).all()
    assert seq.frame_times_us[3] == 3 * 33333
    depth = seq.depth(1)
    assert len(depth) == 2 and depth[0].dtype == np.uint16 and depth[0].shape == (480, 640)
    labels = seq.labels(1)
    assert labels[1].dtype == np.uint8
    bg = ds.backgrounds()
    assert (bg[0] == 3001).all()  # the median of 3000, 3001, 3002
    assert seq.info.provenance == {"motion": "walk.bvh"}


def test_refuses_broken_datasets(small_dataset, tmp_path):
    path, _ = small_dataset
    with pytest.raises(DatasetError, match="no dataset.json"):
        Dataset(tmp_path)
    meta = json.loads((path / "dataset.json").read_text())
    (path / "dataset.json").write_text(json.dumps({**meta, "format_version": 99}))
    with pytest.raises(DatasetError, match="format_version"):
        Dataset(path)
    (path / "dataset.json").write_text(json.dumps({**meta, "sensors": ["xtion1", "other"]}))
    with pytest.raises(DatasetError, match="do not match rig.json"):
        Dataset(path)
    (path / "dataset.json").write_text(json.dumps(meta))
    ds = Dataset(path)
    png = path / "walk" / "depth" / "xtion2" / "000002.png"
    png.write_bytes(png.read_bytes()[:100])
    with pytest.raises(DatasetError, match="000002.png"):
        ds.sequence("walk").depth(2)
    (path / "walk" / "depth" / "xtion1" / "000003.png").unlink()
    with pytest.raises(DatasetError, match="cannot open"):
        ds.sequence("walk").depth(3)
    _core.write_png16(str(path / "walk" / "depth" / "xtion1" / "000001.png"), np.zeros((10, 10), np.uint16))
    with pytest.raises(DatasetError, match="is 10 x 10, expected"):
        ds.sequence("walk").depth(1)
    with pytest.raises(IndexError):
        ds.sequence("walk").depth(9)
    with pytest.raises(KeyError, match="no sequence 'run'"):
        ds.sequence("run")
    csv = path / "walk" / "joints.csv"
    csv.write_text(csv.read_text() + "1,0,elbow,0,0,0\n")
    with pytest.raises(DatasetError, match="unknown joint 'elbow'"):
        ds.sequence("walk")


def test_writer_refuses_to_overwrite(small_dataset):
    path, _ = small_dataset
    with pytest.raises(FileExistsError):
        DatasetWriter(path, ring_rig(2))


def test_joint_csv_header_is_the_documented_one(small_dataset):
    path, _ = small_dataset
    first = (path / "walk" / "joints.csv").read_text().splitlines()
    assert first[0] == "frame,timestamp_us,joint,x_m,y_m,z_m"
    assert first[1].split(",")[2] == JOINT_NAMES[0]
