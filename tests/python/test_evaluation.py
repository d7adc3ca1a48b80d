"""The metrics of the evaluation, on cases whose answer is known."""

import numpy as np
import pytest

from voxmocap.evaluation.metrics import (average_precision, confusion_matrix, facing_direction, joint_errors,
                                 map_curve, mean_average_precision, mpjpe_m, orientation_to_sensor)
from voxmocap.skeleton import JOINT_NAMES


def skeleton_facing_minus_y():
    j = np.zeros((13, 3))
    for name, x in (("l_hip", 0.1), ("r_hip", -0.1), ("l_shoulder", 0.2), ("r_shoulder", -0.2)):
        j[JOINT_NAMES.index(name)] = [x, 0, 1]
    return j


def test_average_precision_counts_frames_within_d_and_missing_as_misses():
    truth = np.zeros((4, 13, 3))
    est = truth.copy()
    est[1, :, 0] = 0.05
    est[2, :, 0] = 0.15
    est[3, 0] = np.nan  # head missing in frame 3
    err = joint_errors(est, truth)
    assert np.isinf(err[3, 0])
    ap = average_precision(err, 0.10)
    assert ap[0] == pytest.approx(0.5) and ap[1] == pytest.approx(0.75)
    assert mean_average_precision(err, 0.10) == pytest.approx((0.5 + 12 * 0.75) / 13)
    curve = map_curve(err)
    assert curve[0] < curve[-1] and np.all(np.diff(curve) >= 0)
    assert mpjpe_m(err)[1] == pytest.approx((0 + 0.05 + 0.15 + 0) / 4)
    truth[0, 4] = np.nan  # an unknown truth leaves the frame out for that joint
    ap = average_precision(joint_errors(est, truth), 0.10)
    assert ap[4] == pytest.approx(2 / 3)


def test_confusion_matrix():
    c = confusion_matrix(np.array([1, 1, 2, 3]), np.array([1, 2, 2, 3]), num_parts=4)
    assert c[1, 1] == 1 and c[1, 2] == 1 and c[2, 2] == 1 and c[3, 3] == 1 and c.sum() == 4
    with pytest.raises(ValueError):
        confusion_matrix(np.array([1]), np.array([1, 2]))


def test_orientation_to_sensor():
    j = skeleton_facing_minus_y()[None]
    np.testing.assert_allclose(facing_direction(j)[0], [0, -1], atol=1e-12)
    assert orientation_to_sensor(j, np.array([0, -3, 1]))[0] == "facing"
    assert orientation_to_sensor(j, np.array([3, 0, 1]))[0] == "side"
    assert orientation_to_sensor(j, np.array([0, 3, 1]))[0] == "back"
