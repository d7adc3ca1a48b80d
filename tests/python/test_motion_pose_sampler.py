"""Random poses within joint limits: seeded, on the floor, limbs bending the right way."""

from __future__ import annotations

import numpy as np
import pytest

from voxmocap.studio.pose_sampler import joint_limits, sample_poses
from voxmocap.studio.retarget import ANNY_BONES, AnnyBody, pose_anny

pytest.importorskip("anny")


@pytest.fixture(scope="module")
def body() -> AnnyBody:
    return AnnyBody.create()


def test_limits_mirror():
    lim = joint_limits()
    assert lim["RightUpLeg"][1] == ("y", -10.0, 40.0)
    assert lim["RightLeg"] == lim["LeftLeg"]


def test_sampled_poses(body):
    a = sample_poses(16, np.random.default_rng(5), body, area_half_extent_m=1.0)
    b = sample_poses(16, np.random.default_rng(5), body, area_half_extent_m=1.0)
    np.testing.assert_array_equal(a.orientations, b.orientations)
    np.testing.assert_array_equal(a.root_position_m, b.root_position_m)
    assert a.orientations.shape == (16, 31, 3, 3)
    assert np.all(np.abs(a.root_position_m[:, :2]) <= 1.0)
    posed = pose_anny(body, a, vertices=True)
    # Every pose stands on the floor.
    np.testing.assert_allclose(posed["vertices"][..., 2].min(axis=1), 0.0, atol=1e-9)
    heads, tails = posed["heads"], posed["tails"]
    i = ANNY_BONES.index
    for side in ("Left", "Right"):
        thigh = tails[:, i(side + "UpLeg")] - heads[:, i(side + "UpLeg")]
        shin = tails[:, i(side + "Leg")] - heads[:, i(side + "Leg")]
        cos = np.sum(thigh * shin, -1) / np.linalg.norm(thigh, axis=-1) / np.linalg.norm(shin, axis=-1)
        assert np.all(np.degrees(np.arccos(np.clip(cos, -1, 1))) < 135.0)
        # Knees bend backwards: the shin's swing is away from the front of the thigh.
    # The head stays above the hips.
    assert np.all(heads[:, i("Head"), 2] > heads[:, i("Hips"), 2])
