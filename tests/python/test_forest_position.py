"""Position tests through Python: references for training frames and for predict, and the
clear errors when one is missing."""

import numpy as np
import pytest

from voxmocap import _core
from voxmocap.io.model_file import forest_from_bytes
from voxmocap.training.forest import ForestConfig, train_forest


def _sided(seed):
    """A box scene labelled by the side of a plane through a reference that moves per scene:
    the occupancy code cannot see it, a position test can."""
    occupancy, indices, _ = _core.forest_box_scene(seed)
    rng = np.random.default_rng(seed)
    lo, hi = indices[:, 0].min(), indices[:, 0].max()
    ref = (int(rng.integers(lo + (hi - lo) // 4, hi - (hi - lo) // 4)), 0, 0)
    labels = np.where(indices[:, 0] < ref[0], 1, 2).astype(np.uint8)
    return occupancy, indices, labels, ref


def _config(share):
    return ForestConfig(num_trees=2, max_depth=10, num_candidates=30, window_vox=20, subsample_fraction=0.1,
                        num_classes=3, position_share=share, seed=1)


@pytest.fixture(scope="module")
def scenes():
    return [_sided(200 + i) for i in range(6)], [_sided(300 + i) for i in range(3)]


def _accuracy(model, test):
    right = total = 0
    for occupancy, indices, labels, ref in test:
        _, predicted = model.predict(occupancy, indices, position_reference=ref)
        right += int((predicted == labels).sum())
        total += len(labels)
    return right / total


def test_position_tests_learn_the_side_the_code_cannot_see(scenes):
    train, test = scenes
    with_position = train_forest(train, _config(0.3))
    without = train_forest([t[:3] for t in train], _config(0.0))
    assert with_position.uses_position and not without.uses_position
    assert with_position.config.position_share == 0.3
    assert _accuracy(with_position, test) > 0.99
    assert _accuracy(without, test) < 0.9
    # The file keeps the position tests.
    again = forest_from_bytes(with_position.to_bytes())
    occupancy, indices, _, ref = test[0]
    assert again.predict(occupancy, indices, position_reference=ref)[0].tobytes() == \
        with_position.predict(occupancy, indices, position_reference=ref)[0].tobytes()
    fast = with_position.predict(occupancy, indices, position_reference=ref)
    slow = with_position.predict(occupancy, indices, position_reference=ref, reference=True)
    assert fast[0].tobytes() == slow[0].tobytes()


def test_missing_or_malformed_references_are_clear_errors(scenes):
    train, test = scenes
    with pytest.raises(ValueError, match="position reference"):
        train_forest([t[:3] for t in train], _config(0.3))
    model = train_forest(train, _config(0.3))
    occupancy, indices, _, _ = test[0]
    with pytest.raises(ValueError, match="position reference"):
        model.predict(occupancy, indices)
    with pytest.raises(ValueError, match="three ints"):
        model.predict(occupancy, indices, position_reference=(1, 2))
    with pytest.raises(TypeError, match="three ints"):
        model.predict(occupancy, indices, position_reference="abc")

