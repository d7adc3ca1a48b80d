"""The repair of collapsed knees and feet (joints/limb_repair.h) as Python reaches it."""

import numpy as np
import pytest

from voxmocap import _core
from voxmocap.skeleton import JOINT_NAMES, PART_NAMES

R_FOOT, L_FOOT = JOINT_NAMES.index("r_foot"), JOINT_NAMES.index("l_foot")


def collapsed_feet(seed=3):
    """Two feet 30 cm apart, both labelled 60% right foot: mean shift puts both on the denser."""
    rng = np.random.default_rng(seed)
    a, b = np.array([0.15, 0.0, 0.05]), np.array([-0.15, 0.0, 0.05])
    points = np.concatenate([a + 0.03 * rng.standard_normal((600, 3)), b + 0.03 * rng.standard_normal((400, 3))])
    post = np.zeros((len(points), len(PART_NAMES)), np.float32)
    post[:, PART_NAMES.index("r_foot")] = 0.6
    post[:, PART_NAMES.index("l_foot")] = 0.4
    return points.astype(np.float32), post, a, b


def test_estimate_joints_repairs_collapsed_feet_only_when_asked():
    points, post, a, b = collapsed_feet()
    plain = _core.estimate_joints(points, post)["positions_m"]
    assert np.linalg.norm(plain[R_FOOT] - a) < 0.03 and np.linalg.norm(plain[L_FOOT] - a) < 0.03
    fixed = _core.estimate_joints(points, post, _core.MeanShiftConfig(), _core.LimbRepairConfig())["positions_m"]
    assert np.linalg.norm(fixed[R_FOOT] - a) < 0.03
    assert np.linalg.norm(fixed[L_FOOT] - b) < 0.03
    off = _core.LimbRepairConfig()
    off.enabled = False
    same = _core.estimate_joints(points, post, _core.MeanShiftConfig(), off)["positions_m"]
    np.testing.assert_array_equal(same[[R_FOOT, L_FOOT]], plain[[R_FOOT, L_FOOT]])


def test_bad_settings_are_refused_with_the_field_named():
    c = _core.LimbRepairConfig()
    c.min_second_share = -0.1
    with pytest.raises(ValueError, match="limb_repair.min_second_share"):
        c.validate()
    points, post, _, _ = collapsed_feet()
    with pytest.raises(ValueError, match="limb_repair"):
        _core.estimate_joints(points, post, _core.MeanShiftConfig(), c)
    p = _core.PipelineConfig()
    assert p.limb_repair.enabled and p.limb_repair.feet_follow_knees
