"""Left-right mirroring of training frames (training.mirrored)."""

import numpy as np

from voxmocap.skeleton import JOINT_NAMES, MIRRORED_JOINT, MIRRORED_PART, PART_NAMES
from voxmocap.training.train import mirrored


def test_the_mirror_tables_swap_sides_and_keep_the_middle():
    for i, j in enumerate(MIRRORED_PART):
        assert MIRRORED_PART[j] == i
        a, b = PART_NAMES[i], PART_NAMES[j]
        if a.startswith("r_"):
            assert b == "l_" + a[2:]
        elif a.endswith("_right"):
            assert b == a[: -len("_right")] + "_left"
        elif not (a.startswith("l_") or a.endswith("_left")):
            assert i == j  # background, head, neck
    assert [JOINT_NAMES[j] for j in MIRRORED_JOINT][:4] == ["head", "l_shoulder", "l_elbow", "l_wrist"]


def test_a_mirrored_frame_reflects_x_and_swaps_the_labels():
    occ = np.zeros((9, 5, 7), np.uint8)
    # An arm on the body's right (low x) only: after the mirror it is on the left (high x).
    occ[1:3, 2, 3] = 1
    occ[4, 1:4, 0:6] = 1
    idx = np.argwhere(occ).astype(np.int32)
    labels = np.where(idx[:, 0] < 3, PART_NAMES.index("r_forearm"), PART_NAMES.index("torso_upper_left")).astype(np.uint8)
    m_occ, m_idx, m_labels = mirrored(occ, idx, labels)
    assert m_occ.flags["C_CONTIGUOUS"] and m_occ.shape == occ.shape and m_idx.dtype == np.int32
    assert np.all(m_occ[tuple(m_idx.T)] == 1)  # every index still lands on an occupied voxel
    assert np.array_equal(m_occ, occ[::-1])
    arm = m_labels == PART_NAMES.index("l_forearm")
    assert arm.sum() == 2 and np.all(m_idx[arm, 0] >= 6)
    assert np.all(m_labels[~arm] == PART_NAMES.index("torso_upper_right"))
    # Twice is the identity, to the byte.
    b_occ, b_idx, b_labels = mirrored(m_occ, m_idx, m_labels)
    assert b_occ.tobytes() == occ.tobytes() and b_idx.tobytes() == idx.tobytes() and b_labels.tobytes() == labels.tobytes()


def test_a_mirrored_frame_reflects_its_position_reference():
    occ = np.zeros((9, 5, 7), np.uint8)
    occ[2, 2, 3] = 1
    idx = np.argwhere(occ).astype(np.int32)
    out = mirrored(occ, idx, np.ones(1, np.uint8), (2, 3, -4))
    assert out[3] == (6, 3, -4)


def test_mirroring_needs_the_canonical_heading():
    import pytest

    from voxmocap.io.model_file import ForestConfig
    from voxmocap.training.train import train_on_frames

    with pytest.raises(ValueError, match="canonical heading"):
        train_on_frames([object()], ForestConfig(), mirror=True, canonical_heading=False, progress=False)


def test_the_engine_mirrors_without_copies_to_the_same_forest():
    from voxmocap import _core
    from voxmocap.training.forest import ForestConfig, train_forest
    from voxmocap.training.train import mirrored_view

    scenes = [_core.forest_body_scene(60 + i) for i in range(2)]
    frames = [(o, i, l, (30, 40, 0)) for o, i, l in scenes]
    config = ForestConfig(num_trees=2, max_depth=10, num_candidates=20, window_vox=30, subsample_fraction=0.2,
                          num_classes=int(_core.NUM_PARTS), position_share=0.2, seed=2)
    copies = train_forest(frames + [mirrored(*f) for f in frames], config)
    views = train_forest(frames + [mirrored_view(*f) for f in frames], config)
    assert views.to_bytes() == copies.to_bytes()
    # Without the mirrored frames the forest differs: the test sees them.
    assert train_forest(frames, config).to_bytes() != views.to_bytes()
