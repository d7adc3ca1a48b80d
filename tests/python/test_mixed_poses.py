"""Poses mixed across clips: one clip's hips and legs under another's trunk, arms and head."""

from __future__ import annotations

import numpy as np
import pytest

from voxmocap.studio.pose_sampler import sample_poses
from voxmocap.studio.retarget import ANNY_BONES, AnnyBody, mix_upper_body, pose_anny
from voxmocap.studio.simulate import SimulateConfig, plan_sequences

pytest.importorskip("anny")

UPPER = ("LowerBack", "Spine", "Spine1", "Neck", "Neck1", "Head", "LeftShoulder", "LeftArm", "LeftForeArm",
         "LeftHand", "RightShoulder", "RightArm", "RightForeArm", "RightHand")
LOWER = ("Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "RightUpLeg", "RightLeg", "RightFoot")


@pytest.fixture(scope="module")
def body() -> AnnyBody:
    return AnnyBody.create()


def _relative_to_hips(pose, bone):
    i = ANNY_BONES.index
    return np.swapaxes(pose.orientations[:, i("Hips")], -1, -2) @ pose.orientations[:, i(bone)]


def test_legs_of_one_and_upper_body_of_the_other(body):
    lower = sample_poses(6, np.random.default_rng(1), body)
    upper = sample_poses(4, np.random.default_rng(2), body)    # shorter: held at its last frame
    mixed = mix_upper_body(lower, upper, body)
    i = ANNY_BONES.index
    for bone in LOWER:
        np.testing.assert_allclose(mixed.orientations[:, i(bone)], lower.orientations[:, i(bone)], atol=1e-12)
    held = np.minimum(np.arange(6), 3)
    for bone in UPPER:
        np.testing.assert_allclose(_relative_to_hips(mixed, bone), _relative_to_hips(upper, bone)[held], atol=1e-9)
    # Not simply one of the two, and back on the floor.
    assert not np.allclose(mixed.orientations, lower.orientations)
    assert not np.allclose(mixed.orientations[:4], upper.orientations)
    verts = pose_anny(body, mixed, vertices=True)["vertices"]
    assert verts[..., 2].min() == pytest.approx(0.0, abs=1e-6)
    np.testing.assert_allclose(mixed.root_position_m[:, :2], lower.root_position_m[:, :2])


def test_different_skeletons_are_refused(body):
    lower = sample_poses(2, np.random.default_rng(1), body)
    other = sample_poses(2, np.random.default_rng(2), body)
    other.bone_names = other.bone_names[::-1]
    with pytest.raises(ValueError, match="different skeletons"):
        mix_upper_body(lower, other, body)


def test_plans_mix_only_when_asked_and_keep_the_rest():
    files = ["a.bvh", "b.bvh", "c.bvh"]
    plain = plan_sequences(SimulateConfig(seed=3, sequences=12, random_pose_share=0.2), files)
    mixed = plan_sequences(SimulateConfig(seed=3, sequences=12, random_pose_share=0.2, mixed_pose_share=0.6), files)
    assert all(p["kind"] != "mixed" for p in plain)
    kinds = [m["kind"] for m in mixed]
    assert 0 < kinds.count("mixed") < sum(p["kind"] == "motion" for p in plain)
    for p, m in zip(plain, mixed):
        if m["kind"] == "mixed":
            assert p["kind"] == "motion" and m["upper_motion"] != m["motion"] and m["upper_motion"] in files
            m = {k: v for k, v in m.items() if k != "upper_motion"} | {"kind": "motion"}
        assert m == p
    assert mixed == plan_sequences(SimulateConfig(seed=3, sequences=12, random_pose_share=0.2,
                                                  mixed_pose_share=0.6), files)
    with pytest.raises(ValueError, match="mixed_pose_share"):
        SimulateConfig(mixed_pose_share=1.5).validate()
