"""The Python border: bad arrays raise TypeError or ValueError naming the argument, never crash."""

import numpy as np
import pytest

from voxmocap import _core


@pytest.fixture
def images(rig3):
    depths = [np.full((480, 640), 2000, np.uint16) for _ in rig3.sensors]
    labels = [np.zeros((480, 640), np.uint8) for _ in rig3.sensors]
    return depths, labels


GRID = _core.GridSpec([-0.1, -0.1, 0.8], [20, 20, 20], 0.01)


@pytest.mark.parametrize(
    "bad, error, message",
    [
        (np.full((480, 640), 2000, np.float64), TypeError, "dtype uint16"),
        (np.full((480, 640), 2000, np.int32), TypeError, "dtype uint16"),
        (np.full((480, 640), 2000, np.uint16).tolist(), TypeError, "numpy array"),
        (np.full((640, 480), 2000, np.uint16), ValueError, "size 480 on axis 0"),
        (np.full((480, 640, 1), 2000, np.uint16), ValueError, "2 dimensions"),
        (np.full((480, 1280), 2000, np.uint16)[:, ::2], ValueError, "C-contiguous"),
        (np.asfortranarray(np.full((480, 640), 2000, np.uint16)), ValueError, "C-contiguous"),
        (np.zeros((0, 640), np.uint16), ValueError, "size 480"),
    ],
)
def test_carve_rejects_bad_depth(rig3, images, bad, error, message):
    depths, labels = images
    depths[1] = bad
    with pytest.raises(error, match=message) as info:
        _core.carve(rig3, depths, labels, 1, GRID)
    assert "depths[1]" in str(info.value)


def test_carve_rejects_bad_labels_and_counts(rig3, images):
    depths, labels = images
    wrong = list(labels)
    wrong[2] = labels[2].astype(np.int64)
    with pytest.raises(TypeError, match=r"labels\[2\].*uint8"):
        _core.carve(rig3, depths, wrong, 1, GRID)
    with pytest.raises(ValueError, match="one depth image and one label image per sensor"):
        _core.carve(rig3, depths[:2], labels, 1, GRID)
    with pytest.raises(ValueError, match="person must be a label in 1..254"):
        _core.carve(rig3, depths, labels, 0, GRID)
    with pytest.raises(ValueError, match="grid.size_vox"):
        _core.GridSpec([0, 0, 0], [0, 5, 5], 0.01)
    with pytest.raises(ValueError, match="voxel_size_m"):
        _core.GridSpec([0, 0, 0], [5, 5, 5], 0.0)
    with pytest.raises(ValueError, match="more than the limit"):
        _core.GridSpec([0, 0, 0], [10000, 10000, 10000], 0.01)


def test_other_entry_points_check_their_arrays(rig3):
    sensor = rig3.sensors[0]
    with pytest.raises(TypeError, match="depth_mm: expected dtype uint16"):
        _core.back_project(sensor, np.zeros((480, 640), np.float32))
    with pytest.raises(ValueError, match="back_project depth"):
        _core.back_project(sensor, np.zeros((10, 10), np.uint16))
    with pytest.raises(ValueError, match="empty"):
        _core.DepthFrame("a", 0, np.zeros((0, 0), np.uint16))
    model = _core.BackgroundModel(640, 480)
    with pytest.raises(ValueError, match="depth_mm: expected size 480"):
        model.add(np.zeros((10, 640), np.uint16))
    with pytest.raises(ValueError, match="no background frames"):
        model.finalize()
    with pytest.raises(ValueError, match="finalize"):
        model.depth_mm
    with pytest.raises(TypeError, match="points: expected dtype float32"):
        _core.grid_around_points(np.zeros((5, 3)), 0.01, 0.05)
    with pytest.raises(ValueError, match="points: expected size 3 on axis 1"):
        _core.grid_around_points(np.zeros((5, 2), np.float32), 0.01, 0.05)
    with pytest.raises(ValueError, match="points: array is empty"):
        _core.grid_around_points(np.zeros((0, 3), np.float32), 0.01, 0.05)
    with pytest.raises(ValueError, match="z <= 0"):
        sensor.intrinsics.project(np.array([[0.0, 0.0, -1.0]]))
    with pytest.raises(ValueError, match="one depth image and one background per sensor"):
        _core.segment_frame_set(rig3, [np.zeros((480, 640), np.uint16)], [])
