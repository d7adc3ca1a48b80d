"""Rigs drawn as a lab might place them: seeded, uneven, within the span, the body in view."""

from __future__ import annotations

import math

import numpy as np
import pytest

from voxmocap.io.rig import RANDOM_RIG_SPAN, random_rig


@pytest.mark.parametrize("count", [2, 3, 4])
def test_drawn_rigs_are_seeded_and_within_the_span(count):
    assert random_rig(count, seed=7).to_json() == random_rig(count, seed=7).to_json()
    assert random_rig(count, seed=7).to_json() != random_rig(count, seed=8).to_json()
    heights, separations = [], []
    for seed in range(20):
        rig = random_rig(count, seed=seed)
        assert [s.name for s in rig.sensors] == [f"xtion{i + 1}" for i in range(count)]
        centres = np.array([np.asarray(s.centre_m).ravel() for s in rig.sensors])
        radius = np.hypot(centres[:, 0], centres[:, 1])
        assert np.all((radius >= RANDOM_RIG_SPAN["radius_m"][0]) & (radius <= RANDOM_RIG_SPAN["radius_m"][1]))
        heights += centres[:, 2].tolist()
        angles = np.sort(np.degrees(np.arctan2(centres[:, 1], centres[:, 0])) % 360)
        gaps = np.diff(np.concatenate([angles, [angles[0] + 360]]))
        assert gaps.min() >= RANDOM_RIG_SPAN["min_separation_deg"] - 1e-6
        separations.append(gaps.min())
        # A person standing in the middle is in every sensor's view, feet to head.
        for s in rig.sensors:
            for z in (0.1, 1.0, 1.8):
                p = s.camera_from_world @ np.array([0.0, 0.0, z, 1.0])
                assert p[2] > 0
                u, v = s.intrinsics.project(p[None, :3])[0]
                assert 0 <= u < s.intrinsics.width and 0 <= v < s.intrinsics.height, (seed, s.name, z)
    # Floor tripods and ceiling mounts both drawn; the rigs are not rings.
    assert min(heights) < 1.0 and max(heights) > 2.2
    assert max(separations) - min(separations) > 20


def test_a_bad_count_is_refused():
    with pytest.raises(ValueError, match="num_sensors"):
        random_rig(0, seed=1)
    with pytest.raises(ValueError, match="num_sensors"):
        random_rig(9, seed=1)
