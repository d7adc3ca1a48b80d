"""The heading rule (heading.py): training turns each carved body so its true skeleton faces
-y; the sign test is the same convention as the evaluation's facing direction."""

import math

import numpy as np
import pytest

from voxmocap import _core
from voxmocap.evaluation.metrics import facing_direction
from voxmocap.tracking.heading import faces_minus_y, turn_with_truth
from voxmocap.tracking.reconstruction import reconstruct, to_turned
from voxmocap.studio.scenes import Solid, render_rig, room
from voxmocap.skeleton import JOINT_NAMES


def skeleton_facing(yaw_rad: float, centre=(0.0, 0.0)) -> np.ndarray:
    """A standing skeleton facing the direction (cos yaw, sin yaw): left on its left."""
    rest = {"head": (0, 0, 1.65), "r_shoulder": (-0.18, 0, 1.42), "r_elbow": (-0.2, 0, 1.15), "r_wrist": (-0.2, 0, 0.9),
            "l_shoulder": (0.18, 0, 1.42), "l_elbow": (0.2, 0, 1.15), "l_wrist": (0.2, 0, 0.9),
            "r_hip": (-0.1, 0, 0.95), "r_knee": (-0.1, 0, 0.5), "r_foot": (-0.1, 0, 0.08),
            "l_hip": (0.1, 0, 0.95), "l_knee": (0.1, 0, 0.5), "l_foot": (0.1, 0, 0.08)}
    j = np.array([rest[n] for n in JOINT_NAMES], dtype=np.float64)  # faces -y
    turn = yaw_rad + math.pi / 2  # from facing -y to facing yaw
    c, s = math.cos(turn), math.sin(turn)
    x, y = j[:, 0].copy(), j[:, 1].copy()
    j[:, 0], j[:, 1] = c * x - s * y + centre[0], s * x + c * y + centre[1]
    return j


@pytest.mark.parametrize("yaw_deg", [-150, -90, -20, 0, 45, 100, 179])
def test_faces_minus_y_agrees_with_the_facing_direction(yaw_deg):
    j = skeleton_facing(math.radians(yaw_deg))
    facing = facing_direction(j[None])[0]
    np.testing.assert_allclose(facing, [math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg))], atol=1e-9)
    assert faces_minus_y(j) == (facing[1] < 0)  # within a quarter turn of -y
    assert faces_minus_y(skeleton_facing(-math.pi / 2)) and not faces_minus_y(skeleton_facing(math.pi / 2))


@pytest.mark.parametrize("yaw_deg", [0, 30, 90, 160, 200, 300])
def test_training_turns_the_carved_body_to_face_minus_y(rig3, yaw_deg):
    """A box body 40 cm wide and 20 cm deep, facing yaw: its shoulder axis is its width; which
    half turn is right only the skeleton knows, and turn_with_truth must take that one."""
    yaw = math.radians(yaw_deg)
    centre = (0.1, -0.05)
    facing = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    across = np.array([math.sin(yaw), -math.cos(yaw), 0.0])  # the subject's right to left
    rotation = np.stack([across, facing, [0, 0, 1]], axis=1)
    body = Solid.box([centre[0], centre[1], 0.9], [0.2, 0.1, 0.75], rotation, 30)
    backgrounds = [d for d, _ in render_rig(rig3, room())]
    depths = [d for d, _ in render_rig(rig3, room() + [body])]
    rec = reconstruct(rig3, backgrounds, depths)
    assert len(rec.persons) == 1
    truth = skeleton_facing(yaw, centre)
    turned, turn_yaw, pivot = turn_with_truth(rec.persons[0].carved, truth)
    in_grid = to_turned(truth, turn_yaw, pivot)
    assert faces_minus_y(in_grid)
    # Turned by the skeleton's own right-to-left axis (shoulders and hips), the shoulders of
    # this square-shouldered skeleton run along x.
    side = in_grid[JOINT_NAMES.index("l_shoulder")] - in_grid[JOINT_NAMES.index("r_shoulder")]
    assert abs(math.degrees(math.atan2(side[1], side[0]))) < 5
    assert turned.num_occupied == pytest.approx(rec.persons[0].carved.num_occupied, rel=0.05)
