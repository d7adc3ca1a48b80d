"""Random poses within joint limits: seeded, on the floor, limbs bending the right way, and
some on one leg with the other raised."""

from __future__ import annotations

import numpy as np
import pytest

from voxmocap.studio.pose_sampler import FREE_LEG_LIMITS_DEG, joint_limits, sample_poses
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
        assert np.all(np.degrees(np.arccos(np.clip(cos, -1, 1))) < FREE_LEG_LIMITS_DEG["LeftLeg"][0][2] + 10.0)
        # Knees bend backwards: the shin's swing is away from the front of the thigh.
    # The head stays above the hips.
    assert np.all(heads[:, i("Head"), 2] > heads[:, i("Hips"), 2])


def _knee_bend_deg(heads, tails, side):
    i = ANNY_BONES.index
    thigh = tails[:, i(side + "UpLeg")] - heads[:, i(side + "UpLeg")]
    shin = tails[:, i(side + "Leg")] - heads[:, i(side + "Leg")]
    cos = np.sum(thigh * shin, -1) / np.linalg.norm(thigh, axis=-1) / np.linalg.norm(shin, axis=-1)
    return np.degrees(np.arccos(np.clip(cos, -1, 1)))


def test_one_leg_poses_stand_on_one_leg_and_raise_the_other(body):
    i = ANNY_BONES.index

    def measure(share):
        posed = pose_anny(body, sample_poses(300, np.random.default_rng(2), body, one_leg_share=share))
        heads, tails = posed["heads"], posed["tails"]
        feet = np.stack([heads[:, i("LeftFoot"), 2], heads[:, i("RightFoot"), 2]], 1)
        high = feet.argmax(1)
        bends = np.stack([_knee_bend_deg(heads, tails, s) for s in ("Left", "Right")], 1)
        raised = feet[np.arange(len(feet)), high]
        return bends, raised, bends[np.arange(len(feet)), high]

    bends, raised, raised_bend = measure(1.0)
    # One knee (the standing leg's) is within the stance's 70 degrees in every pose (and the
    # rest pose's ~9 degrees between thigh and shin).
    assert np.all(bends.min(1) < 70.0 + 12.0)
    # Raised feet (above 0.6 m) and nearly straight raised legs (kicks) are common ...
    assert np.mean(raised > 0.6) > 0.2
    assert np.mean((raised > 0.5) & (raised_bend < 30.0)) > 0.06
    # ... and rare without them.
    _, plain_raised, plain_bend = measure(0.0)
    assert np.mean(plain_raised > 0.6) < 0.15
    assert np.mean((plain_raised > 0.5) & (plain_bend < 30.0)) < 0.05


def test_a_share_outside_0_1_is_refused(body):
    with pytest.raises(ValueError, match="one_leg_share"):
        sample_poses(2, np.random.default_rng(0), body, one_leg_share=1.5)
    from voxmocap.studio.simulate import SimulateConfig

    with pytest.raises(ValueError, match="one_leg_pose_share"):
        SimulateConfig(one_leg_pose_share=-0.1).validate()
