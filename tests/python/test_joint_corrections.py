"""Learnt mode-to-joint corrections (joint_corrections.py): the fit recovers a known offset and
pull, a middle joint's shift into its bend, ignores modes on the wrong limb, and leaves alone
a joint it cannot improve."""

import numpy as np
import pytest

from voxmocap.tracking.joint_corrections import apply_joint_offsets, fit_joint_offsets, offset_arrays
from voxmocap.skeleton import JOINT_NAMES

W, E, S = JOINT_NAMES.index("r_wrist"), JOINT_NAMES.index("r_elbow"), JOINT_NAMES.index("r_shoulder")


def _frames(n=300, seed=0):
    rng = np.random.default_rng(seed)
    truths = rng.normal(0, 0.3, (n, len(JOINT_NAMES), 3))
    modes = truths + rng.normal(0, 0.005, truths.shape)
    # The wrist's mode lies 6 cm out along the hand (away from the elbow) and 1 cm low.
    away = modes[:, W] - modes[:, E]
    away /= np.linalg.norm(away, axis=1, keepdims=True)
    modes[:, W] += 0.06 * away + np.array([0, 0, -0.01])
    return modes, truths


def _bodies_and_directions(seed: int, n: int):
    """A generator, n random skeletons (n, 13, 3) and n random unit directions (n, 3)."""
    rng = np.random.default_rng(seed)
    truths = rng.normal(0, 0.3, (n, len(JOINT_NAMES), 3))
    directions = rng.normal(size=(n, 3))
    return rng, truths, directions / np.linalg.norm(directions, axis=1, keepdims=True)


def test_the_fit_recovers_a_known_pull_and_constant():
    modes, truths = _frames()
    modes[:30, W] += 0.5  # a tenth of the frames on the wrong limb: left out of the fit
    offsets = fit_joint_offsets(modes, truths)
    w = offsets["r_wrist"]
    np.testing.assert_allclose(w["pull_m"], 0.06 * np.eye(3), atol=0.004)
    np.testing.assert_allclose(w["constant_m"], [0, 0, 0.01], atol=0.003)
    corrected = apply_joint_offsets(modes[30], offsets)
    assert np.linalg.norm(corrected[W] - truths[30, W]) < 0.02 < np.linalg.norm(modes[30, W] - truths[30, W])
    # Joints whose modes are already unbiased: a fit that does not lower their median error
    # is not kept, or is negligible.
    for name in ("head", "l_knee"):
        if name in offsets:
            assert np.linalg.norm(offsets[name]["constant_m"]) < 0.002 and np.abs(offsets[name]["pull_m"]).max() < 0.002


def test_the_fit_moves_a_bent_elbow_out_of_its_bend():
    # Arms of a 28 cm upper arm and a 25 cm forearm bent by 0-120 degrees; the elbow's mode
    # lies inside the bend: 2 cm towards the shoulder and 2 cm towards the wrist (3.5 cm in
    # all at a right angle, nothing on a straight arm, where the two cancel).
    rng, truths, up = _bodies_and_directions(seed=1, n=400)
    n = len(truths)
    side = np.cross(up, rng.normal(size=(n, 3)))
    side /= np.linalg.norm(side, axis=1, keepdims=True)
    bend = np.radians(rng.uniform(0, 120, n))[:, None]
    truths[:, S] = truths[:, E] + 0.28 * up
    truths[:, W] = truths[:, E] - 0.25 * (np.cos(bend) * up + np.sin(bend) * side)
    modes = truths + rng.normal(0, 0.003, truths.shape)

    def unit(v):
        return v / np.linalg.norm(v, axis=1, keepdims=True)

    modes[:, E] += 0.02 * unit(truths[:, S] - truths[:, E]) + 0.02 * unit(truths[:, W] - truths[:, E])
    offsets = fit_joint_offsets(modes, truths)
    e = offsets["r_elbow"]
    np.testing.assert_allclose(e["pull_m"], -0.02 * np.eye(3), atol=0.004)
    np.testing.assert_allclose(e["child_pull_m"], -0.02 * np.eye(3), atol=0.004)
    corrected = np.array([apply_joint_offsets(m, offsets)[E] for m in modes])
    assert np.median(np.linalg.norm(corrected - truths[:, E], axis=1)) < 0.008
    assert np.median(np.linalg.norm(modes[:, E] - truths[:, E], axis=1)) > 0.02
    # A joint with no child (the wrist) gets no child pull.
    assert "child_pull_m" not in offsets.get("r_wrist", {})


def test_the_head_is_pulled_towards_the_neck_on_a_leaning_body():
    # Bodies leaning by up to 60 degrees every way; the head's mode lies 5 cm beyond the joint
    # along the neck (the skull's centre), which no constant follows once the body leans.
    rng = np.random.default_rng(2)
    n = 300
    H, LS, RS = (JOINT_NAMES.index(k) for k in ("head", "l_shoulder", "r_shoulder"))
    truths = rng.normal(0, 0.3, (n, len(JOINT_NAMES), 3))
    lean = np.radians(rng.uniform(0, 60, n))
    turn = rng.uniform(0, 2 * np.pi, n)
    up = np.stack([np.sin(lean) * np.cos(turn), np.sin(lean) * np.sin(turn), np.cos(lean)], axis=1)
    neck = truths[:, H] - 0.25 * up
    truths[:, LS], truths[:, RS] = neck + [0.18, 0, 0], neck - [0.18, 0, 0]
    modes = truths + rng.normal(0, 0.003, truths.shape)
    modes[:, H] += 0.05 * up
    head = fit_joint_offsets(modes, truths)["head"]
    np.testing.assert_allclose(head["pull_m"], 0.05 * np.eye(3), atol=0.005)
    np.testing.assert_allclose(head["constant_m"], 0, atol=0.004)
    corrected = np.array([apply_joint_offsets(m, {"head": head})[H] for m in modes])
    assert np.median(np.linalg.norm(corrected - truths[:, H], axis=1)) < 0.01
    # Without both shoulders there is no neck to pull towards: the constant alone.
    m = modes[0].copy()
    m[LS] = np.nan
    np.testing.assert_allclose(apply_joint_offsets(m, {"head": head})[H], m[H] + head["constant_m"])


def test_a_pull_that_depends_on_where_the_limb_points_is_learnt():
    # The shoulder's mode lies 3 cm behind its joint when the upper arm hangs down and on it
    # when the arm reaches forward or out: a pull along the direction (a number) cannot say
    # that, a matrix of the direction can (here: y += 0.03 * the direction's -z).
    rng, truths, arm = _bodies_and_directions(seed=3, n=400)
    truths[:, E] = truths[:, S] + 0.28 * arm
    modes = truths + rng.normal(0, 0.002, truths.shape)
    pull = np.zeros((3, 3))
    pull[1, 2] = 0.03
    modes[:, S] -= arm @ pull.T
    shoulder = fit_joint_offsets(modes, truths)["r_shoulder"]
    np.testing.assert_allclose(shoulder["child_pull_m"], pull, atol=0.004)
    corrected = np.array([apply_joint_offsets(m, {"r_shoulder": shoulder})[S] for m in modes])
    assert np.median(np.linalg.norm(corrected - truths[:, S], axis=1)) < 0.006


def test_missing_joints_stay_missing_and_no_offsets_change_nothing():
    modes, _ = _frames(1)
    m = modes[0].copy()
    m[W] = np.nan
    out = apply_joint_offsets(m, {"r_wrist": {"constant_m": [0.1, 0, 0], "pull_m": 0.1}})
    assert np.isnan(out[W]).all()
    np.testing.assert_array_equal(apply_joint_offsets(modes[0], None), modes[0])


def test_offset_arrays_check_their_input():
    c, p, q = offset_arrays({"r_wrist": {"constant_m": [1, 2, 3], "pull_m": 0.5},
                             "r_elbow": {"constant_m": [0, 0, 0], "pull_m": 0.1, "child_pull_m": -0.2}})
    assert c.shape == (13, 3) and p.shape == q.shape == (13, 3, 3) and c[W].tolist() == [1, 2, 3]
    np.testing.assert_array_equal(p[W], 0.5 * np.eye(3))  # a number: the identity times it
    assert not q[W].any() and (q[E] == -0.2 * np.eye(3)).all()
    matrix = offset_arrays({"r_elbow": {"constant_m": [0, 0, 0], "pull_m": [[1, 2, 3], [4, 5, 6], [7, 8, 9]]}})[1]
    assert matrix[E].ravel().tolist() == list(range(1, 10))
    with pytest.raises(ValueError, match="3 rows of 3"):
        offset_arrays({"r_elbow": {"constant_m": [0, 0, 0], "pull_m": [[1, 2, 3], [4, 5, 6]]}})
    with pytest.raises(ValueError, match="unknown joint"):
        offset_arrays({"nose": {"constant_m": [0, 0, 0], "pull_m": 0}})
    with pytest.raises(ValueError, match="constant_m"):
        offset_arrays({"head": {"pull_m": 0}})
    with pytest.raises(ValueError, match="finite"):
        offset_arrays({"head": {"constant_m": [0, float("nan"), 0], "pull_m": 0}})
    with pytest.raises(ValueError, match="finite"):
        offset_arrays({"r_elbow": {"constant_m": [0, 0, 0], "pull_m": 0, "child_pull_m": float("inf")}})
    with pytest.raises(ValueError, match="child_pull_m"):
        offset_arrays({"r_elbow": {"constant_m": [0, 0, 0], "pull_m": 0, "child_pull_m": "far"}})
